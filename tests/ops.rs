//! The service around the resources: health, the OpenAPI document and metrics,
//! API keys, CORS, limits, and the documented problem for bad input and
//! unknown routes.

mod common;

use common::{
    COSTMAP, OBSERVATION, OBSERVATIONS, PLANS, PROMPTS, SESSION, Server, assert_problem, code,
    fixture, merged, metric_sum, obstacle, route, work_zone_plan,
};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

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
    // Counters are there at 0 from start-up: the plan must have moved them.
    for metric in [
        "twinpath_http_requests_total",
        "twinpath_http_request_duration_seconds_count",
        "twinpath_plans_total",
        "twinpath_plan_expansions_count",
    ] {
        assert!(metric_sum(&text, metric) >= 1.0, "{metric} did not count");
    }
    assert!(
        text.contains(r#"route="/v1/sessions/{id}/plans""#),
        "per-route labels"
    );
}

#[tokio::test]
async fn bad_input_gets_the_documented_problem_and_changes_nothing() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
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
    assert_eq!(problem["pointer"], "/scores/ws-1");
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
    assert_problem(status, &problem, 400, "malformed_json");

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

    let res = s.raw(Method::GET, &route(&id, "/observations/99")).await;
    assert_eq!(res.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    let res = s.raw(Method::GET, "/v2/nothing").await;
    assert_eq!(res.status(), StatusCode::NOT_FOUND);
    assert_eq!(code(&res.json::<Value>().await.unwrap()), "not_found");
    let (status, problem) = s.delete(OBSERVATION, &route(&id, "/observations/99")).await;
    assert_problem(status, &problem, 404, "unknown_observation");
    let (status, problem) = s.get(COSTMAP, &route(&id, "/costmap.png?layer=heat")).await;
    assert_problem(status, &problem, 400, "malformed_query");
    let (status, problem) = s.get(COSTMAP, &route(&id, "/costmap.png?start=1,1")).await;
    assert_problem(status, &problem, 422, "invalid_value");
}

/// Problem bodies as RFC 9457 reads them: `pointer` an RFC 6901 pointer
/// that finds the faulty value in the body sent, `title` the code's own
/// (the same for every answer with that code), `type` the code under the
/// documented namespace, `instance` the path of the request.
#[tokio::test]
async fn problems_point_into_the_body_and_name_their_instance() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let plans = route(&id, "/plans");
    let cases = [
        (
            json!({"start": [7.8, "north"], "goal": [11.86, 11.66]}),
            "malformed_json",
            "/start/1",
        ),
        (
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "w2": 0.5}),
            "invalid_value",
            "/w2",
        ),
    ];
    let mut titles = std::collections::HashMap::new();
    for (body, expected, pointer) in cases {
        let (_, problem) = s.post(PLANS, &plans, body.clone()).await;
        assert_eq!(code(&problem), expected, "{problem}");
        assert_eq!(problem["pointer"], pointer, "{problem}");
        let faulty = body.pointer(problem["pointer"].as_str().unwrap());
        assert!(faulty.is_some(), "{pointer} finds nothing in {body}");
        assert_eq!(problem["instance"], plans.as_str());
        assert_eq!(
            problem["type"],
            format!("https://twinpath.dev/problems/{expected}")
        );
        titles.insert(expected, problem["title"].clone());
    }
    // The same code twice: the same title, whatever the detail.
    let (_, again) = s
        .post(
            PLANS,
            &plans,
            json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "gamma": -2}),
        )
        .await;
    assert_eq!(again["title"], titles["invalid_value"]);
    assert_ne!(titles["invalid_value"], titles["malformed_json"]);
    // A key with a `/` in it is escaped as RFC 6901 says.
    let obs = route(&id, "/observations");
    let (_, problem) = s
        .post(OBSERVATIONS, &obs, json!({"scores": {"a/b~c": "high"}}))
        .await;
    assert_eq!(problem["pointer"], "/scores/a~1b~0c");
    // Problems no handler made (no route, a bare status from a layer) name
    // their instance too.
    let res = s.raw(Method::GET, "/v2/nothing").await;
    assert_eq!(
        res.json::<Value>().await.unwrap()["instance"],
        "/v2/nothing"
    );
    let (status, problem) = s.get(SESSION, "/v1/sessions/nope").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(problem["instance"], "/v1/sessions/nope");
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
    assert_problem(status, &problem, 413, "payload_too_large");
    let site =
        json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [2, 2]}, "obstacles": []});
    let id = s.session_with(site.clone()).await;
    s.session_with(site.clone()).await;
    let (status, headers, problem) = s
        .send(
            Method::POST,
            "/v1/sessions",
            "/v1/sessions",
            Some(json!({})),
        )
        .await;
    assert_problem(status, &problem, 429, "session_limit");
    assert_eq!(
        headers["retry-after"], "60",
        "a full server says when to retry"
    );
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "the site is very busy today, keep away from everything"}),
        )
        .await;
    assert_problem(status, &problem, 413, "prompt_too_long");
    let (status, problem) = s
        .post(PROMPTS, &route(&id, "/prompts"), json!({"text": "   "}))
        .await;
    assert_problem(status, &problem, 422, "empty_prompt");
    let (status, problem) = s
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "busy", "samples": 0}),
        )
        .await;
    assert_problem(status, &problem, 422, "invalid_value");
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
    // Unknown routes and methods under /v1 say nothing without a key ...
    for (method, path) in [
        (Method::GET, "/v1/nothing"),
        (Method::GET, "/v1"),
        (Method::PATCH, "/v1/sessions"),
        (Method::PUT, "/v1/sessions/x/observations/1"),
    ] {
        let res = s
            .client
            .request(method.clone(), url(path))
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), StatusCode::UNAUTHORIZED, "{method} {path}");
        assert_eq!(code(&res.json::<Value>().await.unwrap()), "unauthorized");
    }
    // ... and with one they are the usual 404 and 405.
    for (method, path, expected) in [
        (Method::GET, "/v1/nothing", StatusCode::NOT_FOUND),
        (
            Method::PATCH,
            "/v1/sessions",
            StatusCode::METHOD_NOT_ALLOWED,
        ),
    ] {
        let res = s
            .client
            .request(method.clone(), url(path))
            .bearer_auth("s3cret")
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), expected, "{method} {path}");
    }
    // Outside /v1, unknown routes need no key.
    let res = s.raw(Method::GET, "/v2/nothing").await;
    assert_eq!(res.status(), StatusCode::NOT_FOUND);
    for open in ["/healthz", "/openapi.yaml", "/metrics"] {
        assert_eq!(
            s.raw(Method::GET, open).await.status(),
            StatusCode::OK,
            "{open}"
        );
    }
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
