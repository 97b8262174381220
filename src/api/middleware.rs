//! The middleware stack, named and ordered in one place ([`apply`]), and
//! the middleware of twinpath's own: API keys, the read timeout, problem
//! bodies for bare statuses, request metrics, CORS.

use std::sync::Arc;
use std::time::Instant;

use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use subtle::ConstantTimeEq;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::trace::TraceLayer;

use super::AppState;
use super::browser;
use super::error::{ApiError, Code, PROBLEM_JSON};
use super::etag;
use super::idempotency;
use crate::config::ServeConfig;
use crate::metric;

/// `router` inside the whole stack, innermost first: session sequence
/// (`?min_seq=`, `X-Twinpath-Seq`) → body limit → timeout of reads → panics
/// → `Host` and `Origin` ([`browser::guard`]) → problem bodies (outside panics, so a panic's answer names its
/// `instance` too) → metrics (outside the three, so timeouts and panics are
/// counted) → gzip → entity tags (outside gzip, which makes a tag weak; a
/// 304 drops the body before it is compressed) → CORS → `nosniff` → trace →
/// request id.
pub fn apply(router: Router<Arc<AppState>>, state: &Arc<AppState>) -> Router<Arc<AppState>> {
    router
        .layer(middleware::from_fn_with_state(state.clone(), session_sequence))
        .layer(axum::extract::DefaultBodyLimit::max(state.config.max_body_bytes))
        .layer(middleware::from_fn_with_state(state.clone(), timeout_reads))
        .layer(CatchPanicLayer::custom(|_| ApiError::internal("a handler panicked").into_response()))
        .layer(middleware::from_fn_with_state(state.clone(), browser::guard))
        .layer(middleware::from_fn(problem_bodies))
        .layer(middleware::from_fn(record_metrics))
        .layer(CompressionLayer::new())
        .layer(middleware::from_fn(etag::revalidate))
        .layer(tower::util::option_layer(cors(&state.config)))
        // No answer is ever read as another type than it says: a JSON
        // answer echoing a client's text must not run as a page.
        .layer(SetResponseHeaderLayer::overriding(
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ))
        .layer(TraceLayer::new_for_http().make_span_with(|req: &Request| {
            let id = req.headers().get("x-request-id").and_then(|v| v.to_str().ok()).unwrap_or("-");
            tracing::info_span!("request", method = %req.method(), uri = %req.uri().path(), request_id = %id)
        }))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
}

/// The key check of every path under `/v1`, matched or not: a layer on the
/// whole router (not a `route_layer` on the `/v1` routes, which unmatched
/// paths and methods would skip), so without a key an unknown `/v1` route or
/// method is 401, never a 404 or 405 that tells what exists.
pub fn require_keys(router: Router<Arc<AppState>>, state: &Arc<AppState>) -> Router<Arc<AppState>> {
    router.layer(middleware::from_fn_with_state(state.clone(), require_key))
}

/// Whether `path` is under `/v1`, where keys are needed.
fn guarded(path: &str) -> bool {
    path == "/v1" || path.starts_with("/v1/")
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
        "link",
        "x-twinpath-seq",
        "x-twinpath-stale-seconds",
        "retry-after",
    ]
    .map(axum::http::HeaderName::from_static);
    let base = CorsLayer::new()
        .allow_methods(tower_http::cors::Any)
        .allow_headers([
            header::AUTHORIZATION,
            header::CONTENT_TYPE,
            idempotency::IDEMPOTENCY_KEY,
            // A dashboard on another origin resumes its event stream with it.
            axum::http::HeaderName::from_static("last-event-id"),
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

/// `/v1/*` needs `Authorization: Bearer <key>` when keys are configured; keys
/// are compared in constant time and never logged.
async fn require_key(
    State(state): State<Arc<AppState>>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let keys = state.config.keys();
    if keys.is_empty() || !guarded(req.uri().path()) {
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
            Code::Unauthorized,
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
            Code::Unauthorized,
            "the API key is not valid",
        ))
    }
}

/// The answer header naming the session's sequence.
pub const SEQ: &str = "x-twinpath-seq";
/// The answer header saying how stale a read may be while the replicated
/// log is out of reach.
pub const STALE: &str = "x-twinpath-stale-seconds";

/// The session a path under `/v1/sessions/{id}` names.
fn session_of(path: &str) -> Option<&str> {
    let rest = path.strip_prefix("/v1/sessions/")?;
    let id = rest.split('/').next()?;
    (!id.is_empty()).then_some(id)
}

/// `?min_seq=` taken out of `req`'s query (the handlers never see it): the
/// sequence, if it was there; 400 `malformed_query` when it is not a number.
fn take_min_seq(req: &mut Request) -> Result<Option<u64>, ApiError> {
    let Some(query) = req.uri().query() else {
        return Ok(None);
    };
    let (mut min_seq, mut rest) = (None, Vec::new());
    for pair in query.split('&') {
        match pair.strip_prefix("min_seq=") {
            Some(v) => {
                let n = v.parse::<u64>().map_err(|_| {
                    ApiError::new(
                        Code::MalformedQuery,
                        format!("`min_seq` must be a sequence number, got `{v}`"),
                    )
                })?;
                min_seq = Some(n);
            }
            None => rest.push(pair),
        }
    }
    if min_seq.is_some() {
        let path = req.uri().path();
        let uri = match rest.is_empty() {
            true => path.to_string(),
            false => format!("{path}?{}", rest.join("&")),
        };
        *req.uri_mut() = uri
            .parse()
            .map_err(|_| ApiError::new(Code::MalformedQuery, "the query cannot be read"))?;
    }
    Ok(min_seq)
}

/// On a session's routes: a request with `?min_seq=N` waits (at most
/// `--min-seq-wait-ms`) until this replica has applied the session's change
/// `N`, else 409 `not_caught_up`; every answer names the session's
/// sequence in `X-Twinpath-Seq` (at least that of the change it made or
/// the state it read), and while the replicated log is out of reach (or
/// the session is behind it, a gap not filled yet) reads say for how long
/// in `X-Twinpath-Stale-Seconds`.
async fn session_sequence(
    State(state): State<Arc<AppState>>,
    mut req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let Some(id) = session_of(req.uri().path()).map(str::to_string) else {
        // A creation names its session in `Location`.
        let mut response = next.run(req).await;
        let created = response
            .headers()
            .get(header::LOCATION)
            .and_then(|l| session_of(l.to_str().ok()?))
            .and_then(|id| state.store.get(id));
        if let Some(slot) = created {
            response
                .headers_mut()
                .insert(SEQ, HeaderValue::from(slot.seq()));
        }
        return Ok(response);
    };
    if let Some(min_seq) = take_min_seq(&mut req)? {
        let store = &state.store;
        if !store
            .wait_for(&id, min_seq, state.config.min_seq_wait())
            .await
        {
            let at = store.get(&id).map_or(0, |s| s.seq());
            return Err(ApiError::new(
                Code::NotCaughtUp,
                format!(
                    "session `{id}` is at sequence {at} on this replica, not yet {min_seq}: \
                     retry, or read on the replica that answered the write"
                ),
            )
            .retry_after(1));
        }
    }
    let read = req.method() == axum::http::Method::GET;
    let mut response = next.run(req).await;
    let headers = response.headers_mut();
    let slot = state.store.get(&id);
    if let Some(slot) = &slot {
        headers.insert(SEQ, HeaderValue::from(slot.seq()));
    }
    let stale = match &slot {
        Some(slot) => state.store.stale_for_session(slot),
        None => state.store.stale_for(),
    };
    if let Some(stale) = stale.filter(|_| read) {
        headers.insert(STALE, HeaderValue::from(stale.as_secs()));
    }
    Ok(response)
}

/// Gives every error answer its problem body with `instance`, the request's
/// path: an [`ApiError`] is answered again with it, and a bare error status
/// from a layer (timeout, body limit) gets a problem body of its own. Each
/// error is logged here, once ([`ApiError::log`]).
async fn problem_bodies(req: Request, next: Next) -> Response {
    let path = req.uri().path().to_string();
    let response = next.run(req).await;
    let status = response.status();
    if let Some(error) = response.extensions().get::<ApiError>() {
        error.log();
        return error.respond(Some(&path));
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if (status.is_client_error() || status.is_server_error()) && !is_problem {
        let error = ApiError::for_status(status);
        error.log();
        return error.respond(Some(&path));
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
    metric::HTTP_REQUEST_DURATION
        .with([method.clone(), route.clone()])
        .record(start.elapsed().as_secs_f64());
    metric::HTTP_REQUESTS
        .with([method, route, status])
        .increment(1);
    response
}
