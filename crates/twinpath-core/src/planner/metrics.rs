//! What is reported for each path (`docs/method.md`, "Path metrics"): length, clearance, cost,
//! effort and the suboptimality bound.

use std::time::Duration;

use serde::Serialize;

use super::Route;
use crate::grid::Grid;
use crate::site::Point;

/// Figures of one planned path; field names are the HTTP contract's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Length of the polyline through the path's cell centres, metres.
    pub length: f64,
    /// Smallest distance from a path cell centre to any obstacle footprint
    /// but a room's, or to a base-map occupied cell ([`crate::field::PotentialField::clearance`]),
    /// metres; `None` on a site with neither.
    pub min_clearance: Option<f64>,
    /// Mean of that distance over the path's cells, metres.
    pub mean_clearance: Option<f64>,
    /// Sum of step costs under the search's cost model and γ.
    pub cost: f64,
    /// Cells expanded.
    pub expansions: u64,
    /// Wall time of the search, milliseconds.
    pub millis: f64,
    /// Factor by which `cost` may exceed the optimum.
    pub suboptimality_bound: f64,
}

/// Measures `route`; `clearance(cell)` is the distance from a cell centre to
/// the nearest obstacle (+∞ where there is none).
pub fn measure(
    route: &Route,
    grid: &Grid,
    clearance: impl Fn(usize) -> f64,
    suboptimality_bound: f64,
    elapsed: Duration,
) -> Metrics {
    let points: Vec<Point> = route.cells.iter().map(|&c| grid.center(c)).collect();
    let clearances: Vec<f64> = route
        .cells
        .iter()
        .map(|&c| clearance(c))
        .filter(|d| d.is_finite())
        .collect();
    let (min_clearance, mean_clearance) = if clearances.is_empty() {
        (None, None)
    } else {
        (
            Some(clearances.iter().copied().fold(f64::INFINITY, f64::min)),
            Some(clearances.iter().sum::<f64>() / clearances.len() as f64),
        )
    };
    Metrics {
        length: polyline_length(&points),
        min_clearance,
        mean_clearance,
        cost: route.cost,
        expansions: route.expansions,
        millis: elapsed.as_secs_f64() * 1e3,
        suboptimality_bound,
    }
}

/// Sum of segment lengths.
pub fn polyline_length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::{Site, SiteDraft, SiteLimits};

    #[test]
    fn length_and_clearance_of_a_known_route() {
        let draft = SiteDraft {
            resolution: Some(1.0),
            bounds: Some(([0.0, 0.0], [5.0, 5.0])),
            ..SiteDraft::default()
        };
        let site = Site::build(draft, &SiteLimits::default()).unwrap();
        let grid = Grid::for_site(&site);
        // (0,0) → (1,1) → (2,1): one diagonal, one straight.
        let route = Route {
            cells: vec![0, 6, 7],
            cost: 9.0,
            expansions: 4,
        };
        let m = measure(&route, &grid, |c| c as f64, 2.0, Duration::from_millis(3));
        assert!((m.length - (2f64.sqrt() + 1.0)).abs() < 1e-12);
        assert_eq!(m.min_clearance, Some(0.0));
        assert_eq!(m.mean_clearance, Some(13.0 / 3.0));
        assert_eq!((m.cost, m.expansions, m.suboptimality_bound), (9.0, 4, 2.0));
        assert!((m.millis - 3.0).abs() < 1e-9);
        let none = measure(&route, &grid, |_| f64::INFINITY, 1.0, Duration::ZERO);
        assert_eq!((none.min_clearance, none.mean_clearance), (None, None));
    }
}
