//! `GET /v1/sessions/{id}/events`: a session's changes as server-sent events
//! (WHATWG HTML Standard §9.2, `text/event-stream`), read from the session's
//! [`Events`](crate::store::Events).
//!
//! The stream opens with a comment and a `retry` hint, then sends one event
//! per committed change (`observation`, `retraction`, `site`, `deleted`),
//! each with an `id` a client sends back as `Last-Event-ID` to resume with no
//! gap; `reset` when the events after that id are no longer kept. A quiet
//! stream sends a heartbeat comment every `--events-heartbeat-secs`, which
//! also keeps its connection from being closed as idle
//! ([`super::connections`]). It ends after `deleted`, and when the server
//! shuts down (a client reconnects with its last id).

use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use tokio::sync::watch;

use super::AppState;
use super::error::{ApiError, Code};
use super::extract::SessionPath;
use crate::store::{Item, SubscribeError, Subscription};

/// The reconnection delay a stream suggests to `EventSource` clients.
pub const RETRY: Duration = Duration::from_secs(2);

/// Tells open event streams that the server is shutting down, so they end
/// and the graceful shutdown does not wait on them.
#[derive(Debug)]
pub struct Closing(watch::Sender<bool>);

impl Closing {
    /// Not closing.
    pub fn new() -> Closing {
        Closing(watch::Sender::new(false))
    }

    /// Ends every open stream.
    pub fn close(&self) {
        self.0.send_replace(true);
    }
}

impl Default for Closing {
    fn default() -> Closing {
        Closing::new()
    }
}

/// `GET .../events`, resuming after the `Last-Event-ID` header when given.
/// 503 `too_many_subscribers` (with `Retry-After`) when the session has its
/// limit of streams open.
pub async fn stream(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    // An empty id is no id (as `EventSource` sends none before its first);
    // one that is not ASCII is no id of ours, so it is read (lossily) as a
    // foreign one and gets the `reset`, never a silent resume at the newest.
    let last = headers
        .get("last-event-id")
        .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned())
        .filter(|v| !v.trim().is_empty());
    let last = last.as_deref();
    let heartbeat = state.config.heartbeat();
    // A client gone without closing is noticed at its next heartbeat.
    let retry = heartbeat.as_secs_f64().ceil().max(1.0) as u64;
    let place = state.streams.take().ok_or_else(|| {
        ApiError::new(
            Code::Overloaded,
            format!(
                "the server has its limit of {} event streams open (over every session); \
                 a place frees when a stream closes",
                state.streams.max()
            ),
        )
        .retry_after(retry)
    })?;
    let subscription = slot.events().subscribe(last).map_err(|e| match e {
        SubscribeError::Full(_) => ApiError::new(
            Code::TooManySubscribers,
            format!("{e}; a place frees when a stream closes"),
        )
        .retry_after(retry),
        SubscribeError::Gone => ApiError::unknown_session(slot.id()),
    })?;
    let open = Open {
        _place: place,
        subscription,
        closing: state.closing.0.subscribe(),
        greeted: false,
    };
    let events = futures_util::stream::unfold(open, step);
    let keep_alive = KeepAlive::new().interval(heartbeat).text("heartbeat");
    let mut response = Sse::new(events).keep_alive(keep_alive).into_response();
    // Proxies that buffer answers (nginx) pass this one through as it comes.
    response
        .headers_mut()
        .insert("x-accel-buffering", HeaderValue::from_static("no"));
    Ok(response)
}

/// One open stream.
struct Open {
    /// Its place under `--events-max-streams`, given back when it ends.
    _place: crate::server::connections::Slot,
    subscription: Subscription,
    closing: watch::Receiver<bool>,
    greeted: bool,
}

async fn step(mut open: Open) -> Option<(Result<Event, Infallible>, Open)> {
    if !open.greeted {
        // Sent at once, so the client knows the stream is live before any
        // change happens (it reads the state after this, missing nothing).
        open.greeted = true;
        let hello = Event::default().comment("twinpath events").retry(RETRY);
        return Some((Ok(hello), open));
    }
    let item = tokio::select! {
        item = open.subscription.next() => item?,
        _ = open.closing.wait_for(|closing| *closing) => return None,
    };
    let event = sse_event(&open.subscription, item);
    Some((Ok(event), open))
}

/// An item as the stream sends it.
fn sse_event(subscription: &Subscription, item: Item) -> Event {
    match item {
        Item::Event(e) => Event::default()
            .id(subscription.id_of(e.seq))
            .event(e.kind.as_str())
            .data(e.data.text()),
        Item::Reset { seq } => Event::default()
            .id(subscription.id_of(seq))
            .event("reset")
            .data(
                serde_json::json!({
                    "detail": "the events after the Last-Event-ID given are not kept (or it is not \
                               of this stream): read the session's state again",
                })
                .to_string(),
            ),
    }
}
