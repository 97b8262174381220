//! Range-checked parameters — trust, scores, γ, weights, radii, half-lives —
//! parse through serde, so a value out of range never exists past the edge.
//!
//! serde reports every failed parse as a message. A value of the right type
//! but out of range is a different fault (422) from a body of the wrong shape
//! (400), so a newtype's `Deserialize` records its [`OutOfRange`] as a typed
//! value beside the message, and [`capture`] hands it to whoever ran the
//! parse. Deserialisation is synchronous, so the record never leaves the
//! thread of the parse that made it.

use std::cell::RefCell;
use std::fmt::Display;

use serde::{Deserialize, Deserializer};

/// A value of the right type outside its range: what the parameter's own
/// check said.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct OutOfRange(pub String);

thread_local! {
    static FIRST: RefCell<Option<OutOfRange>> = const { RefCell::new(None) };
}

/// Deserialises an `f64` and checks it with `new`: the body of every
/// range-checked newtype's `Deserialize`. A refusal is recorded for
/// [`capture`] and fails the parse with the same message.
pub fn deserialize<'de, D, T, E>(d: D, new: impl FnOnce(f64) -> Result<T, E>) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    E: Display,
{
    let value = f64::deserialize(d)?;
    new(value).map_err(|e| {
        let message = e.to_string();
        FIRST.with(|f| {
            f.borrow_mut()
                .get_or_insert_with(|| OutOfRange(message.clone()));
        });
        serde::de::Error::custom(message)
    })
}

/// Runs `parse`, returning its result and the first value it found out of
/// range, if any.
pub fn capture<T>(parse: impl FnOnce() -> T) -> (T, Option<OutOfRange>) {
    FIRST.with(|f| f.borrow_mut().take());
    let result = parse();
    (result, FIRST.with(|f| f.borrow_mut().take()))
}

/// `impl Deserialize` for a newtype checked by `$new: fn(f64) -> Result<_, _>`:
/// a value out of range fails to parse and is recorded for [`capture`].
#[macro_export]
#[doc(hidden)]
macro_rules! range_checked {
    ($ty:ty, $new:expr) => {
        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                $crate::param::deserialize(d, $new)
            }
        }
    };
}
pub use range_checked;

#[cfg(test)]
mod tests {
    use super::*;

    /// A parameter in [0, 1], as the real ones are declared.
    #[derive(Debug)]
    struct Unit(f64);

    fn unit(v: f64) -> Result<Unit, String> {
        match (0.0..=1.0).contains(&v) {
            true => Ok(Unit(v)),
            false => Err(format!("unit must be in [0, 1], got {v}")),
        }
    }

    range_checked!(Unit, unit);

    #[test]
    fn a_value_out_of_range_is_told_apart_from_a_wrong_type() {
        let (r, range) = capture(|| serde_json::from_str::<Unit>("1.5"));
        assert!(r.is_err());
        assert_eq!(range.map(|r| r.0), Some(unit(1.5).unwrap_err()));
        let (r, range) = capture(|| serde_json::from_str::<Unit>("\"high\""));
        assert!(r.is_err() && range.is_none());
        let (r, range) = capture(|| serde_json::from_str::<Unit>("0.25"));
        assert_eq!(r.unwrap().0, 0.25);
        assert!(range.is_none(), "a good parse leaves nothing behind");
    }
}
