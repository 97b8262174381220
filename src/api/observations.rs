//! `/v1/sessions/{id}/observations`: fuse direct scores, list the history,
//! retract one observation exactly.

use std::collections::BTreeMap;
use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::Response;
use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::idempotency::{Keyed, answer, created, once};
use super::sessions::slot;
use super::{AppState, blocking};
use crate::belief::{HalfLife, Score, Trust};
use crate::store::idempotency::Claim;
use crate::store::{Change, Observation, Reading, Slot, Stored};

/// Body of `POST .../observations`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectScores {
    scores: BTreeMap<String, f64>,
    trust: Option<f64>,
    half_life_s: Option<f64>,
    source: Option<String>,
}

/// Parses a trust from a request; 422 when out of range.
pub fn trust(value: Option<f64>) -> Result<Option<Trust>, ApiError> {
    value
        .map(|t| Trust::new(t).map_err(|e| ApiError::invalid(e.to_string())))
        .transpose()
}

/// Parses a half-life from a request; 422 when out of range.
pub fn half_life(value: Option<f64>) -> Result<Option<HalfLife>, ApiError> {
    value
        .map(|h| HalfLife::new(h).map_err(|e| ApiError::invalid(e.to_string())))
        .transpose()
}

/// `POST .../observations` → 201 with the observation.
pub async fn create(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    keyed: Keyed<DirectScores>,
) -> Result<Response, ApiError> {
    let slot = slot(&state, &id)?;
    let body = keyed.body;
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
    let reading = Reading {
        half_life: half_life(body.half_life_s)?,
        ..Reading::direct(scores, trust(body.trust)?, body.source)
    };
    let now = || state.store.now_ms();
    once(&slot.keys, keyed.key, now, |claim| {
        fuse(state.clone(), slot.clone(), reading, claim)
    })
    .await
}

/// Fuses `reading` into `slot`'s session under its write lock: checked,
/// journaled (with the answer, under an idempotency claim), committed; 201
/// with the record.
pub async fn fuse(
    state: Arc<AppState>,
    slot: Arc<Slot>,
    reading: Reading,
    claim: Option<Claim>,
) -> Result<Response, ApiError> {
    let mut session = slot.state.clone().write_owned().await;
    let answered = blocking(move || -> Result<_, ApiError> {
        let now = state.store.now_ms();
        let o = session.prepare(reading, now)?;
        let location = format!("/v1/sessions/{}/observations/{}", slot.id, o.id);
        let body = serde_json::to_string(&o).map_err(ApiError::internal)?;
        let r = created(claim.as_ref(), location, body, now);
        let change = Change::Observed(Box::new(Stored::of(&o)));
        state
            .store
            .persist(&slot, vec![change], claim.is_some().then(|| r.clone()))?;
        session.commit(o);
        session.age(now);
        // Remembered before any snapshot, which keeps only answered keys.
        if let Some(c) = claim {
            c.complete(r.clone());
        }
        state.store.compact_if_due(&slot, &session);
        Ok(r)
    })
    .await??;
    Ok(answer(&answered, false))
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
    blocking(move || -> Result<(), ApiError> {
        session.check_retract(oid)?;
        state
            .store
            .persist(&slot, vec![Change::Retracted { id: oid }], None)?;
        session.retract(oid, state.store.now_ms())?;
        Ok(())
    })
    .await??;
    Ok(StatusCode::NO_CONTENT)
}
