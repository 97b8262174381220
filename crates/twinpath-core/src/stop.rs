//! Cooperative cancellation of long core work, the one kind the project
//! has: searches look at a [`Stop`] every few thousand expansions
//! ([`crate::planner::search_until`]); site builds, imports, decodes and
//! renders between steps of bounded size (a band of rows, a zip entry, an
//! IFC element), and give up with [`Stopped`] once it is raised. The service
//! raises it when the request behind the work timed out or its client went
//! away, so the CPU comes free within one step of the answer.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The work was stopped: nobody waits for its answer any more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the work was stopped: its request timed out or its client went away")]
pub struct Stopped;

/// A flag that asks work to stop, shared by its clones: [`Stop::raise`] on
/// one is seen by all. [`Stop::never`] is never raised.
#[derive(Debug, Clone, Default)]
pub struct Stop(Option<Arc<AtomicBool>>);

impl Stop {
    /// A stop that is never raised (the CLI, tests, benchmarks).
    pub fn never() -> Stop {
        Stop(None)
    }

    /// A stop not raised yet, raised by [`Stop::raise`] on it or any clone.
    pub fn new() -> Stop {
        Stop(Some(Arc::new(AtomicBool::new(false))))
    }

    /// Asks the work to stop; no effect on [`Stop::never`].
    pub fn raise(&self) {
        if let Some(flag) = &self.0 {
            flag.store(true, Ordering::Relaxed);
        }
    }

    /// Whether the work should stop now: one relaxed load, cheap enough for
    /// a search's inner loop every few thousand expansions.
    #[inline]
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
    fn a_stop_is_raised_through_any_clone_and_never_otherwise() {
        let stop = Stop::new();
        let seen = stop.clone();
        assert_eq!(seen.check(), Ok(()));
        stop.raise();
        assert_eq!(seen.check(), Err(Stopped));
        let never = Stop::never();
        never.raise();
        assert!(!never.is_raised());
        assert_eq!(stop, seen);
        assert_ne!(stop, Stop::new());
        assert_ne!(stop, Stop::never());
    }
}
