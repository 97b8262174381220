//! One session's state: its settings, its twin and the history of readings
//! fused into it, with every change split into a check that changes nothing
//! and a commit that cannot fail, so a change can be journaled in between.
//!
//! Readings that age (a half-life) keep their full counts in the history, and
//! their weighed sums in an [`Ageing`] updated as readings come and go; the
//! twin's aged counts are read from those sums at the moment asked
//! ([`Session::age`]), at a cost that does not grow with the history, and
//! retraction and replay stay exact (see [`crate::belief::ageing`]).

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::observation::{Fused, Meta, Observation, SiteIds, Stored};
use super::settings::Settings;
use crate::belief::ageing::{self, Ageing};
use crate::belief::{Evidence, HalfLife, Score, Trust};
use crate::sensor::{
    Clamped, DisagreementAction, Disagreements, FailedSample, ReadBy, SensorKind, Unmentioned,
};
use crate::site::Site;
use crate::twin::Twin;

/// Where an observation came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationKind {
    /// Scores posted directly.
    Scores,
    /// A prompt read by a sensor.
    Prompt,
}

/// One obstacle's Beta posterior at one moment, as an answer reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Posterior {
    /// α: the prior's plus the (aged) pseudo-counts of danger.
    pub alpha: f64,
    /// β: the prior's plus the (aged) pseudo-counts of safety.
    pub beta: f64,
    /// The posterior mean α / (α + β), strictly inside (0, 1).
    pub mean: f64,
}

/// What one observation did to one obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleUpdate {
    /// Obstacle id.
    pub obstacle: String,
    /// Score fused.
    pub score: f64,
    /// Belief before.
    pub before: Posterior,
    /// Belief after.
    pub after: Posterior,
}

/// A reading about to be fused: everything but its effect.
#[derive(Debug, Clone)]
pub struct Reading {
    /// Direct scores or a prompt.
    pub kind: ObservationKind,
    /// The prompt, for prompts.
    pub text: Option<String>,
    /// `direct` or the sensor.
    pub sensor: ReadBy,
    /// Client-given origin.
    pub source: Option<String>,
    /// Trust, or the session's.
    pub trust: Option<Trust>,
    /// Half-life, or the session's.
    pub half_life: Option<HalfLife>,
    /// Score per obstacle id; every id must exist in the site.
    pub scores: BTreeMap<String, Score>,
    /// Base-rate scores of the obstacles a prompt does not concern, fused
    /// only when the session's `unmentioned` setting is `base_rate`.
    pub unmentioned: BTreeMap<String, Score>,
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
    /// Scores given outside [0, 1], raw.
    pub clamped: Vec<Clamped>,
    /// Where the model and the lexicon disagree; settled by the session's
    /// [`DisagreementAction`] when the reading is checked.
    pub disagreements: Option<Disagreements>,
    /// Samples that failed while a majority answered.
    pub failed_samples: Vec<FailedSample>,
}

impl Reading {
    /// A sensor's reading of prompt `text` about `briefs`: scores that are not
    /// in [0, 1] or name no obstacle of `briefs` go to `ignored`.
    pub fn prompt(
        text: String,
        sensor: SensorKind,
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
        // Base rates are the sensor's own, for obstacles it was shown.
        let unmentioned = read
            .unmentioned
            .into_iter()
            .filter(|(id, _)| known.contains(id.as_str()) && !scores.contains_key(id))
            .filter_map(|(id, v)| Score::new(v).ok().map(|s| (id, s)))
            .collect();
        Reading {
            kind: ObservationKind::Prompt,
            text: Some(text),
            sensor: sensor.into(),
            source,
            trust,
            half_life: None,
            scores,
            unmentioned,
            score_sd: read.score_sd,
            ignored,
            note: read.note,
            reasons: read.reasons,
            audit: read.audit,
            clamped: read.clamped,
            disagreements: read.disagreements,
            failed_samples: read.failed_samples,
        }
    }

    /// Adds the base rates of the obstacles the prompt does not concern to
    /// what is fused, when `unmentioned` asks for every obstacle scored.
    fn admit_unmentioned(&mut self, unmentioned: Unmentioned) {
        let silence = std::mem::take(&mut self.unmentioned);
        if unmentioned == Unmentioned::BaseRate {
            for (id, score) in silence {
                self.scores.entry(id).or_insert(score);
            }
        }
    }

    /// Fuses, for each obstacle in its disagreements, what `action` says:
    /// the model's score (kept), the lexicon's (with its reason), or none.
    fn settle(&mut self, action: DisagreementAction) {
        let Some(d) = self.disagreements.as_mut() else {
            return;
        };
        d.action = action;
        for (id, one) in &d.obstacles {
            match action {
                DisagreementAction::Flag => {}
                DisagreementAction::Lexicon => {
                    if let Ok(score) = Score::new(one.lexicon) {
                        self.scores.insert(id.clone(), score);
                        self.reasons.insert(id.clone(), one.lexicon_reason.clone());
                    }
                }
                DisagreementAction::Skip => {
                    self.scores.remove(id);
                    self.reasons.remove(id);
                }
            }
            if action != DisagreementAction::Flag
                && let Some(sd) = self.score_sd.as_mut()
            {
                // The spread was the model's, and its score is not fused.
                sd.remove(id);
            }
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
            sensor: ReadBy::Direct,
            source,
            trust,
            half_life: None,
            scores,
            unmentioned: BTreeMap::new(),
            score_sd: None,
            ignored: Vec::new(),
            note: None,
            reasons: BTreeMap::new(),
            audit: None,
            clamped: Vec::new(),
            disagreements: None,
            failed_samples: Vec::new(),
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
    /// The history holds its limit of observations.
    #[error(
        "the session holds its limit of {0} observations: retract some \
         (DELETE /v1/sessions/{{id}}/observations/{{oid}}) or start a new session"
    )]
    HistoryFull(usize),
    /// The history holds its limit of bytes.
    #[error(
        "the session's history holds {held} bytes and this observation takes {adds}; \
         the limit is {limit} bytes (--max-history-bytes): retract some \
         (DELETE /v1/sessions/{{id}}/observations/{{oid}}) or start a new session"
    )]
    HistoryBytes {
        /// Bytes held.
        held: usize,
        /// Bytes the refused observation takes.
        adds: usize,
        /// The limit.
        limit: usize,
    },
}

/// How much history a session holds: past either bound an observation is
/// refused until a retraction frees room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HistoryLimits {
    /// Most observations (`--max-observations`).
    pub max_observations: usize,
    /// Most bytes of observations, [`Session::bytes`] (`--max-history-bytes`).
    pub max_bytes: usize,
}

/// The default [`HistoryLimits::max_bytes`]: 256 MiB per session, some 9,000
/// readings that score every obstacle of a 1,000-obstacle site, 900 of a
/// 10,000-obstacle one, a million of a few obstacles.
pub const DEFAULT_MAX_HISTORY_BYTES: usize = 256 * 1024 * 1024;

impl Default for HistoryLimits {
    fn default() -> Self {
        HistoryLimits {
            max_observations: super::DEFAULT_MAX_OBSERVATIONS,
            max_bytes: DEFAULT_MAX_HISTORY_BYTES,
        }
    }
}

/// A change asked of a session.
#[derive(Debug)]
pub enum Write {
    /// Fuse a reading.
    Observe(Box<Reading>),
    /// Retract the observation with this id.
    Retract(u64),
    /// Install a new site's twin (built by [`Settings::twin`]), replaying
    /// the history onto it.
    Site(Box<Twin>),
}

/// A change that passed its check ([`Session::check`]): ready to journal,
/// and then to apply, which cannot fail.
#[derive(Debug)]
pub enum Checked {
    /// An observation, with its effect worked out: the one the history will
    /// hold (and an idempotency key may share).
    Observe(Arc<Observation>),
    /// A retraction of an observation the history holds.
    Retract(u64),
    /// A new site's twin.
    Site(Box<Twin>),
}

/// What an applied change did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Applied {
    /// The observation with this id joined the history.
    Observed(u64),
    /// The observation with this id left the history.
    Retracted(u64),
    /// The site was replaced; this many observations were replayed onto it.
    Site {
        /// Observations that touched at least one obstacle of the new site.
        replayed: usize,
        /// Ids of the old site's obstacles the new one lacks, in the old
        /// site's order: their beliefs are gone with them.
        dropped: Vec<String>,
    },
}

/// One session's state.
#[derive(Debug, Clone)]
pub struct Session {
    /// Display name.
    pub name: Option<String>,
    /// Its settings, valid by construction.
    pub settings: Settings,
    twin: Option<Arc<Twin>>,
    /// The ids of the twin's site (or, while a journal is read back, of the
    /// site it will have), which the readings fused on it share.
    site_ids: Option<Arc<SiteIds>>,
    observations: Vec<Arc<Observation>>,
    next_observation: u64,
    /// Retracted observations that something else still holds (an
    /// idempotency key answers with them until it expires): counted in
    /// [`Session::bytes`] until let go.
    retained: Vec<Arc<Observation>>,
    /// [`Observation::bytes`] summed over the history and `retained`.
    bytes: usize,
    /// The weighed sums of the observations with a half-life, by obstacle of
    /// the twin: while there are any, the twin's aged counts follow the clock.
    /// Shared with the plans that read it; a write copies it only while
    /// one does.
    ageing: Arc<Ageing>,
    /// The moment the twin's aged counts were computed for.
    aged_at: u64,
    /// What ageing costs, once asked ([`Session::ageing_cells`]); `None`
    /// after the ageing readings changed.
    ageing_cells: Option<usize>,
}

impl Session {
    /// An empty session.
    pub fn new(name: Option<String>, settings: Settings) -> Session {
        Session {
            name,
            settings,
            twin: None,
            site_ids: None,
            observations: Vec::new(),
            next_observation: 1,
            retained: Vec::new(),
            bytes: 0,
            ageing: Arc::default(),
            aged_at: 0,
            ageing_cells: None,
        }
    }

    /// The twin, once a site is set, as last aged ([`Session::age`]).
    pub fn twin(&self) -> Option<&Arc<Twin>> {
        self.twin.as_ref()
    }

    /// The history, oldest first.
    pub fn observations(&self) -> &[Arc<Observation>] {
        &self.observations
    }

    /// The id the next observation gets.
    pub fn next_observation(&self) -> u64 {
        self.next_observation
    }

    /// Bytes its observations hold ([`Observation::bytes`]): the history's
    /// and those retracted that an idempotency key still answers with.
    pub fn bytes(&mut self) -> usize {
        self.let_go();
        self.bytes
    }

    /// Forgets the retracted observations nothing else holds any more.
    fn let_go(&mut self) {
        let mut freed = 0;
        self.retained.retain(|o| {
            let held = Arc::strong_count(o) > 1;
            if !held {
                freed += o.bytes();
            }
            held
        });
        self.bytes -= freed;
    }

    /// The observations held, and at most `limit` of them after id `after`
    /// (ids ascend with the history), found by bisection, stopping early
    /// once their JSON comes to `max_bytes` ([`Observation::json_bytes`];
    /// the first always counts): a page of the history, and whether more
    /// follow it.
    pub fn page(&self, after: u64, limit: usize, max_bytes: usize) -> (&[Arc<Observation>], bool) {
        let from = self.observations.partition_point(|o| o.id <= after);
        let rest = &self.observations[from..];
        let mut end = 0;
        let mut bytes = 0usize;
        while end < rest.len().min(limit) {
            bytes = bytes.saturating_add(rest[end].json_bytes());
            if end > 0 && bytes > max_bytes {
                break;
            }
            end += 1;
        }
        (&rest[..end], rest.len() > end)
    }

    /// The observation with this id: in the history, or retracted and still
    /// held ([`Session::bytes`]).
    pub fn held(&self, id: u64) -> Option<&Arc<Observation>> {
        self.position(id)
            .ok()
            .map(|at| &self.observations[at])
            .or_else(|| self.retained.iter().find(|o| o.id == id))
    }

    /// Keeps `o`, an observation retracted before, for what still holds it
    /// (a key read back from a snapshot); returns the one kept.
    pub fn retain(&mut self, o: Arc<Observation>) -> Arc<Observation> {
        if let Some(held) = self.held(o.id) {
            return held.clone();
        }
        self.bytes += o.bytes();
        self.retained.push(o.clone());
        o
    }

    /// The sums of the readings that age, by obstacle index of the twin.
    pub fn ageing(&self) -> &Arc<Ageing> {
        &self.ageing
    }

    /// Whether the twin must be aged to be current at `now_ms`.
    pub fn is_stale(&self, now_ms: u64) -> bool {
        !self.ageing.is_empty() && self.twin.is_some() && self.aged_at != now_ms
    }

    /// The grid cells [`Session::age`] visits: every obstacle with ageing
    /// evidence gets a new gain, each touching the cells within the
    /// influence radius of its footprint. Known before ageing, so a caller
    /// can tell work of a few microseconds from work for another thread.
    pub fn ageing_cells(&mut self) -> usize {
        if let Some(cells) = self.ageing_cells {
            return cells;
        }
        let cells = self.twin.as_ref().map_or(0, |twin| {
            self.ageing
                .obstacles()
                .map(|i| twin.field().gain_change_cells(twin.grid(), twin.site(), i))
                .sum()
        });
        self.ageing_cells = Some(cells);
        cells
    }

    /// Brings the aged counts of the twin to `now_ms`, each ageing reading's
    /// counts weighed by `2^(−age/h)`: read from the sums kept as readings
    /// came and went ([`Ageing::at`]), at a cost that grows with the
    /// obstacles, not the history; summed over the history only when the
    /// clock went back behind a reading. A no-op when nothing ages.
    pub fn age(&mut self, now_ms: u64) {
        if !self.is_stale(now_ms) {
            return;
        }
        let Some(twin) = self.twin.as_mut() else {
            return;
        };
        let n = twin.site().obstacles().len();
        let site_ids = self.site_ids.as_ref();
        let aged = self
            .ageing
            .at(now_ms, n)
            .unwrap_or_else(|| recompute_on(twin, site_ids, &self.observations, now_ms));
        Arc::make_mut(twin).set_aged(&aged);
        self.aged_at = now_ms;
    }

    /// Replaces the site. The history is kept and replayed onto the new site
    /// for every obstacle id it still has; returns how many observations
    /// touched at least one obstacle of the new site.
    pub fn set_site(&mut self, site: Site, now_ms: u64) -> usize {
        let twin = self.settings.twin(site);
        self.set_twin(twin, now_ms)
    }

    /// Installs a twin built by [`Settings::twin`], replaying the history
    /// onto it as [`Session::set_site`] does; returns the observations replayed.
    pub fn set_twin(&mut self, mut twin: Twin, now_ms: u64) -> usize {
        // The same ids (a journal read back names them before the site is
        // built) stay shared with the readings that name them.
        if !self
            .site_ids
            .as_ref()
            .is_some_and(|ids| ids.is_of(twin.site()))
        {
            self.site_ids = Some(Arc::new(SiteIds::of(twin.site())));
        }
        let mut replayed = 0;
        let mut lasting = Vec::new();
        // The sums are by obstacle index, which the new site renumbers.
        self.ageing = Arc::default();
        for o in &self.observations {
            let evidence = evidence_on(&twin, self.site_ids.as_ref(), o);
            match o.half_life_s {
                Some(h) => Arc::make_mut(&mut self.ageing).add(h, o.at_ms, &evidence),
                None => lasting.extend(evidence.iter().copied()),
            }
            replayed += usize::from(!evidence.is_empty());
        }
        // One call: each obstacle's gain is refreshed once, however long the
        // history (a restart replays it all).
        twin.add_evidence(&lasting);
        self.twin = Some(Arc::new(twin));
        self.aged_at = u64::MAX;
        self.ageing_cells = None;
        self.age(now_ms);
        replayed
    }

    /// Names the ids of the site a journal read back will end with, before
    /// its twin is built, so the readings read back share them. A no-op once
    /// the session has a twin.
    pub(crate) fn expect_site(&mut self, ids: SiteIds) {
        if self.twin.is_none() {
            self.site_ids = Some(Arc::new(ids));
        }
    }

    /// Ids of this session's obstacles that `site` does not have: what
    /// replacing the site with it drops.
    pub(crate) fn dropped_by(&self, site: &crate::site::Site) -> Vec<String> {
        let Some(old) = &self.twin else {
            return Vec::new();
        };
        old.site()
            .obstacles()
            .iter()
            .filter(|o| site.index_of(&o.id).is_none())
            .map(|o| o.id.clone())
            .collect()
    }

    /// Checks a reading and builds its observation at `now_ms`, changing
    /// nothing but the twin's ageing (so `before` is the belief of now).
    /// Every score must name an obstacle of the site. Where the reading's
    /// sensors disagree, the session's `disagreements` setting says what is
    /// fused.
    pub fn prepare(
        &mut self,
        mut reading: Reading,
        now_ms: u64,
    ) -> Result<Observation, SessionError> {
        reading.settle(self.settings.disagreements);
        reading.admit_unmentioned(self.settings.unmentioned);
        self.age(now_ms);
        let twin = self.twin.as_ref().ok_or(SessionError::NoSite)?;
        let site_ids = self.site_ids.clone().expect("a twin has its site's ids");
        let trust = reading.trust.unwrap_or(self.settings.trust);
        let beliefs = twin.beliefs();
        // The scores and the site's ids are both sorted by id: one merge
        // resolves them all.
        let positions = site_ids
            .resolve(reading.scores.keys().map(String::as_str))
            .map_err(|id| SessionError::UnknownObstacle(id.to_string()))?;
        let mut fused = Vec::with_capacity(reading.scores.len());
        for (&i, &score) in positions.iter().zip(reading.scores.values()) {
            let mut belief = beliefs[i as usize];
            let before = [belief.alpha(), belief.beta()];
            belief.add(Evidence::of(score, trust));
            fused.push(Fused {
                obstacle: i,
                score,
                before,
                after: [belief.alpha(), belief.beta()],
            });
        }
        let meta = Meta {
            id: self.next_observation,
            kind: reading.kind,
            text: reading.text,
            sensor: reading.sensor,
            source: reading.source,
            trust,
            half_life_s: reading.half_life.or(self.settings.half_life_s),
            score_sd: reading.score_sd,
            ignored: reading.ignored,
            note: reading.note,
            reasons: reading.reasons,
            audit: reading.audit,
            clamped: reading.clamped,
            disagreements: reading.disagreements,
            failed_samples: reading.failed_samples,
            created_at: crate::store::clock::rfc3339(now_ms),
            at_ms: now_ms,
        };
        Ok(Observation::new(meta, site_ids, &fused))
    }

    /// Checks `write` at `now_ms`, changing nothing but the twin's ageing. An
    /// observation is refused while the history holds `limits`' observations
    /// or would pass its bytes.
    pub fn check(
        &mut self,
        write: Write,
        now_ms: u64,
        limits: HistoryLimits,
    ) -> Result<Checked, SessionError> {
        match write {
            Write::Observe(_) if self.observations.len() >= limits.max_observations => {
                Err(SessionError::HistoryFull(limits.max_observations))
            }
            Write::Observe(r) => {
                let o = self.prepare(*r, now_ms)?;
                let held = self.bytes();
                if held.saturating_add(o.bytes()) > limits.max_bytes {
                    return Err(SessionError::HistoryBytes {
                        held,
                        adds: o.bytes(),
                        limit: limits.max_bytes,
                    });
                }
                Ok(Checked::Observe(Arc::new(o)))
            }
            Write::Retract(id) => self.check_retract(id).map(|()| Checked::Retract(id)),
            Write::Site(twin) => Ok(Checked::Site(twin)),
        }
    }

    /// Applies a checked change at `now_ms`; the twin is current after it.
    pub fn apply(&mut self, checked: Checked, now_ms: u64) -> Applied {
        match checked {
            Checked::Observe(o) => {
                let id = self.commit(o).id;
                self.age(now_ms);
                Applied::Observed(id)
            }
            Checked::Retract(id) => {
                self.retract(id, now_ms)
                    .expect("a checked retraction names an observation held");
                Applied::Retracted(id)
            }
            Checked::Site(twin) => {
                let dropped = self.dropped_by(twin.site());
                Applied::Site {
                    replayed: self.set_twin(*twin, now_ms),
                    dropped,
                }
            }
        }
    }

    /// Adds an observation from [`Session::prepare`] (or a journal) to the
    /// history and its counts to the twin. Cannot fail. The twin of an ageing
    /// observation is current again after [`Session::age`].
    pub fn commit(&mut self, observation: Arc<Observation>) -> &Arc<Observation> {
        self.next_observation = self.next_observation.max(observation.id + 1);
        if let Some(twin) = self.twin.as_mut() {
            let evidence = evidence_on(twin, self.site_ids.as_ref(), &observation);
            if let Some(h) = observation.half_life_s {
                // Its counts reach the twin weighed, through `age`.
                Arc::make_mut(&mut self.ageing).add(h, observation.at_ms, &evidence);
                self.aged_at = u64::MAX;
                self.ageing_cells = None;
            } else {
                Arc::make_mut(twin).add_evidence(&evidence);
            }
        }
        self.bytes += observation.bytes();
        self.observations.push(observation);
        self.observations.last().expect("just pushed")
    }

    /// Commits an observation read back from a journal or the replicated
    /// log; fails, changing nothing, on one that does not read back.
    pub fn commit_stored(&mut self, stored: Stored) -> Result<&Arc<Observation>, String> {
        let o = stored.into_observation(self.site_ids.as_ref())?;
        Ok(self.commit(o))
    }

    /// Prepares and commits a reading at `now_ms`.
    pub fn observe(
        &mut self,
        reading: Reading,
        now_ms: u64,
    ) -> Result<&Arc<Observation>, SessionError> {
        let observation = self.prepare(reading, now_ms)?;
        let at = self.observations.len();
        self.commit(Arc::new(observation));
        self.age(now_ms);
        Ok(&self.observations[at])
    }

    /// Fails, changing nothing, unless observation `id` is in the history.
    pub fn check_retract(&self, id: u64) -> Result<(), SessionError> {
        self.position(id).map(drop)
    }

    /// Where observation `id` is in the history (ids ascend with it).
    fn position(&self, id: u64) -> Result<usize, SessionError> {
        self.observations
            .binary_search_by_key(&id, |o| o.id)
            .map_err(|_| SessionError::UnknownObservation(id))
    }

    /// Retracts observation `id` exactly: its counts leave every obstacle of the
    /// current site it touched, and it leaves the history (kept, and counted,
    /// while an idempotency key still answers with it).
    pub fn retract(&mut self, id: u64, now_ms: u64) -> Result<Arc<Observation>, SessionError> {
        let at = self.position(id)?;
        let o = self.observations.remove(at);
        if let Some(twin) = self.twin.as_mut() {
            let evidence = evidence_on(twin, self.site_ids.as_ref(), &o);
            if let Some(h) = o.half_life_s {
                Arc::make_mut(&mut self.ageing).remove(h, o.at_ms, &evidence);
                self.aged_at = u64::MAX;
                self.ageing_cells = None;
                if self.ageing.is_empty() {
                    // Nothing ages any more: the aged counts go back to zero.
                    let n = twin.site().obstacles().len();
                    Arc::make_mut(twin).set_aged(&vec![[0.0, 0.0]; n]);
                }
            } else {
                Arc::make_mut(twin)
                    .retract(&evidence)
                    .expect("a recorded observation's counts are held");
            }
        }
        if Arc::strong_count(&o) > 1 {
            self.retained.push(o.clone());
        } else {
            self.bytes -= o.bytes();
        }
        self.age(now_ms);
        Ok(o)
    }

    /// Restores the id counter a journal recorded (retracted ids are never
    /// given again).
    pub fn restore_next_observation(&mut self, next: u64) {
        self.next_observation = self.next_observation.max(next);
    }
}

/// The aged counts of `twin`'s obstacles at `now_ms`, summed reading by reading
/// over `history` ([`ageing::recompute`]): what the incremental sums are
/// checked against, and what they fall back to when the clock went back.
pub fn recompute(twin: &Twin, history: &[Arc<Observation>], now_ms: u64) -> Vec<[f64; 2]> {
    recompute_on(twin, None, history, now_ms)
}

fn recompute_on(
    twin: &Twin,
    site_ids: Option<&Arc<SiteIds>>,
    history: &[Arc<Observation>],
    now_ms: u64,
) -> Vec<[f64; 2]> {
    let readings: Vec<_> = history
        .iter()
        .filter_map(|o| Some((o.half_life_s?, o.at_ms, evidence_on(twin, site_ids, o))))
        .collect();
    ageing::recompute(
        readings.iter().map(|(h, t, e)| (*h, *t, e.as_slice())),
        now_ms,
        twin.site().obstacles().len(),
    )
}

/// `o`'s counts by obstacle index of `twin`, for the ids its site has: read
/// off directly when `o` was fused on `site_ids`, the ids of `twin`'s site.
fn evidence_on(
    twin: &Twin,
    site_ids: Option<&Arc<SiteIds>>,
    o: &Observation,
) -> Vec<(usize, Evidence)> {
    if site_ids.is_some_and(|ids| Arc::ptr_eq(ids, o.site())) {
        return o.evidence().map(|(p, e)| (p as usize, e)).collect();
    }
    o.evidence()
        .filter_map(|(p, e)| twin.site().index_of(o.site().id(p)).map(|i| (i, e)))
        .collect()
}
