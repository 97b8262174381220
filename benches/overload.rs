//! Overload run on loopback against the real binary: corner-to-corner plans
//! on the seeded 2000 × 2000, 1,000-obstacle site (uploaded as native JSON)
//! at 1, 8 and 64 clients, then work-zone plans at 8 clients while 8
//! large-site plans run. Clients honour `Retry-After` on 503 `overloaded`.
//! Reports goodput (answered plans per second), p50/p99 of the plans
//! answered, refusals, timeouts, the slowest answer of any kind and the
//! server's peak RSS (`VmHWM`). Bounded: six rows of `--seconds` (15 by
//! default) plus the last answers of each: under two minutes.
//!
//! `cargo bench --bench overload` (add `-- --seconds N` to change a row's length).

use std::time::{Duration, Instant};

use serde_json::{Value, json};

mod common;
mod server;

/// The server's request timeout, seconds.
const TIMEOUT_SECS: u64 = 30;

#[derive(Default)]
struct Tally {
    ok: Vec<Duration>,
    overloaded: usize,
    timeouts: usize,
    other: usize,
    slowest: Duration,
}

impl Tally {
    fn add(&mut self, other: Tally) {
        self.ok.extend(other.ok);
        self.overloaded += other.overloaded;
        self.timeouts += other.timeouts;
        self.other += other.other;
        self.slowest = self.slowest.max(other.slowest);
    }
}

/// `clients` loops posting `body` to `url` until `until`.
fn clients(
    client: &reqwest::Client,
    url: &str,
    body: &Value,
    clients: usize,
    until: Instant,
) -> Vec<tokio::task::JoinHandle<Tally>> {
    (0..clients)
        .map(|_| {
            let (client, url, body) = (client.clone(), url.to_string(), body.clone());
            tokio::spawn(async move {
                let mut t = Tally::default();
                while Instant::now() < until {
                    let start = Instant::now();
                    let r = client.post(&url).json(&body).send().await;
                    let took = start.elapsed();
                    t.slowest = t.slowest.max(took);
                    let Ok(r) = r else {
                        t.other += 1;
                        continue;
                    };
                    let status = r.status().as_u16();
                    let retry = r
                        .headers()
                        .get("retry-after")
                        .and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
                    let body: Value = r.json().await.unwrap_or(Value::Null);
                    match (status, body["code"].as_str()) {
                        (200, _) => t.ok.push(took),
                        (503, Some("overloaded")) => {
                            t.overloaded += 1;
                            tokio::time::sleep(Duration::from_secs(retry.unwrap_or(1))).await;
                        }
                        (503, Some("timeout")) => t.timeouts += 1,
                        _ => t.other += 1,
                    }
                }
                t
            })
        })
        .collect()
}

async fn gather(tasks: Vec<tokio::task::JoinHandle<Tally>>) -> Tally {
    let mut all = Tally::default();
    for t in tasks {
        all.add(t.await.unwrap());
    }
    all.ok.sort();
    all
}

fn row(name: &str, n: usize, t: &Tally, elapsed: Duration, rss: f64) {
    let pct = |p| {
        if t.ok.is_empty() {
            f64::NAN
        } else {
            server::pct(&t.ok, p)
        }
    };
    println!(
        "{name:<22} {n:>7} {:>6} {:>9.2} {:>10.0} {:>10.0} {:>10} {:>8} {:>10.1} {:>9.0}",
        t.ok.len(),
        t.ok.len() as f64 / elapsed.as_secs_f64(),
        pct(0.5),
        pct(0.99),
        t.overloaded,
        t.timeouts + t.other,
        t.slowest.as_secs_f64(),
        rss
    );
}

async fn session(client: &reqwest::Client, base: &str, body: Value) -> String {
    let id = server::create(client, base, &body).await;
    format!("{base}/v1/sessions/{id}/plans")
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let seconds = server::seconds(15.0);
    let timeout = TIMEOUT_SECS.to_string();
    // Refusals and timeouts are the point here: not worth a log line each.
    let server = server::Served::start(
        &["--queue-depth", "16", "--request-timeout-secs", &timeout],
        &[("RUST_LOG", "off")],
    )
    .await;
    let base = server.base.clone();
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(128)
        .build()
        .unwrap();
    let site = twinpath::formats::native::write(&common::big_site(1000));
    let upload = Instant::now();
    let large = session(
        &client,
        &base,
        json!({"site": site, "settings": {"influence_radius": 3.0}}),
    )
    .await;
    let upload = upload.elapsed();
    let (s, g) = common::corners();
    let corner = json!({"start": [s.x, s.y], "goal": [g.x, g.y]});
    println!(
        "overload: 2000 x 2000 cells, 1,000 obstacles (uploaded as native JSON in {:.1} s), \
         corner-to-corner MHA*; {seconds} s per row; --queue-depth 16, timeout {TIMEOUT_SECS} s; \
         client and server on the same 2 cores",
        upload.as_secs_f64()
    );
    println!(
        "{:<22} {:>7} {:>6} {:>9} {:>10} {:>10} {:>10} {:>8} {:>10} {:>9}",
        "request",
        "clients",
        "plans",
        "plans/s",
        "p50 ms",
        "p99 ms",
        "overloaded",
        "other",
        "slowest s",
        "peak MiB"
    );
    // One plan first, uncounted: the worker's scratch grows to the grid once.
    let warm = client.post(&large).json(&corner).send().await.unwrap();
    assert_eq!(warm.status(), 200, "the large-site plan is answered");
    // The single client runs again last: on a shared machine the pair
    // brackets how much the background moved during the run.
    for n in [1, 8, 64, 1] {
        let start = Instant::now();
        let until = start + Duration::from_secs_f64(seconds);
        let t = gather(clients(&client, &large, &corner, n, until)).await;
        row(
            "large-site plan",
            n,
            &t,
            start.elapsed(),
            server.peak_rss_mib(),
        );
    }
    let zone_site: Value =
        serde_json::from_str(include_str!("../fixtures/work-zone.site.json")).unwrap();
    let zone = session(&client, &base, json!({"site": zone_site})).await;
    let zone_plan = json!({"start": [7.8, 11.25], "goal": [11.86, 11.66]});
    let start = Instant::now();
    let until = start + Duration::from_secs_f64(seconds);
    let busy = clients(&client, &large, &corner, 8, until);
    let small = gather(clients(&client, &zone, &zone_plan, 8, until)).await;
    let elapsed = start.elapsed();
    let busy = gather(busy).await;
    row(
        "work-zone plan, busy",
        8,
        &small,
        elapsed,
        server.peak_rss_mib(),
    );
    row(
        "  beside: large-site",
        8,
        &busy,
        start.elapsed(),
        server.peak_rss_mib(),
    );
}
