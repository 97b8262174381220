//! Shared Multi-Heuristic A* (Aine, Swaminathan, Narayanan, Hwang & Likhachev,
//! "Multi-Heuristic A*", IJRR 2016, Alg. 2 "SMHA*"), with one informed queue.
//!
//! The anchor queue is keyed `g + w1·h0` with the consistent distance bound
//! `h0`; the informed queue `g + w1·h1` with the [`Heuristic`] chosen: the
//! source paper's `h1(v) = F(v)`, or `h1(v) = h0(v) + F(v)`, the same potential
//! made goal-directed (the default). Each step expands from the informed queue while its
//! minimum key is at most `w2` times the anchor's, otherwise from the anchor;
//! the search ends when `g(goal)` is at most the chosen queue's minimum key.
//! One g-value per cell, each cell expanded at most once per queue kind; the
//! returned cost is at most `w1·w2` times the optimum (the paper's Theorem 3).
//!
//! Queues drop entries lazily: an entry is live only if its key still matches
//! the cell's current g and the cell has not been expanded at that g. A queue
//! the search rarely pops (the anchor, while the informed queue leads) would
//! otherwise keep a dead entry for every cell ever generated, so a queue that
//! doubles in size is swept of dead entries: memory stays on the order of the
//! open list, at amortised O(1) per push.

use crate::stop::Stop;

use super::{
    Entry, Heuristic, PlanError, Route, Scratch, SearchParams, SearchSpace, Successor, cancelled,
    flag,
};

const ANCHOR: usize = 0;
const INFORMED: usize = 1;

struct Keys<'s, 'a> {
    space: &'s SearchSpace<'a>,
    target: (usize, usize),
    w1: f64,
    heuristic: Heuristic,
}

impl Keys<'_, '_> {
    /// `h0` of the cell at column `x`, row `y`.
    #[inline]
    fn h0(&self, x: usize, y: usize) -> f64 {
        self.space.distance_bound_at(x, y, self.target)
    }

    /// The informed entry of `v` at `g`, whose `h0` is `h0`.
    #[inline]
    fn informed(&self, g: f64, h0: f64, v: usize) -> Entry {
        let h1 = match self.heuristic {
            Heuristic::Potential => self.space.potential()[v],
            Heuristic::Guided => h0 + self.space.potential()[v],
        };
        Entry::keyed(g, self.w1, h1, v)
    }

    #[inline]
    fn live(&self, s: &Scratch, queue: usize, e: &Entry) -> bool {
        let v = e.cell as usize;
        let closed = if queue == ANCHOR {
            flag::CLOSED_ANCHOR
        } else {
            flag::CLOSED_INFORMED
        };
        !s.has(v, closed | flag::EXPANDED_AT_G) && s.g[v] == e.g
    }
}

/// Finds a path from `start` to `goal` (free cells of `space`) whose cost is at
/// most `w1·w2` times the optimum, unless `stop` is raised first.
pub fn search(
    space: &SearchSpace<'_>,
    start: usize,
    goal: usize,
    params: &SearchParams,
    scratch: &mut Scratch,
    stop: &Stop,
) -> Result<Route, PlanError> {
    let keys = Keys {
        space,
        target: space.grid().coords(goal),
        w1: params.w1.get(),
        heuristic: params.heuristic,
    };
    let w2 = params.w2.get();
    scratch.begin(space.grid().len());
    scratch.improve(start, 0.0, u8::MAX);
    let (sx, sy) = space.grid().coords(start);
    let h0 = keys.h0(sx, sy);
    scratch.queues[ANCHOR].push(Entry::keyed(0.0, keys.w1, h0, start));
    scratch.queues[INFORMED].push(keys.informed(0.0, h0, start));
    let mut expansions = 0;
    let mut sweep_at = [SWEEP_MIN; 2];
    loop {
        let informed_min = min_key(&keys, scratch, INFORMED);
        // The anchor's top entry, live or dead, bounds its live minimum from
        // below; if the informed queue passes the w2 test against that bound it
        // passes against the minimum too, so the anchor is cleaned only when the
        // decision needs its exact minimum. The choices are SMHA*'s, without
        // popping a dead anchor entry per cell the informed queue expands.
        let bound = scratch.queues[ANCHOR].peek().map(|e| e.key);
        let informed_wins = |anchor: f64| informed_min.filter(|k| *k <= w2 * anchor);
        let (queue, min) = match bound.and_then(informed_wins) {
            Some(k) => (INFORMED, k),
            None => {
                let Some(anchor_min) = min_key(&keys, scratch, ANCHOR) else {
                    return Err(PlanError::NoPath);
                };
                match informed_wins(anchor_min) {
                    Some(k) => (INFORMED, k),
                    None => (ANCHOR, anchor_min),
                }
            }
        };
        if scratch.g(goal) <= min {
            return Ok(scratch.route(space, start, goal, expansions));
        }
        let Some(Entry { cell, .. }) = scratch.queues[queue].pop() else {
            return Err(PlanError::NoPath);
        };
        let closed = if queue == ANCHOR {
            flag::CLOSED_ANCHOR
        } else {
            flag::CLOSED_INFORMED
        };
        expand(&keys, scratch, cell as usize, closed, w2);
        expansions += 1;
        cancelled(expansions, stop)?;
        for (queue, at) in sweep_at.iter_mut().enumerate() {
            if scratch.queues[queue].len() > *at {
                sweep(&keys, scratch, queue);
                *at = SWEEP_MIN.max(2 * scratch.queues[queue].len());
            }
        }
    }
}

/// Queue length below which dead entries are left to be popped.
const SWEEP_MIN: usize = 1 << 14;

/// Drops every dead entry of a queue.
fn sweep(keys: &Keys<'_, '_>, s: &mut Scratch, queue: usize) {
    let mut q = std::mem::take(&mut s.queues[queue]);
    q.retain(|e| keys.live(s, queue, e));
    s.queues[queue] = q;
}

/// The smallest live key of a queue, dropping dead entries on the way.
fn min_key(keys: &Keys<'_, '_>, s: &mut Scratch, queue: usize) -> Option<f64> {
    while let Some(top) = s.queues[queue].peek() {
        if keys.live(s, queue, top) {
            return Some(top.key);
        }
        s.queues[queue].pop();
    }
    None
}

fn expand(keys: &Keys<'_, '_>, s: &mut Scratch, u: usize, closed: u32, w2: f64) {
    // Expanding removes u from every queue: its entries die with this flag.
    s.set(u, closed | flag::EXPANDED_AT_G);
    let gu = s.g[u];
    keys.space.for_each_successor(
        u,
        |Successor {
             cell: v,
             x,
             y,
             dir,
             cost,
         }| {
            let gv = gu + cost;
            if gv >= s.g(v) {
                return;
            }
            s.improve(v, gv, dir);
            // As SMHA*'s ExpandState: a cell the anchor has closed enters no queue.
            if s.has(v, flag::CLOSED_ANCHOR) {
                return;
            }
            let h0 = keys.h0(x, y);
            let anchor = Entry::keyed(gv, keys.w1, h0, v);
            s.queues[ANCHOR].push(anchor);
            if !s.has(v, flag::CLOSED_INFORMED) {
                let informed = keys.informed(gv, h0, v);
                if informed.key <= w2 * anchor.key {
                    s.queues[INFORMED].push(informed);
                }
            }
        },
    );
}
