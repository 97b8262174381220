//! A long history against the real binary on loopback.
//!
//! 1. Plan p50 on a session whose history holds 100,000 ageing observations
//!    against a session with no history, on the work-zone fixture, plans
//!    interleaved one by one so both see the same machine. With
//!    `TWINPATH_BASELINE_BIN=/path/to/an/older/twinpath` the same rows are
//!    measured on that binary too, in the same run.
//! 2. Resident memory of a server after 200 `Idempotency-Key`ed observations
//!    scoring every obstacle of a 10,000-obstacle site, with the default
//!    byte budget of keys and with none (keys hold references now: the two
//!    rows should match).
//!
//! `cargo bench --bench history` (`-- --seconds N` for the plan rows;
//! `-- --observations N` for the history length; `-- --no-memory` for the
//! plan rows alone). Bounded in time and count.

use std::time::{Duration, Instant};

use serde_json::{Value, json};

mod server;

/// Posts `n` ageing observations to session `id` from 8 clients: three
/// obstacles each, half-lives of 10 min, 1 h and 1 day in turn.
async fn fill(client: &reqwest::Client, base: &str, id: &str, n: usize) {
    let ids = ["ws-1", "wall-2", "wall-3", "wall-4", "wall-5", "wall-6"];
    let tasks: Vec<_> = (0..8)
        .map(|c| {
            let (client, url) = (
                client.clone(),
                format!("{base}/v1/sessions/{id}/observations"),
            );
            tokio::spawn(async move {
                for k in (c..n).step_by(8) {
                    let h = [600.0, 3600.0, 86_400.0][k % 3];
                    let scores: serde_json::Map<String, Value> = (0..3)
                        .map(|j| {
                            (
                                ids[(k + j) % ids.len()].to_string(),
                                json!((k % 11) as f64 / 10.0),
                            )
                        })
                        .collect();
                    let r = client
                        .post(&url)
                        .json(&json!({"scores": scores, "trust": 0.01, "half_life_s": h}))
                        .send()
                        .await
                        .unwrap();
                    assert!(r.status().is_success(), "{}", r.status());
                }
            })
        })
        .collect();
    for t in tasks {
        t.await.unwrap();
    }
}

/// Plans on each of `urls` in turn until `seconds` pass (at most 5,000
/// each); the sorted latencies of each.
async fn interleaved(
    client: &reqwest::Client,
    urls: &[String],
    seconds: f64,
) -> Vec<Vec<Duration>> {
    let plan = json!({"start": [7.8, 11.25], "goal": [11.86, 11.66]});
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let mut lat = vec![Vec::new(); urls.len()];
    while Instant::now() < deadline && lat[0].len() < 5_000 {
        for (url, l) in urls.iter().zip(&mut lat) {
            let t = Instant::now();
            let r = client.post(url).json(&plan).send().await.unwrap();
            assert!(r.status().is_success(), "{}", r.status());
            r.bytes().await.unwrap();
            l.push(t.elapsed());
        }
    }
    for l in &mut lat {
        l.sort();
    }
    lat
}

async fn plan_rows(bin: &str, label: &str, n: usize, seconds: f64) {
    let server = server::Served::start_bin(bin, &[], &[]).await;
    let (base, client) = (server.base.clone(), reqwest::Client::new());
    let site: Value =
        serde_json::from_str(include_str!("../fixtures/work-zone.site.json")).unwrap();
    let (empty, short, aged) = (
        server.session(&client, &site).await,
        server.session(&client, &site).await,
        server.session(&client, &site).await,
    );
    // Six ageing observations touch every obstacle the long history does:
    // the same ageing work per plan, none of the length.
    fill(&client, &base, &short, 6).await;
    let started = Instant::now();
    fill(&client, &base, &aged, n).await;
    let filled = started.elapsed();
    let urls = [empty, short, aged].map(|id| format!("{base}/v1/sessions/{id}/plans"));
    let lat = interleaved(&client, &urls, seconds).await;
    let p50: Vec<f64> = lat.iter().map(|l| server::pct(l, 0.5)).collect();
    println!(
        "{label:<10} {:>8} {:>12.3} {:>12.3} {:>12.3} {:>8.2}x {:>8.2}x {:>10.3} {:>10.3} {:>9.1}",
        lat[0].len(),
        p50[0],
        p50[1],
        p50[2],
        p50[2] / p50[0],
        p50[2] / p50[1],
        server::pct(&lat[0], 0.99),
        server::pct(&lat[2], 0.99),
        filled.as_secs_f64(),
    );
}

/// A square of 100 × 100 small crates, 10,000 obstacles.
fn crates() -> Value {
    let obstacles: Vec<Value> = (0..10_000)
        .map(|k| {
            let (x, y) = ((k % 100) as f64, (k / 100) as f64);
            json!({"id": format!("c{k}"), "family": "Crates", "kind": "solid",
                   "footprint": {"type": "Rectangle", "center": [1.0 + x * 0.8, 1.0 + y * 0.8], "size": [0.2, 0.2]}})
        })
        .collect();
    json!({"name": "crates", "resolution": 0.1, "robot_radius": 0.1, "obstacles": obstacles})
}

fn rss_mb(pid: u32, field: &str) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with(field))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

async fn memory_row(label: &str, args: &[&str]) {
    let server = server::Served::start(args, &[]).await;
    let (base, client) = (server.base.clone(), reqwest::Client::new());
    let id = server.session(&client, &crates()).await;
    let before = rss_mb(server.pid(), "VmRSS:");
    let url = format!("{base}/v1/sessions/{id}/observations");
    for k in 0..200 {
        let scores: serde_json::Map<String, Value> = (0..10_000)
            .map(|j| (format!("c{j}"), json!(((j + k) % 11) as f64 / 10.0)))
            .collect();
        let r = client
            .post(&url)
            .header("idempotency-key", format!("k{k}"))
            .json(&json!({"scores": scores, "trust": 0.01}))
            .send()
            .await
            .unwrap();
        assert!(r.status().is_success(), "{}", r.status());
        r.bytes().await.unwrap();
    }
    println!(
        "{label:<28} {before:>10.0} {:>10.0} {:>10.0}",
        rss_mb(server.pid(), "VmRSS:"),
        rss_mb(server.pid(), "VmHWM:")
    );
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let seconds = server::seconds(8.0);
    let n = server::arg("--observations", 100_000);
    println!(
        "history: plans on the work-zone fixture, a session with {n} ageing observations \
         against one with none, interleaved, {seconds} s; client and server on the same 2 cores"
    );
    println!(
        "{:<10} {:>8} {:>12} {:>12} {:>12} {:>9} {:>9} {:>10} {:>10} {:>9}",
        "binary",
        "plans",
        "p50 empty",
        "p50 6 aged",
        "p50 N aged",
        "N/empty",
        "N/6",
        "p99 empty",
        "p99 N aged",
        "fill s"
    );
    plan_rows(env!("CARGO_BIN_EXE_twinpath"), "this", n, seconds).await;
    if let Ok(bin) = std::env::var("TWINPATH_BASELINE_BIN") {
        plan_rows(&bin, "baseline", n, seconds).await;
    }
    if std::env::args().any(|a| a == "--no-memory") {
        return;
    }
    println!(
        "\nmemory: 200 keyed observations scoring all 10,000 obstacles of a 10,000-crate site (MB)"
    );
    println!(
        "{:<28} {:>10} {:>10} {:>10}",
        "limits", "site RSS", "after RSS", "peak"
    );
    memory_row("defaults", &[]).await;
    memory_row(
        "key bytes unbounded",
        &["--idempotency-max-bytes", "1000000000000"],
    )
    .await;
}
