//! A real `nats-server` with JetStream on a free port and a temporary store
//! directory, and replicas of the real binary in front of it: what the
//! replica tests and the replica bench run against.
//!
//! Nothing is skipped: without a `nats-server` on the `PATH` (or in
//! `/usr/sbin`, where Debian puts it) the caller panics with how to install it.

// The tests and the bench each use part of this module.
#![allow(dead_code)]

use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// The `nats-server` binary, or a panic saying how to install it.
pub fn nats_server_binary() -> PathBuf {
    let candidates = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/usr/local/bin")])
        .map(|d| d.join("nats-server"));
    candidates
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "nats-server is not installed: these tests run a real NATS JetStream server. \
             Install it with `apt-get install -y nats-server` (Debian's 2.9 has JetStream), \
             or put a nats-server 2.9+ binary on the PATH"
            )
        })
}

/// A free loopback port.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A `nats-server -js` with its store in a temporary directory; stopped and
/// its directory removed when dropped.
pub struct NatsServer {
    pub port: u16,
    dir: PathBuf,
    child: Option<Child>,
}

impl NatsServer {
    /// Starts one, waiting until it takes connections.
    pub fn start(name: &str) -> NatsServer {
        let dir = std::env::temp_dir().join(format!("twinpath-nats-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut server = NatsServer {
            port: free_port(),
            dir,
            child: None,
        };
        server.resume();
        server
    }

    /// `nats://127.0.0.1:<port>`.
    pub fn url(&self) -> String {
        format!("nats://127.0.0.1:{}", self.port)
    }

    /// Stops it (SIGTERM, as an operator or an orchestrator does: a single
    /// server flushes its file store on the way down; killed with SIGKILL it
    /// may lose the last writes it acknowledged, which a three-node cluster
    /// keeps).
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            // SAFETY: `kill` on a child's pid we still own (not yet waited on).
            // A paused server handles the SIGTERM once continued.
            unsafe {
                libc::kill(c.id() as i32, libc::SIGCONT);
                libc::kill(c.id() as i32, libc::SIGTERM);
            }
            let _ = c.wait();
        }
    }

    /// SIGSTOP: the server stops answering but its sockets stay open, as a
    /// network partition or a frozen machine looks to its clients. Returns
    /// once every thread of it is stopped (the signal is only queued when
    /// `kill` returns: a thread busy on another core runs on a moment).
    pub fn pause(&self) {
        self.signal(libc::SIGSTOP);
        let Some(pid) = self.child.as_ref().map(Child::id) else {
            return;
        };
        let stopped = || {
            std::fs::read_dir(format!("/proc/{pid}/task"))
                .into_iter()
                .flatten()
                .flatten()
                .all(|task| {
                    std::fs::read_to_string(task.path().join("stat"))
                        .ok()
                        .and_then(|stat| {
                            let state = stat.rsplit_once(')')?.1.trim_start().chars().next()?;
                            Some(state == 'T' || state == 't')
                        })
                        .unwrap_or(true)
                })
        };
        let started = Instant::now();
        while !stopped() {
            assert!(
                started.elapsed() < Duration::from_secs(5),
                "nats-server never stopped"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// SIGCONT after [`NatsServer::pause`].
    pub fn unpause(&self) {
        self.signal(libc::SIGCONT);
    }

    fn signal(&self, signal: i32) {
        if let Some(c) = &self.child {
            // SAFETY: `kill` on a child's pid we still own (not yet waited on).
            unsafe { libc::kill(c.id() as i32, signal) };
        }
    }

    /// Starts it again on the same port and store directory.
    pub fn resume(&mut self) {
        let log = std::fs::File::create(self.dir.join("server.log")).unwrap();
        let child = Command::new(nats_server_binary())
            .args([
                "-js",
                "-a",
                "127.0.0.1",
                "-p",
                &self.port.to_string(),
                "-sd",
            ])
            .arg(self.dir.join("store"))
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("nats-server starts");
        self.child = Some(child);
        wait_for_port(self.port, Duration::from_secs(10));
    }
}

impl Drop for NatsServer {
    fn drop(&mut self) {
        self.stop();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Three `nats-server -js` clustered on loopback (routes between them,
/// each with its own store directory and a monitoring port); stopped and
/// their directories removed when dropped.
pub struct NatsCluster {
    nodes: Vec<ClusterNode>,
    dir: PathBuf,
}

struct ClusterNode {
    port: u16,
    cluster_port: u16,
    monitor_port: u16,
    child: Option<Child>,
}

impl NatsCluster {
    /// Starts three nodes, waiting until each takes connections (JetStream
    /// elects its leaders after: a replica keeps trying until it has).
    pub fn start(name: &str) -> NatsCluster {
        let dir = std::env::temp_dir().join(format!(
            "twinpath-nats-cluster-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let nodes = (0..3)
            .map(|_| ClusterNode {
                port: free_port(),
                cluster_port: free_port(),
                monitor_port: free_port(),
                child: None,
            })
            .collect();
        let mut cluster = NatsCluster { nodes, dir };
        for i in 0..3 {
            cluster.restart(i);
        }
        cluster
    }

    /// The list `--store` takes: `nats://127.0.0.1:<port>,…`, every node.
    pub fn urls(&self) -> String {
        self.nodes
            .iter()
            .map(|n| format!("nats://127.0.0.1:{}", n.port))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Starts node `i` (again) on its ports and store directory.
    pub fn restart(&mut self, i: usize) {
        let routes = self
            .nodes
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, n)| format!("nats://127.0.0.1:{}", n.cluster_port))
            .collect::<Vec<_>>()
            .join(",");
        let node = &self.nodes[i];
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.dir.join(format!("n{i}.log")))
            .unwrap();
        let child = Command::new(nats_server_binary())
            .args(["-js", "-a", "127.0.0.1", "--name", &format!("n{i}")])
            .args(["-p", &node.port.to_string()])
            .args(["-m", &node.monitor_port.to_string()])
            .args(["--cluster_name", "twinpath"])
            .args([
                "--cluster",
                &format!("nats://127.0.0.1:{}", node.cluster_port),
            ])
            .args(["--routes", &routes])
            .arg("-sd")
            .arg(self.dir.join(format!("n{i}")))
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("nats-server starts");
        self.nodes[i].child = Some(child);
        wait_for_port(self.nodes[i].port, Duration::from_secs(10));
    }

    /// SIGKILL node `i`, and waits for it to go.
    pub fn kill(&mut self, i: usize) {
        if let Some(mut c) = self.nodes[i].child.take() {
            c.kill().unwrap();
            c.wait().unwrap();
        }
    }

    /// How many clients named `name` node `i` holds, from its monitoring
    /// endpoint (`/connz`); 0 when it does not answer.
    pub async fn clients_named(&self, client: &reqwest::Client, i: usize, name: &str) -> usize {
        let url = format!("http://127.0.0.1:{}/connz", self.nodes[i].monitor_port);
        let Ok(res) = client.get(url).send().await else {
            return 0;
        };
        let v: Value = res.json().await.unwrap_or_default();
        v["connections"]
            .as_array()
            .map_or(0, |cs| cs.iter().filter(|c| c["name"] == name).count())
    }
}

impl Drop for NatsCluster {
    fn drop(&mut self) {
        for i in 0..self.nodes.len() {
            self.kill(i);
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn wait_for_port(port: u16, within: Duration) {
    let started = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(started.elapsed() < within, "port {port} never opened");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The release binary serving sessions from the NATS at `url`; killed when
/// dropped.
pub struct Replica {
    pub port: u16,
    pub base: String,
    url: String,
    args: Vec<String>,
    log: PathBuf,
    child: Option<Child>,
}

impl Replica {
    /// Starts a replica on a free port with extra `args`; not yet healthy.
    pub fn spawn(url: &str, args: &[&str]) -> Replica {
        let port = free_port();
        let log = std::env::temp_dir().join(format!("twinpath-replica-{port}.log"));
        let mut r = Replica {
            port,
            base: format!("http://127.0.0.1:{port}"),
            url: url.to_string(),
            args: args.iter().map(|a| a.to_string()).collect(),
            log,
            child: None,
        };
        r.restart();
        r
    }

    /// Starts it again (after [`Replica::kill`]) on the same port.
    pub fn restart(&mut self) {
        let log = std::fs::File::create(&self.log).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_twinpath"))
            .args(["serve", "--bind", &format!("127.0.0.1:{}", self.port)])
            .args(["--store", &self.url, "--max-sessions", "10000"])
            .args(&self.args)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("the binary starts");
        self.child = Some(child);
    }

    /// SIGKILL, and waits for it to go.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            c.kill().unwrap();
            c.wait().unwrap();
        }
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    /// Its log so far (for a failing assertion's message).
    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits (up to `within`) until it answers `/healthz`: it has caught up
    /// with the log by then.
    pub async fn healthy(&self, client: &reqwest::Client, within: Duration) {
        assert!(
            until_healthy(client, &self.base, within).await,
            "replica {} never became healthy:\n{}",
            self.port,
            self.log()
        );
    }
}

impl Drop for Replica {
    fn drop(&mut self) {
        self.kill();
        let _ = std::fs::remove_file(&self.log);
    }
}

/// Asks the server at `base` for `/healthz` every 25 ms until it answers
/// with success (`true`) or `within` has passed (`false`).
pub async fn until_healthy(client: &reqwest::Client, base: &str, within: Duration) -> bool {
    let started = Instant::now();
    loop {
        let up = client
            .get(format!("{base}/healthz"))
            .send()
            .await
            .is_ok_and(|r| r.status().is_success());
        if up {
            return true;
        }
        if started.elapsed() >= within {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
}

/// A fixture site as JSON.
pub fn site(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
