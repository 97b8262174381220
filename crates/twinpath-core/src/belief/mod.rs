//! Beta–Bernoulli beliefs about each obstacle's danger (`docs/method.md`, "Danger as belief").
//!
//! "Is obstacle *i* dangerous now?" is a Bernoulli variable with `p ~ Beta(α, β)`.
//! A danger score `s ∈ [0, 1]` read with trust `N` is the mean of `N` virtual
//! trials and adds the pseudo-counts `N·s` to α and `N·(1−s)` to β. Because α, β
//! never fall below the prior's, the posterior mean stays strictly inside (0, 1)
//! and a hallucinated 0 or 1 can never lock a belief.
//!
//! Evidence may age: read with a half-life `h`, a reading weighs
//! `N·2^(−age/h)`, so the belief drifts back to its prior. A belief holds the
//! aged counts it is given for the moment asked ([`Belief::set_aged`]), never
//! summed into; they come from exact sums kept as readings come and go
//! ([`ageing`]), so retraction and replay stay exact.
//!
//! Counts are summed in 64.64 fixed point, where addition is associative: any
//! order of observations gives the same α, β to the last bit, and retracting an
//! [`Evidence`] restores them bit for bit (`docs/method.md`, "Chaining and exact retraction").

use serde::{Deserialize, Serialize};
use statrs::distribution::{Beta, ContinuousCDF};
use thiserror::Error;

use crate::site::{GainRule, Prior};

pub mod ageing;

/// Trust `N` when a session names none: the paper's value.
pub const DEFAULT_TRUST: f64 = 5.0;

/// Largest trust accepted: far beyond any sensible weighting, and small enough
/// that fixed-point counts cannot overflow.
pub const MAX_TRUST: f64 = 1e6;

/// Why a reading could not be fused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BeliefError {
    /// A score outside [0, 1] or not finite.
    #[error("score must be a finite number in [0, 1], got {0}")]
    Score(f64),
    /// A trust that is not a number in (0, [`MAX_TRUST`]].
    #[error("trust must be a number in (0, 1e6], got {0}")]
    Trust(f64),
    /// A half-life that is not a number in (0, [`MAX_HALF_LIFE_S`]].
    #[error("half_life_s must be a number of seconds in (0, 3.2e9], got {0}")]
    HalfLife(f64),
    /// A retraction of counts this belief does not hold.
    #[error("cannot retract evidence the belief does not hold")]
    NotHeld,
}

/// A danger score in [0, 1]: 0 certainly safe, 1 certainly dangerous.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Score(f64);

impl Score {
    /// Parses a score; NaN, infinities and values outside [0, 1] are errors.
    pub fn new(value: f64) -> Result<Self, BeliefError> {
        if value.is_finite() && (0.0..=1.0).contains(&value) {
            Ok(Score(value))
        } else {
            Err(BeliefError::Score(value))
        }
    }

    /// The score.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// Trust `N`: how many virtual trials one reading weighs; in (0, [`MAX_TRUST`]].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Trust(f64);

impl Trust {
    /// Parses a trust value.
    pub fn new(value: f64) -> Result<Self, BeliefError> {
        if value.is_finite() && value > 0.0 && value <= MAX_TRUST {
            Ok(Trust(value))
        } else {
            Err(BeliefError::Trust(value))
        }
    }

    /// The trust.
    pub fn get(self) -> f64 {
        self.0
    }
}

crate::param::range_checked!(Score, Score::new);
crate::param::range_checked!(Trust, Trust::new);
crate::param::range_checked!(HalfLife, HalfLife::new);

impl Default for Trust {
    fn default() -> Self {
        Trust(DEFAULT_TRUST)
    }
}

/// Longest half-life accepted, seconds: a hundred years, beyond any site.
pub const MAX_HALF_LIFE_S: f64 = 3.2e9;

/// How fast a reading's weight halves, seconds; in (0, [`MAX_HALF_LIFE_S`]].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct HalfLife(f64);

impl HalfLife {
    /// Parses a half-life in seconds.
    pub fn new(seconds: f64) -> Result<Self, BeliefError> {
        if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_HALF_LIFE_S {
            Ok(HalfLife(seconds))
        } else {
            Err(BeliefError::HalfLife(seconds))
        }
    }

    /// The half-life, seconds.
    pub fn seconds(self) -> f64 {
        self.0
    }

    /// `2^(−age/h)`: the weight of a reading `age_s` seconds old; 1 for a
    /// reading from the future (a clock set back), never more.
    pub fn weight(self, age_s: f64) -> f64 {
        (-age_s.max(0.0) / self.0).exp2()
    }
}

impl From<HalfLife> for f64 {
    fn from(h: HalfLife) -> f64 {
        h.0
    }
}

/// The pseudo-counts one reading added; keep it to retract the reading. Both
/// counts lie in [0, [`MAX_TRUST`]]; deserialising checks that again.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawEvidence")]
pub struct Evidence {
    dangerous: f64,
    safe: f64,
}

#[derive(Deserialize)]
struct RawEvidence {
    dangerous: f64,
    safe: f64,
}

impl TryFrom<RawEvidence> for Evidence {
    type Error = String;

    fn try_from(r: RawEvidence) -> Result<Self, String> {
        let ok = |v: f64| v.is_finite() && (0.0..=MAX_TRUST).contains(&v);
        if ok(r.dangerous) && ok(r.safe) {
            Ok(Evidence {
                dangerous: r.dangerous,
                safe: r.safe,
            })
        } else {
            Err(format!(
                "evidence counts must be in [0, 1e6], got {} and {}",
                r.dangerous, r.safe
            ))
        }
    }
}

impl Evidence {
    /// The counts a score read with `trust` adds.
    pub fn of(score: Score, trust: Trust) -> Evidence {
        Evidence {
            dangerous: trust.0 * score.0,
            safe: trust.0 * (1.0 - score.0),
        }
    }

    /// Added to α: `N·s`.
    pub fn dangerous(&self) -> f64 {
        self.dangerous
    }

    /// Added to β: `N·(1−s)`.
    pub fn safe(&self) -> f64 {
        self.safe
    }

    /// These counts weighed by `w` (an aged reading's `2^(−age/h)`).
    pub fn weighed(&self, w: f64) -> [f64; 2] {
        [self.dangerous * w, self.safe * w]
    }
}

/// Posterior over one obstacle's danger: its prior plus the evidence so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belief {
    prior: Prior,
    dangerous: i128,
    safe: i128,
    /// Counts of ageing readings at the moment last asked: recomputed, never
    /// summed into, so no rounding accumulates.
    aged: [f64; 2],
}

/// One pseudo-count in fixed point.
const ONE: f64 = 18_446_744_073_709_551_616.0; // 2^64

fn fixed(count: f64) -> i128 {
    (count * ONE).round() as i128
}

impl Belief {
    /// A belief holding only `prior` (whose counts a valid site guarantees positive).
    pub fn new(prior: Prior) -> Belief {
        Belief {
            prior,
            dangerous: 0,
            safe: 0,
            aged: [0.0, 0.0],
        }
    }

    /// Sets the aged part of the counts: the sum, over the readings that age,
    /// of their counts weighed at the moment of asking (both finite, ≥ 0).
    pub fn set_aged(&mut self, aged: [f64; 2]) {
        self.aged = aged;
    }

    /// Fuses one reading and returns the counts it added.
    pub fn observe(&mut self, score: Score, trust: Trust) -> Evidence {
        let e = Evidence::of(score, trust);
        self.add(e);
        e
    }

    /// Adds counts (from [`Evidence::of`], or replayed from a journal).
    pub fn add(&mut self, e: Evidence) {
        self.dangerous += fixed(e.dangerous);
        self.safe += fixed(e.safe);
    }

    /// Subtracts counts added earlier. Fails, changing nothing, when the belief
    /// does not hold that much evidence.
    pub fn retract(&mut self, e: Evidence) -> Result<(), BeliefError> {
        let dangerous = self.dangerous - fixed(e.dangerous);
        let safe = self.safe - fixed(e.safe);
        if dangerous < 0 || safe < 0 {
            return Err(BeliefError::NotHeld);
        }
        self.dangerous = dangerous;
        self.safe = safe;
        Ok(())
    }

    /// The prior.
    pub fn prior(&self) -> Prior {
        self.prior
    }

    /// α: prior plus dangerous counts.
    pub fn alpha(&self) -> f64 {
        self.prior.alpha + self.dangerous as f64 / ONE + self.aged[0]
    }

    /// β: prior plus safe counts.
    pub fn beta(&self) -> f64 {
        self.prior.beta + self.safe as f64 / ONE + self.aged[1]
    }

    /// Posterior mean `α / (α + β)`, strictly inside (0, 1).
    pub fn mean(&self) -> f64 {
        self.alpha() / (self.alpha() + self.beta())
    }

    /// Posterior variance `αβ / ((α+β)²(α+β+1))`.
    pub fn variance(&self) -> f64 {
        let (a, b) = (self.alpha(), self.beta());
        let s = a + b;
        a * b / (s * s * (s + 1.0))
    }

    /// Equal-tailed 90% credible interval (5% and 95% quantiles).
    ///
    /// Exact (statrs) while α + β ≤ 10⁴; beyond, where the exact quantile's
    /// continued fractions slow to seconds, the normal approximation, whose
    /// error there is below 10⁻³ of the interval's width's scale.
    pub fn credible_interval_90(&self) -> (f64, f64) {
        const Z95: f64 = 1.644_853_626_951_472_2;
        let (a, b) = (self.alpha(), self.beta());
        if a + b > 1e4 {
            let (m, sd) = (self.mean(), self.variance().sqrt());
            return (
                (m - Z95 * sd).clamp(0.0, 1.0),
                (m + Z95 * sd).clamp(0.0, 1.0),
            );
        }
        match Beta::new(a, b) {
            Ok(d) => (d.inverse_cdf(0.05), d.inverse_cdf(0.95)),
            // Unreachable for positive counts; the whole range is the honest answer.
            Err(_) => (0.0, 1.0),
        }
    }

    /// How much of the belief counts as danger under `rule`, in [0, 1]: its
    /// mean `E[p]`, or for [`GainRule::AbovePrior`] `max(0, E[p] − m₀) / (1 − m₀)`
    /// with `m₀` the prior's mean, 0 until evidence raises the belief above
    /// it. The weight of the obstacle's kernel wherever it is read: its gain,
    /// its exposure, its keep-out and the danger layer.
    pub fn danger(&self, rule: GainRule) -> f64 {
        match rule {
            GainRule::Mean => self.mean(),
            GainRule::AbovePrior => {
                let m0 = self.prior.alpha / (self.prior.alpha + self.prior.beta);
                ((self.mean() - m0) / (1.0 - m0)).max(0.0)
            }
        }
    }

    /// Repulsive gain under `rule`: `λ = danger · λ⁰` ([`Belief::danger`]),
    /// `E[p] · λ⁰` for [`GainRule::Mean`].
    pub fn gain(&self, base_gain: f64, rule: GainRule) -> f64 {
        self.danger(rule) * base_gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fused(s: f64) -> Belief {
        let mut b = Belief::new(Prior::default());
        b.observe(Score::new(s).unwrap(), Trust::default());
        b
    }

    fn read(b: &mut Belief, (s, n): (f64, f64)) -> Evidence {
        b.observe(Score::new(s).unwrap(), Trust::new(n).unwrap())
    }

    #[test]
    fn paper_check_figures() {
        // docs/method.md, "Check figures": prior Beta(1,1), N = 5.
        for (s, mean) in [
            (0.1, 0.21),
            (0.2, 0.29),
            (0.3, 0.36),
            (0.6, 0.57),
            (0.8, 0.71),
            (1.0, 0.86),
        ] {
            assert!((fused(s).mean() - mean).abs() < 0.005, "s = {s}");
            assert!((fused(s).mean() - (1.0 + 5.0 * s) / 7.0).abs() < 1e-15);
        }
        assert!((fused(1.0).gain(0.2, GainRule::Mean) - 0.2 * 6.0 / 7.0).abs() < 1e-15);
    }

    #[test]
    fn bad_readings_are_errors() {
        for s in [-0.01, 1.5, f64::NAN, f64::INFINITY] {
            assert!(matches!(Score::new(s), Err(BeliefError::Score(_))));
        }
        for n in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e6] {
            assert!(matches!(Trust::new(n), Err(BeliefError::Trust(_))));
        }
    }

    #[test]
    fn over_retraction_fails_and_changes_nothing() {
        let mut b = fused(0.4);
        let before = b;
        let e = Evidence {
            dangerous: 3.0,
            safe: 0.0,
        };
        assert_eq!(b.retract(e), Err(BeliefError::NotHeld));
        assert_eq!(b, before);
    }

    #[test]
    fn the_interval_of_a_huge_belief_is_quick_and_ordered() {
        let mut b = Belief::new(Prior::default());
        for _ in 0..10 {
            b.observe(Score::new(1.0).unwrap(), Trust::new(MAX_TRUST).unwrap());
        }
        let clock = std::time::Instant::now();
        let (lo, hi) = b.credible_interval_90();
        assert!(lo <= b.mean() && b.mean() <= hi && hi <= 1.0);
        // Not a timing assertion on speed: a hang (seconds) would be the bug.
        assert!(clock.elapsed() < std::time::Duration::from_secs(5));
        let edge = Belief::new(Prior {
            alpha: 9_999.0,
            beta: 1.0,
        });
        let (lo, hi) = edge.credible_interval_90();
        // Beta(9999, 1) has CDF x^9999.
        assert!(
            (lo - 0.05f64.powf(1.0 / 9999.0)).abs() < 1e-6
                && (hi - 0.95f64.powf(1.0 / 9999.0)).abs() < 1e-6
        );
    }

    #[test]
    fn the_interval_of_the_smallest_priors_is_computable() {
        use crate::site::MIN_PRIOR;
        for (a, b) in [(MIN_PRIOR, MIN_PRIOR), (MIN_PRIOR, 1e6), (1e6, MIN_PRIOR)] {
            let (lo, hi) = Belief::new(Prior { alpha: a, beta: b }).credible_interval_90();
            assert!(
                (0.0..=1.0).contains(&lo) && lo <= hi && hi <= 1.0,
                "({a}, {b}): {lo}, {hi}"
            );
        }
    }

    #[test]
    fn evidence_round_trips_through_json_exactly() {
        let mut b = Belief::new(Prior::default());
        let e = b.observe(Score::new(0.1).unwrap(), Trust::new(1.4).unwrap());
        let back: Evidence = serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
        assert_eq!(back, e);
        b.retract(back).unwrap();
        assert_eq!(b, Belief::new(Prior::default()));
        assert!(serde_json::from_str::<Evidence>(r#"{"dangerous": -5, "safe": 0}"#).is_err());
        assert!(serde_json::from_str::<Evidence>(r#"{"dangerous": 1e30, "safe": 0}"#).is_err());
    }

    #[test]
    fn half_lives_halve_and_are_checked() {
        let h = HalfLife::new(3600.0).unwrap();
        assert_eq!(h.weight(0.0), 1.0);
        assert_eq!(h.weight(3600.0), 0.5);
        assert_eq!(h.weight(7200.0), 0.25);
        assert_eq!(h.weight(-50.0), 1.0, "a clock set back never adds weight");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 4e9] {
            assert!(matches!(HalfLife::new(bad), Err(BeliefError::HalfLife(_))));
        }
        assert!(serde_json::from_str::<HalfLife>("-3").is_err());
        // Aged counts move α, β; setting them back to zero restores the
        // belief bit for bit.
        let mut b = fused(0.6);
        let before = b;
        let e = Evidence::of(Score::new(1.0).unwrap(), Trust::default());
        b.set_aged(e.weighed(h.weight(3600.0)));
        assert_eq!(b.alpha(), before.alpha() + 2.5);
        b.set_aged([0.0, 0.0]);
        assert_eq!(b, before);
    }

    #[test]
    fn moments_and_interval() {
        let b = fused(1.0); // Beta(6, 1)
        assert!((b.variance() - 6.0 / (49.0 * 8.0)).abs() < 1e-15);
        let (lo, hi) = b.credible_interval_90();
        // Beta(6,1) has CDF x^6, so the quantiles are q^(1/6).
        assert!((lo - 0.05f64.powf(1.0 / 6.0)).abs() < 1e-6);
        assert!((hi - 0.95f64.powf(1.0 / 6.0)).abs() < 1e-6);
        assert!(lo < b.mean() && b.mean() < hi);
    }

    fn reading() -> impl Strategy<Value = (f64, f64)> {
        (0.0..=1.0f64, 0.01..100.0f64)
    }

    proptest! {
        #[test]
        fn mean_stays_strictly_inside(readings in proptest::collection::vec(reading(), 0..200)) {
            let mut b = Belief::new(Prior::default());
            for r in readings {
                read(&mut b, r);
                prop_assert!(b.mean() > 0.0 && b.mean() < 1.0);
            }
        }

        #[test]
        fn observations_commute(readings in proptest::collection::vec(reading(), 1..50), seed in any::<u64>()) {
            let mut forward = Belief::new(Prior::default());
            for &r in &readings {
                read(&mut forward, r);
            }
            let mut shuffled = readings.clone();
            let mut x = seed | 1;
            for i in (1..shuffled.len()).rev() {
                x ^= x << 13; x ^= x >> 7; x ^= x << 17;
                shuffled.swap(i, (x % (i as u64 + 1)) as usize);
            }
            let mut other = Belief::new(Prior::default());
            for r in shuffled {
                read(&mut other, r);
            }
            prop_assert_eq!(forward, other);
        }

        #[test]
        fn retraction_restores_exactly(
            readings in proptest::collection::vec(reading(), 1..50),
            pick in any::<proptest::sample::Index>(),
            alpha in 0.1..10.0f64, beta in 0.1..10.0f64,
        ) {
            let prior = Prior { alpha, beta };
            let (mut b, mut without) = (Belief::new(prior), Belief::new(prior));
            let k = pick.index(readings.len());
            let mut retracted = None;
            for (i, &r) in readings.iter().enumerate() {
                let e = read(&mut b, r);
                if i == k { retracted = Some(e) } else { without.add(e) }
            }
            b.retract(retracted.unwrap()).unwrap();
            prop_assert_eq!(b, without);
            // Retracting everything gives the prior back, bit for bit.
            let mut all = Belief::new(prior);
            let es: Vec<_> = readings.iter().map(|&r| read(&mut all, r)).collect();
            for e in es.into_iter().rev() {
                all.retract(e).unwrap();
            }
            prop_assert_eq!(all, Belief::new(prior));
            prop_assert_eq!((all.alpha(), all.beta()), (alpha, beta));
        }
    }
}
