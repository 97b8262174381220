//! What a web page can make a server on an operator's laptop do, tried
//! with a real client on a real port: DNS rebinding (a foreign `Host`),
//! cross-site writes (`Origin`, and bodies a browser sends without asking:
//! `text/plain`), type sniffing, and free text without bounds.

mod common;

use common::{OBSERVATIONS, PROMPTS, SESSIONS, SITE, Server, assert_detail, assert_problem, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// `method` to `path` with `headers` and a raw `body`, judged by the contract.
async fn send(
    s: &Server,
    method: Method,
    template: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> (StatusCode, reqwest::header::HeaderMap, Value) {
    let mut req = s
        .client
        .request(method.clone(), format!("{}{path}", s.base));
    for (name, value) in headers {
        req = req.header(*name, *value);
    }
    if let Some(key) = &s.key {
        req = req.bearer_auth(key);
    }
    if let Some(body) = body {
        req = req.body(body.to_string());
    }
    let res = req.send().await.unwrap();
    s.judge(method, template, res).await
}

const JSON: (&str, &str) = ("content-type", "application/json");

#[tokio::test]
async fn a_foreign_host_is_refused_everywhere_but_health_and_metrics() {
    let s = Server::start().await;
    let id = s.create(json!({"name": "site office"})).await;
    let evil = ("host", "evil.example:8080");
    for (template, path) in [
        (SESSIONS, SESSIONS.to_string()),
        ("/", "/".to_string()),
        ("/docs", "/docs".to_string()),
    ] {
        let (status, _, body) = send(&s, Method::GET, template, &path, &[evil], None).await;
        assert_problem(status, &body, 403, "host_not_allowed");
        assert_detail(&body, "--allowed-hosts evil.example");
    }
    // A rebound page cannot delete either, and the session is still there.
    let one = route(&id, "");
    let (status, _, body) = send(&s, Method::DELETE, common::SESSION, &one, &[evil], None).await;
    assert_problem(status, &body, 403, "host_not_allowed");
    assert_eq!(s.get(common::SESSION, &one).await.0, StatusCode::OK);
    for open in ["/healthz", "/metrics"] {
        let (status, _, _) = send(&s, Method::GET, open, open, &[evil], None).await;
        assert_eq!(status, StatusCode::OK, "{open}");
    }
    // The names a loopback server answers to by default.
    let port = s.base.rsplit(':').next().unwrap().to_string();
    for host in [
        format!("localhost:{port}"),
        format!("127.0.0.1:{port}"),
        format!("[::1]:{port}"),
    ] {
        let (status, _, _) = send(
            &s,
            Method::GET,
            SESSIONS,
            SESSIONS,
            &[("host", &host)],
            None,
        )
        .await;
        assert_eq!(status, StatusCode::OK, "{host}");
    }
}

#[tokio::test]
async fn allowed_hosts_replace_the_default() {
    let s = Server::with(|c| c.allowed_hosts = vec!["twinpath".into()]).await;
    let (status, _, _) = send(
        &s,
        Method::GET,
        SESSIONS,
        SESSIONS,
        &[("host", "twinpath:8080")],
        None,
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let (status, _, body) = send(&s, Method::GET, SESSIONS, SESSIONS, &[], None).await;
    assert_problem(status, &body, 403, "host_not_allowed");
}

#[tokio::test]
async fn json_bodies_need_a_json_media_type() {
    let s = Server::start().await;
    let body = Some(r#"{"name": "lab"}"#);
    for media in [
        "text/plain",
        "text/plain;charset=UTF-8",
        "application/x-www-form-urlencoded",
    ] {
        let (status, _, problem) = send(
            &s,
            Method::POST,
            SESSIONS,
            SESSIONS,
            &[("content-type", media)],
            body,
        )
        .await;
        assert_problem(status, &problem, 415, "unsupported_media_type");
        assert_detail(&problem, media);
    }
    // A body with no type at all is not read as JSON either.
    let (status, _, problem) = send(&s, Method::POST, SESSIONS, SESSIONS, &[], body).await;
    assert_problem(status, &problem, 415, "unsupported_media_type");
    // Nothing was created by any of them.
    let (_, list) = s.get(SESSIONS, SESSIONS).await;
    assert_eq!(list["sessions"].as_array().unwrap().len(), 0);
    // JSON types are read; an empty body needs none.
    for media in [
        "application/json",
        "application/json; charset=utf-8",
        "application/merge-patch+json",
    ] {
        let (status, _, _) = send(
            &s,
            Method::POST,
            SESSIONS,
            SESSIONS,
            &[("content-type", media)],
            body,
        )
        .await;
        assert_eq!(status, StatusCode::CREATED, "{media}");
    }
    let (status, _, _) = send(&s, Method::POST, SESSIONS, SESSIONS, &[], None).await;
    assert_eq!(status, StatusCode::CREATED);
    // The same on the other JSON endpoints.
    let id = s.session_with(common::fixture("work-zone.site.json")).await;
    let plain = [("content-type", "text/plain")];
    for (template, tail, body) in [
        (PROMPTS, "/prompts", r#"{"text": "the work zone is busy"}"#),
        (
            OBSERVATIONS,
            "/observations",
            r#"{"scores": {"ws-1": 1.0}}"#,
        ),
        (
            common::PLANS,
            "/plans",
            r#"{"start": [7.8, 11.25], "goal": [11.86, 11.66]}"#,
        ),
    ] {
        let (status, _, problem) = send(
            &s,
            Method::POST,
            template,
            &route(&id, tail),
            &plain,
            Some(body),
        )
        .await;
        assert_problem(status, &problem, 415, "unsupported_media_type");
    }
    let (_, history) = s.get(OBSERVATIONS, &route(&id, "/observations")).await;
    assert!(
        history["observations"].as_array().unwrap().is_empty(),
        "nothing fused"
    );
}

#[tokio::test]
async fn without_keys_a_page_of_another_origin_cannot_change_anything() {
    let s = Server::with(|c| c.cors_origins = vec!["https://dash.example".into()]).await;
    let body = Some(r#"{"name": "lab"}"#);
    let (status, _, problem) = send(
        &s,
        Method::POST,
        SESSIONS,
        SESSIONS,
        &[JSON, ("origin", "http://evil.example")],
        body,
    )
    .await;
    assert_problem(status, &problem, 403, "origin_not_allowed");
    let (status, _, problem) = send(
        &s,
        Method::POST,
        SESSIONS,
        SESSIONS,
        &[JSON, ("origin", "null")],
        body,
    )
    .await;
    assert_problem(status, &problem, 403, "origin_not_allowed");
    // The server's own pages (the viewer), a listed origin and clients
    // that send no `Origin` may.
    let own = s.base.clone();
    for headers in [
        vec![JSON, ("origin", own.as_str())],
        vec![JSON, ("origin", "https://dash.example")],
        vec![JSON],
    ] {
        let (status, _, _) = send(&s, Method::POST, SESSIONS, SESSIONS, &headers, body).await;
        assert_eq!(status, StatusCode::CREATED, "{headers:?}");
    }
    // Reads are not changes.
    let (status, _, _) = send(
        &s,
        Method::GET,
        SESSIONS,
        SESSIONS,
        &[("origin", "http://evil.example")],
        None,
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    // With keys, the key is what protects: another origin with the key may.
    let keyed = Server::with(|c| c.api_keys = vec!["k1".into()]).await;
    let (status, _, _) = send(
        &keyed,
        Method::POST,
        SESSIONS,
        SESSIONS,
        &[JSON, ("origin", "http://evil.example")],
        body,
    )
    .await;
    assert_eq!(status, StatusCode::CREATED);
}

#[tokio::test]
async fn every_answer_says_nosniff() {
    let s = Server::start().await;
    let id = s.create(json!({})).await;
    for path in [
        "/docs".to_string(),
        "/openapi.yaml".into(),
        "/metrics".into(),
        "/healthz".into(),
        SESSIONS.into(),
        route(&id, ""),
        "/v1/nope".into(),
    ] {
        let res = s.raw(Method::GET, &path).await;
        let sniff = res
            .headers()
            .get("x-content-type-options")
            .map(|v| v.to_str().unwrap().to_string());
        assert_eq!(sniff.as_deref(), Some("nosniff"), "{path}");
    }
}

#[tokio::test]
async fn free_text_past_its_limit_is_422_naming_the_field() {
    let s = Server::start().await;
    // A name of 15 MB: refused, and no session made.
    let huge = "x".repeat(15 * 1024 * 1024);
    let (status, body) = s.post(SESSIONS, SESSIONS, json!({"name": huge})).await;
    assert_problem(status, &body, 422, "invalid_value");
    assert_eq!(body["pointer"], "/name", "{}", body["detail"]);
    let (_, list) = s.get(SESSIONS, SESSIONS).await;
    assert_eq!(list["sessions"].as_array().unwrap().len(), 0);
    // At the limit it is kept, in characters (4 bytes each here).
    let (status, _) = s
        .post(SESSIONS, SESSIONS, json!({"name": "🏗".repeat(1024)}))
        .await;
    assert_eq!(status, StatusCode::CREATED);

    let id = s.session_with(common::fixture("work-zone.site.json")).await;
    let long = "y".repeat(257);
    let cases = [
        (
            PROMPTS,
            "/prompts",
            json!({"text": "the work zone is busy", "source": long}),
            "/source",
        ),
        (
            OBSERVATIONS,
            "/observations",
            json!({"scores": {"ws-1": 1.0}, "source": long}),
            "/source",
        ),
        (
            OBSERVATIONS,
            "/observations",
            json!({"scores": {long.clone(): 1.0}}),
            "/scores",
        ),
    ];
    for (template, tail, body, pointer) in cases {
        let (status, problem) = s.post(template, &route(&id, tail), body).await;
        assert_problem(status, &problem, 422, "invalid_value");
        let at = problem["pointer"].as_str().unwrap_or("");
        assert!(at.starts_with(pointer), "{pointer}: {problem}");
    }
    let (_, history) = s.get(OBSERVATIONS, &route(&id, "/observations")).await;
    assert!(
        history["observations"].as_array().unwrap().is_empty(),
        "nothing fused"
    );

    // A site's texts: an obstacle's name of 1,025 characters.
    let mut site = common::fixture("work-zone.site.json");
    site["obstacles"][1]["name"] = json!("z".repeat(1025));
    let (status, problem) = s
        .put_raw(
            SITE,
            &route(&id, "/site"),
            "application/json",
            site.to_string(),
        )
        .await;
    assert_problem(status, &problem, 422, "invalid_site");
    assert_detail(&problem, "obstacle #1");
    assert_detail(&problem, "name is 1025 characters long; at most 1024");
}

#[tokio::test]
async fn minus_zero_comes_back_as_zero() {
    let s = Server::start().await;
    let id = s.session_with(common::fixture("work-zone.site.json")).await;
    let res = s
        .client
        .post(format!("{}{}", s.base, route(&id, "/observations")))
        .header("content-type", "application/json")
        .body(r#"{"scores": {"ws-1": -0}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::CREATED);
    let text = res.text().await.unwrap();
    assert!(!text.contains("-0.0"), "{text}");
    let answer: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(answer["scores"]["ws-1"], json!(0.0));
}
