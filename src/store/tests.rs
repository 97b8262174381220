use std::sync::Arc;
use std::time::Duration;

use proptest::prelude::*;

use super::*;
use crate::belief::{HalfLife, Score};
use crate::scenario;
use crate::sensor::SensorKind;
use crate::site::Prior;
use crate::store::clock::ManualClock;

const T0: u64 = 1_800_000_000_000;
const HOUR: u64 = 3_600_000;

fn session() -> Session {
    Session::new(None, Settings::default())
}

fn fixture_site() -> crate::site::Site {
    let cement = scenario::scenarios()
        .into_iter()
        .find(|s| s.site.contains("cement"))
        .expect("the cement scenario");
    scenario::twin(&cement, Default::default()).site().clone()
}

fn with_site() -> Session {
    let mut s = session();
    s.set_site(fixture_site(), T0);
    s
}

fn reading(scores: &[(&str, f64)]) -> Reading {
    let scores = scores
        .iter()
        .map(|(k, v)| (k.to_string(), Score::new(*v).unwrap()))
        .collect();
    Reading::direct(scores, None, None)
}

fn ageing(scores: &[(&str, f64)], h_s: f64) -> Reading {
    Reading {
        half_life: Some(HalfLife::new(h_s).unwrap()),
        ..reading(scores)
    }
}

fn alpha_beta(s: &Session) -> Vec<(f64, f64)> {
    s.twin()
        .unwrap()
        .beliefs()
        .iter()
        .map(|b| (b.alpha(), b.beta()))
        .collect()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("twinpath-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_store_holds_its_limit_and_expires_idle_sessions() {
    let clock = Arc::new(ManualClock::at(T0));
    let store = Store::with_clock(2, clock.clone(), KeyPolicy::default());
    let (a, _) = insert(&store, session()).unwrap();
    insert(&store, session()).unwrap();
    assert!(matches!(
        insert(&store, session()),
        Err(StoreError::Full(SessionLimit(2)))
    ));
    assert!(store.get(&a.id).is_some());
    assert_eq!(store.expire(Duration::from_secs(3600)), 0);
    clock.advance(Duration::from_secs(3601));
    assert_eq!(store.expire(Duration::from_secs(3600)), 2);
    assert!(store.is_empty() && store.get(&a.id).is_none());
    assert!(!store.remove(&a.id).unwrap());
}

#[test]
fn a_failed_observation_changes_nothing() {
    let mut s = session();
    assert_eq!(
        s.observe(reading(&[("storage-1", 1.0)]), T0).unwrap_err(),
        SessionError::NoSite
    );
    s.set_site(fixture_site(), T0);
    let before = s.twin().unwrap().beliefs().to_vec();
    let err = s
        .observe(reading(&[("storage-1", 1.0), ("nope", 0.2)]), T0)
        .unwrap_err();
    assert_eq!(err, SessionError::UnknownObstacle("nope".into()));
    assert_eq!(s.twin().unwrap().beliefs(), &before[..]);
    assert!(s.observations().is_empty());
    let id = s.observe(reading(&[("storage-1", 1.0)]), T0).unwrap().id;
    assert_eq!(
        s.retract(id + 1, T0).unwrap_err(),
        SessionError::UnknownObservation(id + 1)
    );
    s.retract(id, T0).unwrap();
    assert_eq!(s.twin().unwrap().beliefs(), &before[..]);
}

#[test]
fn prepare_changes_nothing_and_commit_matches_its_preview() {
    let mut s = with_site();
    let before = alpha_beta(&s);
    let o = s
        .prepare(reading(&[("storage-1", 0.8), ("cement-1", 0.1)]), T0)
        .unwrap();
    assert_eq!(alpha_beta(&s), before, "prepare changes nothing");
    let after: Vec<_> = o
        .updates()
        .iter()
        .map(|u| (u.after.alpha, u.after.beta))
        .collect();
    s.commit(Arc::new(o));
    let site = s.twin().unwrap().site().clone();
    for (u, ab) in s.observations()[0].updates().iter().zip(after) {
        let i = site.index_of(&u.obstacle).unwrap();
        assert_eq!(alpha_beta(&s)[i], ab);
    }
}

#[test]
fn ageing_evidence_halves_each_half_life_and_drifts_to_the_prior() {
    let mut s = with_site();
    let i = s.twin().unwrap().site().index_of("storage-1").unwrap();
    let prior = alpha_beta(&s)[i];
    s.observe(ageing(&[("storage-1", 1.0)], 3600.0), T0)
        .unwrap();
    // N = 5, s = 1: α gains 5 now, 2.5 after one half-life, 1.25 after two.
    assert_eq!(alpha_beta(&s)[i].0, prior.0 + 5.0);
    for (hours, gained) in [(1, 2.5), (2, 1.25), (10, 5.0 / 1024.0)] {
        s.age(T0 + hours * HOUR);
        let (a, b) = alpha_beta(&s)[i];
        assert!((a - (prior.0 + gained)).abs() < 1e-12, "{hours} h: {a}");
        assert_eq!(b, prior.1);
    }
    // Evidence without a half-life does not age.
    s.observe(reading(&[("storage-1", 0.0)]), T0 + 10 * HOUR)
        .unwrap();
    s.age(T0 + 1000 * HOUR);
    let (a, b) = alpha_beta(&s)[i];
    assert!((a - prior.0).abs() < 1e-12 && b == prior.1 + 5.0);
    // A session's half-life applies to readings that name none.
    let mut s = Session::new(
        None,
        SettingsPatch {
            half_life_s: Some(HalfLife::new(60.0).unwrap()),
            ..Default::default()
        }
        .apply(Settings::default())
        .unwrap(),
    );
    s.set_site(fixture_site(), T0);
    let o = s.observe(reading(&[("storage-1", 1.0)]), T0).unwrap();
    assert_eq!(o.half_life_s.map(HalfLife::seconds), Some(60.0));
    s.age(T0 + 60_000);
    assert!((alpha_beta(&s)[i].0 - (prior.0 + 2.5)).abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Retracting one reading of a mixed history (some ageing, some not) at
    /// any moment gives, bit for bit, the beliefs of the history without it;
    /// so does replaying the history onto the site again.
    #[test]
    fn retraction_and_replay_stay_exact_with_decay(
        readings in proptest::collection::vec((0usize..4, 0.0..=1.0f64, proptest::option::of(1.0..1e5f64), 0u64..10 * HOUR), 1..25),
        pick in any::<proptest::sample::Index>(),
        later in 0u64..100 * HOUR,
    ) {
        let ids = ["storage-1", "cement-1", "welding-1", "wall-s"];
        let k = pick.index(readings.len());
        let (mut all, mut without) = (with_site(), with_site());
        let mut at = T0;
        let mut retract_id = 0;
        for (j, &(o, score, h, dt)) in readings.iter().enumerate() {
            at += dt;
            let r = match h {
                Some(h) => ageing(&[(ids[o], score)], h),
                None => reading(&[(ids[o], score)]),
            };
            let id = all.observe(r.clone(), at).unwrap().id;
            if j == k {
                retract_id = id;
            } else {
                without.observe(r, at).unwrap();
            }
        }
        let now = at + later;
        all.retract(retract_id, now).unwrap();
        without.age(now);
        prop_assert_eq!(alpha_beta(&all), alpha_beta(&without));
        let mut replayed = all.clone();
        replayed.set_site(fixture_site(), now);
        prop_assert_eq!(alpha_beta(&replayed), alpha_beta(&all));
    }
}

#[test]
fn settings_patches_are_checked_and_round_trip() {
    let base = Settings::default();
    // A value out of range cannot even be parsed into a patch: the fault's
    // path names the setting.
    let bad = |json: serde_json::Value| {
        let text = json.to_string();
        let de = &mut serde_json::Deserializer::from_str(&text);
        serde_path_to_error::deserialize::<_, SettingsPatch>(de)
            .unwrap_err()
            .path()
            .to_string()
    };
    assert_eq!(bad(serde_json::json!({"trust": 0.0})), "trust");
    assert_eq!(bad(serde_json::json!({"w2": 0.5})), "w2");
    assert_eq!(
        bad(serde_json::json!({"influence_radius": -1.0})),
        "influence_radius"
    );
    assert_eq!(bad(serde_json::json!({"half_life_s": 0.0})), "half_life_s");
    let prior = SettingsPatch {
        prior: Some(Prior {
            alpha: 0.0,
            beta: 1.0,
        }),
        ..Default::default()
    };
    assert_eq!(prior.apply(base).unwrap_err().field, "prior");
    let s: SettingsPatch = serde_json::from_value(
        serde_json::json!({"gamma": 0.0, "half_life_s": 90.0, "trust": 2.5}),
    )
    .unwrap();
    let s = s.apply(base).unwrap();
    assert_eq!(s.search.gamma.get(), 0.0);
    assert_eq!(SettingsPatch::of(&s).apply(Settings::default()).unwrap(), s);
}

/// A durable store in `dir` on `clock`, snapshotting every `every` records.
fn durable(dir: &std::path::Path, clock: Arc<ManualClock>, every: u64) -> (Store, Recovery) {
    Store::with_clock(100, clock, KeyPolicy::default())
        .open_disk(dir, FsyncPolicy::Always, every)
        .unwrap()
}

/// Runs a store call to its end, as a handler's await does.
fn run<T>(f: impl std::future::Future<Output = T>) -> T {
    tokio::runtime::Builder::new_current_thread()
        .build()
        .unwrap()
        .block_on(f)
}

fn insert(store: &Store, session: Session) -> Result<(Arc<SessionEntry>, Remembered), StoreError> {
    run(store.create(session, None))
}

/// Observes through the store as the service does; the observation's id.
fn observe(store: &Store, slot: &Arc<SessionEntry>, r: Reading) -> u64 {
    let answer = run(store.observe(slot, r, None)).unwrap();
    let body: serde_json::Value = serde_json::from_str(&answer.body()).unwrap();
    body["id"].as_u64().unwrap()
}

fn retract(store: &Store, slot: &Arc<SessionEntry>, id: u64) {
    run(store.retract(slot, id)).unwrap();
}

fn state(slot: &SessionEntry) -> (Vec<(f64, f64)>, Vec<Observation>, u64) {
    let s = slot.state.try_read().unwrap();
    (
        alpha_beta(&s),
        s.observations().iter().map(|o| (**o).clone()).collect(),
        s.next_observation(),
    )
}

#[test]
fn a_durable_store_serves_every_session_as_it_was() {
    for every in [3, 10_000] {
        let dir = temp_dir(&format!("durable-{every}"));
        let clock = Arc::new(ManualClock::at(T0));
        let (store, _) = durable(&dir, clock.clone(), every);
        let (a, _) = insert(&store, with_site()).unwrap();
        let (b, _) = insert(&store, session()).unwrap();
        let mut ids = Vec::new();
        for k in 0..12 {
            clock.advance(Duration::from_secs(600));
            let r = if k % 3 == 0 {
                ageing(&[("storage-1", 0.9), ("cement-1", 0.3)], 1800.0)
            } else {
                reading(&[("welding-1", k as f64 / 12.0)])
            };
            ids.push(observe(&store, &a, r));
        }
        retract(&store, &a, ids[11]);
        retract(&store, &a, ids[3]);
        let remembered = Remembered {
            key: "k1".into(),
            fingerprint: "f".into(),
            status: 201,
            location: None,
            answer: Answer::Body("{}".into()),
            at_ms: store.now_ms(),
        };
        persist(
            store.disk(),
            &a,
            Change::Retracted { id: ids[0] },
            Some(remembered.clone()),
        )
        .unwrap();
        a.state
            .try_write()
            .unwrap()
            .retract(ids[0], store.now_ms())
            .unwrap();
        store.remove(&b.id).unwrap();
        // A writer that held the slot through the deletion cannot write.
        assert!(matches!(
            persist(store.disk(), &b, Change::Retracted { id: 1 }, None),
            Err(PersistError::Removed(_))
        ));
        let expect = state(&a);
        drop(store);
        if every == 3 {
            assert!(dir.join("sessions").join(&a.id).join("snapshot").exists());
        }
        let (back, recovery) = durable(&dir, clock.clone(), every);
        assert_eq!(
            recovery,
            Recovery {
                loaded: 1,
                failed: vec![]
            }
        );
        let a2 = back.get(&a.id).expect("served again");
        assert!(back.get(&b.id).is_none(), "deleted stays deleted");
        assert_eq!(state(&a2), expect, "snapshot every {every}");
        assert_eq!(a2.created_at, a.created_at);
        assert!(matches!(
            idempotency::begin(&a2.keys, "k1", "f", back.now_ms()),
            idempotency::Begin::Replay(r) if *r == remembered
        ));
        // Ids retracted are never given again.
        let next = observe(&back, &a2, reading(&[("storage-1", 0.5)]));
        assert_eq!(next, ids[11] + 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A model's reading of the cement site as the `llm` sensor gives it: the
/// welding station read 0 where the lexicon read 0.9, one score clamped, one
/// sample failed.
fn llm_reading() -> Reading {
    use crate::sensor::{self, Disagreement, DisagreementAction, Disagreements};
    let read = sensor::SensorReading {
        scores: [("welding-1", 0.0), ("storage-1", 1.0)]
            .map(|(id, s)| (id.to_string(), s))
            .into(),
        score_sd: Some(
            [
                ("welding-1".to_string(), 0.1),
                ("storage-1".to_string(), 0.0),
            ]
            .into(),
        ),
        reasons: [("welding-1".to_string(), "copied".to_string())].into(),
        clamped: vec![sensor::Clamped {
            obstacle: "storage-1".into(),
            raw: 7.0,
            sample: Some(2),
        }],
        disagreements: Some(Disagreements {
            margin: sensor::cross_check::MARGIN,
            action: DisagreementAction::Flag,
            obstacles: [(
                "welding-1".to_string(),
                Disagreement {
                    llm: 0.0,
                    lexicon: 0.9,
                    lexicon_reason: "sparking".into(),
                },
            )]
            .into(),
        }),
        failed_samples: vec![sensor::FailedSample {
            sample: 3,
            reason: "timed out".into(),
        }],
        ..Default::default()
    };
    let briefs = crate::sensor::ObstacleBrief::all(&fixture_site());
    Reading::prompt("sparks".into(), SensorKind::Llm, read, &briefs, None, None)
}

#[test]
fn the_session_settles_disagreements_and_the_disk_keeps_them_whole() {
    use crate::sensor::DisagreementAction::{Flag, Lexicon, Skip};
    for (action, welding, sd) in [
        (Flag, Some(0.0), true),
        (Lexicon, Some(0.9), false),
        (Skip, None, false),
    ] {
        let mut s = Session::new(
            None,
            Settings {
                disagreements: action,
                ..Settings::default()
            },
        );
        s.set_site(fixture_site(), T0);
        let o = s.observe(llm_reading(), T0).unwrap().clone();
        assert_eq!(o.score("welding-1"), welding, "{action:?}");
        assert_eq!(
            o.score("storage-1"),
            Some(1.0),
            "what both agree on is fused"
        );
        assert_eq!(o.disagreements.as_ref().unwrap().action, action);
        assert_eq!(o.missing().any(|m| m == "welding-1"), action == Skip);
        assert_eq!(
            o.score_sd.as_ref().unwrap().contains_key("welding-1"),
            sd,
            "{action:?}"
        );
        let reason = o.reasons.get("welding-1").map(String::as_str);
        let expected = [
            (Flag, Some("copied")),
            (Lexicon, Some("sparking")),
            (Skip, None),
        ];
        assert!(
            expected.contains(&(action, reason)),
            "{action:?}: {reason:?}"
        );
        assert_eq!((o.clamped.len(), o.failed_samples.len()), (1, 1));
    }
    // Journaled and read back, the observation is the same to the letter.
    let dir = temp_dir("settled");
    let clock = Arc::new(ManualClock::at(T0));
    let (store, _) = durable(&dir, clock.clone(), 10_000);
    let (slot, _) = insert(&store, with_site()).unwrap();
    observe(&store, &slot, llm_reading());
    let expect = state(&slot);
    drop(store);
    let (back, _) = durable(&dir, clock, 10_000);
    assert_eq!(state(&back.get(&slot.id).unwrap()), expect);
    assert!(expect.1[0].disagreements.is_some() && !expect.1[0].clamped.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_torn_tail_is_dropped_and_damage_fails_only_its_session() {
    let dir = temp_dir("damage");
    let clock = Arc::new(ManualClock::at(T0));
    let (store, _) = durable(&dir, clock.clone(), 10_000);
    let (a, _) = insert(&store, with_site()).unwrap();
    let (b, _) = insert(&store, with_site()).unwrap();
    for slot in [&a, &b] {
        for k in 0..5 {
            observe(&store, slot, reading(&[("storage-1", k as f64 / 5.0)]));
        }
    }
    let (a_state, b_state) = (state(&a), state(&b));
    observe(&store, &a, reading(&[("cement-1", 1.0)]));
    drop(store);
    let journal = |s: &SessionEntry| dir.join("sessions").join(&s.id).join("journal.log");
    // a: its last record torn by a power cut.
    let bytes = std::fs::read(journal(&a)).unwrap();
    std::fs::write(journal(&a), &bytes[..bytes.len() - 7]).unwrap();
    // b: a bit flipped in an early record.
    let mut bytes = std::fs::read(journal(&b)).unwrap();
    bytes[40] ^= 0x04;
    std::fs::write(journal(&b), &bytes).unwrap();
    let (back, recovery) = durable(&dir, clock.clone(), 10_000);
    assert_eq!(recovery.loaded, 1);
    assert_eq!(recovery.failed, vec![b.id.clone()]);
    assert_eq!(state(&back.get(&a.id).unwrap()), a_state);
    assert!(back.get(&b.id).is_none());
    // The torn tail is cut away, so appending goes on from good records.
    let a2 = back.get(&a.id).unwrap();
    observe(&back, &a2, reading(&[("cement-1", 1.0)]));
    let expect = state(&a2);
    drop(back);
    let (again, _) = durable(&dir, clock, 10_000);
    assert_eq!(state(&again.get(&a.id).unwrap()), expect);
    assert_ne!(expect.0, b_state.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_snapshot_with_its_journal_still_full_counts_nothing_twice() {
    let dir = temp_dir("snapshot-crash");
    let clock = Arc::new(ManualClock::at(T0));
    let (store, _) = durable(&dir, clock.clone(), 10_000);
    let (a, _) = insert(&store, with_site()).unwrap();
    for k in 0..6 {
        observe(&store, &a, reading(&[("storage-1", k as f64 / 6.0)]));
    }
    let expect = state(&a);
    let journal = dir.join("sessions").join(&a.id).join("journal.log");
    let full = std::fs::read(&journal).unwrap();
    {
        // A snapshot written, then a crash before the journal was emptied.
        let s = a.state.try_read().unwrap();
        lock(a.files.as_ref().unwrap())
            .snapshot(&s, vec![])
            .unwrap();
    }
    std::fs::write(&journal, full).unwrap();
    drop(store);
    let (back, _) = durable(&dir, clock, 10_000);
    assert_eq!(state(&back.get(&a.id).unwrap()), expect);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_journal_write_changes_nothing_and_answers_storage_unavailable() {
    let dir = temp_dir("full-disk");
    let clock = Arc::new(ManualClock::at(T0));
    let (store, _) = durable(&dir, clock.clone(), 10_000);
    let (a, _) = insert(&store, with_site()).unwrap();
    observe(&store, &a, reading(&[("cement-1", 0.5)]));
    let before = state(&a);
    lock(a.files.as_ref().unwrap()).fail_appends();
    {
        let mut s = a.state.try_write().unwrap();
        let o = s
            .prepare(reading(&[("cement-1", 1.0)]), store.now_ms())
            .unwrap();
        let e = persist(
            store.disk(),
            &a,
            Change::Observed(Box::new(Stored::of(&Arc::new(o)))),
            None,
        )
        .unwrap_err();
        // The service answers it 503 `storage_unavailable` and commits nothing.
        let answer = crate::api::error::ApiError::from(e);
        assert_eq!(
            (answer.status.as_u16(), answer.code.as_str()),
            (503, "storage_unavailable")
        );
    }
    assert_eq!(state(&a), before);
    drop(store);
    let (back, recovery) = durable(&dir, clock, 10_000);
    assert!(recovery.failed.is_empty());
    assert_eq!(state(&back.get(&a.id).unwrap()), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_kind_of_write_folds_the_journal_when_due() {
    // Snapshots every 2 records: creation is 1, so the next write of any
    // kind is due. Retractions and site uploads must fold it as observations do.
    let snapshot = |dir: &std::path::Path, slot: &SessionEntry| {
        dir.join("sessions")
            .join(&slot.id)
            .join("snapshot")
            .exists()
    };
    for kind in ["site", "retraction"] {
        let dir = temp_dir(&format!("compact-{kind}"));
        let clock = Arc::new(ManualClock::at(T0));
        let (store, _) = durable(&dir, clock.clone(), 2);
        let (a, _) = insert(&store, with_site()).unwrap();
        let mut session = with_site();
        let id = session
            .observe(reading(&[("storage-1", 0.9)]), T0)
            .unwrap()
            .id;
        if kind == "site" {
            let twin = Settings::default().twin(fixture_site());
            run(store.set_site(&a, twin)).unwrap();
        } else {
            // An observation makes the second record (folded), a retraction the
            // fourth after one more observation.
            observe(&store, &a, reading(&[("storage-1", 0.9)]));
            std::fs::remove_file(dir.join("sessions").join(&a.id).join("snapshot")).unwrap();
            observe(&store, &a, reading(&[("cement-1", 0.2)]));
            assert!(!snapshot(&dir, &a), "three records: not due yet");
            retract(&store, &a, id);
        }
        assert!(snapshot(&dir, &a), "a {kind} folds the journal when due");
        let expect = state(&a);
        drop(store);
        let (back, _) = durable(&dir, clock, 2);
        assert_eq!(state(&back.get(&a.id).unwrap()), expect);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// The beliefs of `s`'s twin with its aged counts recomputed reading by
/// reading over the history: the oracle of the incremental sums.
fn recomputed(s: &Session, now: u64) -> Vec<(f64, f64)> {
    let mut twin = (**s.twin().unwrap()).clone();
    twin.set_aged(&session::recompute(&twin, s.observations(), now));
    twin.beliefs()
        .iter()
        .map(|b| (b.alpha(), b.beta()))
        .collect()
}

fn close(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    let near = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| near(x.0, y.0) && near(x.1, y.1))
}

/// One step of a random history.
#[derive(Debug, Clone)]
enum Step {
    /// Observe obstacle `.0` with score `.1`, trust `.2`, half-life `.3`.
    Observe(usize, f64, f64, Option<f64>),
    /// Retract the observation held at this index (modulo the history).
    Retract(proptest::sample::Index),
    /// Let this many ms pass.
    Wait(u64),
}

fn step() -> impl Strategy<Value = Step> {
    let half_life = proptest::option::of(prop_oneof![
        Just(0.5),
        Just(60.0),
        Just(3600.0),
        1e-3..1e6f64,
    ]);
    prop_oneof![
        4 => (0usize..4, 0.0..=1.0f64, 0.1..1e3f64, half_life)
            .prop_map(|(o, s, n, h)| Step::Observe(o, s, n, h)),
        1 => any::<proptest::sample::Index>().prop_map(Step::Retract),
        2 => prop_oneof![0u64..2_000, 0u64..10 * HOUR, Just(200 * HOUR)].prop_map(Step::Wait),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Incremental ageing equals the reading-by-reading recompute to 1e-12
    /// at every moment of a random mixed history: several half-lives (and
    /// none), retractions, long and zero waits, a site replaced midway.
    #[test]
    fn incremental_ageing_equals_the_recompute(
        steps in proptest::collection::vec(step(), 1..60),
    ) {
        let ids = ["storage-1", "cement-1", "welding-1", "wall-s"];
        let mut s = with_site();
        let mut now = T0;
        for (k, st) in steps.iter().enumerate() {
            match st {
                Step::Observe(o, score, n, h) => {
                    let r = Reading {
                        trust: Some(crate::belief::Trust::new(*n).unwrap()),
                        half_life: h.map(|h| HalfLife::new(h).unwrap()),
                        ..reading(&[(ids[*o], *score)])
                    };
                    s.observe(r, now).unwrap();
                }
                Step::Retract(pick) if !s.observations().is_empty() => {
                    let id = s.observations()[pick.index(s.observations().len())].id;
                    s.retract(id, now).unwrap();
                }
                Step::Retract(_) => {}
                Step::Wait(ms) => now += ms,
            }
            if k == steps.len() / 2 {
                s.set_site(fixture_site(), now);
            }
            s.age(now);
            prop_assert!(close(&alpha_beta(&s), &recomputed(&s, now)), "step {k}: {st:?}");
        }
    }
}

#[test]
fn a_clock_set_back_behind_a_reading_recomputes_exactly() {
    let mut s = with_site();
    s.observe(ageing(&[("storage-1", 1.0)], 60.0), T0 + HOUR)
        .unwrap();
    s.observe(ageing(&[("storage-1", 0.5)], 60.0), T0).unwrap();
    // The first reading is "from the future" at T0 + 1 s: weight 1, as the recompute says.
    s.age(T0 + 1000);
    assert_eq!(alpha_beta(&s), recomputed(&s, T0 + 1000));
    s.age(T0 + 2 * HOUR);
    assert!(close(&alpha_beta(&s), &recomputed(&s, T0 + 2 * HOUR)));
}

#[test]
fn the_history_holds_its_limit_and_a_retraction_frees_room() {
    let clock = Arc::new(ManualClock::at(T0));
    let store = Store::with_clock(10, clock, KeyPolicy::default()).with_max_observations(3);
    let (a, _) = insert(&store, with_site()).unwrap();
    let ids: Vec<u64> = (0..3)
        .map(|k| observe(&store, &a, reading(&[("storage-1", k as f64 / 3.0)])))
        .collect();
    let before = state(&a);
    let err = run(store.observe(&a, reading(&[("cement-1", 1.0)]), None)).unwrap_err();
    assert!(
        matches!(err, WriteError::Refused(SessionError::HistoryFull(3))),
        "{err}"
    );
    let answer = crate::api::error::ApiError::from(err);
    assert_eq!(
        (answer.status.as_u16(), answer.code.as_str()),
        (422, "history_full")
    );
    assert!(answer.detail.contains("retract") && answer.detail.contains("new session"));
    assert_eq!(state(&a), before, "nothing changed");
    retract(&store, &a, ids[1]);
    let next = observe(&store, &a, reading(&[("cement-1", 1.0)]));
    assert_eq!(next, ids[2] + 1);
    assert_eq!(state(&a).1.len(), 3);
}

#[test]
fn a_page_is_the_observations_after_its_cursor() {
    let mut s = with_site();
    for k in 0..6 {
        s.observe(reading(&[("storage-1", k as f64 / 6.0)]), T0)
            .unwrap();
    }
    s.retract(3, T0).unwrap();
    let ids = |(page, more): (&[Arc<Observation>], bool)| {
        (page.iter().map(|o| o.id).collect::<Vec<_>>(), more)
    };
    assert_eq!(ids(s.page(0, 2, usize::MAX)), (vec![1, 2], true));
    assert_eq!(ids(s.page(2, 2, usize::MAX)), (vec![4, 5], true));
    assert_eq!(
        ids(s.page(3, 2, usize::MAX)),
        (vec![4, 5], true),
        "a retracted cursor still works"
    );
    assert_eq!(ids(s.page(5, 2, usize::MAX)), (vec![6], false));
    assert_eq!(
        ids(s.page(4, 2, usize::MAX)),
        (vec![5, 6], false),
        "exactly full: no more"
    );
    assert_eq!(ids(s.page(6, 2, usize::MAX)), (vec![], false));
}

#[test]
fn a_watched_session_does_not_expire() {
    let clock = Arc::new(ManualClock::at(T0));
    let store = Store::with_clock(4, clock.clone(), KeyPolicy::default());
    let (slot, _) = insert(&store, with_site()).unwrap();
    let watcher = slot.events().subscribe(None).unwrap();
    clock.advance(Duration::from_secs(7200));
    assert_eq!(store.expire(Duration::from_secs(3600)), 0);
    assert!(store.get(&slot.id).is_some());
    // `get` marked it used: idle again, and unwatched, it goes.
    drop(watcher);
    clock.advance(Duration::from_secs(3601));
    assert_eq!(store.expire(Duration::from_secs(3600)), 1);
    assert_eq!(
        slot.events().subscribe(None).unwrap_err(),
        SubscribeError::Gone
    );
}

#[test]
fn every_committed_change_is_published_in_order_and_nothing_else() {
    let clock = Arc::new(ManualClock::at(T0));
    let store = Store::with_clock(4, clock, KeyPolicy::default());
    let (slot, _) = insert(&store, with_site()).unwrap();
    let mut watcher = slot.events().subscribe(None).unwrap();
    let first = observe(&store, &slot, reading(&[("cement-1", 0.9)]));
    // Refused: names no obstacle of the site. Publishes nothing.
    assert!(run(store.observe(&slot, reading(&[("nope", 0.9)]), None)).is_err());
    retract(&store, &slot, first);
    let twin = Settings::default().twin(fixture_site());
    run(store.set_site(&slot, twin)).unwrap();
    let id = slot.id.clone();
    assert!(store.remove(&id).unwrap());
    let kinds: Vec<(u64, EventKind)> = run(async {
        let mut out = Vec::new();
        while let Some(Item::Event(e)) = watcher.next().await {
            out.push((e.seq, e.kind));
        }
        out
    });
    assert_eq!(
        kinds,
        [
            (1, EventKind::Observation),
            (2, EventKind::Retraction),
            (3, EventKind::Site),
            (4, EventKind::Deleted)
        ]
    );
}

#[test]
fn a_replayed_journal_publishes_nothing() {
    let dir = temp_dir("events-replay");
    let clock = Arc::new(ManualClock::at(T0));
    let id = {
        let (store, _) = durable(&dir, clock.clone(), 1_000);
        let (slot, _) = insert(&store, with_site()).unwrap();
        observe(&store, &slot, reading(&[("cement-1", 0.9)]));
        slot.id.clone()
    };
    let (store, recovery) = durable(&dir, clock, 1_000);
    assert_eq!(recovery.loaded, 1);
    let slot = store.get(&id).unwrap();
    // Resuming from before any event finds none: the replay added none.
    let mut watcher = slot
        .events()
        .subscribe(Some(&slot.events().id_of(0)))
        .unwrap();
    assert!(store.remove(&id).unwrap());
    let first = run(watcher.next()).unwrap();
    assert!(matches!(first, Item::Event(e) if e.seq == 1 && e.kind == EventKind::Deleted));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The updates the representation before compact readings reported: the
/// twin's own preview of the reading, before it is fused.
fn previewed(s: &Session, r: &Reading) -> Vec<ObstacleUpdate> {
    let twin = s.twin().unwrap();
    let trust = r.trust.unwrap_or(s.settings.trust);
    let indexed: Vec<_> = r
        .scores
        .iter()
        .map(|(id, v)| (twin.site().index_of(id).unwrap(), *v))
        .collect();
    let post = |b: crate::twin::BeliefState| Posterior {
        alpha: b.alpha,
        beta: b.beta,
        mean: b.mean,
    };
    twin.preview(&indexed, trust)
        .into_iter()
        .map(|u| ObstacleUpdate {
            obstacle: twin.site().obstacles()[u.obstacle].id.clone(),
            score: u.score,
            before: post(u.before),
            after: post(u.after),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A compact reading answers what fusion computed: its updates (before
    /// and after, derived) equal the twin's own preview bit for bit, its JSON
    /// is the reported form's byte for byte, and it reads back from that
    /// form equal (on its site's shared ids). Retracting any one reading
    /// restores, bit for bit, the beliefs of the history without it.
    #[test]
    fn compact_readings_answer_what_fusion_computed(
        readings in proptest::collection::vec(
            (proptest::collection::vec((0usize..6, 0.0..=1.0f64), 1..6), 0.01..1e3f64), 1..20),
        pick in any::<proptest::sample::Index>(),
    ) {
        let ids = ["storage-1", "cement-1", "welding-1", "wall-s", "wall-n", "wall-e"];
        let (mut all, mut without) = (with_site(), with_site());
        let known: Vec<&str> = ids
            .iter()
            .copied()
            .filter(|id| all.twin().unwrap().site().index_of(id).is_some())
            .collect();
        let k = pick.index(readings.len());
        let mut retract_id = 0;
        for (j, (scores, trust)) in readings.iter().enumerate() {
            let r = Reading {
                trust: Some(crate::belief::Trust::new(*trust).unwrap()),
                ..reading(&scores.iter().map(|&(o, v)| (known[o % known.len()], v)).collect::<Vec<_>>())
            };
            let expected = previewed(&all, &r);
            let o = all.observe(r.clone(), T0 + j as u64).unwrap().clone();
            prop_assert_eq!(o.updates(), expected);
            let report = o.report();
            prop_assert_eq!(
                serde_json::to_string(&*o).unwrap(),
                serde_json::to_string(&report).unwrap()
            );
            let back = Observation::from_report(report, o.at_ms, Some(o.site())).unwrap();
            prop_assert!(Arc::ptr_eq(back.site(), o.site()), "the site's ids are shared");
            prop_assert_eq!(&back, &*o);
            let alone = Observation::from_report(o.report(), o.at_ms, None).unwrap();
            prop_assert_eq!(&alone, &*o);
            if j == k {
                retract_id = o.id;
            } else {
                without.observe(r, T0 + j as u64).unwrap();
            }
        }
        all.retract(retract_id, T0 + 100).unwrap();
        prop_assert_eq!(alpha_beta(&all), alpha_beta(&without));
    }
}

#[test]
fn a_history_is_bounded_in_bytes_and_a_retraction_frees_room() {
    let mut s = with_site();
    let one = s
        .prepare(reading(&[("storage-1", 0.5)]), T0)
        .unwrap()
        .bytes();
    let limits = HistoryLimits {
        max_observations: 100,
        max_bytes: 3 * one,
    };
    for _ in 0..3 {
        let c = s.check(
            Write::Observe(Box::new(reading(&[("storage-1", 0.5)]))),
            T0,
            limits,
        );
        s.apply(c.unwrap(), T0);
    }
    assert_eq!(s.bytes(), 3 * one, "at the limit: all kept");
    let refused = s.check(
        Write::Observe(Box::new(reading(&[("storage-1", 0.5)]))),
        T0,
        limits,
    );
    assert!(
        matches!(refused, Err(SessionError::HistoryBytes { held, adds, limit }) if held == 3 * one && adds == one && limit == 3 * one),
        "one past it: refused"
    );
    // A retracted observation that a key still holds still counts, until let go.
    let kept = s.observations()[0].clone();
    s.retract(kept.id, T0).unwrap();
    assert_eq!(s.bytes(), 3 * one);
    assert!(s.held(kept.id).is_some());
    drop(kept);
    assert_eq!(s.bytes(), 2 * one);
    let c = s.check(
        Write::Observe(Box::new(reading(&[("storage-1", 0.5)]))),
        T0,
        limits,
    );
    assert!(c.is_ok(), "room again");
}

#[test]
fn pages_stop_at_their_bytes() {
    let mut s = with_site();
    for k in 0..5 {
        s.observe(reading(&[("storage-1", k as f64 / 5.0)]), T0)
            .unwrap();
    }
    let one = s.observations()[0].json_bytes();
    let ids = |(page, more): (&[Arc<Observation>], bool)| {
        (page.iter().map(|o| o.id).collect::<Vec<_>>(), more)
    };
    assert_eq!(ids(s.page(0, 10, 2 * one + one / 2)), (vec![1, 2], true));
    assert_eq!(
        ids(s.page(2, 10, 1)),
        (vec![3], true),
        "the first always counts"
    );
    assert_eq!(ids(s.page(3, 10, usize::MAX)), (vec![4, 5], false));
    // The estimate is near the JSON.
    let json = serde_json::to_string(&*s.observations()[0]).unwrap().len();
    assert!(one >= json && one < 4 * json, "{one} against {json}");
}
