//! Graph search on the cell grid: Multi-Heuristic A*, A* and Dijkstra (`docs/method.md`, "Planning").
//!
//! The cost of a step `u → v` of length `d` is `d + γ·F(v)` ([`CostModel::PerCell`],
//! the paper's) or `d·(1 + γ·F(v))` ([`CostModel::PerMetre`]). Both are at least
//! `d`, so the octile (8-connected) or Manhattan (4-connected) distance to the
//! goal in metres is a consistent heuristic under either.
//!
//! Searches keep their per-cell state in a reusable [`Scratch`] of flat arrays
//! stamped with a generation counter, so starting a search costs nothing per
//! cell and no hash map is touched on the hot path.

pub mod astar;
pub mod dijkstra;
pub mod exposure;
pub mod metrics;
pub mod mha;

use dary_heap::QuaternaryHeap;
use std::cmp::Ordering;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::grid::{Connectivity, Grid, Move};
use crate::site::Point;
use crate::stop::Stop;

/// γ when a session names none.
pub const DEFAULT_GAMMA: f64 = 3.0;
/// Largest γ: with gains at most 1e6 it keeps every step cost finite.
pub const MAX_GAMMA: f64 = 1e6;
/// w1 when a session names none (the authors' code).
pub const DEFAULT_W1: f64 = 1.0;
/// w2 when a session names none (the authors' code).
pub const DEFAULT_W2: f64 = 2.0;
/// Largest w1 or w2: far past any useful inflation.
pub const MAX_WEIGHT: f64 = 1e3;

/// Which search runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Shared Multi-Heuristic A*: cost within `w1·w2` of the optimum.
    #[default]
    Mha,
    /// A* weighted by `w1`: cost within `w1` of the optimum.
    Astar,
    /// Dijkstra: optimal, and the slowest.
    Dijkstra,
}

impl Algorithm {
    /// The name requests and metrics spell it by.
    pub fn as_str(self) -> &'static str {
        match self {
            Algorithm::Mha => "mha",
            Algorithm::Astar => "astar",
            Algorithm::Dijkstra => "dijkstra",
        }
    }
}

/// How the potential enters a step's cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CostModel {
    /// `d + γ·F(v)`: the paper's; the balance depends on the cell size.
    PerCell,
    /// `d·(1 + γ·F(v))`: the same trade-off at any cell size (the default).
    #[default]
    PerMetre,
}

/// The informed queue's heuristic `h1` (MHA* only). Either keeps the `w1·w2`
/// bound: that rests on the anchor alone (Aine et al., Theorem 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Heuristic {
    /// `h1(v) = h0(v) + F(v)`: the paper's potential on top of the anchor's
    /// distance bound, so the informed queue heads for the goal and shies from
    /// danger. Where the field is zero it is the anchor's heuristic. On the
    /// fixtures it expands about a ninth of what `Potential` does, with the
    /// same paths (the calibration tables of `docs/method.md`).
    #[default]
    Guided,
    /// `h1(v) = F(v)`, the source paper's. It does not point at the goal, so
    /// the informed queue expands in Dijkstra order until its keys reach `w2`
    /// times the anchor's: near-optimal paths at Dijkstra's effort.
    Potential,
}

/// A search parameter was out of range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// w1 or w2 below 1, not finite or above [`MAX_WEIGHT`].
    #[error("`{name}` must be a number in [1, 1e3], got {value}")]
    Weight {
        /// `w1` or `w2`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// γ negative, not finite or above [`MAX_GAMMA`].
    #[error("gamma must be a number in [0, 1e6], got {0}")]
    Gamma(f64),
}

/// An inflation weight, finite and ≥ 1.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Weight(f64);

impl Weight {
    /// Parses a weight named `name` (for the error).
    pub fn new(name: &'static str, value: f64) -> Result<Self, ParamError> {
        if value.is_finite() && (1.0..=MAX_WEIGHT).contains(&value) {
            Ok(Weight(value))
        } else {
            Err(ParamError::Weight { name, value })
        }
    }

    /// Weight 1: no inflation.
    pub const ONE: Weight = Weight(1.0);

    /// The weight, ≥ 1.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// The potential's weight γ in the step cost, finite and ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Gamma(f64);

impl Gamma {
    /// γ, or [`ParamError::Gamma`] unless finite and within `[0, MAX_GAMMA]`.
    pub fn new(value: f64) -> Result<Self, ParamError> {
        if value.is_finite() && (0.0..=MAX_GAMMA).contains(&value) {
            Ok(Gamma(value))
        } else {
            Err(ParamError::Gamma(value))
        }
    }

    /// γ = 0: the field is ignored.
    pub const ZERO: Gamma = Gamma(0.0);

    /// The value of γ, ≥ 0.
    pub fn get(self) -> f64 {
        self.0
    }
}

crate::param::range_checked!(Gamma, Gamma::new);
crate::param::range_checked!(Weight, |w| Weight::new("weight", w));

/// Everything that chooses a search and its costs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SearchParams {
    /// Which search.
    pub algorithm: Algorithm,
    /// Weight of the potential in the step cost.
    pub gamma: Gamma,
    /// Heuristic inflation (anchor and informed keys).
    pub w1: Weight,
    /// How far the informed queue may run ahead of the anchor.
    pub w2: Weight,
    /// The informed queue's heuristic.
    pub heuristic: Heuristic,
    /// How the potential enters the cost.
    pub cost_model: CostModel,
    /// Which moves.
    pub connectivity: Connectivity,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            algorithm: Algorithm::Mha,
            gamma: Gamma(DEFAULT_GAMMA),
            w1: Weight(DEFAULT_W1),
            w2: Weight(DEFAULT_W2),
            heuristic: Heuristic::default(),
            cost_model: CostModel::default(),
            connectivity: Connectivity::Eight,
        }
    }
}

/// Overrides of [`SearchParams`], each value already in range: what a plan
/// request, a session's settings and the command line change. The one place
/// overrides are applied.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SearchParamsPatch {
    /// Which search, when overridden.
    pub algorithm: Option<Algorithm>,
    /// γ, when overridden.
    pub gamma: Option<Gamma>,
    /// w1, when overridden.
    pub w1: Option<Weight>,
    /// w2, when overridden.
    pub w2: Option<Weight>,
    /// MHA*'s informed heuristic.
    pub heuristic: Option<Heuristic>,
    /// Cost model.
    pub cost_model: Option<CostModel>,
    /// Connectivity, 4 or 8.
    pub connectivity: Option<Connectivity>,
}

impl SearchParamsPatch {
    /// `base` with every value this patch gives in its place.
    pub fn apply(&self, base: SearchParams) -> SearchParams {
        SearchParams {
            algorithm: self.algorithm.unwrap_or(base.algorithm),
            gamma: self.gamma.unwrap_or(base.gamma),
            w1: self.w1.unwrap_or(base.w1),
            w2: self.w2.unwrap_or(base.w2),
            heuristic: self.heuristic.unwrap_or(base.heuristic),
            cost_model: self.cost_model.unwrap_or(base.cost_model),
            connectivity: self.connectivity.unwrap_or(base.connectivity),
        }
    }

    /// The patch that gives `p` whatever it is applied to.
    pub fn of(p: &SearchParams) -> SearchParamsPatch {
        SearchParamsPatch {
            algorithm: Some(p.algorithm),
            gamma: Some(p.gamma),
            w1: Some(p.w1),
            w2: Some(p.w2),
            heuristic: Some(p.heuristic),
            cost_model: Some(p.cost_model),
            connectivity: Some(p.connectivity),
        }
    }
}

impl SearchParams {
    /// The A* baseline every plan is compared with: γ = 0, w1 = w2 = 1, the
    /// shortest path that ignores the field.
    pub fn baseline(&self) -> SearchParams {
        SearchParams {
            algorithm: Algorithm::Astar,
            gamma: Gamma::ZERO,
            w1: Weight::ONE,
            w2: Weight::ONE,
            ..*self
        }
    }

    /// The factor by which the returned cost may exceed the optimum.
    pub fn suboptimality_bound(&self) -> f64 {
        match self.algorithm {
            Algorithm::Mha => self.w1.0 * self.w2.0,
            Algorithm::Astar => self.w1.0,
            Algorithm::Dijkstra => 1.0,
        }
    }
}

/// Why no path was returned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The start lies outside the grid (the bounds rounded up to whole cells).
    #[error("start ({x}, {y}) lies outside the site's grid")]
    StartOutside {
        /// Start x.
        x: f64,
        /// Start y.
        y: f64,
    },
    /// The goal lies outside the grid (the bounds rounded up to whole cells).
    #[error("goal ({x}, {y}) lies outside the site's grid")]
    GoalOutside {
        /// Goal x.
        x: f64,
        /// Goal y.
        y: f64,
    },
    /// The start cell is blocked by a solid obstacle (inflated by the robot radius).
    #[error("start ({x}, {y}) is inside an obstacle or within the robot radius of one")]
    StartBlocked {
        /// Start x.
        x: f64,
        /// Start y.
        y: f64,
    },
    /// The goal cell is blocked.
    #[error("goal ({x}, {y}) is inside an obstacle or within the robot radius of one")]
    GoalBlocked {
        /// Goal x.
        x: f64,
        /// Goal y.
        y: f64,
    },
    /// Start and goal are not connected.
    #[error("no path connects start and goal")]
    NoPath,
    /// The caller raised the search's [`Stop`] (its request timed out or
    /// its client went away): the search stopped, returning nothing.
    #[error("the search was cancelled after {expansions} expansions")]
    Cancelled {
        /// Cells expanded before it stopped.
        expansions: u64,
    },
}

impl PlanError {
    /// Stable machine code (the HTTP `code` field).
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::StartOutside { .. } => "start_outside",
            PlanError::GoalOutside { .. } => "goal_outside",
            PlanError::StartBlocked { .. } => "start_blocked",
            PlanError::GoalBlocked { .. } => "goal_blocked",
            PlanError::NoPath => "no_path",
            // Cancelled only when the request timed out or its client left.
            PlanError::Cancelled { .. } => "timeout",
        }
    }
}

/// A free neighbour offered by [`SearchSpace::for_each_successor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Successor {
    /// The cell's flat index, `y · width + x`.
    pub cell: usize,
    /// Its column, from the west edge.
    pub x: usize,
    /// Its row, from the south edge.
    pub y: usize,
    /// Index of the move that reaches it (for back-pointers).
    pub dir: u8,
    /// Step cost.
    pub cost: f64,
}

/// What a search found: the cells from start to goal and their cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Flat cell indices, start first, goal last.
    pub cells: Vec<usize>,
    /// Sum of step costs.
    pub cost: f64,
    /// Cells expanded, over all queues.
    pub expansions: u64,
}

/// The graph a search runs on: a grid, its blocked cells, its potential and the
/// cost parameters.
#[derive(Debug, Clone)]
pub struct SearchSpace<'a> {
    grid: &'a Grid,
    blocked: &'a [bool],
    potential: &'a [f64],
    moves: Vec<Move>,
    /// Flat index offset of each move.
    offsets: Vec<isize>,
    connectivity: Connectivity,
    gamma: f64,
    cost_model: CostModel,
}

impl<'a> SearchSpace<'a> {
    /// A space over `grid`; `blocked` and `potential` hold one value per cell.
    pub fn new(
        grid: &'a Grid,
        blocked: &'a [bool],
        potential: &'a [f64],
        params: &SearchParams,
    ) -> Self {
        assert_eq!(blocked.len(), grid.len(), "one blocked flag per cell");
        assert_eq!(potential.len(), grid.len(), "one potential value per cell");
        let moves = params.connectivity.moves(grid.resolution());
        let width = grid.width() as isize;
        let offsets = moves
            .iter()
            .map(|m| m.dy as isize * width + m.dx as isize)
            .collect();
        SearchSpace {
            grid,
            blocked,
            potential,
            moves,
            offsets,
            connectivity: params.connectivity,
            gamma: params.gamma.get(),
            cost_model: params.cost_model,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        self.grid
    }

    /// The potential per cell.
    pub fn potential(&self) -> &[f64] {
        self.potential
    }

    /// Whether `index` is blocked.
    #[inline]
    pub fn is_blocked(&self, index: usize) -> bool {
        self.blocked[index]
    }

    /// Cost of a step of `length` metres into cell `v`.
    #[inline]
    pub fn step_cost(&self, length: f64, v: usize) -> f64 {
        // Incremental gain updates can leave a last-bit negative residue.
        let f = self.potential[v].max(0.0);
        match self.cost_model {
            CostModel::PerCell => length + self.gamma * f,
            CostModel::PerMetre => length * (1.0 + self.gamma * f),
        }
    }

    /// Consistent lower bound on the cost from `v` to `goal`, metres.
    #[inline]
    pub fn distance_bound(&self, v: usize, goal: (usize, usize)) -> f64 {
        let (x, y) = self.grid.coords(v);
        self.distance_bound_at(x, y, goal)
    }

    /// [`SearchSpace::distance_bound`] of the cell at column `x`, row `y`.
    #[inline]
    pub fn distance_bound_at(&self, x: usize, y: usize, goal: (usize, usize)) -> f64 {
        let dx = x.abs_diff(goal.0) as f64;
        let dy = y.abs_diff(goal.1) as f64;
        let r = self.grid.resolution();
        match self.connectivity {
            Connectivity::Eight => r * (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)),
            Connectivity::Four => r * (dx + dy),
        }
    }

    /// Calls `visit` for each free neighbour of `u`; a diagonal is offered only
    /// when both cells beside it are free.
    #[inline]
    pub fn for_each_successor(&self, u: usize, mut visit: impl FnMut(Successor)) {
        let (x, y) = self.grid.coords(u);
        let (w, h) = (self.grid.width(), self.grid.height());
        for (k, m) in self.moves.iter().enumerate() {
            let nx = x as isize + m.dx as isize;
            let ny = y as isize + m.dy as isize;
            if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                continue;
            }
            let v = (u as isize + self.offsets[k]) as usize;
            if self.blocked[v] {
                continue;
            }
            if m.dx != 0 && m.dy != 0 {
                let beside_x = (u as isize + m.dx as isize) as usize;
                let beside_y = (u as isize + m.dy as isize * w as isize) as usize;
                if self.blocked[beside_x] || self.blocked[beside_y] {
                    continue;
                }
            }
            visit(Successor {
                cell: v,
                x: nx as usize,
                y: ny as usize,
                dir: k as u8,
                cost: self.step_cost(m.length, v),
            });
        }
    }

    /// Resolves start and goal points to free cells, or says why not.
    pub fn endpoints(&self, start: Point, goal: Point) -> Result<(usize, usize), PlanError> {
        let s = self.grid.cell_at(start).ok_or(PlanError::StartOutside {
            x: start.x,
            y: start.y,
        })?;
        let g = self.grid.cell_at(goal).ok_or(PlanError::GoalOutside {
            x: goal.x,
            y: goal.y,
        })?;
        if self.blocked[s] {
            return Err(PlanError::StartBlocked {
                x: start.x,
                y: start.y,
            });
        }
        if self.blocked[g] {
            return Err(PlanError::GoalBlocked {
                x: goal.x,
                y: goal.y,
            });
        }
        Ok((s, g))
    }

    /// The cell a move index came from, walking back from `v`.
    #[inline]
    fn predecessor(&self, v: usize, move_index: u8) -> usize {
        (v as isize - self.offsets[move_index as usize]) as usize
    }

    /// Cost of a path given as cells, recomputed step by step.
    pub fn path_cost(&self, cells: &[usize]) -> f64 {
        cells
            .windows(2)
            .map(|w| {
                let (a, b) = (self.grid.coords(w[0]), self.grid.coords(w[1]));
                let diagonal = a.0 != b.0 && a.1 != b.1;
                let len = if diagonal {
                    self.grid.resolution() * std::f64::consts::SQRT_2
                } else {
                    self.grid.resolution()
                };
                self.step_cost(len, w[1])
            })
            .sum()
    }
}

/// Runs the search `params` names on `space`, to the end.
pub fn search(
    space: &SearchSpace<'_>,
    params: &SearchParams,
    start: usize,
    goal: usize,
    scratch: &mut Scratch,
) -> Result<Route, PlanError> {
    search_until(space, params, start, goal, scratch, &Stop::never())
}

/// Runs the search `params` names on `space` until it ends or `stop` is
/// raised ([`PlanError::Cancelled`], looked at every [`CHECK_EVERY`]
/// expansions).
pub fn search_until(
    space: &SearchSpace<'_>,
    params: &SearchParams,
    start: usize,
    goal: usize,
    scratch: &mut Scratch,
    stop: &Stop,
) -> Result<Route, PlanError> {
    match params.algorithm {
        // With no field to inform it, MHA* is weighted A* (`docs/method.md`, "MHA search").
        Algorithm::Mha if params.gamma.get() == 0.0 => {
            astar::search(space, start, goal, params.w1, scratch, stop)
        }
        Algorithm::Mha => mha::search(space, start, goal, params, scratch, stop),
        Algorithm::Astar => astar::search(space, start, goal, params.w1, scratch, stop),
        Algorithm::Dijkstra => dijkstra::search(space, start, goal, stop),
    }
}

/// How many expansions a search makes between looks at its [`Stop`]: a
/// relaxed load per 4,096 expansions costs nothing measurable, and even at
/// tens of microseconds per expansion a cancelled search stops within
/// milliseconds.
pub const CHECK_EVERY: u64 = 4096;

/// Whether a search that has made `expansions` expansions must stop now.
#[inline]
fn cancelled(expansions: u64, stop: &Stop) -> Result<(), PlanError> {
    if expansions.is_multiple_of(CHECK_EVERY) && stop.is_raised() {
        return Err(PlanError::Cancelled { expansions });
    }
    Ok(())
}

/// A queue entry: smallest key first, then the deeper one (larger g), which
/// on ties of `g + h` is the one nearer the goal. `g` is the cell's g when
/// pushed: the entry is stale once the cell's g has moved on.
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: f64,
    g: f64,
    cell: u32,
}

impl Entry {
    /// The entry of `cell` at `g`, keyed `g + w·h`.
    #[inline]
    fn keyed(g: f64, w: f64, h: f64, cell: usize) -> Entry {
        Entry {
            key: g + w * h,
            g,
            cell: cell as u32,
        }
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // The heap is a max-heap: the smaller key must compare greater.
        other
            .key
            .total_cmp(&self.key)
            .then_with(|| self.g.total_cmp(&other.g))
    }
}

/// Per-cell flags a search may set, kept in the low bits of the stamp.
mod flag {
    pub const CLOSED_ANCHOR: u32 = 1;
    pub const CLOSED_INFORMED: u32 = 2;
    pub const EXPANDED_AT_G: u32 = 4;
    pub const BITS: u32 = 3;
}

/// Reusable per-cell search state: g, back-pointer and flags, valid only where
/// a cell's stamp carries the current generation.
#[derive(Debug, Default)]
pub struct Scratch {
    g: Vec<f64>,
    parent: Vec<u8>,
    stamp: Vec<u32>,
    generation: u32,
    queues: [QuaternaryHeap<Entry>; 2],
}

impl Scratch {
    /// An empty scratch; it grows to the grid on first use.
    pub fn new() -> Self {
        Self::default()
    }

    fn begin(&mut self, cells: usize) {
        if self.g.len() < cells {
            self.g.resize(cells, f64::INFINITY);
            self.parent.resize(cells, u8::MAX);
            self.stamp.resize(cells, 0);
        }
        self.generation += 1;
        if self.generation >= 1 << (32 - flag::BITS) {
            self.stamp.fill(0);
            self.generation = 1;
        }
        for q in &mut self.queues {
            q.clear();
        }
    }

    #[inline]
    fn fresh(&self, v: usize) -> bool {
        self.stamp[v] >> flag::BITS == self.generation
    }

    #[inline]
    fn g(&self, v: usize) -> f64 {
        if self.fresh(v) {
            self.g[v]
        } else {
            f64::INFINITY
        }
    }

    /// Records a better g; keeps closed flags, clears "expanded at this g".
    #[inline]
    fn improve(&mut self, v: usize, g: f64, move_index: u8) {
        let kept = if self.fresh(v) {
            self.stamp[v] & (flag::CLOSED_ANCHOR | flag::CLOSED_INFORMED)
        } else {
            0
        };
        self.stamp[v] = self.generation << flag::BITS | kept;
        self.g[v] = g;
        self.parent[v] = move_index;
    }

    #[inline]
    fn has(&self, v: usize, f: u32) -> bool {
        self.fresh(v) && self.stamp[v] & f != 0
    }

    #[inline]
    fn set(&mut self, v: usize, f: u32) {
        self.stamp[v] |= f;
    }

    fn route(&self, space: &SearchSpace<'_>, start: usize, goal: usize, expansions: u64) -> Route {
        let mut cells = vec![goal];
        let mut v = goal;
        while v != start {
            v = space.predecessor(v, self.parent[v]);
            cells.push(v);
        }
        cells.reverse();
        // Not g(goal): when a cell's g improves after it was expanded, the
        // back-pointer path through it is cheaper than the g its successors hold.
        Route {
            cost: space.path_cost(&cells),
            cells,
            expansions,
        }
    }
}
