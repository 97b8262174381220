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
    // `-0` is zero: adding +0 turns −0.0 into +0.0 (IEEE 754) and changes
    // no other value, so a `-0` sent never comes back as `-0.0`.
    let value = f64::deserialize(d)? + 0.0;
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

/// A string of at most `MAX` characters (Unicode scalar values, as JSON
/// Schema's `maxLength` counts them, so at most `4·MAX` bytes): free text a client sends
/// (a session's name, a source, an obstacle id) is bounded where it is
/// parsed, so one field cannot fill the server's memory. A longer one fails
/// the parse, recorded for [`capture`] as out of range (422, naming the
/// field), like any range-checked value.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(transparent)]
pub struct Text<const MAX: usize>(String);

impl<const MAX: usize> Text<MAX> {
    /// `text`, when it is at most `MAX` characters.
    pub fn new(text: String) -> Result<Text<MAX>, OutOfRange> {
        match chars_over(&text, MAX) {
            None => Ok(Text(text)),
            Some(len) => Err(too_long(len, MAX)),
        }
    }

    /// The string.
    pub fn into_inner(self) -> String {
        self.0
    }

    /// The string, borrowed.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// The length in characters of `text` when it is over `max` (counted
/// without reading further than needed when the bytes alone settle it).
pub fn chars_over(text: &str, max: usize) -> Option<usize> {
    if text.len() <= max {
        return None;
    }
    let len = text.chars().count();
    (len > max).then_some(len)
}

/// The refusal of a text of `len` characters where `max` are allowed.
pub fn too_long(len: usize, max: usize) -> OutOfRange {
    OutOfRange(format!(
        "{len} characters of text where at most {max} are allowed"
    ))
}

impl<const MAX: usize> std::borrow::Borrow<str> for Text<MAX> {
    fn borrow(&self) -> &str {
        &self.0
    }
}

impl<const MAX: usize> std::ops::Deref for Text<MAX> {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl<'de, const MAX: usize> Deserialize<'de> for Text<MAX> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Text::new(text).map_err(|e| {
            let message = e.0.clone();
            FIRST.with(|f| {
                f.borrow_mut().get_or_insert(e);
            });
            serde::de::Error::custom(message)
        })
    }
}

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

    #[test]
    fn minus_zero_reads_as_zero() {
        let (r, _) = capture(|| serde_json::from_str::<Unit>("-0"));
        let v = r.unwrap().0;
        assert!(v == 0.0 && v.is_sign_positive(), "{v}");
    }

    #[test]
    fn a_text_over_its_limit_is_out_of_range_and_one_at_it_is_kept() {
        let (r, range) = capture(|| serde_json::from_str::<Text<4>>("\"abcd\""));
        assert_eq!(r.unwrap().as_str(), "abcd");
        assert!(range.is_none());
        // Characters are counted, as JSON Schema's `maxLength` counts them:
        // four in eight bytes fit, five do not.
        let (r, _) = capture(|| serde_json::from_str::<Text<4>>("\"éééé\""));
        assert_eq!(r.unwrap().as_str(), "éééé");
        let (r, range) = capture(|| serde_json::from_str::<Text<4>>("\"aéééé\""));
        assert!(r.is_err());
        assert_eq!(range, Some(too_long(5, 4)));
    }
}
