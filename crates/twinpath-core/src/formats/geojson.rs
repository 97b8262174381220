//! GeoJSON (RFC 7946) in and out, in site metres: a FeatureCollection of
//! Polygon and MultiPolygon features whose `properties` carry the obstacle
//! (`id`, `family`, `name`, `description`, `ifc_class`, `material`, `room`,
//! `kind`, `gain`, `gain_rule`, `prior`).
//!
//! The collection's foreign members `name`, `resolution` and `robot_radius`, and
//! its standard `bbox`, give the site's settings; the caller may override them
//! (the `resolution` and `robot_radius` query of an upload). Both ring
//! orientations are read. Unknown properties are kept out of the site but are
//! not errors: GIS tools add their own (colours, layers).
//!
//! On the way out, rectangles become their four corners and circles a polygon
//! of [`CIRCLE_VERTICES`] vertices, so every footprint is plain GeoJSON that a
//! dashboard can draw.

use serde::Deserialize;
use serde_json::{Map, Value, json};

use super::json::typed;
use super::options::Overrides;
use super::shape::{RawFootprint, geometry};
use crate::pointer::JsonPointer;
use crate::site::{
    GainRule, MAX_SITE_VERTICES, ObstacleDraft, ObstacleKind, Prior, Site, SiteDraft, SiteError,
    SiteLimits,
};

pub use super::shape::CIRCLE_VERTICES;

#[derive(Deserialize)]
struct Collection {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    features: Vec<Feature>,
    name: Option<String>,
    resolution: Option<f64>,
    robot_radius: Option<f64>,
    bbox: Option<Vec<f64>>,
}

#[derive(Deserialize)]
struct Feature {
    #[serde(rename = "type")]
    kind: String,
    id: Option<Value>,
    geometry: Option<Geometry>,
    #[serde(default)]
    properties: Option<Properties>,
}

#[derive(Deserialize)]
#[serde(tag = "type")]
enum Geometry {
    Polygon {
        coordinates: Vec<Vec<[f64; 2]>>,
    },
    MultiPolygon {
        coordinates: Vec<Vec<Vec<[f64; 2]>>>,
    },
    #[serde(other)]
    Other,
}

impl Geometry {
    /// The footprint shape, or why this geometry cannot be one.
    fn shape(geometry: Option<Geometry>) -> Result<RawFootprint, &'static str> {
        match geometry {
            Some(Geometry::Polygon { coordinates }) => Ok(RawFootprint::Polygon { coordinates }),
            Some(Geometry::MultiPolygon { coordinates }) => {
                Ok(RawFootprint::MultiPolygon { coordinates })
            }
            Some(Geometry::Other) => Err("an obstacle's geometry is a Polygon or MultiPolygon"),
            None => Err("a feature needs a geometry"),
        }
    }
}

#[derive(Deserialize, Default)]
struct Properties {
    id: Option<Value>,
    family: Option<String>,
    name: Option<String>,
    description: Option<String>,
    ifc_class: Option<String>,
    material: Option<String>,
    room: Option<String>,
    kind: Option<ObstacleKind>,
    gain: Option<f64>,
    gain_rule: Option<GainRule>,
    prior: Option<Prior>,
}

/// Family of a feature that names none.
pub const DEFAULT_FAMILY: &str = "Obstacle";

/// Reads a FeatureCollection, `overrides` winning over its members, and
/// checks it against `limits`.
pub fn read(value: Value, overrides: Overrides, limits: &SiteLimits) -> Result<Site, SiteError> {
    let mut draft = draft(value)?;
    overrides.apply(&mut draft);
    Site::build(draft, limits)
}

/// The draft a FeatureCollection describes, before the site rules.
pub fn draft(value: Value) -> Result<SiteDraft, SiteError> {
    let raw: Collection = typed(value)?;
    let malformed = |field: &str, message: &str| SiteError::Malformed {
        path: JsonPointer::of([field]),
        message: message.into(),
    };
    if raw.kind != "FeatureCollection" {
        return Err(malformed("type", "expected a GeoJSON FeatureCollection"));
    }
    let bounds = match raw.bbox.as_deref() {
        None => None,
        Some([x0, y0, x1, y1]) => Some(([*x0, *y0], [*x1, *y1])),
        Some(_) => {
            return Err(malformed("bbox", "a 2D bbox is [minx, miny, maxx, maxy]"));
        }
    };
    let features: Vec<(Feature, Result<RawFootprint, &str>)> = raw
        .features
        .into_iter()
        .map(|mut f| {
            let shape = Geometry::shape(f.geometry.take());
            (f, shape)
        })
        .collect();
    // Counted before any feature is checked, as native JSON counts them.
    let vertices: usize = features
        .iter()
        .filter_map(|(_, shape)| shape.as_ref().ok())
        .map(RawFootprint::vertex_count)
        .sum();
    if vertices > MAX_SITE_VERTICES {
        return Err(SiteError::TooManyVertices(vertices));
    }
    let mut obstacles = Vec::with_capacity(features.len());
    for (i, (f, shape)) in features.into_iter().enumerate() {
        obstacles.push(obstacle(i, f, shape)?);
    }
    Ok(SiteDraft {
        name: raw.name,
        resolution: raw.resolution,
        robot_radius: raw.robot_radius,
        bounds,
        obstacles,
        base: None,
        georeference: None,
    })
}

fn obstacle(
    i: usize,
    f: Feature,
    shape: Result<RawFootprint, &str>,
) -> Result<ObstacleDraft, SiteError> {
    let at = |field: &str, message: String| SiteError::Malformed {
        path: JsonPointer::of(["features", &i.to_string(), field]),
        message,
    };
    if f.kind != "Feature" {
        return Err(at("type", "expected a Feature".into()));
    }
    let footprint = shape.map_err(|message| at("geometry", message.into()))?;
    let p = f.properties.unwrap_or_default();
    let text = |v: &Value| match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    };
    let id =
        p.id.as_ref()
            .or(f.id.as_ref())
            .and_then(text)
            .unwrap_or_else(|| format!("feature-{i}"));
    Ok(ObstacleDraft {
        footprint: footprint.parse(),
        id,
        family: p.family.unwrap_or_else(|| DEFAULT_FAMILY.into()),
        name: p.name,
        description: p.description,
        ifc_class: p.ifc_class,
        material: p.material,
        room: p.room,
        gain_rule: p.gain_rule.unwrap_or_default(),
        kind: p.kind.unwrap_or_default(),
        gain: p.gain,
        prior: p.prior,
    })
}

/// The site as a FeatureCollection; `extra(i)` adds properties to obstacle
/// `i`'s feature (its belief, for the service).
pub fn write(site: &Site, extra: impl Fn(usize) -> Map<String, Value>) -> Value {
    let b = site.bounds().aabb();
    let features: Vec<Value> = site
        .obstacles()
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut properties = Map::new();
            properties.insert("id".into(), json!(o.id));
            properties.insert("family".into(), json!(o.family));
            properties.insert("name".into(), json!(o.name));
            if let Some(d) = &o.description {
                properties.insert("description".into(), json!(d));
            }
            if let Some(c) = &o.ifc_class {
                properties.insert("ifc_class".into(), json!(c));
            }
            if let Some(m) = &o.material {
                properties.insert("material".into(), json!(m));
            }
            if let Some(r) = &o.room {
                properties.insert("room".into(), json!(r));
            }
            if o.gain_rule != GainRule::Mean {
                properties.insert("gain_rule".into(), json!(o.gain_rule));
            }
            properties.insert("kind".into(), json!(o.kind));
            properties.insert("gain".into(), json!(o.base_gain));
            if let Some(p) = o.prior {
                properties.insert("prior".into(), json!(p));
            }
            properties.extend(extra(i));
            json!({
                "type": "Feature",
                "id": o.id,
                "geometry": geometry(&o.footprint),
                "properties": properties,
            })
        })
        .collect();
    json!({
        "type": "FeatureCollection",
        "name": site.name(),
        "resolution": site.resolution(),
        "robot_radius": site.robot_radius(),
        "bbox": [b.min.x, b.min.y, b.max.x, b.max.y],
        "features": features,
    })
}

/// `doc`, a FeatureCollection [`write`] wrote in site metres, with every
/// position mapped by `to_wgs84` to longitude and latitude (RFC 7946 §4),
/// its `bbox` recomputed in degrees, and the members that are site metres
/// (`resolution`, `robot_radius`) left out: a document for GIS tools, not
/// for uploading back.
pub fn in_wgs84(mut doc: Value, to_wgs84: impl Fn([f64; 2]) -> [f64; 2]) -> Value {
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut visit = |p: &mut Value| {
        if let (Some(x), Some(y)) = (p[0].as_f64(), p[1].as_f64()) {
            let [lon, lat] = to_wgs84([x, y]);
            bbox = [
                bbox[0].min(lon),
                bbox[1].min(lat),
                bbox[2].max(lon),
                bbox[3].max(lat),
            ];
            *p = json!([lon, lat]);
        }
    };
    if let Some(features) = doc["features"].as_array_mut() {
        for f in features {
            positions(&mut f["geometry"]["coordinates"], &mut visit);
        }
    }
    if let Some(m) = doc.as_object_mut() {
        m.remove("resolution");
        m.remove("robot_radius");
        m.insert("bbox".into(), json!(bbox));
    }
    doc
}

/// Calls `visit` on every position (an array of numbers) nested in `v`.
fn positions(v: &mut Value, visit: &mut impl FnMut(&mut Value)) {
    match v.as_array_mut() {
        Some(a) if a.first().is_some_and(Value::is_number) => visit(v),
        Some(a) => a.iter_mut().for_each(|x| positions(x, visit)),
        None => {}
    }
}

/// A path as a LineString feature with `properties`. A one-cell path (start
/// equal to goal) repeats its point: a LineString has at least two.
pub fn line_string(path: &[[f64; 2]], properties: Value) -> Value {
    let coordinates: Vec<[f64; 2]> = match path {
        [only] => vec![*only, *only],
        _ => path.to_vec(),
    };
    json!({
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coordinates},
        "properties": properties,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::Point;

    fn square(id: &str, x: f64, clockwise: bool) -> Value {
        let mut r = vec![[x, 1.0], [x + 1.0, 1.0], [x + 1.0, 2.0], [x, 2.0], [x, 1.0]];
        if clockwise {
            r.reverse();
        }
        json!({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [r]},
               "properties": {"id": id, "family": "Storage", "colour": "red"}})
    }

    fn collection(features: Vec<Value>) -> Value {
        json!({"type": "FeatureCollection", "resolution": 0.1, "bbox": [0, 0, 6, 4],
               "features": features})
    }

    #[test]
    fn both_orientations_and_foreign_members_are_read() {
        let v = collection(vec![square("a", 1.0, false), square("b", 3.0, true)]);
        let s = read(v, Overrides::default(), &SiteLimits::default()).unwrap();
        assert_eq!(s.obstacles().len(), 2);
        assert_eq!(s.resolution(), 0.1);
        assert_eq!(s.grid_size(), (60, 40));
        let inside = Point::new(3.5, 1.5);
        assert_eq!(s.obstacles()[1].footprint.distance(inside), 0.0);
        let over = Overrides {
            resolution: Some(0.05),
            ..Default::default()
        };
        let v = collection(vec![square("a", 1.0, false)]);
        assert_eq!(
            read(v, over, &SiteLimits::default()).unwrap().resolution(),
            0.05
        );
    }

    #[test]
    fn faults_name_the_feature() {
        let err = |features: Vec<Value>| {
            read(
                collection(features),
                Overrides::default(),
                &SiteLimits::default(),
            )
            .unwrap_err()
            .to_string()
        };
        let line = json!({"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 1]]}});
        assert!(err(vec![square("a", 1.0, false), line]).contains("/features/1/geometry"));
        let open = json!({"type": "Feature", "geometry": null, "properties": {"id": "x"}});
        assert!(err(vec![open]).contains("/features/0/geometry"));
        assert!(err(vec![square("a", 1.0, false), square("a", 3.0, false)]).contains("a"));
        let not = json!({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": "x"}});
        assert!(err(vec![not]).contains("/features/0"));
    }

    #[test]
    fn out_and_in_is_the_same_site() {
        let v = collection(vec![square("a", 1.0, false), square("b", 3.0, true)]);
        let s = read(v, Overrides::default(), &SiteLimits::default()).unwrap();
        let out = write(&s, |_| Map::new());
        let again = read(out.clone(), Overrides::default(), &SiteLimits::default()).unwrap();
        assert_eq!(again, s);
        assert_eq!(write(&again, |_| Map::new()), out);
    }
}
