//! What durability costs: observations per second through the real binary in
//! memory and with a data directory under the `always` and `interval` fsync
//! policies (same run, so the ratios hold on a noisy machine), and restart
//! time, `Store::open` replaying 1, 100 and 1,000 sessions of 1,000
//! observations each and one session of 100,000.
//!
//! `cargo bench --bench durability` (add `-- --seconds 5` to change the run
//! length of the throughput rows).

use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use twinpath::belief::Score;
use twinpath::store::clock::SystemClock;
use twinpath::store::disk::journal::FsyncPolicy;
use twinpath::store::{
    self, BackendOptions, Reading, Recovery, Session, Settings, Store, StoreOptions,
};

mod server;

fn bench_dir(name: &str) -> std::path::PathBuf {
    // Beside the build, on the machine's disk (not a tmpfs).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("bench-data")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn site() -> Value {
    serde_json::from_str(include_str!("../fixtures/cement.site.json")).unwrap()
}

/// Observations per second from `clients` clients, each on its own session.
async fn throughput(args: &[&str], clients: usize, seconds: f64) -> (f64, f64, f64) {
    let server = server::Served::start(args, &[]).await;
    let base = server.base.clone();
    let client = reqwest::Client::new();
    let mut urls = Vec::new();
    for _ in 0..clients {
        let id = server.session(&client, &site()).await;
        urls.push(format!("{base}/v1/sessions/{id}/observations"));
    }
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let tasks: Vec<_> = urls
        .into_iter()
        .map(|url| {
            let client = client.clone();
            tokio::spawn(async move {
                let mut lat = Vec::new();
                while Instant::now() < deadline && lat.len() < 100_000 {
                    let t = Instant::now();
                    let r = client
                        .post(&url)
                        .json(&json!({"scores": {"cement-1": 0.5, "welding-1": 0.25}}))
                        .send()
                        .await
                        .unwrap();
                    assert!(r.status().is_success());
                    lat.push(t.elapsed());
                }
                lat
            })
        })
        .collect();
    let lat = server::latencies(tasks).await;
    (
        lat.len() as f64 / start.elapsed().as_secs_f64(),
        server::pct(&lat, 0.5),
        server::pct(&lat, 0.99),
    )
}

/// A data directory of `sessions` sessions of `observations` each, written
/// through the store as the service writes it (but unflushed, to be quick).
fn populate(name: &str, sessions: usize, observations: usize) -> std::path::PathBuf {
    let dir = bench_dir(name);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let (store, _) = runtime.block_on(open(&dir, FsyncPolicy::Never));
    let site = twinpath::formats::native::from_value(site(), &Default::default()).unwrap();
    for _ in 0..sessions {
        let mut session = Session::new(None, Settings::default());
        session.set_site(site.clone(), store.now_ms());
        let (slot, _) = runtime.block_on(store.create(session, None)).unwrap();
        for k in 0..observations {
            let scores = [("cement-1", (k % 8) as f64 / 8.0), ("welding-1", 0.25)]
                .into_iter()
                .map(|(id, v)| (id.to_string(), Score::new(v).unwrap()))
                .collect();
            let reading = Reading::direct(scores, None, None);
            runtime
                .block_on(store.observe(&slot, reading, None))
                .unwrap();
        }
    }
    store.flush();
    dir
}

/// The store kept in `dir`, as the service opens it.
async fn open(dir: &std::path::Path, fsync: FsyncPolicy) -> (Store, Recovery) {
    let backend = BackendOptions::Disk {
        dir: dir.to_path_buf(),
        fsync,
        snapshot_every: 10_000,
    };
    store::open(StoreOptions::new(backend), Arc::new(SystemClock))
        .await
        .unwrap()
}

fn restart(dir: &std::path::Path, runs: usize) -> (f64, usize) {
    let mut times = Vec::new();
    let mut loaded = 0;
    let runtime = tokio::runtime::Runtime::new().unwrap();
    for _ in 0..runs {
        let t = Instant::now();
        let (store, recovery) = runtime.block_on(open(dir, FsyncPolicy::Always));
        times.push(t.elapsed().as_secs_f64() * 1e3);
        loaded = recovery.loaded;
        assert!(recovery.failed.is_empty());
        drop(store);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], loaded)
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let seconds = server::seconds(3.0);
    println!(
        "durability: observations on the cement fixture, client and server on the same 2 cores, {seconds} s per row"
    );
    println!(
        "{:<22} {:>7} {:>11} {:>9} {:>9} {:>9}",
        "store", "clients", "obs per s", "p50 ms", "p99 ms", "vs memory"
    );
    let restart_only = std::env::args().any(|a| a == "--restart-only");
    for clients in [1, 8].into_iter().filter(|_| !restart_only) {
        let mut memory = 0.0;
        for (name, dir) in [
            ("memory", None),
            ("data dir, always", Some("always")),
            ("data dir, interval", Some("interval")),
        ] {
            let path;
            let mut args: Vec<&str> = Vec::new();
            if let Some(policy) = dir {
                path = bench_dir(&format!("throughput-{policy}-{clients}"));
                args.extend(["--data-dir", path.to_str().unwrap(), "--fsync", policy]);
            }
            let (rate, p50, p99) = throughput(&args, clients, seconds).await;
            if dir.is_none() {
                memory = rate;
            }
            println!(
                "{name:<22} {clients:>7} {rate:>11.0} {p50:>9.2} {p99:>9.2} {:>8.2}x",
                rate / memory
            );
        }
    }
    println!();
    println!(
        "restart: Store::open replaying a data directory (median of 3; snapshot every 10,000 records)"
    );
    println!("{:<34} {:>12} {:>10}", "data", "restart ms", "sessions");
    for (sessions, observations) in restart_cases() {
        let dir = populate(
            &format!("restart-{sessions}x{observations}"),
            sessions,
            observations,
        );
        let (ms, loaded) = restart(&dir, 3);
        assert_eq!(loaded, sessions);
        println!(
            "{:<34} {ms:>12.1} {loaded:>10}",
            format!("{sessions} x {observations} observations")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// `--restart-only` skips the throughput rows.
fn restart_cases() -> [(usize, usize); 4] {
    [(1, 1_000), (100, 1_000), (1_000, 1_000), (1, 100_000)]
}
