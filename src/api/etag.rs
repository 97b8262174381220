//! Entity tags on the reads a dashboard polls (RFC 9110 §8.8.3, §13.1.2):
//! the site, the obstacles, the exports and the cost maps carry a strong
//! `ETag`, and a GET whose `If-None-Match` names it is answered 304 Not
//! Modified with no body.
//!
//! The tag is the first 128 bits of the SHA-256 of the body, so it changes
//! exactly when the answer's bytes do: a new site, an observation, a
//! retraction, and beliefs ageing between two requests (the body shows the
//! beliefs of now) all change it, and nothing else does. It is computed where
//! the body is made, on the work pool for the large ones ([`Tagged::new`]).
//! A 304 saves the transfer, not the work of making the body.
//!
//! Revalidation ([`revalidate`]) sits outside the gzip layer: a gzipped body
//! is another representation, so its tag is made weak (`W/"…"`), and
//! `If-None-Match` compares weakly, so either form matches.

use axum::extract::Request;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use headers::HeaderMapExt;
use sha2::{Digest, Sha256};

/// A body with its media type and entity tag.
#[derive(Debug, Clone)]
pub struct Tagged {
    media: &'static str,
    body: Vec<u8>,
    tag: HeaderValue,
}

/// The strong entity tag of `body`: `"` + 32 hex digits + `"`.
pub fn tag_of(body: &[u8]) -> HeaderValue {
    let digest = Sha256::digest(body);
    let hex: String = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
    HeaderValue::from_str(&format!("\"{hex}\"")).expect("hex digits are a valid header")
}

impl Tagged {
    /// `body` of type `media`, tagged with its digest.
    pub fn new(media: &'static str, body: Vec<u8>) -> Tagged {
        let tag = tag_of(&body);
        Tagged { media, body, tag }
    }

    /// `value` as JSON of type `media`, tagged.
    pub fn json(media: &'static str, value: &impl serde::Serialize) -> Tagged {
        // Serialising a value of plain data cannot fail.
        Tagged::new(media, serde_json::to_vec(value).unwrap_or_default())
    }
}

impl IntoResponse for Tagged {
    fn into_response(self) -> Response {
        let mut response = self.body.into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(self.media));
        headers.insert(header::ETAG, self.tag);
        // Kept by caches, but asked about again each time: beliefs move.
        headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
        response
    }
}

/// The middleware: a tagged GET or HEAD answer's tag is made weak when the
/// body was content-coded, and the answer becomes 304 Not Modified when
/// the request's `If-None-Match` names it (weak comparison, or `*`).
pub async fn revalidate(req: Request, next: Next) -> Response {
    let safe = matches!(*req.method(), Method::GET | Method::HEAD);
    let wanted = req.headers().typed_get::<headers::IfNoneMatch>();
    let mut response = next.run(req).await;
    if !safe || response.status() != StatusCode::OK {
        return response;
    }
    let encoded = response.headers().contains_key(header::CONTENT_ENCODING);
    let Some(tag) = response.headers().get(header::ETAG).cloned() else {
        return response;
    };
    let tag = if encoded && !tag.as_bytes().starts_with(b"W/") {
        let weak = [b"W/", tag.as_bytes()].concat();
        let weak = HeaderValue::from_bytes(&weak).unwrap_or(tag);
        response.headers_mut().insert(header::ETAG, weak.clone());
        weak
    } else {
        tag
    };
    let unchanged = match (wanted, tag.to_str().ok().and_then(|t| t.parse().ok())) {
        (Some(wanted), Some(etag)) => !wanted.precondition_passes(&etag),
        _ => false,
    };
    if unchanged {
        not_modified(response.headers())
    } else {
        response
    }
}

/// 304 with the headers RFC 9110 §15.4.5 has it repeat from the 200 it
/// stands for, and no representation metadata beyond them.
fn not_modified(of: &HeaderMap) -> Response {
    let mut response = StatusCode::NOT_MODIFIED.into_response();
    for name in [header::ETAG, header::CACHE_CONTROL, header::VARY] {
        if let Some(v) = of.get(&name) {
            response.headers_mut().insert(name, v.clone());
        }
    }
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tag_is_strong_and_follows_the_bytes() {
        let a = tag_of(b"{\"mean\":0.5}");
        assert_eq!(a.len(), 34);
        assert!(a.to_str().unwrap().starts_with('"'));
        assert_eq!(a, tag_of(b"{\"mean\":0.5}"));
        assert_ne!(a, tag_of(b"{\"mean\":0.51}"));
        let parsed: headers::ETag = a.to_str().unwrap().parse().unwrap();
        assert!(!parsed.is_weak());
    }
}
