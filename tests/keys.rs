//! Idempotency keys live their whole lifetime whatever the site's size, and
//! the history is bounded in bytes: against the real server on a real port.
//!
//! On a 10,000-obstacle site an answer is about 1.5 MB. Keys used to keep
//! answers' bytes, 16 MiB per session: a key retried after a dozen larger
//! answers ran again and fused its evidence twice.

mod common;

use std::time::Duration;

use common::Server;
use reqwest::StatusCode;
use serde_json::{Value, json};

/// Scores for every crate, varied by `k`.
fn every(k: usize) -> Value {
    let scores: serde_json::Map<String, Value> = (0..10_000)
        .map(|j| (format!("c{j}"), json!(((j + k) % 11) as f64 / 10.0)))
        .collect();
    json!({"scores": scores, "trust": 0.01})
}

/// A POST of `body` to `path` with `key` (none when empty): status, whether
/// it was replayed, and the body's bytes as sent.
async fn post(s: &Server, path: &str, key: &str, body: &Value) -> (StatusCode, bool, Vec<u8>) {
    let mut r = s.client.post(format!("{}{path}", s.base)).json(body);
    if !key.is_empty() {
        r = r.header("idempotency-key", key);
    }
    let r = r.send().await.unwrap();
    let status = r.status();
    let replayed = r.headers().get("idempotent-replayed").is_some();
    (status, replayed, r.bytes().await.unwrap().to_vec())
}

async fn session(s: &Server) -> String {
    let (status, _, body) = s
        .send(
            reqwest::Method::POST,
            "/v1/sessions",
            "/v1/sessions",
            Some(json!({"site": common::crates()})),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body["id"].as_str().unwrap().to_string()
}

/// α, β of crate `c0`, and how many observations the history holds.
async fn state(s: &Server, id: &str) -> (f64, f64, usize) {
    let obstacles: Value = s
        .client
        .get(format!("{}/v1/sessions/{id}/obstacles", s.base))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let c0 = &obstacles["obstacles"][0];
    assert_eq!(c0["id"], "c0");
    let mut count = 0;
    let mut next = Some(format!("/v1/sessions/{id}/observations?limit=1000"));
    while let Some(path) = next {
        let page: Value = s
            .client
            .get(format!("{}{path}", s.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        count += page["observations"].as_array().unwrap().len();
        next = page["next"].as_str().map(str::to_string);
    }
    (
        c0["alpha"].as_f64().unwrap(),
        c0["beta"].as_f64().unwrap(),
        count,
    )
}

#[tokio::test]
async fn a_key_replays_after_fifty_larger_answers_and_after_its_retraction() {
    let s = Server::start().await;
    let id = session(&s).await;
    let path = format!("/v1/sessions/{id}/observations");
    let small = json!({"scores": {"c0": 1.0}, "trust": 2.0});
    let (status, replayed, first) = post(&s, &path, "first", &small).await;
    assert_eq!((status, replayed), (StatusCode::CREATED, false));
    let (_, _, gone) = post(&s, &path, "gone", &json!({"scores": {"c1": 1.0}})).await;
    let gone_id = serde_json::from_slice::<Value>(&gone).unwrap()["id"].clone();
    let deleted = s
        .client
        .delete(format!("{}{path}/{gone_id}", s.base))
        .send()
        .await
        .unwrap();
    assert_eq!(deleted.status(), StatusCode::NO_CONTENT);
    for k in 0..50 {
        let (status, _, body) = post(&s, &path, &format!("big-{k}"), &every(k)).await;
        assert_eq!(status, StatusCode::CREATED);
        assert!(body.len() > 1_000_000, "an answer of megabytes");
    }
    let before = state(&s, &id).await;
    assert_eq!(before.2, 51);
    let (status, replayed, again) = post(&s, &path, "first", &small).await;
    assert_eq!((status, replayed), (StatusCode::CREATED, true));
    assert!(again == first, "the same body, byte for byte");
    // Retracted, and still answered as first answered: not run again.
    let (status, replayed, again) = post(&s, &path, "gone", &json!({"scores": {"c1": 1.0}})).await;
    assert_eq!((status, replayed), (StatusCode::CREATED, true));
    assert!(again == gone);
    assert_eq!(state(&s, &id).await, before, "nothing fused twice");
    // A big answer replays as well.
    let (_, replayed, big) = post(&s, &path, "big-0", &every(0)).await;
    assert!(replayed && big.len() > 1_000_000);
}

#[tokio::test]
async fn keys_replay_after_a_restart_from_the_journal_and_its_snapshot() {
    let dir = std::env::temp_dir().join(format!("twinpath-keys-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let data = dir.clone();
    let first = Server::with(move |c| {
        c.data_dir = Some(data);
        c.snapshot_every = 6;
    })
    .await;
    let id = session(&first).await;
    let path = format!("/v1/sessions/{id}/observations");
    let small = json!({"scores": {"c0": 1.0}, "trust": 2.0});
    let (_, _, kept) = post(&first, &path, "kept", &small).await;
    let (_, _, gone) = post(&first, &path, "gone", &json!({"scores": {"c1": 1.0}})).await;
    let gone_id = serde_json::from_slice::<Value>(&gone).unwrap()["id"].clone();
    first
        .client
        .delete(format!("{}{path}/{gone_id}", first.base))
        .send()
        .await
        .unwrap();
    // Twelve answers of megabytes (more than the 16 MiB answers used to
    // have), a snapshot among them, and the journal after it.
    let mut last = Vec::new();
    for k in 0..12 {
        last = post(&first, &path, &format!("big-{k}"), &every(k)).await.2;
    }
    assert!(dir.join("sessions").join(&id).join("snapshot").exists());
    let before = state(&first, &id).await;

    let data = dir.clone();
    let second = Server::with(move |c| c.data_dir = Some(data)).await;
    assert_eq!(state(&second, &id).await, before);
    for (key, body, answer) in [
        ("kept", small.clone(), &kept),
        ("gone", json!({"scores": {"c1": 1.0}}), &gone),
        ("big-11", every(11), &last),
    ] {
        let (status, replayed, again) = post(&second, &path, key, &body).await;
        assert_eq!((status, replayed), (StatusCode::CREATED, true), "{key}");
        assert!(again == *answer, "{key}: the same body, byte for byte");
    }
    assert_eq!(state(&second, &id).await, before, "nothing fused twice");
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn the_history_is_bounded_in_bytes_and_pages_stop_at_theirs() {
    // Room for about ten readings of every crate (about 280 KB each).
    let s = Server::with(|c| {
        c.max_history_bytes = 3_000_000;
        c.max_page_bytes = 4_000_000;
    })
    .await;
    let id = session(&s).await;
    let path = format!("/v1/sessions/{id}/observations");
    let mut held = 0;
    let refused = loop {
        // The first with a key, the rest without.
        let key = if held == 0 { "k0" } else { "" };
        let (status, _, body) = post(&s, &path, key, &every(held)).await;
        if status != StatusCode::CREATED {
            break (status, serde_json::from_slice::<Value>(&body).unwrap());
        }
        held += 1;
        assert!(held < 100, "bounded");
    };
    assert!((5..=11).contains(&held), "{held} readings held");
    assert_eq!(refused.0, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(refused.1["code"], "history_full", "{}", refused.1);
    // Refused, nothing changed. Retracting the keyed one frees nothing: its
    // key still answers with it, and it is counted until the key expires.
    assert_eq!(state(&s, &id).await.2, held);
    for oid in [1, 2] {
        let deleted = s
            .client
            .delete(format!("{}{path}/{oid}", s.base))
            .send()
            .await
            .unwrap();
        assert_eq!(deleted.status(), StatusCode::NO_CONTENT);
        let (status, _, _) = post(&s, &path, "", &every(99)).await;
        let want = [StatusCode::UNPROCESSABLE_ENTITY, StatusCode::CREATED][oid - 1];
        assert_eq!(status, want, "after retracting {oid}");
    }
    let (_, replayed, _) = post(&s, &path, "k0", &every(0)).await;
    assert!(replayed, "the retracted keyed one still replays");
    held -= 1;

    // A page of 100 stops at its bytes (each about 1.5 MB of JSON) and
    // says where the next one starts; following them reads the whole history.
    let (status, _, page) = s
        .send(
            reqwest::Method::GET,
            "/v1/sessions/{id}/observations",
            &format!("{path}?limit=100"),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    let n = page["observations"].as_array().unwrap().len();
    assert!((1..=3).contains(&n), "{n} observations in a 4 MB page");
    assert!(page["next"].is_string());
    assert_eq!(state(&s, &id).await.2, held);
    tokio::time::sleep(Duration::from_millis(1)).await;
}
