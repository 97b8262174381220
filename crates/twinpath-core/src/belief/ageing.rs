//! Ageing evidence summed incrementally, so that bringing a twin's aged counts
//! to a moment costs the same however long the history.
//!
//! A reading of counts `n` at `t_i` with half-life `h` weighs
//! `n·2^(−(t−t_i)/h)` at `t`. Factored about an anchor `a`, that is
//! `2^(−(t−a)/h) · n·2^((t_i−a)/h)`: the second factor does not depend on `t`,
//! so it is summed once, when the reading arrives, and subtracted when it is
//! retracted. Readings are grouped by half-life, and time is cut into epochs
//! of [`EPOCH_HALF_LIVES`] half-lives, each its own anchor; so every summed
//! term is `n·2^x` with `x ∈ [0, 16)`, and no rebasing is ever needed.
//!
//! The sums are fixed point ([`FRACTION_BITS`] bits after the point), where
//! addition is associative: the sums, and so the aged counts read from them,
//! are a function of the set of readings held, not of the order they came
//! and went in. Retracting a reading gives, bit for bit, the counts of the
//! history without it, and replaying a history gives the counts it had.
//!
//! Against the recompute of every term ([`recompute`], the oracle of the
//! tests) the difference is a few units in the last place of the counts:
//! each term is rounded to 2^-56, and epochs whose every reading is more than
//! [`HORIZON_HALF_LIVES`] half-lives old (weight below 2^-128) are left out.
//! The one case summed from scratch is a clock set back behind the newest
//! ageing reading, where the recompute's weight of a reading "from the
//! future" is 1: [`Ageing::at`] then answers `None`.

use std::collections::{BTreeMap, HashMap};

use crate::belief::{Evidence, HalfLife};

/// Half-lives one epoch spans: each summed term is `n·2^x`, `0 ≤ x < 16`, so a
/// term is below 2^36 (trust is at most 10^6 < 2^20) and a sum of 2^35 terms
/// still fits an `i128` with [`FRACTION_BITS`] bits after the point.
pub const EPOCH_HALF_LIVES: f64 = 16.0;

/// Bits after the point of the fixed-point sums.
pub const FRACTION_BITS: i32 = 56;

/// Epochs that ended more than this many half-lives ago are left out of the
/// counts: their readings weigh less than 2^-128 of their counts.
pub const HORIZON_HALF_LIVES: f64 = 128.0;

/// Per-obstacle sums of dangerous and safe counts, fixed point.
type Sums = HashMap<usize, [i128; 2]>;

/// The ageing readings of one half-life.
#[derive(Debug, Clone)]
struct Group {
    /// The half-life, milliseconds.
    h_ms: f64,
    /// Milliseconds per epoch: at most [`EPOCH_HALF_LIVES`] half-lives, at least 1.
    span_ms: u64,
    /// Sums per epoch (its index: `t_i / span_ms`).
    epochs: BTreeMap<u64, Sums>,
    /// How many readings were made at each moment (ms): the newest tells
    /// whether the clock went back behind one.
    times: BTreeMap<u64, usize>,
}

impl Group {
    fn new(h: HalfLife) -> Group {
        let h_ms = h.seconds() * 1000.0;
        Group {
            h_ms,
            span_ms: ((EPOCH_HALF_LIVES * h_ms).floor() as u64).max(1),
            epochs: BTreeMap::new(),
            times: BTreeMap::new(),
        }
    }

    /// The fixed-point terms of counts `e` read at `at_ms`, in its epoch:
    /// `n·2^((t_i−a)/h)`, `a` the epoch's start.
    fn terms(&self, at_ms: u64, e: &Evidence) -> [i128; 2] {
        let x = (at_ms % self.span_ms) as f64 / self.h_ms;
        let w = x.exp2() * FRACTION_BITS_SCALE;
        [
            (e.dangerous() * w).round() as i128,
            (e.safe() * w).round() as i128,
        ]
    }

    /// Adds (`sign` 1) or subtracts (`sign` −1) one reading's terms.
    fn change(&mut self, at_ms: u64, evidence: &[(usize, Evidence)], sign: i128) {
        let epoch = at_ms / self.span_ms;
        let mut sums = self.epochs.remove(&epoch).unwrap_or_default();
        for (i, e) in evidence {
            let [d, s] = self.terms(at_ms, e);
            let sum = sums.entry(*i).or_insert([0, 0]);
            sum[0] += sign * d;
            sum[1] += sign * s;
            if *sum == [0, 0] {
                sums.remove(i);
            }
        }
        if !sums.is_empty() {
            self.epochs.insert(epoch, sums);
        }
    }

    /// Adds this group's counts aged to `now_ms` into `aged`.
    fn add_aged(&self, now_ms: u64, aged: &mut [[f64; 2]]) {
        let horizon = (HORIZON_HALF_LIVES * self.h_ms).ceil() as u64;
        let first = now_ms.saturating_sub(horizon.saturating_add(self.span_ms)) / self.span_ms;
        for (&epoch, sums) in self.epochs.range(first..) {
            let anchor = epoch * self.span_ms;
            let w = (-((now_ms - anchor) as f64) / self.h_ms).exp2() / FRACTION_BITS_SCALE;
            for (&i, &[d, s]) in sums {
                if let Some(a) = aged.get_mut(i) {
                    a[0] += d as f64 * w;
                    a[1] += s as f64 * w;
                }
            }
        }
    }
}

/// `2^FRACTION_BITS`.
const FRACTION_BITS_SCALE: f64 = 72_057_594_037_927_936.0;

/// The ageing readings of a history, summed by half-life and epoch; obstacles
/// by their index in the twin the evidence was indexed for.
#[derive(Debug, Clone, Default)]
pub struct Ageing {
    /// Groups by the bits of their half-life (ordered as the half-lives are).
    groups: BTreeMap<u64, Group>,
    /// Readings held.
    len: usize,
    /// How many readings held carry evidence on each obstacle.
    readings_on: BTreeMap<usize, usize>,
}

impl Ageing {
    /// No readings.
    pub fn new() -> Ageing {
        Ageing::default()
    }

    /// How many ageing readings are held (with or without evidence).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds a reading of half-life `h` made at `at_ms` with `evidence` by
    /// obstacle index.
    pub fn add(&mut self, h: HalfLife, at_ms: u64, evidence: &[(usize, Evidence)]) {
        let group = self
            .groups
            .entry(h.seconds().to_bits())
            .or_insert_with(|| Group::new(h));
        group.change(at_ms, evidence, 1);
        *group.times.entry(at_ms).or_insert(0) += 1;
        self.len += 1;
        for (i, _) in evidence {
            *self.readings_on.entry(*i).or_insert(0) += 1;
        }
    }

    /// The obstacles some reading held carries evidence on, ascending: those
    /// whose aged counts move with the clock.
    pub fn obstacles(&self) -> impl Iterator<Item = usize> + '_ {
        self.readings_on.keys().copied()
    }

    /// Takes away a reading added with the same arguments: the sums are
    /// then bit for bit those of the readings left.
    pub fn remove(&mut self, h: HalfLife, at_ms: u64, evidence: &[(usize, Evidence)]) {
        let key = h.seconds().to_bits();
        let Some(group) = self.groups.get_mut(&key) else {
            return;
        };
        // Never added: nothing to take away.
        let Some(n) = group.times.get_mut(&at_ms) else {
            return;
        };
        *n -= 1;
        if *n == 0 {
            group.times.remove(&at_ms);
        }
        group.change(at_ms, evidence, -1);
        self.len -= 1;
        for (i, _) in evidence {
            if let Some(n) = self.readings_on.get_mut(i) {
                *n -= 1;
                if *n == 0 {
                    self.readings_on.remove(i);
                }
            }
        }
        if group.times.is_empty() {
            self.groups.remove(&key);
        }
    }

    /// The aged counts `[dangerous, safe]` of each of `obstacles` obstacles
    /// at `now_ms`; `None` when the clock is behind a reading held (the
    /// caller then recomputes, [`recompute`]). Its cost grows with the
    /// obstacles and the half-lives in use, not with the readings.
    pub fn at(&self, now_ms: u64, obstacles: usize) -> Option<Vec<[f64; 2]>> {
        let behind = self
            .groups
            .values()
            .any(|g| g.times.last_key_value().is_some_and(|(&t, _)| t > now_ms));
        if behind {
            return None;
        }
        let mut aged = vec![[0.0, 0.0]; obstacles];
        for group in self.groups.values() {
            group.add_aged(now_ms, &mut aged);
        }
        Some(aged)
    }
}

/// The aged counts at `now_ms` summed term by term over `readings` (half-life,
/// time, evidence by obstacle index), in their order: each weighed
/// `2^(−max(0, now−t_i)/h)`. What [`Ageing::at`] is checked against, and
/// what it falls back to when the clock went back.
pub fn recompute<'a>(
    readings: impl IntoIterator<Item = (HalfLife, u64, &'a [(usize, Evidence)])>,
    now_ms: u64,
    obstacles: usize,
) -> Vec<[f64; 2]> {
    let mut aged = vec![[0.0, 0.0]; obstacles];
    for (h, at_ms, evidence) in readings {
        let w = h.weight(now_ms.saturating_sub(at_ms) as f64 / 1000.0);
        for &(i, e) in evidence {
            let [d, s] = e.weighed(w);
            aged[i][0] += d;
            aged[i][1] += s;
        }
    }
    aged
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::belief::{Score, Trust};

    fn evidence(i: usize, s: f64, n: f64) -> Vec<(usize, Evidence)> {
        vec![(
            i,
            Evidence::of(Score::new(s).unwrap(), Trust::new(n).unwrap()),
        )]
    }

    #[test]
    fn the_scale_is_two_to_the_fraction_bits() {
        assert_eq!(FRACTION_BITS_SCALE, 2f64.powi(FRACTION_BITS));
    }

    #[test]
    fn one_reading_halves_each_half_life() {
        let h = HalfLife::new(10.0).unwrap();
        let mut a = Ageing::new();
        let t0 = 1_800_000_000_123;
        a.add(h, t0, &evidence(1, 1.0, 8.0));
        for (dt_s, want) in [
            (0, 8.0),
            (10, 4.0),
            (30, 1.0),
            (1000, 8.0 * 2f64.powi(-100)),
        ] {
            let aged = a.at(t0 + dt_s * 1000, 3).unwrap();
            assert!((aged[1][0] - want).abs() <= 1e-13 * want, "{dt_s} s");
            assert_eq!((aged[0], aged[1][1], aged[2]), ([0.0; 2], 0.0, [0.0; 2]));
        }
        // Far past the horizon the reading is left out: its weight is 2^-12800.
        assert_eq!(a.at(t0 + 128_000_000, 3).unwrap()[1], [0.0, 0.0]);
        // A clock behind the reading: the caller recomputes.
        assert!(a.at(t0 - 1, 3).is_none());
        assert_eq!(a.obstacles().collect::<Vec<_>>(), [1]);
        a.remove(h, t0, &evidence(1, 1.0, 8.0));
        assert!(a.is_empty() && a.groups.is_empty() && a.obstacles().next().is_none());
        assert_eq!(a.at(t0 - 1, 3).unwrap(), vec![[0.0; 2]; 3]);
    }

    #[test]
    fn tiny_and_huge_half_lives_stay_finite() {
        let mut a = Ageing::new();
        for h in [1e-9, 1e-3, 3.2e9] {
            a.add(HalfLife::new(h).unwrap(), 5_000, &evidence(0, 0.5, 1e6));
        }
        let aged = a.at(5_000, 1).unwrap()[0];
        assert!((aged[0] - 1.5e6).abs() < 1e-6, "{aged:?}");
        let later = a.at(6_000, 1).unwrap()[0];
        assert!(
            later[0].is_finite() && (later[0] - 5e5).abs() < 1e-3,
            "{later:?}"
        );
    }
}
