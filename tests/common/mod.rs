//! A real server on port 0, a real HTTP client, and the OpenAPI document as the
//! judge of every response body.

// Each test binary uses part of this module.
#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use reqwest::{Method, StatusCode};
use serde_json::Value;

pub mod cluster;
pub mod fake_model;
use twinpath::api::AppState;
use twinpath::config::ServeConfig;

/// A running server and a client for it.
#[derive(Clone)]
pub struct Server {
    pub base: String,
    pub client: reqwest::Client,
    pub key: Option<String>,
    contract: Arc<Contract>,
}

impl Server {
    /// Starts the app with default settings.
    pub async fn start() -> Server {
        Server::with(|_| {}).await
    }

    /// Starts the app with settings changed by `f`.
    pub async fn with(f: impl FnOnce(&mut ServeConfig)) -> Server {
        Server::on_clock(Arc::new(twinpath::store::clock::SystemClock), f).await
    }

    /// Starts the app reading time from `clock` (and its `data_dir`, if `f`
    /// sets one).
    pub async fn on_clock(
        clock: Arc<dyn twinpath::store::clock::Clock>,
        f: impl FnOnce(&mut ServeConfig),
    ) -> Server {
        let mut config = ServeConfig::for_tests();
        f(&mut config);
        let key = config.keys().first().cloned();
        let listener = tokio::net::TcpListener::bind(config.bind).await.unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        let (store, _) = twinpath::store::open(config.store_options(), clock)
            .await
            .unwrap();
        let state = AppState::with_store(config, store);
        tokio::spawn(twinpath::server::serve_on(
            listener,
            state,
            std::future::pending(),
        ));
        Server {
            key,
            ..Server::at(base)
        }
    }

    /// A client for a server already running at `base` (the real binary),
    /// judged against the same contract; no key.
    pub fn at(base: impl Into<String>) -> Server {
        static CONTRACT: OnceLock<Arc<Contract>> = OnceLock::new();
        Server {
            base: base.into(),
            client: reqwest::Client::new(),
            key: None,
            contract: CONTRACT.get_or_init(|| Arc::new(Contract::load())).clone(),
        }
    }

    /// The same, sending through `client` (one with a timeout, say).
    pub fn with_client(self, client: reqwest::Client) -> Server {
        Server { client, ..self }
    }

    /// Sends a request and checks the answer against the contract for
    /// `template` (the OpenAPI path); returns status, headers and JSON body
    /// (`Value::Null` when the body is not JSON).
    pub async fn send(
        &self,
        method: Method,
        template: &str,
        path: &str,
        body: Option<Value>,
    ) -> (StatusCode, reqwest::header::HeaderMap, Value) {
        let mut req = self
            .client
            .request(method.clone(), format!("{}{path}", self.base));
        if let Some(key) = &self.key {
            req = req.bearer_auth(key);
        }
        if let Some(body) = body {
            req = req.json(&body);
        }
        let res = req.send().await.unwrap();
        self.judge(method, template, res).await
    }

    /// Checks a response against the contract.
    pub async fn judge(
        &self,
        method: Method,
        template: &str,
        res: reqwest::Response,
    ) -> (StatusCode, reqwest::header::HeaderMap, Value) {
        let status = res.status();
        let headers = res.headers().clone();
        let media = headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        let bytes = res.bytes().await.unwrap();
        let body = if media.contains("json") {
            serde_json::from_slice(&bytes).unwrap()
        } else {
            Value::Null
        };
        self.contract
            .check(&method, template, status, &media, &body);
        (status, headers, body)
    }

    /// Sends `method` to `path` with no key and no body, unjudged: for what
    /// the contract does not document (unknown paths, a missing key).
    pub async fn raw(&self, method: Method, path: &str) -> reqwest::Response {
        self.client
            .request(method, format!("{}{path}", self.base))
            .send()
            .await
            .unwrap()
    }

    /// The body of a GET as bytes (images, maps), unjudged.
    pub async fn bytes(&self, path: &str) -> Vec<u8> {
        let res = self.raw(Method::GET, path).await;
        res.bytes().await.unwrap().to_vec()
    }

    /// PUTs `body` as `media` (any bytes) and checks the answer.
    pub async fn put_raw(
        &self,
        template: &str,
        path: &str,
        media: &str,
        body: impl Into<reqwest::Body>,
    ) -> (StatusCode, Value) {
        let res = self
            .client
            .put(format!("{}{path}", self.base))
            .header("content-type", media)
            .body(body)
            .send()
            .await
            .unwrap();
        let (s, _, b) = self.judge(Method::PUT, template, res).await;
        (s, b)
    }

    /// POSTs `body` with an `Idempotency-Key`; returns status, headers, body.
    pub async fn post_keyed(
        &self,
        template: &str,
        path: &str,
        key: &str,
        body: Value,
    ) -> (StatusCode, reqwest::header::HeaderMap, Value) {
        let res = self
            .client
            .post(format!("{}{path}", self.base))
            .header("idempotency-key", key)
            .json(&body)
            .send()
            .await
            .unwrap();
        self.judge(Method::POST, template, res).await
    }

    /// Sends a request, checks the answer against the contract and that its
    /// status is `want`; returns the body.
    pub async fn expect(
        &self,
        want: StatusCode,
        method: Method,
        template: &str,
        path: &str,
        body: Option<Value>,
    ) -> Value {
        let (status, _, body) = self.send(method.clone(), template, path, body).await;
        assert_eq!(status, want, "{method} {path}: {body}");
        body
    }

    pub async fn get(&self, template: &str, path: &str) -> (StatusCode, Value) {
        let (s, _, b) = self.send(Method::GET, template, path, None).await;
        (s, b)
    }

    pub async fn post(&self, template: &str, path: &str, body: Value) -> (StatusCode, Value) {
        let (s, _, b) = self.send(Method::POST, template, path, Some(body)).await;
        (s, b)
    }

    /// The body of an unauthenticated GET as text (`/metrics`).
    pub async fn text(&self, path: &str) -> String {
        String::from_utf8(self.bytes(path).await).expect("a text body")
    }

    /// The sum of the series of `name` in a scrape of `/metrics` (every
    /// counter is there from start-up, at 0).
    pub async fn metric(&self, name: &str) -> f64 {
        metric_sum(&self.text("/metrics").await, name)
    }

    pub async fn delete(&self, template: &str, path: &str) -> (StatusCode, Value) {
        let (s, _, b) = self.send(Method::DELETE, template, path, None).await;
        (s, b)
    }

    /// Starts the app with default settings and a session holding the
    /// fixture site `name`; the server and the session's id.
    pub async fn with_session_on(name: &str) -> (Server, String) {
        let s = Server::start().await;
        let id = s.session_with(fixture(name)).await;
        (s, id)
    }

    /// Creates a session from `body` (201 or panics); returns its id.
    pub async fn create(&self, body: Value) -> String {
        let created = self
            .expect(
                StatusCode::CREATED,
                Method::POST,
                SESSIONS,
                SESSIONS,
                Some(body),
            )
            .await;
        created["id"].as_str().unwrap().to_string()
    }

    /// Creates a session holding `site`; returns its id.
    pub async fn session_with(&self, site: Value) -> String {
        self.create(serde_json::json!({"site": site})).await
    }

    /// Creates a session from `body`, then PUTs `site` as `media` to it
    /// (200 or panics); returns its id and the upload's answer.
    pub async fn create_uploading(
        &self,
        body: Value,
        media: &str,
        site: impl Into<reqwest::Body>,
    ) -> (String, Value) {
        let id = self.create(body).await;
        let (status, uploaded) = self.put_raw(SITE, &route(&id, "/site"), media, site).await;
        assert_eq!(status, StatusCode::OK, "{uploaded}");
        (id, uploaded)
    }
}

/// POSTs `body` to `url` with an `Idempotency-Key`, unjudged: status,
/// headers and JSON body, or `None` when no whole answer came (the server
/// went away with the request in flight, which the crash and replica tests
/// provoke and [`Server::send`] would panic on).
pub async fn try_post_keyed(
    client: &reqwest::Client,
    url: &str,
    key: &str,
    body: &Value,
) -> Option<(StatusCode, reqwest::header::HeaderMap, Value)> {
    let r = client
        .post(url)
        .header("idempotency-key", key)
        .json(body)
        .send()
        .await
        .ok()?;
    let (status, headers) = (r.status(), r.headers().clone());
    Some((status, headers, r.json().await.ok()?))
}

/// The sum of the series of `name` in the scrape `text`.
pub fn metric_sum(text: &str, name: &str) -> f64 {
    text.lines()
        .filter(|l| {
            l.strip_prefix(name)
                .is_some_and(|r| r.starts_with([' ', '{']))
        })
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

/// A free loopback port, for the real binary to bind.
pub fn free_port() -> u16 {
    cluster::free_port()
}

/// Waits (bounded: 5 s) until the real binary at `base` answers `/healthz`.
pub async fn healthy(client: &reqwest::Client, base: &str) {
    let up = cluster::until_healthy(client, base, std::time::Duration::from_secs(5)).await;
    assert!(up, "the server never became healthy");
}

// The OpenAPI path templates that answers are judged against.
pub const SESSIONS: &str = "/v1/sessions";
pub const SESSION: &str = "/v1/sessions/{id}";
pub const SITE: &str = "/v1/sessions/{id}/site";
pub const OBSTACLES: &str = "/v1/sessions/{id}/obstacles";
pub const OBSERVATIONS: &str = "/v1/sessions/{id}/observations";
pub const OBSERVATION: &str = "/v1/sessions/{id}/observations/{oid}";
pub const PROMPTS: &str = "/v1/sessions/{id}/prompts";
pub const PLANS: &str = "/v1/sessions/{id}/plans";
pub const COSTMAP: &str = "/v1/sessions/{id}/costmap.png";

/// A square of 100 × 100 small crates, 10,000 obstacles (ids `c0` …
/// `c9999`): a big site, as site JSON.
pub fn crates() -> Value {
    let obstacles: Vec<Value> = (0..10_000)
        .map(|k| {
            let (x, y) = ((k % 100) as f64, (k / 100) as f64);
            serde_json::json!({"id": format!("c{k}"), "family": "Crates", "kind": "solid",
                   "footprint": {"type": "Rectangle", "center": [1.0 + x * 0.8, 1.0 + y * 0.8], "size": [0.2, 0.2]}})
        })
        .collect();
    serde_json::json!({"name": "crates", "resolution": 0.1, "robot_radius": 0.1, "obstacles": obstacles})
}

/// The path of session `id`, then `tail`.
pub fn route(id: &str, tail: &str) -> String {
    format!("/v1/sessions/{id}{tail}")
}

/// The stable `code` of a problem body, or "" when there is none.
pub fn code(body: &Value) -> &str {
    body["code"].as_str().unwrap_or("")
}

/// Asserts that the `detail` of the problem `body` says `part`.
#[track_caller]
pub fn assert_detail(body: &Value, part: &str) {
    let detail = body["detail"]
        .as_str()
        .unwrap_or_else(|| panic!("no detail: {body}"));
    assert!(detail.contains(part), "{body}");
}

/// Asserts that an answer of `status` and `body` is the problem of status
/// `want` (a number, so that a call fits one line) with the stable code `code`.
#[track_caller]
pub fn assert_problem(status: StatusCode, body: &Value, want: u16, code: &str) {
    let want = StatusCode::from_u16(want).expect("an HTTP status");
    assert_eq!((status, self::code(body)), (want, code), "{body}");
}

/// Obstacle `obstacle` of session `id` as `/obstacles` lists it.
pub async fn obstacle(server: &Server, id: &str, obstacle: &str) -> Value {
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

/// The plan request across the work zone of `work-zone.site.json`, with its
/// baseline.
pub fn work_zone_plan() -> Value {
    serde_json::json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "baseline": true})
}

/// `base` with the fields of `extra` added or replaced.
pub fn merged(mut base: Value, extra: Value) -> Value {
    base.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    base
}

/// A zip of `files` (name, bytes), deflated.
pub fn zipped(files: &[(&str, &[u8])]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    for (name, bytes) in files {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    out.into_inner()
}

/// A fixture site as JSON.
pub fn fixture(name: &str) -> Value {
    let path = format!("{}/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The OpenAPI document, compiled per response schema on first use.
pub struct Contract {
    doc: Value,
    validators: std::sync::Mutex<HashMap<String, Arc<jsonschema::Validator>>>,
}

impl Contract {
    pub fn load() -> Contract {
        let text = include_str!("../../openapi.yaml");
        let doc: Value = serde_yaml::from_str(text).expect("openapi.yaml parses");
        Contract {
            doc,
            validators: Default::default(),
        }
    }

    fn resolve<'a>(&'a self, v: &'a Value) -> &'a Value {
        match v.get("$ref").and_then(Value::as_str) {
            Some(r) => self
                .doc
                .pointer(r.trim_start_matches('#'))
                .unwrap_or_else(|| panic!("dangling {r}")),
            None => v,
        }
    }

    /// Panics unless `status` is documented for the operation and `body`
    /// matches its schema for `media`.
    pub fn check(
        &self,
        method: &Method,
        template: &str,
        status: StatusCode,
        media: &str,
        body: &Value,
    ) {
        let op = &self.doc["paths"][template][method.as_str().to_lowercase()];
        assert!(op.is_object(), "{method} {template} is not in openapi.yaml");
        let response = op["responses"]
            .get(status.as_str())
            .map(|r| self.resolve(r))
            .unwrap_or_else(|| {
                panic!("{method} {template}: status {status} is not documented; body {body}")
            });
        let Some(content) = response.get("content") else {
            assert!(
                body.is_null(),
                "{method} {template} {status}: body where none is documented"
            );
            return;
        };
        let media = media.split(';').next().unwrap_or("").trim();
        let documented = content.get(media).unwrap_or_else(|| {
            panic!("{method} {template} {status}: media `{media}` not documented")
        });
        if !media.contains("json") {
            return;
        }
        let key = format!("{method} {template} {status} {media}");
        let validator = {
            let mut cache = self.validators.lock().unwrap();
            cache
                .entry(key.clone())
                .or_insert_with(|| {
                    let mut schema = documented["schema"].clone();
                    // Refs inside point into the document: carry its components along.
                    if let Value::Object(m) = &mut schema {
                        m.insert("components".into(), self.doc["components"].clone());
                    }
                    Arc::new(jsonschema::draft202012::new(&schema).expect("schema compiles"))
                })
                .clone()
        };
        let errors: Vec<String> = validator
            .iter_errors(body)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(
            errors.is_empty(),
            "{key}: body does not match the contract: {errors:?}\n{body}"
        );
    }
}
