//! Plan-view footprints of site obstacles and exact distances to them.
//!
//! A footprint is the region an obstacle covers in the site plane (metres, x east,
//! y north). [`Footprint::distance`] is the Euclidean distance `D_i(x)` from a point
//! to that region, 0 inside it, as `docs/method.md` ("Distances to obstacles") defines it. Polygons follow
//! GeoJSON (RFC 7946 §3.1.6): the first ring is the exterior, the others are holes;
//! either orientation is accepted and the closing vertex may be left out.
//!
//! Ring validity is checked here, not by `geo`'s `Validation` (geo 0.34),
//! which was weighed: its `InvalidPolygon::SelfIntersection` names the ring
//! but no point, where this check's error names a vertex near the crossing;
//! and it accepts what the site refuses, a hole touching the exterior at one
//! point (valid under OGC Simple Features, where a site's holes may meet no
//! other ring) and a sliver whose area is below rounding.

use nalgebra::{Point2, Vector2};
use thiserror::Error;

/// A point in the site plane, metres.
pub type Point = Point2<f64>;

/// Most vertices in one ring: the simplicity check compares edge pairs, so the
/// bound keeps a hostile upload from costing seconds.
pub const MAX_RING_VERTICES: usize = 8192;

/// Why a footprint could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FootprintError {
    /// A coordinate, size, radius or angle is NaN or infinite.
    #[error("a footprint number is not finite")]
    NonFinite,
    /// A rectangle side or circle radius is zero or negative.
    #[error("footprint size must be positive, got {0}")]
    NonPositiveSize(f64),
    /// A polygon or multipolygon has no rings or no polygons.
    #[error("footprint has no polygon")]
    Empty,
    /// A ring has fewer than three distinct vertices.
    #[error("ring {ring} has fewer than 3 distinct vertices")]
    TooFewVertices {
        /// Ring index within its polygon (0 = exterior).
        ring: usize,
    },
    /// A ring has more vertices than [`MAX_RING_VERTICES`].
    #[error("ring {ring} has {count} vertices; the limit is {MAX_RING_VERTICES}")]
    TooManyVertices {
        /// Ring index within its polygon.
        ring: usize,
        /// Vertices given.
        count: usize,
    },
    /// A hole lies outside the exterior or crosses another ring.
    #[error("hole {ring} is not inside the exterior, or crosses another ring")]
    HoleOutside {
        /// Ring index within its polygon.
        ring: usize,
    },
    /// A ring encloses no area (a sliver below rounding).
    #[error("ring {ring} encloses no area")]
    ZeroArea {
        /// Ring index within its polygon.
        ring: usize,
    },
    /// A ring crosses or touches itself away from its shared vertices.
    #[error("ring {ring} crosses itself near ({x:.3}, {y:.3})")]
    SelfIntersecting {
        /// Ring index within its polygon.
        ring: usize,
        /// A vertex of one of the crossing edges.
        x: f64,
        /// A vertex of one of the crossing edges.
        y: f64,
    },
}

/// Axis-aligned bounding box, `min <= max` component-wise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// South-west corner.
    pub min: Point,
    /// North-east corner.
    pub max: Point,
}

impl Aabb {
    /// The box grown by `margin` on every side.
    pub fn inflate(&self, margin: f64) -> Aabb {
        Aabb {
            min: Point::new(self.min.x - margin, self.min.y - margin),
            max: Point::new(self.max.x + margin, self.max.y + margin),
        }
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: Point::new(self.min.x.min(other.min.x), self.min.y.min(other.min.y)),
            max: Point::new(self.max.x.max(other.max.x), self.max.y.max(other.max.y)),
        }
    }

    /// Whether the two boxes share at least one point.
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
    }

    fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Aabb {
        let mut min = Point::new(f64::INFINITY, f64::INFINITY);
        let mut max = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in points {
            min = Point::new(min.x.min(p.x), min.y.min(p.y));
            max = Point::new(max.x.max(p.x), max.y.max(p.y));
        }
        Aabb { min, max }
    }
}

/// A rectangle of any orientation: centre, full size, rotation counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientedBox {
    center: Point,
    half: Vector2<f64>,
    angle_deg: f64,
    cos: f64,
    sin: f64,
}

impl OrientedBox {
    /// Parses a rectangle; both sides must be positive and every number finite.
    pub fn new(center: Point, size: [f64; 2], angle_deg: f64) -> Result<Self, FootprintError> {
        finite(&[center.x, center.y, size[0], size[1], angle_deg])?;
        for s in size {
            if s <= 0.0 {
                return Err(FootprintError::NonPositiveSize(s));
            }
        }
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        Ok(Self {
            center,
            half: Vector2::new(size[0] / 2.0, size[1] / 2.0),
            angle_deg,
            cos,
            sin,
        })
    }

    /// Centre of the rectangle.
    pub fn center(&self) -> Point {
        self.center
    }

    /// Full side lengths `[width, height]` before rotation.
    pub fn size(&self) -> [f64; 2] {
        [self.half.x * 2.0, self.half.y * 2.0]
    }

    /// Rotation counter-clockwise, degrees.
    pub fn angle_deg(&self) -> f64 {
        self.angle_deg
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [Point; 4] {
        let (hx, hy) = (self.half.x, self.half.y);
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(lx, ly)| {
            Point::new(
                self.center.x + lx * self.cos - ly * self.sin,
                self.center.y + lx * self.sin + ly * self.cos,
            )
        })
    }

    #[inline(always)]
    fn distance(&self, x: f64, y: f64) -> f64 {
        let (px, py) = (x - self.center.x, y - self.center.y);
        // Into the box's own frame, where the distance is separable.
        let lx = px * self.cos + py * self.sin;
        let ly = -px * self.sin + py * self.cos;
        let dx = (lx.abs() - self.half.x).max(0.0);
        let dy = (ly.abs() - self.half.y).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
}

/// A filled circle.
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    center: Point,
    radius: f64,
}

impl Disc {
    /// Parses a circle; the radius must be positive and every number finite.
    pub fn new(center: Point, radius: f64) -> Result<Self, FootprintError> {
        finite(&[center.x, center.y, radius])?;
        if radius <= 0.0 {
            return Err(FootprintError::NonPositiveSize(radius));
        }
        Ok(Self { center, radius })
    }

    /// Centre of the circle.
    pub fn center(&self) -> Point {
        self.center
    }

    /// Radius, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.center.x, y - self.center.y);
        ((dx * dx + dy * dy).sqrt() - self.radius).max(0.0)
    }
}

/// One edge `a → a + d`, with `1/|d|²` kept for the projection.
#[derive(Debug, Clone, PartialEq)]
struct Edge {
    a: Point,
    d: Vector2<f64>,
    inv_len2: f64,
}

/// A polygon with optional holes: simple rings, the first one the exterior.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    rings: Vec<Vec<Point>>,
    edges: Vec<Edge>,
}

impl Polygon {
    /// Parses rings of `[x, y]` positions. Each ring needs three distinct vertices,
    /// a non-zero area and no self-crossing; a repeated closing vertex is dropped.
    pub fn new(rings: &[Vec<[f64; 2]>]) -> Result<Self, FootprintError> {
        if rings.is_empty() {
            return Err(FootprintError::Empty);
        }
        let rings = rings
            .iter()
            .enumerate()
            .map(|(i, ring)| parse_ring(i, ring))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, hole) in rings.iter().enumerate().skip(1) {
            let inside = ring_contains(&rings[0], hole[0]);
            let crossing = rings
                .iter()
                .enumerate()
                .any(|(j, other)| j != i && rings_meet(hole, other));
            if !inside || crossing {
                return Err(FootprintError::HoleOutside { ring: i });
            }
        }
        let edges = rings
            .iter()
            .flat_map(|ring| {
                (0..ring.len()).map(move |k| {
                    let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                    let d = b - a;
                    Edge {
                        a,
                        d,
                        inv_len2: 1.0 / d.norm_squared(),
                    }
                })
            })
            .collect();
        Ok(Self { rings, edges })
    }

    /// The rings, exterior first, without the closing vertex.
    pub fn rings(&self) -> &[Vec<Point>] {
        &self.rings
    }

    /// Enclosed area: the exterior's minus the holes'.
    pub fn area(&self) -> f64 {
        let mut rings = self.rings.iter().map(|r| signed_area(r).abs());
        let exterior = rings.next().unwrap_or(0.0);
        exterior - rings.sum::<f64>()
    }

    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        let mut best = f64::INFINITY;
        let mut inside = false;
        for e in &self.edges {
            let (px, py) = (x - e.a.x, y - e.a.y);
            let t = ((px * e.d.x + py * e.d.y) * e.inv_len2).clamp(0.0, 1.0);
            let (qx, qy) = (px - t * e.d.x, py - t * e.d.y);
            best = best.min(qx * qx + qy * qy);
            // Even-odd crossing rule over all rings, so holes count as outside.
            let (ay, by) = (e.a.y, e.a.y + e.d.y);
            if (ay > y) != (by > y) {
                let cross_x = e.a.x + (y - ay) / e.d.y * e.d.x;
                if x < cross_x {
                    inside = !inside;
                }
            }
        }
        if inside { 0.0 } else { best.sqrt() }
    }
}

/// The plan-view region an obstacle covers.
#[derive(Debug, Clone, PartialEq)]
pub enum Footprint {
    /// A rectangle, possibly rotated.
    Rectangle(OrientedBox),
    /// A filled circle.
    Circle(Disc),
    /// One or more polygons (GeoJSON Polygon or MultiPolygon).
    Polygons(Vec<Polygon>),
}

impl Footprint {
    /// A footprint of polygons; there must be at least one.
    pub fn polygons(polygons: Vec<Polygon>) -> Result<Self, FootprintError> {
        if polygons.is_empty() {
            return Err(FootprintError::Empty);
        }
        Ok(Footprint::Polygons(polygons))
    }

    /// Euclidean distance from `p` to the region, metres; 0 on or inside it.
    #[inline]
    pub fn distance(&self, p: Point) -> f64 {
        self.distance_xy(p.x, p.y)
    }

    #[inline]
    fn distance_xy(&self, x: f64, y: f64) -> f64 {
        match self {
            Footprint::Rectangle(b) => b.distance(x, y),
            Footprint::Circle(c) => c.distance(x, y),
            Footprint::Polygons(ps) => PolygonsView(ps).distance(x, y),
        }
    }

    /// Fills `out[k]` with the distance from `(origin_x + (first + k + ½)·step, y)`:
    /// the centres of cells `first..` of a grid row, computed exactly as
    /// [`crate::grid::Grid::center`] computes them, so a tie at a distance
    /// threshold is decided the same way everywhere.
    ///
    /// The shape is matched once per row, not once per point, so the per-point
    /// loop stays tight on the field's hot path.
    // Always inlined, so the field's AVX2 build of its row kernel compiles
    // this loop with AVX2 too.
    #[inline(always)]
    pub fn distances_along_row(
        &self,
        y: f64,
        origin_x: f64,
        first: usize,
        step: f64,
        out: &mut [f64],
    ) {
        macro_rules! fill {
            ($shape:expr) => {
                for (k, d) in out.iter_mut().enumerate() {
                    // i32 → f64 converts in vector registers; usize → f64 does not.
                    let column = (first as i32).wrapping_add(k as i32) as f64;
                    *d = $shape.distance(origin_x + (column + 0.5) * step, y);
                }
            };
        }
        match self {
            Footprint::Rectangle(b) => fill!(b),
            Footprint::Circle(c) => fill!(c),
            Footprint::Polygons(ps) => fill!(PolygonsView(ps)),
        }
    }

    /// The smallest axis-aligned box holding the region.
    pub fn bbox(&self) -> Aabb {
        match self {
            Footprint::Rectangle(b) => Aabb::of_points(&b.corners()),
            Footprint::Circle(c) => Aabb {
                min: Point::new(c.center.x - c.radius, c.center.y - c.radius),
                max: Point::new(c.center.x + c.radius, c.center.y + c.radius),
            },
            Footprint::Polygons(ps) => Aabb::of_points(ps.iter().flat_map(|p| &p.rings[0])),
        }
    }

    /// Polygon vertices held (0 for the rectangle and circle shorthands).
    pub fn vertex_count(&self) -> usize {
        match self {
            Footprint::Polygons(ps) => ps.iter().flat_map(|p| &p.rings).map(Vec::len).sum(),
            _ => 0,
        }
    }

    /// Enclosed area, square metres (overlapping polygons counted twice).
    pub fn area(&self) -> f64 {
        match self {
            Footprint::Rectangle(b) => 4.0 * b.half.x * b.half.y,
            Footprint::Circle(c) => std::f64::consts::PI * c.radius * c.radius,
            Footprint::Polygons(ps) => ps.iter().map(Polygon::area).sum(),
        }
    }
}

struct PolygonsView<'a>(&'a [Polygon]);

impl PolygonsView<'_> {
    #[inline]
    fn distance(&self, x: f64, y: f64) -> f64 {
        self.0
            .iter()
            .map(|p| p.distance(x, y))
            .fold(f64::INFINITY, f64::min)
    }
}

fn finite(values: &[f64]) -> Result<(), FootprintError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(FootprintError::NonFinite)
    }
}

fn parse_ring(index: usize, raw: &[[f64; 2]]) -> Result<Vec<Point>, FootprintError> {
    if raw.len() > MAX_RING_VERTICES + 1 {
        return Err(FootprintError::TooManyVertices {
            ring: index,
            count: raw.len(),
        });
    }
    finite(&raw.iter().flatten().copied().collect::<Vec<_>>())?;
    let mut ring: Vec<Point> = raw.iter().map(|&[x, y]| Point::new(x, y)).collect();
    ring.dedup();
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    if ring.len() < 3 {
        return Err(FootprintError::TooFewVertices { ring: index });
    }
    if let Some(p) = self_crossing(&ring) {
        return Err(FootprintError::SelfIntersecting {
            ring: index,
            x: p.x,
            y: p.y,
        });
    }
    // A simple ring has positive area; this catches slivers below rounding.
    let extent = Aabb::of_points(&ring);
    let scale = (extent.max - extent.min).norm_squared();
    if signed_area(&ring).abs() <= 1e-12 * scale {
        return Err(FootprintError::ZeroArea { ring: index });
    }
    Ok(ring)
}

fn signed_area(ring: &[Point]) -> f64 {
    // Relative to the first vertex: map-grid coordinates (10⁶ m and up) would
    // otherwise cancel away a small ring's area.
    let o = ring[0];
    let n = ring.len();
    (1..n - 1)
        .map(|k| (ring[k] - o).perp(&(ring[k + 1] - o)))
        .sum::<f64>()
        / 2.0
}

/// Whether `p` lies inside `ring` (even-odd rule).
fn ring_contains(ring: &[Point], p: Point) -> bool {
    let n = ring.len();
    (0..n).fold(false, |inside, k| {
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        let crosses =
            (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
        inside ^ crosses
    })
}

/// Whether any edge of `a` meets any edge of `b`.
fn rings_meet(a: &[Point], b: &[Point]) -> bool {
    let edges = |r: &[Point]| -> Vec<(Point, Point)> {
        (0..r.len()).map(|k| (r[k], r[(k + 1) % r.len()])).collect()
    };
    let (ea, eb) = (edges(a), edges(b));
    ea.iter().any(|&(p, q)| {
        eb.iter()
            .any(|&(r, t)| boxes_overlap(p, q, r, t) && segments_meet(p, q, r, t))
    })
}

fn boxes_overlap(a: Point, b: Point, c: Point, d: Point) -> bool {
    a.x.min(b.x) <= c.x.max(d.x)
        && c.x.min(d.x) <= a.x.max(b.x)
        && a.y.min(b.y) <= c.y.max(d.y)
        && c.y.min(d.y) <= a.y.max(b.y)
}

/// The first vertex of a pair of non-adjacent edges that meet, if any.
fn self_crossing(ring: &[Point]) -> Option<Point> {
    let n = ring.len();
    let edge = |k: usize| (ring[k], ring[(k + 1) % n]);
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (a, b) = edge(i);
            let (c, d) = edge(j);
            if adjacent {
                // Adjacent edges share one vertex; they may only overlap if they fold back.
                let shared = if j == i + 1 { b } else { a };
                let (u, v) = if j == i + 1 { (a, d) } else { (b, c) };
                if cross(shared, u, v).abs() <= 1e-15 && (u - shared).dot(&(v - shared)) > 0.0 {
                    return Some(shared);
                }
            } else if boxes_overlap(a, b, c, d) && segments_meet(a, b, c, d) {
                return Some(a);
            }
        }
    }
    None
}

fn cross(o: Point, a: Point, b: Point) -> f64 {
    (a - o).perp(&(b - o))
}

fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: Point, q: Point, r: Point, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn square(x0: f64, y0: f64, s: f64) -> Vec<[f64; 2]> {
        vec![
            [x0, y0],
            [x0 + s, y0],
            [x0 + s, y0 + s],
            [x0, y0 + s],
            [x0, y0],
        ]
    }

    fn brute_segment_distance(p: Point, a: Point, b: Point) -> f64 {
        // Dense sampling of the segment: an oracle that shares no projection code.
        (0..=4000)
            .map(|k| {
                let t = k as f64 / 4000.0;
                (p - (a + (b - a) * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn rectangle_distance_inside_edge_corner() {
        let b =
            Footprint::Rectangle(OrientedBox::new(Point::new(0.0, 0.0), [2.0, 1.0], 0.0).unwrap());
        assert_eq!(b.distance(Point::new(0.3, 0.2)), 0.0);
        assert!((b.distance(Point::new(2.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((b.distance(Point::new(4.0, 4.5)) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn rotated_rectangle_matches_its_polygon() {
        let b = OrientedBox::new(Point::new(1.0, 2.0), [3.0, 0.5], 30.0).unwrap();
        let ring: Vec<[f64; 2]> = b.corners().iter().map(|p| [p.x, p.y]).collect();
        let poly = Footprint::polygons(vec![Polygon::new(&[ring]).unwrap()]).unwrap();
        let rect = Footprint::Rectangle(b);
        for k in 0..200 {
            let p = Point::new(-3.0 + k as f64 * 0.037, -1.0 + (k * 7 % 50) as f64 * 0.13);
            assert!((rect.distance(p) - poly.distance(p)).abs() < 1e-9, "at {p}");
        }
        assert!((rect.area() - poly.area()).abs() < 1e-9);
    }

    #[test]
    fn holes_are_outside() {
        let poly = Polygon::new(&[square(0.0, 0.0, 4.0), square(1.0, 1.0, 2.0)]).unwrap();
        let f = Footprint::polygons(vec![poly]).unwrap();
        assert!((f.distance(Point::new(2.0, 2.0)) - 1.0).abs() < 1e-12);
        assert_eq!(f.distance(Point::new(0.5, 0.5)), 0.0);
        assert!((f.area() - 12.0).abs() < 1e-12);
    }

    #[test]
    fn holes_must_lie_inside_and_not_cross() {
        let outside = Polygon::new(&[square(0.0, 0.0, 4.0), square(10.0, 10.0, 1.0)]);
        assert_eq!(outside, Err(FootprintError::HoleOutside { ring: 1 }));
        let crossing = Polygon::new(&[square(0.0, 0.0, 4.0), square(3.0, 1.0, 2.0)]);
        assert_eq!(crossing, Err(FootprintError::HoleOutside { ring: 1 }));
        let overlapping = Polygon::new(&[
            square(0.0, 0.0, 4.0),
            square(1.0, 1.0, 1.0),
            square(1.5, 1.5, 1.0),
        ]);
        assert!(matches!(
            overlapping,
            Err(FootprintError::HoleOutside { .. })
        ));
        let big = vec![[0.0, 0.0]; MAX_RING_VERTICES + 2];
        assert!(matches!(
            Polygon::new(&[big]),
            Err(FootprintError::TooManyVertices { .. })
        ));
    }

    #[test]
    fn small_rings_far_from_the_origin_keep_their_area() {
        // Map-grid coordinates: 700 km east, 9300 km north.
        let (x, y) = (700_000.0, 9_300_000.0);
        let p = Polygon::new(&[vec![[x, y], [x + 0.02, y], [x, y + 0.02]]]).unwrap();
        assert!((p.area() - 0.0002).abs() < 1e-9, "{}", p.area());
    }

    #[test]
    fn bad_rings_are_typed_errors() {
        assert_eq!(
            Polygon::new(&[vec![[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]]),
            Err(FootprintError::TooFewVertices { ring: 0 })
        );
        assert_eq!(
            Polygon::new(&[vec![[0.0, 0.0], [1.0, 0.0], [0.5, 1e-14]]]),
            Err(FootprintError::ZeroArea { ring: 0 })
        );
        assert!(matches!(
            Polygon::new(&[vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]]),
            Err(FootprintError::SelfIntersecting { .. })
        ));
        let bowtie = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(matches!(
            Polygon::new(&[bowtie]),
            Err(FootprintError::SelfIntersecting { ring: 0, .. })
        ));
        let spike = vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        assert!(matches!(
            Polygon::new(&[spike]),
            Err(FootprintError::SelfIntersecting { .. })
        ));
        assert_eq!(Polygon::new(&[]), Err(FootprintError::Empty));
        assert_eq!(Footprint::polygons(vec![]), Err(FootprintError::Empty));
        assert_eq!(
            Polygon::new(&[vec![[0.0, f64::NAN], [1.0, 0.0], [1.0, 1.0]]]),
            Err(FootprintError::NonFinite)
        );
        assert_eq!(
            OrientedBox::new(Point::new(0.0, 0.0), [0.0, 1.0], 0.0),
            Err(FootprintError::NonPositiveSize(0.0))
        );
        assert_eq!(
            Disc::new(Point::new(0.0, 0.0), -1.0),
            Err(FootprintError::NonPositiveSize(-1.0))
        );
        assert_eq!(
            Disc::new(Point::new(f64::INFINITY, 0.0), 1.0),
            Err(FootprintError::NonFinite)
        );
    }

    #[test]
    fn row_kernel_equals_pointwise() {
        let shapes = [
            Footprint::Circle(Disc::new(Point::new(1.0, 1.0), 0.4).unwrap()),
            Footprint::Rectangle(OrientedBox::new(Point::new(1.0, 1.0), [1.0, 0.2], 15.0).unwrap()),
            Footprint::polygons(vec![Polygon::new(&[square(0.0, 0.0, 1.0)]).unwrap()]).unwrap(),
        ];
        let mut row = vec![0.0; 64];
        for s in &shapes {
            s.distances_along_row(0.7, -1.0, 3, 0.05, &mut row);
            for (k, d) in row.iter().enumerate() {
                let x = -1.0 + ((3 + k) as f64 + 0.5) * 0.05;
                assert_eq!(*d, s.distance(Point::new(x, 0.7)));
            }
        }
    }

    proptest! {
        #[test]
        fn polygon_distance_equals_brute_force(
            cx in -5.0..5.0f64, cy in -5.0..5.0f64,
            radii in proptest::collection::vec(0.3..3.0f64, 3..9),
            px in -10.0..10.0f64, py in -10.0..10.0f64,
        ) {
            // A star-shaped ring around (cx, cy) is simple by construction.
            let n = radii.len();
            let ring: Vec<[f64; 2]> = radii.iter().enumerate().map(|(k, r)| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                [cx + r * a.cos(), cy + r * a.sin()]
            }).collect();
            let poly = Polygon::new(std::slice::from_ref(&ring)).unwrap();
            let p = Point::new(px, py);
            let d = Footprint::polygons(vec![poly.clone()]).unwrap().distance(p);
            let pts = poly.rings()[0].clone();
            let brute = (0..n).map(|k| brute_segment_distance(p, pts[k], pts[(k + 1) % n]))
                .fold(f64::INFINITY, f64::min);
            if d == 0.0 {
                // Inside: then a ray from p must cross the boundary an odd number of times,
                // checked independently by the winding of the triangle fan around the centre.
                let wind: f64 = (0..n).map(|k| {
                    let (a, b) = (pts[k] - p, pts[(k + 1) % n] - p);
                    a.perp(&b).atan2(a.dot(&b))
                }).sum();
                prop_assert!((wind.abs() - std::f64::consts::TAU).abs() < 1e-6);
            } else {
                // Sampling overestimates by at most half a sample spacing.
                prop_assert!(d <= brute + 1e-12);
                prop_assert!(brute - d <= 4.0e-3);
            }
        }
    }
}
