//! The real binary on a data directory: what it leaves there is its owner's
//! alone whatever the umask, a restart with fewer `--max-sessions` than it
//! holds says so and serves them all, and SIGTERM ends it cleanly.

use std::io::Read;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

mod common;

use common::{SESSION, SESSIONS, SITE, Server, free_port, healthy, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// `twinpath serve` on `dir` under umask 022 (through the shell, so the
/// umask is the binary's own), its log on a pipe.
fn start(dir: &Path, port: u16, extra: &str) -> Child {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "umask 022; exec \"$0\" serve --bind 127.0.0.1:{port} --data-dir \"$1\" {extra}"
        ))
        .arg(env!("CARGO_BIN_EXE_twinpath"))
        .arg(dir)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Sends SIGTERM and waits (bounded) for a clean exit; returns the log.
fn stop(mut child: Child) -> String {
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    for _ in 0..400 {
        if let Some(exit) = child.try_wait().unwrap() {
            assert!(exit.success(), "SIGTERM ends the server cleanly: {exit}");
            let mut log = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut log)
                .unwrap();
            return log;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    let _ = child.kill();
    panic!("the server did not stop within 10 s of SIGTERM");
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("twinpath-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn site() -> Value {
    json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [2, 2]}, "obstacles": []})
}

async fn create(s: &Server) -> (StatusCode, Value) {
    s.post(SESSIONS, SESSIONS, json!({"site": site()})).await
}

/// The real binary on `dir` (see [`start`]) once healthy, and a client for it.
async fn started(dir: &Path, extra: &str) -> (Child, Server) {
    let port = free_port();
    let s = Server::at(format!("http://127.0.0.1:{port}"));
    let child = start(dir, port, extra);
    healthy(&s.client, &s.base).await;
    (child, s)
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o777
}

#[tokio::test]
async fn under_umask_022_the_data_directory_is_0700_and_its_files_0600() {
    let dir = scratch("modes");
    // A snapshot after every record, so snapshots are written too.
    let (server, s) = started(&dir, "--snapshot-every 1").await;
    let (status, session) = create(&s).await;
    assert_eq!(status, StatusCode::CREATED);
    let id = session["id"].as_str().unwrap();
    let (status, _, _) = s
        .send(Method::PUT, SITE, &route(id, "/site"), Some(site()))
        .await;
    assert!(status.is_success(), "{status}");
    stop(server);

    let mut seen = (0, 0);
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        assert_eq!(mode(&d), 0o700, "{}", d.display());
        seen.0 += 1;
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                assert_eq!(mode(&path), 0o600, "{}", path.display());
                seen.1 += 1;
            }
        }
    }
    assert!(
        seen.0 >= 3 && seen.1 >= 2,
        "directories and files: {seen:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[tokio::test]
async fn a_restart_under_fewer_max_sessions_warns_and_serves_them_all() {
    let dir = scratch("over-limit");
    let (server, s) = started(&dir, "--max-sessions 3").await;
    let mut ids = Vec::new();
    for _ in 0..3 {
        let (status, session) = create(&s).await;
        assert_eq!(status, StatusCode::CREATED);
        ids.push(session["id"].as_str().unwrap().to_string());
    }
    let log = stop(server);
    assert!(!log.contains("more than --max-sessions"), "{log}");

    let (server, s) = started(&dir, "--max-sessions 2").await;
    for id in &ids {
        let (status, _) = s.get(SESSION, &route(id, "")).await;
        assert_eq!(status, StatusCode::OK, "stored sessions are served");
    }
    let (status, problem) = create(&s).await;
    assert_eq!(status, StatusCode::TOO_MANY_REQUESTS);
    assert_eq!(problem["code"], "session_limit");
    let (status, _) = s.delete(SESSION, &route(&ids[0], "")).await;
    assert!(status.is_success());
    // Two left, still at the limit of two.
    assert_eq!(create(&s).await.0, StatusCode::TOO_MANY_REQUESTS);
    let log = stop(server);
    assert!(
        log.contains("holds 3 sessions, more than --max-sessions 2"),
        "the start-up log names both numbers: {log}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
