//! `GET /v1/sessions`: every session once across its pages, newest first,
//! with `next` and `Link` until the last page; the page size at its limit and
//! past it; a cursor that is not one; a cursor whose session is gone.

mod common;

use common::{SESSION, SESSIONS, Server, assert_problem, code, fixture, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// Creates `n` sessions named `s0`, `s1`, ...; their ids in creation order.
async fn create(server: &Server, n: usize) -> Vec<String> {
    let mut ids = Vec::new();
    for i in 0..n {
        let (status, body) = server
            .post(SESSIONS, SESSIONS, json!({"name": format!("s{i}")}))
            .await;
        assert_eq!(status, StatusCode::CREATED);
        ids.push(body["id"].as_str().unwrap().to_string());
    }
    ids
}

/// Follows `next` from `first`; every page's sessions, and the pages' sizes.
async fn walk(server: &Server, first: &str) -> (Vec<Value>, Vec<usize>) {
    let (mut sessions, mut sizes) = (Vec::new(), Vec::new());
    let mut next = Some(first.to_string());
    while let Some(path) = next {
        let (status, headers, body) = server.send(Method::GET, SESSIONS, &path, None).await;
        assert_eq!(status, StatusCode::OK, "{body}");
        let page = body["sessions"].as_array().unwrap().clone();
        next = body["next"].as_str().map(str::to_string);
        let link = headers.get("link").map(|v| v.to_str().unwrap().to_string());
        assert_eq!(link, next.as_ref().map(|n| format!("<{n}>; rel=\"next\"")));
        sizes.push(page.len());
        sessions.extend(page);
        assert!(sizes.len() <= 10, "the pages never end");
    }
    (sessions, sizes)
}

#[tokio::test]
async fn every_session_once_newest_first_a_page_at_a_time() {
    let server = Server::start().await;
    let ids = create(&server, 5).await;
    let with_site = server.session_with(fixture("work-zone.site.json")).await;

    let (sessions, sizes) = walk(&server, "/v1/sessions?limit=2").await;
    assert_eq!(sizes, [2, 2, 2]);
    let listed: Vec<&str> = sessions.iter().map(|s| s["id"].as_str().unwrap()).collect();
    let mut expected: Vec<&str> = ids.iter().map(String::as_str).collect();
    expected.push(&with_site);
    expected.reverse();
    // Two sessions made in one millisecond are ordered by id, so compare as
    // sets, then check the order by creation time.
    let mut sorted = listed.clone();
    sorted.sort_unstable();
    let mut want = expected.clone();
    want.sort_unstable();
    assert_eq!(sorted, want, "each session once");
    let times: Vec<&str> = sessions
        .iter()
        .map(|s| s["created_at"].as_str().unwrap())
        .collect();
    assert!(
        times.windows(2).all(|w| w[0] >= w[1]),
        "newest first: {times:?}"
    );
    // Each item is the session as `GET /v1/sessions/{id}` reports it.
    let (_, one) = server.get(SESSION, &route(&with_site, "")).await;
    let item = sessions
        .iter()
        .find(|s| s["id"] == with_site.as_str())
        .unwrap();
    assert_eq!(item, &one);
    assert_eq!(item["site"]["obstacles"], 15);

    // One page when the limit covers them all: no `next`.
    let (all, sizes) = walk(&server, "/v1/sessions").await;
    assert_eq!((all.len(), sizes), (6, vec![6]));
}

#[tokio::test]
async fn the_page_size_holds_its_limit_and_refuses_past_it() {
    let server = Server::with(|c| c.max_page_size = 3).await;
    create(&server, 4).await;
    let (_, sizes) = walk(&server, "/v1/sessions?limit=3").await;
    assert_eq!(sizes, [3, 1]);
    for (query, status, expected) in [
        ("limit=4", StatusCode::UNPROCESSABLE_ENTITY, "invalid_value"),
        ("limit=0", StatusCode::UNPROCESSABLE_ENTITY, "invalid_value"),
        ("limit=x", StatusCode::BAD_REQUEST, "malformed_query"),
        ("after=nonsense", StatusCode::BAD_REQUEST, "malformed_query"),
        (
            "after=yesterday,abc",
            StatusCode::BAD_REQUEST,
            "malformed_query",
        ),
    ] {
        let (s, body) = server.get(SESSIONS, &format!("/v1/sessions?{query}")).await;
        assert_eq!((s, code(&body)), (status, expected), "{query}");
    }
}

#[tokio::test]
async fn a_cursor_whose_session_is_gone_still_leads_on() {
    let server = Server::start().await;
    create(&server, 3).await;
    let (status, first) = server.get(SESSIONS, "/v1/sessions?limit=1").await;
    assert_eq!(status, StatusCode::OK);
    let gone = first["sessions"][0]["id"].as_str().unwrap();
    let (status, _) = server.delete(SESSION, &route(gone, "")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let (rest, _) = walk(&server, first["next"].as_str().unwrap()).await;
    assert_eq!(rest.len(), 2);
    assert!(rest.iter().all(|s| s["id"] != gone));
}

#[tokio::test]
async fn the_list_needs_a_key() {
    let server = Server::with(|c| c.api_keys = vec!["k".into()]).await;
    // Without the key (`raw` sends none), judged all the same.
    let res = server.raw(Method::GET, SESSIONS).await;
    let (status, _, body) = server.judge(Method::GET, SESSIONS, res).await;
    assert_problem(status, &body, 401, "unauthorized");
    let (status, body) = server.get(SESSIONS, SESSIONS).await;
    assert_eq!(
        (status, body["sessions"].as_array().unwrap().len()),
        (StatusCode::OK, 0)
    );
}

#[tokio::test]
async fn a_page_is_bounded_in_bytes_as_in_items() {
    // About two sessions' worth of JSON a page (a bare session is ~600 bytes).
    let server = Server::with(|c| c.max_page_bytes = 1_500).await;
    let ids = create(&server, 7).await;
    let (sessions, sizes) = walk(&server, "/v1/sessions?limit=100").await;
    assert!(sizes.iter().all(|&n| (1..=3).contains(&n)), "{sizes:?}");
    assert!(sizes.len() >= 3, "{sizes:?}");
    // Every session once across the shorter pages (sessions created in the
    // same millisecond are ordered by id, so compare as sets).
    let mut seen: Vec<&str> = sessions.iter().map(|s| s["id"].as_str().unwrap()).collect();
    let mut all: Vec<&str> = ids.iter().map(String::as_str).collect();
    seen.sort_unstable();
    all.sort_unstable();
    assert_eq!(seen, all);
}
