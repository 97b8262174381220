//! Paginated lists: the page size a request may ask for, and the `next`
//! link of a page, in its body and as an RFC 8288 `Link` header.

use axum::Json;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::error::ApiError;

/// Items a page holds when the request names no `limit`.
pub const DEFAULT_PAGE_SIZE: usize = 100;

/// A page size: a whole number from 1 (the upper bound is the server's
/// `--max-page-size`, checked by [`PageLimit::within`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PageLimit(usize);

impl PageLimit {
    /// Parses a page size.
    pub fn new(value: f64) -> Result<PageLimit, String> {
        if value.fract() == 0.0 && (1.0..=u32::MAX as f64).contains(&value) {
            Ok(PageLimit(value as usize))
        } else {
            Err(format!(
                "`limit` must be a whole number from 1, got {value}"
            ))
        }
    }

    /// The page size `limit` asks for, [`DEFAULT_PAGE_SIZE`] (at most `max`)
    /// when none; 422 `invalid_value` past `max`.
    pub fn within(limit: Option<PageLimit>, max: usize) -> Result<usize, ApiError> {
        let max = max.max(1);
        let limit = limit.map_or(DEFAULT_PAGE_SIZE.min(max), |l| l.0);
        if limit > max {
            return Err(ApiError::invalid(format!(
                "`limit` must be 1 to {max}, got {limit}"
            )));
        }
        Ok(limit)
    }
}

crate::param::range_checked!(PageLimit, PageLimit::new);

/// `page` as JSON; when it has a `next` page, the same path in a `Link`
/// header with `rel="next"`.
pub fn answer<T: Serialize>(page: T, next: Option<&str>) -> Response {
    let link = next.and_then(|n| HeaderValue::from_str(&format!("<{n}>; rel=\"next\"")).ok());
    let mut response = Json(page).into_response();
    if let Some(link) = link {
        response.headers_mut().insert(header::LINK, link);
    }
    response
}
