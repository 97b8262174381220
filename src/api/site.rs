//! `PUT` and `GET /v1/sessions/{id}/site` (native JSON), `GET .../obstacles`
//! and `GET .../site.geojson`. The reads carry an entity tag ([`super::etag`]).

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, Request, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};

use super::AppState;
use super::code::Code;
use super::error::ApiError;
use super::etag::Tagged;
use super::extract::{QueryParams, SessionPath, SessionTwin, body_bytes};
use crate::formats::ifc::{Band, IfcOptions, IfcReport};
use crate::formats::nav2::bundle::Parts;
use crate::formats::{self, Format, ImportError, ImportOptions, Overrides, geojson, native};
use crate::site::{GainRule, ObstacleKind, Prior, SiteLimits};
use crate::store::SiteSummary;
use crate::twin::Twin;

/// Answer of a site upload.
#[derive(Debug, Serialize)]
pub struct Uploaded {
    #[serde(flatten)]
    site: SiteSummary,
    /// What an IFC file gave beside its obstacles.
    #[serde(skip_serializing_if = "Option::is_none")]
    ifc: Option<IfcReport>,
    /// Observations replayed onto the new site (those naming ids it still has).
    replayed: usize,
    /// Ids of the previous site's obstacles the new one lacks: gone, with
    /// their beliefs (a Nav2 map alone over a site of obstacles drops them all).
    dropped: Vec<String>,
    /// What a person should know about the upload, in words.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<String>,
}

/// Query of a site upload.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteQuery {
    /// The format, for clients that cannot set `Content-Type`; wins over it.
    format: Option<Format>,
    /// Cell size, metres; wins over the document's.
    resolution: Option<f64>,
    /// Robot radius, metres; wins over the document's.
    robot_radius: Option<f64>,
    /// IFC: the storey to cut, by name or elevation (metres).
    storey: Option<String>,
    /// IFC: bottom of the robot's height band above the storey, metres.
    band_low: Option<f64>,
    /// IFC: top of the band, metres.
    band_high: Option<f64>,
    /// IFC: whether the storey's spaces become zones (default true).
    spaces: Option<bool>,
}

/// The request's media type, lower case, without parameters; none without
/// a `Content-Type`.
fn media_type(req: &Request) -> Option<String> {
    req.headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
}

/// The import options the query gives; the band is checked only for IFC,
/// the one format that reads it.
fn options_of(
    q: &SiteQuery,
    format: Format,
    limits: SiteLimits,
) -> Result<ImportOptions, ImportError> {
    let ifc = if format == Format::Ifc {
        let default = Band::default();
        IfcOptions {
            band: Band::new(
                q.band_low.unwrap_or(default.low()),
                q.band_high.unwrap_or(default.high()),
            )?,
            storey: q.storey.clone(),
            spaces: q.spaces.unwrap_or(IfcOptions::default().spaces),
        }
    } else {
        IfcOptions::default()
    };
    Ok(ImportOptions {
        overrides: Overrides {
            resolution: q.resolution,
            robot_radius: q.robot_radius,
        },
        ifc,
        limits,
        ..ImportOptions::default()
    })
}

/// An upload's body: one file, or the parts of a multipart Nav2 bundle.
enum Body {
    File(axum::body::Bytes),
    Parts(Parts),
}

impl Body {
    /// Reads the body: as multipart parts when `media` says so.
    async fn read(req: Request, media: Option<&str>) -> Result<Body, ApiError> {
        if media == Some("multipart/form-data") {
            Ok(Body::Parts(super::bundle::parts(req).await?))
        } else {
            Ok(Body::File(body_bytes(req, &()).await?))
        }
    }

    /// The body's format: the query's, else what the media type names, else
    /// (no type, or a generic one) what its content looks like.
    fn format(&self, query: Option<Format>, media: Option<&str>) -> Result<Format, ImportError> {
        match (query, self) {
            (Some(f), _) => Ok(f),
            (None, Body::Parts(_)) => Ok(Format::Nav2),
            (None, Body::File(bytes)) => formats::detect(media, None, bytes),
        }
    }

    /// The body imported as `format`.
    fn import(
        self,
        format: Format,
        options: &ImportOptions,
    ) -> Result<formats::Import, ImportError> {
        match self {
            Body::File(bytes) => formats::import(format, &bytes, options),
            Body::Parts(parts) => formats::import_bundle(parts.finish()?, options),
        }
    }
}

/// `PUT /v1/sessions/{id}/site`: a site in any format, by `format` or
/// `Content-Type`. The history is kept and replayed onto the new site by
/// obstacle id.
pub async fn upload(
    State(state): State<Arc<AppState>>,
    SessionPath(slot): SessionPath,
    QueryParams(q): QueryParams<SiteQuery>,
    req: Request,
) -> Result<Json<Uploaded>, ApiError> {
    let media = media_type(&req);
    if let (None, Some(m)) = (q.format, &media) {
        // A type that names no format is refused before its body is read.
        formats::detect(Some(m), None, &[])?;
    }
    let body = Body::read(req, media.as_deref()).await?;
    // Built with no lock held and bounded in time: nothing is committed yet.
    let settings = slot.settings().await;
    let (limits, max_inflated_bytes) =
        (state.config.site_limits(), state.config.max_inflated_bytes);
    let memory = state.budget.gate();
    let (twin, ifc) = state
        .bounded(Some(slot.id()), move |work| {
            let format = body.format(q.format, media.as_deref())?;
            let options = ImportOptions {
                max_inflated_bytes,
                stop: work.stop.clone(),
                memory,
                ..options_of(&q, format, limits)?
            };
            let (site, report) = body.import(format, &options)?.build()?;
            let twin = settings.twin_until(site, &options.stop)?;
            Ok::<_, ApiError>((twin, report.ifc))
        })
        .await??;
    let replaced = state.store.set_site(&slot, twin).await?;
    let warnings = dropped_warning(&replaced.dropped, replaced.twin.site().obstacles().len())
        .into_iter()
        .collect();
    Ok(Json(Uploaded {
        site: SiteSummary::of(&replaced.twin),
        ifc,
        replayed: replaced.replayed,
        dropped: replaced.dropped,
        warnings,
    }))
}

/// The warning of an upload that dropped obstacles, naming the first few.
fn dropped_warning(dropped: &[String], kept: usize) -> Option<String> {
    const NAMED: usize = 5;
    if dropped.is_empty() {
        return None;
    }
    let mut names: Vec<&str> = dropped.iter().take(NAMED).map(String::as_str).collect();
    if dropped.len() > NAMED {
        names.push("…");
    }
    let hint = if kept == 0 {
        " (the upload has no obstacles: to keep them over a Nav2 map, send the site \
         with the map, e.g. site.geojson in the zip or a `site` part)"
    } else {
        ""
    };
    Some(format!(
        "{} obstacle(s) of the previous site are not in this one and were dropped with their beliefs: {}{hint}",
        dropped.len(),
        names.join(", ")
    ))
}

/// One obstacle with its belief.
#[derive(Debug, Serialize)]
pub struct ObstacleView {
    id: String,
    family: String,
    name: String,
    description: Option<String>,
    ifc_class: Option<String>,
    material: Option<String>,
    room: Option<String>,
    kind: ObstacleKind,
    base_gain: f64,
    gain_rule: GainRule,
    alpha: f64,
    beta: f64,
    mean: f64,
    variance: f64,
    credible_interval_90: [f64; 2],
    gain: f64,
}

/// `{"obstacles": [...]}`.
#[derive(Debug, Serialize)]
pub struct Obstacles {
    obstacles: Vec<ObstacleView>,
}

/// `GET /v1/sessions/{id}/site`: the site as native JSON, as it is: every
/// setting explicit and each obstacle's current belief as its `prior`, so
/// that the document uploaded to a new session gives the same site, the
/// same beliefs and the same plans. A site over a Nav2 map is 409
/// `not_exportable` (native JSON has no base map).
pub async fn read(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, _): SessionTwin,
) -> Result<Tagged, ApiError> {
    if twin.site().base().is_some() {
        return Err(ApiError::new(
            Code::NotExportable,
            "the site lies over a Nav2 map, which native JSON cannot carry: \
             export it as a Nav2 map (GET .../nav2/map.yaml, .../nav2/map.pgm)",
        ));
    }
    tagged_json(&state, &id, move || {
        native::write_with(twin.site(), |i| {
            let b = twin.belief_state(i);
            Some(Prior {
                alpha: b.alpha,
                beta: b.beta,
            })
        })
    })
    .await
}

/// `GET /v1/sessions/{id}/obstacles`.
pub async fn obstacles(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, _): SessionTwin,
) -> Result<Tagged, ApiError> {
    tagged_json(&state, &id, move || obstacle_views(&twin)).await
}

/// What `make` gives, as JSON, made, written and tagged on the work pool
/// within session `id`'s share (a large site's document is megabytes).
async fn tagged_json<T: Serialize>(
    state: &AppState,
    id: &str,
    make: impl FnOnce() -> T + Send + 'static,
) -> Result<Tagged, ApiError> {
    state
        .work(Some(id), move |_| Tagged::json("application/json", &make()))
        .await
}

/// Every obstacle of `twin` with its belief of now.
fn obstacle_views(twin: &Twin) -> Obstacles {
    let obstacles = twin
        .site()
        .obstacles()
        .iter()
        .zip(twin.beliefs())
        .map(|(o, b)| {
            let (lo, hi) = b.credible_interval_90();
            ObstacleView {
                id: o.id.clone(),
                family: o.family.clone(),
                name: o.name.clone(),
                description: o.description.clone(),
                ifc_class: o.ifc_class.clone(),
                material: o.material.clone(),
                room: o.room.clone(),
                kind: o.kind,
                base_gain: o.base_gain,
                gain_rule: o.gain_rule,
                alpha: b.alpha(),
                beta: b.beta(),
                mean: b.mean(),
                variance: b.variance(),
                credible_interval_90: [lo, hi],
                gain: o.gain(b),
            }
        })
        .collect();
    Obstacles { obstacles }
}

/// The coordinates a GeoJSON export is written in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Crs {
    /// The site's own metres (x east, y north): the default, and what
    /// uploads back.
    #[default]
    Local,
    /// WGS 84 longitude and latitude, degrees, as RFC 7946 requires: for a
    /// georeferenced site.
    Wgs84,
}

/// Query of a GeoJSON export.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeoJsonQuery {
    /// The coordinates to write in.
    #[serde(default)]
    crs: Crs,
}

/// `GET /v1/sessions/{id}/site.geojson`: the site as GeoJSON, each obstacle
/// with its current `alpha`, `beta`, `mean` and `gain`; in site metres, or
/// with `crs=wgs84` in longitude and latitude (409 `not_exportable` for a
/// site that is not georeferenced, or whose map CRS cannot be converted).
/// Written on the work pool within the session's share.
pub async fn export_geojson(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, _): SessionTwin,
    QueryParams(q): QueryParams<GeoJsonQuery>,
) -> Result<Tagged, ApiError> {
    let to_wgs84 = match (q.crs, twin.site().georeference()) {
        (Crs::Local, _) => None,
        (Crs::Wgs84, None) => {
            return Err(ApiError::new(
                Code::NotExportable,
                "the site is not georeferenced (no IfcMapConversion or IfcSite reference \
                 latitude and longitude): it has no WGS 84 coordinates",
            ));
        }
        (Crs::Wgs84, Some(g)) => Some(
            g.to_wgs84()
                .map_err(|e| ApiError::new(Code::NotExportable, e.to_string()))?,
        ),
    };
    state
        .work(Some(&id), move |_| {
            let doc = geojson::write(twin.site(), |i| {
                let b = twin.belief_state(i);
                let mut m = serde_json::Map::new();
                m.insert("alpha".into(), b.alpha.into());
                m.insert("beta".into(), b.beta.into());
                m.insert("mean".into(), b.mean.into());
                m.insert("current_gain".into(), b.gain.into());
                m
            });
            let doc = match to_wgs84 {
                Some(f) => geojson::in_wgs84(doc, f),
                None => doc,
            };
            // Written and tagged on the worker too: for a large site, the
            // text is most of the cost.
            Tagged::new(GEO_JSON, doc.to_string().into_bytes())
        })
        .await
}

/// The media type of GeoJSON (RFC 7946 §12).
pub const GEO_JSON: &str = "application/geo+json";

/// `doc`, GeoJSON text, as an `application/geo+json` response.
pub fn geo_json(doc: String) -> Response {
    ([(header::CONTENT_TYPE, GEO_JSON)], doc).into_response()
}
