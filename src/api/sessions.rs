//! `/v1/sessions` and `/v1/sessions/{id}`: create, list, read, delete.

use std::sync::Arc;

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::Response;
use serde::{Deserialize, Serialize};

use super::AppState;
use super::error::ApiError;
use super::extract::{QueryParams, SessionPath};
use super::idempotency::{Keyed, created, once};
use super::page::{self, PageLimit};
use crate::formats::native;
use crate::param::Text;
use crate::site::TextLimits;
use crate::store::{Session, SessionView, Settings, SettingsPatch};
use crate::work::blocking;

/// Body of `POST /v1/sessions`; every field optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CreateSession {
    name: Option<Text<{ TextLimits::NAME }>>,
    #[serde(default)]
    settings: SettingsPatch,
    site: Option<serde_json::Value>,
}

/// `POST /v1/sessions` → 201 with the session and its `Location`; with an
/// `Idempotency-Key`, a retry answers the same session.
pub async fn create(
    State(state): State<Arc<AppState>>,
    keyed: Keyed<CreateSession>,
) -> Result<Response, ApiError> {
    let body = keyed.body;
    let settings = body.settings.apply(Settings::default())?;
    let mut session = Session::new(body.name.map(Text::into_inner), settings);
    // Checked again on create; this spares a site build that cannot be kept.
    state.store.check_room()?;
    if let Some(site) = body.site {
        let limits = state.config.site_limits();
        let now = state.store.now_ms();
        session = state
            .bounded(None, move |work| -> Result<Session, ApiError> {
                let site = native::from_value(site, &limits)
                    .map_err(|e| ApiError::from(e).under("site"))?;
                let twin = session.settings.twin_until(site, work.stop)?;
                session.set_twin(twin, now);
                Ok(session)
            })
            .await??;
    }
    let store = &state.store;
    let begin = |key: &str, fingerprint: &str| store.begin_create(key, fingerprint, store.now_ms());
    once(begin, keyed.key, |claim| async move {
        created(store.create(session, claim).await.map(|(_, answer)| answer))
    })
    .await
}

/// Where a page of the session list starts: after the session created at
/// `created_at` with id `id`. Written `{created_at},{id}` (the `next` link
/// of the page before).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct SessionCursor {
    created_at: String,
    id: String,
}

impl TryFrom<String> for SessionCursor {
    type Error = String;

    fn try_from(text: String) -> Result<SessionCursor, String> {
        let fault = || format!("`after` must be a `next` link's cursor, got `{text}`");
        let (created_at, id) = text.rsplit_once(',').ok_or_else(fault)?;
        humantime::parse_rfc3339(created_at).map_err(|_| fault())?;
        Ok(SessionCursor {
            created_at: created_at.to_string(),
            id: id.to_string(),
        })
    }
}

/// Query of `GET /v1/sessions`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ListQuery {
    /// Most sessions in the page.
    limit: Option<PageLimit>,
    /// The page starts after this session.
    after: Option<SessionCursor>,
}

/// A page of the session list.
#[derive(Debug, Serialize)]
pub struct Sessions {
    sessions: Vec<SessionView>,
    /// The next page, while there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    next: Option<String>,
}

/// `GET /v1/sessions?limit=&after=`: newest first, at most `limit` (default
/// [`page::DEFAULT_PAGE_SIZE`], at most `--max-page-size`) and about
/// `--max-page-bytes` of JSON; unless it is the
/// last page, `next` (and a `Link` header, `rel="next"`) is the path of the
/// page after it.
pub async fn list(
    State(state): State<Arc<AppState>>,
    QueryParams(q): QueryParams<ListQuery>,
) -> Result<Response, ApiError> {
    let limit = PageLimit::within(q.limit, state.config.max_page_size)?;
    let after = q
        .after
        .as_ref()
        .map(|c| (c.created_at.as_str(), c.id.as_str()));
    let (slots, mut more) = state.store.page(after, limit);
    let (mut sessions, mut bytes) = (Vec::with_capacity(slots.len()), 0usize);
    for slot in &slots {
        let view = slot.view().await;
        // Bounded in bytes as in items, as the history's pages are: the
        // first always counts, and the page stops before the one past it.
        bytes = bytes.saturating_add(serde_json::to_vec(&view).map_or(0, |v| v.len()));
        if !sessions.is_empty() && bytes > state.config.max_page_bytes {
            more = true;
            break;
        }
        sessions.push(view);
    }
    let next = match slots.get(sessions.len().wrapping_sub(1)) {
        Some(last) if more => Some(format!(
            "/v1/sessions?after={},{}&limit={limit}",
            last.created_at(),
            last.id()
        )),
        _ => None,
    };
    Ok(page::answer(
        Sessions {
            sessions,
            next: next.clone(),
        },
        next.as_deref(),
    ))
}

/// `GET /v1/sessions/{id}`.
pub async fn read(SessionPath(slot): SessionPath) -> Json<SessionView> {
    Json(slot.view().await)
}

/// `DELETE /v1/sessions/{id}` → 204.
pub async fn remove(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
) -> Result<StatusCode, ApiError> {
    let id = slot.id().to_string();
    let gone = blocking::run(move || state.store.remove(&id).map(|gone| (gone, id))).await?;
    if !gone.0 {
        return Err(ApiError::unknown_session(&gone.1));
    }
    Ok(StatusCode::NO_CONTENT)
}
