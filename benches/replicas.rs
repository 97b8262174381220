//! What the replicated store costs and gives: observations per
//! second and latency through the real binary with the file journal, one
//! replica on NATS JetStream and three (same run, same machine, so the
//! ratios hold on a noisy one); the time a new replica takes to catch up
//! with 1,000 sessions of 1,000 observations, from the log alone and from
//! snapshots; and plans per second per replica, with what more replicas on
//! more machines would give (a projection, said as such).
//!
//! A real `nats-server -js` (file storage) on loopback, started here: install
//! it with `apt-get install -y nats-server`.
//!
//! `cargo bench --bench replicas` (`-- --seconds 5` changes the run length of
//! the throughput rows; `-- --sessions 100` sizes the catch-up down).

mod server;

use std::sync::Arc;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use serde_json::{Value, json};
use server::cluster::{NatsServer, Replica};
use twinpath::belief::Score;
use twinpath::store::clock::SystemClock;
use twinpath::store::nats::NatsOptions;
use twinpath::store::{self, BackendOptions, Reading, Session, Settings, StoreOptions};

fn cement() -> Value {
    serde_json::from_str(include_str!("../fixtures/cement.site.json")).unwrap()
}

/// One measured row: requests per second and latency percentiles, ms.
struct Row {
    rate: f64,
    p50: f64,
    p99: f64,
}

/// `clients` clients, client `c` posting `body` to `urls[c % urls.len()]`
/// for `seconds`.
async fn drive(urls: &[String], body: &Value, clients: usize, seconds: f64) -> Row {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(64)
        .build()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let tasks: Vec<_> = (0..clients)
        .map(|c| {
            let (client, url, body) = (client.clone(), urls[c % urls.len()].clone(), body.clone());
            tokio::spawn(async move {
                let mut lat = Vec::new();
                while Instant::now() < deadline && lat.len() < 200_000 {
                    let t = Instant::now();
                    let r = client.post(&url).json(&body).send().await.unwrap();
                    assert!(r.status().is_success(), "{}", r.status());
                    lat.push(t.elapsed());
                }
                lat
            })
        })
        .collect();
    let lat = server::latencies(tasks).await;
    Row {
        rate: lat.len() as f64 / start.elapsed().as_secs_f64(),
        p50: server::pct(&lat, 0.5),
        p99: server::pct(&lat, 0.99),
    }
}

/// Creates one session per client on `bases` (round robin; one for all
/// when `shared`); the observation URL each client posts to, on its replica.
async fn sessions(bases: &[String], clients: usize, shared: bool) -> Vec<String> {
    let client = reqwest::Client::new();
    let mut urls = Vec::new();
    let mut one = None;
    for c in 0..clients {
        let base = &bases[c % bases.len()];
        let id = match (&one, shared) {
            (Some(id), true) => String::clone(id),
            _ => server::session(&client, base, &cement()).await,
        };
        one.get_or_insert(id.clone());
        urls.push(format!("{base}/v1/sessions/{id}/observations"));
    }
    // Every replica has every session before the clock starts.
    tokio::time::sleep(Duration::from_millis(300)).await;
    urls
}

fn observation() -> Value {
    json!({"scores": {"cement-1": 0.5, "welding-1": 0.25}})
}

/// Writes `sessions` sessions of `observations` each into the log through
/// the store, as the service writes them (64 sessions at once).
async fn populate(url: &str, sessions: usize, observations: usize, snapshot_every: u64) {
    let options = NatsOptions {
        url: url.to_string(),
        replicas: 1,
        ..Default::default()
    };
    let backend = BackendOptions::Nats {
        options,
        snapshot_every,
    };
    let (store, _) = store::open(StoreOptions::new(backend), Arc::new(SystemClock))
        .await
        .unwrap();
    let store = Arc::new(store);
    let site = twinpath::formats::native::from_value(cement(), &Default::default()).unwrap();
    futures_util::stream::iter(0..sessions)
        .map(|_| {
            let (store, site) = (store.clone(), site.clone());
            async move {
                let mut session = Session::new(None, Settings::default());
                session.set_site(site, store.now_ms());
                let (slot, _) = store.create(session, None).await.unwrap();
                for k in 0..observations {
                    let scores = [("cement-1", (k % 8) as f64 / 8.0), ("welding-1", 0.25)]
                        .into_iter()
                        .map(|(id, v)| (id.to_string(), Score::new(v).unwrap()))
                        .collect();
                    store
                        .observe(&slot, Reading::direct(scores, None, None), None)
                        .await
                        .unwrap();
                }
            }
        })
        .buffer_unordered(64)
        .collect::<Vec<()>>()
        .await;
    // Snapshots are written in the background: let the last settle.
    tokio::time::sleep(Duration::from_secs(2)).await;
}

/// Seconds until a new replica on `url` is healthy (it answers only once
/// caught up), and its peak memory, MiB.
async fn catch_up(url: &str, runs: usize) -> (f64, f64) {
    let client = reqwest::Client::new();
    let mut times = Vec::new();
    let mut rss = 0.0;
    for _ in 0..runs {
        let t = Instant::now();
        let replica = Replica::spawn(url, &[]);
        replica.healthy(&client, Duration::from_secs(600)).await;
        times.push(t.elapsed().as_secs_f64());
        rss = server::peak_rss(replica.pid()) as f64 / (1024.0 * 1024.0);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], rss)
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let seconds = server::seconds(3.0);
    let clients = 8;
    println!(
        "replicas: observations on the cement fixture, {clients} clients each on its own session \
         unless said, nats-server, replicas and clients on the same 2 cores, {seconds} s per row"
    );
    println!(
        "{:<34} {:>11} {:>9} {:>9} {:>13}",
        "store", "obs per s", "p50 ms", "p99 ms", "vs journal"
    );
    let journal_dir =
        std::env::temp_dir().join(format!("twinpath-bench-journal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&journal_dir);
    let journal = {
        let served =
            server::Served::start(&["--data-dir", journal_dir.to_str().unwrap()], &[]).await;
        let urls = sessions(std::slice::from_ref(&served.base), clients, false).await;
        drive(&urls, &observation(), clients, seconds).await
    };
    let _ = std::fs::remove_dir_all(&journal_dir);
    let print = |name: &str, r: &Row| {
        println!(
            "{name:<34} {:>11.0} {:>9.2} {:>9.2} {:>12.2}x",
            r.rate,
            r.p50,
            r.p99,
            r.rate / journal.rate
        );
    };
    print("file journal (fsync always)", &journal);
    for (name, n, shared) in [
        ("NATS, 1 replica", 1, false),
        ("NATS, 3 replicas", 3, false),
        ("NATS, 3 replicas, one session", 3, true),
    ] {
        let nats = NatsServer::start(&format!("bench-{n}-{shared}"));
        let rs: Vec<Replica> = (0..n).map(|_| Replica::spawn(&nats.url(), &[])).collect();
        let client = reqwest::Client::new();
        for r in &rs {
            r.healthy(&client, Duration::from_secs(20)).await;
        }
        let bases: Vec<String> = rs.iter().map(|r| r.base.clone()).collect();
        let urls = sessions(&bases, clients, shared).await;
        print(name, &drive(&urls, &observation(), clients, seconds).await);
    }

    let sessions_n = server::arg("--sessions", 1_000);
    let observations = server::arg("--observations", 1_000);
    println!();
    println!(
        "catch-up: a new replica joining {sessions_n} sessions x {observations} observations \
         (until it answers /healthz: connected, snapshots loaded, the log after them applied)"
    );
    println!(
        "{:<34} {:>12} {:>13} {:>12}",
        "log", "populate s", "catch-up s", "peak MiB"
    );
    for (name, every) in [
        ("log only (no snapshot)", 10_000),
        ("snapshots every 250 changes", 250),
    ] {
        let nats = NatsServer::start(&format!("bench-catchup-{every}"));
        let t = Instant::now();
        populate(&nats.url(), sessions_n, observations, every).await;
        let populate_s = t.elapsed().as_secs_f64();
        let (s, rss) = catch_up(&nats.url(), 1).await;
        println!("{name:<34} {populate_s:>12.1} {s:>13.2} {rss:>12.0}");
    }

    println!();
    println!(
        "plans: the work-zone fixture, {clients} clients; a plan reads the replica's own state, so \
         replicas on separate machines add their rates (projection, not measured here: one machine)"
    );
    println!(
        "{:<34} {:>11} {:>9} {:>9}",
        "replicas", "plans per s", "p50 ms", "p99 ms"
    );
    let nats = NatsServer::start("bench-plans");
    let rs: Vec<Replica> = (0..3).map(|_| Replica::spawn(&nats.url(), &[])).collect();
    let client = reqwest::Client::new();
    for r in &rs {
        r.healthy(&client, Duration::from_secs(20)).await;
    }
    let site: Value =
        serde_json::from_str(include_str!("../fixtures/work-zone.site.json")).unwrap();
    let id = server::session(&client, &rs[0].base, &site).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let plan = json!({"start": [7.8, 11.25], "goal": [11.86, 11.66]});
    let url = |r: &Replica| format!("{}/v1/sessions/{id}/plans", r.base);
    let one = drive(&[url(&rs[0])], &plan, clients, seconds).await;
    println!(
        "{:<34} {:>11.0} {:>9.2} {:>9.2}",
        "1 (measured)", one.rate, one.p50, one.p99
    );
    let three = drive(
        &rs.iter().map(url).collect::<Vec<_>>(),
        &plan,
        clients,
        seconds,
    )
    .await;
    println!(
        "{:<34} {:>11.0} {:>9.2} {:>9.2}",
        "3 on these 2 cores (measured)", three.rate, three.p50, three.p99
    );
    for n in [2, 3, 5] {
        println!(
            "{:<34} {:>11.0}",
            format!("{n} on {n} machines (projected)"),
            one.rate * n as f64
        );
    }
}
