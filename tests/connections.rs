//! Connections on a real port, driven by raw sockets: slow headers, slow
//! bodies and idle keep-alive connections are closed after their time
//! limits while a normal client is served; the connection cap evicts the
//! connection idle the longest, so `/healthz` still answers at the cap.

mod common;

use std::time::Duration;

use common::Server;
use reqwest::StatusCode;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Every wait on a socket is bounded by this, so a broken server fails the
/// test instead of hanging it.
const BOUND: Duration = Duration::from_secs(15);

const HEALTHZ: &[u8] = b"GET /healthz HTTP/1.1\r\nhost: 127.0.0.1\r\n\r\n";

async fn connect(s: &Server) -> TcpStream {
    TcpStream::connect(s.base.trim_start_matches("http://"))
        .await
        .unwrap()
}

/// Sends `request` and reads one whole answer (its headers, then as many
/// body bytes as `content-length` says); returns the status line.
async fn exchange(stream: &mut TcpStream, request: &[u8]) -> String {
    stream.write_all(request).await.unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    let read = async {
        loop {
            let n = stream.read(&mut buf).await.unwrap();
            assert!(n > 0, "closed before the answer was complete");
            got.extend_from_slice(&buf[..n]);
            let text = String::from_utf8_lossy(&got).to_string();
            if let Some(end) = text.find("\r\n\r\n") {
                let length = text[..end]
                    .lines()
                    .find_map(|l| {
                        l.to_lowercase()
                            .strip_prefix("content-length:")
                            .map(|v| v.trim().parse::<usize>().unwrap())
                    })
                    .unwrap_or(0);
                if got.len() >= end + 4 + length {
                    return text.lines().next().unwrap().to_string();
                }
            }
        }
    };
    tokio::time::timeout(BOUND, read)
        .await
        .expect("an answer within the bound")
}

/// Whether the server closes `stream` (end of file or reset) within the
/// bound, having sent nothing more.
async fn closed_silently(stream: &mut TcpStream) -> bool {
    let mut buf = [0u8; 1024];
    match tokio::time::timeout(BOUND, stream.read(&mut buf)).await {
        Ok(Ok(0)) | Ok(Err(_)) => true,
        Ok(Ok(_)) | Err(_) => false,
    }
}

/// Raw, through a client of its own: a connection of its own.
async fn healthy(s: &Server) {
    let res = reqwest::Client::new()
        .get(format!("{}/healthz", s.base))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
}

#[tokio::test]
async fn an_idle_keep_alive_connection_is_closed_after_its_timeout() {
    let s = Server::with(|c| {
        c.keep_alive_secs = 1.0;
        c.header_timeout_secs = 60.0;
    })
    .await;
    let mut idle = connect(&s).await;
    assert_eq!(exchange(&mut idle, HEALTHZ).await, "HTTP/1.1 200 OK");
    // Kept alive: the same connection answers again.
    assert_eq!(exchange(&mut idle, HEALTHZ).await, "HTTP/1.1 200 OK");
    healthy(&s).await;
    assert!(closed_silently(&mut idle).await, "idle past 1 s: closed");
    healthy(&s).await;
}

#[tokio::test]
async fn slow_headers_are_cut_off_without_an_answer() {
    let s = Server::with(|c| {
        c.header_timeout_secs = 1.0;
        c.keep_alive_secs = 60.0;
    })
    .await;
    // Opened and silent: the first request's headers are due too.
    let mut silent = connect(&s).await;
    let mut partial = connect(&s).await;
    partial
        .write_all(b"GET /healthz HTTP/1.1\r\nhost: 127.0.0.1\r\n")
        .await
        .unwrap();
    healthy(&s).await;
    assert!(
        closed_silently(&mut partial).await,
        "headers unfinished: closed"
    );
    assert!(closed_silently(&mut silent).await, "nothing sent: closed");
    healthy(&s).await;
}

#[tokio::test]
async fn a_slow_body_is_cut_off_while_others_are_served() {
    let s = Server::with(|c| {
        c.body_timeout_secs = 1.0;
        c.header_timeout_secs = 60.0;
        c.keep_alive_secs = 60.0;
    })
    .await;
    let mut slow = connect(&s).await;
    slow.write_all(
        b"POST /v1/sessions HTTP/1.1\r\nhost: 127.0.0.1\r\ncontent-type: application/json\r\ncontent-length: 100\r\n\r\n{\"site\":",
    )
    .await
    .unwrap();
    healthy(&s).await;
    assert!(closed_silently(&mut slow).await, "body unfinished: closed");
    // A whole body in time is served as always.
    let (status, _) = s
        .post(
            common::SESSIONS,
            common::SESSIONS,
            serde_json::json!({"site": common::fixture("work-zone.site.json")}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
}

#[tokio::test]
async fn at_the_cap_every_connection_is_served_and_past_it_the_longest_idle_goes() {
    let s = Server::with(|c| c.max_connections = Some(4)).await;
    let mut open = Vec::new();
    for _ in 0..4 {
        let mut c = connect(&s).await;
        assert_eq!(exchange(&mut c, HEALTHZ).await, "HTTP/1.1 200 OK");
        open.push(c);
    }
    // At the cap: all four still answer, in the order they first answered.
    for c in &mut open {
        assert_eq!(exchange(c, HEALTHZ).await, "HTTP/1.1 200 OK");
    }
    // One past it: the newcomer is served; the connection idle the longest
    // (the first) was closed for it, the others are kept.
    let mut fifth = connect(&s).await;
    assert_eq!(exchange(&mut fifth, HEALTHZ).await, "HTTP/1.1 200 OK");
    assert!(
        closed_silently(&mut open[0]).await,
        "the longest idle is evicted"
    );
    for c in &mut open[1..] {
        assert_eq!(exchange(c, HEALTHZ).await, "HTTP/1.1 200 OK");
    }
}

#[tokio::test]
async fn healthz_answers_while_idle_sockets_fill_the_cap() {
    let s = Server::with(|c| c.max_connections = Some(16)).await;
    let mut idle = Vec::new();
    for _ in 0..64 {
        idle.push(connect(&s).await);
    }
    for _ in 0..8 {
        healthy(&s).await;
    }
    let mut evicted = 0;
    for c in &mut idle[..48] {
        evicted += usize::from(closed_silently(c).await);
    }
    assert_eq!(evicted, 48, "the oldest idle sockets made room");
    assert!(s.metric("twinpath_connections_evicted_total").await >= 48.0);
}

/// Opens a request to create a session whose body (`length` bytes
/// announced) has only begun: the connection is then uploading.
async fn begin_upload(s: &Server, length: usize) -> TcpStream {
    let mut c = connect(s).await;
    let head = format!(
        "POST /v1/sessions HTTP/1.1\r\nhost: 127.0.0.1\r\ncontent-type: application/json\r\ncontent-length: {length}\r\n\r\n{{\"name\":\""
    );
    c.write_all(head.as_bytes()).await.unwrap();
    c
}

/// The status line the server sends on `stream` unasked, within the bound.
async fn status_line(stream: &mut TcpStream) -> String {
    let mut buf = [0u8; 4096];
    let n = tokio::time::timeout(BOUND, stream.read(&mut buf))
        .await
        .expect("an answer within the bound")
        .unwrap();
    String::from_utf8_lossy(&buf[..n])
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[tokio::test]
async fn a_body_trickling_below_the_minimum_rate_is_closed_long_before_the_body_timeout() {
    let s = Server::with(|c| {
        c.body_timeout_secs = 120.0;
        c.min_upload_rate = 1024.0;
    })
    .await;
    let mut slow = begin_upload(&s, 100_000).await;
    // One byte every 100 ms: 10 B/s, far under 1 KiB/s. Closed within the
    // 15 s bound, which is an eighth of the body timeout.
    let trickle = async {
        loop {
            tokio::time::sleep(Duration::from_millis(100)).await;
            if slow.write_all(b"x").await.is_err() {
                return;
            }
        }
    };
    tokio::time::timeout(BOUND, trickle)
        .await
        .expect("the trickle is cut off within the bound");
    healthy(&s).await;
    // A body sent at once is served as always.
    let (status, _) = s
        .post(
            common::SESSIONS,
            common::SESSIONS,
            serde_json::json!({"name": "quick"}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
}

#[tokio::test]
async fn bodies_past_the_upload_cap_are_503_at_once_and_short_requests_still_get_in() {
    let s = Server::with(|c| {
        c.max_connections = Some(16);
        c.max_uploads = Some(4);
        c.min_upload_rate = 0.0;
        c.body_timeout_secs = 120.0;
    })
    .await;
    let mut held = Vec::new();
    for _ in 0..4 {
        held.push(begin_upload(&s, 1_000).await);
    }
    // Let the four reach their bodies before the fifth.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut fifth = begin_upload(&s, 1_000).await;
    assert_eq!(
        status_line(&mut fifth).await,
        "HTTP/1.1 503 Service Unavailable"
    );
    assert!(s.metric("twinpath_uploads_refused_total").await >= 1.0);
    // Health, and requests with no body, are served beside the four.
    for _ in 0..20 {
        healthy(&s).await;
    }
    let (status, _) = s.get(common::SESSIONS, common::SESSIONS).await;
    assert_eq!(status, StatusCode::OK);
    // One upload finishing frees its place.
    let rest = format!("{}\"}}", "a".repeat(1_000 - "{\"name\":\"".len() - 2));
    held[0].write_all(rest.as_bytes()).await.unwrap();
    assert_eq!(status_line(&mut held[0]).await, "HTTP/1.1 201 Created");
    let mut sixth = begin_upload(&s, 13).await;
    sixth.write_all(b"ok\"}").await.unwrap();
    assert_eq!(status_line(&mut sixth).await, "HTTP/1.1 201 Created");
}
