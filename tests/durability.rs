//! Idempotent retries, ageing evidence and restarts over real HTTP, with an
//! injectable clock (no sleeps). The black-box crash test of the real binary
//! is in `crash.rs`.

mod common;

use std::sync::Arc;
use std::time::Duration;

use common::{
    OBSERVATION, OBSERVATIONS, OBSTACLES, SESSION, SESSIONS, Server, assert_problem, code, fixture,
    obstacle, route,
};
use reqwest::StatusCode;
use serde_json::{Value, json};
use twinpath::store::clock::ManualClock;

const T0: u64 = 1_800_000_000_000;

/// α and β of obstacle `oid`.
async fn belief(s: &Server, id: &str, oid: &str) -> (f64, f64) {
    let o = obstacle(s, id, oid).await;
    (o["alpha"].as_f64().unwrap(), o["beta"].as_f64().unwrap())
}

async fn history(s: &Server, id: &str) -> Vec<Value> {
    let (_, v) = s.get(OBSERVATIONS, &route(id, "/observations")).await;
    v["observations"].as_array().unwrap().clone()
}

#[tokio::test]
async fn a_retry_with_its_key_answers_the_first_response_and_changes_nothing() {
    let s = Server::start().await;
    let create = json!({"name": "bay 3", "site": fixture("cement.site.json")});
    let (status, h1, first) = s
        .post_keyed(SESSIONS, SESSIONS, "create-1", create.clone())
        .await;
    assert_eq!(status, StatusCode::CREATED, "{first}");
    let (status, h2, again) = s.post_keyed(SESSIONS, SESSIONS, "create-1", create).await;
    assert_eq!(
        (status, &again),
        (StatusCode::CREATED, &first),
        "the same session"
    );
    assert_eq!(h1.get("location"), h2.get("location"));
    assert_eq!(h2.get("idempotent-replayed").unwrap(), "true");
    assert!(h1.get("idempotent-replayed").is_none());
    let id = first["id"].as_str().unwrap();

    let scores = json!({"scores": {"cement-1": 0.75}, "trust": 4.0});
    let path = route(id, "/observations");
    let (status, _, o1) = s
        .post_keyed(OBSERVATIONS, &path, "obs-1", scores.clone())
        .await;
    assert_eq!(status, StatusCode::CREATED, "{o1}");
    let fused = belief(&s, id, "cement-1").await;
    for _ in 0..3 {
        let (status, _, o) = s
            .post_keyed(OBSERVATIONS, &path, "obs-1", scores.clone())
            .await;
        assert_eq!((status, &o), (StatusCode::CREATED, &o1));
    }
    assert_eq!(history(&s, id).await.len(), 1);
    assert_eq!(belief(&s, id, "cement-1").await, fused, "counted once");
    assert_eq!(fused, (1.0 + 3.0, 1.0 + 1.0));

    // The same key with another body is refused, and changes nothing.
    let other = json!({"scores": {"cement-1": 0.25}, "trust": 4.0});
    let (status, _, problem) = s
        .post_keyed(OBSERVATIONS, &path, "obs-1", other.clone())
        .await;
    assert_problem(status, &problem, 422, "idempotency_key_reused");
    assert_eq!(history(&s, id).await.len(), 1);
    // Keys are per session: another session may use the same one.
    let other_id = s.session_with(fixture("cement.site.json")).await;
    let (status, _, _) = s
        .post_keyed(
            OBSERVATIONS,
            &route(&other_id, "/observations"),
            "obs-1",
            other,
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);

    // A request that fails changed nothing, so its key is free to run again.
    let bad = json!({"scores": {"nope": 0.5}});
    for _ in 0..2 {
        let (status, _, p) = s
            .post_keyed(OBSERVATIONS, &path, "obs-2", bad.clone())
            .await;
        assert_problem(status, &p, 422, "unknown_obstacle");
    }
    let (status, _, _) = s.post_keyed(OBSERVATIONS, &path, "obs-2", scores).await;
    assert_eq!(status, StatusCode::CREATED);
    assert_eq!(history(&s, id).await.len(), 2);

    // A key must be 1 to 255 visible characters.
    for bad_key in ["", &"k".repeat(256), "two words"] {
        let (status, _, p) = s
            .post_keyed(
                OBSERVATIONS,
                &path,
                bad_key,
                json!({"scores": {"cement-1": 0.5}}),
            )
            .await;
        assert_eq!(
            (status, code(&p)),
            (StatusCode::BAD_REQUEST, "invalid_idempotency_key"),
            "{bad_key:?}"
        );
    }
    assert_eq!(history(&s, id).await.len(), 2);
}

#[tokio::test]
async fn keys_are_forgotten_after_their_time_to_live() {
    let clock = Arc::new(ManualClock::at(T0));
    let s = Server::on_clock(clock.clone(), |c| c.idempotency_ttl_secs = 60).await;
    let id = s.session_with(fixture("cement.site.json")).await;
    let path = route(&id, "/observations");
    let body = json!({"scores": {"cement-1": 0.5}});
    s.post_keyed(OBSERVATIONS, &path, "k", body.clone()).await;
    clock.advance(Duration::from_secs(59));
    let (_, h, _) = s.post_keyed(OBSERVATIONS, &path, "k", body.clone()).await;
    assert!(h.get("idempotent-replayed").is_some());
    assert_eq!(history(&s, &id).await.len(), 1);
    clock.advance(Duration::from_secs(2));
    let (status, h, _) = s.post_keyed(OBSERVATIONS, &path, "k", body).await;
    assert_eq!(status, StatusCode::CREATED);
    assert!(
        h.get("idempotent-replayed").is_none(),
        "forgotten: it runs again"
    );
    assert_eq!(history(&s, &id).await.len(), 2);
}

#[tokio::test]
async fn evidence_with_a_half_life_ages_and_retraction_stays_exact() {
    let clock = Arc::new(ManualClock::at(T0));
    let s = Server::on_clock(clock.clone(), |_| {}).await;
    let (status, session) = s
        .post(
            SESSIONS,
            SESSIONS,
            json!({"site": fixture("cement.site.json"), "settings": {"half_life_s": 3600.0, "trust": 4.0}}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{session}");
    assert_eq!(session["settings"]["half_life_s"], 3600.0);
    let id = session["id"].as_str().unwrap();
    let path = route(id, "/observations");
    let (_, o) = s
        .post(OBSERVATIONS, &path, json!({"scores": {"cement-1": 1.0}}))
        .await;
    assert_eq!(o["half_life_s"], 3600.0);
    assert_eq!(belief(&s, id, "cement-1").await, (5.0, 1.0));
    let plan = json!({"start": [1.1, 2.5], "goal": [3.9, 2.5]});
    let plans = route(id, "/plans");
    clock.advance(Duration::from_secs(3600));
    assert_eq!(
        belief(&s, id, "cement-1").await,
        (3.0, 1.0),
        "half the counts after one half-life"
    );
    let (_, fresh) = s
        .post("/v1/sessions/{id}/plans", &plans, plan.clone())
        .await;
    clock.advance(Duration::from_secs(3600));
    // Plans see the beliefs of now (asked before anything else reads them):
    // the cement's repulsion has faded.
    let (_, later) = s.post("/v1/sessions/{id}/plans", &plans, plan).await;
    let cost = |p: &Value| p["metrics"]["cost"].as_f64().unwrap();
    assert!(
        cost(&later) < cost(&fresh),
        "{} then {}",
        cost(&fresh),
        cost(&later)
    );
    assert_eq!(belief(&s, id, "cement-1").await, (2.0, 1.0));
    // A reading's own half-life wins over the session's; a lasting reading
    // beside the ageing one.
    let (_, fast) = s
        .post(
            OBSERVATIONS,
            &path,
            json!({"scores": {"cement-1": 0.0}, "half_life_s": 60.0}),
        )
        .await;
    assert_eq!(fast["updates"][0]["before"]["alpha"], 2.0);
    assert_eq!(fast["updates"][0]["after"]["beta"], 5.0);
    clock.advance(Duration::from_secs(60));
    let (alpha, beta) = belief(&s, id, "cement-1").await;
    assert!(
        (alpha - (1.0 + 4.0 * (-7260.0f64 / 3600.0).exp2())).abs() < 1e-12,
        "{alpha}"
    );
    assert_eq!(beta, 1.0 + 2.0);
    // Retracting the first leaves exactly the second, aged.
    let oid = o["id"].as_u64().unwrap();
    let (status, _) = s
        .delete(OBSERVATION, &route(id, &format!("/observations/{oid}")))
        .await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    assert_eq!(belief(&s, id, "cement-1").await, (1.0, 3.0));
    // Out of range.
    let (status, p) = s
        .post(
            OBSERVATIONS,
            &path,
            json!({"scores": {"cement-1": 0.0}, "half_life_s": -1.0}),
        )
        .await;
    assert_problem(status, &p, 422, "invalid_value");
}

#[tokio::test]
async fn a_restarted_server_serves_every_session_as_it_was() {
    let dir = std::env::temp_dir().join(format!("twinpath-restart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let clock = Arc::new(ManualClock::at(T0));
    let data = dir.clone();
    // A snapshot taken at a keyed commit, so that keys and counts must
    // survive compaction as well as the journal.
    let first = Server::on_clock(clock.clone(), move |c| {
        c.data_dir = Some(data);
        // Created + 4 observations: the fourth's commit folds the journal.
        c.snapshot_every = 5;
    })
    .await;
    let id = first.session_with(fixture("cement.site.json")).await;
    let gone = first.session_with(fixture("cement.site.json")).await;
    let path = route(&id, "/observations");
    let (mut ids, mut bodies) = (Vec::new(), Vec::new());
    for (k, score) in [0.125, 0.5, 0.875, 1.0].into_iter().enumerate() {
        let body = json!({"scores": {"cement-1": score, "welding-1": 1.0 - score}, "half_life_s": if k == 1 { json!(600.0) } else { Value::Null }});
        bodies.push(body.clone());
        let (status, _, o) = first
            .post_keyed(OBSERVATIONS, &path, &format!("k{k}"), body)
            .await;
        assert_eq!(status, StatusCode::CREATED, "{o}");
        ids.push(o["id"].as_u64().unwrap());
    }
    first
        .delete(
            OBSERVATION,
            &route(&id, &format!("/observations/{}", ids[2])),
        )
        .await;
    first.delete(SESSION, &route(&gone, "")).await;
    assert!(first.metric("twinpath_journal_append_seconds_count").await > 0.0);
    clock.advance(Duration::from_secs(300));
    let (_, session) = first.get(SESSION, &route(&id, "")).await;
    let before = (
        history(&first, &id).await,
        first.get(OBSTACLES, &route(&id, "/obstacles")).await.1,
    );

    let data = dir.clone();
    let second = Server::on_clock(clock.clone(), move |c| c.data_dir = Some(data)).await;
    assert_eq!(second.get(SESSION, &route(&id, "")).await.1, session);
    assert_eq!(history(&second, &id).await, before.0);
    assert_eq!(
        second.get(OBSTACLES, &route(&id, "/obstacles")).await.1,
        before.1
    );
    assert_eq!(
        second.get(SESSION, &route(&gone, "")).await.0,
        StatusCode::NOT_FOUND
    );
    // A retry after the restart still answers the first response, the one
    // whose commit took the snapshot included.
    assert!(dir.join("sessions").join(&id).join("snapshot").exists());
    for (k, body) in bodies.into_iter().enumerate() {
        let (status, h, o) = second
            .post_keyed(OBSERVATIONS, &path, &format!("k{k}"), body)
            .await;
        assert_eq!(
            (status, o["id"].as_u64()),
            (StatusCode::CREATED, Some(ids[k]))
        );
        assert!(h.get("idempotent-replayed").is_some(), "k{k}");
    }
    assert_eq!(history(&second, &id).await, before.0);
    // New ids continue after the highest ever given, retracted ones included.
    let (_, o) = second
        .post(OBSERVATIONS, &path, json!({"scores": {"cement-1": 0.5}}))
        .await;
    assert_eq!(o["id"].as_u64(), Some(ids[3] + 1));
    std::fs::remove_dir_all(&dir).unwrap();
}
