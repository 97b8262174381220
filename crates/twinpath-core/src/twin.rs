//! A site's digital twin: the site, its grid, the beliefs about each obstacle and
//! the potential field they weight, kept consistent with each other.
//!
//! This is the planning core's front door: the service and the CLI fuse readings
//! and plan through it. Every change goes through [`Twin::fuse`] or
//! [`Twin::retract`], which update beliefs and the field's gains together, so the
//! field always equals a fresh build from the current beliefs (to rounding:
//! tested at 1e-12).

use crate::stop::Stop;
use std::time::Instant;

use serde::Serialize;

use crate::belief::{Belief, BeliefError, Evidence, Score, Trust};
use crate::field::{InfluenceRadius, PotentialField};
use crate::grid::{Grid, Occupancy};
use crate::planner::exposure::{self, ExposureReport};
use crate::planner::metrics::{self, Metrics};
use crate::planner::{self, PlanError, Scratch, SearchParams, SearchSpace};
use crate::site::{Point, Prior, Site};
use crate::stop::Stopped;

/// One obstacle's belief as reported: α, β, posterior mean and gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BeliefState {
    /// α: prior plus (aged) pseudo-counts of danger.
    pub alpha: f64,
    /// β: prior plus (aged) pseudo-counts of safety.
    pub beta: f64,
    /// Posterior mean E[p].
    pub mean: f64,
    /// Repulsive gain λ = E[p]·λ⁰ (a room's: its danger above its prior · λ⁰).
    pub gain: f64,
}

/// What one reading did to one obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Update {
    /// Obstacle index.
    pub obstacle: usize,
    /// The score fused.
    pub score: f64,
    /// The counts added (what a retraction subtracts).
    pub evidence: Evidence,
    /// Belief before.
    pub before: BeliefState,
    /// Belief after.
    pub after: BeliefState,
}

/// A planned path with its figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// Cell centres from start to goal, metres.
    pub path: Vec<[f64; 2]>,
    /// Its length, clearance, cost, expansions and suboptimality bound.
    pub metrics: Metrics,
    /// What it passes: exposure per obstacle, most exposed first, and risk.
    #[serde(flatten)]
    pub exposure: ExposureReport,
    /// Flat cell indices of the path.
    #[serde(skip)]
    pub cells: Vec<usize>,
}

/// The site with its beliefs and field.
#[derive(Debug, Clone)]
pub struct Twin {
    site: Site,
    grid: Grid,
    occupancy: Occupancy,
    beliefs: Vec<Belief>,
    field: PotentialField,
}

impl Twin {
    /// A twin holding each obstacle's prior (Beta(1, 1) where the site gives
    /// none), its field cut off at `radius`.
    pub fn new(site: Site, radius: InfluenceRadius) -> Twin {
        Twin::with_prior(site, radius, Prior::default())
    }

    /// As [`Twin::new`], with `prior` for obstacles whose site gives none; it
    /// must be [`Prior::is_valid`].
    pub fn with_prior(site: Site, radius: InfluenceRadius, prior: Prior) -> Twin {
        Twin::with_prior_until(site, radius, prior, &Stop::never()).expect("never stopped")
    }

    /// [`Twin::with_prior`], given up with [`Stopped`] once `stop` is raised
    /// (the field, most of the cost, looks at it as it goes).
    pub fn with_prior_until(
        site: Site,
        radius: InfluenceRadius,
        prior: Prior,
        stop: &Stop,
    ) -> Result<Twin, Stopped> {
        let grid = Grid::for_site(&site);
        let beliefs: Vec<Belief> = site
            .obstacles()
            .iter()
            .map(|o| Belief::new(o.prior.unwrap_or(prior)))
            .collect();
        let gains: Vec<f64> = beliefs
            .iter()
            .zip(site.obstacles())
            .map(|(b, o)| o.gain(b))
            .collect();
        let field = PotentialField::build_until(&grid, &site, &gains, radius, stop)?;
        // The raster's blocking rule reads the field's own distances to it.
        let occupancy = Occupancy::rasterise(&grid, &site, field.raster());
        stop.check()?;
        Ok(Twin {
            site,
            grid,
            occupancy,
            beliefs,
            field,
        })
    }

    /// The site.
    pub fn site(&self) -> &Site {
        &self.site
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Blocked cells.
    pub fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }

    /// The field.
    pub fn field(&self) -> &PotentialField {
        &self.field
    }

    /// Beliefs, one per obstacle, in site order.
    pub fn beliefs(&self) -> &[Belief] {
        &self.beliefs
    }

    /// The reported state of obstacle `i`.
    pub fn belief_state(&self, i: usize) -> BeliefState {
        self.state_of(i, &self.beliefs[i])
    }

    /// `b` reported as obstacle `i`'s belief.
    fn state_of(&self, i: usize, b: &Belief) -> BeliefState {
        BeliefState {
            alpha: b.alpha(),
            beta: b.beta(),
            mean: b.mean(),
            gain: self.site.obstacles()[i].gain(b),
        }
    }

    /// Fuses one score per listed obstacle with `trust` and updates the field.
    /// Indices must be obstacle indices of this site.
    pub fn fuse(&mut self, readings: &[(usize, Score)], trust: Trust) -> Vec<Update> {
        let updates = self.preview(readings, trust);
        let evidence: Vec<(usize, Evidence)> =
            updates.iter().map(|u| (u.obstacle, u.evidence)).collect();
        self.add_evidence(&evidence);
        updates
    }

    /// What fusing would do, changing nothing: the updates [`Twin::fuse`]
    /// would return. A reading that ages is previewed at age zero.
    pub fn preview(&self, readings: &[(usize, Score)], trust: Trust) -> Vec<Update> {
        let mut scratch: std::collections::HashMap<usize, Belief> = Default::default();
        readings
            .iter()
            .map(|&(i, score)| {
                let belief = scratch.entry(i).or_insert(self.beliefs[i]);
                let before = self.state_of(i, belief);
                let evidence = belief.observe(score, trust);
                Update {
                    obstacle: i,
                    score: score.get(),
                    evidence,
                    before,
                    after: self.state_of(i, belief),
                }
            })
            .collect()
    }

    /// Sets every obstacle's aged counts (one entry per obstacle, see
    /// [`Belief::set_aged`]) and the gains of those that changed.
    pub fn set_aged(&mut self, aged: &[[f64; 2]]) {
        let mut changed = Vec::new();
        for (i, (b, &a)) in self.beliefs.iter_mut().zip(aged).enumerate() {
            let before = (b.alpha(), b.beta());
            b.set_aged(a);
            if (b.alpha(), b.beta()) != before {
                changed.push(i);
            }
        }
        self.refresh_gains(changed.into_iter());
    }

    /// Adds evidence again, as recorded (replaying a history onto a new site).
    pub fn add_evidence(&mut self, evidence: &[(usize, Evidence)]) {
        let mut touched = vec![false; self.beliefs.len()];
        for &(i, e) in evidence {
            self.beliefs[i].add(e);
            touched[i] = true;
        }
        self.refresh_gains((0..touched.len()).filter(|&i| touched[i]));
    }

    /// Subtracts evidence fused earlier. All or nothing: if any obstacle does
    /// not hold its part, nothing changes.
    pub fn retract(&mut self, evidence: &[(usize, Evidence)]) -> Result<(), BeliefError> {
        let mut next = self.beliefs.clone();
        for &(i, e) in evidence {
            next[i].retract(e)?;
        }
        self.beliefs = next;
        self.refresh_gains(evidence.iter().map(|e| e.0));
        Ok(())
    }

    fn refresh_gains(&mut self, touched: impl Iterator<Item = usize>) {
        for i in touched {
            let gain = self.site.obstacles()[i].gain(&self.beliefs[i]);
            self.field.set_gain(&self.grid, &self.site, i, gain);
        }
    }

    /// The search graph of this twin's grid, blocked cells and field.
    pub fn space(&self, params: &SearchParams) -> SearchSpace<'_> {
        SearchSpace::new(
            &self.grid,
            self.occupancy.as_slice(),
            self.field.potential(),
            params,
        )
    }

    /// Each obstacle's posterior mean, in site order.
    pub fn means(&self) -> Vec<f64> {
        self.beliefs.iter().map(Belief::mean).collect()
    }

    /// Each obstacle's danger ([`crate::site::Obstacle::danger`]), in site
    /// order: its posterior mean, or a room's share of it above its prior.
    pub fn dangers(&self) -> Vec<f64> {
        self.beliefs
            .iter()
            .zip(self.site.obstacles())
            .map(|(b, o)| o.danger(b))
            .collect()
    }

    /// The exposure of the polyline `path` to this twin's obstacles, under
    /// the field's kernel weighted by their dangers.
    pub fn exposure(&self, path: &[Point]) -> ExposureReport {
        let radius = self.field.radius();
        exposure::report(&self.site, &self.means(), &self.dangers(), radius, path)
    }

    /// Plans from `start` to `goal` (metres) with `params`.
    pub fn plan(
        &self,
        start: Point,
        goal: Point,
        params: &SearchParams,
        scratch: &mut Scratch,
    ) -> Result<Plan, PlanError> {
        self.plan_until(start, goal, params, scratch, &Stop::never())
    }

    /// [`Twin::plan`], stopped with [`PlanError::Cancelled`] once `stop`
    /// is raised.
    pub fn plan_until(
        &self,
        start: Point,
        goal: Point,
        params: &SearchParams,
        scratch: &mut Scratch,
        stop: &Stop,
    ) -> Result<Plan, PlanError> {
        self.plan_in(&self.space(params), start, goal, params, scratch, stop)
    }

    /// [`Twin::plan_until`] on `space`: this twin's grid with other blocked
    /// cells (keep-out zones) or another potential (the exposure density of
    /// a detour), costed as `space` costs. The plan's exposure is the
    /// twin's own, whatever the space searched.
    pub fn plan_in(
        &self,
        space: &SearchSpace<'_>,
        start: Point,
        goal: Point,
        params: &SearchParams,
        scratch: &mut Scratch,
        stop: &Stop,
    ) -> Result<Plan, PlanError> {
        let (s, g) = space.endpoints(start, goal)?;
        let clock = Instant::now();
        let route = planner::search_until(space, params, s, g, scratch, stop)?;
        let elapsed = clock.elapsed();
        let metrics = metrics::measure(
            &route,
            &self.grid,
            |c| self.field.clearance(&self.grid, &self.site, c),
            params.suboptimality_bound(),
            elapsed,
        );
        let points: Vec<Point> = route.cells.iter().map(|&c| self.grid.center(c)).collect();
        Ok(Plan {
            path: points.iter().map(|p| [p.x, p.y]).collect(),
            exposure: self.exposure(&points),
            metrics,
            cells: route.cells,
        })
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::belief::{Score, Trust};
    use crate::formats::native;
    use crate::safety::keepout::{Above, KeepoutDistance};
    use crate::safety::{self, Keepout, MaxRisk, Refusal, Safety, Searcher};
    use crate::site::SiteLimits;

    /// A bay with a wall, and with `room` (a zone under `AbovePrior`
    /// covering nearly all of it) after it when asked.
    fn bay(room: bool) -> Twin {
        let mut obstacles = vec![json!({"id": "wall", "family": "Walls",
            "footprint": {"type": "Rectangle", "center": [4.1, 2.0], "size": [0.2, 4.0]}})];
        if room {
            obstacles.push(json!({"id": "room", "family": "IfcSpace", "kind": "zone",
                "gain_rule": "above_prior",
                "footprint": {"type": "Rectangle", "center": [5.0, 3.0], "size": [9.0, 5.0]}}));
        }
        let site = json!({"bounds": {"min": [0, 0], "max": [10, 6]}, "obstacles": obstacles});
        let site = native::from_value(site, &SiteLimits::default()).unwrap();
        Twin::new(site, InfluenceRadius::default())
    }

    /// What a plan answers but its timing.
    fn answer(p: &Plan) -> impl PartialEq + std::fmt::Debug + use<> {
        let m = &p.metrics;
        let figures = (
            m.length,
            m.min_clearance,
            m.mean_clearance,
            m.cost,
            m.expansions,
        );
        (p.path.clone(), figures, p.exposure.clone())
    }

    fn safety() -> Safety {
        Safety {
            max_risk: Some(MaxRisk::new(0.5).unwrap()),
            keepout: Some(Keepout {
                above: Above::new(0.5).unwrap(),
                distance: KeepoutDistance::new(0.3).unwrap(),
            }),
            ..Safety::default()
        }
    }

    #[test]
    fn a_room_at_its_prior_changes_no_plan_and_raised_it_costs() {
        let (without, with) = (bay(false), bay(true));
        assert_eq!(with.field().potential(), without.field().potential());
        let ends = (Point::new(1.0, 1.0), Point::new(8.0, 1.0));
        let params = SearchParams::default();
        let mut scratch = Scratch::default();
        let plan = |t: &Twin, s: &mut Scratch| t.plan(ends.0, ends.1, &params, s).unwrap();
        let before = plan(&without, &mut scratch);
        assert_eq!(answer(&plan(&with, &mut scratch)), answer(&before));
        assert!(
            before.metrics.min_clearance.unwrap() > 0.1,
            "the room is no clearance"
        );
        // Under a keep-out at a mean of 0.5 and a risk budget, the room at
        // its prior (mean 0.5) neither keeps out nor adds risk.
        let stop = Stop::never();
        let assess = |t: &Twin, scratch: &mut Scratch| {
            let mut searcher = Searcher::new(scratch, &stop);
            safety::assess(t, ends, &params, &safety(), false, None, &mut searcher)
        };
        let judged = |t: &Twin, scratch: &mut Scratch| match assess(t, scratch) {
            Ok(v) => (v.keepout, answer(&v.plan)),
            Err(e) => panic!("{e:?}"),
        };
        assert_eq!(judged(&with, &mut scratch), judged(&without, &mut scratch));
        // Raised, it costs inside and near it, is exposed to, and keeps out.
        let mut raised = bay(true);
        let room = raised.site().index_of("room").unwrap();
        raised.fuse(&[(room, Score::new(1.0).unwrap())], Trust::default());
        let inside = raised.grid().cell_at(Point::new(6.0, 4.0)).unwrap();
        assert_eq!(without.field().potential()[inside], 0.0);
        assert!(raised.field().potential()[inside] > 0.0);
        let danger = raised.dangers()[room];
        assert!((danger - (raised.beliefs()[room].mean() - 0.5) / 0.5).abs() < 1e-15);
        let exposed = plan(&raised, &mut scratch).exposure;
        let e = exposed.exposure.iter().find(|e| e.id == "room").unwrap();
        assert_eq!(e.mean, raised.beliefs()[room].mean());
        assert!(e.exposure > 0.0);
        assert!(matches!(
            assess(&raised, &mut scratch),
            Err(Refusal::KeptOut(_))
        ));
    }
}
