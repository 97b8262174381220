//! One fused reading as the history holds it: compact, and reported as the
//! contract's `Observation` (`openapi.yaml`) whenever asked.
//!
//! A reading of a 10,000-obstacle site used to hold a string per score three
//! times over (its scores, its updates, its evidence) and the beliefs before
//! and after as six numbers: about 260 bytes a score. Here the obstacle ids
//! are interned once per site ([`SiteIds`], shared by every reading fused on
//! it) and a reading holds, per score, the obstacle's position on that site,
//! its score and the belief before (α, β), and a byte for the belief after:
//! 29 bytes. The rest is derived when
//! answered, and derived exactly:
//!
//! - the counts added (for retraction and replay): [`Evidence::of`] the score
//!   and the trust, the very call fusion made;
//! - the means: `α / (α + β)`, as [`crate::belief::Belief::mean`] computes them;
//! - the belief after: `before + counts` rounded once, moved by the units in
//!   the last place by which the belief's own fixed-point sum rounded
//!   otherwise (one byte a score: a few units either way; an after further
//!   off is kept whole beside), so what is answered is always, bit for bit,
//!   what fusion reported;
//! - `missing`: the site's obstacles in site order, less those scored.
//!
//! Journals and the replicated log keep the reported form ([`Stored`]), so a
//! record written before this representation reads back as it was.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::ser::{SerializeMap, SerializeSeq};
use serde::{Deserialize, Serialize, Serializer};

use super::session::{ObservationKind, ObstacleUpdate, Posterior};
use crate::belief::{Evidence, HalfLife, Score, Trust};
use crate::sensor::{Clamped, Disagreements, FailedSample, ReadBy};
use crate::site::Site;

/// The obstacle ids of one site, in site order, shared by every reading
/// fused on it: a reading names an obstacle by its position here.
#[derive(Debug, PartialEq, Eq)]
pub struct SiteIds {
    ids: Box<[Box<str>]>,
    /// Positions in the order of the ids (byte-wise), for lookups.
    by_id: Box<[u32]>,
    /// The ids again in that order, end to end, and where each ends: a
    /// reading's scores (sorted by id too) are resolved by one walk through
    /// contiguous memory ([`SiteIds::resolve`]), not a cache miss per id.
    sorted: Box<str>,
    ends: Box<[u32]>,
}

impl SiteIds {
    /// The ids of `site`.
    pub fn of(site: &Site) -> SiteIds {
        let ids = site
            .obstacles()
            .iter()
            .map(|o| o.id.as_str().into())
            .collect();
        SiteIds::with_order(ids, site.by_id().into())
    }

    /// Ids in this order (the first position of a repeated id wins).
    pub fn new(ids: Vec<String>) -> SiteIds {
        let ids: Box<[Box<str>]> = ids.into_iter().map(String::into_boxed_str).collect();
        let mut by_id: Vec<u32> = (0..ids.len() as u32).collect();
        by_id.sort_by(|&a, &b| ids[a as usize].cmp(&ids[b as usize]));
        by_id.dedup_by(|a, b| ids[*a as usize] == ids[*b as usize]);
        SiteIds::with_order(ids, by_id.into())
    }

    fn with_order(ids: Box<[Box<str>]>, by_id: Box<[u32]>) -> SiteIds {
        let mut sorted = String::new();
        let ends = by_id
            .iter()
            .map(|&p| {
                sorted.push_str(&ids[p as usize]);
                sorted.len() as u32
            })
            .collect();
        SiteIds {
            ids,
            by_id,
            sorted: sorted.into(),
            ends,
        }
    }

    /// The positions of `ids` (sorted, each once, as a `BTreeMap`'s keys),
    /// in their order, by one merge with the site's ids; the first id the
    /// site lacks is the error.
    pub fn resolve<'a>(&self, ids: impl Iterator<Item = &'a str>) -> Result<Vec<u32>, &'a str> {
        let mut out = Vec::with_capacity(ids.size_hint().0);
        let (mut k, mut start) = (0, 0);
        for id in ids {
            loop {
                let Some(&end) = self.ends.get(k) else {
                    return Err(id);
                };
                match self.sorted[start..end as usize].cmp(id) {
                    std::cmp::Ordering::Less => {
                        (k, start) = (k + 1, end as usize);
                    }
                    std::cmp::Ordering::Equal => {
                        out.push(self.by_id[k]);
                        break;
                    }
                    std::cmp::Ordering::Greater => return Err(id),
                }
            }
        }
        Ok(out)
    }

    /// Number of ids.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The id at `position`.
    pub fn id(&self, position: u32) -> &str {
        &self.ids[position as usize]
    }

    /// The position of `id`.
    pub fn position(&self, id: &str) -> Option<u32> {
        self.by_id
            .binary_search_by(|&p| (*self.ids[p as usize]).cmp(id))
            .ok()
            .map(|k| self.by_id[k])
    }

    /// Whether these are `site`'s ids, in its order.
    pub fn is_of(&self, site: &Site) -> bool {
        self.ids.len() == site.obstacles().len()
            && self
                .ids
                .iter()
                .zip(site.obstacles())
                .all(|(a, o)| **a == *o.id)
    }
}

/// One fused reading: what it scored, compactly, and everything else as
/// reported ([`Meta`], whose fields it reads as its own). Serialises as the
/// contract's `Observation`.
#[derive(Debug, Clone)]
pub struct Observation {
    meta: Meta,
    scored: Scored,
    /// [`Observation::bytes`], worked out once.
    bytes: usize,
}

impl std::ops::Deref for Observation {
    type Target = Meta;

    /// Its id, text, sensor and every other field but its scores.
    fn deref(&self) -> &Meta {
        &self.meta
    }
}

/// The scores of one reading, one entry per obstacle scored, in the order
/// of the obstacles' ids (the order they are answered in).
#[derive(Debug, Clone)]
struct Scored {
    /// The site it was fused on.
    site: Arc<SiteIds>,
    /// Position on `site` of each obstacle scored.
    obstacle: Box<[u32]>,
    /// The score fused, in [0, 1].
    score: Box<[f64]>,
    /// α, β before.
    before: Box<[[f64; 2]]>,
    /// α, β after, as the units in the last place by which each is off
    /// `before + counts` rounded once: α's in the high nibble, β's in the
    /// low, each `offset + 7` in 0..=14; [`FAR`] where either is further,
    /// and then in `far`.
    after: Box<[u8]>,
    /// α, β after where [`FAR`]: (entry, α, β), by entry.
    far: Box<[(u32, [f64; 2])]>,
}

/// The nibble of an after further than 7 units in the last place from the
/// one derived.
const FAR: u8 = 0xF;

/// `x` moved by `ulps` units in the last place (α, β are positive and finite,
/// so their bits order as they do).
fn moved(x: f64, ulps: i64) -> f64 {
    f64::from_bits((x.to_bits() as i64 + ulps) as u64)
}

/// The nibble of `actual` against `derived`.
fn nibble(derived: f64, actual: f64) -> u8 {
    let d = actual.to_bits() as i64 - derived.to_bits() as i64;
    if (-7..=7).contains(&d) && moved(derived, d) == actual {
        (d + 7) as u8
    } else {
        FAR
    }
}

/// One score being fused, as [`Observation::new`] takes it.
#[derive(Debug, Clone, Copy)]
pub struct Fused {
    /// Position of the obstacle on the site.
    pub obstacle: u32,
    /// The score.
    pub score: Score,
    /// α, β before.
    pub before: [f64; 2],
    /// α, β after.
    pub after: [f64; 2],
}

/// Everything of an observation but its scores: what [`Observation::new`]
/// takes beside them.
#[derive(Debug, Clone)]
pub struct Meta {
    /// Id within the session, from 1.
    pub id: u64,
    /// Direct scores or a prompt.
    pub kind: ObservationKind,
    /// The prompt, for prompts.
    pub text: Option<String>,
    /// `direct` for posted scores, else the sensor's name.
    pub sensor: ReadBy,
    /// Free-text origin the client gave (a user, a dashboard).
    pub source: Option<String>,
    /// Trust N it was fused with.
    pub trust: Trust,
    /// Its half-life, seconds, if it ages: it then weighs `N·2^(−age/h)`.
    pub half_life_s: Option<HalfLife>,
    /// Standard deviation per obstacle over repeated samples, when sampled.
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// Ids the sensor named that the site does not have.
    pub ignored: Vec<String>,
    /// What the sensor said about its reading, if anything.
    pub note: Option<String>,
    /// Why the sensor gave each score, per obstacle id.
    pub reasons: BTreeMap<String, String>,
    /// The language-model call behind it: model, latency, attempts, raw answers.
    pub audit: Option<crate::sensor::Audit>,
    /// Scores the sensor gave outside [0, 1], raw; fused clamped.
    pub clamped: Vec<Clamped>,
    /// Where the model and the lexicon disagreed, and what was fused there.
    pub disagreements: Option<Disagreements>,
    /// Samples that failed while a majority answered.
    pub failed_samples: Vec<FailedSample>,
    /// When it was fused (RFC 3339, UTC).
    pub created_at: String,
    /// The same, milliseconds since the Unix epoch: what its age is measured from.
    pub at_ms: u64,
}

/// The after a belief of `before` gets from `e` when rounding agrees with
/// the belief's fixed-point sum.
fn derived_after(before: [f64; 2], e: Evidence) -> [f64; 2] {
    [before[0] + e.dangerous(), before[1] + e.safe()]
}

fn posterior([alpha, beta]: [f64; 2]) -> Posterior {
    Posterior {
        alpha,
        beta,
        mean: alpha / (alpha + beta),
    }
}

impl Observation {
    /// An observation of `meta` scoring `fused` (in the order of the
    /// obstacles' ids on `site`, each obstacle once).
    pub fn new(meta: Meta, site: Arc<SiteIds>, fused: &[Fused]) -> Observation {
        let trust = meta.trust;
        let mut after = Vec::with_capacity(fused.len());
        let mut far = Vec::new();
        for (k, f) in fused.iter().enumerate() {
            let d = derived_after(f.before, Evidence::of(f.score, trust));
            let (a, b) = (nibble(d[0], f.after[0]), nibble(d[1], f.after[1]));
            if a == FAR || b == FAR {
                after.push(FAR << 4 | FAR);
                far.push((k as u32, f.after));
            } else {
                after.push(a << 4 | b);
            }
        }
        let scored = Scored {
            site,
            obstacle: fused.iter().map(|f| f.obstacle).collect(),
            score: fused.iter().map(|f| f.score.get()).collect(),
            before: fused.iter().map(|f| f.before).collect(),
            after: after.into(),
            far: far.into(),
        };
        let mut o = Observation {
            meta,
            scored,
            bytes: 0,
        };
        o.bytes = o.measure();
        o
    }

    /// The site it was fused on.
    pub fn site(&self) -> &Arc<SiteIds> {
        &self.scored.site
    }

    /// Number of obstacles scored.
    pub fn len(&self) -> usize {
        self.scored.score.len()
    }

    /// Whether it scored none.
    pub fn is_empty(&self) -> bool {
        self.scored.score.is_empty()
    }

    fn trust(&self) -> Trust {
        self.meta.trust
    }

    fn evidence_at(&self, k: usize, trust: Trust) -> Evidence {
        let score = Score::new(self.scored.score[k]).expect("scores were checked when made");
        Evidence::of(score, trust)
    }

    /// The belief after on entry `k`.
    fn after_at(&self, k: usize, trust: Trust) -> [f64; 2] {
        let s = &self.scored;
        let code = s.after[k];
        if code == FAR << 4 | FAR {
            let i = s
                .far
                .binary_search_by_key(&(k as u32), |(at, _)| *at)
                .expect("a far after is kept");
            return s.far[i].1;
        }
        let d = derived_after(s.before[k], self.evidence_at(k, trust));
        [
            moved(d[0], i64::from(code >> 4) - 7),
            moved(d[1], i64::from(code & 0xF) - 7),
        ]
    }

    /// The counts it added, by position on [`Observation::site`], in the
    /// order of the ids.
    pub fn evidence(&self) -> impl Iterator<Item = (u32, Evidence)> + '_ {
        let trust = self.trust();
        (0..self.len()).map(move |k| (self.scored.obstacle[k], self.evidence_at(k, trust)))
    }

    /// Score per obstacle id, in the order of the ids.
    pub fn scores(&self) -> impl Iterator<Item = (&str, f64)> + '_ {
        let s = &self.scored;
        s.obstacle
            .iter()
            .zip(s.score.iter())
            .map(|(&p, &v)| (s.site.id(p), v))
    }

    /// The score it gave obstacle `id`, if any.
    pub fn score(&self, id: &str) -> Option<f64> {
        let s = &self.scored;
        let p = s.site.position(id)?;
        let k = s
            .obstacle
            .binary_search_by(|&q| s.site.id(q).cmp(id))
            .ok()?;
        (s.obstacle[k] == p).then(|| s.score[k])
    }

    /// Per-obstacle effect, as reported (in the order of the ids).
    pub fn updates(&self) -> Vec<ObstacleUpdate> {
        let trust = self.trust();
        (0..self.len()).map(|k| self.update_at(k, trust)).collect()
    }

    fn update_at(&self, k: usize, trust: Trust) -> ObstacleUpdate {
        let s = &self.scored;
        ObstacleUpdate {
            obstacle: s.site.id(s.obstacle[k]).to_string(),
            score: s.score[k],
            before: posterior(s.before[k]),
            after: posterior(self.after_at(k, trust)),
        }
    }

    /// The site's obstacles it gave no score, in site order.
    pub fn missing(&self) -> impl Iterator<Item = &str> + '_ {
        let s = &self.scored;
        let mut scored = vec![false; s.site.len()];
        for &p in s.obstacle.iter() {
            scored[p as usize] = true;
        }
        (0..s.site.len() as u32)
            .filter(move |&p| !scored[p as usize])
            .map(|p| s.site.id(p))
    }

    /// Bytes it holds, all told (its site's ids are shared, and not counted).
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    fn measure(&self) -> usize {
        let strings = |v: &[String]| v.iter().map(|s| s.len() + 24).sum::<usize>();
        let opt = |s: &Option<String>| s.as_ref().map_or(0, String::len);
        // Maps: a node's share per entry, with its key's and value's heap.
        let map_entry = 48;
        let n = self.len();
        std::mem::size_of::<Observation>()
            + n * (4 + 8 + 16 + 1)
            + self.scored.far.len() * 24
            + opt(&self.text)
            + opt(&self.source)
            + self.created_at.len()
            + strings(&self.ignored)
            + self
                .reasons
                .iter()
                .map(|(k, v)| k.len() + v.len() + map_entry)
                .sum::<usize>()
            + self
                .score_sd
                .as_ref()
                .map_or(0, |m| m.keys().map(|k| k.len() + map_entry).sum())
            + self
                .audit
                .as_ref()
                .and_then(|a| serde_json::to_string(a).ok())
                .map_or(0, |j| j.len())
            + self.clamped.len() * 64
            + self
                .disagreements
                .as_ref()
                .and_then(|d| serde_json::to_string(d).ok())
                .map_or(0, |j| j.len())
            + self.failed_samples.len() * 64
    }

    /// About how many bytes its JSON takes: what bounds a page in bytes.
    /// An estimate from the lengths of its ids, within a few percent of
    /// the JSON for readings of many scores.
    pub fn json_bytes(&self) -> usize {
        let s = &self.scored;
        // `"id":0.12,` in `scores` and `{"obstacle":"id","score":…,"before":
        // {"alpha":…,"beta":…,"mean":…},"after":{…}}` in `updates`: numbers
        // printed shortest, up to 24 characters each.
        let scored: usize = s.obstacle.iter().map(|&p| 2 * s.site.id(p).len()).sum();
        let missing = s.site.len() - self.len();
        let missing_ids: usize = self.missing().map(str::len).sum();
        400 + self
            .bytes
            .saturating_sub(std::mem::size_of::<Observation>() + self.len() * 29)
            + scored
            + self.len() * 200
            + missing_ids
            + missing * 3
    }

    /// The reported form, owned: what the journal keeps and an answer says.
    pub fn report(&self) -> Report {
        Report {
            id: self.id,
            kind: self.kind,
            text: self.text.clone(),
            sensor: self.sensor,
            source: self.source.clone(),
            trust: self.meta.trust.get(),
            half_life_s: self.half_life_s,
            scores: self.scores().map(|(k, v)| (k.to_string(), v)).collect(),
            score_sd: self.score_sd.clone(),
            updates: self.updates(),
            ignored: self.ignored.clone(),
            missing: self.missing().map(str::to_string).collect(),
            note: self.note.clone(),
            reasons: self.reasons.clone(),
            audit: self.audit.clone(),
            clamped: self.clamped.clone(),
            disagreements: self.disagreements.clone(),
            failed_samples: self.failed_samples.clone(),
            created_at: self.created_at.clone(),
        }
    }

    /// An observation back from its reported form at `at_ms`, naming its
    /// obstacles by position on `hint` when `hint` is the site it was fused
    /// on (the ids it scored and missed are the site's, in its order), else
    /// on a site of its own ids. Fails on a score or trust out of range, or
    /// on an update without a score.
    pub fn from_report(
        r: Report,
        at_ms: u64,
        hint: Option<&Arc<SiteIds>>,
    ) -> Result<Observation, String> {
        let trust = Trust::new(r.trust).map_err(|e| e.to_string())?;
        let site = match hint.filter(|h| fits(h, &r)) {
            Some(h) => h.clone(),
            None => {
                // Its missing ids in their order first, so `missing` derives
                // in the order it was reported.
                let mut ids = r.missing.clone();
                ids.extend(r.updates.iter().map(|u| u.obstacle.clone()));
                Arc::new(SiteIds::new(ids))
            }
        };
        let mut fused = Vec::with_capacity(r.updates.len());
        let mut updates = r.updates;
        updates.sort_by(|a, b| a.obstacle.cmp(&b.obstacle));
        for u in &updates {
            let score = Score::new(u.score).map_err(|e| e.to_string())?;
            if r.scores.get(&u.obstacle) != Some(&u.score) {
                return Err(format!("the update of `{}` has no score", u.obstacle));
            }
            fused.push(Fused {
                obstacle: site
                    .position(&u.obstacle)
                    .ok_or_else(|| format!("`{}` is not on its site", u.obstacle))?,
                score,
                before: [u.before.alpha, u.before.beta],
                after: [u.after.alpha, u.after.beta],
            });
        }
        let meta = Meta {
            id: r.id,
            kind: r.kind,
            text: r.text,
            sensor: r.sensor,
            source: r.source,
            trust,
            half_life_s: r.half_life_s,
            score_sd: r.score_sd,
            ignored: r.ignored,
            note: r.note,
            reasons: r.reasons,
            audit: r.audit,
            clamped: r.clamped,
            disagreements: r.disagreements,
            failed_samples: r.failed_samples,
            created_at: r.created_at,
            at_ms,
        };
        Ok(Observation::new(meta, site, &fused))
    }
}

/// Whether `site` is the one `r` was fused on: every id scored is on it, and
/// the rest of it, in its order, is what `r` reported missing.
fn fits(site: &SiteIds, r: &Report) -> bool {
    if r.updates.len() + r.missing.len() != site.len() {
        return false;
    }
    let mut scored = vec![false; site.len()];
    for u in &r.updates {
        match site.position(&u.obstacle) {
            Some(p) if !scored[p as usize] => scored[p as usize] = true,
            _ => return false,
        }
    }
    (0..site.len() as u32)
        .filter(|&p| !scored[p as usize])
        .map(|p| site.id(p))
        .eq(r.missing.iter().map(String::as_str))
}

/// Equal as reported, and fused at the same moment.
impl PartialEq for Observation {
    fn eq(&self, other: &Observation) -> bool {
        self.at_ms == other.at_ms && self.report() == other.report()
    }
}

/// One observation as the contract reports it (`Observation` in
/// `openapi.yaml`), owned: the journal's form, and what tests compare.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Id within the session, from 1.
    pub id: u64,
    /// Direct scores or a prompt.
    pub kind: ObservationKind,
    /// The prompt, for prompts.
    pub text: Option<String>,
    /// `direct` for posted scores, else the sensor's name.
    pub sensor: ReadBy,
    /// Free-text origin the client gave.
    pub source: Option<String>,
    /// Trust N it was fused with.
    pub trust: f64,
    /// Its half-life, seconds, if it ages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_life_s: Option<HalfLife>,
    /// Score per obstacle id.
    pub scores: BTreeMap<String, f64>,
    /// Standard deviation per obstacle over repeated samples, when sampled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// Per-obstacle effect, in the order of the ids.
    pub updates: Vec<ObstacleUpdate>,
    /// Ids the sensor named that the site does not have.
    pub ignored: Vec<String>,
    /// Obstacles it gave no score, in site order.
    pub missing: Vec<String>,
    /// What the sensor said about its reading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Why the sensor gave each score, per obstacle id.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub reasons: BTreeMap<String, String>,
    /// The language-model call behind it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub audit: Option<crate::sensor::Audit>,
    /// Scores the sensor gave outside [0, 1], raw.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clamped: Vec<Clamped>,
    /// Where the model and the lexicon disagreed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disagreements: Option<Disagreements>,
    /// Samples that failed while a majority answered.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failed_samples: Vec<FailedSample>,
    /// When it was fused (RFC 3339, UTC).
    pub created_at: String,
}

/// The reported form, borrowed and derived as it is written: what
/// [`Observation`] serialises as, field for field [`Report`]'s.
#[derive(Serialize)]
struct View<'a> {
    id: u64,
    kind: ObservationKind,
    text: &'a Option<String>,
    sensor: &'a ReadBy,
    source: &'a Option<String>,
    trust: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    half_life_s: Option<HalfLife>,
    scores: ScoresView<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    score_sd: &'a Option<BTreeMap<String, f64>>,
    updates: UpdatesView<'a>,
    ignored: &'a [String],
    missing: MissingView<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    note: &'a Option<String>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    reasons: &'a BTreeMap<String, String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    audit: &'a Option<crate::sensor::Audit>,
    #[serde(skip_serializing_if = "<[Clamped]>::is_empty")]
    clamped: &'a [Clamped],
    #[serde(skip_serializing_if = "Option::is_none")]
    disagreements: &'a Option<Disagreements>,
    #[serde(skip_serializing_if = "<[FailedSample]>::is_empty")]
    failed_samples: &'a [FailedSample],
    created_at: &'a str,
}

struct ScoresView<'a>(&'a Observation);
struct UpdatesView<'a>(&'a Observation);
struct MissingView<'a>(&'a Observation);

impl Serialize for ScoresView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (id, v) in self.0.scores() {
            map.serialize_entry(id, &v)?;
        }
        map.end()
    }
}

impl Serialize for UpdatesView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Update<'a> {
            obstacle: &'a str,
            score: f64,
            before: Posterior,
            after: Posterior,
        }
        let o = self.0;
        let trust = o.trust();
        let sc = &o.scored;
        let mut seq = s.serialize_seq(Some(o.len()))?;
        for k in 0..o.len() {
            seq.serialize_element(&Update {
                obstacle: sc.site.id(sc.obstacle[k]),
                score: sc.score[k],
                before: posterior(sc.before[k]),
                after: posterior(o.after_at(k, trust)),
            })?;
        }
        seq.end()
    }
}

impl Serialize for MissingView<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let o = self.0;
        let mut seq = s.serialize_seq(Some(o.scored.site.len() - o.len()))?;
        for id in o.missing() {
            seq.serialize_element(id)?;
        }
        seq.end()
    }
}

impl Serialize for Observation {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        View {
            id: self.id,
            kind: self.kind,
            text: &self.text,
            sensor: &self.sensor,
            source: &self.source,
            trust: self.meta.trust.get(),
            half_life_s: self.half_life_s,
            scores: ScoresView(self),
            score_sd: &self.score_sd,
            updates: UpdatesView(self),
            ignored: &self.ignored,
            missing: MissingView(self),
            note: &self.note,
            reasons: &self.reasons,
            audit: &self.audit,
            clamped: &self.clamped,
            disagreements: &self.disagreements,
            failed_samples: &self.failed_samples,
            created_at: &self.created_at,
        }
        .serialize(s)
    }
}

/// An observation as the journal and the replicated log keep it: its
/// reported form and its time in milliseconds. Written from the live
/// observation, read back as a [`StoredDoc`] that the session turns into
/// one again ([`crate::store::Session::commit_stored`]).
#[derive(Debug, Clone)]
pub enum Stored {
    /// An observation of this process, to write.
    Live(Arc<Observation>),
    /// One read back.
    Read(Box<StoredDoc>),
}

/// The stored form as read: the report, its time, and (in records written
/// before the counts were derived) the counts, which are derived again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredDoc {
    /// The observation as reported.
    pub observation: Report,
    /// Its [`Meta::at_ms`].
    pub at_ms: u64,
}

#[derive(Serialize)]
struct StoredOut<'a> {
    observation: &'a Observation,
    at_ms: u64,
}

impl Stored {
    /// The stored form of `o`.
    pub fn of(o: &Arc<Observation>) -> Stored {
        Stored::Live(o.clone())
    }

    /// The observation back, its obstacles on `hint` when it was fused there.
    pub fn into_observation(self, hint: Option<&Arc<SiteIds>>) -> Result<Arc<Observation>, String> {
        match self {
            Stored::Live(o) => Ok(o),
            Stored::Read(doc) => {
                Observation::from_report(doc.observation, doc.at_ms, hint).map(Arc::new)
            }
        }
    }

    /// Its id.
    pub fn id(&self) -> u64 {
        match self {
            Stored::Live(o) => o.id,
            Stored::Read(doc) => doc.observation.id,
        }
    }
}

impl Serialize for Stored {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Stored::Live(o) => StoredOut {
                observation: o,
                at_ms: o.at_ms,
            }
            .serialize(s),
            Stored::Read(doc) => doc.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Stored {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        StoredDoc::deserialize(d).map(|doc| Stored::Read(Box::new(doc)))
    }
}

/// Equal as written.
impl PartialEq for Stored {
    fn eq(&self, other: &Stored) -> bool {
        serde_json::to_value(self).ok() == serde_json::to_value(other).ok()
    }
}
