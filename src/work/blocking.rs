//! Blocking work off the async executor: journal writes (I/O, not CPU) and
//! the store's other short blocking steps run on tokio's blocking pool inside
//! the caller's tracing span, so their log lines keep the request id.
//! CPU-heavy work (site builds, searches, renders) runs on the work pool
//! instead ([`crate::work`]).

/// Runs `f` on the blocking pool inside the current tracing span and waits
/// for it. A panic in `f` resumes in the caller (where the service's
/// panic layer answers 500), exactly as if `f` had run inline.
pub async fn run<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let span = tracing::Span::current();
    match tokio::task::spawn_blocking(move || span.in_scope(f)).await {
        Ok(value) => value,
        Err(e) if e.is_panic() => std::panic::resume_unwind(e.into_panic()),
        // Blocking tasks are cancelled only when the runtime shuts down.
        Err(e) => panic!("blocking task cancelled: {e}"),
    }
}
