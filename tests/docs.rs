//! The API reference: `openapi.yaml` gives every operation an example
//! request and answer that its own schemas accept, and `/docs` renders
//! every operation, schema and problem type from it, offline.

mod common;

use common::Server;
use reqwest::{Method, StatusCode};
use serde_json::Value;

fn contract() -> Value {
    serde_yaml::from_str(include_str!("../openapi.yaml")).expect("openapi.yaml parses")
}

/// Every operation: (method, path, operation).
fn operations(doc: &Value) -> Vec<(String, String, Value)> {
    let mut ops = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            if method != "parameters" {
                ops.push((method.clone(), path.clone(), op.clone()));
            }
        }
    }
    ops
}

/// `v` with a `$ref` replaced by what it names.
fn resolve<'a>(doc: &'a Value, v: &'a Value) -> &'a Value {
    match v["$ref"].as_str() {
        Some(r) => doc
            .pointer(r.trim_start_matches('#'))
            .expect("the $ref resolves"),
        None => v,
    }
}

/// Every example of a media type object, named.
fn examples_of(media: &Value) -> Vec<(String, Value)> {
    let mut all: Vec<(String, Value)> = media
        .get("example")
        .map(|e| ("example".to_string(), e.clone()))
        .into_iter()
        .collect();
    for (name, e) in media["examples"].as_object().into_iter().flatten() {
        all.push((name.clone(), e["value"].clone()));
    }
    all
}

/// Checks `value` against `schema` (whose `$ref`s point into `doc`).
fn check(doc: &Value, schema: &Value, value: &Value, what: &str) {
    let mut schema = schema.clone();
    if let Value::Object(m) = &mut schema {
        m.insert("components".into(), doc["components"].clone());
    }
    let validator = jsonschema::draft202012::new(&schema).expect("the schema compiles");
    let errors: Vec<String> = validator
        .iter_errors(value)
        .map(|e| format!("{e} at {}", e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{what}: {errors:?}\n{value}");
}

/// Each operation shows a request (an example of its body, else of a
/// parameter) and an answer (an example of its first success's body, else
/// of its headers for an image, else no body at all).
#[test]
fn every_operation_has_an_example_request_and_answer() {
    let doc = contract();
    for (method, path, op) in operations(&doc) {
        let what = format!("{method} {path}");
        let body_examples = op["requestBody"]["content"]
            .as_object()
            .into_iter()
            .flat_map(|c| c.values())
            .flat_map(examples_of)
            .count();
        let shared = doc["paths"][&path]["parameters"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let params: Vec<Value> = shared
            .iter()
            .chain(op["parameters"].as_array().into_iter().flatten())
            .map(|p| resolve(&doc, p).clone())
            .collect();
        let param_examples = params.iter().filter(|p| p.get("example").is_some()).count();
        if op.get("requestBody").is_some() {
            assert!(body_examples > 0, "{what}: no example body");
        } else {
            assert!(param_examples > 0, "{what}: no example request");
        }
        // Every required parameter has one, so an example request is whole.
        for p in params.iter().filter(|p| p["required"] == true) {
            assert!(
                p.get("example").is_some(),
                "{what}: `{}` has no example",
                p["name"]
            );
        }
        let responses = op["responses"].as_object().unwrap();
        let (status, success) = responses
            .iter()
            .find(|(s, _)| s.starts_with('2'))
            .unwrap_or_else(|| panic!("{what} has no success answer"));
        let success = resolve(&doc, success);
        let Some(content) = success["content"].as_object() else {
            assert_eq!(status, "204", "{what}: a body-less answer is a 204");
            continue;
        };
        for (media, m) in content {
            let shown = !examples_of(m).is_empty()
                || (media.starts_with("image/")
                    && success["headers"]
                        .as_object()
                        .into_iter()
                        .flat_map(|h| h.values())
                        .any(|h| {
                            let h = resolve(&doc, h);
                            h.get("example").is_some() || h["schema"].get("examples").is_some()
                        }));
            assert!(shown, "{what} {status} {media}: no example answer");
        }
    }
}

/// Every example of a body, an answer or a parameter is accepted by its
/// own schema: the examples cannot drift from the contract.
#[test]
fn every_example_matches_its_schema() {
    let doc = contract();
    let mut checked = 0;
    let mut media_examples = |what: &str, content: &Value| {
        for (media, m) in content.as_object().into_iter().flatten() {
            if !media.contains("json") {
                continue;
            }
            for (name, value) in examples_of(m) {
                check(
                    &doc,
                    &m["schema"],
                    &value,
                    &format!("{what} {media} {name}"),
                );
                checked += 1;
            }
        }
    };
    for (method, path, op) in operations(&doc) {
        let what = format!("{method} {path}");
        media_examples(&format!("{what} request"), &op["requestBody"]["content"]);
        for (status, r) in op["responses"].as_object().unwrap() {
            media_examples(&format!("{what} {status}"), &resolve(&doc, r)["content"]);
        }
    }
    for (name, r) in doc["components"]["responses"].as_object().unwrap() {
        media_examples(name, &r["content"]);
    }
    let mut params: Vec<Value> = doc["components"]["parameters"]
        .as_object()
        .unwrap()
        .values()
        .cloned()
        .collect();
    for (_, path, op) in operations(&doc) {
        let shared = doc["paths"][&path]["parameters"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        params.extend(
            shared
                .into_iter()
                .chain(op["parameters"].as_array().cloned().unwrap_or_default()),
        );
    }
    for p in params.iter().map(|p| resolve(&doc, p)) {
        if let Some(example) = p.get("example") {
            check(
                &doc,
                &p["schema"],
                example,
                &format!("parameter {}", p["name"]),
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} examples");
}

#[tokio::test]
async fn the_reference_page_shows_every_operation_schema_and_problem_and_fetches_nothing() {
    let s = Server::start().await;
    let (status, headers, _) = s.send(Method::GET, "/docs", "/docs", None).await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        headers["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    let policy = headers["content-security-policy"].to_str().unwrap();
    assert!(policy.starts_with("default-src 'none'"), "{policy}");
    let page = s.text("/docs").await;
    let doc = contract();
    // Every operation has its section, and its examples are in it.
    for (method, path, op) in operations(&doc) {
        let id = op["operationId"].as_str().unwrap();
        let start = page
            .find(&format!("id=\"op-{id}\""))
            .unwrap_or_else(|| panic!("{method} {path} has no section"));
        let section = &page[start..start + page[start..].find("</section>").unwrap()];
        assert!(section.contains(&path.replace('&', "&amp;")), "{id}");
        let example_count: usize = op["requestBody"]["content"]
            .as_object()
            .into_iter()
            .chain(
                op["responses"]
                    .as_object()
                    .into_iter()
                    .flat_map(|r| r.values().filter_map(|a| a["content"].as_object())),
            )
            .flat_map(|c| c.values())
            .map(|m| examples_of(m).len())
            .sum();
        assert_eq!(
            section.matches("class=\"example\"").count(),
            example_count,
            "{id}: every example of the operation is shown"
        );
    }
    for name in doc["components"]["schemas"].as_object().unwrap().keys() {
        assert!(page.contains(&format!("id=\"schema-{name}\"")), "{name}");
    }
    for name in doc["components"]["responses"].as_object().unwrap().keys() {
        assert!(page.contains(&format!("id=\"answer-{name}\"")), "{name}");
    }
    for code in twinpath::api::code::Code::ALL {
        let row = format!("id=\"problem-{code}\"");
        assert!(page.contains(&row), "{code}");
        assert!(page.contains(&format!("https://twinpath.dev/problems/{code}")));
    }
    // Nothing from elsewhere: no script, no fetched resource, no link out.
    for fetch in [
        "<script",
        " src=",
        "url(",
        "@import",
        "href=\"http",
        "href=\"//",
    ] {
        assert!(!page.contains(fetch), "the page holds `{fetch}`");
    }
}
