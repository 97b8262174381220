//! The twin keeps beliefs and field consistent: fusing and retracting change
//! the field exactly as a fresh build from the resulting beliefs would.

use proptest::prelude::*;
use twinpath::belief::{Score, Trust};
use twinpath::field::{InfluenceRadius, PotentialField};
use twinpath::planner::{Scratch, SearchParams};
use twinpath::scenario;
use twinpath::twin::Twin;

fn work_zone() -> Twin {
    scenario::twin(&scenario::scenarios()[0], InfluenceRadius::default())
}

fn rebuilt(twin: &Twin) -> PotentialField {
    let gains: Vec<f64> = (0..twin.site().obstacles().len())
        .map(|i| twin.belief_state(i).gain)
        .collect();
    PotentialField::build(twin.grid(), twin.site(), &gains, InfluenceRadius::default())
}

fn assert_field_matches(twin: &Twin) {
    let fresh = rebuilt(twin);
    for (a, b) in twin.field().potential().iter().zip(fresh.potential()) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn fuse_then_retract_restores_beliefs_and_field(
        batches in proptest::collection::vec(proptest::collection::vec((0usize..15, 0.0..=1.0f64), 1..6), 1..6),
        trust in 0.5..20.0f64,
        pick in any::<proptest::sample::Index>(),
    ) {
        let mut twin = work_zone();
        let initial: Vec<_> = twin.beliefs().to_vec();
        let mut evidence = Vec::new();
        for batch in &batches {
            let readings: Vec<_> = batch.iter().map(|&(i, s)| (i, Score::new(s).unwrap())).collect();
            let updates = twin.fuse(&readings, Trust::new(trust).unwrap());
            prop_assert_eq!(updates.len(), readings.len());
            for u in &updates {
                prop_assert!(u.after.alpha >= u.before.alpha && u.after.beta >= u.before.beta);
            }
            evidence.push(updates.iter().map(|u| (u.obstacle, u.evidence)).collect::<Vec<_>>());
        }
        assert_field_matches(&twin);
        // Retract one batch: equal to never having fused it.
        let k = pick.index(evidence.len());
        twin.retract(&evidence[k]).unwrap();
        let mut replay = work_zone();
        for (_, batch) in batches.iter().enumerate().filter(|(j, _)| *j != k) {
            let readings: Vec<_> = batch.iter().map(|&(i, s)| (i, Score::new(s).unwrap())).collect();
            replay.fuse(&readings, Trust::new(trust).unwrap());
        }
        prop_assert_eq!(twin.beliefs(), replay.beliefs());
        assert_field_matches(&twin);
        for (_, e) in evidence.iter().enumerate().filter(|(j, _)| *j != k) {
            twin.retract(e).unwrap();
        }
        prop_assert_eq!(twin.beliefs(), &initial[..]);
    }
}

#[test]
fn a_failed_retraction_changes_nothing() {
    let mut twin = work_zone();
    let updates = twin.fuse(
        &[(0, Score::new(0.9).unwrap()), (1, Score::new(0.3).unwrap())],
        Trust::default(),
    );
    let evidence: Vec<_> = updates.iter().map(|u| (u.obstacle, u.evidence)).collect();
    twin.retract(&evidence).unwrap();
    let before = (twin.beliefs().to_vec(), twin.field().potential().to_vec());
    // The first part is held only once; the whole retraction must fail, untouched.
    assert!(twin.retract(&[evidence[1], evidence[0]]).is_err());
    assert_eq!(
        (twin.beliefs().to_vec(), twin.field().potential().to_vec()),
        before
    );
}

#[test]
fn a_busy_reading_changes_the_plan_and_its_retraction_restores_it() {
    let s = &scenario::scenarios()[0];
    let mut twin = scenario::twin(s, InfluenceRadius::default());
    let (start, goal) = (
        twinpath::site::Point::new(s.start[0], s.start[1]),
        twinpath::site::Point::new(s.goal[0], s.goal[1]),
    );
    let params = SearchParams::default();
    let mut scratch = Scratch::new();
    let calm = twin.plan(start, goal, &params, &mut scratch).unwrap();
    let ws = twin.site().index_of("ws-1").unwrap();
    let updates = twin.fuse(&[(ws, Score::new(1.0).unwrap())], Trust::default());
    let busy = twin.plan(start, goal, &params, &mut scratch).unwrap();
    assert!(busy.metrics.length > calm.metrics.length);
    twin.retract(&[(ws, updates[0].evidence)]).unwrap();
    let again = twin.plan(start, goal, &params, &mut scratch).unwrap();
    assert_eq!(again.path, calm.path);
    assert!((again.metrics.cost - calm.metrics.cost).abs() < 1e-9);
}
