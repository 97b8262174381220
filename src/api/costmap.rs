//! `GET /v1/sessions/{id}/costmap.png`: a layer of the cost map as PNG, with the
//! planned path (blue), the A* baseline (black) and the start and goal marks
//! drawn when `start` and `goal` are given, and a legend on `legend=true`.
//! The image carries an entity tag ([`super::etag`]).

use std::sync::Arc;

use axum::extract::{Path, State};
use axum::http::HeaderValue;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use super::AppState;
use super::error::ApiError;
use super::etag::Tagged;
use super::extract::{QueryParams, SessionTwin};
use super::plans::plan_on;
use crate::render::{self, Annotations, Layer, Marker, Overlay};
use crate::safety::Zones;
use crate::site::Point;
use crate::work::Work;

/// Query of the cost map.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostmapQuery {
    #[serde(default)]
    layer: Layer,
    scale: Option<u32>,
    start: Option<String>,
    goal: Option<String>,
    #[serde(default)]
    legend: bool,
}

fn point(name: &str, text: &str) -> Result<Point, ApiError> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| ApiError::invalid(format!("`{name}` must be X,Y in metres, got `{text}`")))?;
    match parts.as_slice() {
        [x, y] if x.is_finite() && y.is_finite() => Ok(Point::new(*x, *y)),
        _ => Err(ApiError::invalid(format!(
            "`{name}` must be X,Y in metres, got `{text}`"
        ))),
    }
}

/// Colour of the planned path.
pub const PLANNED: [u8; 3] = [20, 80, 255];
/// Colour of the A* baseline.
pub const BASELINE: [u8; 3] = [0, 0, 0];

/// Largest `scale`.
pub const MAX_SCALE: u32 = 32;

/// `GET .../costmap.png?layer=combined&scale=1&start=x,y&goal=x,y`.
/// Runs on the work pool within the session's share, once the memory
/// budget holds the image's estimate ([`crate::work::budget::COSTMAP_PIXEL_BYTES`] a pixel).
pub async fn render(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, settings): SessionTwin,
    QueryParams(q): QueryParams<CostmapQuery>,
) -> Result<Response, ApiError> {
    let scale = q.scale.unwrap_or(1);
    if !(1..=MAX_SCALE).contains(&scale) {
        return Err(ApiError::invalid(format!(
            "`scale` must be 1 to {MAX_SCALE}, got {scale}"
        )));
    }
    let endpoints = match (&q.start, &q.goal) {
        (Some(s), Some(g)) => Some((point("start", s)?, point("goal", g)?)),
        (None, None) => None,
        _ => {
            return Err(ApiError::invalid(
                "give both `start` and `goal` to draw a path, or neither",
            ));
        }
    };
    let params = settings.search;
    // An image too large is refused before any path is planned for it.
    let (w, h) = render::check_size(twin.grid(), scale, q.legend)?;
    let bytes = w * h * crate::work::budget::COSTMAP_PIXEL_BYTES;
    let keepout = settings.safety.keepout;
    let job = move |work: &mut Work<'_>| -> Result<(Tagged, render::Image), ApiError> {
        let zones = Zones::of(&twin, keepout);
        let paths = match endpoints {
            Some(ends) => Some((
                plan_on(&twin, &zones, ends, &params, work)?,
                plan_on(&twin, &zones, ends, &params.baseline(), work)?,
            )),
            None => None,
        };
        let kept_out = zones.cells(&twin);
        let overlays: Vec<Overlay<'_>> = paths
            .iter()
            .flat_map(|(planned, baseline)| {
                [
                    Overlay {
                        cells: &baseline.cells,
                        colour: BASELINE,
                        label: "A* baseline",
                    },
                    Overlay {
                        cells: &planned.cells,
                        colour: PLANNED,
                        label: "planned",
                    },
                ]
            })
            .collect();
        let markers: Vec<Marker> = endpoints
            .iter()
            .flat_map(|&(s, g)| Marker::ends(s, g))
            .collect();
        let notes = Annotations {
            paths: &overlays,
            markers: &markers,
            legend: q.legend,
            keepout: &kept_out,
        };
        let stop = work.stop.clone();
        let mut image =
            render::render_until(&twin, q.layer, params.gamma.get(), scale, &notes, &stop)?;
        let png = std::mem::take(&mut image.png);
        Ok((Tagged::new("image/png", png), image))
    };
    let (png, image) = state.render(&id, bytes, job).await??;
    let mut response = png.into_response();
    let headers = response.headers_mut();
    for (name, value) in [
        ("x-twinpath-scale-min", image.scale_min),
        ("x-twinpath-scale-max", image.scale_max),
    ] {
        headers.insert(
            name,
            HeaderValue::from_str(&value.to_string()).map_err(ApiError::internal)?,
        );
    }
    Ok(response)
}
