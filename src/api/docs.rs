//! `GET /docs`: the API reference, an HTML page the server renders once from
//! the embedded `openapi.yaml`: every operation (parameters, request bodies,
//! answers, their examples), every schema, and every problem type with its
//! status and title (`#problems`, from the registry in [`super::code`]).
//!
//! Rendered on the server, with no script and nothing fetched from
//! elsewhere (its `Content-Security-Policy` forbids it), so it reads offline,
//! on a site tablet, saved to a file, or with JavaScript off. Descriptions are
//! CommonMark (`pulldown-cmark`), with raw HTML shown as text.

use std::fmt::Write as _;
use std::sync::OnceLock;

use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use pulldown_cmark_escape::escape_html;
use serde_json::Value;

use super::code::Code;
use super::error::PROBLEM_TYPES;

/// The page's policy: its own inline style, nothing else from anywhere.
const POLICY: &str =
    "default-src 'none'; style-src 'unsafe-inline'; base-uri 'none'; form-action 'none'";

/// `GET /docs`.
pub async fn page() -> Response {
    static PAGE: OnceLock<String> = OnceLock::new();
    let html = PAGE.get_or_init(|| {
        let doc: Value =
            serde_norway::from_str(super::ops::OPENAPI).expect("the embedded openapi.yaml parses");
        render(&doc, Code::ALL)
    });
    let mut response = html.as_str().into_response();
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/html; charset=utf-8"),
    );
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(POLICY),
    );
    response
}

/// The reference page of OpenAPI document `doc` with the problem types
/// `problems`.
pub fn render(doc: &Value, problems: &[Code]) -> String {
    let page = Page::new(doc);
    let mut out = String::new();
    let title = text(&doc["info"]["title"]);
    let _ = write!(
        out,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{} API {}</title><style>{STYLE}</style></head><body>",
        esc(&title),
        esc(&text(&doc["info"]["version"]))
    );
    page.nav(&mut out);
    out.push_str("<main>");
    page.intro(&mut out);
    for (tag, ops) in page.by_tag() {
        let _ = write!(out, "<h2 id=\"tag-{0}\">{0}</h2>", esc(&tag));
        for (method, path, op) in ops {
            page.operation(&mut out, method, path, op);
        }
    }
    page.shared_answers(&mut out);
    page.schemas(&mut out);
    problem_types(&mut out, problems);
    out.push_str("</main></body></html>\n");
    out
}

/// The document being rendered, and the parameter and header `$ref`s that
/// every operation and answer carries, shown once rather than on each.
struct Page<'a> {
    doc: &'a Value,
    common: Vec<&'a str>,
}

/// An operation: its method, path and body.
type Operation<'a> = (&'a str, &'a str, &'a Value);

const METHODS: [&str; 5] = ["get", "put", "post", "patch", "delete"];

impl<'a> Page<'a> {
    fn new(doc: &'a Value) -> Page<'a> {
        let mut page = Page {
            doc,
            common: Vec::new(),
        };
        page.common = page.shared_refs();
        page
    }

    /// The parameter `$ref`s every operation lists and the header `$ref`s
    /// every answer of an operation lists.
    fn shared_refs(&self) -> Vec<&'a str> {
        let ops: Vec<Operation<'a>> = self.by_tag().into_iter().flat_map(|(_, o)| o).collect();
        let refs = |list: &'a Value| -> Vec<&'a str> {
            list.as_array()
                .into_iter()
                .flatten()
                .chain(list.as_object().into_iter().flat_map(|m| m.values()))
                .filter_map(|p| p["$ref"].as_str())
                .collect()
        };
        let Some((_, _, first)) = ops.first() else {
            return Vec::new();
        };
        let answers = |op: &'a Value| {
            op["responses"]
                .as_object()
                .into_iter()
                .flat_map(|m| m.values())
                .filter(|r| r.get("$ref").is_none())
        };
        let mut common: Vec<&str> = refs(&first["parameters"]);
        common.extend(answers(first).flat_map(|r| refs(&r["headers"])));
        common.sort_unstable();
        common.dedup();
        common.retain(|r| {
            ops.iter().all(|(_, _, op)| {
                refs(&op["parameters"]).contains(r)
                    || answers(op).all(|a| refs(&a["headers"]).contains(r))
            })
        });
        common
    }

    /// Whether `v` is a `$ref` to what every operation carries.
    fn is_common(&self, v: &Value) -> bool {
        v["$ref"].as_str().is_some_and(|r| self.common.contains(&r))
    }

    /// Operations by their first tag, in the document's tag order.
    fn by_tag(&self) -> Vec<(String, Vec<Operation<'a>>)> {
        let mut tags: Vec<(String, Vec<Operation<'a>>)> = self.doc["tags"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| (text(&t["name"]), Vec::new()))
            .collect();
        for (path, item) in self.doc["paths"].as_object().into_iter().flatten() {
            for method in METHODS {
                let Some(op) = item.get(method) else { continue };
                let tag = op["tags"][0].as_str().unwrap_or("other").to_string();
                let at = match tags.iter().position(|(t, _)| *t == tag) {
                    Some(i) => i,
                    None => {
                        tags.push((tag, Vec::new()));
                        tags.len() - 1
                    }
                };
                tags[at].1.push((method, path, op));
            }
        }
        tags
    }

    fn nav(&self, out: &mut String) {
        out.push_str("<nav><p class=\"brand\">");
        out.push_str(&esc(&text(&self.doc["info"]["title"])));
        out.push_str("</p>");
        for (tag, ops) in self.by_tag() {
            let _ = write!(out, "<p><a href=\"#tag-{0}\">{0}</a></p><ul>", esc(&tag));
            for (method, path, op) in ops {
                let _ = write!(
                    out,
                    "<li><a href=\"#op-{}\"><span class=\"m {method}\">{}</span> {}</a></li>",
                    esc(&text(&op["operationId"])),
                    method.to_uppercase(),
                    esc(path)
                );
            }
            out.push_str("</ul>");
        }
        out.push_str(
            "<p><a href=\"#answers\">shared answers</a></p><p><a href=\"#schemas\">schemas</a></p>\
             <p><a href=\"#problems\">problem types</a></p></nav>",
        );
    }

    fn intro(&self, out: &mut String) {
        let info = &self.doc["info"];
        let _ = write!(
            out,
            "<h1>{} <small>{}</small></h1><p class=\"lead\">{}</p>{}",
            esc(&text(&info["title"])),
            esc(&text(&info["version"])),
            esc(&text(&info["summary"])),
            markdown(&text(&info["description"]))
        );
        let _ = write!(
            out,
            "<p>The contract itself: <a href=\"/openapi.yaml\"><code>/openapi.yaml</code></a>. \
             Licence: {}.</p>",
            esc(&text(&info["license"]["name"]))
        );
        let (params, headers): (Vec<&str>, Vec<&str>) = self
            .common
            .iter()
            .partition(|r| r.starts_with("#/components/parameters/"));
        if !params.is_empty() || !headers.is_empty() {
            out.push_str("<h3>On every operation</h3>");
            let params: Vec<&Value> = params.iter().map(|r| self.at(r)).collect();
            if !params.is_empty() {
                self.parameters(out, &params);
            }
            let headers: serde_json::Map<String, Value> = headers
                .iter()
                .map(|r| {
                    (
                        r.rsplit('/').next().unwrap_or(r).to_string(),
                        self.at(r).clone(),
                    )
                })
                .collect();
            self.headers(out, &Value::Object(headers));
        }
    }

    /// What `$ref` `r` names.
    fn at(&self, r: &str) -> &'a Value {
        self.doc
            .pointer(r.trim_start_matches('#'))
            .unwrap_or(&Value::Null)
    }

    /// `$ref`s resolved to the object they name (one level, as the
    /// document uses them).
    fn resolve(&self, v: &'a Value) -> &'a Value {
        match v.get("$ref").and_then(Value::as_str) {
            Some(r) => self
                .doc
                .pointer(r.trim_start_matches('#'))
                .unwrap_or(&Value::Null),
            None => v,
        }
    }

    fn operation(&self, out: &mut String, method: &str, path: &str, op: &Value) {
        let id = text(&op["operationId"]);
        let _ = write!(
            out,
            "<section class=\"op\" id=\"op-{}\"><h3><span class=\"m {method}\">{}</span> <code>{}</code></h3>\
             <p><b>{}</b> <small>operationId <code>{}</code></small></p>{}",
            esc(&id),
            method.to_uppercase(),
            esc(path),
            esc(&text(&op["summary"])),
            esc(&id),
            markdown(&text(&op["description"]))
        );
        let shared = &self.doc["paths"][path]["parameters"];
        let params: Vec<&Value> = shared
            .as_array()
            .into_iter()
            .chain(op["parameters"].as_array())
            .flatten()
            .filter(|p| !self.is_common(p))
            .map(|p| self.resolve(p))
            .collect();
        if !params.is_empty() {
            self.parameters(out, &params);
        }
        if let Some(body) = op.get("requestBody") {
            let required = if body["required"].as_bool() == Some(true) {
                "required"
            } else {
                "optional"
            };
            let _ = write!(out, "<h4>Request body <small>{required}</small></h4>");
            self.contents(out, &body["content"]);
        }
        out.push_str("<h4>Answers</h4>");
        for (status, response) in op["responses"].as_object().into_iter().flatten() {
            self.answer(out, status, response);
        }
        out.push_str("</section>");
    }

    /// One answer; a shared one (a `$ref`) as a line that links to it.
    fn answer(&self, out: &mut String, status: &str, response: &Value) {
        let shared = response["$ref"]
            .as_str()
            .map(|r| r.rsplit('/').next().unwrap_or(r));
        let response = self.resolve(response);
        let _ = write!(
            out,
            "<div class=\"answer\"><p><span class=\"status s{}\">{}</span> {}",
            &status[..1],
            esc(status),
            inline_markdown(&text(&response["description"]))
        );
        if let Some(name) = shared {
            let _ = write!(
                out,
                " <a href=\"#answer-{0}\">(shared: {0})</a></p></div>",
                esc(name)
            );
            return;
        }
        out.push_str("</p>");
        self.headers(out, &response["headers"]);
        self.contents(out, &response["content"]);
        out.push_str("</div>");
    }

    /// The answers operations share, each with its headers and examples.
    fn shared_answers(&self, out: &mut String) {
        out.push_str("<h2 id=\"answers\">Shared answers</h2>");
        let answers = &self.doc["components"]["responses"];
        for (name, response) in answers.as_object().into_iter().flatten() {
            let _ = write!(
                out,
                "<section class=\"schema\" id=\"answer-{0}\"><h3>{0}</h3>{1}",
                esc(name),
                markdown(&text(&response["description"]))
            );
            self.headers(out, &response["headers"]);
            self.contents(out, &response["content"]);
            out.push_str("</section>");
        }
    }

    fn parameters(&self, out: &mut String, params: &[&Value]) {
        out.push_str(
            "<h4>Parameters</h4><table><tr><th>name</th><th>in</th><th>type</th><th>about</th><th>example</th></tr>",
        );
        for p in params {
            let required = if p["required"].as_bool() == Some(true) {
                " <i>required</i>"
            } else {
                ""
            };
            let _ = write!(
                out,
                "<tr><td><code>{}</code>{required}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&text(&p["name"])),
                esc(&text(&p["in"])),
                self.type_of(&p["schema"]),
                inline_markdown(&text(&p["description"])),
                p.get("example").map(example_inline).unwrap_or_default()
            );
        }
        out.push_str("</table>");
    }

    fn headers(&self, out: &mut String, headers: &Value) {
        let Some(headers) = headers.as_object().filter(|h| !h.is_empty()) else {
            return;
        };
        let headers: Vec<(&String, &Value)> =
            headers.iter().filter(|(_, h)| !self.is_common(h)).collect();
        if headers.is_empty() {
            return;
        }
        out.push_str(
            "<table class=\"headers\"><tr><th>header</th><th>type</th><th>about</th></tr>",
        );
        for (name, h) in headers {
            let h = self.resolve(h);
            let _ = write!(
                out,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>",
                esc(name),
                self.type_of(&h["schema"]),
                inline_markdown(&text(&h["description"]))
            );
        }
        out.push_str("</table>");
    }

    /// Each media type with its schema and examples.
    fn contents(&self, out: &mut String, content: &Value) {
        for (media, m) in content.as_object().into_iter().flatten() {
            let _ = write!(
                out,
                "<p class=\"media\"><code>{}</code> {}</p>",
                esc(media),
                self.type_of(&m["schema"])
            );
            if let Some(schema) = m.get("schema").filter(|s| s.get("$ref").is_none()) {
                self.properties(out, schema, 0);
            }
            if let Some(example) = m.get("example") {
                example_block(out, "Example", example);
            }
            for (name, e) in m["examples"].as_object().into_iter().flatten() {
                let label = match e["summary"].as_str() {
                    Some(s) => format!("Example <code>{}</code>: {}", esc(name), esc(s)),
                    None => format!("Example <code>{}</code>", esc(name)),
                };
                example_block(out, &label, &e["value"]);
            }
        }
    }

    fn schemas(&self, out: &mut String) {
        out.push_str("<h2 id=\"schemas\">Schemas</h2>");
        let schemas = &self.doc["components"]["schemas"];
        for (name, schema) in schemas.as_object().into_iter().flatten() {
            let _ = write!(
                out,
                "<section class=\"schema\" id=\"schema-{0}\"><h3>{0}</h3>{1}<p>{2}</p>",
                esc(name),
                markdown(&text(&schema["description"])),
                self.type_of(schema)
            );
            self.properties(out, schema, 0);
            out.push_str("</section>");
        }
    }

    /// The members of an object schema (and of each `allOf` part, and each
    /// inline object variant), nested objects a level deeper, at most three.
    fn properties(&self, out: &mut String, schema: &Value, depth: usize) {
        if depth > 2 {
            return;
        }
        for part in ["allOf", "oneOf", "anyOf"] {
            for s in schema[part].as_array().into_iter().flatten() {
                if s.get("$ref").is_none() {
                    self.properties(out, s, depth);
                }
            }
        }
        let Some(props) = schema["properties"].as_object() else {
            return;
        };
        let required: Vec<&str> = schema["required"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(Value::as_str)
            .collect();
        out.push_str("<table><tr><th>member</th><th>type</th><th>about</th></tr>");
        for (name, p) in props {
            let must = if required.contains(&name.as_str()) {
                " <i>required</i>"
            } else {
                ""
            };
            let _ = write!(
                out,
                "<tr><td><code>{}</code>{must}</td><td>{}</td><td>{}",
                esc(name),
                self.type_of(p),
                inline_markdown(&text(&p["description"]))
            );
            let nested = if p["type"] == "array" { &p["items"] } else { p };
            if nested.get("properties").is_some() {
                self.properties(out, nested, depth + 1);
            }
            out.push_str("</td></tr>");
        }
        out.push_str("</table>");
    }

    /// A schema's type in a few words, `$ref`s as links.
    fn type_of(&self, s: &Value) -> String {
        if let Some(r) = s.get("$ref").and_then(Value::as_str) {
            let name = r.rsplit('/').next().unwrap_or(r);
            return format!("<a href=\"#schema-{0}\">{0}</a>", esc(name));
        }
        if let Some(c) = s.get("const") {
            return format!("<code>{}</code>", esc(&c.to_string()));
        }
        if let Some(values) = s["enum"].as_array() {
            let values: Vec<String> = values
                .iter()
                .map(|v| {
                    format!(
                        "<code>{}</code>",
                        esc(v.as_str().map_or(&v.to_string(), |s| s))
                    )
                })
                .collect();
            return format!("one of {}", values.join(" | "));
        }
        for part in ["oneOf", "anyOf"] {
            if let Some(variants) = s[part].as_array() {
                let kinds: Vec<String> = variants.iter().map(|v| self.type_of(v)).collect();
                return kinds.join(" or ");
            }
        }
        if let Some(parts) = s["allOf"].as_array() {
            let kinds: Vec<String> = parts.iter().map(|v| self.type_of(v)).collect();
            return kinds.join(" and ");
        }
        let base = match &s["type"] {
            Value::String(t) => t.clone(),
            Value::Array(ts) => ts.iter().map(text).collect::<Vec<_>>().join(" or "),
            _ => "any".into(),
        };
        let kind = if base == "array" {
            format!("array of {}", self.type_of(&s["items"]))
        } else if base == "object" && s["additionalProperties"].is_object() {
            format!("map of {}", self.type_of(&s["additionalProperties"]))
        } else {
            base
        };
        format!("{kind}{}", constraints(s))
    }
}

/// Ranges, lengths, formats and defaults, in small type.
fn constraints(s: &Value) -> String {
    let mut notes = Vec::new();
    let bounds = [
        ("minimum", "≥"),
        ("exclusiveMinimum", ">"),
        ("maximum", "≤"),
        ("exclusiveMaximum", "<"),
        ("minItems", "items ≥"),
        ("maxItems", "items ≤"),
        ("minLength", "length ≥"),
        ("maxLength", "length ≤"),
    ];
    for (key, word) in bounds {
        if let Some(v) = s.get(key) {
            notes.push(format!("{word} {v}"));
        }
    }
    if let Some(f) = s["format"].as_str() {
        notes.push(f.to_string());
    }
    if let Some(d) = s.get("default") {
        notes.push(format!("default {d}"));
    }
    if notes.is_empty() {
        String::new()
    } else {
        format!(" <small>({})</small>", esc(&notes.join(", ")))
    }
}

/// Every problem type: its anchor, `type` URI, status and title.
fn problem_types(out: &mut String, problems: &[Code]) {
    out.push_str(
        "<h2 id=\"problems\">Problem types</h2><p>Every error answer is \
         <code>application/problem+json</code> (RFC 9457) whose <code>type</code> is one of \
         these URIs (identifiers, not fetched) and whose <code>code</code> names it. \
         <code>pointer</code> is an RFC 6901 JSON pointer into the request body; \
         <code>instance</code> the path of the request.</p>\
         <table><tr><th>code</th><th>status</th><th>title</th><th>type</th></tr>",
    );
    for code in problems {
        let _ = write!(
            out,
            "<tr id=\"problem-{0}\"><td><code>{0}</code></td><td>{1}</td><td>{2}</td><td><code>{3}{0}</code></td></tr>",
            code.as_str(),
            code.status().as_u16(),
            esc(code.title()),
            PROBLEM_TYPES
        );
    }
    out.push_str("</table>");
}

/// An example as a block: JSON pretty-printed, text as it is.
fn example_block(out: &mut String, label: &str, value: &Value) {
    let body = match value {
        Value::String(s) => s.clone(),
        v => {
            let mut text = String::new();
            pretty(&mut text, v, 0);
            text
        }
    };
    let _ = write!(
        out,
        "<details class=\"example\" open><summary>{label}</summary><pre><code>{}</code></pre></details>",
        esc(&body)
    );
}

/// Most characters a collection is written on one line with.
const LINE: usize = 72;

/// `value` as JSON, each collection that fits on one line written on one,
/// the others one member a line, indented by two.
fn pretty(out: &mut String, value: &Value, indent: usize) {
    let flat = value.to_string();
    let (open, close, items): (char, char, Vec<(Option<&String>, &Value)>) = match value {
        Value::Array(a) if indent + flat.len() > LINE => {
            ('[', ']', a.iter().map(|v| (None, v)).collect())
        }
        Value::Object(m) if indent + flat.len() > LINE => {
            ('{', '}', m.iter().map(|(k, v)| (Some(k), v)).collect())
        }
        _ => {
            out.push_str(&flat);
            return;
        }
    };
    out.push(open);
    for (i, (key, v)) in items.iter().enumerate() {
        out.push_str(if i == 0 { "\n" } else { ",\n" });
        out.push_str(&" ".repeat(indent + 2));
        if let Some(k) = key {
            let _ = write!(out, "{}: ", Value::from(k.as_str()));
        }
        pretty(out, v, indent + 2);
    }
    let _ = write!(out, "\n{}{close}", " ".repeat(indent));
}

/// A parameter's example, in a table cell.
fn example_inline(value: &Value) -> String {
    let shown = value
        .as_str()
        .map_or_else(|| value.to_string(), str::to_string);
    format!("<code>{}</code>", esc(&shown))
}

/// A string member's text, or "" when it has none.
fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        v => v.to_string(),
    }
}

/// `s` with HTML's special characters escaped.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    // Writing into a String cannot fail.
    let _ = escape_html(&mut out, s);
    out
}

/// CommonMark as HTML; raw HTML in it is shown as text.
fn markdown(md: &str) -> String {
    use pulldown_cmark::{Event, Parser};
    let events = Parser::new(md).map(|e| match e {
        Event::Html(h) | Event::InlineHtml(h) => Event::Text(h),
        e => e,
    });
    let mut out = String::new();
    pulldown_cmark::html::push_html(&mut out, events);
    out
}

/// CommonMark of one paragraph, without the paragraph's tags.
fn inline_markdown(md: &str) -> String {
    let html = markdown(md);
    let trimmed = html.trim();
    match trimmed
        .strip_prefix("<p>")
        .and_then(|t| t.strip_suffix("</p>"))
    {
        Some(inner) if !inner.contains("<p>") => inner.to_string(),
        _ => html,
    }
}

const STYLE: &str = "\
:root{--ink:#1d2433;--muted:#5b6475;--line:#dde1e8;--paper:#fff;--tint:#f5f7fa}\
*{box-sizing:border-box}body{margin:0;font:15px/1.5 system-ui,sans-serif;color:var(--ink);\
background:var(--paper);display:flex}\
nav{position:sticky;top:0;height:100vh;overflow:auto;width:17rem;flex:none;padding:1rem;\
background:var(--tint);border-right:1px solid var(--line);font-size:13px}\
nav ul{list-style:none;margin:0 0 .6rem;padding:0}nav li{margin:.15rem 0}\
nav a{color:var(--ink);text-decoration:none}nav p{margin:.6rem 0 .2rem;font-weight:600}\
.brand{font-size:18px}main{flex:1;min-width:0;padding:1rem 2rem;max-width:70rem}\
h1 small,h3 small{color:var(--muted);font-weight:400}.lead{font-size:17px;color:var(--muted)}\
h2{border-bottom:2px solid var(--line);padding-bottom:.2rem;margin-top:2.5rem;text-transform:capitalize}\
section.op,section.schema{border:1px solid var(--line);border-radius:6px;padding:.2rem 1rem 1rem;\
margin:1rem 0}h4{margin:1rem 0 .3rem}\
.m{display:inline-block;min-width:3.6rem;text-align:center;border-radius:4px;padding:0 .3rem;\
color:#fff;font:600 12px/1.7 ui-monospace,monospace}\
.get{background:#2f6fdb}.post{background:#1f8a4c}.put{background:#b7791f}.delete{background:#c53030}\
.patch{background:#6b46c1}\
.status{font:600 13px ui-monospace,monospace;padding:0 .3rem;border-radius:3px;background:var(--tint)}\
.s2{color:#1f8a4c}.s3{color:#2f6fdb}.s4{color:#b7791f}.s5{color:#c53030}\
table{border-collapse:collapse;width:100%;margin:.3rem 0;font-size:13px}\
th,td{border:1px solid var(--line);padding:.25rem .45rem;text-align:left;vertical-align:top}\
th{background:var(--tint)}td table{margin:.4rem 0 0}\
code{font:13px ui-monospace,monospace;background:var(--tint);padding:0 .2rem;border-radius:3px}\
pre{background:#10151f;color:#e6e9ef;padding:.6rem .8rem;border-radius:5px;overflow:auto;max-height:24rem}\
pre code{background:none;color:inherit;padding:0}.answer{border-top:1px dashed var(--line);padding-top:.3rem}\
details.example summary{cursor:pointer;color:var(--muted)}.media{margin:.3rem 0}\
@media (max-width:50rem){body{display:block}nav{position:static;height:auto;width:auto}\
main{padding:1rem}}";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_html_in_a_description_is_shown_as_text() {
        let html = markdown("a `code` and <script>alert(1)</script>");
        assert!(html.contains("<code>code</code>"), "{html}");
        assert!(!html.contains("<script>"), "{html}");
        assert_eq!(inline_markdown("one *line*"), "one <em>line</em>");
    }

    #[test]
    fn examples_keep_short_collections_on_one_line() {
        let v =
            serde_json::json!({"path": [[7.79, 11.26], [7.84, 11.26]], "long": ["a".repeat(80)]});
        let mut text = String::new();
        pretty(&mut text, &v, 0);
        assert_eq!(
            text,
            format!(
                "{{\n  \"long\": [\n    \"{}\"\n  ],\n  \"path\": [[7.79,11.26],[7.84,11.26]]\n}}",
                "a".repeat(80)
            )
        );
        let back: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn types_read_as_words_with_links() {
        let doc = serde_json::json!({});
        let page = Page::new(&doc);
        let s = serde_json::json!({"type": "array", "items": {"$ref": "#/components/schemas/Position"}, "minItems": 1});
        assert_eq!(
            page.type_of(&s),
            "array of <a href=\"#schema-Position\">Position</a> <small>(items ≥ 1)</small>"
        );
        let m = serde_json::json!({"type": "object", "additionalProperties": {"type": "number", "minimum": 0}});
        assert_eq!(page.type_of(&m), "map of number <small>(≥ 0)</small>");
    }
}
