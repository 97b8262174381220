//! The `Idempotency-Key` header on the POSTs that change state: the request
//! is fingerprinted (method, path, body), claimed in its table
//! ([`crate::store::idempotency`]) and run once; repeats answer the first
//! answer again, byte for byte (rebuilt from what the store remembers),
//! with `Idempotent-Replayed: true`.

use std::future::Future;

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;
use sha2::{Digest, Sha256};

use super::error::{ApiError, Code};
use super::extract::{json_bytes, parse_body};
use crate::store::{Begin, Claim, Remembered, StoreError, WriteError};

/// The request header.
pub const IDEMPOTENCY_KEY: HeaderName = HeaderName::from_static("idempotency-key");
/// Set on an answer that repeats a remembered one.
pub const REPLAYED: HeaderName = HeaderName::from_static("idempotent-replayed");
/// Longest key accepted.
pub const MAX_KEY_LEN: usize = 255;

/// A key and the fingerprint of the request that carried it.
#[derive(Debug, Clone)]
pub struct KeyedRequest {
    /// The key.
    pub key: String,
    /// SHA-256 of method, path and query, and body, hex.
    pub fingerprint: String,
}

/// A JSON body parsed into `T` (as [`super::extract::JsonBody`]), with the
/// request's idempotency key if it sent one.
#[derive(Debug)]
pub struct Keyed<T> {
    /// The body.
    pub body: T,
    /// The key, if any.
    pub key: Option<KeyedRequest>,
}

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for Keyed<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let key = req
            .headers()
            .get(IDEMPOTENCY_KEY)
            .map(parse_key)
            .transpose()?;
        let head = key
            .is_some()
            .then(|| format!("{} {}\n", req.method(), req.uri()));
        let bytes: Bytes = json_bytes(req, state).await?;
        let key = key.zip(head).map(|(key, head)| KeyedRequest {
            key,
            fingerprint: hex(&Sha256::new()
                .chain_update(head.as_bytes())
                .chain_update(&bytes)
                .finalize()),
        });
        Ok(Keyed {
            body: parse_body(&bytes)?,
            key,
        })
    }
}

/// A key: 1 to [`MAX_KEY_LEN`] visible ASCII characters, bare or as a
/// structured-field string in double quotes (as the IETF draft writes it).
fn parse_key(v: &HeaderValue) -> Result<String, ApiError> {
    let bad = || {
        ApiError::new(
            Code::InvalidIdempotencyKey,
            format!("`Idempotency-Key` must be 1 to {MAX_KEY_LEN} visible ASCII characters"),
        )
    };
    let raw = v.to_str().map_err(|_| bad())?.trim();
    let key = raw
        .strip_prefix('"')
        .and_then(|r| r.strip_suffix('"'))
        .unwrap_or(raw);
    let visible = key.bytes().all(|b| b.is_ascii_graphic());
    if key.is_empty() || key.len() > MAX_KEY_LEN || !visible {
        return Err(bad());
    }
    Ok(key.to_string())
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes
        .iter()
        .fold(String::with_capacity(2 * bytes.len()), |mut out, b| {
            let _ = write!(out, "{b:02x}");
            out
        })
}

/// Runs `run` once per key: with no key it just runs; a new key runs holding
/// its claim (which the store completes when it commits); a key already
/// answered replays; a key running waits for it; a key used for another
/// request is a 422 `idempotency_key_reused`. `begin` looks a key and
/// fingerprint up in the table that holds them ([`crate::store::SessionEntry::begin`],
/// [`crate::store::Store::begin_create`]).
pub async fn once<F, Fut>(
    begin: impl Fn(&str, &str) -> Begin,
    key: Option<KeyedRequest>,
    run: F,
) -> Result<Response, ApiError>
where
    F: FnOnce(Option<Claim>) -> Fut,
    Fut: Future<Output = Result<Response, ApiError>>,
{
    let Some(k) = key else {
        return run(None).await;
    };
    loop {
        match begin(&k.key, &k.fingerprint) {
            Begin::Run(claim) => return run(Some(claim)).await,
            Begin::Replay(r) => return Ok(answer(&r, true)),
            // Woken when it completes, or when it fails and lets the key go:
            // either way, look again.
            Begin::Wait(mut done) => {
                let _ = done.wait_for(|d| *d).await;
            }
            Begin::Reused => {
                return Err(ApiError::new(
                    Code::IdempotencyKeyReused,
                    format!(
                        "the Idempotency-Key `{}` was used for a different request: \
                         a key names one request (method, path and body)",
                        k.key
                    ),
                ));
            }
        }
    }
}

/// A committed answer, as first sent or replayed.
pub fn answer(r: &Remembered, replayed: bool) -> Response {
    let status = StatusCode::from_u16(r.status).unwrap_or(StatusCode::OK);
    let mut response = (status, r.body()).into_response();
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    if let Some(location) = r
        .location
        .as_deref()
        .and_then(|l| HeaderValue::from_str(l).ok())
    {
        headers.insert(header::LOCATION, location);
    }
    if replayed {
        headers.insert(REPLAYED, HeaderValue::from_static("true"));
    }
    response
}

/// The answer of a keyed write as the store returned it: sent as first
/// answered, or replayed when another replica answered the same request
/// first (the replicated log brought its answer here while this one ran).
pub fn committed(result: Result<Remembered, WriteError>) -> Result<Response, ApiError> {
    match result {
        Ok(r) => Ok(answer(&r, false)),
        Err(WriteError::Answered(r)) => Ok(answer(&r, true)),
        Err(e) => Err(e.into()),
    }
}

/// [`committed`] for a session's creation.
pub fn created(result: Result<Remembered, StoreError>) -> Result<Response, ApiError> {
    match result {
        Ok(r) => Ok(answer(&r, false)),
        Err(StoreError::Answered(r)) => Ok(answer(&r, true)),
        Err(e) => Err(e.into()),
    }
}
