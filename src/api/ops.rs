//! Operations routes, open even when API keys are set: liveness, the OpenAPI
//! contract, Prometheus metrics.

use std::sync::Arc;

use axum::Json;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};

use super::AppState;
use crate::metric;

/// The contract, served as written.
pub const OPENAPI: &str = include_str!("../../openapi.yaml");

/// `GET /healthz` → `{"status": "ok"}`, or `{"status": "degraded",
/// "detail"}` while the replicated log is out of reach or a session is
/// behind it (still 200: the process serves reads, and a restart would not
/// bring NATS back).
pub async fn healthz(State(state): State<Arc<AppState>>) -> Json<serde_json::Value> {
    let store = &state.store;
    let detail = match (store.stale_for(), store.behind()) {
        (Some(down), _) => Some(format!(
            "the replicated log (NATS) has been out of reach for {:.1} s: writes answer 503, reads may be stale",
            down.as_secs_f64()
        )),
        (None, 0) => None,
        (None, n) => Some(format!(
            "{n} session(s) behind the replicated log, waiting for changes it has not filled yet: their reads may be stale"
        )),
    };
    Json(match detail {
        None => serde_json::json!({"status": "ok"}),
        Some(detail) => serde_json::json!({"status": "degraded", "detail": detail}),
    })
}

/// `GET /openapi.yaml`.
pub async fn openapi() -> Response {
    let mut r = OPENAPI.into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/yaml"),
    );
    r
}

/// `GET /metrics`: Prometheus text format.
pub async fn metrics(State(state): State<Arc<AppState>>) -> Response {
    // The session count is read when scraped rather than kept up to date.
    metric::SESSIONS.get().set(state.store.len() as f64);
    let (waiting, running) = state.pool.load();
    metric::WORK_QUEUE_DEPTH.get().set(waiting as f64);
    metric::WORK_RUNNING.get().set(running as f64);
    metric::RENDER_MEMORY_AVAILABLE
        .get()
        .set(state.budget.available() as f64);
    let mut r = state.metrics.render().into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4"),
    );
    r
}
