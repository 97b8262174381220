//! A local OpenAI-compatible Chat Completions server on a real port that
//! answers from a script (or from what each request asks), remembers every
//! request it was sent, and counts the calls it holds at once: the model
//! behind the `llm` sensor's tests.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::http::{HeaderMap, StatusCode};
use serde_json::{Value, json};

/// One scripted answer of the fake model server.
#[derive(Clone)]
pub struct Step {
    pub status: u16,
    pub body: String,
    pub delay: Duration,
    pub retry_after: Option<&'static str>,
}

impl Step {
    /// A completion whose message says `content`, finished normally.
    pub fn answer(content: &str) -> Step {
        Step::completion(json!({"role": "assistant", "content": content}), "stop")
    }

    /// A completion of `message`, finished for `finish`.
    pub fn completion(message: Value, finish: &str) -> Step {
        Step {
            status: 200,
            body: json!({
                "id": "chatcmpl-1", "object": "chat.completion", "model": "fake-model-v1",
                "choices": [{"index": 0, "message": message, "finish_reason": finish}],
            })
            .to_string(),
            delay: Duration::ZERO,
            retry_after: None,
        }
    }

    /// An error answer with this status, in OpenAI's error shape.
    pub fn status(status: u16) -> Step {
        Step::error(status, "busy")
    }

    /// An error answer with this status and message.
    pub fn error(status: u16, message: &str) -> Step {
        Step {
            status,
            body: json!({"error": {"message": message, "type": "server_error"}}).to_string(),
            delay: Duration::ZERO,
            retry_after: None,
        }
    }

    /// The same step, answered after `delay`.
    pub fn after(self, delay: Duration) -> Step {
        Step { delay, ..self }
    }
}

/// What the fake server saw of one request.
#[derive(Clone, Debug)]
pub struct Seen {
    pub body: Value,
    pub authorization: Option<String>,
}

/// What the fake server answers: scripted steps, or a reply made from each
/// request.
enum Script {
    Steps(VecDeque<Step>),
    Reply(Box<dyn Fn(&Value) -> Step + Send + Sync>),
}

impl Script {
    /// The next answer, to `request`: the last step repeats once the rest
    /// are used.
    fn next(&mut self, request: &Value) -> Step {
        match self {
            Script::Steps(q) if q.len() > 1 => q.pop_front().unwrap(),
            Script::Steps(q) => q.front().cloned().unwrap(),
            Script::Reply(f) => f(request),
        }
    }
}

/// The fake server, running.
pub struct FakeModel {
    /// Its base URL, `/v1` included.
    pub base: String,
    seen: Arc<Mutex<Vec<Seen>>>,
    peak: Arc<AtomicUsize>,
}

/// Counts a call in flight while it lives, and keeps the highest count.
struct InFlight {
    now: Arc<AtomicUsize>,
}

impl InFlight {
    fn enter(now: &Arc<AtomicUsize>, peak: &AtomicUsize) -> InFlight {
        let held = now.fetch_add(1, Ordering::SeqCst) + 1;
        peak.fetch_max(held, Ordering::SeqCst);
        InFlight { now: now.clone() }
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.now.fetch_sub(1, Ordering::SeqCst);
    }
}

impl FakeModel {
    /// Serves `script` in order; the last step repeats once the rest are used.
    pub async fn start(script: Vec<Step>) -> FakeModel {
        FakeModel::serve(Script::Steps(VecDeque::from(script))).await
    }

    /// Answers each request with what `reply` makes of its body.
    pub async fn replying(reply: impl Fn(&Value) -> Step + Send + Sync + 'static) -> FakeModel {
        FakeModel::serve(Script::Reply(Box::new(reply))).await
    }

    async fn serve(script: Script) -> FakeModel {
        let script = Arc::new(Mutex::new(script));
        let seen = Arc::new(Mutex::new(Vec::new()));
        let (now, peak) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
        let (s, q, p) = (seen.clone(), script.clone(), peak.clone());
        let handler = move |headers: HeaderMap, body: axum::Json<Value>| {
            let (seen, script, now, peak) = (s.clone(), q.clone(), now.clone(), p.clone());
            async move {
                // Dropped with the handler's future, answered or cancelled.
                let _held = InFlight::enter(&now, &peak);
                let step = script.lock().unwrap().next(&body.0);
                seen.lock().unwrap().push(Seen {
                    body: body.0,
                    authorization: headers
                        .get("authorization")
                        .and_then(|v| v.to_str().ok())
                        .map(String::from),
                });
                tokio::time::sleep(step.delay).await;
                let mut res = axum::response::Response::builder()
                    .status(StatusCode::from_u16(step.status).unwrap())
                    .header("content-type", "application/json");
                if let Some(r) = step.retry_after {
                    res = res.header("retry-after", r);
                }
                res.body(axum::body::Body::from(step.body)).unwrap()
            }
        };
        let app = axum::Router::new().route("/v1/chat/completions", axum::routing::post(handler));
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let base = format!("http://{}/v1", listener.local_addr().unwrap());
        tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
        FakeModel { base, seen, peak }
    }

    /// Every request it was sent, in order of arrival.
    pub fn seen(&self) -> Vec<Seen> {
        self.seen.lock().unwrap().clone()
    }

    /// The most calls it held at once.
    pub fn peak(&self) -> usize {
        self.peak.load(Ordering::SeqCst)
    }
}
