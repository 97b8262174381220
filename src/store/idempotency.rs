//! Idempotency keys (IETF draft-ietf-httpapi-idempotency-key-header): the
//! first answer to a request with a key is remembered, and a repeat with the
//! same key and the same request answers it again instead of running twice.
//!
//! A key is claimed before the request runs; a repeat that arrives while it
//! runs waits for it. Only answers that changed state are remembered, and
//! they are journaled in the same record as the change, so a retry after a
//! restart still answers the first response. A request that fails changed
//! nothing: its claim is released and a retry runs afresh.
//!
//! What is remembered is what rebuilds the answer, not its bytes: the
//! status, the location and the observation the request created, shared with
//! the history ([`Answer::Observation`]). A key costs a few hundred bytes
//! whatever the site's size, so keys are bounded by count and age, and a key
//! lives its whole lifetime. A key whose observation was retracted keeps it
//! (counted in the session's bytes, [`Session::bytes`]) and still replays.
//! Journals and the replicated log carry the reference; reading them back
//! finds the observation again ([`resolve`]).

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde::{Deserialize, Serialize, Serializer};
use sha2::{Digest, Sha256};
use tokio::sync::watch;

use super::observation::{Observation, StoredDoc};
use super::session::Session;

/// A remembered answer: what rebuilds it, not its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Remembered {
    /// The key the client sent.
    pub key: String,
    /// SHA-256 of the request (method, path, body), hex.
    pub fingerprint: String,
    /// Status code.
    pub status: u16,
    /// `Location` header, if any.
    pub location: Option<String>,
    /// What the body is made from.
    pub answer: Answer,
    /// When it was first answered, ms since the epoch.
    pub at_ms: u64,
}

/// What a remembered answer's body is made from.
#[derive(Debug, Clone)]
pub enum Answer {
    /// The JSON body itself: a created session's view, a few hundred bytes.
    Body(String),
    /// The observation it created, shared with the history (and kept after a
    /// retraction while the key lives): the body is its JSON, rebuilt
    /// byte for byte on each replay.
    Observation(Arc<Observation>),
    /// Read back from a journal, a snapshot or the replicated log: the id of
    /// the observation it created, and the observation itself when it was
    /// retracted before the snapshot; [`resolve`] finds it in the session.
    Pending {
        /// The observation's id.
        id: u64,
        /// The observation, when the history no longer holds it.
        kept: Option<Box<StoredDoc>>,
    },
}

/// Equal when they make the same body.
impl PartialEq for Answer {
    fn eq(&self, other: &Answer) -> bool {
        match (self, other) {
            (Answer::Body(a), Answer::Body(b)) => a == b,
            (Answer::Observation(a), Answer::Observation(b)) => Arc::ptr_eq(a, b) || a == b,
            (Answer::Pending { id: a, kept: ka }, Answer::Pending { id: b, kept: kb }) => {
                a == b && ka == kb
            }
            _ => false,
        }
    }
}

/// A remembered answer as journaled and replicated: the body for a
/// session's creation, a reference to its observation otherwise (and, in
/// a snapshot, the observation too when the history no longer holds it).
#[derive(Serialize, Deserialize)]
struct Doc {
    key: String,
    fingerprint: String,
    status: u16,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    location: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    body: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    observation: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kept: Option<Box<StoredDoc>>,
    at_ms: u64,
}

impl Serialize for Remembered {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (body, observation, kept) = match &self.answer {
            Answer::Body(b) => (Some(b.clone()), None, None),
            Answer::Observation(o) => (None, Some(o.id), None),
            Answer::Pending { id, kept } => (None, Some(*id), kept.clone()),
        };
        Doc {
            key: self.key.clone(),
            fingerprint: self.fingerprint.clone(),
            status: self.status,
            location: self.location.clone(),
            body,
            observation,
            kept,
            at_ms: self.at_ms,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Remembered {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let doc = Doc::deserialize(d)?;
        let answer = match (doc.body, doc.observation) {
            (_, Some(id)) => Answer::Pending { id, kept: doc.kept },
            (Some(body), None) => Answer::Body(body),
            (None, None) => {
                return Err(serde::de::Error::custom(
                    "a remembered answer has a body or an observation",
                ));
            }
        };
        Ok(Remembered {
            key: doc.key,
            fingerprint: doc.fingerprint,
            status: doc.status,
            location: doc.location,
            answer,
            at_ms: doc.at_ms,
        })
    }
}

impl Remembered {
    /// The 201 answer of a commit, at `location`, made of `answer`, for the
    /// request holding `claim` (a request without a key gets the same answer,
    /// just not remembered).
    pub fn created(
        claim: Option<&Claim>,
        location: String,
        answer: Answer,
        at_ms: u64,
    ) -> Remembered {
        let status = 201;
        match claim {
            Some(c) => c.answer(status, Some(location), answer, at_ms),
            None => Remembered {
                key: String::new(),
                fingerprint: String::new(),
                status,
                location: Some(location),
                answer,
                at_ms,
            },
        }
    }

    /// The JSON body, as first sent: built again from the observation.
    /// Empty for an answer read back and not yet resolved ([`resolve`]).
    pub fn body(&self) -> String {
        match &self.answer {
            Answer::Body(b) => b.clone(),
            Answer::Observation(o) => {
                serde_json::to_string(&**o).expect("an observation serialises")
            }
            Answer::Pending { .. } => String::new(),
        }
    }

    /// In a snapshot of `session`: the observation written beside the key
    /// when the history no longer holds it (it was retracted), so the key
    /// still replays after a restart.
    pub(super) fn for_snapshot(self, session: &Session) -> Remembered {
        match &self.answer {
            Answer::Observation(o)
                if session
                    .observations()
                    .binary_search_by_key(&o.id, |h| h.id)
                    .is_err() =>
            {
                let kept = serde_json::to_value(super::observation::Stored::of(o))
                    .and_then(serde_json::from_value::<StoredDoc>)
                    .ok()
                    .map(Box::new);
                Remembered {
                    answer: Answer::Pending { id: o.id, kept },
                    ..self
                }
            }
            _ => self,
        }
    }
}

/// `r` with its observation found in `session` (the history, or an
/// observation retracted and still held), or built from the copy a snapshot
/// kept beside it; `None` when neither has it (the key is forgotten).
pub fn resolve(r: Remembered, session: &mut Session) -> Option<Remembered> {
    let Answer::Pending { id, kept } = &r.answer else {
        return Some(r);
    };
    let o = match (session.held(*id), kept) {
        (Some(o), _) => o.clone(),
        (None, Some(doc)) => {
            let stored = super::observation::Stored::Read(doc.clone());
            session.retain(stored.into_observation(None).ok()?)
        }
        (None, None) => return None,
    };
    Some(Remembered {
        answer: Answer::Observation(o),
        ..r
    })
}

/// How long, how many and how many bytes of keys are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyPolicy {
    /// A key is forgotten this long after its first answer.
    pub ttl: Duration,
    /// Most keys held per table; the oldest answers go first.
    pub max: usize,
    /// Most bytes of keys held per table ([`Remembered::size`]: the key, its
    /// fingerprint and location, not the observation it shares with the
    /// history); the oldest go first, and the newest stays even when it alone
    /// is larger (forgetting the answer just given would let its retry run
    /// twice).
    pub max_bytes: usize,
}

/// The default [`KeyPolicy::max`]: 100,000 keys per table, more than one
/// keyed write a second for the whole of the default 24 h lifetime.
pub const DEFAULT_MAX_KEYS: usize = 100_000;

/// The default [`KeyPolicy::max_bytes`]: 64 MiB per table, room for the
/// default count of keys of up to about 400 characters each.
pub const DEFAULT_KEY_BYTES: usize = 64 * 1024 * 1024;

impl Default for KeyPolicy {
    fn default() -> Self {
        KeyPolicy {
            ttl: Duration::from_secs(24 * 3600),
            max: DEFAULT_MAX_KEYS,
            max_bytes: DEFAULT_KEY_BYTES,
        }
    }
}

impl Remembered {
    /// What holding this key costs, bytes: its strings, twice its key
    /// (the table's map and its order each hold one), a body when it holds
    /// one (a created session's), and a fixed overhead. The observation an
    /// answer is made from is the history's, and counted there.
    pub fn size(&self) -> usize {
        const OVERHEAD: usize = 160;
        let body = match &self.answer {
            Answer::Body(b) => b.len(),
            _ => 0,
        };
        body + 2 * self.key.len()
            + self.fingerprint.len()
            + self.location.as_ref().map_or(0, String::len)
            + OVERHEAD
    }
}

enum Entry {
    Running {
        fingerprint: String,
        done: watch::Receiver<bool>,
    },
    Answered(Arc<Remembered>),
}

/// What a request with a key is to do.
pub enum Begin {
    /// Run; commit with the claim.
    Run(Claim),
    /// Answer this again.
    Replay(Arc<Remembered>),
    /// The same key is running: wait on this, then begin again.
    Wait(watch::Receiver<bool>),
    /// The key was used for a different request.
    Reused,
}

/// One table of keys: a session's, or the store's for session creation.
#[derive(Default)]
pub struct Keys {
    policy: KeyPolicy,
    entries: HashMap<String, Entry>,
    /// Answered keys by age, oldest first: (answered at, key).
    order: VecDeque<(u64, String)>,
    /// Sum of [`Remembered::size`] over the answers held.
    bytes: usize,
}

impl std::fmt::Debug for Keys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Keys")
            .field("entries", &self.entries.len())
            .field("bytes", &self.bytes)
            .finish()
    }
}

/// Bytes of the keys `t` holds ([`Remembered::size`] summed).
pub fn bytes(t: &KeyTable) -> usize {
    lock(t).bytes
}

/// A shared table.
pub type KeyTable = Arc<Mutex<Keys>>;

/// A new shared table under `policy`.
pub(super) fn table(policy: KeyPolicy) -> KeyTable {
    Arc::new(Mutex::new(Keys {
        policy,
        ..Default::default()
    }))
}

fn lock(t: &KeyTable) -> std::sync::MutexGuard<'_, Keys> {
    t.lock().unwrap_or_else(|e| e.into_inner())
}

/// Looks `key` up for a request of `fingerprint` at `now_ms`, claiming it
/// when it is new.
pub fn begin(t: &KeyTable, key: &str, fingerprint: &str, now_ms: u64) -> Begin {
    let mut keys = lock(t);
    keys.forget_before(now_ms);
    match keys.entries.get(key) {
        Some(Entry::Answered(r)) if r.fingerprint == fingerprint => Begin::Replay(r.clone()),
        Some(Entry::Running {
            fingerprint: f,
            done,
        }) if f == fingerprint => Begin::Wait(done.clone()),
        Some(_) => Begin::Reused,
        None => {
            let (tx, rx) = watch::channel(false);
            keys.entries.insert(
                key.to_string(),
                Entry::Running {
                    fingerprint: fingerprint.to_string(),
                    done: rx,
                },
            );
            Begin::Run(Claim {
                table: t.clone(),
                key: key.to_string(),
                fingerprint: fingerprint.to_string(),
                done: Some(tx),
            })
        }
    }
}

/// Puts an answer in the table (a commit, or a journal's replay).
pub(super) fn remember(t: &KeyTable, r: Remembered) {
    let mut keys = lock(t);
    keys.insert(r);
}

/// Puts answers read back from disk in the table, oldest first, as its
/// expiry and its bound expect.
pub(super) fn restore(t: &KeyTable, mut answers: Vec<Remembered>) {
    answers.sort_by_key(|r| r.at_ms);
    let mut keys = lock(t);
    for r in answers {
        keys.insert(r);
    }
}

/// Every answer held, oldest first, for a snapshot of `session`: those
/// whose observation was retracted carry it beside them.
pub(super) fn answers(t: &KeyTable, session: &Session) -> Vec<Remembered> {
    let keys = lock(t);
    keys.order
        .iter()
        .filter_map(|(_, k)| match keys.entries.get(k) {
            Some(Entry::Answered(r)) => Some((**r).clone().for_snapshot(session)),
            _ => None,
        })
        .collect()
}

impl Keys {
    fn insert(&mut self, r: Remembered) {
        let size = r.size();
        while self.order.len() >= self.policy.max.max(1)
            || (!self.order.is_empty() && self.bytes + size > self.policy.max_bytes)
        {
            self.pop_oldest();
        }
        self.bytes += size;
        self.order.push_back((r.at_ms, r.key.clone()));
        if let Some(Entry::Answered(old)) = self
            .entries
            .insert(r.key.clone(), Entry::Answered(Arc::new(r)))
        {
            // A journal replaying a key twice: the first copy is no longer held.
            self.bytes = self.bytes.saturating_sub(old.size());
        }
    }

    /// Forgets the oldest answered key, if its answer is still the one held.
    fn pop_oldest(&mut self) {
        let Some((at, key)) = self.order.pop_front() else {
            return;
        };
        if let Some(Entry::Answered(r)) = self.entries.get(&key)
            && r.at_ms == at
        {
            self.bytes = self.bytes.saturating_sub(r.size());
            self.entries.remove(&key);
        }
    }

    fn forget_before(&mut self, now_ms: u64) {
        let ttl = self.policy.ttl.as_millis() as u64;
        while let Some((at, _)) = self.order.front() {
            if at.saturating_add(ttl) > now_ms {
                break;
            }
            let (_, key) = self.order.pop_front().expect("front exists");
            if let Some(Entry::Answered(r)) = self.entries.get(&key)
                && r.at_ms.saturating_add(ttl) <= now_ms
            {
                self.bytes = self.bytes.saturating_sub(r.size());
                self.entries.remove(&key);
            }
        }
    }
}

/// A running request's hold on its key. Completing it remembers the answer
/// and wakes the repeats; dropping it uncompleted (the request failed or was
/// cancelled) releases the key and wakes them to run afresh.
pub struct Claim {
    table: KeyTable,
    key: String,
    fingerprint: String,
    done: Option<watch::Sender<bool>>,
}

impl Claim {
    /// The record of an answer to this request, to journal with its change.
    pub fn answer(
        &self,
        status: u16,
        location: Option<String>,
        answer: Answer,
        at_ms: u64,
    ) -> Remembered {
        Remembered {
            key: self.key.clone(),
            fingerprint: self.fingerprint.clone(),
            status,
            location,
            answer,
            at_ms,
        }
    }

    /// Whether `r` answers this request: the same key and fingerprint.
    pub fn is_for(&self, r: &Remembered) -> bool {
        r.key == self.key && r.fingerprint == self.fingerprint
    }

    /// The answer its table now holds for this very request, if one was
    /// put there while it ran (another replica answered it first, and the
    /// change came through the replicated log).
    pub fn answered(&self) -> Option<Arc<Remembered>> {
        match lock(&self.table).entries.get(&self.key) {
            Some(Entry::Answered(r)) if self.is_for(r) => Some(r.clone()),
            _ => None,
        }
    }

    /// A session id drawn from the key and the fingerprint (SHA-256, as a
    /// UUID): the same request creates the same session on any replica.
    pub fn derived_id(&self) -> String {
        let hash = Sha256::new()
            .chain_update(self.key.as_bytes())
            .chain_update(b"\n")
            .chain_update(self.fingerprint.as_bytes())
            .finalize();
        let bytes: [u8; 16] = hash[..16].try_into().expect("SHA-256 has 32 bytes");
        uuid::Builder::from_random_bytes(bytes)
            .into_uuid()
            .to_string()
    }

    /// Remembers the answer and wakes the repeats.
    pub fn complete(mut self, r: Remembered) {
        remember(&self.table, r);
        if let Some(tx) = self.done.take() {
            let _ = tx.send(true);
        }
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        if self.done.is_some() {
            let mut keys = lock(&self.table);
            if matches!(keys.entries.get(&self.key), Some(Entry::Running { .. })) {
                keys.entries.remove(&self.key);
            }
            // Dropping the sender wakes every waiter.
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy(ttl_s: u64, max: usize) -> KeyTable {
        table(KeyPolicy {
            ttl: Duration::from_secs(ttl_s),
            max,
            ..KeyPolicy::default()
        })
    }

    /// Answers `key` with a body of `body` bytes at `at`.
    fn answer(t: &KeyTable, key: &str, body: usize, at: u64) -> Remembered {
        let Begin::Run(c) = begin(t, key, "f", at) else {
            panic!("{key} is new")
        };
        let a = c.answer(201, None, Answer::Body("x".repeat(body)), at);
        c.complete(a.clone());
        a
    }

    fn held(t: &KeyTable) -> Vec<String> {
        answers(t, &empty()).into_iter().map(|r| r.key).collect()
    }

    fn empty() -> Session {
        Session::new(None, crate::store::Settings::default())
    }

    #[test]
    fn tables_are_bounded_in_bytes_oldest_first() {
        let one = answer(&policy(60, 100), "p", 1000, 0).size();
        // Room for exactly three answers of 1,000-byte bodies.
        let t = table(KeyPolicy {
            max_bytes: 3 * one,
            ..KeyPolicy::default()
        });
        for (i, k) in ["a", "b", "c"].iter().enumerate() {
            answer(&t, k, 1000, i as u64);
        }
        assert_eq!(held(&t), ["a", "b", "c"], "at the budget: all kept");
        assert_eq!(bytes(&t), 3 * one);
        answer(&t, "d", 1000, 3);
        assert_eq!(held(&t), ["b", "c", "d"], "one past it: the oldest went");
        assert!(matches!(begin(&t, "a", "f", 4), Begin::Run(_)));
        // An answer larger than the whole budget stays, alone.
        answer(&t, "e", 10 * one, 5);
        assert_eq!(held(&t), ["e"]);
        assert!(matches!(begin(&t, "e", "f", 6), Begin::Replay(_)));
        // Expiry gives the bytes back.
        assert!(matches!(
            begin(&t, "z", "f", 24 * 3600 * 1000 + 6),
            Begin::Run(_)
        ));
        assert_eq!((held(&t).len(), bytes(&t)), (0, 0));
    }

    #[test]
    fn keys_replay_wait_refuse_and_expire() {
        let t = policy(60, 2);
        let Begin::Run(claim) = begin(&t, "k", "f1", 0) else {
            panic!("a new key runs")
        };
        let Begin::Wait(mut rx) = begin(&t, "k", "f1", 1) else {
            panic!("a repeat while it runs waits")
        };
        assert!(matches!(begin(&t, "k", "f2", 1), Begin::Reused));
        let answer = claim.answer(201, None, Answer::Body("{}".into()), 2);
        claim.complete(answer.clone());
        assert!(*rx.borrow_and_update());
        let Begin::Replay(r) = begin(&t, "k", "f1", 3) else {
            panic!("answered")
        };
        assert_eq!(*r, answer);
        assert!(matches!(begin(&t, "k", "f2", 3), Begin::Reused));
        // Forgotten after the time to live.
        assert!(matches!(begin(&t, "k", "f1", 62_001), Begin::Run(_)));
    }

    #[test]
    fn a_dropped_claim_releases_its_key_and_tables_are_bounded() {
        let t = policy(60, 2);
        let Begin::Run(claim) = begin(&t, "k", "f", 0) else {
            panic!()
        };
        let Begin::Wait(rx) = begin(&t, "k", "f", 0) else {
            panic!()
        };
        drop(claim);
        assert!(
            rx.has_changed().is_err(),
            "the waiter learns the sender is gone"
        );
        assert!(matches!(begin(&t, "k", "f", 0), Begin::Run(_)));
        for (i, k) in ["a", "b", "c"].iter().enumerate() {
            let Begin::Run(c) = begin(&t, k, "f", i as u64) else {
                panic!()
            };
            let a = c.answer(201, None, Answer::Body(String::new()), i as u64);
            c.complete(a);
        }
        assert_eq!(
            answers(&t, &empty())
                .iter()
                .map(|r| r.key.as_str())
                .collect::<Vec<_>>(),
            ["b", "c"]
        );
        assert!(
            matches!(begin(&t, "a", "f", 5), Begin::Run(_)),
            "the oldest went"
        );
    }
}
