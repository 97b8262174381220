//! The real binary on a free loopback port, for the HTTP benches: started
//! with the given flags, waited for until healthy, killed when dropped.

use std::process::{Child, Command, Stdio};
use std::time::Duration;

#[path = "../../tests/common/cluster.rs"]
pub mod cluster;

/// A running `twinpath serve`.
pub struct Served {
    child: Child,
    /// `http://127.0.0.1:PORT`.
    pub base: String,
}

impl Served {
    /// Starts `twinpath serve` with `args` and `envs` and waits until it
    /// answers `/healthz`.
    pub async fn start(args: &[&str], envs: &[(&str, &str)]) -> Served {
        Served::start_bin(env!("CARGO_BIN_EXE_twinpath"), args, envs).await
    }

    /// [`Served::start`] for the binary at `bin` (another build, as a peer).
    pub async fn start_bin(bin: &str, args: &[&str], envs: &[(&str, &str)]) -> Served {
        let port = cluster::free_port();
        let child = Command::new(bin)
            .args(["serve", "--bind", &format!("127.0.0.1:{port}")])
            .args(args)
            .env("RUST_LOG", "error")
            .envs(envs.iter().copied())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("the twinpath binary starts");
        let served = Served {
            child,
            base: format!("http://127.0.0.1:{port}"),
        };
        let client = reqwest::Client::new();
        let up = cluster::until_healthy(&client, &served.base, Duration::from_secs(5)).await;
        assert!(up, "the server did not come up");
        served
    }
}

impl Served {
    /// Creates a session holding `site` through `client`; its id.
    #[allow(dead_code)] // Not every bench creates sessions this way.
    pub async fn session(&self, client: &reqwest::Client, site: &serde_json::Value) -> String {
        session(client, &self.base, site).await
    }

    /// The server's process id (for its memory in `/proc`).
    #[allow(dead_code)] // Read by some benches only.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The server's peak resident memory so far (`VmHWM`), bytes.
    #[allow(dead_code)] // not every bench measures memory
    pub fn peak_rss(&self) -> u64 {
        peak_rss(self.child.id())
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Creates a session from `body` on the server at `base` through `client`
/// (201, or panics); its id.
#[allow(dead_code)] // Not every bench creates sessions.
pub async fn create(client: &reqwest::Client, base: &str, body: &serde_json::Value) -> String {
    let res = client
        .post(format!("{base}/v1/sessions"))
        .json(body)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 201, "the session is created");
    let created: serde_json::Value = res.json().await.unwrap();
    created["id"].as_str().expect("a session").to_string()
}

/// [`create`] for a session holding `site`.
#[allow(dead_code)] // Not every bench creates sessions.
pub async fn session(client: &reqwest::Client, base: &str, site: &serde_json::Value) -> String {
    create(client, base, &serde_json::json!({"site": site})).await
}

/// The peak resident memory so far (`VmHWM`) of process `pid`, bytes.
#[allow(dead_code)] // not every bench measures memory
pub fn peak_rss(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("/proc/PID/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .expect("VmHWM in kB")
        * 1024
}

/// The value after `--name` on the command line, else `default`.
#[allow(dead_code)] // not every bench takes arguments
pub fn arg<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::args()
        .skip_while(|a| a != name)
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The run length of each row: `-- --seconds N`, else `default`.
#[allow(dead_code)] // not every bench has a run length
pub fn seconds(default: f64) -> f64 {
    arg("--seconds", default)
}

/// The latencies the `tasks` measured, all together, sorted.
#[allow(dead_code)] // not every bench runs clients in tasks
pub async fn latencies(tasks: Vec<tokio::task::JoinHandle<Vec<Duration>>>) -> Vec<Duration> {
    let mut lat = Vec::new();
    for t in tasks {
        lat.extend(t.await.unwrap());
    }
    lat.sort();
    lat
}

/// The `p` quantile of sorted latencies, milliseconds.
pub fn pct(sorted: &[Duration], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize].as_secs_f64() * 1e3
}

impl Served {
    /// The server's peak resident memory so far (`VmHWM`), MiB.
    #[allow(dead_code)] // Read by the overload bench, not by every bench.
    pub fn peak_rss_mib(&self) -> f64 {
        self.peak_rss() as f64 / (1024.0 * 1024.0)
    }
}
