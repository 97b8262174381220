//! Running the service: bind, read sessions back, serve until a signal,
//! and the timers beside it (idle expiry, journal flushes).

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::api::{AppState, app};

pub mod connections;
pub mod nofile;

use crate::config::ServeConfig;
use crate::store::nats::NatsOptions;
use crate::store::{BackendOptions, Recovery};

/// Serves until SIGINT or SIGTERM, then finishes the requests in flight.
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    config.check().map_err(anyhow::Error::msg)?;
    // Raised first: the connection cap, and the upload and event-stream caps
    // derived from it, are read from the limit in force.
    let nofile = nofile::raise();
    let listener = tokio::net::TcpListener::bind(config.bind).await?;
    let addr = listener.local_addr()?;
    tracing::info!(%addr, sensor = ?config.sensor, "twinpath listening");
    if config.keys().is_empty() {
        tracing::warn!(
            "no API keys configured (TWINPATH_API_KEYS): /v1 is open to anyone who can reach it"
        );
    }
    let started = Instant::now();
    let options = config.store_options();
    let (store, recovery) =
        crate::store::open(options.clone(), Arc::new(crate::store::clock::SystemClock)).await?;
    let state = AppState::with_store(config, store);
    match &options.backend {
        BackendOptions::Nats { options, .. } => follow(&state, options, recovery, started).await,
        BackendOptions::Disk { dir, fsync, .. } => tracing::info!(
            data_dir = %dir.display(), fsync = ?fsync, sessions = recovery.loaded,
            damaged = recovery.failed.len(), took_ms = started.elapsed().as_millis() as u64,
            "sessions read back from the data directory"),
        BackendOptions::Memory => tracing::warn!(
            "sessions live in memory only: a restart loses them (set --data-dir or TWINPATH_DATA_DIR to keep them)"
        ),
    }
    spawn_expiry(state.clone());
    spawn_flusher(state.clone());
    let limits = state.limits;
    tracing::info!(
        open_files = nofile,
        max_connections = limits.max_connections,
        max_uploads = limits.max_uploads,
        max_event_streams = state.streams.max(),
        min_upload_rate = limits.timeouts.min_body_rate,
        header_timeout_s = limits.timeouts.header.as_secs_f64(),
        body_timeout_s = limits.timeouts.body.as_secs_f64(),
        keep_alive_s = limits.timeouts.idle.as_secs_f64(),
        "connection limits"
    );
    tracing::info!(hosts = %state.hosts.describe(), "answering to these Host names (--allowed-hosts)");
    let base = base_url(addr);
    tracing::info!(viewer = %format!("{base}/"), docs = %format!("{base}/docs"), "ready: open the viewer, or the API reference");
    serve_on(listener, state.clone(), shutdown_signal()).await;
    // What the `interval` policy has not flushed yet reaches the disk now.
    state.store.flush();
    tracing::info!("shut down");
    Ok(())
}

/// The URL a browser on this machine reaches `addr` at: an address bound
/// to every interface (`0.0.0.0`, `::`) is reached as `localhost`.
fn base_url(addr: std::net::SocketAddr) -> String {
    match addr.ip() {
        ip if ip.is_unspecified() => format!("http://localhost:{}", addr.port()),
        std::net::IpAddr::V6(ip) => format!("http://[{ip}]:{}", addr.port()),
        ip => format!("http://{ip}:{}", addr.port()),
    }
}

/// Follows the replicated log whose snapshots `state`'s store has loaded
/// (for ever, in the background) and returns once the changes already in
/// it are applied: the replica then serves every session as the log has it.
async fn follow(
    state: &Arc<AppState>,
    options: &NatsOptions,
    recovery: Recovery,
    started: Instant,
) {
    let url = crate::store::nats::redacted(&options.url);
    let (ready, caught_up) = tokio::sync::oneshot::channel();
    let follower = state.clone();
    tokio::spawn(async move { follower.store.replica().follow(ready).await });
    let sharer = state.clone();
    let every = sharer.config.session_idle() / 4;
    tokio::spawn(async move { sharer.store.replica().share_with_replicas(every).await });
    let seq = caught_up.await.unwrap_or(0);
    tracing::info!(
        store = %url, snapshots = recovery.loaded, damaged = recovery.failed.len(),
        sessions = state.store.len(), seq, took_ms = started.elapsed().as_millis() as u64,
        "caught up with the replicated log (NATS JetStream); following it"
    );
}

/// Serves `state` on `listener` under its connection limits
/// ([`AppState::limits`]) until `shutdown` resolves, then finishes the
/// requests in flight (the journal flush is the caller's).
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    state: Arc<AppState>,
    shutdown: impl std::future::Future<Output = ()>,
) {
    let limits = state.limits;
    let closing = state.clone();
    let shutdown = async move {
        shutdown.await;
        // Event streams never end by themselves: the drain would wait on them.
        closing.closing.close();
    };
    connections::serve(listener, app(state), limits, shutdown).await;
}

/// Under the `interval` fsync policy, flushes the journals on a timer.
pub fn spawn_flusher(state: Arc<AppState>) {
    if !state.store.flushes_on_timer() {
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
            crate::metric::JOURNAL_FLUSH_FAILURES
                .get()
                .increment(failed as u64);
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

#[cfg(test)]
mod tests {
    use super::base_url;

    #[test]
    fn the_logged_urls_are_ones_a_local_browser_opens() {
        assert_eq!(
            base_url("127.0.0.1:8080".parse().unwrap()),
            "http://127.0.0.1:8080"
        );
        assert_eq!(
            base_url("0.0.0.0:8080".parse().unwrap()),
            "http://localhost:8080"
        );
        assert_eq!(
            base_url("[::]:9000".parse().unwrap()),
            "http://localhost:9000"
        );
        assert_eq!(base_url("[::1]:9000".parse().unwrap()), "http://[::1]:9000");
    }
}
