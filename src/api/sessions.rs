//! `/v1/sessions` and `/v1/sessions/{id}`: create, read, delete.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::IntoResponse;
use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::extract::JsonBody;
use super::{AppState, bounded};
use crate::site::native;
use crate::store::{Session, Settings, SettingsPatch, Slot};
use crate::twin::Twin;

/// Body of `POST /v1/sessions`; every field optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CreateSession {
    name: Option<String>,
    #[serde(default)]
    settings: SettingsPatch,
    site: Option<serde_json::Value>,
}

/// A session as reported.
#[derive(Debug, Serialize)]
pub struct SessionView {
    id: String,
    name: Option<String>,
    created_at: String,
    settings: Settings,
    site: Option<SiteSummary>,
    observations: usize,
}

/// A site as reported: geometry and sizes, not the obstacles themselves.
#[derive(Debug, Serialize)]
pub struct SiteSummary {
    name: String,
    resolution: f64,
    robot_radius: f64,
    bounds: Bounds,
    grid: GridSize,
    obstacles: usize,
    blocked_cells: usize,
}

#[derive(Debug, Serialize)]
struct Bounds {
    min: [f64; 2],
    max: [f64; 2],
}

#[derive(Debug, Serialize)]
struct GridSize {
    width: usize,
    height: usize,
    cells: usize,
}

impl SiteSummary {
    /// The summary of `twin`'s site.
    pub fn of(twin: &Twin) -> SiteSummary {
        let (site, grid) = (twin.site(), twin.grid());
        let b = site.bounds().aabb();
        SiteSummary {
            name: site.name().to_string(),
            resolution: site.resolution(),
            robot_radius: site.robot_radius(),
            bounds: Bounds {
                min: [b.min.x, b.min.y],
                max: [b.max.x, b.max.y],
            },
            grid: GridSize {
                width: grid.width(),
                height: grid.height(),
                cells: grid.len(),
            },
            obstacles: site.obstacles().len(),
            blocked_cells: twin.occupancy().blocked_count(),
        }
    }
}

fn view(slot: &Slot, session: &Session) -> SessionView {
    SessionView {
        id: slot.id.clone(),
        name: session.name.clone(),
        created_at: slot.created_at.clone(),
        settings: session.settings,
        site: session.twin().map(|t| SiteSummary::of(t)),
        observations: session.observations().len(),
    }
}

/// The session `id`, or 404.
pub fn slot(state: &AppState, id: &str) -> Result<Arc<Slot>, ApiError> {
    state
        .store
        .get(id)
        .ok_or_else(|| ApiError::unknown_session(id))
}

/// A snapshot of session `id`'s twin, taken under its read lock; 404 when
/// there is no such session, 409 `no_site` when it has no site yet.
pub async fn twin_of(state: &AppState, id: &str) -> Result<Arc<crate::twin::Twin>, ApiError> {
    let slot = slot(state, id)?;
    let twin = slot.state.read().await.twin().cloned();
    Ok(twin.ok_or(crate::store::SessionError::NoSite)?)
}

/// `POST /v1/sessions` → 201 with the session and its `Location`.
pub async fn create(
    State(state): State<Arc<AppState>>,
    JsonBody(body): JsonBody<CreateSession>,
) -> Result<impl IntoResponse, ApiError> {
    let settings = body.settings.apply(Settings::default())?;
    let mut session = Session::new(body.name, settings);
    if state.store.len() >= state.config.max_sessions {
        // Checked again on insert; this spares a site build that cannot be kept.
        return Err(crate::store::SessionLimit(state.config.max_sessions).into());
    }
    if let Some(site) = body.site {
        let limits = state.config.site_limits();
        session = bounded(&state, move || -> Result<Session, ApiError> {
            let site =
                native::from_value(site, &limits).map_err(|e| ApiError::from(e).under("site"))?;
            session.set_site(site);
            Ok(session)
        })
        .await??;
    }
    let snapshot = session.clone();
    let slot = state.store.insert(session)?;
    let mut headers = HeaderMap::new();
    let location = format!("/v1/sessions/{}", slot.id);
    headers.insert(
        header::LOCATION,
        HeaderValue::from_str(&location).map_err(ApiError::internal)?,
    );
    Ok((StatusCode::CREATED, headers, Json(view(&slot, &snapshot))))
}

/// `GET /v1/sessions/{id}`.
pub async fn read(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<SessionView>, ApiError> {
    let slot = slot(&state, &id)?;
    let session = slot.state.read().await;
    Ok(Json(view(&slot, &session)))
}

/// `DELETE /v1/sessions/{id}` → 204.
pub async fn remove(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    if !state.store.remove(&id) {
        return Err(ApiError::unknown_session(&id));
    }
    Ok(StatusCode::NO_CONTENT)
}
