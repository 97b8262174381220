//! When a route too dangerous now clears: the earliest moment, to within
//! [`STEP_MS`], at which the plan the same request would get meets its budget,
//! on beliefs aged to that moment with nothing new said.
//!
//! Readings with a half-life fade toward the prior (`src/ageing.rs`), so a
//! busy reading's danger falls with time. The search probes moments after
//! `now`: 1, 2, 4, … minutes on, up to [`DOUBLINGS`] doublings (about 91
//! days, [`HORIZON_MS`]), until one clears; then it halves the last bracket
//! until it is a minute wide and answers its clear end. A route that clears
//! after `T` minutes takes `2⌈log2 T⌉` probes (one when `T ≤ 1`), 34 at the
//! most; each probe is the whole verdict at that moment — the plan, and when
//! its risk is over budget the shortest path (reused while the active
//! keep-outs stay the same) and the risk-budget search — so at most
//! `2 + WEIGHTS.len()` searches.
//!
//! Halving assumes that a route, once clear, stays clear: true when every
//! ageing reading is more alarming than the prior it fades to. Otherwise the
//! moment answered still clears, and the moment a minute before it does not,
//! but an earlier clear spell may have been stepped over. A moment the
//! ageing sums cannot answer (the clock was set back behind a reading) counts
//! as not clear.

use crate::planner::PlanError;
use crate::site::Point;
use crate::twin::Twin;

use super::rules::Safety;
use super::searcher::Searcher;
use super::verdict::{Refusal, Shortest, judge};
use crate::belief::ageing::Ageing;
use crate::planner::SearchParams;

/// The precision of `clears_at`, and the first step: a minute.
pub const STEP_MS: u64 = 60_000;
/// Doublings of the step before the search gives up.
pub const DOUBLINGS: u32 = 17;
/// How far ahead the search looks: `STEP_MS · 2^DOUBLINGS`, about 91 days.
pub const HORIZON_MS: u64 = STEP_MS << DOUBLINGS;

/// How the twin's beliefs change with nothing new said: the ageing readings'
/// sums, and the moment the twin was aged to.
#[derive(Debug, Clone, Copy)]
pub struct Fading<'a> {
    /// The sums, by obstacle index of the twin.
    pub ageing: &'a Ageing,
    /// Milliseconds since the Unix epoch the twin's beliefs are of.
    pub now_ms: u64,
}

/// What is asked at each moment: the request's endpoints, search and rules.
#[derive(Debug, Clone, Copy)]
pub struct Moment<'a> {
    /// Start and goal, metres.
    pub ends: (Point, Point),
    /// The request's search.
    pub params: &'a SearchParams,
    /// The request's rules.
    pub safety: &'a Safety,
}

/// The earliest moment after `fading.now_ms`, to within [`STEP_MS`], at which
/// `moment` meets its budget on `twin` aged by `fading`; `None` when it does
/// not within [`HORIZON_MS`] or nothing ages. Fails only when cancelled.
pub fn search(
    twin: &Twin,
    fading: Fading<'_>,
    moment: &Moment<'_>,
    searcher: &mut Searcher<'_>,
) -> Result<Option<u64>, PlanError> {
    if fading.ageing.is_empty() {
        return Ok(None);
    }
    let mut probe = Probe {
        twin: twin.clone(),
        fading,
        moment,
        shortest: None,
    };
    let now = fading.now_ms;
    let mut unclear = now;
    let mut clear = None;
    for k in 0..=DOUBLINGS {
        let t = now + (STEP_MS << k);
        if probe.clears(t, searcher)? {
            clear = Some(t);
            break;
        }
        unclear = t;
    }
    let Some(mut clear) = clear else {
        return Ok(None);
    };
    while clear - unclear > STEP_MS {
        let mid = unclear + (clear - unclear) / 2;
        if probe.clears(mid, searcher)? {
            clear = mid;
        } else {
            unclear = mid;
        }
    }
    Ok(Some(clear))
}

/// A copy of the twin, aged to each moment probed.
struct Probe<'a> {
    twin: Twin,
    fading: Fading<'a>,
    moment: &'a Moment<'a>,
    shortest: Option<Shortest>,
}

impl Probe<'_> {
    /// Whether the route meets its budget at `t_ms`.
    fn clears(&mut self, t_ms: u64, searcher: &mut Searcher<'_>) -> Result<bool, PlanError> {
        let n = self.twin.site().obstacles().len();
        let Some(aged) = self.fading.ageing.at(t_ms, n) else {
            return Ok(false);
        };
        self.twin.set_aged(&aged);
        searcher.effort.probes += 1;
        let m = self.moment;
        match judge(
            &self.twin,
            m.ends,
            m.params,
            m.safety,
            false,
            &mut self.shortest,
            searcher,
        ) {
            Ok(_) => Ok(true),
            Err(Refusal::KeptOut(k)) if matches!(k.error, PlanError::Cancelled { .. }) => {
                Err(k.error)
            }
            Err(_) => Ok(false),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::{MaxRisk, assess};
    use crate::stop::Stop;

    const NOW: u64 = 1_800_000_000_000;

    /// Whether the verdict at `t_ms` meets `safety`.
    fn clear_at(twin: &Twin, ageing: &Ageing, t_ms: u64, moment: &Moment<'_>) -> bool {
        let mut at = twin.clone();
        at.set_aged(&ageing.at(t_ms, 3).unwrap());
        let mut scratch = crate::planner::Scratch::new();
        let never = Stop::never();
        let mut searcher = Searcher::new(&mut scratch, &never);
        let (ends, params, safety) = (moment.ends, moment.params, moment.safety);
        judge(&at, ends, params, safety, false, &mut None, &mut searcher).is_ok()
    }

    #[test]
    fn fading_danger_clears_within_a_minute_of_the_moment_said_in_the_probes_said() {
        let ends = (Point::new(1.0, 3.0), Point::new(9.0, 3.0));
        let params = SearchParams::default();
        let mut twin = crate::scenario::corridor();
        let mut scratch = crate::planner::Scratch::new();
        let calm = twin.plan(ends.0, ends.1, &params, &mut scratch).unwrap();
        let ageing = crate::scenario::corridor_busy_welding(NOW);
        twin.set_aged(&ageing.at(NOW, 3).unwrap());
        let fading = Fading {
            ageing: &ageing,
            now_ms: NOW,
        };
        for (budget, clears) in [(2.0, true), (0.3, false)] {
            let safety = Safety {
                max_risk: Some(MaxRisk::new(budget * calm.exposure.risk).unwrap()),
                ..Safety::default()
            };
            let never = Stop::never();
            let mut searcher = Searcher::new(&mut scratch, &never);
            let refusal = assess(
                &twin,
                ends,
                &params,
                &safety,
                false,
                Some(fading),
                &mut searcher,
            );
            let Err(Refusal::TooDangerous(d)) = refusal else {
                panic!("busy welding by the door is too dangerous: {refusal:?}");
            };
            let probes = searcher.effort.probes;
            // Each verdict: the plan, the shortest path, six detour weights.
            assert!(searcher.effort.searches <= 8 * (1 + probes));
            let moment = Moment {
                ends,
                params: &params,
                safety: &safety,
            };
            match d.clears_at_ms {
                Some(t) => {
                    assert!(clears, "below the prior's risk it never clears");
                    let minutes = (t - NOW) as f64 / STEP_MS as f64;
                    assert!(
                        probes <= (2 * minutes.log2().ceil() as u32).max(1),
                        "{probes} probes for {minutes} min"
                    );
                    assert!(clear_at(&twin, &ageing, t, &moment));
                    assert!(!clear_at(&twin, &ageing, t - STEP_MS, &moment));
                }
                None => {
                    assert!(!clears);
                    assert_eq!(probes, DOUBLINGS + 1, "every doubling, no halving");
                    assert!(!clear_at(&twin, &ageing, NOW + HORIZON_MS, &moment));
                }
            }
        }
    }
}
