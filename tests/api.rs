//! The HTTP service end to end: a real server on port 0, a real client, every
//! response body checked against `openapi.yaml`.

mod common;

use common::{Server, code, fixture, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

const SESSION: &str = "/v1/sessions/{id}";
const SITE: &str = "/v1/sessions/{id}/site";
const OBSTACLES: &str = "/v1/sessions/{id}/obstacles";
const OBSERVATIONS: &str = "/v1/sessions/{id}/observations";
const OBSERVATION: &str = "/v1/sessions/{id}/observations/{oid}";
const PROMPTS: &str = "/v1/sessions/{id}/prompts";
const PLANS: &str = "/v1/sessions/{id}/plans";
const COSTMAP: &str = "/v1/sessions/{id}/costmap.png";

fn work_zone_plan() -> Value {
    json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "baseline": true})
}

/// `base` with the fields of `extra` added or replaced.
fn merged(mut base: Value, extra: Value) -> Value {
    base.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    base
}

async fn obstacle(server: &Server, id: &str, obstacle: &str) -> Value {
    let (status, body) = server.get(OBSTACLES, &route(id, "/obstacles")).await;
    assert_eq!(status, StatusCode::OK);
    body["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == obstacle)
        .unwrap()
        .clone()
}

#[tokio::test]
async fn operations_routes_answer() {
    let s = Server::start().await;
    assert_eq!(
        s.get("/healthz", "/healthz").await,
        (StatusCode::OK, json!({"status": "ok"}))
    );
    let (status, headers, _) = s
        .send(Method::GET, "/openapi.yaml", "/openapi.yaml", None)
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/yaml");
    let id = s.session_with(fixture("work-zone.site.json")).await;
    s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    let text = s.text("/metrics").await;
    for metric in [
        "twinpath_http_requests_total",
        "twinpath_http_request_duration_seconds",
        "twinpath_plans_total",
        "twinpath_plan_expansions",
    ] {
        assert!(text.contains(metric), "{metric} missing from /metrics");
    }
    assert!(
        text.contains(r#"route="/v1/sessions/{id}/plans""#),
        "per-route labels"
    );
}

#[tokio::test]
async fn the_busy_scenario_end_to_end() {
    let s = Server::start().await;
    let (status, headers, created) = s
        .send(
            Method::POST,
            "/v1/sessions",
            "/v1/sessions",
            Some(json!({"name": "lab", "settings": {"trust": 5}})),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
    let id = created["id"].as_str().unwrap().to_string();
    assert_eq!(headers["location"], format!("/v1/sessions/{id}").as_str());
    assert!(created["site"].is_null());
    let (status, _, uploaded) = s
        .send(
            Method::PUT,
            SITE,
            &route(&id, "/site"),
            Some(fixture("work-zone.site.json")),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 15);

    let (_, prior) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    let walls: Vec<String> = (2..=16)
        .filter(|k| *k != 15 && *k != 1)
        .map(|k| format!("wall-{k}"))
        .collect();
    let reading = |ws: f64| {
        let mut scores: serde_json::Map<String, Value> =
            walls.iter().map(|w| (w.clone(), json!(0.2))).collect();
        scores.insert("ws-1".into(), json!(ws));
        json!({"scores": scores, "source": "foreman"})
    };
    // "The work zone is empty today": workstation 0.1, walls 0.2.
    let (status, empty) = s
        .post(OBSERVATIONS, &route(&id, "/observations"), reading(0.1))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{empty}");
    let (_, calm) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    let (status, _) = s.delete(OBSERVATION, &route(&id, "/observations/1")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    // "The work zone is busy today": workstation 1.0.
    let (status, obs) = s
        .post(OBSERVATIONS, &route(&id, "/observations"), reading(1.0))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{obs}");
    let ws_update = obs["updates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|u| u["obstacle"] == "ws-1")
        .unwrap();
    assert_eq!(
        ws_update["before"],
        json!({"alpha": 1.0, "beta": 1.0, "mean": 0.5}),
        "the empty reading was retracted exactly"
    );
    assert_eq!(ws_update["after"]["alpha"], 6.0);
    assert!(obs["missing"].as_array().unwrap().is_empty());
    let ws = obstacle(&s, &id, "ws-1").await;
    assert!((ws["mean"].as_f64().unwrap() - 6.0 / 7.0).abs() < 1e-12);
    assert!((ws["gain"].as_f64().unwrap() - 6.0 / 7.0).abs() < 1e-12);

    let (status, busy) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    assert_eq!(status, StatusCode::OK, "{busy}");
    let len = |v: &Value| v["metrics"]["length"].as_f64().unwrap();
    let mean_clearance = |v: &Value| v["metrics"]["mean_clearance"].as_f64().unwrap();
    assert!(
        len(&busy) > 1.02 * len(&calm),
        "the busy path detours: {} vs {}",
        len(&busy),
        len(&calm)
    );
    assert!(mean_clearance(&busy) > mean_clearance(&calm));
    assert!(
        len(&calm) <= 1.05 * len(&calm["baseline"]),
        "the empty path stays near the baseline"
    );
    assert_eq!(busy["baseline"]["metrics"]["suboptimality_bound"], 1.0);
    // Either informed heuristic keeps MHA*'s bound against the optimum; the
    // paper's (h1 = F) pays for it with a flood of expansions.
    let with = |extra: Value| merged(work_zone_plan(), extra);
    let (_, paper) = s
        .post(
            PLANS,
            &route(&id, "/plans"),
            with(json!({"heuristic": "potential"})),
        )
        .await;
    let (_, optimum) = s
        .post(
            PLANS,
            &route(&id, "/plans"),
            with(json!({"algorithm": "dijkstra"})),
        )
        .await;
    let cost = |v: &Value| v["metrics"]["cost"].as_f64().unwrap();
    let expansions = |v: &Value| v["metrics"]["expansions"].as_u64().unwrap();
    for plan in [&busy, &paper] {
        assert!(cost(plan) <= 2.0 * cost(&optimum) + 1e-9);
        assert!(cost(plan) >= cost(&optimum) - 1e-9);
    }
    assert!(
        expansions(&paper) > 3 * expansions(&busy),
        "{} vs {}",
        expansions(&paper),
        expansions(&busy)
    );
    assert_eq!(
        calm["baseline"]["path"], busy["baseline"]["path"],
        "the baseline ignores beliefs"
    );

    let (status, headers, _) = s
        .send(
            Method::GET,
            COSTMAP,
            &route(
                &id,
                "/costmap.png?layer=combined&scale=2&start=7.8,11.25&goal=11.86,11.66",
            ),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "image/png");
    let png = s
        .client
        .get(format!(
            "{}{}",
            s.base,
            route(&id, "/costmap.png?layer=occupancy")
        ))
        .send()
        .await
        .unwrap()
        .bytes()
        .await
        .unwrap();
    let info = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .unwrap()
        .info()
        .clone();
    assert_eq!((info.width, info.height), (251, 159), "one pixel per cell");

    let (_, history) = s.get(OBSERVATIONS, &route(&id, "/observations")).await;
    assert_eq!(history["observations"].as_array().unwrap().len(), 1);
    assert_eq!(history["observations"][0]["id"], 2);
    let (status, _) = s.delete(OBSERVATION, &route(&id, "/observations/2")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let ws = obstacle(&s, &id, "ws-1").await;
    assert_eq!(
        (ws["alpha"].as_f64(), ws["beta"].as_f64()),
        (Some(1.0), Some(1.0)),
        "retraction is exact"
    );
    let (_, again) = s.post(PLANS, &route(&id, "/plans"), work_zone_plan()).await;
    assert_eq!(again["path"], prior["path"]);

    let (status, _) = s.delete(SESSION, &route(&id, "")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let (status, body) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(
        (status, code(&body)),
        (StatusCode::NOT_FOUND, "unknown_session")
    );
}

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
async fn bad_input_gets_the_documented_problem_and_changes_nothing() {
    let s = Server::start().await;
    let id = s.session_with(fixture("work-zone.site.json")).await;
    let obs = route(&id, "/observations");
    let cases = [
        (
            json!({"scores": {"ws-1": "high"}}),
            StatusCode::BAD_REQUEST,
            "malformed_json",
        ),
        (
            json!({"scores": {"ws-1": 1.5}}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_value",
        ),
        (
            json!({"scores": {"ws-1": 0.5}, "trust": -1}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_value",
        ),
        (
            json!({"scores": {"ws-1": 0.5, "nope": 0.5}}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "unknown_obstacle",
        ),
        (
            json!({"scores": {}}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_value",
        ),
        (
            json!({"scores": {"ws-1": 0.5}, "extra": 1}),
            StatusCode::BAD_REQUEST,
            "malformed_json",
        ),
    ];
    for (body, status, expected) in cases {
        let (got, problem) = s.post(OBSERVATIONS, &obs, body.clone()).await;
        assert_eq!((got, code(&problem)), (status, expected), "{body}");
    }
    let (_, problem) = s
        .post(OBSERVATIONS, &obs, json!({"scores": {"ws-1": "high"}}))
        .await;
    assert_eq!(problem["pointer"], "scores.ws-1");
    let ws = obstacle(&s, &id, "ws-1").await;
    assert_eq!(
        (ws["alpha"].as_f64(), ws["beta"].as_f64()),
        (Some(1.0), Some(1.0)),
        "nothing was half-applied"
    );
    let (_, history) = s.get(OBSERVATIONS, &route(&id, "/observations")).await;
    assert!(history["observations"].as_array().unwrap().is_empty());

    // Raw bytes that are not JSON at all.
    let res = s
        .client
        .post(format!("{}{obs}", s.base))
        .header("content-type", "application/json")
        .body("{not json")
        .send()
        .await
        .unwrap();
    let (status, _, problem) = s.judge(Method::POST, OBSERVATIONS, res).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json")
    );

    let plans = route(&id, "/plans");
    let plan_cases = [
        (
            json!({"start": [-50, 0], "goal": [11.86, 11.66]}),
            "start_outside",
        ),
        (
            json!({"start": [7.8, 11.25], "goal": [500, 0]}),
            "goal_outside",
        ),
        (
            json!({"start": [9.8, 11.23], "goal": [11.86, 11.66]}),
            "start_blocked",
        ),
        (
            json!({"start": [7.8, 11.25], "goal": [9.8, 11.23]}),
            "goal_blocked",
        ),
        (
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "w1": 0.5}),
            "invalid_value",
        ),
        (
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "gamma": -1}),
            "invalid_value",
        ),
    ];
    for (body, expected) in plan_cases {
        let (status, problem) = s.post(PLANS, &plans, body.clone()).await;
        assert_eq!(
            (status, code(&problem)),
            (StatusCode::UNPROCESSABLE_ENTITY, expected),
            "{body}"
        );
    }
    for wrong in [json!({"connectivity": 6}), json!({"heuristic": "fastest"})] {
        let body = merged(
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66]}),
            wrong.clone(),
        );
        let (status, problem) = s.post(PLANS, &plans, body).await;
        assert_eq!(
            (status, code(&problem)),
            (StatusCode::BAD_REQUEST, "malformed_json"),
            "{wrong}"
        );
    }

    let res = s
        .client
        .get(format!("{}{}", s.base, route(&id, "/observations/99")))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    let res = s
        .client
        .get(format!("{}/v2/nothing", s.base))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::NOT_FOUND);
    assert_eq!(code(&res.json::<Value>().await.unwrap()), "not_found");
    let (status, problem) = s.delete(OBSERVATION, &route(&id, "/observations/99")).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::NOT_FOUND, "unknown_observation")
    );
    let (status, problem) = s.get(COSTMAP, &route(&id, "/costmap.png?layer=heat")).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_query")
    );
    let (status, problem) = s.get(COSTMAP, &route(&id, "/costmap.png?start=1,1")).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_value")
    );
}

#[tokio::test]
async fn a_site_cut_in_two_has_no_path() {
    let s = Server::start().await;
    let site = json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [4, 3]},
        "obstacles": [{"id": "w", "family": "Walls", "footprint": {"type": "Rectangle", "center": [2, 1.5], "size": [0.1, 3.2]}}]});
    let id = s.session_with(site).await;
    let (status, problem) = s
        .post(
            PLANS,
            &route(&id, "/plans"),
            json!({"start": [0.5, 1.5], "goal": [3.5, 1.5]}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "no_path")
    );
}

#[tokio::test]
async fn invalid_sites_are_refused_naming_the_fault() {
    let s = Server::with(|c| c.max_cells = 100_000).await;
    let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    let id = created["id"].as_str().unwrap().to_string();
    let put = |body: Value| {
        let (s, path) = (&s, route(&id, "/site"));
        async move { s.send(Method::PUT, SITE, &path, Some(body)).await }
    };
    let rect = |id: &str| json!({"id": id, "family": "F", "footprint": {"type": "Rectangle", "center": [1, 1], "size": [1, 1]}});
    let (status, _, problem) = put(json!({"obstacles": [rect("a"), rect("a")]})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_site")
    );
    assert!(problem["detail"].as_str().unwrap().contains("`a`"));
    let (status, _, problem) = put(json!({"resolution": 0, "obstacles": [rect("a")]})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_site")
    );
    let (status, _, problem) = put(json!({"resolution": 0.001, "obstacles": [rect("a")]})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "grid_too_large")
    );
    let (status, _, problem) = put(json!({"obstacles": [{"id": "b", "family": "F", "footprint": {"type": "Polygon", "coordinates": [[[0,0],[1,1],[1,0],[0,1]]]}}]})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_site")
    );
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("crosses itself")
    );
    let (status, _, problem) =
        put(json!({"obstacles": [{"id": "c", "family": "F", "footprint": {"type": "Hexagon"}}]}))
            .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json")
    );
    assert_eq!(problem["pointer"], "obstacles[0].footprint.type");
    let (status, problem) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", "ISO-10303-21;")
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_ifc")
    );
    // A nested site on create names its path under `site`.
    let (status, problem) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"site": {"obstacles": [{"id": 3}]}}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json")
    );
    assert!(
        problem["pointer"]
            .as_str()
            .unwrap()
            .starts_with("site.obstacles[0]"),
        "{problem}"
    );
    let (status, problem) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"settings": {"w1": 0.2}}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_value")
    );
    // Nothing above touched the session.
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert!(session["site"].is_null());
    let (status, problem) = s.get(OBSTACLES, &route(&id, "/obstacles")).await;
    assert_eq!((status, code(&problem)), (StatusCode::CONFLICT, "no_site"));
}

#[tokio::test]
async fn limits_are_enforced() {
    let s = Server::with(|c| {
        c.max_body_bytes = 2048;
        c.max_sessions = 2;
        c.max_prompt_bytes = 32;
    })
    .await;
    let big = json!({"name": "x".repeat(4096)});
    let (status, problem) = s.post("/v1/sessions", "/v1/sessions", big).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large")
    );
    let site =
        json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [2, 2]}, "obstacles": []});
    let id = s.session_with(site.clone()).await;
    s.session_with(site.clone()).await;
    let (status, problem) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::TOO_MANY_REQUESTS, "session_limit")
    );
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "the site is very busy today, keep away from everything"}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::PAYLOAD_TOO_LARGE, "prompt_too_long")
    );
    let (status, problem) = s
        .post(PROMPTS, &route(&id, "/prompts"), json!({"text": "   "}))
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "empty_prompt")
    );
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "busy", "samples": 0}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_value")
    );
}

#[tokio::test]
async fn the_paper_scenario_through_prompts_and_the_embedded_sensor() {
    let s = Server::start().await;
    let id = s.session_with(fixture("work-zone.site.json")).await;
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
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "sensor_not_configured")
    );
    assert_eq!(obstacle(&s, &id, "ws-1").await, before);
}

#[tokio::test]
async fn api_keys_guard_v1_only() {
    let s = Server::with(|c| c.api_keys = vec!["s3cret".into(), "other".into()]).await;
    let url = |p: &str| format!("{}{p}", s.base);
    for (auth, expected) in [
        (None, StatusCode::UNAUTHORIZED),
        (Some("Bearer wrong"), StatusCode::UNAUTHORIZED),
        (Some("Bearer other"), StatusCode::CREATED),
    ] {
        let mut req = s.client.post(url("/v1/sessions")).json(&json!({}));
        if let Some(a) = auth {
            req = req.header("authorization", a);
        }
        let res = req.send().await.unwrap();
        if expected == StatusCode::UNAUTHORIZED {
            assert_eq!(res.headers()["www-authenticate"], "Bearer");
        }
        let (status, _, body) = s.judge(Method::POST, "/v1/sessions", res).await;
        assert_eq!(status, expected, "{auth:?}: {body}");
        if status == StatusCode::UNAUTHORIZED {
            assert_eq!(code(&body), "unauthorized");
            assert!(
                !body.to_string().contains("s3cret"),
                "keys never appear in answers"
            );
        }
    }
    for open in ["/healthz", "/openapi.yaml", "/metrics"] {
        assert_eq!(
            s.client.get(url(open)).send().await.unwrap().status(),
            StatusCode::OK,
            "{open}"
        );
    }
}

#[tokio::test]
async fn a_new_site_keeps_the_history_by_obstacle_id() {
    let s = Server::start().await;
    let id = s.session_with(fixture("work-zone.site.json")).await;
    s.post(
        OBSERVATIONS,
        &route(&id, "/observations"),
        json!({"scores": {"ws-1": 1.0, "wall-2": 0.0}}),
    )
    .await;
    // The same layout without wall 2.
    let mut site = fixture("work-zone.site.json");
    site["obstacles"]
        .as_array_mut()
        .unwrap()
        .retain(|o| o["id"] != "wall-2");
    let (status, _, uploaded) = s
        .send(Method::PUT, SITE, &route(&id, "/site"), Some(site))
        .await;
    assert_eq!(
        (status, uploaded["replayed"].as_u64()),
        (StatusCode::OK, Some(1))
    );
    assert_eq!(obstacle(&s, &id, "ws-1").await["alpha"], 6.0);
    let (status, _) = s.delete(OBSERVATION, &route(&id, "/observations/1")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    assert_eq!(obstacle(&s, &id, "ws-1").await["alpha"], 1.0);
}

#[tokio::test]
async fn session_settings_apply_to_beliefs_and_plans() {
    let s = Server::start().await;
    let settings = json!({"prior": {"alpha": 2, "beta": 3}, "trust": 10, "gamma": 0, "algorithm": "dijkstra", "connectivity": 4});
    let (status, created) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"settings": settings, "site": fixture("work-zone.site.json")}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    assert_eq!(created["settings"]["connectivity"], 4);
    assert_eq!(created["settings"]["algorithm"], "dijkstra");
    let id = created["id"].as_str().unwrap().to_string();
    assert_eq!(
        (obstacle(&s, &id, "ws-1").await["alpha"].as_f64()),
        Some(2.0)
    );
    let (_, obs) = s
        .post(
            OBSERVATIONS,
            &route(&id, "/observations"),
            json!({"scores": {"ws-1": 1.0}}),
        )
        .await;
    assert_eq!(obs["trust"], 10.0);
    assert_eq!(obs["updates"][0]["after"]["alpha"], 12.0);
    let (_, plan) = s
        .post(
            PLANS,
            &route(&id, "/plans"),
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "baseline": true}),
        )
        .await;
    assert_eq!(plan["algorithm"], "dijkstra");
    // γ = 0 on a 4-connected grid: the plan is the (4-connected) shortest path.
    assert!(
        (plan["metrics"]["length"].as_f64().unwrap()
            - plan["baseline"]["metrics"]["length"].as_f64().unwrap())
        .abs()
            < 1e-9
    );
}

#[tokio::test]
async fn a_site_upload_that_times_out_changes_nothing() {
    let s = Server::with(|c| c.request_timeout_secs = 1).await;
    let (_, created) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"settings": {"influence_radius": 10}}),
        )
        .await;
    let id = created["id"].as_str().unwrap().to_string();
    // 6,000 obstacles, each touching a 20 m wide square of 0.05 m cells: seconds of work.
    let obstacles: Vec<Value> = (0..6000)
        .map(|i| {
            let (x, y) = (5.0 + (i % 90) as f64, 5.0 + (i / 90) as f64);
            json!({"id": format!("o{i}"), "family": "F", "footprint": {"type": "Rectangle", "center": [x, y], "size": [0.5, 0.5]}})
        })
        .collect();
    let site = json!({"resolution": 0.05, "bounds": {"min": [0, 0], "max": [100, 100]}, "obstacles": obstacles});
    let (status, _, problem) = s
        .send(Method::PUT, SITE, &route(&id, "/site"), Some(site))
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::SERVICE_UNAVAILABLE, "timeout")
    );
    // Long after the build would have finished, the session still has no site.
    tokio::time::sleep(std::time::Duration::from_secs(4)).await;
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert!(session["site"].is_null(), "a timed-out upload was applied");
    let metrics = s.text("/metrics").await;
    assert!(metrics.contains(r#"status="503""#), "timeouts are counted");
}

#[tokio::test]
async fn cors_answers_only_for_configured_origins_and_the_scheme_is_case_insensitive() {
    let preflight = |s: &Server| {
        s.client
            .request(Method::OPTIONS, format!("{}/v1/sessions", s.base))
            .header("origin", "https://dash.example")
            .header("access-control-request-method", "POST")
            .send()
    };
    let closed = Server::start().await;
    let res = preflight(&closed).await.unwrap();
    assert!(res.headers().get("access-control-allow-origin").is_none());
    let open = Server::with(|c| {
        c.cors_origins = vec!["https://dash.example".into()];
        c.api_keys = vec!["k1".into()];
    })
    .await;
    let res = preflight(&open).await.unwrap();
    assert_eq!(
        res.headers()["access-control-allow-origin"],
        "https://dash.example"
    );
    let res = open
        .client
        .post(format!("{}/v1/sessions", open.base))
        .header("origin", "https://dash.example")
        .header("authorization", "bearer k1")
        .json(&json!({}))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::CREATED);
    let exposed = res.headers()["access-control-expose-headers"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(
        exposed.contains("location") && exposed.contains("x-request-id"),
        "{exposed}"
    );
}

#[tokio::test]
async fn geojson_out_and_in_is_the_same_site_and_plans_draw_as_linestrings() {
    let s = Server::start().await;
    let a = s.session_with(fixture("work-zone.site.json")).await;
    let (status, headers, doc) = s
        .send(
            Method::GET,
            "/v1/sessions/{id}/site.geojson",
            &route(&a, "/site.geojson"),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/geo+json");
    assert_eq!(doc["features"].as_array().unwrap().len(), 15);
    assert_eq!(doc["features"][0]["properties"]["mean"], 0.5);

    // Back in, once by media type and once by `format` under a media type
    // that says nothing.
    let mut ids = Vec::new();
    for (media, query) in [
        ("application/geo+json", ""),
        ("text/plain", "?format=geojson"),
    ] {
        let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
        let b = created["id"].as_str().unwrap().to_string();
        let path = format!("{}{query}", route(&b, "/site"));
        let (status, uploaded) = s.put_raw(SITE, &path, media, doc.to_string()).await;
        assert_eq!(status, StatusCode::OK, "{uploaded}");
        ids.push(b);
    }
    let view = |v: Value| -> Vec<Value> {
        v["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| json!([o["id"], o["family"], o["name"], o["kind"], o["base_gain"]]))
            .collect()
    };
    let original = view(s.get(OBSTACLES, &route(&a, "/obstacles")).await.1);
    let reference = s.bytes(&route(&a, "/costmap.png?layer=occupancy")).await;
    for b in &ids {
        assert_eq!(
            view(s.get(OBSTACLES, &route(b, "/obstacles")).await.1),
            original
        );
        // Rectangles come back as polygons: the same cells are blocked.
        assert!(
            s.bytes(&route(b, "/costmap.png?layer=occupancy")).await == reference,
            "the same occupancy"
        );
        let (_, pa) = s.post(PLANS, &route(&a, "/plans"), work_zone_plan()).await;
        let (_, pb) = s.post(PLANS, &route(b, "/plans"), work_zone_plan()).await;
        // The field agrees to the last bits only, so equal-cost paths may
        // break ties differently; their cost is the same.
        let cost = |v: &Value| v["metrics"]["cost"].as_f64().unwrap();
        assert!((cost(&pa) - cost(&pb)).abs() < 1e-9, "the same plan cost");
    }

    // A plan as GeoJSON: the plan, then the baseline, with their metrics.
    let res = s
        .client
        .post(format!("{}{}?format=geojson", s.base, route(&a, "/plans")))
        .json(&work_zone_plan())
        .send()
        .await
        .unwrap();
    let (status, headers, lines) = s.judge(Method::POST, PLANS, res).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/geo+json");
    let (_, plain) = s.post(PLANS, &route(&a, "/plans"), work_zone_plan()).await;
    assert_eq!(
        lines["features"][0]["geometry"]["coordinates"],
        plain["path"]
    );
    assert_eq!(lines["features"][1]["properties"]["role"], "baseline");
    assert_eq!(
        lines["features"][1]["geometry"]["coordinates"],
        plain["baseline"]["path"]
    );

    // Faults name the feature; an unknown media type is a 415.
    let mut bad = doc.clone();
    bad["features"][3]["geometry"] = json!({"type": "LineString", "coordinates": [[0, 0], [1, 1]]});
    let (status, problem) = s
        .put_raw(
            SITE,
            &route(&a, "/site"),
            "application/geo+json",
            bad.to_string(),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json")
    );
    assert_eq!(problem["pointer"], "features[3].geometry");
    let (status, problem) = s
        .put_raw(SITE, &route(&a, "/site"), "text/csv", "x,y")
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNSUPPORTED_MEDIA_TYPE, "unsupported_media_type")
    );
}

#[tokio::test]
async fn nav2_maps_show_the_grid_top_row_first() {
    let s = Server::start().await;
    let id = s.session_with(fixture("work-zone.site.json")).await;
    let (status, headers, _) = s
        .send(
            Method::GET,
            "/v1/sessions/{id}/nav2/map.yaml",
            &route(&id, "/nav2/map.yaml"),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/yaml");
    let yaml: Value = serde_yaml::from_str(&s.text(&route(&id, "/nav2/map.yaml")).await).unwrap();
    assert_eq!(yaml["image"], "map.pgm");
    assert_eq!(yaml["mode"], "trinary");
    assert_eq!(yaml["resolution"], 0.05);
    let origin: Vec<f64> = serde_json::from_value(yaml["origin"].clone()).unwrap();
    let pgm = s.bytes(&route(&id, "/nav2/map.pgm")).await;
    let header = b"P5\n# twinpath\n251 159\n255\n";
    assert_eq!(&pgm[..header.len()], header);
    let pixels = &pgm[header.len()..];
    assert_eq!(pixels.len(), 251 * 159);
    // The pixel of a world point: column from the left, row from the top.
    let at = |img: &[u8], x: f64, y: f64| {
        let col = ((x - origin[0]) / 0.05).floor() as usize;
        let row = 158 - ((y - origin[1]) / 0.05).floor() as usize;
        img[row * 251 + col]
    };
    assert_eq!(at(pixels, 9.8, 11.23), 0, "the workstation is occupied");
    assert_eq!(at(pixels, 7.8, 11.25), 254, "the start is free");
    assert!(pixels.iter().all(|p| *p == 0 || *p == 254), "trinary");

    let calm = s.bytes(&route(&id, "/nav2/costmap.pgm")).await;
    s.post(
        OBSERVATIONS,
        &route(&id, "/observations"),
        json!({"scores": {"ws-1": 1.0}}),
    )
    .await;
    let busy = s.bytes(&route(&id, "/nav2/costmap.pgm")).await;
    let (calm, busy) = (&calm[header.len()..], &busy[header.len()..]);
    assert_eq!(at(busy, 9.8, 11.23), 254, "lethal inside");
    // The map shows the footprints; the costmap adds the robot radius.
    let count = |img: &[u8], v: u8| img.iter().filter(|p| **p == v).count();
    assert!(
        count(pixels, 0) < count(busy, 254),
        "{} vs {}",
        count(pixels, 0),
        count(busy, 254)
    );
    assert!(busy.iter().all(|p| *p <= 252 || *p == 254));
    // Beside the workstation the busy reading raises the cost.
    assert!(
        at(busy, 9.8, 10.6) > at(calm, 9.8, 10.6),
        "{} vs {}",
        at(busy, 9.8, 10.6),
        at(calm, 9.8, 10.6)
    );
}

/// A zip of `files` (name, bytes), deflated.
fn zipped(files: &[(&str, &[u8])]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut out);
        for (name, bytes) in files {
            zip.start_file(*name, zip::write::SimpleFileOptions::default())
                .unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
    }
    out.into_inner()
}

#[tokio::test]
async fn a_nav2_map_out_and_in_is_the_same_map_alone_or_under_obstacles() {
    let s = Server::start().await;
    let a = s.session_with(fixture("work-zone.site.json")).await;
    let yaml = s.bytes(&route(&a, "/nav2/map.yaml")).await;
    let pgm = s.bytes(&route(&a, "/nav2/map.pgm")).await;
    let put = |id: String, media: String, body: Vec<u8>| {
        let (s, path) = (&s, route(&id, "/site"));
        async move { s.put_raw(SITE, &path, &media, body).await }
    };
    let new_session = || async {
        let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
        created["id"].as_str().unwrap().to_string()
    };

    // Alone, zipped: the same map comes back out, and the robot plans on it.
    let b = new_session().await;
    let body = zipped(&[("maps/map.yaml", &yaml), ("maps/map.pgm", &pgm)]);
    let (status, uploaded) = put(b.clone(), "application/zip".into(), body).await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 0);
    assert!(
        s.bytes(&route(&b, "/nav2/map.pgm")).await == pgm,
        "the same map"
    );
    let (status, plan) = s.post(PLANS, &route(&b, "/plans"), work_zone_plan()).await;
    assert_eq!(status, StatusCode::OK, "{plan}");
    let (status, problem) = s
        .post(
            PLANS,
            &route(&b, "/plans"),
            json!({"start": [9.8, 11.23], "goal": [11.86, 11.66]}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "start_blocked"),
        "the map's pixels block: {problem}"
    );

    // Under semantic obstacles, as multipart: the workstation has a belief,
    // the walls come from the map.
    let c = new_session().await;
    let mut site = fixture("work-zone.site.json");
    site["obstacles"] = json!([site["obstacles"][0].clone()]);
    site.as_object_mut().unwrap().remove("bounds");
    let boundary = "twinpath-test-boundary";
    let mut body = Vec::new();
    for (name, media, bytes) in [
        ("map", "application/yaml", yaml.clone()),
        ("image", "image/x-portable-graymap", pgm.clone()),
        ("site", "application/json", site.to_string().into_bytes()),
    ] {
        body.extend(
            format!(
                "--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"; filename=\"{name}\"\r\nContent-Type: {media}\r\n\r\n"
            )
            .into_bytes(),
        );
        body.extend(bytes);
        body.extend(b"\r\n");
    }
    body.extend(format!("--{boundary}--\r\n").into_bytes());
    let (status, uploaded) = put(
        c.clone(),
        format!("multipart/form-data; boundary={boundary}"),
        body,
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 1);
    assert!(
        s.bytes(&route(&c, "/nav2/map.pgm")).await == pgm,
        "the same map under the obstacles"
    );
    let (_, observed) = s
        .post(
            OBSERVATIONS,
            &route(&c, "/observations"),
            json!({"scores": {"ws-1": 1.0}}),
        )
        .await;
    assert_eq!(observed["updates"][0]["obstacle"], "ws-1");

    // Faults: no image, a rotated map, an image that is not one.
    let rotated = String::from_utf8(yaml.clone())
        .unwrap()
        .replace(", 0.0]", ", 0.5]");
    for (files, expected) in [
        (vec![("map.yaml", yaml.clone())], "no image"),
        (
            vec![("map.yaml", rotated.into_bytes()), ("map.pgm", pgm.clone())],
            "yaw",
        ),
        (
            vec![("map.yaml", yaml.clone()), ("map.pgm", b"GIF89a".to_vec())],
            "neither PGM",
        ),
    ] {
        let files: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (*n, b.as_slice())).collect();
        let (status, problem) = put(c.clone(), "application/zip".into(), zipped(&files)).await;
        assert_eq!(
            (status, code(&problem)),
            (StatusCode::UNPROCESSABLE_ENTITY, "invalid_map")
        );
        assert!(
            problem["detail"].as_str().unwrap().contains(expected),
            "{problem}"
        );
    }
    // A multipart body that is not one, and a part the upload does not know.
    let media = format!("multipart/form-data; boundary={boundary}");
    let (status, problem) = put(c.clone(), media.clone(), b"garbage".to_vec()).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_multipart")
    );
    let odd = format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"extra\"\r\n\r\nx\r\n--{boundary}--\r\n"
    );
    let (status, problem) = put(c.clone(), media, odd.into_bytes()).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_map")
    );
    assert!(problem["detail"].as_str().unwrap().contains("extra"));
    assert_eq!(
        s.bytes(&route(&c, "/nav2/map.pgm")).await,
        pgm,
        "a failed upload changed nothing"
    );
}

#[tokio::test]
async fn an_ifc_house_becomes_a_site_of_its_ground_floor() {
    let s = Server::start().await;
    let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    let id = created["id"].as_str().unwrap().to_string();
    let path = format!(
        "{}/../shared/ifc/AC20-FZK-Haus.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    let ifc = std::fs::read(path).unwrap();
    let (status, uploaded) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", ifc.clone())
        .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["ifc"]["storey"]["name"], "Erdgeschoss");
    assert!(uploaded["ifc"]["storeys"].as_array().unwrap().len() >= 2);
    assert!(uploaded["obstacles"].as_u64().unwrap() >= 18);
    let (_, obstacles) = s.get(OBSTACLES, &route(&id, "/obstacles")).await;
    let walls = obstacles["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["ifc_class"].as_str().unwrap_or("").starts_with("IfcWall"))
        .count();
    assert_eq!(walls, 9);
    // Another storey by name; one that is not there is a 422.
    let (status, upper) = s
        .put_raw(
            SITE,
            &format!("{}?storey=Dachgeschoss", route(&id, "/site")),
            "application/x-step",
            ifc.clone(),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{upper}");
    assert_eq!(upper["ifc"]["storey"]["name"], "Dachgeschoss");
    let (status, problem) = s
        .put_raw(
            SITE,
            &format!("{}?storey=Keller", route(&id, "/site")),
            "model/ifc",
            ifc.clone(),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_ifc")
    );
    // A band upside down is out of range, and the site stays as it was.
    let (status, problem) = s
        .put_raw(
            SITE,
            &format!("{}?band_low=1.8&band_high=0.05", route(&id, "/site")),
            "model/ifc",
            ifc.clone(),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_value")
    );
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(session["site"]["obstacles"], upper["obstacles"]);
    // A truncated file is refused by line, and the site stays as it was.
    let (status, problem) = s
        .put_raw(
            SITE,
            &route(&id, "/site"),
            "model/ifc",
            ifc[..ifc.len() / 2].to_vec(),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_ifc")
    );
    assert!(
        problem["detail"].as_str().unwrap().contains("line "),
        "{problem}"
    );
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(session["site"]["obstacles"], upper["obstacles"]);
}
