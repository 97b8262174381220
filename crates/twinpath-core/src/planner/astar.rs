//! A* (Hart, Nilsson & Raphael, 1968), optionally weighted (Pohl, 1970).
//!
//! Keys are `g + w·h` with `h` the consistent distance bound of
//! [`SearchSpace::distance_bound`]. With `w = 1` the first expansion of the goal is
//! optimal; with `w > 1` its cost is within `w` of the optimum. A cell is expanded
//! at most once: stale queue entries are skipped when popped, never reopened.

use crate::stop::Stop;

use super::{Entry, PlanError, Route, Scratch, SearchSpace, Successor, Weight, cancelled, flag};

/// Finds a path from `start` to `goal` (free cells of `space`), unless
/// `stop` is raised first.
pub fn search(
    space: &SearchSpace<'_>,
    start: usize,
    goal: usize,
    w: Weight,
    scratch: &mut Scratch,
    stop: &Stop,
) -> Result<Route, PlanError> {
    let w = w.get();
    let target = space.grid().coords(goal);
    scratch.begin(space.grid().len());
    scratch.improve(start, 0.0, u8::MAX);
    let h = space.distance_bound(start, target);
    scratch.queues[0].push(Entry::keyed(0.0, w, h, start));
    let mut expansions = 0;
    while let Some(Entry { cell, .. }) = scratch.queues[0].pop() {
        let u = cell as usize;
        if scratch.has(u, flag::CLOSED_ANCHOR) {
            continue;
        }
        if u == goal {
            return Ok(scratch.route(space, start, goal, expansions));
        }
        scratch.set(u, flag::CLOSED_ANCHOR);
        expansions += 1;
        cancelled(expansions, stop)?;
        let gu = scratch.g[u];
        space.for_each_successor(
            u,
            |Successor {
                 cell: v,
                 x,
                 y,
                 dir,
                 cost,
             }| {
                let gv = gu + cost;
                if gv < scratch.g(v) && !scratch.has(v, flag::CLOSED_ANCHOR) {
                    scratch.improve(v, gv, dir);
                    let h = space.distance_bound_at(x, y, target);
                    scratch.queues[0].push(Entry::keyed(gv, w, h, v));
                }
            },
        );
    }
    Err(PlanError::NoPath)
}
