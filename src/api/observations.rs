//! `/v1/sessions/{id}/observations`: fuse direct scores, list the history,
//! retract one observation exactly.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::IntoResponse;
use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::extract::JsonBody;
use super::sessions::slot;
use super::{AppState, blocking};
use crate::belief::{Score, Trust};
use crate::store::{Observation, Reading};

/// Body of `POST .../observations`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectScores {
    scores: BTreeMap<String, f64>,
    trust: Option<f64>,
    source: Option<String>,
}

/// Parses a trust from a request; 422 when out of range.
pub fn trust(value: Option<f64>) -> Result<Option<Trust>, ApiError> {
    value
        .map(|t| Trust::new(t).map_err(|e| ApiError::invalid(e.to_string())))
        .transpose()
}

/// `POST .../observations` → 201 with the observation.
pub async fn create(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    JsonBody(body): JsonBody<DirectScores>,
) -> Result<impl IntoResponse, ApiError> {
    if body.scores.is_empty() {
        return Err(ApiError::invalid("`scores` names no obstacle"));
    }
    let scores = body
        .scores
        .iter()
        .map(|(k, v)| {
            Score::new(*v)
                .map(|s| (k.clone(), s))
                .map_err(|e| ApiError::invalid(format!("score of `{k}`: {e}")))
        })
        .collect::<Result<BTreeMap<_, _>, _>>()?;
    let reading = Reading::direct(scores, trust(body.trust)?, body.source);
    fuse(&state, &id, reading).await
}

/// Fuses `reading` into session `id` under its write lock; 201 with the record.
pub async fn fuse(
    state: &AppState,
    id: &str,
    reading: Reading,
) -> Result<(StatusCode, HeaderMap, Json<Observation>), ApiError> {
    let slot = slot(state, id)?;
    let mut session = slot.state.clone().write_owned().await;
    let observation = blocking(move || session.observe(reading).cloned()).await??;
    let mut headers = HeaderMap::new();
    let location = format!("/v1/sessions/{id}/observations/{}", observation.id);
    headers.insert(
        header::LOCATION,
        HeaderValue::from_str(&location).map_err(ApiError::internal)?,
    );
    Ok((StatusCode::CREATED, headers, Json(observation)))
}

/// The history.
#[derive(Debug, Serialize)]
pub struct History {
    observations: Vec<Observation>,
}

/// `GET .../observations`: oldest first.
pub async fn list(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<History>, ApiError> {
    let slot = slot(&state, &id)?;
    let observations = slot.state.read().await.observations().to_vec();
    Ok(Json(History { observations }))
}

/// `DELETE .../observations/{oid}` → 204; the beliefs are as if it never happened.
pub async fn retract(
    State(state): State<Arc<AppState>>,
    Path((id, oid)): Path<(String, String)>,
) -> Result<StatusCode, ApiError> {
    let slot = slot(&state, &id)?;
    let oid: u64 = oid.parse().map_err(|_| {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "unknown_observation",
            format!("no observation {oid} in this session"),
        )
    })?;
    let mut session = slot.state.clone().write_owned().await;
    blocking(move || session.retract(oid)).await??;
    Ok(StatusCode::NO_CONTENT)
}
