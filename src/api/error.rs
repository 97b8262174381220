//! Every failure as RFC 9457 `application/problem+json` with a stable `code`.
//!
//! Handlers return `Result<_, ApiError>` and use `?`: core errors convert with
//! `From`, each to its status and code. Building an error logs nothing: the
//! HTTP layer logs each failed request once, with its code, inside the
//! request's span ([`ApiError::log`]); an internal error's cause goes to that
//! log line only, and the answer says "internal error". The members are RFC 9457's:
//! `type` (`https://twinpath.dev/problems/{code}`, an identifier), `title`
//! (the code's own, from [`Code::title`]), `status`, `detail`, `instance`
//! (the request's path, added by the middleware that sees the request:
//! [`ApiError::respond`]), and the extensions `code` and `pointer` (an RFC
//! 6901 JSON pointer into the request body).

use axum::http::{HeaderValue, StatusCode, header};

pub use super::code::Code;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::formats::ImportError;
use crate::formats::nav2::MapError;
use crate::formats::nav2::bundle::BundleError;
use crate::formats::nav2::image::ImageError;
use crate::planner::PlanError;
use crate::pointer::JsonPointer;
use crate::render::ImageTooLarge;
use crate::sensor::SensorError;
use crate::site::SiteError;
use crate::store::{
    PersistError, SessionError, SessionLimit, SettingError, StoreError, WriteError,
};

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An error answer: status, stable code and a human explanation.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// HTTP status: the code's own, unless a layer answered another.
    pub status: StatusCode,
    /// Stable machine code.
    pub code: Code,
    /// What went wrong, for a person.
    pub detail: String,
    /// Where in the request body the fault is, when known.
    pub pointer: Option<JsonPointer>,
    /// Seconds after which a retry may succeed, sent as `Retry-After`.
    pub retry_after: Option<u32>,
    /// The raw text of a model's answer that could not be read (truncated).
    pub answer: Option<Box<str>>,
    /// Extension members of the problem (RFC 9457 §3.2): the reasons of a
    /// refused plan (`blocked_by`, `risk`, `obstacles`, ...).
    pub extensions: serde_json::Map<String, serde_json::Value>,
    /// What the log says beyond the answer (an internal error's cause, the
    /// storage fault behind a 503); never sent to the client.
    pub cause: Option<Box<str>>,
}

/// `Retry-After` of 429 `session_limit`: idle sessions are swept at least
/// this often, so a retry after it may find room.
pub const SESSION_RETRY_SECS: u64 = 60;

/// The namespace of problem types: `type` is this followed by the code.
pub const PROBLEM_TYPES: &str = "https://twinpath.dev/problems/";

#[derive(Serialize)]
struct Problem<'a> {
    #[serde(rename = "type")]
    kind: String,
    title: &'a str,
    status: u16,
    detail: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    instance: Option<&'a str>,
    code: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pointer: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    answer: Option<&'a str>,
    #[serde(flatten)]
    extensions: &'a serde_json::Map<String, serde_json::Value>,
}

impl ApiError {
    /// An error with this code, at its status, and this detail.
    pub fn new(code: Code, detail: impl Into<String>) -> Self {
        ApiError::with_status(code.status(), code, detail)
    }

    /// An error with this code answered at another status (a 4xx a layer
    /// chose for `bad_request`, say).
    pub fn with_status(status: StatusCode, code: Code, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            code,
            detail: detail.into(),
            pointer: None,
            retry_after: None,
            answer: None,
            extensions: serde_json::Map::new(),
            cause: None,
        }
    }

    /// The same error with `cause` for the log line ([`ApiError::cause`]).
    pub fn caused_by(self, cause: impl std::fmt::Display) -> Self {
        ApiError {
            cause: Some(cause.to_string().into()),
            ..self
        }
    }

    /// Logs this error once, as the HTTP layer answers it: server faults
    /// (500) at `error`, other 5xx (overload, storage, timeouts) at `warn`,
    /// client errors at `info`. The span around it names the request.
    pub fn log(&self) {
        let (status, code, detail) = (self.status.as_u16(), self.code.as_str(), &self.detail);
        let (cause, answer) = (self.cause.as_deref(), self.answer.as_deref());
        if self.status == StatusCode::INTERNAL_SERVER_ERROR {
            tracing::error!(status, code, detail, cause, answer, "request failed");
        } else if self.status.is_server_error() {
            tracing::warn!(status, code, detail, cause, answer, "request failed");
        } else {
            tracing::info!(status, code, detail, answer, "request refused");
        }
    }

    /// The same error with the extension member `name` (which must not be
    /// one of the problem's own members).
    pub fn with(mut self, name: &str, value: serde_json::Value) -> Self {
        self.extensions.insert(name.to_string(), value);
        self
    }

    /// The same error, telling the client to retry after `secs` seconds.
    pub fn retry_after(self, secs: u64) -> Self {
        ApiError {
            retry_after: Some(u32::try_from(secs).unwrap_or(u32::MAX)),
            ..self
        }
    }

    /// 400 `malformed_json`: the body is not the JSON this endpoint takes.
    pub fn malformed(at: JsonPointer, message: String) -> Self {
        ApiError::new(Code::MalformedJson, message).at(at)
    }

    /// The same error at `pointer` in the body (none for the whole body).
    pub fn at(self, pointer: JsonPointer) -> Self {
        let pointer = (!pointer.is_root()).then_some(pointer);
        ApiError { pointer, ..self }
    }

    /// The same error for a body nested under member `field` of the request.
    pub fn under(self, field: &str) -> Self {
        if self.pointer.is_none() && self.code != Code::MalformedJson {
            return self;
        }
        let inner = self.pointer.clone().unwrap_or_default();
        ApiError {
            pointer: Some(inner.under(field)),
            ..self
        }
    }

    /// 422 `invalid_value`: well-formed, out of range.
    pub fn invalid(detail: impl Into<String>) -> Self {
        ApiError::new(Code::InvalidValue, detail)
    }

    /// 404 `unknown_session`.
    pub fn unknown_session(id: &str) -> Self {
        ApiError::new(Code::UnknownSession, format!("no session has id `{id}`"))
    }

    /// 500 `internal`: its cause is logged, never shown.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        ApiError::new(Code::Internal, "internal error").caused_by(cause)
    }

    /// The body for a bare status from a middleware layer (timeout, panic).
    pub fn for_status(status: StatusCode) -> Self {
        let (code, detail) = match status {
            StatusCode::PAYLOAD_TOO_LARGE => (
                Code::PayloadTooLarge,
                "the request body is larger than the server accepts",
            ),
            StatusCode::SERVICE_UNAVAILABLE | StatusCode::REQUEST_TIMEOUT => (
                Code::Timeout,
                "the request took longer than the server allows",
            ),
            StatusCode::NOT_FOUND => (Code::NotFound, "no such route"),
            StatusCode::METHOD_NOT_ALLOWED => (
                Code::MethodNotAllowed,
                "this route does not take that method",
            ),
            StatusCode::UNSUPPORTED_MEDIA_TYPE => {
                (Code::UnsupportedMediaType, "unsupported content type")
            }
            s if s.is_client_error() => (Code::BadRequest, "the request was not understood"),
            _ => (Code::Internal, "internal error"),
        };
        ApiError::with_status(status, code, detail)
    }
}

impl IntoResponse for ApiError {
    /// The problem without `instance`; the error rides along in the
    /// response's extensions so the middleware that sees the request can
    /// answer it again with one ([`ApiError::respond`]).
    fn into_response(self) -> Response {
        let mut response = self.respond(None);
        response.extensions_mut().insert(self);
        response
    }
}

impl ApiError {
    /// The problem+json answer, with `instance` when the request's path is
    /// known.
    pub fn respond(&self, instance: Option<&str>) -> Response {
        let title = self.code.title();
        let detail = match &self.pointer {
            Some(p) => format!("at `{p}`: {}", self.detail),
            None => self.detail.clone(),
        };
        let body = Problem {
            kind: format!("{PROBLEM_TYPES}{}", self.code),
            title,
            status: self.status.as_u16(),
            detail: &detail,
            instance,
            code: self.code.as_str(),
            pointer: self.pointer.as_ref().map(JsonPointer::as_str),
            answer: self.answer.as_deref(),
            extensions: &self.extensions,
        };
        let json = serde_json::to_vec(&body).unwrap_or_else(|_| b"{}".to_vec());
        let mut response = (self.status, json).into_response();
        response
            .headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(secs) = self.retry_after {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        if self.status == StatusCode::UNAUTHORIZED {
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

/// The code a domain error names; every such name is registered (a test
/// checks), so the fallback is for a name added without its registration.
fn domain(name: &str) -> Code {
    Code::named(name).unwrap_or(Code::Internal)
}

impl From<SiteError> for ApiError {
    fn from(e: SiteError) -> Self {
        match &e {
            SiteError::Malformed { path, message } => {
                ApiError::malformed(path.clone(), message.clone())
            }
            _ => ApiError::new(domain(e.code()), e.to_string()),
        }
    }
}

impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        ApiError::new(domain(e.code()), e.to_string())
    }
}

impl From<SessionError> for ApiError {
    fn from(e: SessionError) -> Self {
        let code = match e {
            SessionError::NoSite => Code::NoSite,
            SessionError::UnknownObstacle(_) => Code::UnknownObstacle,
            SessionError::UnknownObservation(_) => Code::UnknownObservation,
            SessionError::HistoryFull(_) | SessionError::HistoryBytes { .. } => Code::HistoryFull,
        };
        ApiError::new(code, e.to_string())
    }
}

impl From<SessionLimit> for ApiError {
    fn from(e: SessionLimit) -> Self {
        ApiError::new(Code::SessionLimit, e.to_string()).retry_after(SESSION_RETRY_SECS)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Full(limit) => limit.into(),
            StoreError::Disk(e) => e.into(),
            StoreError::Log(e) => log_unavailable(&e),
            StoreError::Answered(_) => {
                ApiError::internal("a replayed creation reached the error path")
            }
        }
    }
}

impl From<PersistError> for ApiError {
    fn from(e: PersistError) -> Self {
        match e {
            PersistError::Removed(id) => ApiError::unknown_session(&id),
            PersistError::Disk(e) => e.into(),
            PersistError::Log(e) => log_unavailable(&e),
        }
    }
}

impl From<WriteError> for ApiError {
    fn from(e: WriteError) -> Self {
        match e {
            WriteError::Refused(e) => e.into(),
            WriteError::Persist(e) => e.into(),
            WriteError::Answer(e) => ApiError::internal(e),
            WriteError::Answered(_) => {
                ApiError::internal("a replayed answer reached the error path")
            }
        }
    }
}

/// 503 `storage_unavailable` for a change the replicated log did not store:
/// nothing was applied, and a retry (with its `Idempotency-Key`, in case the
/// log stored it after all) may succeed once NATS is back.
fn log_unavailable(e: &str) -> ApiError {
    ApiError::new(
        Code::StorageUnavailable,
        format!(
            "the change was not stored in the replicated log and was not made here: {e}; \
             retry with the same Idempotency-Key"
        ),
    )
    .retry_after(1)
    .caused_by("the replicated log did not store a change; it was not made")
}

impl From<std::io::Error> for ApiError {
    /// A journal write that failed: nothing was changed, and the client may
    /// retry once the disk is back.
    fn from(e: std::io::Error) -> Self {
        ApiError::new(
            Code::StorageUnavailable,
            format!("the change could not be written to disk and was not made: {e}"),
        )
        .caused_by("journal write failed")
    }
}

impl From<SettingError> for ApiError {
    fn from(e: SettingError) -> Self {
        ApiError::invalid(e.to_string())
    }
}

impl From<SensorError> for ApiError {
    fn from(e: SensorError) -> Self {
        match e {
            SensorError::NotConfigured { .. } => {
                ApiError::new(Code::SensorNotConfigured, e.to_string())
            }
            SensorError::Unavailable { .. } => {
                ApiError::new(Code::SensorUnavailable, e.to_string())
            }
            SensorError::Timeout { .. } => ApiError::new(Code::SensorTimeout, e.to_string()),
            SensorError::BadAnswer { .. } => ApiError {
                answer: e.answer().map(Box::from),
                ..ApiError::new(Code::SensorBadAnswer, e.to_string())
            },
        }
    }
}

impl From<ImportError> for ApiError {
    /// A site file that could not be imported: a bad band is a value out of
    /// range, a bad IFC file `invalid_ifc`, a bad Nav2 map or bundle
    /// `invalid_map` (but a map image over the site's cells `grid_too_large`,
    /// a zip inflating past its cap `payload_too_large`), and a bad site what
    /// [`SiteError`] says.
    fn from(e: ImportError) -> Self {
        let unprocessable = |code| ApiError::new(code, e.to_string());
        match &e {
            ImportError::UnsupportedMediaType(media) => ApiError::new(
                Code::UnsupportedMediaType,
                format!(
                    "`{media}` is not a site format: send application/json (native site JSON), \
                     application/geo+json, model/ifc, or a Nav2 map as application/zip \
                     or multipart/form-data, or name one with `?format=`"
                ),
            ),
            ImportError::Site(site) => site.clone().into(),
            ImportError::Band(_) => ApiError::invalid(e.to_string()),
            ImportError::Ifc(_) => unprocessable(Code::InvalidIfc),
            // Refused before the work, from a header or a declared size.
            ImportError::Map(MapError::Image(ImageError::Size { .. })) => {
                unprocessable(Code::GridTooLarge)
            }
            ImportError::Bundle(BundleError::InflatesTooLarge { .. }) => {
                unprocessable(Code::PayloadTooLarge)
            }
            ImportError::Map(_) | ImportError::Bundle(_) => unprocessable(Code::InvalidMap),
            ImportError::Stopped(stopped) => (*stopped).into(),
            &ImportError::Busy { bytes } => crate::work::Overloaded::Memory { bytes }.into(),
        }
    }
}

impl From<crate::stop::Stopped> for ApiError {
    /// Work given up because nobody waits for it: what its request was
    /// answered already (503 `timeout`), and counted.
    fn from(_: crate::stop::Stopped) -> Self {
        crate::metric::WORK_STOPPED.get().increment(1);
        ApiError::for_status(StatusCode::SERVICE_UNAVAILABLE)
    }
}

impl From<crate::work::Overloaded> for ApiError {
    /// Nothing was done; the answer carries `Retry-After`.
    fn from(e: crate::work::Overloaded) -> Self {
        crate::metric::OVERLOADED.get().increment(1);
        ApiError::new(
            Code::Overloaded,
            format!(
                "{e}; nothing was done: retry after {} s",
                crate::work::RETRY_AFTER_SECS
            ),
        )
        .retry_after(crate::work::RETRY_AFTER_SECS)
    }
}

impl From<crate::render::RenderError> for ApiError {
    fn from(e: crate::render::RenderError) -> Self {
        match e {
            crate::render::RenderError::TooLarge(e) => e.into(),
            crate::render::RenderError::Stopped(e) => e.into(),
        }
    }
}

impl From<ImageTooLarge> for ApiError {
    fn from(e: ImageTooLarge) -> Self {
        ApiError::new(Code::ImageTooLarge, e.to_string())
    }
}

impl From<tokio::task::JoinError> for ApiError {
    fn from(e: tokio::task::JoinError) -> Self {
        ApiError::internal(format!("blocking task failed: {e}"))
    }
}
