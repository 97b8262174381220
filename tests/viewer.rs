//! The viewer at `/`, as a browser fetches it: the page and every file it
//! names, each with its media type and a policy that allows this origin
//! only; no key needed for the page even when `/v1` needs one; an unknown
//! file is 404. (`.ci/run` drives the page itself in headless Chromium.)

mod common;

use common::Server;
use reqwest::{Method, StatusCode};

async fn fetch(server: &Server, path: &str) -> reqwest::Response {
    server.raw(Method::GET, path).await
}

fn header(res: &reqwest::Response, name: &str) -> String {
    res.headers()
        .get(name)
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default()
}

#[tokio::test]
async fn the_page_and_its_files_are_served_with_a_self_only_policy() {
    let server = Server::with(|c| c.api_keys = vec!["k".into()]).await;
    let page = fetch(&server, "/").await;
    assert_eq!(page.status(), StatusCode::OK);
    assert_eq!(header(&page, "content-type"), "text/html; charset=utf-8");
    let policy = header(&page, "content-security-policy");
    assert!(policy.starts_with("default-src 'self'"), "{policy}");
    assert!(policy.contains("frame-ancestors 'none'"));
    let html = page.text().await.unwrap();
    // Every file the page (and each module) names is served, with its type.
    let mut pending: Vec<String> = vec![html];
    let mut seen = std::collections::BTreeSet::new();
    while let Some(text) = pending.pop() {
        for part in text.split("/viewer/").skip(1) {
            let name: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '.')
                .collect();
            if !seen.insert(name.clone()) {
                continue;
            }
            let res = fetch(&server, &format!("/viewer/{name}")).await;
            assert_eq!(res.status(), StatusCode::OK, "{name}");
            let media = header(&res, "content-type");
            let expected = match name.rsplit_once('.').unwrap().1 {
                "js" => "text/javascript; charset=utf-8",
                "css" => "text/css; charset=utf-8",
                "svg" => "image/svg+xml",
                other => panic!("unexpected file type {other}"),
            };
            assert_eq!(media, expected, "{name}");
            assert_eq!(header(&res, "x-content-type-options"), "nosniff");
            assert!(header(&res, "content-security-policy").starts_with("default-src 'self'"));
            pending.push(res.text().await.unwrap());
        }
    }
    for name in ["viewer.js", "api.js", "map.js", "viewer.css", "icon.svg"] {
        assert!(seen.contains(name), "{name} is reached from the page");
    }
    // The page needs no key; the API behind it does.
    assert_eq!(
        fetch(&server, "/v1/sessions").await.status(),
        StatusCode::UNAUTHORIZED
    );
}

#[tokio::test]
async fn an_unknown_file_is_404_problem_json() {
    let server = Server::start().await;
    for path in ["/viewer/nope.js", "/viewer/..%2Fsrc%2Fmain.rs"] {
        let res = fetch(&server, path).await;
        let (status, _, body) = server.judge(Method::GET, "/viewer/{name}", res).await;
        assert_eq!(
            (status, common::code(&body)),
            (StatusCode::NOT_FOUND, "not_found"),
            "{path}"
        );
    }
}
