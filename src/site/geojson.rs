//! GeoJSON (RFC 7946) in and out, in site metres: a FeatureCollection of
//! Polygon and MultiPolygon features whose `properties` carry the obstacle
//! (`id`, `family`, `name`, `description`, `ifc_class`, `kind`, `gain`, `prior`).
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

use super::footprint::{Footprint, Point};
use super::native::RawFootprint;
use super::{ObstacleDraft, ObstacleKind, Prior, Site, SiteDraft, SiteError, SiteLimits};

/// Vertices of the polygon a circle is written as.
pub const CIRCLE_VERTICES: usize = 128;

/// Settings an upload gives beside the document, winning over its members.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Cell size, metres.
    pub resolution: Option<f64>,
    /// Robot radius, metres.
    pub robot_radius: Option<f64>,
}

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

#[derive(Deserialize, Default)]
struct Properties {
    id: Option<Value>,
    family: Option<String>,
    name: Option<String>,
    description: Option<String>,
    ifc_class: Option<String>,
    kind: Option<ObstacleKind>,
    gain: Option<f64>,
    prior: Option<Prior>,
}

/// Family of a feature that names none.
pub const DEFAULT_FAMILY: &str = "Obstacle";

/// Reads a FeatureCollection and checks it against `limits`.
pub fn read(value: Value, overrides: Overrides, limits: &SiteLimits) -> Result<Site, SiteError> {
    Site::build(draft(value, overrides)?, limits)
}

/// The draft a FeatureCollection describes, before the site rules.
pub fn draft(value: Value, overrides: Overrides) -> Result<SiteDraft, SiteError> {
    let raw: Collection =
        serde_path_to_error::deserialize(value).map_err(|e| SiteError::Malformed {
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
    let malformed = |path: String, message: &str| SiteError::Malformed {
        path,
        message: message.into(),
    };
    if raw.kind != "FeatureCollection" {
        return Err(malformed(
            "type".into(),
            "expected a GeoJSON FeatureCollection",
        ));
    }
    let bounds = match raw.bbox.as_deref() {
        None => None,
        Some([x0, y0, x1, y1]) => Some(([*x0, *y0], [*x1, *y1])),
        Some(_) => {
            return Err(malformed(
                "bbox".into(),
                "a 2D bbox is [minx, miny, maxx, maxy]",
            ));
        }
    };
    let vertices: usize = raw
        .features
        .iter()
        .map(|f| match &f.geometry {
            Some(Geometry::Polygon { coordinates }) => coordinates.iter().map(Vec::len).sum(),
            Some(Geometry::MultiPolygon { coordinates }) => {
                coordinates.iter().flatten().map(Vec::len).sum()
            }
            _ => 0,
        })
        .sum();
    if vertices > super::MAX_SITE_VERTICES {
        return Err(SiteError::TooManyVertices(vertices));
    }
    let mut obstacles = Vec::with_capacity(raw.features.len());
    for (i, f) in raw.features.into_iter().enumerate() {
        obstacles.push(obstacle(i, f)?);
    }
    Ok(SiteDraft {
        name: raw.name,
        resolution: overrides.resolution.or(raw.resolution),
        robot_radius: overrides.robot_radius.or(raw.robot_radius),
        bounds,
        obstacles,
        base: None,
    })
}

fn obstacle(i: usize, f: Feature) -> Result<ObstacleDraft, SiteError> {
    let at = |field: &str, message: String| SiteError::Malformed {
        path: format!("features[{i}].{field}"),
        message,
    };
    if f.kind != "Feature" {
        return Err(at("type", "expected a Feature".into()));
    }
    let footprint = match f.geometry {
        Some(Geometry::Polygon { coordinates }) => RawFootprint::Polygon { coordinates },
        Some(Geometry::MultiPolygon { coordinates }) => RawFootprint::MultiPolygon { coordinates },
        Some(Geometry::Other) => {
            return Err(at(
                "geometry",
                "an obstacle's geometry is a Polygon or MultiPolygon".into(),
            ));
        }
        None => return Err(at("geometry", "a feature needs a geometry".into())),
    };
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

fn ring(points: impl IntoIterator<Item = Point>) -> Vec<[f64; 2]> {
    let mut r: Vec<[f64; 2]> = points.into_iter().map(|p| [p.x, p.y]).collect();
    if let Some(first) = r.first().copied() {
        r.push(first);
    }
    r
}

/// A footprint as a GeoJSON geometry, rings closed, exteriors counter-clockwise.
pub fn geometry(f: &Footprint) -> Value {
    match f {
        Footprint::Rectangle(b) => {
            json!({"type": "Polygon", "coordinates": [ring(b.corners())]})
        }
        Footprint::Circle(d) => {
            let (c, r) = (d.center(), d.radius());
            let points = (0..CIRCLE_VERTICES).map(|k| {
                let a = std::f64::consts::TAU * k as f64 / CIRCLE_VERTICES as f64;
                Point::new(c.x + r * a.cos(), c.y + r * a.sin())
            });
            json!({"type": "Polygon", "coordinates": [ring(points)]})
        }
        Footprint::Polygons(ps) => {
            let polygons: Vec<Vec<Vec<[f64; 2]>>> = ps
                .iter()
                .map(|p| p.rings().iter().map(|r| ring(r.iter().copied())).collect())
                .collect();
            match polygons.as_slice() {
                [one] => json!({"type": "Polygon", "coordinates": one}),
                _ => json!({"type": "MultiPolygon", "coordinates": polygons}),
            }
        }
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
        assert!(err(vec![square("a", 1.0, false), line]).contains("features[1].geometry"));
        let open = json!({"type": "Feature", "geometry": null, "properties": {"id": "x"}});
        assert!(err(vec![open]).contains("features[0].geometry"));
        assert!(err(vec![square("a", 1.0, false), square("a", 3.0, false)]).contains("a"));
        let not = json!({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": "x"}});
        assert!(err(vec![not]).contains("features[0]"));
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
