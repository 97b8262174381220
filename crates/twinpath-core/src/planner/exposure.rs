//! What a path passes: for each obstacle whose influence it enters, how close it
//! comes, how far it runs inside the influence radius, and its exposure
//! `exposure_i = ∫ danger_i · τ_R(D_i(s)) ds` (`docs/method.md`, "Safety
//! verdicts"): the field's own kernel `τ_R(d) = e^(−d) − e^(−R)` for `d < R`
//! (`src/field/potential.rs`), weighted by the obstacle's danger (its
//! posterior mean; a room's share of it above its prior) instead of the
//! gain. A path's `risk` is the sum over obstacles.
//!
//! **Method.** The path is the polyline through its cells' centres; steps in
//! one direction are merged into straight runs. Along a run `D_i(s)` is the
//! exact distance to the footprint, smooth except at points found here in
//! closed form: where the run enters or leaves the influence radius (the line
//! against each edge's capsule of radius `R`, or against the disc of radius
//! `r + R`), where it crosses the footprint's boundary (`D` reaches 0), and
//! where the nearest point of an edge's line passes one of the edge's ends
//! (`D''` jumps there). Between those points an adaptive 15-point
//! Gauss–Kronrod rule (QUADPACK's QK15, Piessens et al. 1983) integrates the
//! kernel, halving a piece until the Kronrod estimate and the embedded 7-point
//! Gauss one agree to [`TOLERANCE`] per metre, and so do the piece and the sum
//! of its halves; the halving also finds what is left (where the nearest edge
//! of a non-convex polygon, or of a hole, changes: the two rules alone once
//! agreed across such a kink, 7·10⁻⁶ off). `within` is
//! the length of the runs' near intervals and `closest` the distance from
//! each run's segment to the footprint, both in closed form. The tests compare
//! all three with a midpoint sum of 10⁵ points per metre.
//!
//! The rule is written out rather than taken from a crate: `gauss-quad` has
//! Gauss nodes but no Kronrod extension, and so no error estimate to adapt on.

use std::cmp::Ordering;

use nalgebra::Vector2;
use serde::Serialize;

use crate::site::{Footprint, Point, Site};

/// Agreement asked of a piece's Kronrod and Gauss estimates, and of its
/// Kronrod estimate and its two halves' sum, per metre of its length (the
/// kernel is at most 1, so this is relative to its peak).
pub const TOLERANCE: f64 = 1e-10;

/// Most halvings of one piece: 2^-24 of a run is below a micrometre on any
/// site this service accepts.
const MAX_DEPTH: u32 = 24;

/// One obstacle's exposure along a path; names are the HTTP contract's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exposure {
    /// The obstacle's id.
    pub id: String,
    /// Its posterior mean E[p], the weight of its kernel (a room's weight is
    /// its share above its prior, [`crate::site::Obstacle::danger`]).
    pub mean: f64,
    /// Least distance from the path (the robot's centre) to the footprint, metres.
    pub closest: f64,
    /// Length of path inside the influence radius, metres.
    pub within: f64,
    /// `∫ danger · τ_R(D(s)) ds` along the path, metres (weighted).
    pub exposure: f64,
    /// The obstacle's index in its site.
    #[serde(skip)]
    pub obstacle: usize,
}

/// A path's exposures, most exposed first, and their sum.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ExposureReport {
    /// One entry per obstacle of some danger whose influence the path
    /// enters (a room at its prior has none: it is passed, not feared).
    pub exposure: Vec<Exposure>,
    /// `Σ exposure`.
    pub risk: f64,
}

/// The exposure of the polyline `path` to `site`'s obstacles, whose posterior
/// means are `means` and dangers `dangers` (one of each per obstacle, the
/// danger in [0, 1]), under the kernel cut off at `radius` metres.
pub fn report(
    site: &Site,
    means: &[f64],
    dangers: &[f64],
    radius: f64,
    path: &[Point],
) -> ExposureReport {
    assert_eq!(means.len(), site.obstacles().len(), "one mean per obstacle");
    assert_eq!(dangers.len(), means.len(), "one danger per obstacle");
    let runs = runs(path);
    let Some(path_box) = runs.iter().map(|r| r.bbox()).reduce(|a, b| a.union(&b)) else {
        return ExposureReport::default();
    };
    let mut exposure: Vec<Exposure> = site
        .obstacles()
        .iter()
        .enumerate()
        .filter_map(|(i, o)| {
            let reach = o.footprint.bbox().inflate(radius);
            if dangers[i] <= 0.0 || !reach.intersects(&path_box) {
                return None;
            }
            let shape = Shape::of(&o.footprint);
            let along = runs
                .iter()
                .filter(|r| r.bbox().intersects(&reach))
                .map(|r| r.along(&shape, &o.footprint, radius))
                .fold(Along::NONE, Along::then);
            (along.within > 0.0).then(|| Exposure {
                id: o.id.clone(),
                mean: means[i],
                closest: along.closest,
                within: along.within,
                exposure: dangers[i] * along.kernel,
                obstacle: i,
            })
        })
        .collect();
    exposure.sort_by(|a, b| {
        b.exposure
            .total_cmp(&a.exposure)
            .then_with(|| a.id.cmp(&b.id))
    });
    // Rust sums floats from −0.0: an empty report would say `"risk": -0.0`.
    let risk = exposure.iter().map(|e| e.exposure).sum::<f64>() + 0.0;
    ExposureReport { exposure, risk }
}

/// What one or more runs gather about one obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Along {
    closest: f64,
    within: f64,
    /// `∫ τ_R(D(s)) ds`, not yet weighted by the mean.
    kernel: f64,
}

impl Along {
    const NONE: Along = Along {
        closest: f64::INFINITY,
        within: 0.0,
        kernel: 0.0,
    };

    fn then(self, next: Along) -> Along {
        Along {
            closest: self.closest.min(next.closest),
            within: self.within + next.within,
            kernel: self.kernel + next.kernel,
        }
    }
}

/// A footprint as the closed forms need it.
enum Shape {
    Disc { center: Point, radius: f64 },
    Edges(Vec<(Point, Point)>),
}

impl Shape {
    fn of(footprint: &Footprint) -> Shape {
        let ring = |points: &[Point]| {
            (0..points.len())
                .map(|k| (points[k], points[(k + 1) % points.len()]))
                .collect::<Vec<_>>()
        };
        match footprint {
            Footprint::Circle(c) => Shape::Disc {
                center: c.center(),
                radius: c.radius(),
            },
            Footprint::Rectangle(b) => Shape::Edges(ring(&b.corners())),
            Footprint::Polygons(ps) => Shape::Edges(
                ps.iter()
                    .flat_map(|p| p.rings())
                    .flat_map(|r| ring(r.as_slice()))
                    .collect(),
            ),
        }
    }
}

/// A straight piece of the path: `a + s·u`, `0 ≤ s ≤ len`.
#[derive(Debug, Clone, Copy)]
struct Run {
    a: Point,
    b: Point,
    u: Vector2<f64>,
    len: f64,
}

/// Merges the polyline's steps into straight runs, dropping repeated points.
fn runs(path: &[Point]) -> Vec<Run> {
    let steps: Vec<(Point, Point)> = path
        .windows(2)
        .filter(|w| w[0] != w[1])
        .map(|w| (w[0], w[1]))
        .collect();
    let mut out: Vec<Run> = Vec::new();
    for (a, b) in steps {
        let step = b - a;
        match out.last_mut() {
            Some(run) if run.b == a && same_direction(run.u, step) => {
                run.b = b;
                run.len = (b - run.a).norm();
            }
            _ => out.push(Run {
                a,
                b,
                u: step / step.norm(),
                len: step.norm(),
            }),
        }
    }
    out
}

fn same_direction(u: Vector2<f64>, step: Vector2<f64>) -> bool {
    cross(u, step).abs() <= 1e-12 * step.norm() && u.dot(&step) > 0.0
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Parameters `s` of the line `c0 + c1·s ∈ [lo, hi]`, unbounded when the
/// line runs parallel inside.
fn linear(c0: f64, c1: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if c1.abs() < 1e-15 {
        return (lo <= c0 && c0 <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (s1, s2) = ((lo - c0) / c1, (hi - c0) / c1);
    Some((s1.min(s2), s1.max(s2)))
}

fn intersect(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let ((a0, a1), (b0, b1)) = (a?, b?);
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    (lo < hi).then_some((lo, hi))
}

/// Distance from `p` to the segment `a–b`.
fn to_segment(p: Point, a: Point, b: Point) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

impl Run {
    fn at(&self, s: f64) -> Point {
        self.a + self.u * s
    }

    fn bbox(&self) -> crate::site::Aabb {
        crate::site::Aabb {
            min: Point::new(self.a.x.min(self.b.x), self.a.y.min(self.b.y)),
            max: Point::new(self.a.x.max(self.b.x), self.a.y.max(self.b.y)),
        }
    }

    /// Parameters where the run's line is inside the disc (`centre`, `rho`).
    fn disc(&self, center: Point, rho: f64) -> Option<(f64, f64)> {
        let w = center - self.a;
        let t0 = w.dot(&self.u);
        let d2 = w.norm_squared() - t0 * t0;
        let h2 = rho * rho - d2;
        (h2 > 0.0).then(|| (t0 - h2.sqrt(), t0 + h2.sqrt()))
    }

    /// Parameters where the line is within `r` of the edge `p–q`: the
    /// capsule is convex, so the hull of its three parts' intervals.
    fn capsule(&self, p: Point, q: Point, r: f64) -> Option<(f64, f64)> {
        let e = q - p;
        let le = e.norm();
        let ends = [self.disc(p, r), self.disc(q, r)];
        let band = (le > 0.0).then(|| {
            let (eh, ap) = (e / le, self.a - p);
            let n = Vector2::new(-eh.y, eh.x);
            intersect(
                linear(ap.dot(&eh), self.u.dot(&eh), 0.0, le),
                linear(ap.dot(&n), self.u.dot(&n), -r, r),
            )
        });
        ends.into_iter()
            .chain(band)
            .flatten()
            .reduce(|x, y| (x.0.min(y.0), x.1.max(y.1)))
            .and_then(|i| intersect(Some(i), Some((0.0, self.len))))
    }

    /// Where the run crosses the edge `p–q` strictly inside the run.
    fn crossing(&self, p: Point, q: Point) -> Option<f64> {
        let e = q - p;
        let denom = cross(self.u, e);
        if denom.abs() <= 1e-15 * e.norm() {
            return None;
        }
        let w = p - self.a;
        let (s, t) = (cross(w, e) / denom, cross(w, self.u) / denom);
        ((0.0..=1.0).contains(&t) && s > 0.0 && s < self.len).then_some(s)
    }

    /// Where the foot of the perpendicular on the edge's line passes `p` or `q`.
    fn feet(&self, p: Point, q: Point) -> [Option<f64>; 2] {
        let e = q - p;
        let le = e.norm();
        let c1 = self.u.dot(&e) / le.max(f64::MIN_POSITIVE);
        if le == 0.0 || c1.abs() < 1e-15 {
            return [None, None];
        }
        let c0 = (self.a - p).dot(&e) / le;
        [-c0 / c1, (le - c0) / c1].map(|s| (s > 0.0 && s < self.len).then_some(s))
    }

    /// What this run gathers about one obstacle.
    fn along(&self, shape: &Shape, footprint: &Footprint, radius: f64) -> Along {
        let mut near = Vec::new();
        let mut breaks = Vec::new();
        let closest = match shape {
            Shape::Disc { center, radius: r } => {
                near.extend(intersect(
                    self.disc(*center, r + radius),
                    Some((0.0, self.len)),
                ));
                breaks.extend(self.disc(*center, *r).into_iter().flat_map(|(x, y)| [x, y]));
                (to_segment(*center, self.a, self.b) - r).max(0.0)
            }
            Shape::Edges(edges) => {
                let crossings: Vec<f64> = edges
                    .iter()
                    .filter_map(|&(p, q)| self.crossing(p, q))
                    .collect();
                near.extend(
                    edges
                        .iter()
                        .filter_map(|&(p, q)| self.capsule(p, q, radius)),
                );
                near.extend(self.interiors(footprint, &crossings));
                breaks.extend(edges.iter().flat_map(|&(p, q)| self.feet(p, q)).flatten());
                let touches = !crossings.is_empty() || footprint.distance(self.a) == 0.0;
                breaks.extend(crossings);
                if touches {
                    0.0
                } else {
                    edges
                        .iter()
                        .map(|&(p, q)| self.edge_distance(p, q))
                        .fold(f64::INFINITY, f64::min)
                }
            }
        };
        if closest >= radius {
            return Along::NONE;
        }
        let near = merged(near);
        breaks.retain(|s| s.is_finite());
        breaks.sort_by(f64::total_cmp);
        let cutoff = (-radius).exp();
        let kernel = |s: f64| ((-footprint.distance(self.at(s))).exp() - cutoff).max(0.0);
        let mut total = 0.0;
        for &(lo, hi) in &near {
            let inner = breaks.iter().copied().filter(|s| *s > lo && *s < hi);
            let points: Vec<f64> = std::iter::once(lo)
                .chain(inner)
                .chain(std::iter::once(hi))
                .collect();
            total += points
                .windows(2)
                .map(|w| adaptive(&kernel, w[0], w[1]))
                .sum::<f64>();
        }
        Along {
            closest,
            within: near.iter().map(|(lo, hi)| hi - lo).sum(),
            kernel: total,
        }
    }

    /// The stretches of the run inside the footprint, between its crossings.
    fn interiors(&self, footprint: &Footprint, crossings: &[f64]) -> Vec<(f64, f64)> {
        let mut cuts: Vec<f64> = crossings.to_vec();
        cuts.push(0.0);
        cuts.push(self.len);
        cuts.sort_by(f64::total_cmp);
        cuts.windows(2)
            .filter(|w| w[1] > w[0] && footprint.distance(self.at(0.5 * (w[0] + w[1]))) == 0.0)
            .map(|w| (w[0], w[1]))
            .collect()
    }

    /// Distance between the run's segment and the edge `p–q`, which do not cross.
    fn edge_distance(&self, p: Point, q: Point) -> f64 {
        [
            to_segment(self.a, p, q),
            to_segment(self.b, p, q),
            to_segment(p, self.a, self.b),
            to_segment(q, self.a, self.b),
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
    }
}

/// Intervals merged where they overlap or touch, in order.
fn merged(mut intervals: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    intervals.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(Ordering::Equal));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(intervals.len());
    for (lo, hi) in intervals {
        match out.last_mut() {
            Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
            _ => out.push((lo, hi)),
        }
    }
    out
}

/// `∫ f` over `[lo, hi]`: QK15 on the whole, halved until its Kronrod and
/// Gauss estimates agree *and* its two halves sum to what it gave. The
/// rules of one piece can agree by chance across one of the kernel's kinks
/// (where the nearest edge changes, which no break marks); a piece and its
/// halves hardly ever do.
fn adaptive(f: &impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    halves(f, lo, hi, qk15(f, lo, hi), 0)
}

fn halves(f: &impl Fn(f64) -> f64, lo: f64, hi: f64, whole: (f64, f64), depth: u32) -> f64 {
    let mid = 0.5 * (lo + hi);
    let (left, right) = (qk15(f, lo, mid), qk15(f, mid, hi));
    let tolerance = TOLERANCE * (hi - lo);
    let (kronrod, gauss) = whole;
    let agree =
        (kronrod - gauss).abs() <= tolerance && (left.0 + right.0 - kronrod).abs() <= tolerance;
    if agree || depth == MAX_DEPTH {
        return left.0 + right.0;
    }
    halves(f, lo, mid, left, depth + 1) + halves(f, mid, hi, right, depth + 1)
}

/// QUADPACK's 15-point Kronrod abscissae on [−1, 1] (the positive half).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Their Kronrod weights.
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
/// The 7-point Gauss weights of the odd abscissae `XGK[1], XGK[3], XGK[5], XGK[7]`.
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The 15-point Kronrod and embedded 7-point Gauss estimates of `∫ f` on `[lo, hi]`.
fn qk15(f: &impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let (centre, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let mid = f(centre);
    let (mut kronrod, mut gauss) = (mid * WGK[7], mid * WG[3]);
    for k in 0..7 {
        let dx = half * XGK[k];
        let pair = f(centre - dx) + f(centre + dx);
        kronrod += WGK[k] * pair;
        if k % 2 == 1 {
            gauss += WG[k / 2] * pair;
        }
    }
    (kronrod * half, gauss * half)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::native;
    use crate::site::SiteLimits;
    use proptest::prelude::*;
    use serde_json::json;

    fn site(obstacles: serde_json::Value) -> Site {
        let v = json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [10, 8]}, "obstacles": obstacles});
        native::parse(&v.to_string(), &SiteLimits::default()).unwrap()
    }

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn a_run_beside_a_long_wall_has_the_closed_form() {
        // 2 m along a wall edge at 0.3 m, well inside its length: D = 0.3 throughout.
        let s = site(json!([{"id": "w", "family": "Walls", "kind": "zone",
            "footprint": {"type": "Rectangle", "center": [5, 4], "size": [8, 0.2]}}]));
        let r = report(
            &s,
            &[0.8],
            &[0.8],
            0.6,
            &[p(4.0, 4.4), p(5.0, 4.4), p(6.0, 4.4)],
        );
        let e = &r.exposure[0];
        let want = 0.8 * 2.0 * ((-0.3f64).exp() - (-0.6f64).exp());
        assert!(
            (e.exposure - want).abs() < 1e-12,
            "{} vs {want}",
            e.exposure
        );
        assert!((e.closest - 0.3).abs() < 1e-12 && (e.within - 2.0).abs() < 1e-12);
        assert_eq!((r.risk, e.id.as_str(), e.mean), (e.exposure, "w", 0.8));
    }

    #[test]
    fn far_obstacles_are_left_out_and_entries_come_most_exposed_first() {
        let s = site(json!([
            {"id": "far", "family": "F", "footprint": {"type": "Circle", "center": [9, 7], "radius": 0.2}},
            {"id": "calm", "family": "F", "footprint": {"type": "Circle", "center": [3, 1.3], "radius": 0.2}},
            {"id": "busy", "family": "F", "footprint": {"type": "Circle", "center": [6, 1.3], "radius": 0.2}}
        ]));
        let r = report(
            &s,
            &[0.9, 0.2, 0.9],
            &[0.9, 0.2, 0.9],
            0.6,
            &[p(1.0, 1.0), p(8.0, 1.0)],
        );
        let ids: Vec<&str> = r.exposure.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["busy", "calm"]);
        assert!((r.risk - r.exposure.iter().map(|e| e.exposure).sum::<f64>()).abs() < 1e-15);
        let none = report(&s, &[0.5; 3], &[0.5; 3], 0.6, &[p(1.0, 1.0)]);
        assert_eq!(none, ExposureReport::default());
        // `-0.0 == 0.0`, but JSON would write the sign.
        assert!(none.risk.is_sign_positive(), "{}", none.risk);
    }

    #[test]
    fn collinear_steps_merge_into_one_run() {
        let path = [
            p(0.0, 0.0),
            p(0.1, 0.0),
            p(0.2, 0.0),
            p(0.3, 0.1),
            p(0.3, 0.1),
        ];
        let r = runs(&path);
        assert_eq!(r.len(), 2);
        assert!((r[0].len - 0.2).abs() < 1e-15 && (r[1].len - 2f64.sqrt() * 0.1).abs() < 1e-15);
    }

    /// A footprint of each kind: rotated rectangles, circles, convex and
    /// non-convex polygons (one with a hole).
    fn shape(kind: u8, cx: f64, cy: f64, a: f64, b: f64, angle: f64) -> serde_json::Value {
        match kind % 4 {
            0 => {
                json!({"type": "Rectangle", "center": [cx, cy], "size": [a, b], "angle_deg": angle})
            }
            1 => json!({"type": "Circle", "center": [cx, cy], "radius": a / 2.0}),
            2 => {
                json!({"type": "Polygon", "coordinates": [[[cx, cy], [cx + a, cy], [cx + a, cy + b],
                [cx + a / 2.0, cy + b / 3.0], [cx, cy + b]]]})
            }
            _ => json!({"type": "Polygon", "coordinates": [
                [[cx, cy], [cx + a + 0.6, cy], [cx + a + 0.6, cy + b + 0.6], [cx, cy + b + 0.6]],
                [[cx + 0.2, cy + 0.2], [cx + a + 0.4, cy + 0.2], [cx + a + 0.4, cy + b + 0.4], [cx + 0.2, cy + b + 0.4]]]}),
        }
    }

    /// The midpoint sums of `n` points per metre: within, kernel integral,
    /// and the least distance sampled.
    fn brute(fp: &Footprint, path: &[Point], radius: f64, n: f64) -> (f64, f64, f64) {
        let (mut within, mut kernel, mut closest) = (0.0, 0.0, f64::INFINITY);
        for w in path.windows(2) {
            let len = (w[1] - w[0]).norm();
            let k = (len * n).ceil().max(1.0) as usize;
            let h = len / k as f64;
            for j in 0..=k {
                let t = j as f64 / k as f64;
                closest = closest.min(fp.distance(w[0] + (w[1] - w[0]) * t));
            }
            for j in 0..k {
                let x = w[0] + (w[1] - w[0]) * ((j as f64 + 0.5) / k as f64);
                let d = fp.distance(x);
                if d < radius {
                    within += h;
                    kernel += h * ((-d).exp() - (-radius).exp());
                }
            }
        }
        (within, kernel, closest)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn exposure_matches_a_fine_numerical_integral(
            kind in 0u8..4, cx in 1.0..5.0f64, cy in 1.0..3.0f64, a in 0.2..4.0f64, b in 0.2..4.0f64,
            angle in 0.0..180.0f64, radius in 0.1..3.0f64, mean in 0.01..1.0f64,
            points in proptest::collection::vec((0.5..9.5f64, 0.5..7.5f64), 2..6),
        ) {
            let s = site(json!([{"id": "o", "family": "F", "kind": "zone", "footprint": shape(kind, cx, cy, a, b, angle)}]));
            let path: Vec<Point> = points.iter().map(|&(x, y)| p(x, y)).collect();
            let r = report(&s, &[mean], &[mean], radius, &path);
            let n = 1e5;
            let (within, kernel, sampled) = brute(&s.obstacles()[0].footprint, &path, radius, n);
            let length: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            match r.exposure.first() {
                None => prop_assert!(within <= 4.0 / n * path.len() as f64, "missed {within} m within"),
                Some(e) => {
                    // Each crossing of the radius costs the midpoint sum up to one step.
                    prop_assert!((e.within - within).abs() <= 16.0 * path.len() as f64 / n, "within {} vs {within}", e.within);
                    prop_assert!((e.exposure - mean * kernel).abs() <= 1e-7 * length.max(1.0), "exposure {} vs {}", e.exposure, mean * kernel);
                    prop_assert!(e.closest <= sampled + 1e-12 && sampled - e.closest <= 1.0 / n, "closest {} vs {sampled}", e.closest);
                }
            }
        }
    }
}
