//! The history, bounded: pages that cover it exactly once while it changes,
//! their size limits, and the limit of observations per session.

mod common;

use std::collections::BTreeSet;

use common::{OBSERVATION, OBSERVATIONS, Server, assert_detail, code, fixture, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// Posts one direct score; the observation's id.
async fn post(s: &Server, id: &str, k: usize) -> u64 {
    let body = json!({"scores": {"ws-1": (k % 11) as f64 / 10.0}, "half_life_s": 60});
    let (status, o) = s
        .post(OBSERVATIONS, &route(id, "/observations"), body)
        .await;
    assert_eq!(status, StatusCode::CREATED, "{o}");
    o["id"].as_u64().unwrap()
}

/// A session on the work-zone fixture with `n` observations; its id.
async fn filled(s: &Server, n: usize) -> String {
    let id = s.session_with(fixture("work-zone.site.json")).await;
    for k in 0..n {
        post(s, &id, k).await;
    }
    id
}

async fn retract(s: &Server, id: &str, oid: u64) {
    let path = route(id, &format!("/observations/{oid}"));
    assert_eq!(s.delete(OBSERVATION, &path).await.0, StatusCode::NO_CONTENT);
}

/// One page: its ids, its `next`, and the `Link` header's target.
async fn page(s: &Server, path: &str) -> (Vec<u64>, Option<String>, Option<String>) {
    let (status, headers, body) = s.send(Method::GET, OBSERVATIONS, path, None).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let ids = body["observations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_u64().unwrap())
        .collect();
    let next = body["next"].as_str().map(str::to_string);
    let link = headers.get("link").map(|l| l.to_str().unwrap().to_string());
    (ids, next, link)
}

async fn history(s: &Server, id: &str) -> Vec<u64> {
    let (ids, next, _) = page(s, &route(id, "/observations?limit=1000")).await;
    assert!(next.is_none());
    ids
}

#[tokio::test]
async fn pages_cover_the_history_exactly_once_while_it_changes() {
    let s = Server::start().await;
    let id = filled(&s, 40).await;
    let (mut seen, mut retracted_seen) = (Vec::new(), BTreeSet::new());
    let mut path = route(&id, "/observations?limit=7");
    let mut last_page = false;
    for turn in 0..20 {
        let (ids, next, link) = page(&s, &path).await;
        assert!(ids.len() <= 7);
        seen.extend(&ids);
        // Between pages: retract one already seen and one not yet seen, add one.
        if let Some(&last) = ids.last() {
            retract(&s, &id, ids[0]).await;
            retracted_seen.insert(ids[0]);
            let ahead = history(&s, &id).await.into_iter().find(|&o| o > last);
            if let Some(ahead) = ahead.filter(|_| turn % 2 == 0) {
                retract(&s, &id, ahead).await;
            }
            post(&s, &id, 100 + turn).await;
        }
        match next {
            Some(next) => {
                assert_eq!(link, Some(format!("<{next}>; rel=\"next\"")));
                assert!(next.ends_with("&limit=7"), "{next}");
                path = next;
            }
            None => {
                assert!(link.is_none(), "no Link on the last page");
                last_page = true;
                break;
            }
        }
    }
    assert!(last_page, "the pages came to an end");
    // Ids ascend across pages (nothing twice), and the pages hold exactly the
    // history as it now is plus what was retracted after it was seen.
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    let mut expect: BTreeSet<u64> = history(&s, &id).await.into_iter().collect();
    expect.extend(&retracted_seen);
    // The last page's own addition came after it was read.
    let newest = *expect.iter().max().unwrap();
    if !seen.contains(&newest) {
        expect.remove(&newest);
    }
    assert_eq!(seen.into_iter().collect::<BTreeSet<_>>(), expect);
}

#[tokio::test]
async fn page_sizes_default_to_100_and_are_bounded() {
    let s = Server::with(|c| c.max_page_size = 150).await;
    let id = filled(&s, 151).await;
    let base = route(&id, "/observations");
    let (ids, next, _) = page(&s, &base).await;
    assert_eq!(ids, (1..=100).collect::<Vec<_>>());
    assert_eq!(next, Some(format!("{base}?after=100&limit=100")));
    let (ids, next, _) = page(&s, &format!("{base}?after=100")).await;
    assert_eq!((ids.len(), next), (51, None));
    // At the limit, and one past it.
    let (ids, next, _) = page(&s, &format!("{base}?limit=150")).await;
    assert_eq!((ids.len(), next.is_some()), (150, true));
    let (status, body) = s.get(OBSERVATIONS, &format!("{base}?limit=151")).await;
    assert_eq!(
        (status.as_u16(), code(&body)),
        (422, "invalid_value"),
        "{body}"
    );
}

#[tokio::test]
async fn bad_page_parameters_are_refused_clearly() {
    let s = Server::start().await;
    let id = filled(&s, 1).await;
    let base = route(&id, "/observations");
    let (ids, _, _) = page(&s, &format!("{base}?limit=1000")).await;
    assert_eq!(ids, [1], "the default maximum, 1,000, is accepted");
    for (query, status, want) in [
        ("limit=1001", 422, "invalid_value"),
        ("limit=0", 422, "invalid_value"),
        ("limit=2.5", 422, "invalid_value"),
        ("limit=-3", 422, "invalid_value"),
        ("limit=many", 400, "malformed_query"),
        ("after=x", 400, "malformed_query"),
        ("page=2", 400, "malformed_query"),
    ] {
        let (got, body) = s.get(OBSERVATIONS, &format!("{base}?{query}")).await;
        assert_eq!(
            (got.as_u16(), code(&body)),
            (status, want),
            "{query}: {body}"
        );
        if want == "invalid_value" {
            assert_detail(&body, "limit");
        }
    }
    let (ids, next, _) = page(&s, &format!("{base}?after=1")).await;
    assert!(ids.is_empty() && next.is_none());
}

#[tokio::test]
async fn the_history_holds_max_observations_and_a_retraction_frees_room() {
    let s = Server::with(|c| c.max_observations = 3).await;
    let id = filled(&s, 3).await;
    let path = route(&id, "/observations");
    let full = |body: &Value| {
        code(body) == "history_full"
            && body["detail"].as_str().unwrap().contains("retract")
            && body["detail"].as_str().unwrap().contains("new session")
    };
    let (status, body) = s
        .post(OBSERVATIONS, &path, json!({"scores": {"ws-1": 1.0}}))
        .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(full(&body), "{body}");
    let prompt = json!({"text": "The work zone is empty today; proceed to your destination."});
    let (status, body) = s
        .post(common::PROMPTS, &route(&id, "/prompts"), prompt)
        .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(full(&body), "a prompt is refused too: {body}");
    assert_eq!(history(&s, &id).await, [1, 2, 3], "nothing half-applied");
    retract(&s, &id, 2).await;
    assert_eq!(post(&s, &id, 9).await, 4, "room again");
    assert_eq!(history(&s, &id).await, [1, 3, 4]);
}
