//! Dijkstra's algorithm (1959): the optimal-cost oracle the other searches are
//! tested against.
//!
//! Deliberately plain and independent of the other searches' scratch state: its
//! own distance array and heap, sharing only the graph ([`SearchSpace`]) whose
//! costs define what "optimal" means.

use crate::stop::Stop;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{PlanError, Route, SearchSpace, cancelled};

/// Finds a least-cost path from `start` to `goal` (free cells of `space`),
/// unless `stop` is raised first.
pub fn search(
    space: &SearchSpace<'_>,
    start: usize,
    goal: usize,
    stop: &Stop,
) -> Result<Route, PlanError> {
    let n = space.grid().len();
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    dist[start] = 0.0;
    // Costs are non-negative and finite, so their bit patterns order like the values.
    heap.push(Reverse((0f64.to_bits(), start)));
    let mut expansions = 0;
    while let Some(Reverse((_, u))) = heap.pop() {
        if done[u] {
            continue;
        }
        if u == goal {
            let mut cells = vec![goal];
            let mut v = goal;
            while v != start {
                v = parent[v];
                cells.push(v);
            }
            cells.reverse();
            return Ok(Route {
                cells,
                cost: dist[goal],
                expansions,
            });
        }
        done[u] = true;
        expansions += 1;
        cancelled(expansions, stop)?;
        space.for_each_successor(u, |s| {
            let (v, d) = (s.cell, dist[u] + s.cost);
            if d < dist[v] {
                dist[v] = d;
                parent[v] = u;
                heap.push(Reverse((d.to_bits(), v)));
            }
        });
    }
    Err(PlanError::NoPath)
}
