//! The black-box crash test: the real binary with a data directory, a burst
//! of observations from several clients, SIGKILL in the middle of it, and a
//! restart. Every acknowledged observation must be there exactly once, and
//! α, β must be the exact sums of what is there; retrying what got no answer
//! with its `Idempotency-Key` must leave every request counted exactly once.

use std::collections::{BTreeMap, HashMap};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

mod common;

use common::{OBSERVATIONS, OBSTACLES, Server, fixture, free_port, healthy, route, try_post_keyed};
use reqwest::Method;
use reqwest::StatusCode;
use serde_json::{Value, json};

const CLIENTS: usize = 4;
const PER_CLIENT: usize = 150;
const KILL_AFTER: usize = 200;
const TRUST: f64 = 4.0;

fn start(dir: &std::path::Path, port: u16) -> Child {
    Command::new(env!("CARGO_BIN_EXE_twinpath"))
        .args(["serve", "--bind", &format!("127.0.0.1:{port}")])
        .arg("--data-dir")
        .arg(dir)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts")
}

/// Client `c`'s `k`-th request: scores in eighths, so every count N·s is a
/// multiple of 0.5 and every sum of them exact in floating point.
fn request(c: usize, k: usize) -> (String, Value) {
    let s = ((c * PER_CLIENT + k) % 9) as f64 / 8.0;
    (
        format!("client{c}-{k}"),
        json!({"scores": {"cement-1": s, "welding-1": 1.0 - s}, "trust": TRUST}),
    )
}

/// POSTs with `key`: status and body, `None` when the server died with it
/// in flight (so not through [`Server::send`], which would panic).
async fn post(
    client: &reqwest::Client,
    url: &str,
    key: &str,
    body: &Value,
) -> Option<(StatusCode, Value)> {
    let (status, _, body) = try_post_keyed(client, url, key, body).await?;
    Some((status, body))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn acknowledged_observations_survive_sigkill_exactly_once() {
    let dir = std::env::temp_dir().join(format!("twinpath-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let mut server = start(&dir, port);
    healthy(&client, &base).await;
    let site = fixture("cement.site.json");
    let (status, session) = post(
        &client,
        &format!("{base}/v1/sessions"),
        "create",
        &json!({"site": site}),
    )
    .await
    .unwrap();
    assert_eq!(status, StatusCode::CREATED, "{session}");
    let id = session["id"].as_str().unwrap().to_string();
    let url = format!("{base}/v1/sessions/{id}/observations");

    // The burst: each client sends in turn and stops at its first failure.
    let acked = std::sync::Arc::new(std::sync::Mutex::new(Vec::<(String, Value)>::new()));
    let mut clients = Vec::new();
    for c in 0..CLIENTS {
        let (client, url, acked) = (client.clone(), url.clone(), acked.clone());
        clients.push(tokio::spawn(async move {
            for k in 0..PER_CLIENT {
                let (key, body) = request(c, k);
                match post(&client, &url, &key, &body).await {
                    Some((StatusCode::CREATED, o)) => acked.lock().unwrap().push((key, o)),
                    // No answer: the server died with it in flight.
                    _ => return Some(k),
                }
            }
            None
        }));
    }
    while acked.lock().unwrap().len() < KILL_AFTER {
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    server.kill().unwrap(); // SIGKILL
    server.wait().unwrap();
    let mut unanswered = Vec::new();
    for (c, handle) in clients.into_iter().enumerate() {
        if let Some(k) = handle.await.unwrap() {
            unanswered.push(request(c, k));
        }
    }
    let acked = acked.lock().unwrap().clone();
    assert!(
        acked.len() >= KILL_AFTER && acked.len() < CLIENTS * PER_CLIENT,
        "killed mid-burst"
    );

    let mut server = start(&dir, port);
    healthy(&client, &base).await;
    let judged = Server::at(&base).with_client(client.clone());
    let after = history(&judged, &id).await;
    let by_id: HashMap<u64, &Value> = after
        .iter()
        .map(|o| (o["id"].as_u64().unwrap(), o))
        .collect();
    assert_eq!(by_id.len(), after.len(), "no id twice");
    for (key, o) in &acked {
        let id = o["id"].as_u64().unwrap();
        assert_eq!(
            by_id.get(&id),
            Some(&o),
            "acknowledged {key} is there as answered"
        );
    }
    assert!(
        after.len() <= acked.len() + unanswered.len(),
        "only what was sent"
    );
    check_sums(&judged, &id, &after).await;

    // Retrying what got no answer, with its key: journaled ones replay,
    // the others run now. Every request is then there exactly once.
    for (key, body) in &unanswered {
        let (status, _) = post(&client, &url, key, body).await.unwrap();
        assert_eq!(status, StatusCode::CREATED);
    }
    let last = history(&judged, &id).await;
    assert_eq!(last.len(), acked.len() + unanswered.len());
    check_sums(&judged, &id, &last).await;
    server.kill().unwrap();
    server.wait().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The observations of session `id`, all of them.
async fn history(server: &Server, id: &str) -> Vec<Value> {
    let path = format!("{}?limit=1000", route(id, "/observations"));
    let v = server
        .expect(StatusCode::OK, Method::GET, OBSERVATIONS, &path, None)
        .await;
    v["observations"].as_array().unwrap().clone()
}

/// α, β of the scored obstacles equal the prior plus the exact sums of the
/// counts of `history`.
async fn check_sums(server: &Server, id: &str, history: &[Value]) {
    let mut expect: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for o in history {
        for (oid, s) in o["scores"].as_object().unwrap() {
            let s = s.as_f64().unwrap();
            let e = expect.entry(oid.clone()).or_insert((1.0, 1.0));
            e.0 += TRUST * s;
            e.1 += TRUST * (1.0 - s);
        }
    }
    let path = route(id, "/obstacles");
    let v = server
        .expect(StatusCode::OK, Method::GET, OBSTACLES, &path, None)
        .await;
    for o in v["obstacles"].as_array().unwrap() {
        if let Some(&(a, b)) = expect.get(o["id"].as_str().unwrap()) {
            assert_eq!(
                (o["alpha"].as_f64().unwrap(), o["beta"].as_f64().unwrap()),
                (a, b),
                "{}",
                o["id"]
            );
        }
    }
}
