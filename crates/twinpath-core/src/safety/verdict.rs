//! One moment's verdict on a plan: within the keep-out zones, and within the
//! risk budget by a detour when the plan exceeds it, or refused.

use super::detour::{self, Detour};
use super::keepout::{KeptOut, Zones};
use super::rules::{MaxRisk, Safety};
use super::searcher::Searcher;
use crate::planner::exposure::{Exposure, ExposureReport};
use crate::planner::{Algorithm, PlanError, SearchParams};
use crate::site::Point;
use crate::twin::{Plan, Twin};

/// Share of the risk the contributors of a refusal make up, most exposed first.
pub const CONTRIBUTORS_SHARE: f64 = 0.9;

/// A plan that meets the rules.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The path answered: the plan, or the detour that meets the budget.
    pub plan: Plan,
    /// The search that found it.
    pub algorithm: Algorithm,
    /// The A* baseline within the same zones, when asked for.
    pub baseline: Option<Plan>,
    /// Obstacles whose keep-out is active, by index.
    pub keepout: Vec<usize>,
    /// Whether `plan` is a detour the budget asked for.
    pub detour: bool,
}

/// A route too dangerous for the budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Danger {
    /// The least risk found.
    pub risk: f64,
    /// The budget.
    pub max_risk: f64,
    /// The obstacles that make up [`CONTRIBUTORS_SHARE`] of that risk, most exposed first.
    pub obstacles: Vec<Exposure>,
    /// The least risky path found, for display.
    pub path: Plan,
    /// Obstacles whose keep-out is active, by index.
    pub keepout: Vec<usize>,
    /// The earliest moment (ms since the Unix epoch, to within a minute) the
    /// route meets the budget as beliefs age, if it does within the search's horizon (`clears.rs`).
    pub clears_at_ms: Option<u64>,
}

/// Why no plan is answered.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// The plan failed, within keep-out zones or not.
    KeptOut(KeptOut),
    /// Every path found exceeds the risk budget.
    TooDangerous(Box<Danger>),
}

impl From<KeptOut> for Refusal {
    fn from(k: KeptOut) -> Refusal {
        Refusal::KeptOut(k)
    }
}

impl From<PlanError> for Refusal {
    fn from(e: PlanError) -> Refusal {
        Refusal::KeptOut(e.into())
    }
}

/// The shortest path's length within a set of active keep-outs.
#[derive(Debug, Clone, PartialEq)]
pub struct Shortest {
    keepout: Vec<usize>,
    length: f64,
}

/// The verdict at the twin's own moment, without `clears_at`; `shortest`
/// keeps the shortest path's length between calls whose zones are the same.
pub fn judge(
    twin: &Twin,
    ends: (Point, Point),
    params: &SearchParams,
    safety: &Safety,
    baseline: bool,
    shortest: &mut Option<Shortest>,
    searcher: &mut Searcher<'_>,
) -> Result<Verdict, Refusal> {
    let zones = Zones::of(twin, safety.keepout);
    let plan = searcher.plan_within(twin, &zones, ends, params)?;
    let baseline = match baseline {
        true => Some(searcher.plan_within(twin, &zones, ends, &params.baseline())?),
        false => None,
    };
    let over = safety
        .max_risk
        .map(MaxRisk::get)
        .filter(|max| plan.exposure.risk > *max);
    let Some(max_risk) = over else {
        return Ok(Verdict {
            plan,
            algorithm: params.algorithm,
            baseline,
            keepout: zones.active,
            detour: false,
        });
    };
    let length = match (&baseline, &*shortest) {
        (Some(b), _) => b.metrics.length,
        (None, Some(s)) if s.keepout == zones.active => s.length,
        _ => {
            searcher
                .plan_within(twin, &zones, ends, &params.baseline())?
                .metrics
                .length
        }
    };
    *shortest = Some(Shortest {
        keepout: zones.active.clone(),
        length,
    });
    let limit = (max_risk, safety.max_detour.get() * length);
    match detour::search(twin, &zones, ends, params, &plan, limit, searcher)? {
        Detour::Meets(detour) => Ok(Verdict {
            plan: detour,
            algorithm: Algorithm::Astar,
            baseline,
            keepout: zones.active,
            detour: true,
        }),
        Detour::Exceeds(least) => Err(Refusal::TooDangerous(Box::new(Danger {
            risk: least.exposure.risk,
            max_risk,
            obstacles: contributors(&least.exposure),
            path: least,
            keepout: zones.active,
            clears_at_ms: None,
        }))),
    }
}

/// The most exposed obstacles that together make up [`CONTRIBUTORS_SHARE`] of the risk.
pub fn contributors(report: &ExposureReport) -> Vec<Exposure> {
    let mut sum = 0.0;
    report
        .exposure
        .iter()
        .take_while(|e| {
            let before = sum;
            sum += e.exposure;
            before < CONTRIBUTORS_SHARE * report.risk
        })
        .cloned()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str, exposure: f64) -> Exposure {
        Exposure {
            id: id.into(),
            mean: 0.5,
            closest: 0.1,
            within: 1.0,
            exposure,
            obstacle: 0,
        }
    }

    #[test]
    fn contributors_are_the_most_exposed_making_up_ninety_percent() {
        let report = |xs: &[(&str, f64)]| ExposureReport {
            exposure: xs.iter().map(|&(id, x)| entry(id, x)).collect(),
            risk: xs.iter().map(|x| x.1).sum(),
        };
        let names = |r: &ExposureReport| -> Vec<String> {
            contributors(r).into_iter().map(|e| e.id).collect()
        };
        assert_eq!(
            names(&report(&[("weld", 0.8), ("wall", 0.15), ("door", 0.05)])),
            ["weld", "wall"]
        );
        assert_eq!(names(&report(&[("weld", 0.95), ("wall", 0.05)])), ["weld"]);
        assert_eq!(
            names(&report(&[("a", 0.3), ("b", 0.3), ("c", 0.3), ("d", 0.1)])),
            ["a", "b", "c"]
        );
        assert!(names(&report(&[])).is_empty());
    }
}
