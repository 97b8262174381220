//! `PUT /v1/sessions/{id}/site` and `GET /v1/sessions/{id}/obstacles`.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, Request, State};
use axum::http::{StatusCode, header};
use serde::Serialize;

use super::error::ApiError;
use super::extract::{body_bytes, parse_json};
use super::sessions::{SiteSummary, slot};
use super::{AppState, blocking, bounded};
use crate::site::{ObstacleKind, native};

/// Answer of a site upload.
#[derive(Debug, Serialize)]
pub struct Uploaded {
    #[serde(flatten)]
    site: SiteSummary,
    /// Observations replayed onto the new site (those naming ids it still has).
    replayed: usize,
}

/// `PUT /v1/sessions/{id}/site`: native site JSON. The history is kept and
/// replayed onto the new site by obstacle id.
pub async fn upload(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    req: Request,
) -> Result<Json<Uploaded>, ApiError> {
    let slot = slot(&state, &id)?;
    let media = req
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        });
    if let Some(media) = media.filter(|m| m != "application/json") {
        return Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            format!(
                "sites are read from application/json (native site JSON); `{media}` is not supported yet"
            ),
        ));
    }
    let bytes = body_bytes(req, &()).await?;
    let value: serde_json::Value = parse_json(&bytes)?;
    let limits = state.config.site_limits();
    // Built with no lock held and bounded in time: nothing is committed yet.
    let settings = slot.state.read().await.settings;
    let twin = bounded(&state, move || {
        native::from_value(value, &limits).map(|site| settings.twin(site))
    })
    .await??;
    let mut session = slot.state.clone().write_owned().await;
    let (replayed, summary) = blocking(move || {
        let replayed = session.set_twin(twin);
        (
            replayed,
            SiteSummary::of(session.twin().expect("site just set")),
        )
    })
    .await?;
    Ok(Json(Uploaded {
        site: summary,
        replayed,
    }))
}

/// One obstacle with its belief.
#[derive(Debug, Serialize)]
pub struct ObstacleView {
    id: String,
    family: String,
    name: String,
    description: Option<String>,
    kind: ObstacleKind,
    base_gain: f64,
    alpha: f64,
    beta: f64,
    mean: f64,
    variance: f64,
    credible_interval_90: [f64; 2],
    gain: f64,
}

/// `{"obstacles": [...]}`.
#[derive(Debug, Serialize)]
pub struct Obstacles {
    obstacles: Vec<ObstacleView>,
}

/// `GET /v1/sessions/{id}/obstacles`.
pub async fn obstacles(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<Obstacles>, ApiError> {
    let slot = slot(&state, &id)?;
    let twin = slot
        .state
        .read()
        .await
        .twin()
        .cloned()
        .ok_or(crate::store::SessionError::NoSite)?;
    let obstacles = twin
        .site()
        .obstacles()
        .iter()
        .zip(twin.beliefs())
        .map(|(o, b)| {
            let (lo, hi) = b.credible_interval_90();
            ObstacleView {
                id: o.id.clone(),
                family: o.family.clone(),
                name: o.name.clone(),
                description: o.description.clone(),
                kind: o.kind,
                base_gain: o.base_gain,
                alpha: b.alpha(),
                beta: b.beta(),
                mean: b.mean(),
                variance: b.variance(),
                credible_interval_90: [lo, hi],
                gain: b.gain(o.base_gain),
            }
        })
        .collect();
    Ok(Json(Obstacles { obstacles }))
}
