//! The limits under load, against the real binary on loopback:
//!
//! - `/healthz` latency (a fresh connection per request) with no idle
//!   socket open (the peer), with 2,000 idle sockets open under the default
//!   connection cap, and with 2,000 idle sockets against a cap of 1,000 (every
//!   request evicts an idle socket to get in);
//! - `/healthz` latency while 1,000 uploads trickle their bodies and 1,000
//!   event streams are held open (each reopened whenever the server closes or
//!   refuses it), at the cap of a 1,024-file limit (`--max-connections 960`);
//! - the server's peak RSS (`VmHWM`) for the zip bomb: 10 × 256 MiB of zeros
//!   in a ~2.6 MB zip, and for 8 concurrent uploads of a maximal PNG map
//!   (2048 × 2048, the default `--max-cells`, 16-bit RGBA), against a small
//!   map upload as the peer.
//!
//! `cargo bench --bench limits` (`-- --only healthz` or `-- --only memory`
//! for one half). Prints lines; bounded in count.

use std::io::Write;
use std::time::{Duration, Instant};

use tokio::net::TcpStream;

mod server;

const IDLE: usize = 2_000;
const PROBES: usize = 500;

/// `PROBES` sequential `/healthz` requests, each on a new connection;
/// returns the sorted latencies.
async fn probe(base: &str) -> Vec<Duration> {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let mut latencies = Vec::with_capacity(PROBES);
    for _ in 0..PROBES {
        let t = Instant::now();
        let ok = client
            .get(format!("{base}/healthz"))
            .send()
            .await
            .is_ok_and(|r| r.status().is_success());
        assert!(ok, "/healthz answered");
        latencies.push(t.elapsed());
    }
    latencies.sort();
    latencies
}

async fn idle_sockets(base: &str, n: usize) -> Vec<TcpStream> {
    let addr = base.trim_start_matches("http://").to_string();
    let mut open = Vec::with_capacity(n);
    for _ in 0..n {
        open.push(TcpStream::connect(&addr).await.unwrap());
    }
    open
}

/// One attacker: an upload that announces a megabyte and sends a byte every
/// 100 ms, opened again whenever the server closes or refuses it, until
/// `stop`.
async fn trickle(addr: String, stop: tokio::sync::watch::Receiver<bool>) {
    use tokio::io::AsyncWriteExt;
    let head = "POST /v1/sessions HTTP/1.1\r\nhost: 127.0.0.1\r\ncontent-type: application/json\r\ncontent-length: 1000000\r\n\r\n{\"name\":\"";
    while !*stop.borrow() {
        let Ok(mut c) = TcpStream::connect(&addr).await else {
            tokio::time::sleep(Duration::from_millis(100)).await;
            continue;
        };
        if c.write_all(head.as_bytes()).await.is_ok() {
            while !*stop.borrow() && c.write_all(b"x").await.is_ok() {
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// One attacker: an event stream of session `id`, read and held, opened
/// again 200 ms after the server ends or refuses it, until `stop`.
async fn listen(addr: String, id: String, mut stop: tokio::sync::watch::Receiver<bool>) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let get = format!("GET /v1/sessions/{id}/events HTTP/1.1\r\nhost: 127.0.0.1\r\n\r\n");
    let mut buf = vec![0u8; 4096];
    while !*stop.borrow() {
        if let Ok(mut c) = TcpStream::connect(&addr).await
            && c.write_all(get.as_bytes()).await.is_ok()
        {
            loop {
                tokio::select! {
                    n = c.read(&mut buf) => if !matches!(n, Ok(n) if n > 0) { break },
                    _ = stop.changed() => return,
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// `/healthz` while `uploads` trickling uploads and `streams` event streams
/// (over 64 sessions, so the server's cap binds before any session's)
/// besiege a server started with `args`.
async fn besieged(label: &str, args: &[&str], uploads: usize, streams: usize) {
    let served = server::Served::start(args, &[]).await;
    let client = reqwest::Client::new();
    let mut ids = Vec::new();
    for _ in 0..64 {
        ids.push(served.session(&client, &serde_json::Value::Null).await);
    }
    let addr = served.base.trim_start_matches("http://").to_string();
    let (stop, stopped) = tokio::sync::watch::channel(false);
    let mut set = tokio::task::JoinSet::new();
    for _ in 0..uploads {
        set.spawn(trickle(addr.clone(), stopped.clone()));
    }
    for k in 0..streams {
        set.spawn(listen(
            addr.clone(),
            ids[k % ids.len()].clone(),
            stopped.clone(),
        ));
    }
    // Let the siege settle: every attacker connected, refused or cut once.
    tokio::time::sleep(Duration::from_secs(5)).await;
    let started = Instant::now();
    let lat = probe(&served.base).await;
    let metrics = client
        .get(format!("{}/metrics", served.base))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let read = |name: &str| -> f64 {
        metrics
            .lines()
            .filter(|l| l.starts_with(name))
            .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
            .sum()
    };
    println!(
        "healthz, {label}: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms ({PROBES} probes in {:.2} s); \
         streams open {}, uploads refused {}, bodies cut {}, connections evicted {}",
        server::pct(&lat, 0.5),
        server::pct(&lat, 0.99),
        server::pct(&lat, 1.0),
        started.elapsed().as_secs_f64(),
        read("twinpath_event_subscribers"),
        read("twinpath_uploads_refused_total"),
        read("twinpath_connections_timed_out_total{phase=\"body\"}"),
        read("twinpath_connections_evicted_total"),
    );
    let _ = stop.send(true);
    set.abort_all();
}

async fn healthz_rows() {
    for (label, idle, args) in [
        ("no idle socket (peer)", 0, &[][..]),
        ("2,000 idle sockets, default cap", IDLE, &[][..]),
        (
            "2,000 idle sockets, --max-connections 1000",
            IDLE,
            &["--max-connections", "1000"][..],
        ),
    ] {
        let served = server::Served::start(args, &[]).await;
        let held = idle_sockets(&served.base, idle).await;
        let started = Instant::now();
        let lat = probe(&served.base).await;
        println!(
            "healthz, {label}: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms ({PROBES} probes in {:.2} s)",
            server::pct(&lat, 0.5),
            server::pct(&lat, 0.99),
            server::pct(&lat, 1.0),
            started.elapsed().as_secs_f64()
        );
        drop(held);
    }
    let cap = ["--max-connections", "960"];
    besieged("--max-connections 960, no siege (peer)", &cap, 0, 0).await;
    besieged(
        "--max-connections 960, 1,000 trickling uploads and 1,000 event streams",
        &cap,
        1_000,
        1_000,
    )
    .await;
}

/// A zip of `files`, deflated.
fn zipped(files: &[(&str, &[u8])]) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut out);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(true);
        for (name, bytes) in files {
            zip.start_file(*name, options).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
    }
    out.into_inner()
}

async fn bomb_rows() {
    let yaml = b"image: z0.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n";
    let mut small = b"P5\n200 200\n255\n".to_vec();
    small.extend(std::iter::repeat_n(254u8, 200 * 200));
    let map = zipped(&[("map.yaml", yaml), ("z0.pgm", &small)]);
    let zeros = vec![0u8; 256 << 20];
    let names: Vec<String> = (0..10).map(|k| format!("z{k}.pgm")).collect();
    let mut files: Vec<(&str, &[u8])> = vec![("map.yaml", yaml)];
    files.extend(names.iter().map(|n| (n.as_str(), &zeros[..])));
    let bomb = zipped(&files);
    drop(zeros);
    let png = zipped(&[
        (
            "map.yaml",
            b"image: m.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
        ),
        ("m.png", &maximal_png()),
    ]);
    for (label, body, copies) in [
        ("a 200 × 200 map (peer)", map, 1),
        ("the zip bomb", bomb, 1),
        ("8 concurrent 2048² 16-bit RGBA PNG maps", png, 8),
    ] {
        let served = server::Served::start(&[], &[]).await;
        let before = served.peak_rss();
        let bytes = body.len();
        let statuses = uploads(&served, &body, copies).await;
        println!(
            "peak RSS, {label} ({bytes} bytes zipped): {statuses:?}, VmHWM {:.1} MB (at start {:.1} MB)",
            served.peak_rss() as f64 / 1e6,
            before as f64 / 1e6
        );
    }
}

/// `copies` uploads of `body` at once, each to a session of its own; their
/// statuses.
async fn uploads(served: &server::Served, body: &[u8], copies: usize) -> Vec<u16> {
    let client = reqwest::Client::new();
    let mut set = tokio::task::JoinSet::new();
    for _ in 0..copies {
        let id = served.session(&client, &serde_json::Value::Null).await;
        let put = client
            .put(format!("{}/v1/sessions/{id}/site", served.base))
            .header("content-type", "application/zip")
            .body(body.to_vec());
        set.spawn(async move { put.send().await.unwrap().status().as_u16() });
    }
    set.join_all().await
}

/// A 2048 × 2048 16-bit RGBA PNG of a floor plan: walls every 64 pixels with
/// doors in them, grey levels that vary, so the image is not one colour.
fn maximal_png() -> Vec<u8> {
    let n = 2048usize;
    let mut raw = Vec::with_capacity(n * n * 8);
    for y in 0..n {
        for x in 0..n {
            let wall = (x % 64 < 2 || y % 64 < 2) && (x + y) % 256 > 24;
            let v: u16 = if wall {
                0
            } else {
                65_535 - ((x ^ y) % 7) as u16
            };
            for _ in 0..3 {
                raw.extend_from_slice(&v.to_be_bytes());
            }
            raw.extend_from_slice(&u16::MAX.to_be_bytes());
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, n as u32, n as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&raw).unwrap();
    }
    out
}

#[tokio::main]
async fn main() {
    // The idle sockets are this process's files too.
    let limit = twinpath::server::nofile::raise();
    println!("open-file limit of the bench: {limit:?}");
    // `-- --only healthz` or `-- --only memory` runs one half.
    let only = server::arg("--only", String::new());
    if only.is_empty() || only == "healthz" {
        healthz_rows().await;
    }
    if only.is_empty() || only == "memory" {
        bomb_rows().await;
    }
}
