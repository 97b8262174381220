//! Connections: the accept loop, each connection's time limits (headers,
//! body, keep-alive idle) and the cap on open connections.
//!
//! `axum::serve` exposes none of these, so connections are served here with
//! hyper's HTTP/1.1 connection builder (the only protocol twinpath has ever
//! spoken: axum's default features build HTTP/1 alone). hyper's own
//! `header_read_timeout` is not used: its timer also runs while a kept-alive
//! connection waits for its next request, so it cannot tell "slow headers"
//! (10 s) from "idle between requests" (60 s). Instead each connection has a
//! [`Watch`] that its socket and its request body report to, and a watchdog
//! beside hyper that closes the connection when the deadline of its phase
//! passes.
//!
//! At the cap a new connection evicts the connection that has been quiet the
//! longest *between* requests (idle, or still sending its headers), so idle
//! sockets can never lock out a client that has something to ask, such as a
//! health check. Only when every open connection is busy with a request is a
//! new one refused (closed at once).
//!
//! An answer whose body is still being written (a large image, an event
//! stream that lasts hours) keeps its connection busy: it is never evicted,
//! and is closed only when no byte of it has left for the keep-alive time (a
//! client that stopped reading), so an event stream lives as long as its
//! heartbeats flow.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::Router;
use axum::body::{Body, Bytes, HttpBody};
use hyper::body::{Frame, Incoming, SizeHint};
use hyper_util::rt::TokioIo;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, watch};
use tokio::time::Instant;
use tower::ServiceExt;

use crate::metric;

/// The time limits of one connection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// From a connection's opening, or a request's first byte, to the end of
    /// its headers.
    pub header: Duration,
    /// From the end of a request's headers to the end of its body (a total,
    /// not a gap between reads: a trickle of bytes does not extend it).
    pub body: Duration,
    /// How long a kept-alive connection may wait for its next request.
    pub idle: Duration,
    /// Slowest a request's body may arrive, bytes a second on average
    /// after the first [`BODY_GRACE`]; 0 for no minimum. A body below it
    /// is cut off (as Apache's `mod_reqtimeout` `MinRate` does), so a
    /// trickle cannot hold a place for the whole body timeout.
    pub min_body_rate: f64,
}

/// How long a body may take before its rate is judged: a client's first
/// bytes may wait on a slow start (TCP, TLS at a proxy, a tablet waking).
pub const BODY_GRACE: Duration = Duration::from_secs(2);

/// Everything that bounds the connections of one server.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The time limits of each connection.
    pub timeouts: Timeouts,
    /// Most connections open at once (at least 1).
    pub max_connections: usize,
    /// Most requests whose bodies are arriving at once (at least 1): one
    /// more is answered 503 `overloaded` before its body is read. Well
    /// below the connection cap, so uploads (and event streams, capped in
    /// the same way by the API) can never take every place and short
    /// requests such as `/healthz` always get in.
    pub max_uploads: usize,
}

impl Limits {
    /// The default [`Limits::max_uploads`] and event-stream cap under a
    /// connection cap of `max_connections`: a quarter each, so half the
    /// places are always left to short requests.
    pub fn quarter(max_connections: usize) -> usize {
        (max_connections / 4).max(1)
    }
}

/// Where a connection is in its request cycle; each phase has its own clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Between requests: no byte of the next one has arrived.
    Idle,
    /// Opening, or a request's headers are arriving.
    Head,
    /// The headers are in; the body is arriving.
    Body,
    /// A handler has the request (bounded by the request timeout instead).
    Handling,
    /// The answer's body is being written; its clock restarts with every
    /// byte that leaves.
    Answering,
}

impl Phase {
    fn label(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Head => "header",
            Phase::Body => "body",
            Phase::Handling => "handling",
            Phase::Answering => "answering",
        }
    }
}

struct Clock {
    phase: Phase,
    since: Instant,
    /// Bytes of the request body received since the phase began.
    received: u64,
}

/// One connection as its watchdog and the cap see it.
struct Watch {
    clock: Mutex<Clock>,
    /// Wakes the watchdog when a deadline may have moved earlier, or the
    /// connection was evicted.
    changed: Notify,
    evicted: AtomicBool,
}

impl Watch {
    fn new() -> Watch {
        Watch {
            clock: Mutex::new(Clock {
                phase: Phase::Head,
                since: Instant::now(),
                received: 0,
            }),
            changed: Notify::new(),
            evicted: AtomicBool::new(false),
        }
    }

    fn clock(&self) -> std::sync::MutexGuard<'_, Clock> {
        self.clock.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Moves to `to` (only from `from`, when given), restarting its clock.
    fn enter(&self, from: Option<Phase>, to: Phase) {
        let mut clock = self.clock();
        if from.is_none_or(|f| f == clock.phase) && clock.phase != to {
            clock.phase = to;
            clock.since = Instant::now();
            clock.received = 0;
            drop(clock);
            self.changed.notify_one();
        }
    }

    /// Bytes arrived: the first byte of a request starts its header clock.
    fn read(&self) {
        self.enter(Some(Phase::Idle), Phase::Head);
    }

    /// Bytes left: an answer still being taken up is not idleness.
    fn wrote(&self) {
        let mut clock = self.clock();
        if matches!(clock.phase, Phase::Idle | Phase::Answering) {
            clock.since = Instant::now();
        }
    }

    /// `n` bytes of the request body arrived: each byte buys the body
    /// `1 / min_body_rate` seconds more.
    fn received(&self, n: usize) {
        let mut clock = self.clock();
        if clock.phase == Phase::Body {
            clock.received += n as u64;
            drop(clock);
            // The deadline moved later: nothing to wake.
        }
    }

    /// When the current phase runs out, and which phase it is.
    fn deadline(&self, t: &Timeouts) -> Option<(Instant, Phase)> {
        let clock = self.clock();
        let limit = match clock.phase {
            Phase::Idle | Phase::Answering => t.idle,
            Phase::Head => t.header,
            Phase::Body if t.min_body_rate > 0.0 => {
                let earned = Duration::from_secs_f64(clock.received as f64 / t.min_body_rate);
                t.body.min(BODY_GRACE + earned)
            }
            Phase::Body => t.body,
            Phase::Handling => return None,
        };
        Some((clock.since + limit, clock.phase))
    }

    /// Since when the connection has been quiet between requests, if it is.
    fn quiet_since(&self) -> Option<Instant> {
        let clock = self.clock();
        matches!(clock.phase, Phase::Idle | Phase::Head).then_some(clock.since)
    }

    fn evict(&self) {
        self.evicted.store(true, Ordering::Relaxed);
        self.changed.notify_one();
    }
}

/// The open connections, for the cap.
struct Open {
    watches: Mutex<HashMap<u64, Arc<Watch>>>,
    next: AtomicU64,
    max: usize,
    /// Requests whose bodies are arriving, under [`Limits::max_uploads`].
    uploads: Arc<Slots>,
}

/// A count of places, taken and given back.
pub struct Slots {
    taken: std::sync::atomic::AtomicUsize,
    max: usize,
}

impl Slots {
    /// `max` places (at least 1).
    pub fn new(max: usize) -> Arc<Slots> {
        Arc::new(Slots {
            taken: std::sync::atomic::AtomicUsize::new(0),
            max: max.max(1),
        })
    }

    /// A place, when one is free; given back when the [`Slot`] drops.
    pub fn take(self: &Arc<Self>) -> Option<Slot> {
        self.taken
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < self.max).then_some(n + 1)
            })
            .ok()?;
        Some(Slot(self.clone()))
    }

    /// Places taken now.
    pub fn taken(&self) -> usize {
        self.taken.load(Ordering::SeqCst)
    }

    /// Places in all.
    pub fn max(&self) -> usize {
        self.max
    }
}

/// One place of [`Slots`], held until dropped.
pub struct Slot(Arc<Slots>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.taken.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Open {
    /// Room for one more connection: at the cap, the longest-quiet
    /// connection between requests is evicted for it; `None` when every
    /// connection is busy.
    fn admit(&self) -> Option<(u64, Arc<Watch>)> {
        let mut watches = self.watches.lock().unwrap_or_else(PoisonError::into_inner);
        if watches.len() >= self.max.max(1) {
            let victim = watches
                .iter()
                .filter_map(|(id, w)| w.quiet_since().map(|since| (since, *id)))
                .min()?
                .1;
            if let Some(w) = watches.remove(&victim) {
                w.evict();
            }
            metric::CONNECTIONS_EVICTED.get().increment(1);
        }
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let watch = Arc::new(Watch::new());
        watches.insert(id, watch.clone());
        metric::CONNECTIONS_OPEN.get().set(watches.len() as f64);
        Some((id, watch))
    }

    fn leave(&self, id: u64) {
        let mut watches = self.watches.lock().unwrap_or_else(PoisonError::into_inner);
        watches.remove(&id);
        metric::CONNECTIONS_OPEN.get().set(watches.len() as f64);
    }
}

/// Serves `app` on `listener` under `limits` until `shutdown` resolves;
/// then stops accepting, lets the requests in flight finish and closes
/// idle connections, and returns once every connection is closed.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    shutdown: impl Future<Output = ()>,
) {
    let open = Arc::new(Open {
        watches: Mutex::new(HashMap::new()),
        next: AtomicU64::new(0),
        max: limits.max_connections,
        uploads: Slots::new(limits.max_uploads),
    });
    let (stop, stopped) = watch::channel(false);
    let mut tasks = tokio::task::JoinSet::new();
    tokio::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            accepted = listener.accept() => accepted,
            () = &mut shutdown => break,
        };
        while tasks.try_join_next().is_some() {}
        let stream = match accepted {
            Ok((stream, _)) => stream,
            Err(e) => {
                accept_failed(e).await;
                continue;
            }
        };
        let Some((id, watch)) = open.admit() else {
            metric::CONNECTIONS_REFUSED.get().increment(1);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let (app, open, stopped) = (app.clone(), open.clone(), stopped.clone());
        tasks.spawn(async move {
            // Leaves the count however the task ends, a panic included, so
            // no connection holds a place under the cap for good.
            let uploads = open.uploads.clone();
            let _leave = Leave(open, id);
            connection(stream, app, watch, limits.timeouts, uploads, stopped).await;
        });
    }
    drop(listener);
    let _ = stop.send(true);
    while tasks.join_next().await.is_some() {}
}

/// A connection's place under the cap, given back when dropped.
struct Leave(Arc<Open>, u64);

impl Drop for Leave {
    fn drop(&mut self) {
        self.0.leave(self.1);
    }
}

/// An accept that failed is logged; out of file descriptors, the loop
/// pauses briefly rather than spin (the cap's headroom should prevent it).
async fn accept_failed(e: io::Error) {
    metric::ACCEPT_ERRORS.get().increment(1);
    let exhausted = matches!(e.raw_os_error(), Some(code) if code == EMFILE || code == ENFILE);
    tracing::warn!(error = %e, "accept failed");
    if exhausted {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

const EMFILE: i32 = 24;
const ENFILE: i32 = 23;

/// One connection: hyper serves it, and the watchdog closes it when its
/// phase's deadline passes, when it is evicted, or (gracefully) at shutdown.
async fn connection(
    stream: TcpStream,
    app: Router,
    watch: Arc<Watch>,
    timeouts: Timeouts,
    uploads: Arc<Slots>,
    mut stopped: watch::Receiver<bool>,
) {
    let io = TokioIo::new(Watched {
        inner: stream,
        watch: watch.clone(),
    });
    let reporter = watch.clone();
    let service = hyper::service::service_fn(move |req: hyper::Request<Incoming>| {
        let (app, watch, uploads) = (app.clone(), reporter.clone(), uploads.clone());
        async move {
            let (phase, slot) = if req.body().is_end_stream() {
                (Phase::Handling, None)
            } else {
                match uploads.take() {
                    Some(slot) => (Phase::Body, Some(slot)),
                    None => {
                        metric::UPLOADS_REFUSED.get().increment(1);
                        watch.enter(None, Phase::Answering);
                        let refused = too_many_uploads(uploads.max());
                        return Ok(refused.map(|inner| {
                            Reported::body(inner, &watch, Phase::Answering, Phase::Idle, None)
                        }));
                    }
                }
            };
            watch.enter(None, phase);
            let req =
                req.map(|inner| Reported::body(inner, &watch, Phase::Body, Phase::Handling, slot));
            let response = app.oneshot(req).await;
            watch.enter(None, Phase::Answering);
            response.map(|r| {
                r.map(|inner| Reported::body(inner, &watch, Phase::Answering, Phase::Idle, None))
            })
        }
    });
    let conn = hyper::server::conn::http1::Builder::new()
        .keep_alive(true)
        .serve_connection(io, service);
    tokio::pin!(conn);
    let mut draining = false;
    loop {
        let due = watch.deadline(&timeouts);
        tokio::select! {
            _ = conn.as_mut() => break,
            () = sleep_until(due.map(|(at, _)| at)) => {
                if let Some((at, phase)) = watch.deadline(&timeouts) && at <= Instant::now() {
                    metric::CONNECTIONS_TIMED_OUT.with([phase.label()]).increment(1);
                    break;
                }
            }
            () = watch.changed.notified() => {
                if watch.evicted.load(Ordering::Relaxed) {
                    break;
                }
            }
            _ = stopped.changed(), if !draining => {
                draining = true;
                conn.as_mut().graceful_shutdown();
            }
        }
    }
}

/// The answer to a request with a body while [`Limits::max_uploads`] bodies
/// are arriving: 503 `overloaded`, `Retry-After: 1`, and the connection
/// closed after it (its body is never read).
fn too_many_uploads(max: usize) -> axum::response::Response {
    use axum::response::IntoResponse;
    let mut refused = crate::api::error::ApiError::new(
        crate::api::code::Code::Overloaded,
        format!("the server is receiving its limit of {max} request bodies at once"),
    )
    .retry_after(1)
    .into_response();
    refused.headers_mut().insert(
        axum::http::header::CONNECTION,
        axum::http::HeaderValue::from_static("close"),
    );
    refused
}

async fn sleep_until(at: Option<Instant>) {
    match at {
        Some(at) => tokio::time::sleep_until(at).await,
        None => std::future::pending().await,
    }
}

/// A socket that tells its [`Watch`] when bytes pass.
struct Watched {
    inner: TcpStream,
    watch: Arc<Watch>,
}

impl AsyncRead for Watched {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let polled = Pin::new(&mut self.inner).poll_read(cx, buf);
        if buf.filled().len() > before {
            self.watch.read();
        }
        polled
    }
}

impl AsyncWrite for Watched {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.inner).poll_write(cx, buf);
        self.wrote(&polled);
        polled
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        self.wrote(&polled);
        polled
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}

impl Watched {
    fn wrote(&self, polled: &Poll<io::Result<usize>>) {
        if matches!(polled, Poll::Ready(Ok(n)) if *n > 0) {
            self.watch.wrote();
        }
    }
}

/// A body that moves its connection's [`Watch`] from phase `from` to `to`
/// once it has been read to the end (or put down unread): the end of a
/// request's body stops the body clock and gives back its upload [`Slot`],
/// the end of an answer's makes the connection idle.
struct Reported<B> {
    inner: B,
    watch: Arc<Watch>,
    from: Phase,
    to: Phase,
    slot: Option<Slot>,
}

impl<B> Reported<B> {
    fn body(inner: B, watch: &Arc<Watch>, from: Phase, to: Phase, slot: Option<Slot>) -> Body
    where
        B: HttpBody<Data = Bytes> + Send + Unpin + 'static,
        B::Error: Into<axum::BoxError>,
    {
        Body::new(Reported {
            inner,
            watch: watch.clone(),
            from,
            to,
            slot,
        })
    }

    fn done(&mut self) {
        self.slot = None;
        self.watch.enter(Some(self.from), self.to);
    }
}

impl<B: HttpBody<Data = Bytes> + Unpin> HttpBody for Reported<B> {
    type Data = Bytes;
    type Error = B::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, B::Error>>> {
        let polled = Pin::new(&mut self.inner).poll_frame(cx);
        if let Poll::Ready(Some(Ok(frame))) = &polled
            && let Some(data) = frame.data_ref()
            && self.from == Phase::Body
        {
            self.watch.received(data.len());
        }
        let ended = match &polled {
            Poll::Ready(None | Some(Err(_))) => true,
            Poll::Ready(Some(Ok(_))) => self.inner.is_end_stream(),
            Poll::Pending => false,
        };
        if ended {
            self.done();
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

impl<B> Drop for Reported<B> {
    fn drop(&mut self) {
        self.done();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `twinpath_connections_timed_out_total` is registered at start for
    /// the labels of the phases that have a deadline, and no other.
    #[test]
    fn the_metric_table_names_every_phase_with_a_deadline() {
        let second = Duration::from_secs(1);
        let timeouts = Timeouts {
            header: second,
            body: second,
            idle: second,
            min_body_rate: 0.0,
        };
        // A new phase fails to compile here until it is listed.
        let every = |p: Phase| match p {
            Phase::Idle | Phase::Head | Phase::Body | Phase::Handling | Phase::Answering => p,
        };
        let phases = [
            Phase::Idle,
            Phase::Head,
            Phase::Body,
            Phase::Handling,
            Phase::Answering,
        ];
        let with_deadline: Vec<&str> = phases
            .map(every)
            .into_iter()
            .filter(|&phase| {
                let watch = Watch::new();
                watch.clock().phase = phase;
                watch.deadline(&timeouts).is_some()
            })
            .map(Phase::label)
            .collect();
        assert_eq!(with_deadline, metric::TIMEOUT_PHASES);
    }
}
