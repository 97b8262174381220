//! The HTTP layer: the router, its middleware stack, and the server.
//!
//! A thin translation of HTTP to core calls (`design.md`, "HTTP contract (v1)"):
//! one file per resource, errors as problem+json (`error.rs`), and CPU-heavy
//! work (site builds, searches, renders) on `spawn_blocking` carrying the
//! request's tracing span, never on the async executor.

pub mod bundle;
pub mod costmap;
pub mod error;
pub mod extract;
pub mod idempotency;
pub mod nav2;
pub mod observations;
pub mod ops;
pub mod plans;
pub mod prompts;
pub mod sessions;
pub mod site;

use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post};
use metrics_exporter_prometheus::{PrometheusBuilder, PrometheusHandle};
use subtle::ConstantTimeEq;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::TraceLayer;

use crate::config::{SensorKind, ServeConfig};
use crate::sensor::llm::{Llm, LlmConfig, Unconfigured};
use crate::sensor::{DangerSensor, Lexicon};
use crate::store::Store;
use error::{ApiError, PROBLEM_JSON};

/// What every handler shares.
pub struct AppState {
    /// The settings the server started with.
    pub config: ServeConfig,
    /// Sessions.
    pub store: Store,
    /// The embedded sensor.
    pub lexicon: Box<dyn DangerSensor>,
    /// The language-model sensor.
    pub llm: Box<dyn DangerSensor>,
    /// Renders `/metrics`.
    pub metrics: PrometheusHandle,
}

impl AppState {
    /// State for `config` with an empty store in memory (its `data_dir` is
    /// not read): for tests and embedding.
    pub fn new(config: ServeConfig) -> Arc<AppState> {
        let store = Store::with_clock(
            config.max_sessions,
            Arc::new(crate::clock::SystemClock),
            config.key_policy(),
        );
        AppState::with_store(config, store)
    }

    /// State for `config` on `clock`, its sessions read back from its
    /// `data_dir` when it names one.
    pub fn open(
        config: ServeConfig,
        clock: Arc<dyn crate::clock::Clock>,
    ) -> std::io::Result<(Arc<AppState>, Option<crate::store::Recovery>)> {
        let store = Store::with_clock(config.max_sessions, clock, config.key_policy());
        let (store, recovery) = match &config.data_dir {
            Some(dir) => {
                let (store, r) = store.open(dir, config.fsync, config.snapshot_every)?;
                (store, Some(r))
            }
            None => (store, None),
        };
        Ok((AppState::with_store(config, store), recovery))
    }

    fn with_store(config: ServeConfig, store: Store) -> Arc<AppState> {
        Arc::new(AppState {
            store,
            lexicon: Box::new(Lexicon),
            llm: llm_sensor(&config),
            metrics: metrics_handle(),
            config,
        })
    }

    /// The sensor a request names, or the server's default.
    pub fn sensor(&self, name: Option<SensorKind>) -> &dyn DangerSensor {
        match name.unwrap_or(self.config.sensor) {
            SensorKind::Lexicon => self.lexicon.as_ref(),
            SensorKind::Llm => self.llm.as_ref(),
        }
    }
}

/// The `llm` sensor the settings describe, or a slot that says what is missing.
fn llm_sensor(config: &ServeConfig) -> Box<dyn DangerSensor> {
    let (Some(base_url), Some(model)) = (&config.llm_base_url, &config.llm_model) else {
        return Box::new(Unconfigured {
            reason: "set TWINPATH_LLM_BASE_URL and TWINPATH_LLM_MODEL (or --llm-base-url and \
                     --llm-model) to an OpenAI-compatible server"
                .into(),
        });
    };
    let api_key = config
        .llm_api_key
        .clone()
        .or_else(|| std::env::var("OPENAI_API_KEY").ok())
        .filter(|k| !k.is_empty());
    let settings = LlmConfig {
        base_url: base_url.clone(),
        model: model.clone(),
        api_key,
        temperature: config.llm_temperature,
        timeout: std::time::Duration::from_secs_f64(config.llm_timeout_secs),
        retries: config.llm_retries,
    };
    match Llm::new(settings) {
        Ok(llm) => Box::new(llm),
        Err(e) => Box::new(Unconfigured {
            reason: format!("the HTTP client could not be built: {e}"),
        }),
    }
}

/// The process-wide Prometheus recorder; installed once, shared by every app
/// (tests start several in one process).
fn metrics_handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let buckets = [
                0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0,
            ];
            PrometheusBuilder::new()
                .set_buckets(&buckets)
                .expect("buckets are non-empty")
                .install_recorder()
                .expect("no other metrics recorder is installed")
        })
        .clone()
}

/// The whole application: routes and middleware, ordered in this one place.
pub fn app(state: Arc<AppState>) -> Router {
    let v1 = Router::new()
        .route("/sessions", post(sessions::create))
        .route(
            "/sessions/{id}",
            get(sessions::read).delete(sessions::remove),
        )
        .route("/sessions/{id}/site", axum::routing::put(site::upload))
        .route("/sessions/{id}/obstacles", get(site::obstacles))
        .route("/sessions/{id}/site.geojson", get(site::export_geojson))
        .route("/sessions/{id}/nav2/map.yaml", get(nav2::map_yaml))
        .route("/sessions/{id}/nav2/map.pgm", get(nav2::map_pgm))
        .route("/sessions/{id}/nav2/costmap.pgm", get(nav2::costmap_pgm))
        .route(
            "/sessions/{id}/observations",
            post(observations::create).get(observations::list),
        )
        .route(
            "/sessions/{id}/observations/{oid}",
            delete(observations::retract),
        )
        .route("/sessions/{id}/prompts", post(prompts::create))
        .route("/sessions/{id}/plans", post(plans::create))
        .route("/sessions/{id}/costmap.png", get(costmap::render))
        .route_layer(middleware::from_fn_with_state(state.clone(), require_key));
    let cors = cors(&state.config);
    Router::new()
        .route("/healthz", get(ops::healthz))
        .route("/openapi.yaml", get(ops::openapi))
        .route("/metrics", get(ops::metrics))
        .nest("/v1", v1)
        .fallback(|| async { ApiError::for_status(StatusCode::NOT_FOUND) })
        .method_not_allowed_fallback(|| async { ApiError::for_status(StatusCode::METHOD_NOT_ALLOWED) })
        .layer(axum::extract::DefaultBodyLimit::max(state.config.max_body_bytes))
        // Innermost first: timeout of reads → problem bodies → panics → metrics
        // (outside the two, so timeouts and panics are counted) → gzip → CORS
        // → trace → request id.
        .layer(middleware::from_fn_with_state(state.clone(), timeout_reads))
        .layer(middleware::from_fn(problem_bodies))
        .layer(CatchPanicLayer::custom(|_| ApiError::internal("a handler panicked").into_response()))
        .layer(middleware::from_fn(record_metrics))
        .layer(CompressionLayer::new())
        .layer(tower::util::option_layer(cors))
        .layer(TraceLayer::new_for_http().make_span_with(|req: &Request| {
            let id = req.headers().get("x-request-id").and_then(|v| v.to_str().ok()).unwrap_or("-");
            tracing::info_span!("request", method = %req.method(), uri = %req.uri().path(), request_id = %id)
        }))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .with_state(state)
}

/// CORS for the configured origins; none configured, no CORS layer at all.
fn cors(config: &ServeConfig) -> Option<CorsLayer> {
    let origins: Vec<&str> = config
        .cors_origins
        .iter()
        .map(|o| o.trim())
        .filter(|o| !o.is_empty())
        .collect();
    if origins.is_empty() {
        return None;
    }
    let expose = [
        "location",
        "x-request-id",
        "x-twinpath-scale-min",
        "x-twinpath-scale-max",
        "idempotent-replayed",
    ]
    .map(axum::http::HeaderName::from_static);
    let base = CorsLayer::new()
        .allow_methods(tower_http::cors::Any)
        .allow_headers([
            header::AUTHORIZATION,
            header::CONTENT_TYPE,
            idempotency::IDEMPOTENCY_KEY,
        ])
        .expose_headers(expose);
    Some(if origins.contains(&"*") {
        base.allow_origin(AllowOrigin::any())
    } else {
        base.allow_origin(AllowOrigin::list(
            origins.iter().filter_map(|o| o.parse::<HeaderValue>().ok()),
        ))
    })
}

/// Reads (GET, and plans, which change nothing) are cut off after the request
/// timeout with 503 `timeout`. Writes are not: a write cut off mid-commit would
/// answer 503 for a change that was made. Their one slow step, building a new
/// site's twin, is bounded in its handler before anything is committed.
async fn timeout_reads(State(state): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let read_only = req.method() == axum::http::Method::GET
        || req
            .extensions()
            .get::<MatchedPath>()
            .is_some_and(|p| p.as_str().ends_with("/plans"));
    if !read_only {
        return next.run(req).await;
    }
    match tokio::time::timeout(state.config.request_timeout(), next.run(req)).await {
        Ok(response) => response,
        Err(_) => ApiError::for_status(StatusCode::SERVICE_UNAVAILABLE).into_response(),
    }
}

/// Runs a blocking job that commits nothing, bounded by the request timeout.
pub async fn bounded<T: Send + 'static>(
    state: &AppState,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    tokio::time::timeout(state.config.request_timeout(), blocking(f))
        .await
        .map_err(|_| ApiError::for_status(StatusCode::SERVICE_UNAVAILABLE))?
}

/// `/v1/*` needs `Authorization: Bearer <key>` when keys are configured; keys
/// are compared in constant time and never logged.
async fn require_key(
    State(state): State<Arc<AppState>>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let keys = state.config.keys();
    if keys.is_empty() {
        return Ok(next.run(req).await);
    }
    // The scheme is case-insensitive (RFC 9110 §11.1).
    let given = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split_once(' '))
        .filter(|(scheme, _)| scheme.eq_ignore_ascii_case("bearer"))
        .map(|(_, key)| key.trim());
    let Some(given) = given else {
        return Err(ApiError::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "this server needs `Authorization: Bearer <key>`",
        ));
    };
    // Every key is compared, so the time taken does not say which one matched.
    let ok = keys.iter().fold(subtle::Choice::from(0), |acc, k| {
        acc | k.as_bytes().ct_eq(given.as_bytes())
    });
    if bool::from(ok) {
        Ok(next.run(req).await)
    } else {
        Err(ApiError::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "the API key is not valid",
        ))
    }
}

/// Gives bare error statuses from layers (timeout, body limit) a problem body.
async fn problem_bodies(req: Request, next: Next) -> Response {
    let response = next.run(req).await;
    let status = response.status();
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if (status.is_client_error() || status.is_server_error()) && !is_problem {
        return ApiError::for_status(status).into_response();
    }
    response
}

/// Request count and latency per route and status.
async fn record_metrics(req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let method = req.method().to_string();
    let start = Instant::now();
    let response = next.run(req).await;
    let status = response.status().as_u16().to_string();
    let labels = [("method", method), ("route", route), ("status", status)];
    metrics::counter!("twinpath_http_requests_total", &labels).increment(1);
    metrics::histogram!("twinpath_http_request_duration_seconds", &labels[..2])
        .record(start.elapsed().as_secs_f64());
    response
}

/// Runs `f` on the blocking pool inside the current tracing span.
pub async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    let span = tracing::Span::current();
    Ok(tokio::task::spawn_blocking(move || span.in_scope(f)).await?)
}

/// Serves until SIGINT or SIGTERM, then finishes the requests in flight.
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    let listener = tokio::net::TcpListener::bind(config.bind).await?;
    tracing::info!(addr = %listener.local_addr()?, sensor = ?config.sensor, "twinpath listening");
    if config.keys().is_empty() {
        tracing::warn!(
            "no API keys configured (TWINPATH_API_KEYS): /v1 is open to anyone who can reach it"
        );
    }
    let started = Instant::now();
    let (state, recovery) = AppState::open(config, Arc::new(crate::clock::SystemClock))?;
    match (&state.config.data_dir, recovery) {
        (Some(dir), Some(r)) => tracing::info!(
            data_dir = %dir.display(), fsync = ?state.config.fsync, sessions = r.loaded,
            damaged = r.failed.len(), took_ms = started.elapsed().as_millis() as u64,
            "sessions read back from the data directory"),
        _ => tracing::warn!(
            "sessions live in memory only: a restart loses them (set --data-dir or TWINPATH_DATA_DIR to keep them)"
        ),
    }
    spawn_expiry(state.clone());
    spawn_flusher(state.clone());
    axum::serve(listener, app(state.clone()))
        .with_graceful_shutdown(shutdown_signal())
        .await?;
    // What the `interval` policy has not flushed yet reaches the disk now.
    state.store.flush();
    tracing::info!("shut down");
    Ok(())
}

/// Under the `interval` fsync policy, flushes the journals on a timer.
pub fn spawn_flusher(state: Arc<AppState>) {
    if state.store.fsync_policy() != Some(crate::journal::FsyncPolicy::Interval) {
        return;
    }
    let every = Duration::from_millis(state.config.fsync_interval_ms.max(1));
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(every);
        loop {
            tick.tick().await;
            let store = state.clone();
            let failed = tokio::task::spawn_blocking(move || store.store.flush())
                .await
                .unwrap_or(0);
            metrics::counter!("twinpath_journal_flush_failures_total").increment(failed as u64);
        }
    });
}

/// Drops idle sessions once a minute (or each idle period, if shorter).
pub fn spawn_expiry(state: Arc<AppState>) {
    let idle = state.config.session_idle();
    let every = idle.min(Duration::from_secs(60));
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(every);
        loop {
            tick.tick().await;
            let store = state.clone();
            let dropped = tokio::task::spawn_blocking(move || store.store.expire(idle))
                .await
                .unwrap_or(0);
            if dropped > 0 {
                tracing::info!(dropped, "expired idle sessions");
            }
        }
    });
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = terminate => {},
    }
    tracing::info!("shutdown signal received");
}
