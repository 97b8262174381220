//! The rules a plan must meet: a risk budget, the longest detour it may ask
//! for, and keep-out zones; each a range-checked parameter.

use serde::Serialize;

use super::keepout::Keepout;

/// `max_detour` when none is given: the 3× the shortest path.
pub const DEFAULT_MAX_DETOUR: f64 = 3.0;
/// Largest `max_detour`.
pub const MAX_MAX_DETOUR: f64 = 100.0;
/// The most risk a plan may carry; finite, ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct MaxRisk(f64);

impl MaxRisk {
    /// Parses a budget.
    pub fn new(value: f64) -> Result<MaxRisk, String> {
        if value.is_finite() && value >= 0.0 {
            Ok(MaxRisk(value))
        } else {
            Err(format!("max_risk must be a finite number ≥ 0, got {value}"))
        }
    }

    /// The budget.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// How many times the shortest path's length a detour may be; in [1, 100].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct MaxDetour(f64);

impl MaxDetour {
    /// Parses a multiple.
    pub fn new(value: f64) -> Result<MaxDetour, String> {
        if value.is_finite() && (1.0..=MAX_MAX_DETOUR).contains(&value) {
            Ok(MaxDetour(value))
        } else {
            Err(format!(
                "max_detour must be a number in [1, 100], got {value}"
            ))
        }
    }

    /// The multiple.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl Default for MaxDetour {
    fn default() -> Self {
        MaxDetour(DEFAULT_MAX_DETOUR)
    }
}

crate::param::range_checked!(MaxRisk, MaxRisk::new);
crate::param::range_checked!(MaxDetour, MaxDetour::new);

/// The rules a plan must meet.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Safety {
    /// The risk budget; none: any risk is answered.
    pub max_risk: Option<MaxRisk>,
    /// The longest detour the budget may ask for, as a multiple of the shortest path.
    pub max_detour: MaxDetour,
    /// The keep-out rule; none: no zones.
    pub keepout: Option<Keepout>,
}
