//! `POST /v1/sessions/{id}/prompts`: ask a danger sensor about a site prompt and
//! fuse what it reads. The sensor is called with no lock held; a sensor that
//! fails changes no belief.

use std::sync::Arc;

use axum::extract::State;
use axum::response::Response;
use serde::Deserialize;

use super::AppState;
use super::error::{ApiError, Code};
use super::extract::SessionPath;
use super::idempotency::{Keyed, committed, once};
use crate::belief::{HalfLife, Trust};
use crate::metric;
use crate::param::Text;
use crate::sensor::{Language, ObstacleBrief, SensorKind};
use crate::site::TextLimits;
use crate::store::Reading;

/// Most repeated reads one prompt may ask for.
pub const MAX_SAMPLES: u32 = 16;

/// Body of `POST .../prompts`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prompt {
    text: String,
    trust: Option<Trust>,
    sensor: Option<SensorKind>,
    samples: Option<u32>,
    half_life_s: Option<HalfLife>,
    source: Option<Text<{ TextLimits::SOURCE }>>,
    /// The prompt's language (`en`, `es`, `de`), when the lexicon should not
    /// detect it.
    language: Option<Language>,
}

/// `POST .../prompts` → 201 with the observation. With an
/// `Idempotency-Key`, a retry waits for the first and the sensor is called
/// once.
pub async fn create(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    keyed: Keyed<Prompt>,
) -> Result<Response, ApiError> {
    let body = keyed.body;
    let text = body.text.trim().to_string();
    if text.is_empty() {
        return Err(ApiError::new(
            Code::EmptyPrompt,
            "the prompt `text` is empty",
        ));
    }
    let limit = state.config.max_prompt_bytes;
    if text.len() > limit {
        return Err(ApiError::new(
            Code::PromptTooLong,
            format!("the prompt is {} bytes; the limit is {limit}", text.len()),
        ));
    }
    let samples = body.samples.unwrap_or(1);
    if !(1..=MAX_SAMPLES).contains(&samples) {
        return Err(ApiError::invalid(format!(
            "`samples` must be 1 to {MAX_SAMPLES}, got {samples}"
        )));
    }
    let (trust, half_life) = (body.trust, body.half_life_s);
    let store = &state.store;
    let begin = |key: &str, fingerprint: &str| slot.begin(key, fingerprint, store.now_ms());
    once(begin, keyed.key, |claim| async {
        let briefs = ObstacleBrief::all(slot.site_twin().await?.site());
        let sensor = state.sensor(body.sensor);
        metric::SENSOR_CALLS.with([sensor.name()]).increment(1);
        let read = sensor
            .read_in(&text, &briefs, samples, body.language)
            .await
            .inspect_err(|_| metric::SENSOR_FAILURES.with([sensor.name()]).increment(1))
            .map_err(|e| {
                ApiError::from(e).caused_by(format!("the {} sensor gave no reading", sensor.name()))
            })?;
        let reading = Reading {
            half_life,
            ..Reading::prompt(
                text,
                sensor.kind(),
                read,
                &briefs,
                trust,
                body.source.map(Text::into_inner),
            )
        };
        committed(store.observe(&slot, reading, claim).await)
    })
    .await
}
