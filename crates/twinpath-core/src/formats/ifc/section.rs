//! Mesh sectioning: the plan of a solid's part inside a horizontal slab
//! `lo ≤ z ≤ hi`, as a footprint the site's polygon rules accept.
//!
//! The plan is the projection of the mesh's non-vertical faces clipped to
//! the slab (Sutherland–Hodgman) together with its horizontal cross-sections
//! at the slab's limits. Projecting faces alone loses walls, whose faces are
//! vertical; a full-height projection closes every doorway under its lintel.

use std::collections::{HashMap, HashSet};

use geo::{Area, Contains, Coord, LineString, MultiPolygon, Polygon as GeoPolygon, Simplify};

use crate::site::footprint::{Footprint, FootprintError, Polygon};

/// Sutherland–Hodgman clip of a polygon to `z ≥ at` (`above`) or `z ≤ at`.
fn clip(poly: &[[f64; 3]], at: f64, above: bool) -> Vec<[f64; 3]> {
    let inside = |p: &[f64; 3]| if above { p[2] >= at } else { p[2] <= at };
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if inside(&a) {
            out.push(a);
        }
        if inside(&a) != inside(&b) {
            let t = (at - a[2]) / (b[2] - a[2]);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), at]);
        }
    }
    out
}

/// Whether a triangle is (nearly) vertical: it projects to a sliver, which
/// the cross-sections already cover, and slivers make polygon unions fragile.
fn steep(t: &[[f64; 3]]) -> bool {
    let (u, v) = (
        [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]],
        [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]],
    );
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    len == 0.0 || n[2].abs() < 1e-3 * len
}

fn ring(points: &[[f64; 2]]) -> GeoPolygon<f64> {
    let coords: Vec<Coord<f64>> = points.iter().map(|p| Coord { x: p[0], y: p[1] }).collect();
    GeoPolygon::new(LineString::from(coords), vec![])
}

/// The plan of the mesh's part inside `band`.
pub fn section(vertices: &[[f64; 3]], indices: &[u32], band: [f64; 2]) -> MultiPolygon<f64> {
    let mut pieces: Vec<GeoPolygon<f64>> = Vec::new();
    for t in indices.chunks_exact(3) {
        let tri: Vec<[f64; 3]> = t.iter().map(|i| vertices[*i as usize]).collect();
        let (zmin, zmax) = tri
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[2]), hi.max(v[2]))
            });
        if zmax < band[0] || zmin > band[1] || steep(&tri) {
            continue;
        }
        let clipped = clip(&clip(&tri, band[0], true), band[1], false);
        if clipped.len() < 3 {
            continue;
        }
        let flat: Vec<[f64; 2]> = clipped.iter().map(|p| [p[0], p[1]]).collect();
        let p = ring(&flat);
        if p.unsigned_area() > 1e-10 {
            pieces.push(p);
        }
    }
    for z in [band[0] + 1e-5, band[1] - 1e-5] {
        pieces.extend(cross_section(vertices, indices, z));
    }
    if pieces.is_empty() {
        return MultiPolygon::new(vec![]);
    }
    union_all(&pieces)
}

/// The union of `pieces`, in one overlay pass (i_overlay, through
/// `geo::unary_union`). Every ring is oriented first (exteriors
/// counter-clockwise, holes clockwise): the pass fills by the sign of the
/// winding number, picked from the first ring, so projected faces of both
/// windings (a solid's top and bottom) would otherwise cancel where they
/// overlap, and a union came out empty. One pass instead of a balanced tree
/// of pairwise unions is what keeps a model of thousands of hollow members
/// within its second (`docs/performance.md`, "IFC import").
pub fn union_all(pieces: &[GeoPolygon<f64>]) -> MultiPolygon<f64> {
    use geo::orient::{Direction, Orient};
    match pieces {
        [] => MultiPolygon::new(vec![]),
        [one] => MultiPolygon::new(vec![one.orient(Direction::Default)]),
        _ => {
            let oriented: Vec<GeoPolygon<f64>> = pieces
                .iter()
                .map(|p| p.orient(Direction::Default))
                .collect();
            geo::unary_union(&oriented)
        }
    }
}

/// The regions a horizontal plane at `z` cuts from the mesh: its triangles'
/// segments chained into loops, filled.
fn cross_section(vertices: &[[f64; 3]], indices: &[u32], z: f64) -> Vec<GeoPolygon<f64>> {
    // Meshes repeat a vertex per face, so segment ends are matched by
    // position (to a micrometre), each computed from its edge's ends in a
    // fixed order so that coincident edges give the same point.
    type Key = (i64, i64);
    let point = |a: [f64; 3], b: [f64; 3]| {
        let (p, q) = if (a[0], a[1], a[2]) <= (b[0], b[1], b[2]) {
            (a, b)
        } else {
            (b, a)
        };
        let t = (z - p[2]) / (q[2] - p[2]);
        [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]
    };
    let key = |p: [f64; 2]| -> Key { ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64) };
    let mut next: HashMap<Key, Vec<Key>> = HashMap::new();
    let mut at: HashMap<Key, [f64; 2]> = HashMap::new();
    for t in indices.chunks_exact(3) {
        let v = [
            vertices[t[0] as usize],
            vertices[t[1] as usize],
            vertices[t[2] as usize],
        ];
        let ends: Vec<[f64; 2]> = [(0, 1), (1, 2), (2, 0)]
            .into_iter()
            .filter(|(i, j)| (v[*i][2] < z) != (v[*j][2] < z))
            .map(|(i, j)| point(v[i], v[j]))
            .collect();
        if let [p, q] = ends[..] {
            let (kp, kq) = (key(p), key(q));
            if kp == kq {
                continue;
            }
            at.entry(kp).or_insert(p);
            at.entry(kq).or_insert(q);
            next.entry(kp).or_default().push(kq);
            next.entry(kq).or_default().push(kp);
        }
    }
    let mut visited: HashSet<Key> = HashSet::new();
    let mut loops = Vec::new();
    let mut starts: Vec<Key> = next.keys().copied().collect();
    starts.sort_unstable();
    for start in starts {
        if visited.contains(&start) {
            continue;
        }
        let mut points = Vec::new();
        let mut cur = start;
        loop {
            visited.insert(cur);
            points.push(at[&cur]);
            match next[&cur].iter().find(|n| !visited.contains(*n)) {
                Some(n) => cur = *n,
                None => break,
            }
        }
        if points.len() >= 3 {
            loops.push(ring(&points));
        }
    }
    // Loops are filled and merged: meshes repeat faces (coincident faces
    // around cut openings), under which an even-odd fill would cancel solid
    // regions. A hole inside one element's section is filled, which errs on
    // the side of blocking.
    loops.retain(|l| l.unsigned_area() > 1e-10);
    union_all(&loops).0
}

/// Ramer–Douglas–Peucker tolerance for a section's rings, metres: 0.1 mm,
/// 500 times below the default grid cell.
const SPIKE: f64 = 1e-4;

/// A footprint of the plan's polygons.
///
/// Unions of meshes touch themselves: a ring may pass one vertex twice (a
/// stair's treads meeting at a corner), which the site's polygon rules
/// refuse. Such rings are split there into simple loops, each loop of an
/// exterior its own polygon; a hole that still breaks the rules is filled,
/// which errs on the side of blocking. First, spikes of f32 mesh noise
/// (micrometres tall, folding a ring across itself) are simplified away at
/// [`SPIKE`], far below any grid cell.
pub fn footprint(plan: &MultiPolygon<f64>) -> Result<Footprint, FootprintError> {
    let plan = plan.simplify(SPIKE);
    let mut polygons = Vec::new();
    for p in plan.0.iter().filter(|p| p.unsigned_area() > 1e-8) {
        let holes: Vec<Vec<[f64; 2]>> = p.interiors().iter().flat_map(simple_loops).collect();
        for exterior in simple_loops(p.exterior()) {
            let outline = ring(&exterior);
            let mut rings = vec![exterior];
            rings.extend(
                holes
                    .iter()
                    .filter(|h| {
                        outline.contains(&Coord {
                            x: h[0][0],
                            y: h[0][1],
                        })
                    })
                    .cloned(),
            );
            match Polygon::new(&rings) {
                Ok(polygon) => polygons.push(polygon),
                Err(_) if rings.len() > 1 => polygons.push(Polygon::new(&rings[..1])?),
                Err(e) => return Err(e),
            }
        }
    }
    Footprint::polygons(polygons)
}

/// A closed ring split at the vertices it passes more than once into simple
/// loops of positive area (a loop of fewer than three vertices is a spike,
/// dropped).
fn simple_loops(closed: &LineString<f64>) -> Vec<Vec<[f64; 2]>> {
    let mut coords: Vec<[f64; 2]> = closed.coords().map(|c| [c.x, c.y]).collect();
    if coords.len() > 1 && coords.first() == coords.last() {
        coords.pop();
    }
    let key = |p: &[f64; 2]| (p[0].to_bits(), p[1].to_bits());
    let mut loops = Vec::new();
    let mut stack: Vec<[f64; 2]> = Vec::with_capacity(coords.len());
    let mut seen: HashMap<(u64, u64), usize> = HashMap::new();
    for p in coords {
        if let Some(&at) = seen.get(&key(&p)) {
            // The stack from `at` is a closed loop; `p` stays as its start.
            let closed: Vec<[f64; 2]> = stack.drain(at + 1..).collect();
            for q in &closed {
                seen.remove(&key(q));
            }
            let mut l = vec![stack[at]];
            l.extend(closed);
            loops.push(l);
        } else {
            seen.insert(key(&p), stack.len());
            stack.push(p);
        }
    }
    loops.push(stack);
    loops.retain(|l| l.len() >= 3 && ring(l).unsigned_area() > 1e-10);
    loops
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(points: &[[f64; 2]]) -> LineString<f64> {
        ring(points).exterior().clone()
    }

    #[test]
    fn a_ring_touching_itself_splits_into_simple_loops() {
        // Two unit squares meeting at (1, 1), walked as one figure-eight.
        let points = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [1.0, 1.0],
            [0.0, 1.0],
        ];
        assert!(
            Polygon::new(&[points.to_vec()]).is_err(),
            "the site refuses it"
        );
        let eight = closed(&points);
        let loops = simple_loops(&eight);
        assert_eq!(loops.len(), 2, "{loops:?}");
        for l in &loops {
            assert!((ring(l).unsigned_area() - 1.0).abs() < 1e-12, "{l:?}");
        }
        let plan = MultiPolygon(vec![GeoPolygon::new(eight, vec![])]);
        let Footprint::Polygons(parts) = footprint(&plan).unwrap() else {
            panic!("polygons expected");
        };
        assert_eq!(parts.len(), 2);
    }

    #[test]
    fn micrometre_spikes_are_cleaned_and_holes_kept() {
        // A 2 m square with a 10 µm spike folding back across its bottom edge,
        // as f32 mesh noise leaves them, around a 1 m hole.
        let points = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.000_001, 0.000_01],
            [0.999_999, 0.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(
            Polygon::new(&[points.to_vec()]).is_err(),
            "the site refuses it"
        );
        let outer = closed(&points);
        let hole = closed(&[[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]);
        let plan = MultiPolygon(vec![GeoPolygon::new(outer, vec![hole])]);
        let Footprint::Polygons(parts) = footprint(&plan).unwrap() else {
            panic!("polygons expected");
        };
        assert_eq!(parts.len(), 1);
        assert!((parts[0].area() - 3.0).abs() < 1e-9, "{}", parts[0].area());
    }
}
