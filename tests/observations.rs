//! Readings: concurrent observations each counted once, and prompts read by
//! the embedded sensor in each of its languages (or in none: then nothing
//! moves).

mod common;

use common::{
    OBSERVATION, OBSERVATIONS, PLANS, PROMPTS, Server, assert_problem, fixture, obstacle, route,
    work_zone_plan,
};
use reqwest::StatusCode;
use serde_json::{Value, json};

#[tokio::test]
async fn concurrent_observations_all_count_exactly_once() {
    let s = std::sync::Arc::new(Server::start().await);
    let id = s.session_with(fixture("work-zone.site.json")).await;
    let tasks: Vec<_> = (0..50)
        .map(|k| {
            let (s, id) = (s.clone(), id.clone());
            tokio::spawn(async move {
                let score = (k % 11) as f64 / 10.0;
                let (status, _) = s
                    .post(
                        OBSERVATIONS,
                        &route(&id, "/observations"),
                        json!({"scores": {"ws-1": score}, "trust": 2}),
                    )
                    .await;
                assert_eq!(status, StatusCode::CREATED);
                score
            })
        })
        .collect();
    let mut sum = 0.0;
    for t in tasks {
        sum += t.await.unwrap();
    }
    let ws = obstacle(&s, &id, "ws-1").await;
    assert!((ws["alpha"].as_f64().unwrap() - (1.0 + 2.0 * sum)).abs() < 1e-9);
    assert!((ws["beta"].as_f64().unwrap() - (1.0 + 2.0 * (50.0 - sum))).abs() < 1e-9);
    let (_, history) = s.get(OBSERVATIONS, &route(&id, "/observations")).await;
    let ids: std::collections::BTreeSet<u64> = history["observations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_u64().unwrap())
        .collect();
    assert_eq!(ids, (1..=50).collect());
}

#[tokio::test]
async fn the_paper_scenario_through_prompts_and_the_embedded_sensor() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let say = |text: &str| json!({"text": text, "source": "foreman"});
    let (status, empty) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            say("The work zone is empty today; proceed to your destination."),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{empty}");
    assert_eq!(
        (empty["kind"].as_str(), empty["sensor"].as_str()),
        (Some("prompt"), Some("lexicon"))
    );
    assert_eq!(
        empty["updates"].as_array().unwrap().len(),
        15,
        "every obstacle read"
    );
    assert!(empty["missing"].as_array().unwrap().is_empty());
    assert!(empty["reasons"]["ws-1"].as_str().unwrap().contains("empty"));
    let (_, calm) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    let (status, _) = s.delete(OBSERVATION, &route(&id, "/observations/1")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let (status, busy) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            say("The work zone is busy today; proceed to your destination."),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{busy}");
    let score = |o: &Value| o["scores"]["ws-1"].as_f64().unwrap();
    assert!(score(&busy) > 0.6 && score(&empty) < 0.4);
    let (_, alarmed) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    let len = |v: &Value| v["metrics"]["length"].as_f64().unwrap();
    assert!(
        len(&alarmed) > 1.02 * len(&calm),
        "the busy prompt detours: {} vs {}",
        len(&alarmed),
        len(&calm)
    );
    // Samples of a deterministic sensor agree.
    let (_, sampled) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "welding near the wall", "samples": 3}),
        )
        .await;
    assert_eq!(sampled["score_sd"]["ws-1"], 0.0);
    // An unconfigured language model is a clear 422, and changes nothing.
    let before = obstacle(&s, &id, "ws-1").await;
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "busy", "sensor": "llm"}),
        )
        .await;
    assert_problem(status, &problem, 422, "sensor_not_configured");
    assert_eq!(obstacle(&s, &id, "ws-1").await, before);
}

/// Every obstacle's belief in the session, by id.
async fn beliefs(s: &Server, id: &str) -> Value {
    let (_, obstacles) = s.get(common::OBSTACLES, &route(id, "/obstacles")).await;
    obstacles
}

#[tokio::test]
async fn prompts_in_spanish_and_german_read_in_their_language() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    for (text, language) in [
        (
            "La estación de trabajo está ocupada hoy, ve a tu destino.",
            "Spanish",
        ),
        (
            "Der Arbeitsplatz ist heute belegt, fahre zum Ziel.",
            "German",
        ),
    ] {
        let (status, o) = s
            .post(PROMPTS, &route(&id, "/prompts"), json!({"text": text}))
            .await;
        assert_eq!(status, StatusCode::CREATED, "{o}");
        assert!(o["scores"]["ws-1"].as_f64().unwrap() > 0.6, "{text}: {o}");
        let reason = o["reasons"]["ws-1"].as_str().unwrap();
        assert!(reason.ends_with(&format!("read in {language}")), "{reason}");
        // Only the workstation is spoken of: the rest is silence, not fused.
        let missing = o["missing"].as_array().unwrap();
        let updates = o["updates"].as_array().unwrap();
        assert_eq!(updates.len(), 1, "{o}");
        assert_eq!(updates[0]["obstacle"], "ws-1", "{o}");
        assert_eq!(missing.len(), 14, "every wall is missing: {o}");
        assert!(missing.contains(&json!("wall-2")), "{o}");
    }
}

#[tokio::test]
async fn a_prompt_in_another_language_moves_no_belief() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let before = beliefs(&s, &id).await;
    let every: Vec<Value> = before["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].clone())
        .collect();
    for body in [
        json!({"text": "Le poste de travail est très occupé aujourd'hui, attention."}),
        json!({"text": "Рабочая зона сегодня очень занята."}),
        // English forced to read as German.
        json!({"text": "The work zone is busy today.", "language": "de"}),
    ] {
        let (status, o) = s.post(PROMPTS, &route(&id, "/prompts"), body.clone()).await;
        assert_eq!(status, StatusCode::CREATED, "{o}");
        assert_eq!(o["missing"].as_array().unwrap(), &every, "{body}");
        assert!(o["scores"].as_object().unwrap().is_empty(), "{o}");
        assert!(o["updates"].as_array().unwrap().is_empty(), "{o}");
        let reason = o["reasons"]["ws-1"].as_str().unwrap();
        assert!(reason.starts_with("not read"), "{reason}");
        assert!(o["note"].as_str().unwrap().starts_with("not read"), "{o}");
    }
    assert_eq!(beliefs(&s, &id).await, before, "no belief moved");
    // The same English prompt, told it is English, reads.
    let (_, o) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "The work zone is busy today.", "language": "en"}),
        )
        .await;
    assert!(o["scores"]["ws-1"].as_f64().unwrap() > 0.6, "{o}");
}

#[tokio::test]
async fn a_language_the_lexicon_does_not_read_cannot_be_asked_for() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "Le chantier est vide.", "language": "fr"}),
        )
        .await;
    assert_problem(status, &problem, 400, "malformed_json");
    assert_eq!(problem["pointer"], "/language", "{problem}");
}
