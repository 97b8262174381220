//! Cooperative cancellation of long core work: site builds, imports,
//! decodes and renders look at a [`Stop`] between steps of bounded size
//! (a band of rows, a zip entry, an IFC element) and give up with
//! [`Stopped`] once it is raised. The service raises it when the request
//! behind the work timed out or its client went away, so the CPU comes free
//! within one step of the answer. Searches take the flag itself
//! ([`crate::planner::search_until`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The work was stopped: nobody waits for its answer any more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the work was stopped: its request timed out or its client went away")]
pub struct Stopped;

/// A flag that asks work to stop; [`Stop::never`] is never raised.
#[derive(Debug, Clone, Default)]
pub struct Stop(Option<Arc<AtomicBool>>);

impl Stop {
    /// A stop that is never raised (the CLI, tests, benchmarks).
    pub fn never() -> Stop {
        Stop(None)
    }

    /// Raised when `flag` is.
    pub fn on(flag: Arc<AtomicBool>) -> Stop {
        Stop(Some(flag))
    }

    /// Whether the work should stop now.
    pub fn is_raised(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Stopped)` once raised: `stop.check()?` between steps.
    pub fn check(&self) -> Result<(), Stopped> {
        if self.is_raised() {
            Err(Stopped)
        } else {
            Ok(())
        }
    }
}

impl PartialEq for Stop {
    /// The same flag (or both never raised).
    fn eq(&self, other: &Stop) -> bool {
        match (&self.0, &other.0) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (a, b) => a.is_none() && b.is_none(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_is_raised_with_its_flag_and_never_otherwise() {
        let flag = Arc::new(AtomicBool::new(false));
        let stop = Stop::on(flag.clone());
        assert_eq!(stop.check(), Ok(()));
        flag.store(true, Ordering::Relaxed);
        assert_eq!(stop.check(), Err(Stopped));
        assert!(!Stop::never().is_raised());
        assert_eq!(stop, stop.clone());
        assert_ne!(stop, Stop::never());
    }
}
