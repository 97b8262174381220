//! The risk-budget search: a path whose risk meets a budget, at most
//! `max_detour` times as long as the shortest.
//!
//! Finding the least risky path under a length limit is a resource-constrained
//! shortest path, NP-hard in general; this is its Lagrangian relaxation
//! (Handler & Zang, "A dual algorithm for the constrained shortest path
//! problem", Networks 1980). For a weight `μ`, A* finds the path minimising
//! `length + μ·risk`, costing a step `d·(1 + μ·E(v))` with `E = Σ_i danger_i ·
//! τ_R(D_i)` the exposure density (per metre: the cost `docs/method.md`'s
//! `per_metre` model gives the field). As `μ` grows the optimum's risk can only
//! fall and its length only grow, so the weights of [`WEIGHTS`] are tried in
//! order: the first path that meets the budget is the answer, and the first
//! one longer than the limit ends the search, for every larger weight gives a
//! longer one. At most `WEIGHTS.len()` searches; paths the relaxation cannot
//! reach (inside the duality gap) are not found.

use std::borrow::Cow;

use crate::field::{InfluenceRadius, PotentialField};
use crate::planner::{Algorithm, CostModel, Gamma, SearchParams, SearchSpace, Weight};
use crate::site::Point;
use crate::twin::{Plan, Twin};

use super::keepout::Zones;
use super::searcher::Searcher;

/// The weights `μ` of risk against metres tried, in order: from a little above
/// the default γ to where a metre of exposure at full danger costs thousands
/// of metres of path.
pub const WEIGHTS: [f64; 6] = [4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0];

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub enum Detour {
    /// A path within the length limit whose risk meets the budget.
    Meets(Plan),
    /// None does; the least risky path seen (within the limit, or the plan
    /// itself).
    Exceeds(Plan),
}

/// The exposure density `E` per cell and the factor that turns a weight `μ`
/// into the γ that prices it.
struct Density<'a> {
    potential: Cow<'a, [f64]>,
    per_weight: f64,
}

impl<'a> Density<'a> {
    /// When every obstacle has the same base gain λ⁰ > 0 the field is
    /// `λ⁰·E`, and is used as it is; otherwise `E` is built.
    fn of(twin: &'a Twin) -> Density<'a> {
        let gains: Vec<f64> = twin
            .site()
            .obstacles()
            .iter()
            .map(|o| o.base_gain)
            .collect();
        let shared = gains.first().copied().unwrap_or(0.0);
        let uniform = gains.iter().all(|g| *g == shared)
            && Gamma::new(WEIGHTS[WEIGHTS.len() - 1] / shared).is_ok();
        if uniform {
            return Density {
                potential: Cow::Borrowed(twin.field().potential()),
                per_weight: 1.0 / shared,
            };
        }
        let radius = InfluenceRadius::new(twin.field().radius())
            .expect("a field's radius was parsed as an influence radius");
        let field = PotentialField::build(twin.grid(), twin.site(), &twin.dangers(), radius);
        Density {
            potential: Cow::Owned(field.potential().to_vec()),
            per_weight: 1.0,
        }
    }
}

/// Looks for a path from `start` to `goal` within `zones` whose risk is at
/// most `max_risk` and whose length is at most `limit` metres; `planned` is
/// the plan that exceeded the budget. Fails only when the search is cancelled.
pub fn search(
    twin: &Twin,
    zones: &Zones,
    (start, goal): (Point, Point),
    params: &SearchParams,
    planned: &Plan,
    (max_risk, limit): (f64, f64),
    searcher: &mut Searcher<'_>,
) -> Result<Detour, crate::planner::PlanError> {
    // A twin with no obstacles has no risk, so never gets here.
    let density = Density::of(twin);
    let mut least = planned.clone();
    for mu in WEIGHTS {
        let weighed = SearchParams {
            algorithm: Algorithm::Astar,
            gamma: Gamma::new(mu * density.per_weight).expect("checked in Density::of"),
            w1: Weight::ONE,
            w2: Weight::ONE,
            cost_model: CostModel::PerMetre,
            ..*params
        };
        let space = SearchSpace::new(
            twin.grid(),
            zones.blocked(twin),
            &density.potential,
            &weighed,
        );
        let plan = searcher.plan_in(twin, &space, start, goal, &weighed)?;
        if plan.metrics.length > limit * (1.0 + 1e-12) {
            break;
        }
        if plan.exposure.risk <= max_risk {
            return Ok(Detour::Meets(plan));
        }
        if plan.exposure.risk < least.exposure.risk {
            least = plan;
        }
    }
    Ok(Detour::Exceeds(least))
}
