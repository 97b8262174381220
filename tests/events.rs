//! `GET /v1/sessions/{id}/events` on a real port with a real client: events
//! come in the order of the changes, a resume with `Last-Event-ID` misses
//! nothing (and one older than the ring is reset), a quiet stream sends
//! heartbeats and outlives the keep-alive, subscribers are bounded per
//! session, keys are needed as on all of `/v1`, deleting the session ends
//! its stream, a stream is never evicted at the connection cap, and the
//! server's shutdown ends it.

mod common;

use std::time::Duration;

use common::{
    OBSERVATION, OBSERVATIONS, PROMPTS, SESSION, SITE, Server, assert_problem, code, fixture, route,
};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

const EVENTS: &str = "/v1/sessions/{id}/events";

/// Every wait on a stream is bounded by this, so a broken server fails the
/// test instead of hanging it.
const BOUND: Duration = Duration::from_secs(15);

/// One item of a stream: an event, or a comment line.
#[derive(Debug, Clone, Default, PartialEq)]
struct Item {
    id: String,
    event: String,
    data: String,
    comment: String,
}

impl Item {
    fn json(&self) -> Value {
        serde_json::from_str(&self.data).unwrap_or_else(|e| panic!("{e}: {}", self.data))
    }
}

/// An open event stream, read as the WHATWG parsing rules say.
struct Stream {
    response: reqwest::Response,
    buffer: String,
}

impl Stream {
    /// Opens session `id`'s stream (after `last`, when given): 200 and
    /// `text/event-stream`, or panics.
    async fn open(server: &Server, id: &str, last: Option<&str>) -> Stream {
        let response = request(server, id, last).await;
        assert_eq!(response.status(), StatusCode::OK);
        let media = response.headers()["content-type"].to_str().unwrap();
        assert_eq!(media, "text/event-stream");
        let mut stream = Stream {
            response,
            buffer: String::new(),
        };
        // The greeting: the stream is live from here.
        let hello = stream.item().await.expect("a greeting");
        assert_eq!(hello.comment, "twinpath events", "{hello:?}");
        stream
    }

    /// Fuses `score` into `id`: the next event is that observation as answered.
    async fn sees_observed(&mut self, server: &Server, id: &str, score: f64) {
        let answered = observe(server, id, score).await;
        assert_eq!(self.event().await.json(), answered);
    }

    /// The next item, or `None` when the server ended the stream.
    async fn item(&mut self) -> Option<Item> {
        loop {
            if let Some(end) = self.buffer.find("\n\n") {
                let block: String = self.buffer.drain(..end + 2).collect();
                let mut item = Item::default();
                for line in block.lines().filter(|l| !l.is_empty()) {
                    let (field, value) = line.split_once(':').unwrap_or((line, ""));
                    let value = value.strip_prefix(' ').unwrap_or(value);
                    match field {
                        "" => item.comment = value.to_string(),
                        "id" => item.id = value.to_string(),
                        "event" => item.event = value.to_string(),
                        "data" => item.data.push_str(value),
                        _ => {}
                    }
                }
                return Some(item);
            }
            let chunk = tokio::time::timeout(BOUND, self.response.chunk())
                .await
                .expect("the stream says something within the bound")
                .expect("the stream reads");
            self.buffer.push_str(std::str::from_utf8(&chunk?).unwrap());
        }
    }

    /// The next event, heartbeats skipped.
    async fn event(&mut self) -> Item {
        loop {
            let item = self.item().await.expect("an event before the end");
            if item.comment.is_empty() {
                return item;
            }
            assert_eq!(item.comment, "heartbeat");
        }
    }
}

async fn request(server: &Server, id: &str, last: Option<&str>) -> reqwest::Response {
    let mut req = server
        .client
        .get(format!("{}{}", server.base, route(id, "/events")));
    if let Some(key) = &server.key {
        req = req.bearer_auth(key);
    }
    if let Some(last) = last {
        req = req.header("last-event-id", last);
    }
    req.send().await.unwrap()
}

/// A work-zone session; its id.
async fn session(server: &Server) -> String {
    server.session_with(fixture("work-zone.site.json")).await
}

/// A server with its settings changed by `f`, and a session on it.
async fn served(f: impl FnOnce(&mut twinpath::config::ServeConfig)) -> (Server, String) {
    let server = Server::with(f).await;
    let id = session(&server).await;
    (server, id)
}

/// [`served`], and the session's stream opened.
async fn watched(f: impl FnOnce(&mut twinpath::config::ServeConfig)) -> (Server, String, Stream) {
    let (server, id) = served(f).await;
    let stream = Stream::open(&server, &id, None).await;
    (server, id, stream)
}

/// Fuses a direct score into `id`; the observation as answered.
async fn observe(server: &Server, id: &str, score: f64) -> Value {
    let (status, body) = server
        .post(
            OBSERVATIONS,
            &route(id, "/observations"),
            json!({"scores": {"ws-1": score}}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body
}

#[tokio::test]
async fn events_come_in_the_order_of_the_changes_with_what_changed() {
    let (server, id, mut stream) = watched(|_| {}).await;

    let (status, _) = server
        .put_raw(
            SITE,
            &route(&id, "/site"),
            "application/json",
            fixture("work-zone.site.json").to_string(),
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    let (status, prompt) = server
        .post(
            PROMPTS,
            &route(&id, "/prompts"),
            json!({"text": "The work zone is busy today"}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
    let direct = observe(&server, &id, 0.2).await;
    let oid = prompt["id"].as_u64().unwrap();
    let (status, _) = server
        .delete(OBSERVATION, &route(&id, &format!("/observations/{oid}")))
        .await;
    assert_eq!(status, StatusCode::NO_CONTENT);

    let mut events = Vec::new();
    for _ in 0..4 {
        events.push(stream.event().await);
    }
    let kinds: Vec<&str> = events.iter().map(|e| e.event.as_str()).collect();
    assert_eq!(kinds, ["site", "observation", "observation", "retraction"]);
    let site = events[0].json();
    assert_eq!(site["site"]["obstacles"], 15);
    assert_eq!(site["replayed"], 0);
    // The observation events carry the observations as their POSTs answered.
    assert_eq!(events[1].json(), prompt);
    assert_eq!(events[2].json(), direct);
    assert_eq!(events[3].json(), json!({"id": oid}));
    let ids: std::collections::HashSet<&str> = events.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids.len(), 4, "every event has its own id");
}

#[tokio::test]
async fn a_resume_with_last_event_id_misses_nothing_and_repeats_nothing() {
    let (server, id, mut first) = watched(|_| {}).await;
    let mut fused = vec![observe(&server, &id, 0.1).await["id"].clone()];
    let seen = first.event().await;
    assert_eq!(seen.json()["id"], fused[0]);
    drop(first);
    // Changes while no one listens.
    for s in [0.2, 0.3, 0.4] {
        fused.push(observe(&server, &id, s).await["id"].clone());
    }
    let mut again = Stream::open(&server, &id, Some(&seen.id)).await;
    // And one after the resume, live.
    let live = tokio::spawn({
        // A client of its own (`Server::at`), on a connection of its own.
        let (fresh, id) = (Server::at(&server.base), id.clone());
        async move { observe(&fresh, &id, 0.5).await }
    });
    let mut resumed = Vec::new();
    for _ in 0..4 {
        let e = again.event().await;
        assert_eq!(e.event, "observation");
        resumed.push(e.json()["id"].clone());
    }
    fused.push(live.await.unwrap()["id"].clone());
    assert_eq!(resumed, fused[1..]);
}

#[tokio::test]
async fn a_resume_older_than_the_ring_is_reset_and_one_inside_it_is_not() {
    let (server, id, mut watch) = watched(|c| c.events_replay = 2).await;
    let mut ids = Vec::new();
    for s in [0.1, 0.2, 0.3, 0.4] {
        observe(&server, &id, s).await;
        ids.push(watch.event().await.id);
    }
    // The ring holds events 3 and 4: after event 2, nothing is missing.
    let mut at_limit = Stream::open(&server, &id, Some(&ids[1])).await;
    assert_eq!(at_limit.event().await.id, ids[2]);
    assert_eq!(at_limit.event().await.id, ids[3]);
    // After event 1, event 2 is gone: reset, standing at the newest.
    let mut past = Stream::open(&server, &id, Some(&ids[0])).await;
    let reset = past.event().await;
    assert_eq!(reset.event, "reset");
    assert_eq!(reset.id, ids[3]);
    assert!(reset.json()["detail"].is_string());
    past.sees_observed(&server, &id, 0.5).await;
    // An id of another session's stream (or of none) is reset too.
    let mut foreign = Stream::open(&server, &id, Some("0123456789ab-3")).await;
    assert_eq!(foreign.event().await.event, "reset");
    // One that is not ASCII (as a proxy may pass through) is no id of ours.
    let res = server
        .client
        .get(format!("{}{}", server.base, route(&id, "/events")))
        .header(
            "last-event-id",
            reqwest::header::HeaderValue::from_bytes("é-3".as_bytes()).unwrap(),
        )
        .send()
        .await
        .unwrap();
    let mut unreadable = Stream {
        response: res,
        buffer: String::new(),
    };
    assert_eq!(unreadable.item().await.unwrap().comment, "twinpath events");
    assert_eq!(unreadable.event().await.event, "reset");
    // An empty one is none: the stream starts now.
    let mut fresh = Stream::open(&server, &id, Some("")).await;
    fresh.sees_observed(&server, &id, 0.6).await;
}

#[tokio::test]
async fn a_quiet_stream_sends_heartbeats_and_outlives_the_keep_alive() {
    // Heartbeats at most half the keep-alive: 0.3 s asked, 0.25 s sent.
    let (server, id, mut stream) = watched(|c| {
        c.keep_alive_secs = 0.5;
        c.events_heartbeat_secs = 0.3;
    })
    .await;
    // Eight heartbeats span four keep-alive periods with nothing else said.
    for _ in 0..8 {
        let item = stream.item().await.expect("the stream stays open");
        assert_eq!(item.comment, "heartbeat");
    }
    stream.sees_observed(&server, &id, 0.7).await;
}

#[tokio::test]
async fn subscribers_are_bounded_per_session_and_a_closed_stream_frees_its_place() {
    let (server, id) = served(|c| {
        c.events_max_subscribers = 2;
        c.events_heartbeat_secs = 0.1;
    })
    .await;
    let a = Stream::open(&server, &id, None).await;
    let _b = Stream::open(&server, &id, None).await;
    let refused = request(&server, &id, None).await;
    assert_eq!(refused.status(), StatusCode::SERVICE_UNAVAILABLE);
    let retry = refused.headers()["retry-after"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(retry.parse::<u64>().unwrap() >= 1);
    let (_, _, body) = server.judge(reqwest::Method::GET, EVENTS, refused).await;
    assert_eq!(code(&body), "too_many_subscribers");
    // The bound is per session.
    let other = session(&server).await;
    Stream::open(&server, &other, None).await;
    // A stream closed by its client frees its place once the server notices
    // (at the latest at its next heartbeat).
    drop(a);
    let mut tries = 0;
    loop {
        let res = request(&server, &id, None).await;
        if res.status() == StatusCode::OK {
            break;
        }
        assert_eq!(res.status(), StatusCode::SERVICE_UNAVAILABLE);
        tries += 1;
        assert!(tries < 300, "the place was never freed");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn the_stream_needs_a_key_as_all_of_v1_does() {
    let (server, id) = served(|c| c.api_keys = vec!["k-1".into()]).await;
    let none = server
        .raw(reqwest::Method::GET, &route(&id, "/events"))
        .await;
    let (status, _, body) = server.judge(reqwest::Method::GET, EVENTS, none).await;
    assert_problem(status, &body, 401, "unauthorized");
    let wrong = server
        .client
        .get(format!("{}{}", server.base, route(&id, "/events")))
        .bearer_auth("k-2")
        .send()
        .await
        .unwrap();
    assert_eq!(wrong.status(), StatusCode::UNAUTHORIZED);
    Stream::open(&server, &id, None).await;
}

#[tokio::test]
async fn deleting_the_session_ends_its_stream_and_a_new_one_is_404() {
    let (server, id, mut stream) = watched(|_| {}).await;
    let (status, _) = server.delete(SESSION, &route(&id, "")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let gone = stream.event().await;
    assert_eq!(gone.event, "deleted");
    assert_eq!(gone.json(), json!({"id": id}));
    assert_eq!(stream.item().await, None, "the stream ends after `deleted`");
    let again = request(&server, &id, None).await;
    let (status, _, body) = server.judge(reqwest::Method::GET, EVENTS, again).await;
    assert_problem(status, &body, 404, "unknown_session");
}

#[tokio::test]
async fn at_the_connection_cap_the_idle_connection_goes_not_the_stream() {
    let (server, id, mut stream) = watched(|c| c.max_connections = Some(2)).await;
    // The second connection: one answered request, then idle.
    let mut idle = tokio::net::TcpStream::connect(server.base.trim_start_matches("http://"))
        .await
        .unwrap();
    idle.write_all(b"GET /healthz HTTP/1.1\r\nhost: 127.0.0.1\r\n\r\n")
        .await
        .unwrap();
    let mut buf = [0u8; 1024];
    let n = tokio::time::timeout(BOUND, idle.read(&mut buf))
        .await
        .unwrap()
        .unwrap();
    assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 200"));
    // A third connection (a fresh client) evicts the idle one.
    let fused = observe(&Server::at(&server.base), &id, 0.9).await;
    assert_eq!(stream.event().await.json(), fused);
    let closed = tokio::time::timeout(BOUND, idle.read(&mut buf))
        .await
        .expect("the idle connection is closed within the bound");
    assert!(matches!(closed, Ok(0) | Err(_)), "the idle one was evicted");
}

#[tokio::test]
async fn the_servers_shutdown_ends_open_streams() {
    let config = twinpath::config::ServeConfig::for_tests();
    let listener = tokio::net::TcpListener::bind(config.bind).await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let state = twinpath::api::AppState::new(config);
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let served = tokio::spawn(twinpath::server::serve_on(listener, state, async move {
        let _ = stopped.await;
    }));
    let s = Server::at(&base);
    let id = s.create(json!({})).await;
    // Raw: the stream is read chunk by chunk as it comes.
    let mut response = s
        .client
        .get(format!("{base}{}", route(&id, "/events")))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    tokio::time::timeout(BOUND, response.chunk())
        .await
        .unwrap()
        .unwrap()
        .expect("the greeting");
    stop.send(()).unwrap();
    // The stream ends, and with it the graceful shutdown.
    loop {
        let chunk = tokio::time::timeout(BOUND, response.chunk())
            .await
            .expect("the stream ends within the bound");
        if !matches!(chunk, Ok(Some(_))) {
            break;
        }
    }
    tokio::time::timeout(BOUND, served)
        .await
        .expect("the server stops within the bound")
        .unwrap();
}

#[tokio::test]
async fn a_dashboard_on_another_origin_may_resume_with_last_event_id() {
    let (server, id) = served(|c| c.cors_origins = vec!["https://dash.example".into()]).await;
    let res = server
        .client
        .request(
            reqwest::Method::OPTIONS,
            format!("{}{}", server.base, route(&id, "/events")),
        )
        .header("origin", "https://dash.example")
        .header("access-control-request-method", "GET")
        .header(
            "access-control-request-headers",
            "authorization,last-event-id",
        )
        .send()
        .await
        .unwrap();
    let allowed = res.headers()["access-control-allow-headers"]
        .to_str()
        .unwrap()
        .to_lowercase();
    assert!(allowed.contains("last-event-id"), "{allowed}");
}

#[tokio::test]
async fn event_streams_past_the_servers_cap_are_refused_and_health_still_answers() {
    let s = Server::with(|c| {
        c.max_connections = Some(32);
        c.events_max_streams = Some(3);
    })
    .await;
    let (a, b) = (s.create(json!({})).await, s.create(json!({})).await);
    let mut open = Vec::new();
    for id in [&a, &b, &a] {
        open.push(Stream::open(&s, id, None).await);
    }
    // A fourth, on either session: the server's cap, not the session's.
    let res = s
        .client
        .get(format!("{}{}", s.base, route(&b, "/events")))
        .send()
        .await
        .unwrap();
    let (status, headers, problem) = s.judge(reqwest::Method::GET, EVENTS, res).await;
    common::assert_problem(status, &problem, 503, "overloaded");
    common::assert_detail(&problem, "limit of 3 event streams");
    assert!(headers.contains_key("retry-after"));
    let health = reqwest::Client::new()
        .get(format!("{}/healthz", s.base))
        .send()
        .await
        .unwrap();
    assert_eq!(health.status(), StatusCode::OK);
    // A stream closed frees its place.
    drop(open.pop());
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let res = s
            .client
            .get(format!("{}{}", s.base, route(&b, "/events")))
            .send()
            .await
            .unwrap();
        if res.status() == StatusCode::OK {
            break;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "the place came back"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
