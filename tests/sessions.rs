//! A session's life end to end (create, upload, observe, retract, plan,
//! render, delete) and the settings a session is created with.

mod common;

use common::{
    COSTMAP, OBSERVATION, OBSERVATIONS, PLANS, SESSION, SITE, Server, assert_problem, fixture,
    merged, obstacle, route, work_zone_plan,
};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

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
    let png = s.bytes(&route(&id, "/costmap.png?layer=occupancy")).await;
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
    assert_problem(status, &body, 404, "unknown_session");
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
