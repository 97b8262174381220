//! The work pool against the real binary on loopback, with a real client: a
//! plan past its timeout and a plan whose client went away are cancelled
//! (their searches stop, as `/metrics` shows), a full queue answers 503
//! `overloaded` with `Retry-After`, one session cannot take every worker, and
//! a site build past its timeout stops.
//!
//! The slow job is Dijkstra corner to corner on a 4000 × 4000 grid: some
//! 16 million expansions, seconds of CPU; the timeouts are 1 s. Nothing here
//! asserts a time: what stopped is read from the counters.

use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};

/// Cells of the large grid, for `--max-cells`.
const LARGE_CELLS: &str = "16000000";

// The bench harness's launcher of the real binary, shared rather than copied.
#[allow(dead_code)]
#[path = "../benches/server/mod.rs"]
mod server;

struct Served {
    // Killed when dropped.
    _served: server::Served,
    base: String,
    client: reqwest::Client,
}

impl Served {
    async fn start(args: &[&str]) -> Served {
        let args: Vec<&str> = ["--max-cells", LARGE_CELLS]
            .iter()
            .chain(args)
            .copied()
            .collect();
        let served = server::Served::start(&args, &[("RUST_LOG", "off")]).await;
        Served {
            base: served.base.clone(),
            _served: served,
            client: reqwest::Client::new(),
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// A session on `site`; its plans URL.
    async fn session(&self, site: Value) -> String {
        let r = self
            .client
            .post(self.url("/v1/sessions"))
            .json(&json!({"site": site}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::CREATED);
        let body: Value = r.json().await.unwrap();
        self.url(&format!(
            "/v1/sessions/{}/plans",
            body["id"].as_str().unwrap()
        ))
    }

    /// The sum of a metric's series (0 when it has none yet).
    async fn metric(&self, name: &str) -> f64 {
        let text = self
            .client
            .get(self.url("/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        text.lines()
            .filter(|l| l.starts_with(&format!("{name} ")) || l.starts_with(&format!("{name}{{")))
            .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
            .sum()
    }

    /// Waits (bounded) until `name` reads `want`.
    async fn until(&self, name: &str, want: impl Fn(f64) -> bool) -> f64 {
        let mut last = 0.0;
        for _ in 0..500 {
            last = self.metric(name).await;
            if want(last) {
                return last;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        panic!("`{name}` stayed at {last}");
    }

    /// A slow plan on `plans`, sent from a task of its own.
    fn slow(&self, plans: &str) -> tokio::task::JoinHandle<reqwest::Response> {
        let (client, url) = (self.client.clone(), plans.to_string());
        tokio::spawn(async move {
            client
                .post(url)
                .json(
                    &json!({"start": [0.5, 0.5], "goal": [199.5, 199.5], "algorithm": "dijkstra"}),
                )
                .send()
                .await
                .unwrap()
        })
    }
}

/// 200 m × 200 m at 0.05 m: 4000 × 4000 cells, one small obstacle.
fn large_site() -> Value {
    json!({"name": "large", "resolution": 0.05, "robot_radius": 0.1,
           "bounds": {"min": [0, 0], "max": [200, 200]},
           "obstacles": [{"id": "o1", "family": "F", "kind": "solid",
                          "footprint": {"type": "Rectangle", "center": [100, 100], "size": [1, 1]}}]})
}

fn small_site() -> Value {
    serde_json::from_str(include_str!("../fixtures/work-zone.site.json")).unwrap()
}

async fn small_plan(s: &Served, plans: &str) -> StatusCode {
    s.client
        .post(plans)
        .json(&json!({"start": [7.8, 11.25], "goal": [11.86, 11.66]}))
        .send()
        .await
        .unwrap()
        .status()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_past_its_timeout_is_cancelled_and_its_search_stops() {
    let s = Served::start(&["--request-timeout-secs", "1"]).await;
    let plans = s.session(large_site()).await;
    let r = s.slow(&plans).await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["code"], "timeout");
    // The search itself returned `Cancelled`: it stopped, not just its answer.
    s.until("twinpath_search_cancelled_total", |n| n == 1.0)
        .await;
    s.until("twinpath_work_running", |n| n == 0.0).await;
    let expanded = s.metric("twinpath_search_expansions_total").await;
    assert!(
        expanded > 0.0 && expanded < 16e6,
        "stopped part way: {expanded}"
    );
    // Nothing more is expanded afterwards, and the worker serves the next plan.
    let small = s.session(small_site()).await;
    assert_eq!(small_plan(&s, &small).await, StatusCode::OK);
    assert_eq!(s.metric("twinpath_search_cancelled_total").await, 1.0);
}

/// 5,000 obstacles on the 4000 × 4000 grid: with a 10 m influence radius,
/// some 900 million cells of field to build, seconds of CPU.
fn heavy_site() -> Value {
    let obstacles: Vec<Value> = (0..5_000)
        .map(|k| {
            let (x, y) = (2.0 + (k % 70) as f64 * 2.8, 2.0 + (k / 70) as f64 * 2.7);
            json!({"id": format!("o{k}"), "family": "F", "kind": "solid",
                   "footprint": {"type": "Rectangle", "center": [x, y], "size": [0.5, 0.5]}})
        })
        .collect();
    let mut site = large_site();
    site["obstacles"] = Value::Array(obstacles);
    site
}

/// On a server with a 1 s request timeout, a session with `settings` whose
/// site upload (`upload` shapes the PUT) outlasts it: 503 `timeout`, the
/// work behind it counted as stopped and its worker free. The session's id.
async fn upload_past_its_timeout(
    s: &Served,
    settings: Value,
    upload: impl FnOnce(reqwest::RequestBuilder) -> reqwest::RequestBuilder,
) -> String {
    let r = s
        .client
        .post(s.url("/v1/sessions"))
        .json(&json!({ "settings": settings }))
        .send()
        .await
        .unwrap();
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let put = s.client.put(s.url(&format!("/v1/sessions/{id}/site")));
    let r = upload(put).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(r.json::<Value>().await.unwrap()["code"], "timeout");
    // The work itself gave up (it counts that), and its worker is free.
    s.until("twinpath_work_stopped_total", |n| n == 1.0).await;
    s.until("twinpath_work_running", |n| n == 0.0).await;
    id
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_site_build_past_its_timeout_stops() {
    let s = Served::start(&["--request-timeout-secs", "1"]).await;
    let settings = json!({"influence_radius": 10.0});
    let id = upload_past_its_timeout(&s, settings, |put| put.json(&heavy_site())).await;
    // Nothing was kept: the session still has no site.
    let r = s
        .client
        .get(s.url(&format!("/v1/sessions/{id}")))
        .send()
        .await
        .unwrap();
    assert!(r.json::<Value>().await.unwrap()["site"].is_null());
}

/// An IFC import stops between elements: a 24,000-member steel frame takes
/// seconds to mesh and cut, and past the 1 s timeout the read gives up part
/// way. (Read whole, it would fail on the obstacle limit instead, and count
/// no stopped work.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_ifc_import_past_its_timeout_stops_between_elements() {
    let s = Served::start(&["--request-timeout-secs", "1"]).await;
    let frame = twinpath::scenario::steel_frame(24_000);
    upload_past_its_timeout(&s, json!({}), |put| {
        put.header("content-type", "application/x-step").body(frame)
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_goes_away_cancels_its_plan() {
    let s = Served::start(&[]).await;
    let plans = s.session(large_site()).await;
    let request = s.slow(&plans);
    s.until("twinpath_work_running", |n| n == 1.0).await;
    // Dropping the request closes its connection.
    request.abort();
    assert!(request.await.unwrap_err().is_cancelled());
    s.until("twinpath_search_cancelled_total", |n| n == 1.0)
        .await;
    s.until("twinpath_work_running", |n| n == 0.0).await;
    assert_eq!(s.metric("twinpath_plans_total").await, 0.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_overloaded_with_retry_after() {
    let s = Served::start(&["--workers", "1", "--queue-depth", "1"]).await;
    let plans = s.session(large_site()).await;
    let running = s.slow(&plans);
    s.until("twinpath_work_running", |n| n == 1.0).await;
    let queued = s.slow(&plans);
    s.until("twinpath_work_queue_depth", |n| n == 1.0).await;
    let r = s.slow(&plans).await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(r.headers()["retry-after"], "1");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["code"], "overloaded");
    assert_eq!(s.metric("twinpath_overloaded_total").await, 1.0);
    // The refused plan ran nothing: one running, one waiting, as before.
    assert_eq!(s.metric("twinpath_work_running").await, 1.0);
    assert_eq!(s.metric("twinpath_work_queue_depth").await, 1.0);
    running.abort();
    queued.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_session_cannot_take_every_worker() {
    // Two workers; a session's share defaults to every worker but one.
    let s = Served::start(&["--workers", "2"]).await;
    let large = s.session(large_site()).await;
    let first = s.slow(&large);
    s.until("twinpath_work_running", |n| n == 1.0).await;
    let second = s.slow(&large);
    // A worker is idle, yet the session's second plan waits: its share is one.
    s.until("twinpath_work_queue_depth", |n| n == 1.0).await;
    assert_eq!(s.metric("twinpath_work_running").await, 1.0);
    // Another session's plan goes ahead of it on the idle worker.
    let small = s.session(small_site()).await;
    assert_eq!(small_plan(&s, &small).await, StatusCode::OK);
    assert_eq!(s.metric("twinpath_plans_total").await, 1.0);
    assert_eq!(s.metric("twinpath_work_queue_depth").await, 1.0);
    first.abort();
    second.abort();
}
