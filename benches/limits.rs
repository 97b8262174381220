//! The limits under load, against the real binary on loopback:
//!
//! - `/healthz` latency (a fresh connection per request) with no idle
//!   socket open (the peer), with 2,000 idle sockets open under the default
//!   connection cap, and with 2,000 idle sockets against a cap of 1,000 (every
//!   request evicts an idle socket to get in);
//! - the server's peak RSS (`VmHWM`) for the zip bomb: 10 × 256 MiB of zeros
//!   in a ~2.6 MB zip, and for 8 concurrent uploads of a maximal PNG map
//!   (2048 × 2048, the default `--max-cells`, 16-bit RGBA), against a small
//!   map upload as the peer.
//!
//! `cargo bench --bench limits`. Prints lines; bounded in count.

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
    healthz_rows().await;
    bomb_rows().await;
}
