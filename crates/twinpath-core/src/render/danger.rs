//! The danger layer: each cell shows the danger (the posterior mean; a room's
//! share of it above its prior) of the most dangerous obstacle near it, faded with distance by the field's own kernel,
//! on a fixed 0–1 scale.
//!
//! `danger(c) = max_i danger_i · τ_R(D_i(c)) / τ_R(0)`, with
//! `τ_R(d) = e^(−d) − e^(−R)` the truncated term of the potential field
//! (`docs/method.md`): 1 × the mean on an obstacle's footprint, 0 from the
//! influence radius on. The potential `F` sums every term, so a wall of many
//! segments, or two walls meeting, can outshine one busy workstation; a
//! maximum of means cannot, and a fixed scale makes colours compare across
//! obstacles, sessions and renders.

use crate::field::potential::exp_neg;
use crate::twin::Twin;

/// Per cell, the danger in [0, 1]; `None` where no obstacle is within the
/// influence radius.
pub fn danger(twin: &Twin) -> Vec<Option<f64>> {
    let (grid, field) = (twin.grid(), twin.field());
    let r = field.radius();
    let cutoff = exp_neg(r);
    let top = 1.0 - cutoff;
    let mut cells = vec![None::<f64>; grid.len()];
    let mut buf = Vec::new();
    for (o, belief) in twin.site().obstacles().iter().zip(twin.beliefs()) {
        let level = o.danger(belief);
        // A room at its prior shows nothing, as if it were not there.
        if level <= 0.0 {
            continue;
        }
        for span in grid.spans_near(&o.footprint, r, 0..grid.height()) {
            let ds = span.distances(&o.footprint, &mut buf);
            for (cell, &d) in cells[span.cells()].iter_mut().zip(ds.iter()) {
                if d < r {
                    let v = level * ((exp_neg(d) - cutoff) / top).clamp(0.0, 1.0);
                    *cell = Some(cell.map_or(v, |c| c.max(v)));
                }
            }
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::belief::{Score, Trust};
    use crate::scenario;

    #[test]
    fn a_footprint_shows_its_mean_and_fades_to_nothing_at_the_radius() {
        let s = &scenario::scenarios()[0];
        let mut twin = scenario::twin(s, Default::default());
        let i = twin
            .site()
            .index_of("ws-1")
            .expect("the work zone's workstation");
        twin.fuse(&[(i, Score::new(1.0).unwrap())], Trust::new(5.0).unwrap());
        let mean = twin.beliefs()[i].mean();
        let values = danger(&twin);
        let grid = twin.grid();
        let footprint = &twin.site().obstacles()[i].footprint;
        let b = footprint.bbox();
        let middle = crate::site::Point::new((b.min.x + b.max.x) / 2.0, (b.min.y + b.max.y) / 2.0);
        let centre = grid.cell_at(middle).unwrap();
        assert!((values[centre].unwrap() - mean).abs() < 1e-12);
        // No cell shows more danger than the most dangerous mean there is.
        let most = twin.beliefs().iter().map(|b| b.mean()).fold(0.0, f64::max);
        assert!(
            values
                .iter()
                .flatten()
                .all(|&v| (0.0..=most + 1e-12).contains(&v))
        );
        // Beyond every obstacle's radius: nothing.
        let r = twin.field().radius();
        let far = (0..grid.len()).filter(|&c| values[c].is_none());
        for c in far.take(200) {
            let p = grid.center(c);
            for o in twin.site().obstacles() {
                assert!(o.footprint.distance(p) >= r - 1e-9);
            }
        }
    }
}
