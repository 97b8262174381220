//! The searches of a verdict: run on one scratch until cancelled, and counted.

use crate::stop::Stop;

use serde::Serialize;

use super::keepout::{KeptOut, Zones};
use crate::planner::{PlanError, Scratch, SearchParams, SearchSpace};
use crate::site::Point;
use crate::twin::{Plan, Twin};

/// The work a verdict took.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Effort {
    /// Searches run.
    pub searches: u32,
    /// Cells they expanded.
    pub expansions: u64,
    /// Moments probed for `clears_at`.
    pub probes: u32,
}

/// Runs the searches of a verdict on one scratch until `stop` is raised,
/// counting them.
#[derive(Debug)]
pub struct Searcher<'s> {
    scratch: &'s mut Scratch,
    stop: &'s Stop,
    /// The work so far.
    pub effort: Effort,
}

impl<'s> Searcher<'s> {
    /// A searcher on `scratch`, stopped by `stop`.
    pub fn new(scratch: &'s mut Scratch, stop: &'s Stop) -> Searcher<'s> {
        Searcher {
            scratch,
            stop,
            effort: Effort::default(),
        }
    }

    fn count<T>(&mut self, result: &Result<T, PlanError>, expansions: impl Fn(&T) -> u64) {
        self.effort.searches += 1;
        self.effort.expansions += match result {
            Ok(found) => expansions(found),
            Err(PlanError::Cancelled { expansions }) => *expansions,
            Err(_) => 0,
        };
    }

    /// [`Twin::plan_in`], counted.
    pub fn plan_in(
        &mut self,
        twin: &Twin,
        space: &SearchSpace<'_>,
        start: Point,
        goal: Point,
        params: &SearchParams,
    ) -> Result<Plan, PlanError> {
        let plan = twin.plan_in(space, start, goal, params, self.scratch, self.stop);
        self.count(&plan, |p| p.metrics.expansions);
        plan
    }

    /// [`Zones::plan`], counted.
    pub fn plan_within(
        &mut self,
        twin: &Twin,
        zones: &Zones,
        ends: (Point, Point),
        params: &SearchParams,
    ) -> Result<Plan, KeptOut> {
        let plan = zones.plan(twin, ends, params, self.scratch, self.stop);
        let as_plan = plan.as_ref().map_err(|k| k.error.clone());
        self.count(&as_plan, |p| p.metrics.expansions);
        plan
    }
}
