//! Per-obstacle distances, the summed repulsive potential and clearance (`docs/method.md`, "The potential field").
//!
//! The potential is the *sum* `F(x) = Σ_i λ_i · exp(−D_i(x))`, truncated per term
//! at an explicit influence radius `R` (see [`potential`] for the exact form and
//! its error bound). The same pass records the distance to the nearest footprint
//! wherever it is below `R`, which the clearance metrics read (a room's
//! footprint does not count: the robot drives in rooms, it does not pass them).

pub mod potential;

pub use potential::{InfluenceRadius, PotentialField};
