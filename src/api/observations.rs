//! `/v1/sessions/{id}/observations`: fuse direct scores, list the history a
//! page at a time, retract one observation exactly.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::Response;
use serde::{Deserialize, Serialize};

use super::AppState;
use super::error::{ApiError, Code};
use super::extract::{QueryParams, SessionPath};
use super::idempotency::{Keyed, committed, once};
use super::page::{self, PageLimit};
use crate::belief::{HalfLife, Score, Trust};
use crate::param::Text;
use crate::site::TextLimits;
use crate::store::{Observation, Reading};

/// Body of `POST .../observations`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectScores {
    scores: BTreeMap<Text<{ TextLimits::ID }>, Score>,
    trust: Option<Trust>,
    half_life_s: Option<HalfLife>,
    source: Option<Text<{ TextLimits::SOURCE }>>,
}

/// `POST .../observations` → 201 with the observation.
pub async fn create(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    keyed: Keyed<DirectScores>,
) -> Result<Response, ApiError> {
    let body = keyed.body;
    if body.scores.is_empty() {
        return Err(ApiError::invalid("`scores` names no obstacle"));
    }
    let reading = Reading {
        half_life: body.half_life_s,
        ..Reading::direct(
            body.scores
                .into_iter()
                .map(|(id, s)| (id.into_inner(), s))
                .collect(),
            body.trust,
            body.source.map(Text::into_inner),
        )
    };
    let store = &state.store;
    let begin = |key: &str, fingerprint: &str| slot.begin(key, fingerprint, store.now_ms());
    once(begin, keyed.key, |claim| async {
        committed(store.observe(&slot, reading, claim).await)
    })
    .await
}

/// Query of `GET .../observations`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryQuery {
    /// Most observations in the page.
    limit: Option<PageLimit>,
    /// The id of the last observation seen: the page starts after it.
    #[serde(default)]
    after: u64,
}

/// A page of the history.
#[derive(Debug, Serialize)]
pub struct History {
    #[serde(serialize_with = "shared")]
    observations: Vec<Arc<Observation>>,
    /// The next page, while there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    next: Option<String>,
}

fn shared<S: serde::Serializer>(v: &[Arc<Observation>], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|o| &**o))
}

/// `GET .../observations?limit=&after=`: oldest first, at most `limit`
/// (default [`page::DEFAULT_PAGE_SIZE`], at most `--max-page-size`) after id
/// `after`, and about `--max-page-bytes` of JSON: a page that reaches them
/// stops early (its first observation always counts). Unless it is the last
/// page, the answer's `next` (and its `Link` header, `rel="next"`) is the
/// path of the page after it.
pub async fn list(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    QueryParams(q): QueryParams<HistoryQuery>,
) -> Result<Response, ApiError> {
    let limit = PageLimit::within(q.limit, state.config.max_page_size)?;
    let (observations, more) = slot.page(q.after, limit, state.config.max_page_bytes).await;
    let next = match observations.last() {
        Some(last) if more => Some(format!(
            "/v1/sessions/{}/observations?after={}&limit={limit}",
            slot.id(),
            last.id
        )),
        _ => None,
    };
    Ok(page::answer(
        History {
            observations,
            next: next.clone(),
        },
        next.as_deref(),
    ))
}

/// `DELETE .../observations/{oid}` → 204; the beliefs are as if it never happened.
pub async fn retract(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    Path((_, oid)): Path<(String, String)>,
) -> Result<StatusCode, ApiError> {
    let oid: u64 = oid.parse().map_err(|_| {
        ApiError::new(
            Code::UnknownObservation,
            format!("no observation {oid} in this session"),
        )
    })?;
    state.store.retract(&slot, oid).await?;
    Ok(StatusCode::NO_CONTENT)
}
