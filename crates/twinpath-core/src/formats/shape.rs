//! Footprints as JSON, both ways: the shapes native site JSON and GeoJSON
//! share, so neither format reads or writes a footprint through the other.
//!
//! In: a GeoJSON geometry (RFC 7946 §3.1.6 Polygon, §3.1.7 MultiPolygon) or
//! one of native JSON's two shorthands, `Rectangle` and `Circle`. Out: a
//! GeoJSON geometry, rings closed (§3.1.6), exteriors counter-clockwise, a
//! circle as a polygon of [`CIRCLE_VERTICES`] vertices, so that every
//! footprint is plain GeoJSON that a dashboard can draw.

use serde::Deserialize;
use serde_json::{Value, json};

use crate::site::footprint::{Disc, Footprint, FootprintError, OrientedBox, Point, Polygon};

/// Vertices of the polygon a circle is written as.
pub const CIRCLE_VERTICES: usize = 128;

/// A footprint as JSON: GeoJSON geometry plus two shorthands.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", deny_unknown_fields)]
pub enum RawFootprint {
    /// `{"type":"Rectangle","center":[x,y],"size":[w,h],"angle_deg":a}`.
    Rectangle {
        /// Centre, metres.
        center: [f64; 2],
        /// Width and height, metres.
        size: [f64; 2],
        /// Rotation counter-clockwise, degrees (default 0).
        #[serde(default)]
        angle_deg: f64,
    },
    /// `{"type":"Circle","center":[x,y],"radius":r}`.
    Circle {
        /// Centre, metres.
        center: [f64; 2],
        /// Radius, metres.
        radius: f64,
    },
    /// GeoJSON Polygon: exterior ring, then holes.
    Polygon {
        /// Rings of `[x, y]` positions.
        coordinates: Vec<Vec<[f64; 2]>>,
    },
    /// GeoJSON MultiPolygon.
    MultiPolygon {
        /// Polygons, each as in `Polygon`.
        coordinates: Vec<Vec<Vec<[f64; 2]>>>,
    },
}

impl RawFootprint {
    /// Positions given, before any is checked: what the site's vertex limit
    /// counts, so that it is counted before the costly simplicity check runs.
    pub fn vertex_count(&self) -> usize {
        match self {
            RawFootprint::Polygon { coordinates } => coordinates.iter().map(Vec::len).sum(),
            RawFootprint::MultiPolygon { coordinates } => {
                coordinates.iter().flatten().map(Vec::len).sum()
            }
            _ => 0,
        }
    }

    /// Builds the footprint this JSON describes.
    pub fn parse(&self) -> Result<Footprint, FootprintError> {
        match self {
            RawFootprint::Rectangle {
                center,
                size,
                angle_deg,
            } => OrientedBox::new(Point::new(center[0], center[1]), *size, *angle_deg)
                .map(Footprint::Rectangle),
            RawFootprint::Circle { center, radius } => {
                Disc::new(Point::new(center[0], center[1]), *radius).map(Footprint::Circle)
            }
            RawFootprint::Polygon { coordinates } => {
                Footprint::polygons(vec![Polygon::new(coordinates)?])
            }
            RawFootprint::MultiPolygon { coordinates } => Footprint::polygons(
                coordinates
                    .iter()
                    .map(|rings| Polygon::new(rings))
                    .collect::<Result<_, _>>()?,
            ),
        }
    }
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
