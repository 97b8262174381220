//! Request extractors whose failures are problem+json like every other error.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, FromRequestParts, RawPathParams, Request};
use axum::http::StatusCode;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

use super::AppState;
use super::error::{ApiError, Code};
use crate::param;
use crate::pointer::JsonPointer;
use crate::store::{SessionEntry, Settings, TwinNow};
use crate::twin::Twin;

/// A JSON body parsed into `T`; a type or syntax fault is a 400 naming the JSON
/// path, a body over the limit a 413, one without a JSON media type a 415
/// ([`json_bytes`]).
#[derive(Debug)]
pub struct JsonBody<T>(pub T);

/// Parses `bytes` as `T`, pointing at a fault: 400 `malformed_json` for the
/// wrong shape, 422 `invalid_value` for a value out of range.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let (parsed, out_of_range) = param::capture(|| serde_path_to_error::deserialize(de));
    parsed.map_err(|e| {
        let at = JsonPointer::at(e.path());
        match out_of_range {
            Some(range) => ApiError::invalid(range.0).at(at),
            None => ApiError::malformed(at, e.into_inner().to_string()),
        }
    })
}

/// The body's bytes, or the problem for a body over the limit.
pub async fn body_bytes<S: Send + Sync>(req: Request, state: &S) -> Result<Bytes, ApiError> {
    Bytes::from_request(req, state)
        .await
        .map_err(|e: BytesRejection| {
            if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::for_status(StatusCode::PAYLOAD_TOO_LARGE)
            } else {
                ApiError::with_status(e.status(), Code::BadRequest, e.body_text())
            }
        })
}

/// Whether `media` (a `Content-Type`) is JSON: `application/json` or a
/// structured type `application/*+json` (RFC 6839), parameters aside.
fn is_json(media: &str) -> bool {
    let essence = media
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || essence
            .strip_prefix("application/")
            .is_some_and(|sub| sub.ends_with("+json"))
}

/// The bytes of a JSON body: 415 `unsupported_media_type` when a body
/// comes without a JSON media type, refused before it is read when the type
/// names another. A browser sends a cross-site request without asking first
/// only as `text/plain`, a form or no type at all, so none of those reads
/// as JSON. An empty body needs no type.
pub async fn json_bytes<S: Send + Sync>(req: Request, state: &S) -> Result<Bytes, ApiError> {
    let media = req
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .map(|v| v.to_str().unwrap_or("?").to_string());
    let not_json = |sent: &str| {
        ApiError::new(
            Code::UnsupportedMediaType,
            format!(
                "the body is sent as {sent}; this endpoint reads JSON: send \
                 `Content-Type: application/json` (`curl --json`)"
            ),
        )
    };
    if let Some(m) = media.as_deref().filter(|m| !is_json(m)) {
        return Err(not_json(&format!("`{m}`")));
    }
    let bytes = body_bytes(req, state).await?;
    if media.is_none() && !bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(not_json("no `Content-Type`"));
    }
    Ok(bytes)
}

/// Parses a request body as `T`; an empty body means "all defaults" where
/// every field is optional.
pub fn parse_body<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        parse_json(b"{}")
    } else {
        parse_json(bytes)
    }
}

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let bytes = json_bytes(req, state).await?;
        parse_body(&bytes).map(JsonBody)
    }
}

/// A query string parsed into `T`; a fault is a 400 `malformed_query`, a
/// range-checked value out of range 422 `invalid_value`.
#[derive(Debug)]
pub struct QueryParams<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequestParts<S> for QueryParams<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        let query = parts.uri.query().unwrap_or("");
        let (parsed, out_of_range) = param::capture(|| serde_urlencoded::from_str(query));
        parsed.map(QueryParams).map_err(|e| match out_of_range {
            Some(range) => ApiError::invalid(range.0),
            None => ApiError::new(Code::MalformedQuery, e.to_string()),
        })
    }
}

/// The session a `/v1/sessions/{id}/…` path names, resolved: a handler that
/// takes it receives a session that exists (and is marked as used), or the
/// request is answered 404 `unknown_session` before its body is read. On
/// the replicated log a session this replica has not met yet is looked up
/// in the log first ([`crate::store::Store::find`]): a miss is checked
/// before it is told.
#[derive(Debug, Clone)]
pub struct SessionPath(pub Arc<SessionEntry>);

impl FromRequestParts<Arc<AppState>> for SessionPath {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, ApiError> {
        let params = RawPathParams::from_request_parts(parts, state)
            .await
            .map_err(|e| ApiError::for_status(e.status()))?;
        let id = params
            .iter()
            .find_map(|(name, value)| (name == "id").then_some(value))
            .ok_or_else(|| ApiError::internal("a session route without `{id}`"))?;
        state
            .store
            .find(id)
            .await
            .map(SessionPath)
            .ok_or_else(|| ApiError::unknown_session(id))
    }
}

/// The twin of the session a path names, as of now (evidence aged to this
/// moment), with the session's settings; 404 `unknown_session`, 409
/// `no_site` when it has no site yet.
#[derive(Debug, Clone)]
pub struct SessionTwin(pub Arc<Twin>, pub Settings);

impl FromRequestParts<Arc<AppState>> for SessionTwin {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, ApiError> {
        let SessionNow(now) = SessionNow::from_request_parts(parts, state).await?;
        Ok(SessionTwin(now.twin, now.settings))
    }
}

/// The twin of the session a path names as of now, with its settings, the
/// moment and the sums of its ageing readings ([`crate::store::Store::twin_now`]);
/// fails as [`SessionTwin`] does.
#[derive(Debug, Clone)]
pub struct SessionNow(pub TwinNow);

impl FromRequestParts<Arc<AppState>> for SessionNow {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, ApiError> {
        let SessionPath(slot) = SessionPath::from_request_parts(parts, state).await?;
        Ok(SessionNow(state.store.twin_now(&slot).await?))
    }
}

#[cfg(test)]
mod tests {
    use super::is_json;

    #[test]
    fn json_media_types_are_json_and_what_browsers_send_unasked_is_not() {
        for json in [
            "application/json",
            "Application/JSON; charset=utf-8",
            "application/merge-patch+json",
        ] {
            assert!(is_json(json), "{json}");
        }
        for other in [
            "text/plain",
            "text/plain;charset=UTF-8",
            "application/x-www-form-urlencoded",
            "multipart/form-data; boundary=x",
            "application/jsonx",
            "",
        ] {
            assert!(!is_json(other), "{other}");
        }
    }
}
