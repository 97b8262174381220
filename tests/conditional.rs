//! Conditional reads: every polled read carries a strong `ETag` that follows
//! its bytes, and `If-None-Match` with it is answered 304 with no body, over
//! a real server and client, each answer judged by the contract.

mod common;

use std::sync::Arc;
use std::time::Duration;

use common::{OBSERVATION, OBSERVATIONS, Server, fixture, route};
use reqwest::{Method, StatusCode};
use serde_json::json;
use twinpath::store::clock::ManualClock;

/// The tagged reads, as OpenAPI templates and the tail of their path.
const TAGGED: [(&str, &str); 7] = [
    ("/v1/sessions/{id}/site", "/site"),
    ("/v1/sessions/{id}/obstacles", "/obstacles"),
    ("/v1/sessions/{id}/site.geojson", "/site.geojson"),
    ("/v1/sessions/{id}/nav2/map.yaml", "/nav2/map.yaml"),
    ("/v1/sessions/{id}/nav2/map.pgm", "/nav2/map.pgm"),
    ("/v1/sessions/{id}/nav2/costmap.pgm", "/nav2/costmap.pgm"),
    (
        "/v1/sessions/{id}/costmap.png",
        "/costmap.png?layer=danger&start=7.8,11.25&goal=11.86,11.66&legend=true",
    ),
];

/// GET `path` with `If-None-Match: tag` when given, judged against the
/// contract; its status, `ETag` and body bytes.
async fn get(
    s: &Server,
    template: &str,
    path: &str,
    tag: Option<&str>,
) -> (StatusCode, String, usize) {
    let mut req = s.client.get(format!("{}{path}", s.base));
    if let Some(tag) = tag {
        req = req.header("if-none-match", tag);
    }
    let res = req.send().await.unwrap();
    let etag = res
        .headers()
        .get("etag")
        .map(|v| v.to_str().unwrap().to_string());
    let length = res
        .headers()
        .get("content-length")
        .map(|v| v.to_str().unwrap().parse().unwrap());
    let (status, _, body) = s.judge(Method::GET, template, res).await;
    let bytes = length.unwrap_or(if body.is_null() {
        0
    } else {
        body.to_string().len()
    });
    (status, etag.unwrap_or_default(), bytes)
}

/// The tag of each tagged read of session `id`.
async fn tags(s: &Server, id: &str) -> Vec<String> {
    let mut tags = Vec::new();
    for (template, tail) in TAGGED {
        let (status, tag, _) = get(s, template, &route(id, tail), None).await;
        assert_eq!(status, StatusCode::OK, "{tail}");
        tags.push(tag);
    }
    tags
}

#[tokio::test]
async fn every_polled_read_is_tagged_and_revalidates_to_304() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    for (template, tail) in TAGGED {
        let path = route(&id, tail);
        let (status, tag, bytes) = get(&s, template, &path, None).await;
        assert_eq!(status, StatusCode::OK, "{tail}");
        assert!(bytes > 0, "{tail}");
        // Strong: no W/, an opaque quoted string.
        assert!(
            tag.starts_with('"') && tag.ends_with('"') && tag.len() > 2,
            "{tail}: {tag}"
        );
        // Asked again with it: 304, the same tag, no body.
        let (status, again, bytes) = get(&s, template, &path, Some(&tag)).await;
        assert_eq!((status, bytes), (StatusCode::NOT_MODIFIED, 0), "{tail}");
        assert_eq!(again, tag, "{tail}");
        // In a list, or as `*`: unchanged too; a tag of something else: the body.
        let list = format!("\"other\", {tag}");
        assert_eq!(
            get(&s, template, &path, Some(&list)).await.0,
            StatusCode::NOT_MODIFIED
        );
        assert_eq!(
            get(&s, template, &path, Some("*")).await.0,
            StatusCode::NOT_MODIFIED
        );
        let (status, same, _) = get(&s, template, &path, Some("\"other\"")).await;
        assert_eq!((status, same), (StatusCode::OK, tag), "{tail}");
    }
}

/// A tag changes exactly when the answer's bytes do: an observation moves
/// the beliefs (the site as native JSON, whose priors are the current
/// beliefs, obstacles, GeoJSON, the cost field and its images), not the
/// occupancy map; a retraction brings the documents' tags back.
#[tokio::test]
async fn tags_follow_the_beliefs_and_return_with_a_retraction() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let before = tags(&s, &id).await;
    assert_eq!(before, tags(&s, &id).await, "the same state, the same tags");
    let (status, obs) = s
        .post(
            OBSERVATIONS,
            &route(&id, "/observations"),
            json!({"scores": {"ws-1": 1.0}}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
    let after = tags(&s, &id).await;
    let changed: Vec<&str> = TAGGED
        .iter()
        .zip(before.iter().zip(&after))
        .filter(|(_, (b, a))| b != a)
        .map(|((_, tail), _)| *tail)
        .collect();
    assert_eq!(
        changed,
        [
            "/site",
            "/obstacles",
            "/site.geojson",
            "/nav2/costmap.pgm",
            TAGGED[6].1
        ]
    );
    // An old tag of a changed read gets the new body.
    let (template, tail) = TAGGED[1];
    let (status, tag, _) = get(&s, template, &route(&id, tail), Some(&before[1])).await;
    assert_eq!((status, tag.as_str()), (StatusCode::OK, after[1].as_str()));
    let oid = obs["id"].as_u64().unwrap();
    let (status, _) = s
        .delete(OBSERVATION, &route(&id, &format!("/observations/{oid}")))
        .await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    // α and β come back bit for bit, so do the documents that show them
    // (the field is summed in floating point: its images need not).
    assert_eq!(tags(&s, &id).await[..5], before[..5], "retracted exactly");
}

/// Beliefs that age change between two requests with no write between them,
/// and so do their tags.
#[tokio::test]
async fn a_tag_changes_as_beliefs_age() {
    let clock = Arc::new(ManualClock::at(1_800_000_000_000));
    let s = Server::on_clock(clock.clone(), |_| {}).await;
    let id = s.session_with(fixture("cement.site.json")).await;
    let path = route(&id, "/observations");
    let body = json!({"scores": {"cement-1": 1.0}, "half_life_s": 60.0});
    assert_eq!(
        s.post(OBSERVATIONS, &path, body).await.0,
        StatusCode::CREATED
    );
    let (template, tail) = TAGGED[1];
    let obstacles = route(&id, tail);
    let (_, first, _) = get(&s, template, &obstacles, None).await;
    assert_eq!(
        get(&s, template, &obstacles, Some(&first)).await.0,
        StatusCode::NOT_MODIFIED
    );
    clock.advance(Duration::from_secs(30));
    let (status, later, _) = get(&s, template, &obstacles, Some(&first)).await;
    assert_eq!(status, StatusCode::OK, "aged beliefs are a new answer");
    assert_ne!(later, first);
}

/// A gzipped answer is another representation: its tag is the weak form of
/// the same tag, and either form revalidates it.
#[tokio::test]
async fn a_gzipped_answer_carries_the_weak_tag() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let url = format!("{}{}", s.base, route(&id, "/obstacles"));
    let plain = s.client.get(&url).send().await.unwrap();
    let strong = plain.headers()["etag"].to_str().unwrap().to_string();
    let gzip = |tag: Option<&str>| {
        let mut req = s.client.get(&url).header("accept-encoding", "gzip");
        if let Some(tag) = tag {
            req = req.header("if-none-match", tag.to_string());
        }
        req.send()
    };
    let zipped = gzip(None).await.unwrap();
    assert_eq!(zipped.headers()["content-encoding"], "gzip");
    let weak = zipped.headers()["etag"].to_str().unwrap().to_string();
    assert_eq!(weak, format!("W/{strong}"));
    for tag in [&weak, &strong] {
        let res = gzip(Some(tag)).await.unwrap();
        assert_eq!(res.status(), StatusCode::NOT_MODIFIED, "{tag}");
        assert!(res.bytes().await.unwrap().is_empty());
    }
}
