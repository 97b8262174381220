//! The truncated potential field `F = Σ λ_i · τ_R(D_i)` on the grid, built in
//! parallel row bands and updated incrementally when gains change.
//!
//! Each term is shifted so it falls continuously to zero at the influence radius:
//! `τ_R(d) = exp(−d) − exp(−R)` for `d < R`, else 0. Then for every cell
//! `0 ≤ Σ λ_i exp(−D_i) − F ≤ Σ λ_i exp(−R)` ([`PotentialField::truncation_bound`]):
//! inside the radius a term is low by exactly `λ_i e^{−R}`, outside it the whole
//! term is below that. A hard cut-off would have the same bound but a step at
//! the radius, which paths would learn to hug.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

use rayon::prelude::*;
use thiserror::Error;

use crate::grid::{Grid, RasterDistance, RowSpan};
use crate::site::{Footprint, Site};
use crate::stop::{Stop, Stopped};

/// Influence radius when a session names none, metres (see `docs/method.md`, "Defaults and calibration").
pub const DEFAULT_INFLUENCE_RADIUS: f64 = 0.6;
/// Largest influence radius, metres: beyond it a term is below e^(−10) ≈ 4.5e-5
/// of its gain, and every field build and gain change would cost the radius squared.
pub const MAX_INFLUENCE_RADIUS: f64 = 10.0;

/// The influence radius was not in (0, [`MAX_INFLUENCE_RADIUS`]].
#[derive(Debug, Clone, PartialEq, Error)]
#[error("influence_radius must be a number in (0, 10] metres, got {0}")]
pub struct InfluenceRadiusError(pub f64);

/// Distance beyond which an obstacle's repulsive term is cut off; finite, > 0.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, serde::Serialize)]
pub struct InfluenceRadius(f64);

impl InfluenceRadius {
    /// Parses a radius.
    pub fn new(metres: f64) -> Result<Self, InfluenceRadiusError> {
        if metres.is_finite() && metres > 0.0 && metres <= MAX_INFLUENCE_RADIUS {
            Ok(InfluenceRadius(metres))
        } else {
            Err(InfluenceRadiusError(metres))
        }
    }

    /// The radius, metres.
    pub fn get(self) -> f64 {
        self.0
    }
}

crate::param::range_checked!(InfluenceRadius, InfluenceRadius::new);

impl Default for InfluenceRadius {
    fn default() -> Self {
        InfluenceRadius(DEFAULT_INFLUENCE_RADIUS)
    }
}

/// The potential and the clearance of a site's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct PotentialField {
    radius: f64,
    cutoff: f64,
    gains: Vec<f64>,
    potential: Vec<f64>,
    /// Distance to the nearest footprint that counts in clearance where it
    /// is below the radius.
    clearance: Vec<f32>,
    kernels: Kernels,
    /// Distances to the base map's own occupied cells; they never change
    /// with the gains, so clones of the field share them.
    raster: Option<Arc<RasterDistance>>,
}

/// Cells of `τ_R(D_i)` the field keeps per twin, about 64 MiB: beyond it a
/// gain change computes its distances again.
pub const KEPT_KERNEL_CELLS: usize = 1 << 23;

/// `τ_R(D_i)` along the row spans of obstacles whose gain has changed (the
/// ones that age change it at every request), so that the next change is one
/// multiply-add a cell instead of a distance and an exponential. Adding
/// `Δλ · τ` from here is bit for bit what [`deposit`] adds. At most
/// [`KEPT_KERNEL_CELLS`] cells; shared between clones of a field.
#[derive(Clone, Default)]
struct Kernels {
    by_obstacle: HashMap<usize, Kept>,
    cells: usize,
}

/// One obstacle's kept kernel: `τ` along its spans, the spans themselves
/// (flat start, length), so a change walks them without working out the
/// rows again, and how many of its cells `τ` reaches (what a change touches).
#[derive(Clone)]
struct Kept {
    taus: Arc<[f64]>,
    spans: Arc<[(usize, usize)]>,
    touched: usize,
}

impl std::fmt::Debug for Kernels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Kernels({} obstacles, {} cells)",
            self.by_obstacle.len(),
            self.cells
        )
    }
}

impl PartialEq for Kernels {
    /// A cache: equal fields are equal whatever each has kept.
    fn eq(&self, _: &Kernels) -> bool {
        true
    }
}

/// One obstacle's contribution: `gain · τ_R(D)` over its footprint's distance.
struct Kernel<'a> {
    footprint: &'a Footprint,
    radius: f64,
    cutoff: f64,
    gain: f64,
}

/// Adds `gain · τ_R(D)` along one row span and, when given, lowers the
/// clearance to `D` where `D < R`; returns the cells within the radius.
///
/// The exponential is most of the field's cost. Written branch-free
/// ([`exp_neg`]) the loop vectorises; compiled again for AVX2 and chosen at run
/// time, it runs 1.5× faster than the portable SSE2 build on this machine,
/// while the binary still runs on any x86-64.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn deposit(
    k: &Kernel<'_>,
    span: &RowSpan,
    pot: &mut [f64],
    clearance: Option<&mut [f32]>,
    buf: &mut Vec<f64>,
) -> usize {
    let ds = span.distances(k.footprint, buf);
    let (r, cutoff, gain) = (k.radius, k.cutoff, k.gain);
    for (p, &d) in pot.iter_mut().zip(ds.iter()) {
        // Clamped: at d just below R rounding could make the term -1e-16.
        let t = (exp_neg(d) - cutoff).max(0.0);
        *p += if d < r { gain * t } else { 0.0 };
    }
    if let Some(clr) = clearance {
        for (c, &d) in clr.iter_mut().zip(ds.iter()) {
            if d < r {
                *c = c.min(d as f32);
            }
        }
    }
    ds.iter().filter(|d| **d < r).count()
}

/// `cells[k] += delta · taus[k]`: what [`deposit`] adds with gain `delta`,
/// given its `τ` (a product with 0 beyond the radius adds nothing).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn add_scaled(cells: &mut [f64], taus: &[f64], delta: f64) {
    for (p, &t) in cells.iter_mut().zip(taus) {
        *p += delta * t;
    }
}

/// `e^(−d)` for `d ≥ 0`, to within 2 ulp of `f64::exp` (tested), 0-ish garbage
/// never: beyond `d = 700` the result is `e^(−700)`, a value the callers cut off.
///
/// Cody–Waite reduction `e^(−d) = 2^k · e^x` with `k = round(−d·log2 e)` and
/// `|x| ≤ ln2/2`, then a degree-13 Taylor polynomial (remainder < 1e-17). The
/// rounding adds `1.5·2^52`, which leaves `k` in the low mantissa bits, so the
/// scale `2^k` is assembled with integer adds and shifts.
#[inline(always)]
pub fn exp_neg(d: f64) -> f64 {
    const SHIFTER: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const LN2_HI: f64 = 0.693_145_751_953_125;
    const LN2_LO: f64 = 1.428_606_820_309_417_2e-6;
    let d = d.min(700.0);
    let shifted = -d * std::f64::consts::LOG2_E + SHIFTER;
    let k = shifted - SHIFTER;
    let x = (-d - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * x + c;
    }
    let k_bits = shifted.to_bits().wrapping_sub(SHIFTER.to_bits());
    p * f64::from_bits(k_bits.wrapping_add(1023) << 52)
}

/// Rows per parallel band: enough work per task to hide scheduling, enough bands
/// to balance two to sixteen threads.
const BAND_ROWS: usize = 16;

impl PotentialField {
    /// Builds the field for `gains[i]` = λ_i of `site.obstacles()[i]`; every gain
    /// must be finite and ≥ 0 and there must be one per obstacle. The site's
    /// base map adds no potential, only distances ([`PotentialField::raster`]).
    pub fn build(grid: &Grid, site: &Site, gains: &[f64], radius: InfluenceRadius) -> Self {
        Self::build_until(grid, site, gains, radius, &Stop::never()).expect("never stopped")
    }

    /// [`PotentialField::build`], given up with [`Stopped`] once `stop` is
    /// raised: looked at before each obstacle of each band of rows.
    pub fn build_until(
        grid: &Grid,
        site: &Site,
        gains: &[f64],
        radius: InfluenceRadius,
        stop: &Stop,
    ) -> Result<Self, Stopped> {
        assert_eq!(gains.len(), site.obstacles().len(), "one gain per obstacle");
        let r = radius.get();
        let cutoff = exp_neg(r);
        let mut potential = vec![0.0; grid.len()];
        let mut clearance = vec![f32::INFINITY; grid.len()];
        let near: Vec<Range<usize>> = site
            .obstacles()
            .iter()
            .map(|o| grid.rows_near(&o.footprint, r))
            .collect();
        let band = BAND_ROWS * grid.width();
        potential
            .par_chunks_mut(band)
            .zip(clearance.par_chunks_mut(band))
            .enumerate()
            .for_each_init(Vec::new, |buf, (b, (pot, clr))| {
                let rows = b * BAND_ROWS..(b * BAND_ROWS + BAND_ROWS).min(grid.height());
                let base = rows.start * grid.width();
                for (i, o) in site.obstacles().iter().enumerate() {
                    if near[i].start >= rows.end || near[i].end <= rows.start {
                        continue;
                    }
                    if stop.is_raised() {
                        return;
                    }
                    let kernel = Kernel {
                        footprint: &o.footprint,
                        radius: r,
                        cutoff,
                        gain: gains[i],
                    };
                    for span in grid.spans_near(&o.footprint, r, rows.clone()) {
                        let cells = span.start - base..span.start - base + span.len;
                        let near = if o.has_clearance() {
                            Some(&mut clr[cells.clone()])
                        } else {
                            None
                        };
                        deposit(&kernel, &span, &mut pot[cells], near, buf);
                    }
                }
            });
        stop.check()?;
        Ok(PotentialField {
            radius: r,
            cutoff,
            gains: gains.to_vec(),
            potential,
            clearance,
            kernels: Kernels::default(),
            raster: RasterDistance::of(grid, site).map(Arc::new),
        })
    }

    /// Changes obstacle `i`'s gain, touching only the cells within the radius of
    /// its footprint: `F += (λ_new − λ_old) · τ_R(D_i)`. Returns the cells touched.
    pub fn set_gain(&mut self, grid: &Grid, site: &Site, i: usize, gain: f64) -> usize {
        let delta = gain - self.gains[i];
        self.gains[i] = gain;
        if delta == 0.0 {
            return 0;
        }
        let kept = match self.kernels.by_obstacle.get(&i) {
            Some(kept) => kept.clone(),
            None => self.keep_kernel(grid, site, i),
        };
        let mut at = 0;
        for &(start, len) in kept.spans.iter() {
            let cells = &mut self.potential[start..start + len];
            add_scaled(cells, &kept.taus[at..at + len], delta);
            at += len;
        }
        kept.touched
    }

    /// `τ_R(D_i)` along obstacle `i`'s spans (0 at and beyond the radius),
    /// kept for the next change while [`KEPT_KERNEL_CELLS`] allows.
    fn keep_kernel(&mut self, grid: &Grid, site: &Site, i: usize) -> Kept {
        let footprint = &site.obstacles()[i].footprint;
        let kernel = Kernel {
            footprint,
            radius: self.radius,
            cutoff: self.cutoff,
            gain: 1.0,
        };
        let (mut taus, mut buf, mut spans) = (Vec::new(), Vec::new(), Vec::new());
        for span in grid.spans_near(footprint, self.radius, 0..grid.height()) {
            let at = taus.len();
            taus.resize(at + span.len, 0.0);
            deposit(&kernel, &span, &mut taus[at..], None, &mut buf);
            spans.push((span.start, span.len));
        }
        let kept = Kept {
            touched: taus.iter().filter(|&&t| t > 0.0).count(),
            taus: taus.into(),
            spans: spans.into(),
        };
        if self.kernels.cells + kept.taus.len() <= KEPT_KERNEL_CELLS {
            self.kernels.cells += kept.taus.len();
            self.kernels.by_obstacle.insert(i, kept.clone());
        }
        kept
    }

    /// The cells [`PotentialField::set_gain`] visits for obstacle `i`: what
    /// a change of its gain costs.
    pub fn gain_change_cells(&self, grid: &Grid, site: &Site, i: usize) -> usize {
        let footprint = &site.obstacles()[i].footprint;
        grid.spans_near(footprint, self.radius, 0..grid.height())
            .map(|span| span.len)
            .sum()
    }

    /// `F` per cell, flat like the grid.
    pub fn potential(&self) -> &[f64] {
        &self.potential
    }

    /// Current gains λ_i.
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }

    /// The influence radius, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Largest amount by which a cell's `F` falls short of the untruncated sum.
    pub fn truncation_bound(&self) -> f64 {
        self.gains.iter().sum::<f64>() * self.cutoff
    }

    /// The distances to the site's base map, counted in the clearance and
    /// read by [`crate::grid::Occupancy::rasterise`]; `None` without a base
    /// map of its own (see [`RasterDistance::of`]).
    pub fn raster(&self) -> Option<&RasterDistance> {
        self.raster.as_deref()
    }

    /// Distance from cell `index`'s centre to the base map's nearest own
    /// occupied cell's centre; +∞ without one.
    fn raster_clearance(&self, index: usize) -> f64 {
        self.raster
            .as_ref()
            .map_or(f64::INFINITY, |r| r.metres(index))
    }

    /// [`PotentialField::clearance`] of cell `index` when it is below the
    /// radius (footprint distances stored in `f32`, so to about 1e-7
    /// relative).
    pub fn near_clearance(&self, index: usize) -> Option<f64> {
        let c = f64::from(self.clearance[index]).min(self.raster_clearance(index));
        (c < self.radius).then_some(c)
    }

    /// Distance from cell `index`'s centre to the nearest footprint of any
    /// obstacle, solid or zone, that counts in clearance (all but rooms,
    /// [`crate::site::Obstacle::has_clearance`]), or to the centre of the
    /// nearest occupied base-map cell that no solid covers, whichever is
    /// nearer; +∞ on a site with neither.
    pub fn clearance(&self, grid: &Grid, site: &Site, index: usize) -> f64 {
        self.near_clearance(index).unwrap_or_else(|| {
            let p = grid.center(index);
            site.obstacles()
                .iter()
                .filter(|o| o.has_clearance())
                .map(|o| o.footprint.distance(p))
                .fold(self.raster_clearance(index), f64::min)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::native;
    use crate::site::SiteLimits;
    use proptest::prelude::*;
    use serde_json::json;

    fn random_site(seed: u64, n: usize) -> Site {
        let mut rng = crate::scenario::Xorshift::new(seed);
        let mut next = move || rng.unit();
        let obstacles: Vec<_> = (0..n)
            .map(|i| {
                let fp = match i % 3 {
                    0 => json!({"type": "Rectangle", "center": [next() * 10.0, next() * 8.0],
                                "size": [0.1 + next(), 0.1 + next()], "angle_deg": next() * 90.0}),
                    1 => json!({"type": "Circle", "center": [next() * 10.0, next() * 8.0], "radius": 0.05 + next() * 0.5}),
                    _ => {
                        let (cx, cy) = (next() * 10.0, next() * 8.0);
                        json!({"type": "Polygon", "coordinates": [[[cx, cy], [cx + 1.0, cy + 0.2], [cx + 0.3, cy + 0.9]]]})
                    }
                };
                json!({"id": format!("o{i}"), "family": "F", "kind": if i % 2 == 0 {"solid"} else {"zone"}, "footprint": fp})
            })
            .collect();
        let v = json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [10, 8]}, "obstacles": obstacles});
        native::parse(&v.to_string(), &SiteLimits::default()).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        #[test]
        fn potential_equals_brute_force_within_bound(seed in any::<u64>(), n in 1usize..12, r in 0.3..4.0f64) {
            let site = random_site(seed, n);
            let grid = Grid::for_site(&site);
            let gains: Vec<f64> = (0..n).map(|i| 0.1 + (i as f64 * 0.37) % 1.0).collect();
            let field = PotentialField::build(&grid, &site, &gains, InfluenceRadius::new(r).unwrap());
            let bound = field.truncation_bound();
            for idx in (0..grid.len()).step_by(7) {
                let p = grid.center(idx);
                let exact: f64 = site.obstacles().iter().zip(&gains)
                    .map(|(o, g)| g * (-o.footprint.distance(p)).exp()).sum();
                let f = field.potential()[idx];
                prop_assert!(f <= exact + 1e-12, "cell {idx}: {f} > {exact}");
                prop_assert!(exact - f <= bound + 1e-12, "cell {idx}: {exact} - {f} > {bound}");
                let nearest = site.obstacles().iter().map(|o| o.footprint.distance(p)).fold(f64::INFINITY, f64::min);
                prop_assert!((field.clearance(&grid, &site, idx) - nearest).abs() <= 1e-6 * nearest.max(1.0));
            }
        }

        #[test]
        fn incremental_update_equals_rebuild(seed in any::<u64>(), changes in proptest::collection::vec((0usize..8, 0.0..3.0f64), 1..20)) {
            let site = random_site(seed, 8);
            let grid = Grid::for_site(&site);
            let radius = InfluenceRadius::new(2.0).unwrap();
            let mut gains = vec![1.0; 8];
            let mut field = PotentialField::build(&grid, &site, &gains, radius);
            for (i, g) in changes {
                field.set_gain(&grid, &site, i, g);
                gains[i] = g;
            }
            let fresh = PotentialField::build(&grid, &site, &gains, radius);
            for (a, b) in field.potential().iter().zip(fresh.potential()) {
                prop_assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn a_gain_change_touches_only_the_support() {
        let site = random_site(7, 6);
        let grid = Grid::for_site(&site);
        let mut field =
            PotentialField::build(&grid, &site, &[1.0; 6], InfluenceRadius::new(0.5).unwrap());
        let before = field.potential().to_vec();
        let touched = field.set_gain(&grid, &site, 2, 0.25);
        assert!(touched > 0 && touched < grid.len() / 4, "touched {touched}");
        let changed = before
            .iter()
            .zip(field.potential())
            .filter(|(a, b)| a != b)
            .count();
        assert!(changed <= touched);
        for (idx, (a, b)) in before.iter().zip(field.potential()).enumerate() {
            if a != b {
                assert!(site.obstacles()[2].footprint.distance(grid.center(idx)) < 0.5);
            }
        }
        assert_eq!(field.set_gain(&grid, &site, 2, 0.25), 0);
    }

    #[test]
    fn a_kept_kernel_adds_bit_for_bit_what_deposit_adds() {
        let site = random_site(11, 6);
        let grid = Grid::for_site(&site);
        let radius = InfluenceRadius::new(0.8).unwrap();
        let mut field = PotentialField::build(&grid, &site, &[1.0; 6], radius);
        let footprint = &site.obstacles()[3].footprint;
        for (g, delta) in [(0.5, -0.5), (0.7, 0.7 - 0.5), (0.125, 0.125 - 0.7)] {
            let mut want = field.potential().to_vec();
            let kernel = Kernel {
                footprint,
                radius: 0.8,
                cutoff: field.cutoff,
                gain: delta,
            };
            for span in grid.spans_near(footprint, 0.8, 0..grid.height()) {
                deposit(
                    &kernel,
                    &span,
                    &mut want[span.cells()],
                    None,
                    &mut Vec::new(),
                );
            }
            field.set_gain(&grid, &site, 3, g);
            assert_eq!(field.kernels.by_obstacle.len(), 1);
            assert_eq!(field.potential(), &want[..], "gain {g}");
        }
    }

    #[test]
    fn exp_neg_matches_std_exp() {
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let d = k as f64 * 7e-4 + (k % 7) as f64 * 1e-9;
            let (ours, std) = (exp_neg(d), (-d).exp());
            worst = worst.max(((ours - std) / std).abs());
        }
        assert!(worst <= 4.0 * f64::EPSILON, "relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(1e9) > 0.0 && exp_neg(1e9) < 1e-300);
    }

    #[test]
    fn radius_must_be_positive() {
        for r in [0.0, -1.0, 10.5, f64::NAN, f64::INFINITY] {
            assert!(InfluenceRadius::new(r).is_err());
        }
    }
}
