//! A real server on port 0, a real HTTP client, and the OpenAPI document as the
//! judge of every response body.

// Each test binary uses part of this module.
#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::Arc;

use reqwest::{Method, StatusCode};
use serde_json::Value;

pub mod fake_model;
use twinpath::api::AppState;
use twinpath::config::ServeConfig;

/// A running server and a client for it.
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
        let limits = config.connection_limits(twinpath::server::nofile::current());
        let (state, _) = AppState::open(config, clock).unwrap();
        tokio::spawn(twinpath::server::serve_on(
            listener,
            state,
            limits,
            std::future::pending(),
        ));
        Server {
            base,
            client: reqwest::Client::new(),
            key,
            contract: Arc::new(Contract::load()),
        }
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

    /// The body of a GET as bytes (images, maps), unjudged.
    pub async fn bytes(&self, path: &str) -> Vec<u8> {
        let res = self
            .client
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap();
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

    /// Creates a session holding `site`; returns its id.
    pub async fn session_with(&self, site: Value) -> String {
        let (status, body) = self
            .post(
                "/v1/sessions",
                "/v1/sessions",
                serde_json::json!({"site": site}),
            )
            .await;
        assert_eq!(status, StatusCode::CREATED, "{body}");
        body["id"].as_str().unwrap().to_string()
    }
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
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Waits (bounded: 200 tries 25 ms apart) until the real binary at `base`
/// answers `/healthz`.
pub async fn healthy(client: &reqwest::Client, base: &str) {
    for _ in 0..200 {
        if let Ok(r) = client.get(format!("{base}/healthz")).send().await
            && r.status().is_success()
        {
            return;
        }
        tokio::time::sleep(std::time::Duration::from_millis(25)).await;
    }
    panic!("the server never became healthy");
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

/// The path of session `id`, then `tail`.
pub fn route(id: &str, tail: &str) -> String {
    format!("/v1/sessions/{id}{tail}")
}

/// The stable `code` of a problem body, or "" when there is none.
pub fn code(body: &Value) -> &str {
    body["code"].as_str().unwrap_or("")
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
