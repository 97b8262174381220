//! Keep-out zones: the hard rule "never within 1 m of live welding", as Nav2's
//! keep-out filter gives it (`nav2_costmap_2d`'s `KeepoutFilter`), made from
//! beliefs instead of a drawn mask.
//!
//! Under a [`Keepout`] rule every obstacle whose danger (its posterior mean;
//! a room's share of it above its prior, never a room at its prior) is at
//! least `above` blocks, as lethal as a wall, every cell whose centre lies within
//! `distance + robot_radius + resolution/2` of its footprint: the rule a
//! solid blocks by (`src/grid.rs`), widened by `distance`, so the robot's body
//! keeps `distance` from it along every step between cell centres.

use crate::stop::Stop;
use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::grid::TIE_TOLERANCE;
use crate::planner::{self, PlanError, Scratch, SearchParams, SearchSpace};
use crate::site::Point;
use crate::twin::Twin;

/// Largest keep-out distance, metres: as far as an influence radius reaches.
pub const MAX_KEEPOUT_DISTANCE: f64 = crate::field::potential::MAX_INFLUENCE_RADIUS;

/// The danger ([`crate::site::Obstacle::danger`]: the posterior mean, a
/// room's share of it above its prior) at which an obstacle's keep-out
/// starts; in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Above(f64);

impl Above {
    /// Parses a threshold.
    pub fn new(value: f64) -> Result<Above, String> {
        if value.is_finite() && (0.0..=1.0).contains(&value) {
            Ok(Above(value))
        } else {
            Err(format!(
                "keepout.above must be a mean in [0, 1], got {value}"
            ))
        }
    }

    /// The threshold.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// How far a keep-out reaches beyond its footprint, metres; in [0, 10].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct KeepoutDistance(f64);

impl KeepoutDistance {
    /// Parses a distance.
    pub fn new(metres: f64) -> Result<KeepoutDistance, String> {
        if metres.is_finite() && (0.0..=MAX_KEEPOUT_DISTANCE).contains(&metres) {
            Ok(KeepoutDistance(metres))
        } else {
            Err(format!(
                "keepout.distance must be a number of metres in [0, 10], got {metres}"
            ))
        }
    }

    /// The distance, metres.
    pub fn get(self) -> f64 {
        self.0
    }
}

crate::param::range_checked!(Above, Above::new);
crate::param::range_checked!(KeepoutDistance, KeepoutDistance::new);

/// Which obstacles keep the robot out, and how far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keepout {
    /// Obstacles whose danger is at least this (and above 0) keep the robot out.
    pub above: Above,
    /// How far from their footprints, metres (the robot radius is added).
    pub distance: KeepoutDistance,
}

/// The keep-out zones of a twin at its beliefs: the obstacles whose rule is
/// active and the grid's blocked cells with theirs added.
#[derive(Debug, Clone)]
pub struct Zones {
    /// Obstacles keeping the robot out, by index, in site order.
    pub active: Vec<usize>,
    /// How far a cell centre must be from an active footprint, metres.
    reach: f64,
    /// The twin's blocked cells and the zones' ones; `None` when none is active.
    blocked: Option<Vec<bool>>,
}

impl Zones {
    /// The zones `rule` draws on `twin` (none without a rule).
    pub fn of(twin: &Twin, rule: Option<Keepout>) -> Zones {
        let Some(rule) = rule else {
            return Zones {
                active: Vec::new(),
                reach: 0.0,
                blocked: None,
            };
        };
        // Danger is above 0 for every obstacle but a room at its prior, which
        // must not keep the robot out of rooms by being there.
        let active: Vec<usize> = twin
            .dangers()
            .iter()
            .enumerate()
            .filter(|(_, d)| **d > 0.0 && **d >= rule.above.get())
            .map(|(i, _)| i)
            .collect();
        let (grid, site) = (twin.grid(), twin.site());
        let reach =
            rule.distance.get() + site.robot_radius() + grid.resolution() / 2.0 + TIE_TOLERANCE;
        let blocked = (!active.is_empty()).then(|| {
            let mut blocked = twin.occupancy().as_slice().to_vec();
            let mut buf = Vec::new();
            for &i in &active {
                grid.block_near(
                    &site.obstacles()[i].footprint,
                    reach,
                    &mut blocked,
                    &mut buf,
                );
            }
            blocked
        });
        Zones {
            active,
            reach,
            blocked,
        }
    }

    /// Blocked cells: the twin's, and the zones'.
    pub fn blocked<'a>(&'a self, twin: &'a Twin) -> &'a [bool] {
        self.blocked
            .as_deref()
            .unwrap_or_else(|| twin.occupancy().as_slice())
    }

    /// The twin's search graph with the zones blocked.
    pub fn space<'a>(&'a self, twin: &'a Twin, params: &SearchParams) -> SearchSpace<'a> {
        SearchSpace::new(
            twin.grid(),
            self.blocked(twin),
            twin.field().potential(),
            params,
        )
    }

    /// Cells the zones block and the site alone does not, for drawing.
    pub fn cells(&self, twin: &Twin) -> Vec<usize> {
        let Some(blocked) = &self.blocked else {
            return Vec::new();
        };
        let base = twin.occupancy().as_slice();
        (0..blocked.len())
            .filter(|&i| blocked[i] && !base[i])
            .collect()
    }

    /// Active keep-outs whose zone holds cell `cell`.
    pub fn covering(&self, twin: &Twin, cell: usize) -> Vec<usize> {
        let centre = twin.grid().center(cell);
        self.active
            .iter()
            .copied()
            .filter(|&i| twin.site().obstacles()[i].footprint.distance(centre) <= self.reach)
            .collect()
    }

    /// Plans within the zones. A start or goal the site itself blocks, or
    /// a site with no route at all, is refused as without zones; one the
    /// zones block is refused naming the keep-outs responsible.
    pub fn plan(
        &self,
        twin: &Twin,
        (start, goal): (Point, Point),
        params: &SearchParams,
        scratch: &mut Scratch,
        stop: &Stop,
    ) -> Result<crate::twin::Plan, KeptOut> {
        let open = twin.space(params);
        let (s, g) = open.endpoints(start, goal)?;
        match twin.plan_in(
            &self.space(twin, params),
            start,
            goal,
            params,
            scratch,
            stop,
        ) {
            Err(error @ PlanError::StartBlocked { .. }) => {
                Err(KeptOut::by(error, self.covering(twin, s)))
            }
            Err(error @ PlanError::GoalBlocked { .. }) => {
                Err(KeptOut::by(error, self.covering(twin, g)))
            }
            Err(PlanError::NoPath) if self.blocked.is_some() => {
                // The zones are to blame only if the site alone joins the two.
                planner::search_until(&open, &params.baseline(), s, g, scratch, stop)?;
                Err(KeptOut::by(
                    PlanError::NoPath,
                    self.bordering(twin, s, params),
                ))
            }
            other => Ok(other?),
        }
    }

    /// Active keep-outs whose zone borders the cells reachable from `start`:
    /// the ones that close it in.
    fn bordering(&self, twin: &Twin, start: usize, params: &SearchParams) -> Vec<usize> {
        let space = self.space(twin, params);
        let (grid, blocked, base) = (twin.grid(), self.blocked(twin), twin.occupancy().as_slice());
        let mut seen = vec![false; grid.len()];
        let mut border = vec![false; grid.len()];
        let mut queue = VecDeque::from([start]);
        seen[start] = true;
        while let Some(u) = queue.pop_front() {
            let (x, y) = grid.coords(u);
            for (dx, dy) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                if nx >= 0
                    && ny >= 0
                    && (nx as usize) < grid.width()
                    && (ny as usize) < grid.height()
                {
                    let v = grid.index(nx as usize, ny as usize);
                    border[v] |= blocked[v] && !base[v];
                }
            }
            space.for_each_successor(u, |next| {
                if !seen[next.cell] {
                    seen[next.cell] = true;
                    queue.push_back(next.cell);
                }
            });
        }
        let cells: Vec<usize> = (0..grid.len()).filter(|&i| border[i]).collect();
        self.active
            .iter()
            .copied()
            .filter(|&i| {
                let footprint = &twin.site().obstacles()[i].footprint;
                cells
                    .iter()
                    .any(|&c| footprint.distance(grid.center(c)) <= self.reach)
            })
            .collect()
    }
}

/// A plan refused within keep-out zones.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptOut {
    /// Why: `StartBlocked`, `GoalBlocked`, `NoPath`, or any other fault of
    /// the plan (then with no keep-out to blame).
    pub error: PlanError,
    /// The keep-outs responsible, by obstacle index; empty when none is.
    pub blocked_by: Vec<usize>,
}

impl KeptOut {
    fn by(error: PlanError, blocked_by: Vec<usize>) -> KeptOut {
        KeptOut { error, blocked_by }
    }
}

impl From<PlanError> for KeptOut {
    fn from(error: PlanError) -> KeptOut {
        KeptOut::by(error, Vec::new())
    }
}
