//! Sessions on NATS JetStream, black box: a real `nats-server`
//! with JetStream, replicas of the real binary, a real HTTP client. Any
//! replica serves any session, fusion stays exact whichever replica took
//! each write, nothing acknowledged is lost to a killed replica or a NATS
//! restart, a key retried elsewhere replays, and a new replica catches up;
//! a stalled NATS is seen within two seconds, a session created elsewhere
//! a moment ago is found, and a three-node cluster that loses a node
//! mid-burst leaves every replica holding every acknowledged write.
//!
//! Scores are in eighths and trust is 4, so every count is a multiple of 0.5
//! and every sum exact in floating point: α, β are compared with `==`.

mod common;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::cluster::{NatsCluster, NatsServer, Replica, site};
use common::{
    OBSERVATION, OBSERVATIONS, OBSTACLES, SESSION, SESSIONS, Server, route, try_post_keyed,
};
use reqwest::header::HeaderMap;
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

const TRUST: f64 = 4.0;
const SCORED: [&str; 2] = ["cement-1", "welding-1"];

fn client() -> reqwest::Client {
    reqwest::Client::builder()
        .timeout(Duration::from_secs(15))
        .build()
        .unwrap()
}

/// A client for the replica at `base` that judges its answers by the contract.
fn judged(client: &reqwest::Client, base: &str) -> Server {
    Server::at(base).with_client(client.clone())
}

/// Starts `n` replicas on `nats` with `args`, healthy.
async fn replicas(nats: &NatsServer, n: usize, args: &[&str]) -> Vec<Replica> {
    let rs: Vec<Replica> = (0..n).map(|_| Replica::spawn(&nats.url(), args)).collect();
    for r in &rs {
        r.healthy(&client(), Duration::from_secs(20)).await;
    }
    rs
}

/// The `k`-th observation body of client `c`: a score in eighths.
fn body(c: usize, k: usize) -> Value {
    let s = ((c * 7 + k * 3) % 9) as f64 / 8.0;
    json!({"scores": {"cement-1": s, "welding-1": 1.0 - s}, "trust": TRUST})
}

/// α, β of the scored obstacles after the prior Beta(1, 1) and `bodies`.
fn sums<'a>(bodies: impl IntoIterator<Item = &'a Value>) -> BTreeMap<String, (f64, f64)> {
    let mut out: BTreeMap<String, (f64, f64)> =
        SCORED.iter().map(|o| (o.to_string(), (1.0, 1.0))).collect();
    for b in bodies {
        for (oid, s) in b["scores"].as_object().unwrap() {
            let s = s.as_f64().unwrap();
            let e = out.get_mut(oid).unwrap();
            e.0 += TRUST * s;
            e.1 += TRUST * (1.0 - s);
        }
    }
    out
}

/// α, β of the scored obstacles as `replica` reports them once it has
/// applied change `min_seq` (with the sequence it answers at).
async fn beliefs(
    client: &reqwest::Client,
    replica: &Replica,
    id: &str,
    min_seq: u64,
) -> (BTreeMap<String, (f64, f64)>, u64) {
    let path = format!("{}?min_seq={min_seq}", route(id, "/obstacles"));
    let (status, headers, v) = judged(client, &replica.base)
        .send(Method::GET, OBSTACLES, &path, None)
        .await;
    assert_eq!(status, StatusCode::OK, "replica {}", replica.port);
    let seq = seq_of(&headers);
    let got = v["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| SCORED.contains(&o["id"].as_str().unwrap()))
        .map(|o| {
            let id = o["id"].as_str().unwrap().to_string();
            (
                id,
                (o["alpha"].as_f64().unwrap(), o["beta"].as_f64().unwrap()),
            )
        })
        .collect();
    (got, seq)
}

fn seq_of(headers: &HeaderMap) -> u64 {
    headers
        .get("x-twinpath-seq")
        .expect("a session's answer names its sequence")
        .to_str()
        .unwrap()
        .parse()
        .unwrap()
}

/// Creates a session holding the cement bay on `replica`; its id and sequence.
async fn create(client: &reqwest::Client, replica: &Replica) -> (String, u64) {
    let body = json!({"site": site("cement.site.json")});
    let (status, headers, v) = judged(client, &replica.base)
        .send(Method::POST, SESSIONS, SESSIONS, Some(body))
        .await;
    assert_eq!(status, StatusCode::CREATED);
    (v["id"].as_str().unwrap().to_string(), seq_of(&headers))
}

/// POSTs an observation with `key` to `replica`: status, sequence, body.
/// `None` when no answer came (the replica is gone). `id` may carry a
/// `?min_seq=` (a session created on another replica). Not judged: a
/// replica may be killed with the request in flight.
async fn post(
    client: &reqwest::Client,
    replica: &str,
    id: &str,
    key: &str,
    body: &Value,
) -> Option<(StatusCode, u64, Value)> {
    let url = match id.split_once('?') {
        Some((id, query)) => format!("{replica}/v1/sessions/{id}/observations?{query}"),
        None => format!("{replica}/v1/sessions/{id}/observations"),
    };
    let (status, headers, body) = try_post_keyed(client, &url, key, body).await?;
    let seq = headers
        .get("x-twinpath-seq")
        .and_then(|v| v.to_str().ok()?.parse().ok())
        .unwrap_or(0);
    Some((status, seq, body))
}

/// A small deterministic generator (xorshift), for the retractions.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn fusion_is_exact_across_three_replicas_with_retractions() {
    const CLIENTS: usize = 16;
    const PER_CLIENT: usize = 300;
    let nats = NatsServer::start("exact");
    let rs = Arc::new(replicas(&nats, 3, &[]).await);
    let client = client();
    let (id, created) = create(&client, &rs[0]).await;
    let at = format!("{id}?min_seq={created}");

    // Each client writes round-robin to its replica and retracts some of its
    // own observations on the next one; a second retraction of the same one,
    // on the third replica, must be 404.
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let (client, rs, id, at) = (client.clone(), rs.clone(), id.clone(), at.clone());
        tasks.push(tokio::spawn(async move {
            let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (c as u64 + 1));
            let mut kept: Vec<(u64, Value)> = Vec::new();
            let (mut retracted, mut max_seq) = (0, 0);
            for k in 0..PER_CLIENT {
                let home = &rs[c % 3].base;
                let b = body(c, k);
                let (status, seq, o) = post(&client, home, &at, &format!("c{c}-{k}"), &b)
                    .await
                    .unwrap();
                assert_eq!(status, StatusCode::CREATED, "{o}");
                max_seq = max_seq.max(seq);
                kept.push((o["id"].as_u64().unwrap(), b));
                if rng.below(5) == 0 {
                    let (oid, _) = kept.swap_remove(rng.below(kept.len() as u64) as usize);
                    let path = route(&id, &format!("/observations/{oid}?min_seq={max_seq}"));
                    // The write was acknowledged elsewhere: wait for it here.
                    let (status, headers, _) = judged(&client, &rs[(c + 1) % 3].base)
                        .send(Method::DELETE, OBSERVATION, &path, None)
                        .await;
                    assert_eq!(status, StatusCode::NO_CONTENT);
                    max_seq = max_seq.max(seq_of(&headers));
                    retracted += 1;
                    if retracted % 10 == 1 {
                        let path = route(&id, &format!("/observations/{oid}?min_seq={max_seq}"));
                        let (again, _) = judged(&client, &rs[(c + 2) % 3].base)
                            .delete(OBSERVATION, &path)
                            .await;
                        assert_eq!(again, StatusCode::NOT_FOUND, "retracted twice");
                    }
                }
            }
            (kept, retracted, max_seq)
        }));
    }
    let (mut kept, mut retracted, mut max_seq) = (Vec::new(), 0, 0);
    for t in tasks {
        let (k, r, s) = t.await.unwrap();
        kept.extend(k);
        retracted += r;
        max_seq = max_seq.max(s);
    }
    assert!(retracted > 0);
    let expect = sums(kept.iter().map(|(_, b)| b));
    for r in rs.iter() {
        let (got, _) = beliefs(&client, r, &id, max_seq).await;
        assert_eq!(got, expect, "replica {}", r.port);
        let v = judged(&client, &r.base)
            .expect(StatusCode::OK, Method::GET, SESSION, &route(&id, ""), None)
            .await;
        assert_eq!(v["observations"].as_u64().unwrap() as usize, kept.len());
    }
    assert_eq!(kept.len() + retracted, CLIENTS * PER_CLIENT);
}

/// What a burst of writes over replicas starts from: `n` replicas on
/// `nats`, their base URLs (shared with the writing tasks), a client, and a
/// session created on the first, addressed as `id?min_seq=` its creation so
/// the others wait until they have it.
struct Burst {
    rs: Vec<Replica>,
    bases: Arc<Vec<String>>,
    client: reqwest::Client,
    id: String,
    at: String,
}

async fn burst(nats: &NatsServer, n: usize) -> Burst {
    let rs = replicas(nats, n, &[]).await;
    let bases = Arc::new(rs.iter().map(|r| r.base.clone()).collect());
    let client = client();
    let (id, created) = create(&client, &rs[0]).await;
    let at = format!("{id}?min_seq={created}");
    Burst {
        rs,
        bases,
        client,
        id,
        at,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_replica_killed_mid_burst_loses_nothing_acknowledged_and_catches_up() {
    const CLIENTS: usize = 6;
    const PER_CLIENT: usize = 150;
    const KILL_AFTER: usize = 250;
    let nats = NatsServer::start("kill");
    let mut burst = burst(&nats, 3).await;

    // Each client writes to its replica; when that replica stops answering
    // it retries the same key on the next one, and stays there.
    let acked = Arc::new(Mutex::new(0usize));
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let (client, bases, at, acked) = (
            burst.client.clone(),
            burst.bases.clone(),
            burst.at.clone(),
            acked.clone(),
        );
        tasks.push(tokio::spawn(async move {
            let mut home = c % 3;
            let mut max_seq = 0;
            let mut failovers = 0;
            for k in 0..PER_CLIENT {
                let (key, b) = (format!("c{c}-{k}"), body(c, k));
                loop {
                    match post(&client, &bases[home], &at, &key, &b).await {
                        Some((StatusCode::CREATED, seq, _)) => {
                            max_seq = max_seq.max(seq);
                            *acked.lock().unwrap() += 1;
                            break;
                        }
                        Some((status, _, o)) => panic!("{status}: {o}"),
                        None => {
                            failovers += 1;
                            home = (home + 1) % 3;
                        }
                    }
                }
            }
            (max_seq, failovers)
        }));
    }
    while *acked.lock().unwrap() < KILL_AFTER {
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    burst.rs[2].kill();
    let before = *acked.lock().unwrap();
    assert!(before < CLIENTS * PER_CLIENT, "killed mid-burst");
    let (mut max_seq, mut failovers) = (0, 0);
    for t in tasks {
        let (s, f) = t.await.unwrap();
        max_seq = max_seq.max(s);
        failovers += f;
    }
    assert!(
        failovers > 0,
        "the clients of the killed replica went elsewhere"
    );
    // Every request was acknowledged once, wherever: each counted exactly once.
    let all: Vec<Value> = (0..CLIENTS)
        .flat_map(|c| (0..PER_CLIENT).map(move |k| body(c, k)))
        .collect();
    let expect = sums(&all);
    for r in &burst.rs[..2] {
        assert_eq!(
            beliefs(&burst.client, r, &burst.id, max_seq).await.0,
            expect,
            "replica {}",
            r.port
        );
    }
    burst.rs[2].restart();
    burst.rs[2]
        .healthy(&burst.client, Duration::from_secs(20))
        .await;
    let (got, seq) = beliefs(&burst.client, &burst.rs[2], &burst.id, max_seq).await;
    assert_eq!(got, expect, "the restarted replica caught up");
    assert!(seq >= max_seq);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_nats_restart_under_load_answers_503_and_applies_nothing_half() {
    const CLIENTS: usize = 4;
    const PER_CLIENT: usize = 120;
    let mut nats = NatsServer::start("restart");
    let burst = burst(&nats, 2).await;

    let acked = Arc::new(Mutex::new(0usize));
    let refused = Arc::new(Mutex::new(0usize));
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let (client, bases, at) = (burst.client.clone(), burst.bases.clone(), burst.at.clone());
        let (acked, refused) = (acked.clone(), refused.clone());
        tasks.push(tokio::spawn(async move {
            let mut max_seq = 0;
            for k in 0..PER_CLIENT {
                let (key, b) = (format!("c{c}-{k}"), body(c, k));
                // Retried with its key until it is acknowledged: a 503 made
                // nothing, or made it once (then the retry replays).
                loop {
                    let (status, seq, o) =
                        post(&client, &bases[c % 2], &at, &key, &b).await.unwrap();
                    match status {
                        StatusCode::CREATED => {
                            max_seq = max_seq.max(seq);
                            *acked.lock().unwrap() += 1;
                            break;
                        }
                        StatusCode::SERVICE_UNAVAILABLE => {
                            assert_eq!(o["code"], "storage_unavailable", "{o}");
                            *refused.lock().unwrap() += 1;
                            tokio::time::sleep(Duration::from_millis(20)).await;
                        }
                        other => panic!("{other}: {o}"),
                    }
                }
            }
            max_seq
        }));
    }
    while *acked.lock().unwrap() < 100 {
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    nats.stop();
    while *refused.lock().unwrap() == 0 {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    // While it is down: reads are served, saying how stale they may be; a
    // write is refused and never made (this one is never retried).
    let probe = json!({"scores": {"cement-1": 1.0}, "trust": TRUST});
    for r in &burst.rs {
        let (status, headers, _) = judged(&burst.client, &r.base)
            .send(
                Method::GET,
                OBSTACLES,
                &route(&burst.id, "/obstacles"),
                None,
            )
            .await;
        assert_eq!(status, StatusCode::OK);
        assert!(headers.contains_key("x-twinpath-stale-seconds"));
        let (status, _, o) = post(
            &burst.client,
            &r.base,
            &burst.id,
            &format!("probe-{}", r.port),
            &probe,
        )
        .await
        .unwrap();
        assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{o}");
        assert_eq!(o["code"], "storage_unavailable");
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    nats.resume();
    let mut max_seq = 0;
    for t in tasks {
        max_seq = max_seq.max(t.await.unwrap());
    }
    assert!(*refused.lock().unwrap() > 0);
    let all: Vec<Value> = (0..CLIENTS)
        .flat_map(|c| (0..PER_CLIENT).map(move |k| body(c, k)))
        .collect();
    let expect = sums(&all);
    for r in &burst.rs {
        let (got, _) = beliefs(&burst.client, r, &burst.id, max_seq).await;
        assert_eq!(
            got, expect,
            "replica {}: every request once, the probes never",
            r.port
        );
        let (_, headers, v) = judged(&burst.client, &r.base)
            .send(Method::GET, SESSION, &route(&burst.id, ""), None)
            .await;
        assert!(!headers.contains_key("x-twinpath-stale-seconds"));
        assert_eq!(v["observations"].as_u64().unwrap() as usize, all.len());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_key_retried_on_another_replica_replays_the_first_answer() {
    let nats = NatsServer::start("keys");
    let rs = replicas(&nats, 2, &[]).await;
    let client = client();
    let (a, b) = (&rs[0].base, &rs[1].base);
    // A creation retried elsewhere at once is the same session.
    let bay = json!({"site": site("cement.site.json"), "name": "bay"});
    let create = |base: &str| {
        let (s, bay) = (judged(&client, base), bay.clone());
        async move { s.post_keyed(SESSIONS, SESSIONS, "create-1", bay).await }
    };
    let (status, _, first) = create(a).await;
    assert_eq!(status, StatusCode::CREATED);
    let (status, headers, again) = create(b).await;
    assert_eq!(status, StatusCode::CREATED);
    assert_eq!(headers["idempotent-replayed"], "true");
    assert_eq!(again, first);
    let id = first["id"].as_str().unwrap();

    // An observation retried elsewhere at once: the first answer, and one
    // observation in the history.
    let b0 = body(0, 1);
    let (s1, seq, o1) = post(&client, a, id, "obs-1", &b0).await.unwrap();
    assert_eq!(s1, StatusCode::CREATED);
    let path = format!("{}?min_seq={seq}", route(id, "/observations"));
    let (status, headers, o) = judged(&client, b)
        .post_keyed(OBSERVATIONS, &path, "obs-1", b0.clone())
        .await;
    assert_eq!(status, StatusCode::CREATED);
    assert_eq!(headers["idempotent-replayed"], "true");
    assert_eq!(o, o1);
    // The same key for another request, on either replica, is refused.
    for base in [a, b] {
        let (status, _, o) = post(&client, base, id, "obs-1", &body(0, 2)).await.unwrap();
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(o["code"], "idempotency_key_reused");
    }
    for r in &rs {
        let path = format!("{}?min_seq={seq}", route(id, ""));
        let (_, v) = judged(&client, &r.base).get(SESSION, &path).await;
        assert_eq!(v["observations"], 1);
        assert_eq!(beliefs(&client, r, id, seq).await.0, sums([&b0]));
    }
    // A sequence past any the session has is answered, after the bounded
    // wait, with the code that says so.
    let path = format!("{}?min_seq={}", route(id, ""), seq + 1_000_000);
    let (status, far) = judged(&client, a).get(SESSION, &path).await;
    assert_eq!(status, StatusCode::CONFLICT);
    assert_eq!(far["code"], "not_caught_up");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_new_replica_catches_up_from_snapshots_and_the_log() {
    // Sized down from the bench's 1,000 × 1,000; snapshots every 30 changes
    // so most of each session comes from the bucket, the rest from the log.
    const SESSIONS: usize = 40;
    const PER_SESSION: usize = 100;
    let nats = NatsServer::start("catchup");
    let first = replicas(&nats, 1, &["--snapshot-every", "30"]).await;
    let client = client();
    let mut ids = Vec::new();
    for _ in 0..SESSIONS {
        ids.push(create(&client, &first[0]).await.0);
    }
    let writers: Vec<_> = ids
        .iter()
        .enumerate()
        .map(|(s, id)| {
            let (client, base, id) = (client.clone(), first[0].base.clone(), id.clone());
            tokio::spawn(async move {
                let mut max_seq = 0;
                for k in 0..PER_SESSION {
                    let (status, seq, o) = post(&client, &base, &id, &format!("k{k}"), &body(s, k))
                        .await
                        .unwrap();
                    assert_eq!(status, StatusCode::CREATED, "{o}");
                    max_seq = max_seq.max(seq);
                }
                // One retraction each, so the snapshots hold a gap in the ids.
                let (status, headers, _) = judged(&client, &base)
                    .send(
                        Method::DELETE,
                        OBSERVATION,
                        &route(&id, "/observations/1"),
                        None,
                    )
                    .await;
                assert_eq!(status, StatusCode::NO_CONTENT);
                max_seq.max(seq_of(&headers))
            })
        })
        .collect();
    let mut seqs = Vec::new();
    for w in writers {
        seqs.push(w.await.unwrap());
    }
    // Snapshots are written in the background: let the last settle.
    tokio::time::sleep(Duration::from_millis(500)).await;
    // The log was purged below them: it holds far fewer changes than were made.
    let js = async_nats::jetstream::new(async_nats::connect(nats.url()).await.unwrap());
    let held = js
        .get_stream("TWINPATH")
        .await
        .unwrap()
        .get_info()
        .await
        .unwrap()
        .state
        .messages;
    let made = (SESSIONS * (PER_SESSION + 2)) as u64;
    assert!(
        held < made / 2,
        "{held} of {made} changes still in the stream"
    );
    let late = replicas(&nats, 1, &[]).await;
    for (s, id) in ids.iter().enumerate() {
        let expect = sums(
            (1..PER_SESSION)
                .map(|k| body(s, k))
                .collect::<Vec<_>>()
                .iter(),
        );
        let (got, seq) = beliefs(&client, &late[0], id, 0).await;
        assert_eq!(got, expect, "session {s} on the new replica");
        assert_eq!(seq, seqs[s], "at the sequence its last write answered");
        let path = format!("{}?limit=1", route(id, "/observations"));
        let (_, v) = judged(&client, &late[0].base)
            .get(OBSERVATIONS, &path)
            .await;
        assert_eq!(
            v["observations"][0]["id"], 2,
            "observation 1 stays retracted"
        );
    }
    assert!(
        late[0].log().is_empty() || !late[0].log().contains("ERROR"),
        "{}",
        late[0].log()
    );
}

/// Reads an event stream until `want` event types have come (bounded).
async fn events_until(mut response: reqwest::Response, want: &[&str]) -> Vec<(String, Value)> {
    let mut buffer = String::new();
    let mut out = Vec::new();
    while out.len() < want.len() {
        let chunk = tokio::time::timeout(Duration::from_secs(10), response.chunk())
            .await
            .expect("an event within 10 s")
            .unwrap()
            .expect("the stream goes on");
        buffer.push_str(std::str::from_utf8(&chunk).unwrap());
        while let Some(end) = buffer.find("\n\n") {
            let block: String = buffer.drain(..end + 2).collect();
            let field = |name: &str| {
                block
                    .lines()
                    .find_map(|l| l.strip_prefix(name).map(|v| v.trim().to_string()))
            };
            if let (Some(kind), Some(data)) = (field("event:"), field("data:")) {
                out.push((kind, serde_json::from_str(&data).unwrap()));
            }
        }
    }
    let kinds: Vec<&str> = out.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(kinds, want);
    out
}

/// The event stream of session `id` on the replica at `base`, opened once
/// that replica has applied the session's change `min_seq`. Raw: it is read
/// as it comes, not whole as `Server::send` reads an answer.
async fn events(client: &reqwest::Client, base: &str, id: &str, min_seq: u64) -> reqwest::Response {
    client
        .get(format!("{base}/v1/sessions/{id}/events?min_seq={min_seq}"))
        .send()
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn another_replica_streams_the_changes_and_a_deletion_ends_them() {
    let nats = NatsServer::start("events");
    let rs = replicas(&nats, 2, &[]).await;
    let client = client();
    let (id, created) = create(&client, &rs[0]).await;
    let stream = events(&client, &rs[1].base, &id, created).await;
    assert_eq!(stream.status(), StatusCode::OK);
    let b = body(1, 1);
    let (_, _, o) = post(&client, &rs[0].base, &id, "e-1", &b).await.unwrap();
    let first = judged(&client, &rs[0].base);
    let (status, _) = first
        .delete(OBSERVATION, &route(&id, "/observations/1"))
        .await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let (status, _) = first.delete(SESSION, &route(&id, "")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let got = events_until(stream, &["observation", "retraction", "deleted"]).await;
    assert_eq!(
        got[0].1, o,
        "the observation as the writing replica answered it"
    );
    assert_eq!(got[1].1, json!({"id": 1}));
    let (status, _) = judged(&client, &rs[1].base)
        .get(SESSION, &route(&id, ""))
        .await;
    assert_eq!(status, StatusCode::NOT_FOUND);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_expiry_counts_a_use_on_any_replica_and_is_decided_once() {
    let nats = NatsServer::start("expiry");
    let rs = replicas(&nats, 2, &["--session-idle-secs", "2"]).await;
    let client = client();
    let (id, created) = create(&client, &rs[0]).await;
    // Watched on one replica, read on none: used all the same, on both.
    let stream = events(&client, &rs[1].base, &id, created).await;
    tokio::time::sleep(Duration::from_secs(5)).await;
    for r in &rs {
        let (there, _) = judged(&client, &r.base).get(SESSION, &route(&id, "")).await;
        assert_eq!(there, StatusCode::OK, "replica {}", r.port);
    }
    // Unwatched and unused, it expires: once, and on both.
    drop(stream);
    let (gone, _) = create(&client, &rs[0]).await;
    // A watcher that goes away at once: raw, its stream is never read.
    let watch = client
        .get(format!("{}{}", rs[0].base, route(&gone, "/events")))
        .send()
        .await
        .unwrap();
    drop(watch);
    tokio::time::sleep(Duration::from_secs(5)).await;
    for r in &rs {
        let (status, _) = judged(&client, &r.base)
            .get(SESSION, &route(&gone, ""))
            .await;
        assert_eq!(status, StatusCode::NOT_FOUND, "replica {}", r.port);
    }
}

/// Whether a read of session `id` on `base` is marked stale (and answered).
async fn read_is_stale(client: &reqwest::Client, base: &str, id: &str) -> bool {
    let (status, headers, _) = judged(client, base)
        .send(Method::GET, OBSTACLES, &route(id, "/obstacles"), None)
        .await;
    assert_eq!(status, StatusCode::OK, "reads are served");
    headers.contains_key("x-twinpath-stale-seconds")
}

/// `/healthz`'s `status` on `base`.
async fn health(client: &reqwest::Client, base: &str) -> String {
    let v = judged(client, base)
        .expect(StatusCode::OK, Method::GET, "/healthz", "/healthz", None)
        .await;
    v["status"].as_str().unwrap().to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_stalled_nats_is_seen_within_two_seconds_and_reads_never_wait_for_writes() {
    const WRITERS: usize = 8;
    let nats = NatsServer::start("stalled");
    let rs = replicas(&nats, 1, &[]).await;
    let client = client();
    let base = rs[0].base.clone();
    let (id, _) = create(&client, &rs[0]).await;
    let (status, _, _) = post(&client, &base, &id, "before", &body(0, 0))
        .await
        .unwrap();
    assert_eq!(status, StatusCode::CREATED);
    assert!(!read_is_stale(&client, &base, &id).await);

    // Stopped, not closed: no reset reaches the replica, only silence.
    nats.pause();
    let stopped = Instant::now();
    let writes: Vec<_> = (0..WRITERS)
        .map(|c| {
            let (client, base, id) = (client.clone(), base.clone(), id.clone());
            tokio::spawn(async move {
                let answer = post(&client, &base, &id, &format!("w{c}"), &body(c, 1)).await;
                (answer, stopped.elapsed())
            })
        })
        .collect();
    // A read meanwhile is answered from the replica's own state, not after
    // the writes queued on the session.
    tokio::time::sleep(Duration::from_millis(50)).await;
    let (status, _, _) = judged(&client, &base)
        .send(Method::GET, OBSTACLES, &route(&id, "/obstacles"), None)
        .await;
    let read_at = stopped.elapsed();
    assert_eq!(status, StatusCode::OK);
    let mut first_refusal = Duration::MAX;
    for w in writes {
        let (answer, at) = w.await.unwrap();
        let (status, _, o) = answer.expect("an answer");
        assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "after {at:?}: {o}");
        assert_eq!(o["code"], "storage_unavailable", "{o}");
        assert!(at < Duration::from_secs(2), "a write answered after {at:?}");
        assert!(
            read_at < at,
            "the read ({read_at:?}) waited for a write ({at:?})"
        );
        first_refusal = first_refusal.min(at);
    }
    let mut stale_at = None;
    while stale_at.is_none() && stopped.elapsed() < Duration::from_secs(2) {
        if read_is_stale(&client, &base, &id).await {
            stale_at = Some(stopped.elapsed());
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let stale_at = stale_at.expect("reads say they are stale within 2 s");
    println!(
        "partition seen: first 503 after {} ms, first stale read after {} ms",
        first_refusal.as_millis(),
        stale_at.as_millis()
    );
    // While it lasts, a new write is refused at once and health says so.
    let (status, _, o) = post(&client, &base, &id, "during", &body(9, 9))
        .await
        .unwrap();
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{o}");
    assert_eq!(health(&client, &base).await, "degraded");
    // Degraded is alive: the container's health check does not fail on it.
    let check = std::process::Command::new(env!("CARGO_BIN_EXE_twinpath"))
        .args(["healthcheck", "--url", &base])
        .output()
        .unwrap();
    assert!(check.status.success(), "{check:?}");
    assert!(String::from_utf8_lossy(&check.stderr).contains("degraded"));

    // Continued, it comes back by itself.
    nats.unpause();
    let back = Instant::now();
    loop {
        let (status, _, o) = post(&client, &base, &id, "after", &body(1, 2))
            .await
            .unwrap();
        if status == StatusCode::CREATED {
            break;
        }
        assert_eq!(o["code"], "storage_unavailable", "{o}");
        assert!(back.elapsed() < Duration::from_secs(10), "never recovered");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    while read_is_stale(&client, &base, &id).await || health(&client, &base).await != "ok" {
        assert!(back.elapsed() < Duration::from_secs(10), "still stale");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_session_created_on_one_replica_is_found_at_once_on_another() {
    const TRIES: usize = 100;
    let nats = NatsServer::start("found");
    let rs = replicas(&nats, 2, &[]).await;
    let client = client();
    for i in 0..TRIES {
        let (made, other) = (&rs[i % 2], &rs[(i + 1) % 2].base);
        let (id, _) = create(&client, made).await;
        let read = || async {
            let (status, v) = judged(&client, other).get(SESSION, &route(&id, "")).await;
            assert_eq!(status, StatusCode::OK, "try {i}, read: {v}");
        };
        // Half the time the read comes first, half the write.
        if i % 4 < 2 {
            read().await;
        }
        let (status, _, o) = post(&client, other, &id, "k", &body(i, 0)).await.unwrap();
        assert_eq!(status, StatusCode::CREATED, "try {i}, write: {o}");
        read().await;
    }
}

/// Every obstacle's α, β on `replica` now, unless it answers otherwise
/// (then `None`).
async fn every_belief(
    client: &reqwest::Client,
    replica: &Replica,
    id: &str,
) -> Option<BTreeMap<String, (f64, f64)>> {
    let res = client
        .get(format!("{}{}", replica.base, route(id, "/obstacles")))
        .send()
        .await
        .ok()?;
    if res.status() != StatusCode::OK {
        return None;
    }
    let v: Value = res.json().await.ok()?;
    Some(
        v["obstacles"]
            .as_array()?
            .iter()
            .map(|o| {
                let id = o["id"].as_str().unwrap().to_string();
                (
                    id,
                    (o["alpha"].as_f64().unwrap(), o["beta"].as_f64().unwrap()),
                )
            })
            .collect(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_three_node_cluster_loses_a_node_mid_burst_and_every_replica_agrees() {
    const CLIENTS: usize = 8;
    const PER_CLIENT: usize = 60;
    const KILL_AFTER: usize = 120;
    let mut cluster = NatsCluster::start("lose-one");
    // The documented form of a cluster: every server, comma-separated.
    let urls = cluster.urls();
    let rs: Vec<Replica> = (0..2)
        .map(|_| Replica::spawn(&urls, &["--nats-replicas", "3"]))
        .collect();
    let client = client();
    for r in &rs {
        r.healthy(&client, Duration::from_secs(40)).await;
    }
    let (id, created) = create(&client, &rs[0]).await;
    let at = format!("{id}?min_seq={created}");
    let bases: Arc<Vec<String>> = Arc::new(rs.iter().map(|r| r.base.clone()).collect());

    // Each client writes to its replica, retrying the same key on any
    // refusal or lost answer until it is acknowledged.
    let acked = Arc::new(Mutex::new(0usize));
    let retried = Arc::new(Mutex::new(Vec::<String>::new()));
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let (client, bases, at) = (client.clone(), bases.clone(), at.clone());
        let (acked, retried) = (acked.clone(), retried.clone());
        tasks.push(tokio::spawn(async move {
            let started = Instant::now();
            for k in 0..PER_CLIENT {
                let (key, b) = (format!("c{c}-{k}"), body(c, k));
                loop {
                    match post(&client, &bases[c % 2], &at, &key, &b).await {
                        Some((StatusCode::CREATED, _, _)) => {
                            *acked.lock().unwrap() += 1;
                            break;
                        }
                        Some((StatusCode::SERVICE_UNAVAILABLE | StatusCode::CONFLICT, _, o)) => {
                            let why = o["detail"]
                                .as_str()
                                .unwrap_or("")
                                .chars()
                                .take(60)
                                .collect();
                            retried.lock().unwrap().push(why);
                        }
                        None => retried.lock().unwrap().push("no answer".into()),
                        Some((status, _, o)) => panic!("{status}: {o}"),
                    }
                    assert!(
                        started.elapsed() < Duration::from_secs(120),
                        "client {c} never got write {k} acknowledged"
                    );
                    tokio::time::sleep(Duration::from_millis(20)).await;
                }
            }
        }));
    }
    while *acked.lock().unwrap() < KILL_AFTER {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    // The node a replica is connected to goes, mid-burst, and comes back.
    let mut victim = None;
    for i in 0..3 {
        if cluster.clients_named(&client, i, "twinpath").await > 0 {
            victim = Some(i);
            break;
        }
    }
    let victim = victim.expect("a replica is connected to some node");
    cluster.kill(victim);
    let killed_at = *acked.lock().unwrap();
    assert!(killed_at < CLIENTS * PER_CLIENT, "killed mid-burst");
    tokio::time::sleep(Duration::from_secs(2)).await;
    cluster.restart(victim);
    for t in tasks {
        t.await.unwrap();
    }
    let mut why: BTreeMap<String, usize> = BTreeMap::new();
    for w in retried.lock().unwrap().iter() {
        *why.entry(w.clone()).or_default() += 1;
    }
    println!(
        "node {victim} killed after {killed_at} acknowledged writes; refusals retried: {why:#?}"
    );
    // Every write was acknowledged once: within 10 s every replica holds
    // exactly their sum, on every obstacle, and says nothing is stale.
    let all: Vec<Value> = (0..CLIENTS)
        .flat_map(|c| (0..PER_CLIENT).map(move |k| body(c, k)))
        .collect();
    let scored = sums(&all);
    let settled = Instant::now();
    for r in &rs {
        loop {
            let got = every_belief(&client, r, &id).await;
            let agrees = got.as_ref().is_some_and(|got| {
                got.iter().all(|(oid, ab)| match scored.get(oid) {
                    Some(want) => ab == want,
                    None => *ab == (1.0, 1.0),
                })
            });
            if agrees && !read_is_stale(&client, &r.base, &id).await {
                break;
            }
            assert!(
                settled.elapsed() < Duration::from_secs(10),
                "replica {} holds {got:?}, not {scored:?}:\n{}",
                r.port,
                r.log()
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let v = judged(&client, &r.base)
            .expect(StatusCode::OK, Method::GET, SESSION, &route(&id, ""), None)
            .await;
        assert_eq!(v["observations"].as_u64().unwrap() as usize, all.len());
    }
    println!("{} void changes in the log", void_changes(&urls, &id).await);
    for r in &rs {
        let stuck = r
            .log()
            .matches("following the log delivers nothing")
            .count();
        println!(
            "replica {}: follower made again {stuck} times for want of progress",
            r.port
        );
    }
}

/// How many of session `id`'s messages in the log at `urls` were appended
/// on a state another message was appended on first (a fork a clustered
/// server let through; every replica skips them).
async fn void_changes(urls: &str, id: &str) -> usize {
    let servers: Vec<&str> = urls.split(',').collect();
    let js = async_nats::jetstream::new(async_nats::connect(servers).await.unwrap());
    let stream = js.get_stream("TWINPATH").await.unwrap();
    let subject = format!("twinpath.sessions.{id}");
    let (mut from, mut seen, mut void) = (1, std::collections::HashSet::new(), 0);
    while let Ok(m) = stream
        .get_first_raw_message_by_subject(&subject, from)
        .await
    {
        let prev = m
            .headers
            .get("Twinpath-Prev")
            .map(|v| v.as_str().to_string());
        if !seen.insert(prev) {
            void += 1;
        }
        from = m.sequence + 1;
    }
    void
}

/// Keys of a large site live their lifetime on the log too: they travel as
/// references to the observations they created, and every replica, one
/// started afterwards from a snapshot included, replays the first answer
/// byte for byte (a retracted one too).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keys_of_a_large_site_replay_on_every_replica() {
    let nats = NatsServer::start("large-keys");
    let rs = replicas(&nats, 2, &["--snapshot-every", "5"]).await;
    let client = client();
    let (a, b) = (&rs[0].base, &rs[1].base);
    let crates = common::crates();
    let (status, _, v) = judged(&client, a)
        .send(
            Method::POST,
            SESSIONS,
            SESSIONS,
            Some(json!({"site": crates})),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
    let id = v["id"].as_str().unwrap().to_string();
    let every = |k: usize| {
        let scores: serde_json::Map<String, Value> = (0..10_000)
            .map(|j| (format!("c{j}"), json!(((j + k) % 11) as f64 / 10.0)))
            .collect();
        json!({"scores": scores, "trust": 0.01})
    };
    // Status, whether replayed, sequence and the body's bytes.
    let raw = |base: String, path: String, key: &'static str, body: Value| {
        let client = client.clone();
        async move {
            let r = client
                .post(format!("{base}{path}"))
                .header("idempotency-key", key)
                .json(&body)
                .send()
                .await
                .unwrap();
            let replayed = r.headers().contains_key("idempotent-replayed");
            let seq = seq_of(r.headers());
            (r.status(), replayed, seq, r.bytes().await.unwrap().to_vec())
        }
    };
    let path = route(&id, "/observations");
    let small = json!({"scores": {"c0": 1.0}, "trust": 2.0});
    let (_, _, _, kept) = raw(a.clone(), path.clone(), "kept", small.clone()).await;
    let gone_body = json!({"scores": {"c1": 1.0}});
    let (_, _, _, gone) = raw(a.clone(), path.clone(), "gone", gone_body.clone()).await;
    let gone_id = serde_json::from_slice::<Value>(&gone).unwrap()["id"].clone();
    let deleted = client
        .delete(format!("{a}{path}/{gone_id}"))
        .send()
        .await
        .unwrap();
    assert_eq!(deleted.status(), StatusCode::NO_CONTENT);
    const KEYS: [&str; 12] = [
        "big-0", "big-1", "big-2", "big-3", "big-4", "big-5", "big-6", "big-7", "big-8", "big-9",
        "big-10", "big-11",
    ];
    let mut seq = 0;
    for (k, key) in KEYS.iter().enumerate() {
        let (status, _, s, _) = raw(a.clone(), path.clone(), key, every(k)).await;
        assert_eq!(status, StatusCode::CREATED);
        seq = s;
    }
    // A replica started now catches up from the snapshot bucket and the log.
    let late = replicas(&nats, 1, &[]).await;
    let caught_up = format!("{path}?min_seq={seq}");
    for base in [b, &late[0].base] {
        for (key, body, first) in [("kept", &small, &kept), ("gone", &gone_body, &gone)] {
            let (status, replayed, _, again) =
                raw(base.clone(), caught_up.clone(), key, body.clone()).await;
            assert_eq!(
                (status, replayed),
                (StatusCode::CREATED, true),
                "{key} on {base}"
            );
            assert!(
                again == *first,
                "{key} on {base}: the same body, byte for byte"
            );
        }
    }
    let (_, v) = judged(&client, b)
        .get(SESSION, &format!("{}?min_seq={seq}", route(&id, "")))
        .await;
    assert_eq!(v["observations"], 13, "nothing fused twice");
}
