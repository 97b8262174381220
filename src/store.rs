//! The session store: every session in memory, each behind its own lock.
//!
//! The map of sessions is locked only to find, add or drop one; work on a session
//! takes that session's `RwLock`, so requests on different sessions never wait
//! for each other. The twin sits in an `Arc`: a plan clones the `Arc` under a
//! read lock and searches with no lock held, and a writer that finds the twin
//! shared by a running plan copies it (`Arc::make_mut`) rather than wait.
//!
//! Every change a session accepts goes through one of [`Session`]'s methods,
//! each of which checks everything before it changes anything, so a failed
//! request leaves the session as it was.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::Serialize;

use crate::belief::{Evidence, Score, Trust};
use crate::field::InfluenceRadius;
use crate::grid::Connectivity;
use crate::planner::{CostModel, Gamma, SearchParams, Weight};
use crate::site::{Prior, Site};
use crate::twin::Twin;

/// Validated per-session settings (`design.md`, "Session settings").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Settings {
    /// Trust N of a reading that names none.
    pub trust: Trust,
    /// Prior of obstacles whose site gives none.
    pub prior: Prior,
    /// Search defaults: algorithm, γ, w1, w2, heuristic, cost model, connectivity.
    #[serde(flatten)]
    pub search: SearchParams,
    /// Cut-off of each repulsive term, metres.
    pub influence_radius: InfluenceRadius,
}

impl Settings {
    /// The twin `site` has under these settings, before any history: the slow
    /// part of [`Session::set_site`], which needs no session lock.
    pub fn twin(&self, site: Site) -> Twin {
        Twin::with_prior(site, self.influence_radius, self.prior)
    }
}

/// Where an observation came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationKind {
    /// Scores posted directly.
    Scores,
    /// A prompt read by a sensor.
    Prompt,
}

/// α, β and posterior mean of one obstacle at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BeliefSnapshot {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// α / (α + β).
    pub mean: f64,
}

/// What one observation did to one obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleUpdate {
    /// Obstacle id.
    pub obstacle: String,
    /// Score fused.
    pub score: f64,
    /// Belief before.
    pub before: BeliefSnapshot,
    /// Belief after.
    pub after: BeliefSnapshot,
}

/// One fused reading, as the history keeps and reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Id within the session, from 1.
    pub id: u64,
    /// Direct scores or a prompt.
    pub kind: ObservationKind,
    /// The prompt, for prompts.
    pub text: Option<String>,
    /// `direct` for posted scores, else the sensor's name.
    pub sensor: String,
    /// Free-text origin the client gave (a user, a dashboard).
    pub source: Option<String>,
    /// Trust N it was fused with.
    pub trust: f64,
    /// Score per obstacle id.
    pub scores: BTreeMap<String, f64>,
    /// Standard deviation per obstacle over repeated samples, when sampled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// Per-obstacle effect.
    pub updates: Vec<ObstacleUpdate>,
    /// Ids the sensor named that the site does not have.
    pub ignored: Vec<String>,
    /// Obstacles it gave no score; left as they were.
    pub missing: Vec<String>,
    /// What the sensor said about its reading, if anything.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Why the sensor gave each score, per obstacle id.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub reasons: BTreeMap<String, String>,
    /// The language-model call behind it: model, latency, attempts, raw answers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub audit: Option<crate::sensor::Audit>,
    /// When it was fused (RFC 3339, UTC).
    pub created_at: String,
    /// Counts added per obstacle id, for exact retraction and replay.
    #[serde(skip)]
    pub evidence: Vec<(String, Evidence)>,
}

/// A reading about to be fused: everything but its effect.
#[derive(Debug, Clone)]
pub struct Reading {
    /// Direct scores or a prompt.
    pub kind: ObservationKind,
    /// The prompt, for prompts.
    pub text: Option<String>,
    /// `direct` or the sensor's name.
    pub sensor: String,
    /// Client-given origin.
    pub source: Option<String>,
    /// Trust, or the session's.
    pub trust: Option<Trust>,
    /// Score per obstacle id; every id must exist in the site.
    pub scores: BTreeMap<String, Score>,
    /// Per-obstacle standard deviation, when sampled.
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// Ids named that the site does not have (already filtered out of `scores`).
    pub ignored: Vec<String>,
    /// The sensor's remark.
    pub note: Option<String>,
    /// The sensor's reason per obstacle id.
    pub reasons: BTreeMap<String, String>,
    /// A remote model's call record.
    pub audit: Option<crate::sensor::Audit>,
}

impl Reading {
    /// A sensor's reading of prompt `text` about `briefs`: scores that are not
    /// in [0, 1] or name no obstacle of `briefs` go to `ignored`.
    pub fn prompt(
        text: String,
        sensor: &str,
        read: crate::sensor::SensorReading,
        briefs: &[crate::sensor::ObstacleBrief],
        trust: Option<Trust>,
        source: Option<String>,
    ) -> Reading {
        let known: std::collections::HashSet<&str> = briefs.iter().map(|b| b.id.as_str()).collect();
        let mut scores = BTreeMap::new();
        let mut ignored = read.ignored;
        for (name, value) in read.scores {
            match Score::new(value) {
                Ok(score) if known.contains(name.as_str()) => {
                    scores.insert(name, score);
                }
                _ => ignored.push(name),
            }
        }
        Reading {
            kind: ObservationKind::Prompt,
            text: Some(text),
            sensor: sensor.to_string(),
            source,
            trust,
            scores,
            score_sd: read.score_sd,
            ignored,
            note: read.note,
            reasons: read.reasons,
            audit: read.audit,
        }
    }

    /// Scores posted directly, with no sensor between.
    pub fn direct(
        scores: BTreeMap<String, Score>,
        trust: Option<Trust>,
        source: Option<String>,
    ) -> Reading {
        Reading {
            kind: ObservationKind::Scores,
            text: None,
            sensor: "direct".into(),
            source,
            trust,
            scores,
            score_sd: None,
            ignored: Vec::new(),
            note: None,
            reasons: BTreeMap::new(),
            audit: None,
        }
    }
}

/// Why a session refused a change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SessionError {
    /// The session has no site yet.
    #[error("the session has no site yet: PUT /v1/sessions/{{id}}/site first")]
    NoSite,
    /// Scores name an obstacle the site does not have.
    #[error("no obstacle has id `{0}`")]
    UnknownObstacle(String),
    /// No observation has that id.
    #[error("no observation {0} in this session")]
    UnknownObservation(u64),
}

/// One session's state.
#[derive(Debug, Clone)]
pub struct Session {
    /// Display name.
    pub name: Option<String>,
    /// Settings.
    pub settings: Settings,
    twin: Option<Arc<Twin>>,
    observations: Vec<Observation>,
    next_observation: u64,
}

impl Session {
    /// An empty session.
    pub fn new(name: Option<String>, settings: Settings) -> Session {
        Session {
            name,
            settings,
            twin: None,
            observations: Vec::new(),
            next_observation: 1,
        }
    }

    /// The twin, once a site is set.
    pub fn twin(&self) -> Option<&Arc<Twin>> {
        self.twin.as_ref()
    }

    /// The history, oldest first.
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// Replaces the site. The history is kept and replayed onto the new site
    /// for every obstacle id it still has; returns how many observations
    /// touched at least one obstacle of the new site.
    pub fn set_site(&mut self, site: Site) -> usize {
        let twin = self.settings.twin(site);
        self.set_twin(twin)
    }

    /// Installs a twin built by [`Settings::twin`], replaying the history
    /// onto it as [`Session::set_site`] does; returns the observations replayed.
    pub fn set_twin(&mut self, mut twin: Twin) -> usize {
        let mut replayed = 0;
        for o in &self.observations {
            let evidence = indexed(&twin, &o.evidence);
            if !evidence.is_empty() {
                twin.add_evidence(&evidence);
                replayed += 1;
            }
        }
        self.twin = Some(Arc::new(twin));
        replayed
    }

    /// Fuses a reading. Every score must name an obstacle of the site.
    pub fn observe(&mut self, reading: Reading) -> Result<&Observation, SessionError> {
        let twin = self.twin.as_mut().ok_or(SessionError::NoSite)?;
        let mut indexed = Vec::with_capacity(reading.scores.len());
        for (id, score) in &reading.scores {
            let i = twin
                .site()
                .index_of(id)
                .ok_or_else(|| SessionError::UnknownObstacle(id.clone()))?;
            indexed.push((i, *score));
        }
        let trust = reading.trust.unwrap_or(self.settings.trust);
        let twin = Arc::make_mut(twin);
        let updates = twin.fuse(&indexed, trust);
        let site = twin.site();
        let snapshot = |s: crate::twin::BeliefState| BeliefSnapshot {
            alpha: s.alpha,
            beta: s.beta,
            mean: s.mean,
        };
        let observation = Observation {
            id: self.next_observation,
            kind: reading.kind,
            text: reading.text,
            sensor: reading.sensor,
            source: reading.source,
            trust: trust.get(),
            scores: reading
                .scores
                .iter()
                .map(|(k, v)| (k.clone(), v.get()))
                .collect(),
            score_sd: reading.score_sd,
            updates: updates
                .iter()
                .map(|u| ObstacleUpdate {
                    obstacle: site.obstacles()[u.obstacle].id.clone(),
                    score: u.score,
                    before: snapshot(u.before),
                    after: snapshot(u.after),
                })
                .collect(),
            ignored: reading.ignored,
            missing: site
                .obstacles()
                .iter()
                .filter(|o| !reading.scores.contains_key(&o.id))
                .map(|o| o.id.clone())
                .collect(),
            note: reading.note,
            reasons: reading.reasons,
            audit: reading.audit,
            created_at: now_rfc3339(),
            evidence: updates
                .iter()
                .map(|u| (site.obstacles()[u.obstacle].id.clone(), u.evidence))
                .collect(),
        };
        self.next_observation += 1;
        self.observations.push(observation);
        Ok(self.observations.last().expect("just pushed"))
    }

    /// Retracts observation `id` exactly: its counts leave every obstacle of the
    /// current site it touched, and it leaves the history.
    pub fn retract(&mut self, id: u64) -> Result<Observation, SessionError> {
        let at = self
            .observations
            .iter()
            .position(|o| o.id == id)
            .ok_or(SessionError::UnknownObservation(id))?;
        if let Some(twin) = self.twin.as_mut() {
            let evidence = indexed(twin, &self.observations[at].evidence);
            Arc::make_mut(twin)
                .retract(&evidence)
                .expect("a recorded observation's counts are held");
        }
        Ok(self.observations.remove(at))
    }
}

/// Evidence by obstacle index, for the ids `twin`'s site has.
fn indexed(twin: &Twin, evidence: &[(String, Evidence)]) -> Vec<(usize, Evidence)> {
    evidence
        .iter()
        .filter_map(|(id, e)| twin.site().index_of(id).map(|i| (i, *e)))
        .collect()
}

/// A session with its identity and lock.
#[derive(Debug)]
pub struct Slot {
    /// Session id.
    pub id: String,
    /// Creation time (RFC 3339, UTC).
    pub created_at: String,
    last_used_ms: AtomicU64,
    /// The state, behind this session's own lock.
    pub state: Arc<tokio::sync::RwLock<Session>>,
}

impl Slot {
    fn touch(&self) {
        self.last_used_ms.store(now_ms(), Ordering::Relaxed);
    }

    fn idle_for(&self, now: u64) -> Duration {
        Duration::from_millis(now.saturating_sub(self.last_used_ms.load(Ordering::Relaxed)))
    }
}

/// The store was asked for more sessions than it may hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the server holds its limit of {0} sessions")]
pub struct SessionLimit(pub usize);

/// All sessions.
#[derive(Debug)]
pub struct Store {
    sessions: RwLock<HashMap<String, Arc<Slot>>>,
    max_sessions: usize,
}

impl Store {
    /// An empty store holding at most `max_sessions`.
    pub fn new(max_sessions: usize) -> Store {
        Store {
            sessions: RwLock::new(HashMap::new()),
            max_sessions,
        }
    }

    /// Adds a session; fails when the store is full.
    pub fn insert(&self, session: Session) -> Result<Arc<Slot>, SessionLimit> {
        let mut map = self.sessions.write().unwrap_or_else(|e| e.into_inner());
        if map.len() >= self.max_sessions {
            return Err(SessionLimit(self.max_sessions));
        }
        let slot = Arc::new(Slot {
            id: uuid::Uuid::new_v4().to_string(),
            created_at: now_rfc3339(),
            last_used_ms: AtomicU64::new(now_ms()),
            state: Arc::new(tokio::sync::RwLock::new(session)),
        });
        map.insert(slot.id.clone(), slot.clone());
        Ok(slot)
    }

    /// The session with this id, marked as used now.
    pub fn get(&self, id: &str) -> Option<Arc<Slot>> {
        let map = self.sessions.read().unwrap_or_else(|e| e.into_inner());
        let slot = map.get(id).cloned()?;
        slot.touch();
        Some(slot)
    }

    /// Drops a session; whether it existed.
    pub fn remove(&self, id: &str) -> bool {
        let mut map = self.sessions.write().unwrap_or_else(|e| e.into_inner());
        map.remove(id).is_some()
    }

    /// Drops every session unused for longer than `idle`; how many went.
    pub fn expire(&self, idle: Duration) -> usize {
        let now = now_ms();
        let mut map = self.sessions.write().unwrap_or_else(|e| e.into_inner());
        let before = map.len();
        map.retain(|_, slot| slot.idle_for(now) <= idle);
        before - map.len()
    }

    /// Number of sessions.
    pub fn len(&self) -> usize {
        self.sessions
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

fn now_rfc3339() -> String {
    humantime::format_rfc3339_millis(SystemTime::now()).to_string()
}

/// Parsed settings from a request, with session defaults for what it leaves out.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsPatch {
    /// Trust N.
    pub trust: Option<f64>,
    /// Default prior.
    pub prior: Option<Prior>,
    /// γ.
    pub gamma: Option<f64>,
    /// w1.
    pub w1: Option<f64>,
    /// w2.
    pub w2: Option<f64>,
    /// Cost model.
    pub cost_model: Option<CostModel>,
    /// Influence radius, metres.
    pub influence_radius: Option<f64>,
    /// Connectivity, 4 or 8.
    pub connectivity: Option<Connectivity>,
    /// Default algorithm.
    pub algorithm: Option<crate::planner::Algorithm>,
    /// MHA*'s informed heuristic.
    pub heuristic: Option<crate::planner::Heuristic>,
}

/// A setting was out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting `{field}`: {message}")]
pub struct SettingError {
    /// The setting.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl SettingsPatch {
    /// `base` with this patch applied, every value checked.
    pub fn apply(&self, base: Settings) -> Result<Settings, SettingError> {
        let bad = |field: &'static str| {
            move |e: &dyn std::fmt::Display| SettingError {
                field,
                message: e.to_string(),
            }
        };
        let mut s = base;
        if let Some(v) = self.trust {
            s.trust = Trust::new(v).map_err(|e| bad("trust")(&e))?;
        }
        if let Some(p) = self.prior {
            if !p.is_valid() {
                return Err(bad("prior")(&"alpha and beta must be in [0.001, 1e6]"));
            }
            s.prior = p;
        }
        if let Some(v) = self.gamma {
            s.search.gamma = Gamma::new(v).map_err(|e| bad("gamma")(&e))?;
        }
        if let Some(v) = self.w1 {
            s.search.w1 = Weight::new("w1", v).map_err(|e| bad("w1")(&e))?;
        }
        if let Some(v) = self.w2 {
            s.search.w2 = Weight::new("w2", v).map_err(|e| bad("w2")(&e))?;
        }
        if let Some(v) = self.influence_radius {
            s.influence_radius =
                InfluenceRadius::new(v).map_err(|e| bad("influence_radius")(&e))?;
        }
        if let Some(m) = self.cost_model {
            s.search.cost_model = m;
        }
        if let Some(c) = self.connectivity {
            s.search.connectivity = c;
        }
        if let Some(a) = self.algorithm {
            s.search.algorithm = a;
        }
        if let Some(h) = self.heuristic {
            s.search.heuristic = h;
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    fn session() -> Session {
        Session::new(None, Settings::default())
    }

    #[test]
    fn the_store_holds_its_limit_and_expires_idle_sessions() {
        let store = Store::new(2);
        let a = store.insert(session()).unwrap();
        store.insert(session()).unwrap();
        assert_eq!(store.insert(session()).unwrap_err(), SessionLimit(2));
        assert!(store.get(&a.id).is_some());
        assert_eq!(store.expire(Duration::from_secs(3600)), 0);
        std::thread::sleep(Duration::from_millis(5));
        assert_eq!(store.expire(Duration::ZERO), 2);
        assert!(store.is_empty() && store.get(&a.id).is_none());
        assert!(!store.remove(&a.id));
    }

    #[test]
    fn a_failed_observation_changes_nothing() {
        let mut s = session();
        assert_eq!(
            s.observe(reading(&[("ws-1", 1.0)])).unwrap_err(),
            SessionError::NoSite
        );
        s.set_site(
            scenario::twin(&scenario::scenarios()[0], Default::default())
                .site()
                .clone(),
        );
        let before = s.twin().unwrap().beliefs().to_vec();
        let err = s
            .observe(reading(&[("ws-1", 1.0), ("nope", 0.2)]))
            .unwrap_err();
        assert_eq!(err, SessionError::UnknownObstacle("nope".into()));
        assert_eq!(s.twin().unwrap().beliefs(), &before[..]);
        assert!(s.observations().is_empty());
        let id = s.observe(reading(&[("ws-1", 1.0)])).unwrap().id;
        assert_eq!(
            s.retract(id + 1).unwrap_err(),
            SessionError::UnknownObservation(id + 1)
        );
        s.retract(id).unwrap();
        assert_eq!(s.twin().unwrap().beliefs(), &before[..]);
    }

    #[test]
    fn settings_patches_are_checked() {
        let base = Settings::default();
        let bad = |p: SettingsPatch| p.apply(base).unwrap_err().field;
        assert_eq!(
            bad(SettingsPatch {
                trust: Some(0.0),
                ..Default::default()
            }),
            "trust"
        );
        assert_eq!(
            bad(SettingsPatch {
                w2: Some(0.5),
                ..Default::default()
            }),
            "w2"
        );
        assert_eq!(
            bad(SettingsPatch {
                influence_radius: Some(-1.0),
                ..Default::default()
            }),
            "influence_radius"
        );
        assert_eq!(
            bad(SettingsPatch {
                prior: Some(Prior {
                    alpha: 0.0,
                    beta: 1.0
                }),
                ..Default::default()
            }),
            "prior"
        );
        let s = SettingsPatch {
            gamma: Some(0.0),
            ..Default::default()
        }
        .apply(base)
        .unwrap();
        assert_eq!(s.search.gamma.get(), 0.0);
    }

    fn reading(scores: &[(&str, f64)]) -> Reading {
        let scores = scores
            .iter()
            .map(|(k, v)| (k.to_string(), Score::new(*v).unwrap()))
            .collect();
        Reading::direct(scores, None, None)
    }
}
