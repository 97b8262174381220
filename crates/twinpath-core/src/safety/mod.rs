//! Safety verdicts: what a plan passes, whether it may pass it, and when it
//! could (`docs/method.md`, "Safety verdicts").
//!
//! Every plan reports its exposure per obstacle and its risk
//! ([`crate::planner::exposure`]). On top of the plan, [`assess`] applies two
//! rules a site safety officer sets:
//!
//! - **keep-out zones** ([`keepout`]): obstacles believed dangerous enough are
//!   as lethal as walls, with a margin; a start, goal or route they close is
//!   refused naming them;
//! - **a risk budget** `max_risk`: a plan whose risk exceeds it gives way to a
//!   detour that meets it, at most `max_detour` times as long as the shortest
//!   path ([`detour`]), or is refused as too dangerous with the least risky
//!   path found and, when readings age, the moment the route clears
//!   ([`clears`]).
//!
//! Pure and synchronous like the rest of the core: the service calls
//! [`assess`] on a snapshot of a session's twin.

pub mod clears;
pub mod detour;
pub mod keepout;
pub mod rules;
pub mod searcher;
pub mod verdict;

pub use clears::Fading;
pub use keepout::{Keepout, KeptOut, Zones};
pub use rules::{DEFAULT_MAX_DETOUR, MAX_MAX_DETOUR, MaxDetour, MaxRisk, Safety};
pub use searcher::{Effort, Searcher};
pub use verdict::{CONTRIBUTORS_SHARE, Danger, Refusal, Verdict, contributors};

use crate::planner::SearchParams;
use crate::site::Point;
use crate::twin::Twin;

/// Plans from `start` to `goal` on `twin` under `safety`: within its keep-out
/// zones, and within its risk budget by a detour when the plan exceeds it.
/// With `baseline`, the A* baseline within the same zones too. A route too
/// dangerous carries, when `fading` is given, the moment it clears.
pub fn assess(
    twin: &Twin,
    ends: (Point, Point),
    params: &SearchParams,
    safety: &Safety,
    baseline: bool,
    fading: Option<Fading<'_>>,
    searcher: &mut Searcher<'_>,
) -> Result<Verdict, Refusal> {
    let mut shortest = None;
    match verdict::judge(
        twin,
        ends,
        params,
        safety,
        baseline,
        &mut shortest,
        searcher,
    ) {
        Err(Refusal::TooDangerous(mut danger)) => {
            if let Some(fading) = fading {
                let moment = clears::Moment {
                    ends,
                    params,
                    safety,
                };
                danger.clears_at_ms = clears::search(twin, fading, &moment, searcher)?;
            }
            Err(Refusal::TooDangerous(danger))
        }
        other => other,
    }
}
