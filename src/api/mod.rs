//! The HTTP layer: the application state and the router.
//!
//! A thin translation of HTTP to store and core calls (see
//! `docs/architecture.md`): one file per resource, errors as problem+json
//! ([`error`]), the middleware stack in [`middleware`], the server and its
//! timers in [`server`]. CPU-heavy work (site builds, searches, renders)
//! runs on the work pool ([`crate::work`], through [`AppState::work`]);
//! journal writes on tokio's blocking pool ([`crate::work::blocking::run`]);
//! every change of state is one call into [`crate::store::Store`].

pub mod browser;
pub mod bundle;
pub mod code;
pub mod costmap;
pub mod docs;
pub mod error;
pub mod etag;
pub mod events;
pub mod extract;
pub mod idempotency;
pub mod middleware;
pub mod nav2;
pub mod observations;
pub mod ops;
pub mod page;
pub mod plans;
pub mod prompts;
pub mod sessions;
pub mod site;
pub mod viewer;

use std::sync::Arc;

use axum::Router;
use axum::http::StatusCode;
use axum::routing::{delete, get, post, put};
use metrics_exporter_prometheus::PrometheusHandle;

use crate::config::{SensorKind, ServeConfig};
use crate::sensor::{DangerSensor, Lexicon};
use crate::store::Store;
use crate::work::budget::Budget;
use crate::work::{Pool, Work};
use error::ApiError;

/// What every handler shares.
pub struct AppState {
    /// The settings the server started with.
    pub config: ServeConfig,
    /// Sessions: every read and write goes through it.
    pub store: Store,
    /// The embedded sensor.
    pub lexicon: Box<dyn DangerSensor>,
    /// The language-model sensor.
    pub llm: Box<dyn DangerSensor>,
    /// Renders `/metrics`.
    pub metrics: PrometheusHandle,
    /// The threads CPU-heavy work runs on.
    pub pool: Pool,
    /// The memory budget of renders in flight.
    pub budget: Budget,
    /// Ends open event streams at shutdown.
    pub closing: events::Closing,
    /// The `Host` names it answers to.
    pub hosts: browser::Hosts,
    /// The connection limits it is served under.
    pub limits: crate::server::connections::Limits,
    /// Event streams open over every session, under `--events-max-streams`.
    pub streams: Arc<crate::server::connections::Slots>,
}

impl AppState {
    /// State for `config` with an empty store in memory under its limits
    /// (its `data_dir` and `--store` are not read): for tests and embedding.
    pub fn new(config: ServeConfig) -> Arc<AppState> {
        let store = Store::with_clock(
            config.max_sessions,
            Arc::new(crate::store::clock::SystemClock),
            config.key_policy(),
        )
        .with_history_limits(config.history_limits())
        .with_event_limits(config.event_limits());
        AppState::with_store(config, store)
    }

    /// State for `config` around `store`, opened by [`crate::store::open`].
    pub fn with_store(config: ServeConfig, store: Store) -> Arc<AppState> {
        let limits = config.connection_limits(crate::server::nofile::current());
        Arc::new(AppState {
            streams: crate::server::connections::Slots::new(
                config.max_streams(limits.max_connections),
            ),
            limits,
            store,
            lexicon: Box::new(Lexicon),
            llm: crate::sensor::llm::sensor(config.llm()),
            metrics: crate::metric::handle(),
            pool: Pool::new(config.pool_limits()),
            budget: Budget::new(config.render_memory_bytes),
            closing: events::Closing::new(),
            hosts: browser::Hosts::new(&config.allowed_hosts, config.bind.ip()),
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

    /// Runs `f` on the work pool within `session`'s share of it and waits
    /// for its answer: 503 `overloaded` (nothing run) when the queue is
    /// full. Dropping the future cancels the job (a queued job is skipped, a
    /// running one sees [`Work::stop`] raised).
    pub async fn work<T: Send + 'static>(
        &self,
        session: Option<&str>,
        f: impl FnOnce(&mut Work<'_>) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        Ok(self.pool.submit(session, f)?.await)
    }

    /// [`AppState::work`] for a job that commits nothing, bounded by the
    /// request timeout: past it, 503 `timeout`, and the job is cancelled.
    pub async fn bounded<T: Send + 'static>(
        &self,
        session: Option<&str>,
        f: impl FnOnce(&mut Work<'_>) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        tokio::time::timeout(self.config.request_timeout(), self.work(session, f))
            .await
            .map_err(|_| ApiError::for_status(StatusCode::SERVICE_UNAVAILABLE))?
    }

    /// [`AppState::work`] for a render of an estimated `bytes`, run once
    /// the memory budget holds them (waiting up to half the request
    /// timeout, then 503 `overloaded`); they are held until the job ends.
    pub async fn render<T: Send + 'static>(
        &self,
        session: &str,
        bytes: u64,
        f: impl FnOnce(&mut Work<'_>) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let held = self
            .budget
            .reserve(bytes, self.config.budget_wait())
            .await?;
        self.work(Some(session), move |w| {
            let out = f(w);
            drop(held);
            out
        })
        .await
    }
}

/// The whole application: every route, inside the middleware stack.
pub fn app(state: Arc<AppState>) -> Router {
    let v1 = Router::new()
        .route("/sessions", post(sessions::create).get(sessions::list))
        .route(
            "/sessions/{id}",
            get(sessions::read).delete(sessions::remove),
        )
        .route("/sessions/{id}/site", put(site::upload).get(site::read))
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
        .route("/sessions/{id}/events", get(events::stream));
    let routes = Router::new()
        .route("/healthz", get(ops::healthz))
        .route("/openapi.yaml", get(ops::openapi))
        .route("/docs", get(docs::page))
        .route("/metrics", get(ops::metrics))
        .route("/", get(viewer::index))
        .route("/viewer/{name}", get(viewer::asset))
        .nest("/v1", v1)
        .fallback(|| async { ApiError::for_status(StatusCode::NOT_FOUND) })
        .method_not_allowed_fallback(|| async {
            ApiError::for_status(StatusCode::METHOD_NOT_ALLOWED)
        });
    let routes = middleware::require_keys(routes, &state);
    middleware::apply(routes, &state).with_state(state)
}
