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

/// `GET /healthz` → `{"status": "ok"}`.
pub async fn healthz() -> Json<serde_json::Value> {
    Json(serde_json::json!({"status": "ok"}))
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
