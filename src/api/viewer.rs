//! The viewer at `/`: a page of plain HTML, CSS and JavaScript modules
//! (no build step, nothing fetched from elsewhere), embedded in the binary
//! at compile time from `assets/viewer/` and served under `/viewer/`.
//!
//! The page is a client of the public API only: it reads and changes the
//! twin through `/v1` like any dashboard, sends the API key (kept in the
//! tab's `sessionStorage`) in the `Authorization` header, and follows the
//! session's event stream ([`super::events`]) with `fetch`. The pages are
//! answered without a key: they hold no data. A Content-Security-Policy
//! allows nothing but this origin: no inline script or style, no other
//! host, no framing.

use axum::extract::Path;
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// One embedded file.
struct Asset {
    name: &'static str,
    media: &'static str,
    body: &'static str,
}

/// An embedded file of `assets/viewer/`, served under `/viewer/` by its
/// name with media type `$media`.
macro_rules! asset {
    ($name:literal, $media:literal) => {
        Asset {
            name: $name,
            media: $media,
            body: include_str!(concat!("../../assets/viewer/", $name)),
        }
    };
}

/// Every file of the viewer, by the name it is served under `/viewer/`.
const ASSETS: &[Asset] = &[
    asset!("index.html", "text/html; charset=utf-8"),
    asset!("viewer.css", "text/css; charset=utf-8"),
    asset!("viewer.js", "text/javascript; charset=utf-8"),
    asset!("api.js", "text/javascript; charset=utf-8"),
    asset!("map.js", "text/javascript; charset=utf-8"),
    asset!("icon.svg", "image/svg+xml"),
];

/// The policy every viewer file is served with: this origin only.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; object-src 'none'; \
     base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// `GET /`: the viewer's page.
pub async fn index() -> Response {
    serve(&ASSETS[0])
}

/// `GET /viewer/{name}`: one of the viewer's files; 404 `not_found` for a
/// name it does not have.
pub async fn asset(Path(name): Path<String>) -> Response {
    match ASSETS.iter().find(|a| a.name == name) {
        Some(a) => serve(a),
        None => ApiError::for_status(StatusCode::NOT_FOUND).into_response(),
    }
}

fn serve(asset: &Asset) -> Response {
    let headers = [
        (header::CONTENT_TYPE, asset.media),
        (header::CONTENT_SECURITY_POLICY, CONTENT_SECURITY_POLICY),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        // Share links name a session: they are not sent on to other sites.
        (header::REFERRER_POLICY, "no-referrer"),
        // Revalidated each time, so a new binary's viewer is used at once.
        (header::CACHE_CONTROL, "no-cache"),
    ]
    .map(|(name, value): (HeaderName, &str)| (name, HeaderValue::from_static(value)));
    (headers, asset.body).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_the_page_names_is_embedded() {
        let text: String = ASSETS.iter().map(|a| a.body).collect();
        let mut named = 0;
        for part in text.split("/viewer/").skip(1) {
            let name: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '.')
                .collect();
            assert!(
                ASSETS.iter().any(|a| a.name == name),
                "`/viewer/{name}` is not embedded"
            );
            named += 1;
        }
        assert!(named >= 5, "the page names its files: {named}");
    }

    #[test]
    fn no_file_reaches_for_another_origin_or_inline_code() {
        for a in ASSETS {
            for banned in [
                "http://",
                "https://",
                "<style",
                "onclick=",
                "javascript:",
                "eval(",
            ] {
                // The SVG namespace is a name, not a fetch.
                let body = a.body.replace("http://www.w3.org/2000/svg", "");
                assert!(!body.contains(banned), "{} contains `{banned}`", a.name);
            }
        }
        let html = ASSETS[0].body;
        assert!(!html.contains("<script>"), "inline script in the page");
    }
}
