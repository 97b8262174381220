//! The session store: every session in memory, each behind its own lock, and
//! with a data directory each also on disk.
//!
//! The map of sessions is locked only to find, add or drop one; work on a session
//! takes that session's `RwLock`, so requests on different sessions never wait
//! for each other. The twin sits in an `Arc`: a plan clones the `Arc` under a
//! read lock and searches with no lock held, and a writer that finds the twin
//! shared by a running plan copies it (`Arc::make_mut`) rather than wait.
//!
//! Every change goes check → journal → commit under the session's write lock
//! ([`Session::prepare`], [`Store::persist`], [`Session::commit`]): a change
//! that fails its check or its write leaves the session as it was, and one
//! that is acknowledged is on disk under the fsync policy.

pub mod clock;
pub mod disk;
pub mod events;
pub mod idempotency;
pub mod nats;
pub mod observation;
mod replicated;
pub mod session;
pub mod settings;
pub mod view;

use std::collections::HashMap;
use std::io;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::Duration;

pub use disk::{Change, Disk, SiteDoc};
pub use events::{EventData, EventKind, EventLimits, Events, Item, SubscribeError, Subscription};
pub use idempotency::{Answer, Begin, Claim, KeyPolicy, KeyTable, Remembered};
pub use observation::{Observation, Report, SiteIds, Stored};
pub use replicated::Replica;
pub use session::{
    Applied, Checked, DEFAULT_MAX_HISTORY_BYTES, HistoryLimits, ObservationKind, ObstacleUpdate,
    Posterior, Reading, Session, SessionError, Write,
};
pub use settings::{SettingError, Settings, SettingsPatch};
pub use view::{SessionView, SiteSummary};

/// A session's twin as of a moment, taken under its lock ([`Store::twin_now`]).
#[derive(Debug, Clone)]
pub struct TwinNow {
    /// The twin, aged to `now_ms`.
    pub twin: Arc<Twin>,
    /// The session's settings.
    pub settings: Settings,
    /// The moment, milliseconds since the Unix epoch.
    pub now_ms: u64,
    /// The ageing readings' sums, when any age.
    pub ageing: Option<Arc<crate::belief::ageing::Ageing>>,
}

use crate::store::clock::Clock;
use crate::store::disk::journal::FsyncPolicy;
use crate::twin::Twin;
use crate::work::blocking;

/// One entry of the store's map: a session with its identity, its lock and
/// its keys. Its state is read
/// through [`Store`] and [`SessionEntry`] methods and changed only through [`Store`]'s
/// writes, so every change goes check → journal → commit.
#[derive(Debug)]
pub struct SessionEntry {
    id: String,
    created_at: String,
    last_used_ms: AtomicU64,
    /// The last use by a request to this replica (`last_used_ms` also
    /// counts the uses other replicas share).
    used_here_ms: AtomicU64,
    state: Arc<tokio::sync::RwLock<Session>>,
    keys: KeyTable,
    files: Option<Mutex<disk::SessionFiles>>,
    /// Set once the session is deleted: a writer that waited for its lock
    /// through the deletion must not write.
    removed: std::sync::atomic::AtomicBool,
    /// The changes committed, for subscribers.
    events: Arc<Events>,
    /// The sequence of the last change applied: the journal's record
    /// number, or the replicated log's stream sequence. Changed only under
    /// the session's write lock.
    seq: AtomicU64,
    /// Changes this replica appended since its last snapshot of the session
    /// (the replicated log's).
    since_snapshot: AtomicU64,
    /// The answer to the request that created it, if it had a key (kept
    /// for the replicated log's snapshots).
    create_answer: Option<Remembered>,
    /// Changes from the replicated log waiting for the session's lock: the
    /// follower leaves them here rather than wait for a writer, and whoever
    /// holds the lock next applies them ([`replicated`]).
    inbox: Mutex<std::collections::VecDeque<replicated::Inbound>>,
    /// Its settings, which never change after creation (read without the lock).
    settings: Settings,
    /// Until when this replica holds back its appends to the session: another
    /// lost a race for it (the replicated log's fairness, ms since the epoch).
    give_way_until_ms: AtomicU64,
    /// On the replicated log, the one who may change the session (a write,
    /// the follower, a catch-up) from its check to its commit; the state's
    /// own lock is then taken only to check and to apply, never across a
    /// round trip to NATS, so a read never waits behind a queued write.
    writer: Arc<tokio::sync::Mutex<()>>,
    /// The replicated log's last message of the session read here: `seq`,
    /// or a void change after it (what an append expects).
    tip: AtomicU64,
    /// Since when (ms since the epoch) the session has a change from the
    /// replicated log it cannot apply yet for want of the ones before it;
    /// 0 when it has none. Its reads are stale meanwhile.
    behind_since_ms: AtomicU64,
}

impl SessionEntry {
    fn new(
        id: String,
        created_at: String,
        now: u64,
        session: Session,
        keys: KeyTable,
        files: Option<disk::SessionFiles>,
        events: EventLimits,
    ) -> SessionEntry {
        let settings = session.settings;
        SessionEntry {
            id,
            created_at,
            last_used_ms: AtomicU64::new(now),
            used_here_ms: AtomicU64::new(now),
            state: Arc::new(tokio::sync::RwLock::new(session)),
            keys,
            files: files.map(Mutex::new),
            removed: Default::default(),
            events: Arc::new(Events::new(events)),
            seq: AtomicU64::new(0),
            since_snapshot: AtomicU64::new(0),
            create_answer: None,
            inbox: Mutex::default(),
            settings,
            give_way_until_ms: AtomicU64::new(0),
            writer: Arc::default(),
            tip: AtomicU64::new(0),
            behind_since_ms: AtomicU64::new(0),
        }
    }

    /// The sequence of the last change applied to the session: what
    /// `X-Twinpath-Seq` reports and `?min_seq=` waits for.
    pub fn seq(&self) -> u64 {
        self.seq.load(Ordering::SeqCst)
    }

    /// Session id.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Creation time (RFC 3339, UTC).
    pub fn created_at(&self) -> &str {
        &self.created_at
    }

    /// The session's events: what the store committed, for subscribers.
    pub fn events(&self) -> &Arc<Events> {
        &self.events
    }

    /// Looks up an idempotency key of a request to this session, claiming it
    /// when it is new (see [`idempotency::begin`]).
    pub fn begin(&self, key: &str, fingerprint: &str, now_ms: u64) -> Begin {
        idempotency::begin(&self.keys, key, fingerprint, now_ms)
    }

    /// The session as reported.
    pub async fn view(&self) -> SessionView {
        SessionView::of(&self.id, &self.created_at, &*self.state.read().await)
    }

    /// A page of the history, oldest first: at most `limit` observations
    /// after id `after` (0: from the start) and about `max_bytes` of JSON,
    /// shared with the history, and whether more follow ([`Session::page`]).
    pub async fn page(
        &self,
        after: u64,
        limit: usize,
        max_bytes: usize,
    ) -> (Vec<Arc<Observation>>, bool) {
        let session = self.state.read().await;
        let (page, more) = session.page(after, limit, max_bytes);
        (page.to_vec(), more)
    }

    /// The settings.
    pub async fn settings(&self) -> Settings {
        self.state.read().await.settings
    }

    /// The twin as last aged, for what needs only its site; 409 `no_site`
    /// when there is none yet.
    pub async fn site_twin(&self) -> Result<Arc<Twin>, SessionError> {
        self.state
            .read()
            .await
            .twin()
            .cloned()
            .ok_or(SessionError::NoSite)
    }

    /// How long the session has been unused: never while a subscriber
    /// watches it (a live view is a use).
    fn idle_for(&self, now: u64) -> Duration {
        if self.events.subscribers() > 0 {
            return Duration::ZERO;
        }
        Duration::from_millis(now.saturating_sub(self.last_used_ms.load(Ordering::Relaxed)))
    }
}

/// Why the store refused to add a session.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// It holds its limit.
    #[error(transparent)]
    Full(#[from] SessionLimit),
    /// The journal could not be written.
    #[error("the session could not be written to disk: {0}")]
    Disk(#[from] io::Error),
    /// The replicated log did not store it.
    #[error("the session could not be stored in the replicated log: {0}")]
    Log(String),
    /// The same keyed request created it on another replica: this answer.
    #[error("answered on another replica")]
    Answered(Arc<Remembered>),
}

/// Why a change was not journaled (and so not made).
#[derive(Debug, thiserror::Error)]
pub enum PersistError {
    /// The session was deleted while the change waited for its lock.
    #[error("session `{0}` was deleted")]
    Removed(String),
    /// The journal could not be written.
    #[error(transparent)]
    Disk(#[from] io::Error),
    /// The replicated log did not store it.
    #[error("{0}")]
    Log(String),
}

/// Why a change to a session was not made.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The session refused it.
    #[error(transparent)]
    Refused(#[from] SessionError),
    /// It could not be journaled.
    #[error(transparent)]
    Persist(#[from] PersistError),
    /// Its answer could not be written (a bug).
    #[error("the answer could not be serialised: {0}")]
    Answer(#[from] serde_json::Error),
    /// The same keyed request was answered on another replica while this
    /// one ran: that answer, to replay.
    #[error("answered on another replica")]
    Answered(Arc<Remembered>),
}

/// What a new site did to a session ([`Store::set_site`]).
#[derive(Debug, Clone)]
pub struct SiteReplaced {
    /// Observations replayed onto it (those naming an obstacle it has).
    pub replayed: usize,
    /// Ids of the old site's obstacles it lacks, in the old site's order.
    pub dropped: Vec<String>,
    /// The twin as installed.
    pub twin: Arc<Twin>,
}

/// The store was asked for more sessions than it may hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the server holds its limit of {0} sessions")]
pub struct SessionLimit(pub usize);

/// How long `?min_seq=` waits for the follower before it reads the session
/// from the replicated log itself.
const ASK_THE_LOG_AFTER: Duration = Duration::from_millis(100);

/// Most observations a session holds unless told otherwise (`--max-observations`).
pub const DEFAULT_MAX_OBSERVATIONS: usize = 100_000;

/// All sessions.
#[derive(Debug)]
pub struct Store {
    sessions: RwLock<HashMap<String, Arc<SessionEntry>>>,
    max_sessions: usize,
    clock: Arc<dyn Clock>,
    key_policy: KeyPolicy,
    /// How much history one session holds.
    history: HistoryLimits,
    /// Keys of `POST /v1/sessions`, which has no session yet to hold them.
    create_keys: KeyTable,
    backend: Backend,
    /// The bounds of each session's events.
    event_limits: EventLimits,
    /// A change was applied (any session): wakes `?min_seq=` waits.
    applied: tokio::sync::watch::Sender<u64>,
    /// Changes of one session (of this replica) between two snapshots.
    snapshot_every: u64,
}

/// Where a change is kept before it is applied: the seam between the
/// store's write protocol and what makes a change durable.
#[derive(Debug, Clone)]
enum Backend {
    /// Nowhere: the process's memory only.
    Memory,
    /// A file journal per session ([`durable`]).
    Disk(Disk),
    /// The replicated log on NATS JetStream ([`nats`]), shared by replicas.
    Nats(Arc<nats::Nats>),
}

/// Where a store keeps its sessions: what [`open`] is given, and the one
/// place a backend is chosen.
#[derive(Debug, Clone)]
pub enum BackendOptions {
    /// The process's memory only: a restart loses every session.
    Memory,
    /// A file journal per session under `dir` ([`disk`]).
    Disk {
        /// The data directory.
        dir: std::path::PathBuf,
        /// When an append reaches the disk.
        fsync: FsyncPolicy,
        /// Records of one session between two snapshots.
        snapshot_every: u64,
    },
    /// The replicated log on NATS JetStream ([`nats`]), shared by replicas.
    Nats {
        /// The servers and credentials.
        options: nats::NatsOptions,
        /// Changes of one session (of this replica) between two snapshots.
        snapshot_every: u64,
    },
}

/// Everything [`open`] needs: the store's limits and its backend.
#[derive(Debug, Clone)]
pub struct StoreOptions {
    /// Most sessions held at once ([`SessionLimit`] past it).
    pub max_sessions: usize,
    /// How idempotency keys are kept.
    pub key_policy: KeyPolicy,
    /// How much history one session holds.
    pub history: HistoryLimits,
    /// The bounds of each session's events.
    pub event_limits: EventLimits,
    /// Where sessions are kept.
    pub backend: BackendOptions,
}

impl StoreOptions {
    /// `backend` with no limit on sessions and the default limits otherwise
    /// (benchmarks, tools).
    pub fn new(backend: BackendOptions) -> StoreOptions {
        StoreOptions {
            max_sessions: usize::MAX,
            key_policy: KeyPolicy::default(),
            history: HistoryLimits::default(),
            event_limits: EventLimits::default(),
            backend,
        }
    }
}

/// The backend could not be opened: nothing is served.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The data directory cannot be read or written.
    #[error("the data directory cannot be opened: {0}")]
    Disk(#[from] io::Error),
    /// NATS cannot be reached, or its stream, bucket or object store
    /// cannot be opened.
    #[error("the replicated log cannot be opened: {0}")]
    Nats(String),
}

/// Opens the store `options` describe on `clock`: empty in memory; every
/// session of the data directory replayed; or every snapshot of the
/// replicated log loaded (the changes after them are applied by
/// [`Replica::follow`], which the caller runs).
pub async fn open(
    options: StoreOptions,
    clock: Arc<dyn Clock>,
) -> Result<(Store, Recovery), OpenError> {
    let store = Store::with_clock(options.max_sessions, clock, options.key_policy)
        .with_history_limits(options.history)
        .with_event_limits(options.event_limits);
    match options.backend {
        BackendOptions::Memory => Ok((store, Recovery::default())),
        BackendOptions::Disk {
            dir,
            fsync,
            snapshot_every,
        } => Ok(store.open_disk(&dir, fsync, snapshot_every)?),
        BackendOptions::Nats {
            options,
            snapshot_every,
        } => replicated::open(store, &options, snapshot_every)
            .await
            .map_err(OpenError::Nats),
    }
}

/// What [`open`] found on disk or in the replicated log.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Recovery {
    /// Sessions served again.
    pub loaded: usize,
    /// Sessions whose files are damaged: named in the log, left on disk,
    /// not served.
    pub failed: Vec<String>,
}

impl Store {
    /// An empty store in memory reading time from `clock`.
    pub fn with_clock(max_sessions: usize, clock: Arc<dyn Clock>, key_policy: KeyPolicy) -> Store {
        Store {
            sessions: RwLock::new(HashMap::new()),
            max_sessions,
            clock,
            key_policy,
            history: HistoryLimits::default(),
            create_keys: idempotency::table(key_policy),
            backend: Backend::Memory,
            event_limits: EventLimits::default(),
            applied: tokio::sync::watch::Sender::new(0),
            snapshot_every: 10_000,
        }
    }

    /// This store with each session's events bounded by `limits` (default
    /// [`EventLimits::default`]).
    pub fn with_event_limits(mut self, limits: EventLimits) -> Store {
        self.event_limits = limits;
        self
    }

    /// This store with at most `max` observations per session (default
    /// [`DEFAULT_MAX_OBSERVATIONS`]): past it an observation is refused,
    /// [`SessionError::HistoryFull`], until a retraction frees room. A
    /// history already longer (a restart with a lower limit) is kept.
    pub fn with_max_observations(mut self, max: usize) -> Store {
        self.history.max_observations = max;
        self
    }

    /// This store with each session's history bounded by `limits` (default
    /// [`HistoryLimits::default`]): past either bound an observation is
    /// refused ([`SessionError::HistoryFull`], [`SessionError::HistoryBytes`])
    /// until a retraction frees room, as [`Store::with_max_observations`].
    pub fn with_history_limits(mut self, limits: HistoryLimits) -> Store {
        self.history = limits;
        self
    }

    /// A store kept in `data_dir`: every session found there is replayed
    /// and served as it was. A session whose files are damaged is logged and
    /// skipped; the others load.
    fn open_disk(
        mut self,
        data_dir: &Path,
        policy: FsyncPolicy,
        snapshot_every: u64,
    ) -> io::Result<(Store, Recovery)> {
        let disk = Disk::open(data_dir, policy, snapshot_every)?;
        let now = self.now_ms();
        let mut recovery = Recovery::default();
        let mut map = HashMap::new();
        let mut creates = Vec::new();
        for (id, loaded) in load_all(disk.sessions()?, now) {
            match loaded {
                Ok(loaded) => {
                    creates.extend(loaded.files.create_answer().cloned());
                    let keys = idempotency::table(self.key_policy);
                    idempotency::restore(&keys, loaded.remembered);
                    let seq = loaded.files.seq();
                    let slot = SessionEntry::new(
                        loaded.id,
                        loaded.created_at,
                        now,
                        loaded.session,
                        keys,
                        Some(loaded.files),
                        self.event_limits,
                    );
                    slot.seq.store(seq, Ordering::SeqCst);
                    map.insert(id, Arc::new(slot));
                    recovery.loaded += 1;
                }
                Err(e) => {
                    tracing::error!(session = %id, error = %e,
                        "session not loaded: its files are damaged; left on disk as they are");
                    recovery.failed.push(id);
                }
            }
        }
        idempotency::restore(&self.create_keys, creates);
        if map.len() > self.max_sessions {
            // All are served (nothing stored is dropped for a flag); new
            // sessions wait until deletions and expiry bring the count under
            // the limit.
            tracing::warn!(
                loaded = map.len(),
                max_sessions = self.max_sessions,
                "the data directory holds {} sessions, more than --max-sessions {}: all are \
                 served, but creating a session answers 429 `session_limit` until fewer than {} \
                 remain (delete some, or let idle ones expire, or raise TWINPATH_MAX_SESSIONS)",
                map.len(),
                self.max_sessions,
                self.max_sessions
            );
        }
        self.sessions = RwLock::new(map);
        self.backend = Backend::Disk(disk);
        Ok((self, recovery))
    }

    /// Whether journals wait for [`Store::flush`] on a timer (the
    /// `interval` fsync policy) to reach the disk.
    pub fn flushes_on_timer(&self) -> bool {
        self.disk()
            .is_some_and(|d| d.policy == FsyncPolicy::Interval)
    }

    /// The file journal's directory, when sessions are kept in one.
    fn disk(&self) -> Option<&Disk> {
        match &self.backend {
            Backend::Disk(d) => Some(d),
            _ => None,
        }
    }

    /// This store as a replica of the replicated log: the follower and the
    /// uses and races it shares with the other replicas, each a no-op off
    /// the log.
    pub fn replica(&self) -> Replica<'_> {
        Replica { store: self }
    }

    /// How long the replicated log has been out of reach, if it is: what
    /// reads say in `X-Twinpath-Stale-Seconds`.
    pub fn stale_for(&self) -> Option<Duration> {
        match &self.backend {
            Backend::Nats(nats) => nats.down_for(),
            _ => None,
        }
    }

    /// How stale a read of `slot` may be: the log out of reach, or the
    /// session behind it (a change it cannot apply yet), whichever is longer.
    pub fn stale_for_session(&self, slot: &SessionEntry) -> Option<Duration> {
        let behind = match slot.behind_since_ms.load(Ordering::Relaxed) {
            0 => None,
            since => Some(Duration::from_millis(self.now_ms().saturating_sub(since))),
        };
        self.stale_for().max(behind)
    }

    /// Sessions behind the replicated log now (see [`Store::stale_for_session`]).
    pub fn behind(&self) -> usize {
        self.read_map()
            .values()
            .filter(|s| s.behind_since_ms.load(Ordering::Relaxed) != 0)
            .count()
    }

    /// The session with this id, marked as used now; on the replicated log,
    /// one this replica does not know yet is looked up in the log (created
    /// on another replica a moment ago) and caught up before it is called
    /// missing.
    pub async fn find(&self, id: &str) -> Option<Arc<SessionEntry>> {
        if let Some(slot) = self.get(id) {
            return Some(slot);
        }
        if let Backend::Nats(nats) = &self.backend {
            self.replica().discover(nats, id).await;
        }
        self.get(id)
    }

    /// Waits up to `within` until session `id` has applied change `min_seq`;
    /// whether it has. Only a replica of the replicated log waits: alone, a
    /// store has every change it will ever have.
    pub async fn wait_for(&self, id: &str, min_seq: u64, within: Duration) -> bool {
        let mut applied = self.applied.subscribe();
        let reached = || self.read_map().get(id).is_some_and(|s| s.seq() >= min_seq);
        if reached() || !self.is_replicated() {
            return reached();
        }
        let wait = async {
            while applied.changed().await.is_ok() {
                if reached() {
                    return true;
                }
            }
            false
        };
        // The sequence was answered by some replica, so the log holds it:
        // the follower is given a moment, then the session is read from
        // the log (a change the follower missed, or a session it has not
        // met yet, is not waited for in vain).
        let soon = within.min(ASK_THE_LOG_AFTER);
        if tokio::time::timeout(soon, wait).await.unwrap_or(false) {
            return true;
        }
        if let Backend::Nats(nats) = &self.backend {
            self.replica().refresh(nats, id).await;
        }
        let wait = async {
            while !reached() {
                if applied.changed().await.is_err() {
                    return false;
                }
            }
            true
        };
        tokio::time::timeout(within.saturating_sub(soon), wait)
            .await
            .unwrap_or(false)
    }

    /// Whether other replicas share these sessions (the replicated log).
    pub fn is_replicated(&self) -> bool {
        matches!(self.backend, Backend::Nats(_))
    }

    /// Now, by the store's clock.
    pub fn now_ms(&self) -> u64 {
        self.clock.now_ms()
    }

    /// Looks up an idempotency key of `POST /v1/sessions`, claiming it when
    /// it is new (see [`idempotency::begin`]).
    pub fn begin_create(&self, key: &str, fingerprint: &str, now_ms: u64) -> Begin {
        idempotency::begin(&self.create_keys, key, fingerprint, now_ms)
    }

    /// Whether the store holds its limit of sessions (checked again by
    /// [`Store::create`]; this lets a caller spare work it could not keep).
    pub fn check_room(&self) -> Result<(), SessionLimit> {
        match self.len() >= self.max_sessions {
            true => Err(SessionLimit(self.max_sessions)),
            false => Ok(()),
        }
    }

    /// Adds `session`, journaling its creation (site included) in one record
    /// with its answer (201, its view, its `Location`), which `claim`'s key
    /// then remembers. Fails, adding nothing, when the store is full or the
    /// write fails.
    pub async fn create(
        &self,
        session: Session,
        claim: Option<Claim>,
    ) -> Result<(Arc<SessionEntry>, Remembered), StoreError> {
        self.check_room()?;
        if let Backend::Nats(nats) = &self.backend {
            return self.replica().create(nats, session, claim).await;
        }
        let now = self.now_ms();
        let id = uuid::Uuid::new_v4().to_string();
        let created_at = crate::store::clock::rfc3339(now);
        let body = serde_json::to_string(&SessionView::of(&id, &created_at, &session))
            .map_err(io::Error::other)?;
        let answer = Remembered::created(
            claim.as_ref(),
            format!("/v1/sessions/{id}"),
            Answer::Body(body),
            now,
        );
        let disk = self.disk().cloned();
        let (session, files) = {
            let (id, created_at, answer) = (id.clone(), created_at.clone(), answer.clone());
            let remember = claim.is_some().then_some(answer);
            blocking::run(move || {
                let files = disk
                    .map(|disk| {
                        disk.create(
                            &id,
                            &created_at,
                            vec![Change::created(&session, &created_at)],
                            remember,
                        )
                    })
                    .transpose()?;
                Ok::<_, io::Error>((session, files))
            })
            .await?
        };
        let keys = idempotency::table(self.key_policy);
        let slot = Arc::new(SessionEntry::new(
            id.clone(),
            created_at,
            now,
            session,
            keys,
            files,
            self.event_limits,
        ));
        // The files were written with no lock held; the limit is checked
        // again now that the map is locked.
        slot.seq.store(1, Ordering::SeqCst);
        let mut map = self.sessions.write().unwrap_or_else(|e| e.into_inner());
        if map.len() >= self.max_sessions {
            drop(map);
            if let Some(disk) = self.disk()
                && let Err(e) = disk.delete(&id)
            {
                tracing::error!(session = %id, error = %e,
                    "a session refused for the limit could not be deleted from disk");
            }
            return Err(SessionLimit(self.max_sessions).into());
        }
        map.insert(id, slot.clone());
        drop(map);
        if let Some(c) = claim {
            c.complete(answer.clone());
        }
        self.applied.send_modify(|n| *n += 1);
        Ok((slot, answer))
    }

    /// Fuses `reading` into `slot`'s session; the answer (201, the
    /// observation, its `Location`) is journaled with it and remembered
    /// under `claim`'s key.
    pub async fn observe(
        &self,
        slot: &Arc<SessionEntry>,
        reading: Reading,
        claim: Option<Claim>,
    ) -> Result<Remembered, WriteError> {
        let (_, Some(answer)) = self
            .write(slot, Write::Observe(Box::new(reading)), claim)
            .await?
        else {
            unreachable!("an observation always has an answer")
        };
        Ok(answer)
    }

    /// Retracts observation `id` of `slot`'s session exactly.
    pub async fn retract(&self, slot: &Arc<SessionEntry>, id: u64) -> Result<(), WriteError> {
        self.write(slot, Write::Retract(id), None).await.map(drop)
    }

    /// Replaces `slot`'s site by `twin`'s (built with no lock held), replaying
    /// the history onto it: how many observations were replayed, which
    /// obstacles the old site had and the new one lacks, and the twin as
    /// installed.
    pub async fn set_site(
        &self,
        slot: &Arc<SessionEntry>,
        twin: Twin,
    ) -> Result<SiteReplaced, WriteError> {
        let (applied, _) = self.write(slot, Write::Site(Box::new(twin)), None).await?;
        let Applied::Site { replayed, dropped } = applied else {
            unreachable!("a site write applies as one")
        };
        Ok(SiteReplaced {
            replayed,
            dropped,
            twin: slot.site_twin().await?,
        })
    }

    /// The one write protocol, under the session's write lock and off the
    /// executor: check (changing nothing) → journal (with the answer, for a
    /// key) → apply (cannot fail) → remember the key's answer → snapshot
    /// when due. A failed check or journal write leaves the session as it was.
    async fn write(
        &self,
        slot: &Arc<SessionEntry>,
        write: Write,
        claim: Option<Claim>,
    ) -> Result<(Applied, Option<Remembered>), WriteError> {
        if let Backend::Nats(nats) = &self.backend {
            return self.replica().write(nats, slot, write, claim).await;
        }
        let mut session = slot.state.clone().write_owned().await;
        let (slot, disk, clock) = (slot.clone(), self.disk().cloned(), self.clock.clone());
        let limits = self.history;
        let done = blocking::run(move || {
            let now = clock.now_ms();
            let checked = session.check(write, now, limits)?;
            let answer = answer_of(&slot, &checked, claim.as_ref(), now)?;
            let remember = claim.is_some().then(|| answer.clone()).flatten();
            persist(disk.as_ref(), &slot, Change::of(&checked), remember)?;
            let seq = slot.seq() + 1;
            let applied = commit(&slot, &mut session, checked, answer.as_ref(), seq, now)?;
            // Remembered before any snapshot, which keeps only answered keys.
            if let (Some(c), Some(a)) = (claim, &answer) {
                c.complete(a.clone());
            }
            compact_if_due(disk.as_ref(), &slot, &session);
            Ok((applied, answer))
        })
        .await;
        self.applied.send_modify(|n| *n += 1);
        done
    }

    /// `slot`'s twin as of now, with its settings, the moment it is of and,
    /// when readings age, their sums: taken under the read lock, the write
    /// lock only to age evidence that has a half-life, and all under the same
    /// lock (so the sums index the same site as the twin). 409 `no_site`
    /// when it has no site yet.
    pub async fn twin_now(&self, slot: &SessionEntry) -> Result<TwinNow, SessionError> {
        let now = self.now_ms();
        let take = move |session: &Session| -> Result<TwinNow, SessionError> {
            Ok(TwinNow {
                twin: session.twin().cloned().ok_or(SessionError::NoSite)?,
                settings: session.settings,
                now_ms: now,
                ageing: (!session.ageing().is_empty()).then(|| session.ageing().clone()),
            })
        };
        {
            let session = slot.state.read().await;
            if !session.is_stale(now) {
                return take(&session);
            }
        }
        let mut session = slot.state.clone().write_owned().await;
        let inline = session.ageing_cells() <= INLINE_AGEING_CELLS;
        let mut age = move || {
            session.age(now);
            take(&session)
        };
        // Ageing updates the field's gains. A few obstacles' worth (tens of
        // microseconds) is done here: the hop to another thread would cost
        // as much again. More is blocking work, off the executor.
        if inline {
            age()
        } else {
            blocking::run(age).await
        }
    }

    /// Flushes every journal with unflushed appends (the `interval` policy's
    /// tick); how many failed.
    pub fn flush(&self) -> usize {
        let slots: Vec<Arc<SessionEntry>> = self.read_map().values().cloned().collect();
        let mut failed = 0;
        for slot in slots {
            if let Some(files) = &slot.files
                && let Err(e) = lock(files).sync()
            {
                tracing::error!(session = %slot.id, error = %e, "journal flush failed");
                failed += 1;
            }
        }
        failed
    }

    /// The session with this id, marked as used now.
    pub fn get(&self, id: &str) -> Option<Arc<SessionEntry>> {
        let slot = self.read_map().get(id).cloned()?;
        let now = self.now_ms();
        slot.last_used_ms.store(now, Ordering::Relaxed);
        slot.used_here_ms.store(now, Ordering::Relaxed);
        Some(slot)
    }

    /// Drops a session, from disk too; whether it existed. Blocking: it
    /// waits for the session's writes in flight, so none is acknowledged
    /// after it is gone (call it off the async executor).
    pub fn remove(&self, id: &str) -> io::Result<bool> {
        self.remove_if(id, Change::Deleted, |_| true)
    }

    /// [`Store::remove`], if `still` holds of the slot once its writes in
    /// flight are done; `why` is [`Change::Deleted`] or [`Change::Expired`]
    /// (what the replicated log records). Its last event is `deleted`.
    fn remove_if(
        &self,
        id: &str,
        why: Change,
        still: impl Fn(&SessionEntry) -> bool,
    ) -> io::Result<bool> {
        let Some(slot) = self.read_map().get(id).cloned() else {
            return Ok(false);
        };
        if let Backend::Nats(nats) = &self.backend {
            return self.replica().remove(nats, &slot, why, still);
        }
        // Writers hold the session lock from check to commit: taking it
        // waits for them, and the mark stops any that was already waiting
        // for it from writing after.
        let _writers = slot.state.blocking_write();
        if slot.removed.load(Ordering::SeqCst) || !still(&slot) {
            return Ok(false);
        }
        if let Some(disk) = self.disk() {
            disk.delete(id)?;
        }
        self.forget(&slot);
        Ok(true)
    }

    /// Drops every session unused for longer than `idle`, from disk too; how
    /// many went. Blocking, as [`Store::remove`].
    pub fn expire(&self, idle: Duration) -> usize {
        let now = self.now_ms();
        let idle_ids: Vec<String> = self
            .read_map()
            .values()
            .filter(|s| s.idle_for(now) > idle)
            .map(|s| s.id.clone())
            .collect();
        idle_ids
            .iter()
            .filter(|id| {
                // Idle still, once its writes in flight are done.
                match self.remove_if(id, Change::Expired, |s| s.idle_for(self.now_ms()) > idle) {
                    Ok(gone) => gone,
                    Err(e) => {
                        tracing::error!(session = %id, error = %e, "expired session not deleted from disk");
                        false
                    }
                }
            })
            .count()
    }

    /// A page of the sessions, newest first (by creation time, then id): at
    /// most `limit` of those after `after` (a creation time and id, as a
    /// previous page's last session has them), and whether more follow.
    /// Listing is not a use: no session's idle time is reset.
    pub fn page(
        &self,
        after: Option<(&str, &str)>,
        limit: usize,
    ) -> (Vec<Arc<SessionEntry>>, bool) {
        let mut slots: Vec<Arc<SessionEntry>> = self
            .read_map()
            .values()
            .filter(|s| after.is_none_or(|a| (s.created_at(), s.id()) < a))
            .cloned()
            .collect();
        // RFC 3339 times of one width in UTC order as their text does.
        slots.sort_unstable_by(|a, b| (b.created_at(), b.id()).cmp(&(a.created_at(), a.id())));
        let more = slots.len() > limit;
        slots.truncate(limit);
        (slots, more)
    }

    /// Number of sessions.
    pub fn len(&self) -> usize {
        self.read_map().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Marks `slot` removed (under its write lock), ends its event streams
    /// and drops it from the map.
    fn forget(&self, slot: &SessionEntry) {
        slot.removed.store(true, Ordering::SeqCst);
        let gone = serde_json::json!({ "id": slot.id }).to_string();
        slot.events.publish(EventKind::Deleted, gone.into());
        self.sessions
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&slot.id);
        self.applied.send_modify(|n| *n += 1);
    }

    fn read_map(&self) -> std::sync::RwLockReadGuard<'_, HashMap<String, Arc<SessionEntry>>> {
        self.sessions.read().unwrap_or_else(|e| e.into_inner())
    }
}

/// Loads sessions on every core: each is independent, and a restart of many
/// is parse- and build-bound.
fn load_all(
    sessions: Vec<(String, std::path::PathBuf)>,
    now: u64,
) -> Vec<(String, Result<disk::Loaded, String>)> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = sessions.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let workers: Vec<_> = sessions
            .chunks(chunk)
            .map(|part| {
                let worker = scope.spawn(move || {
                    part.iter()
                        .map(|(id, dir)| (id.clone(), disk::load(id, dir, now)))
                        .collect::<Vec<_>>()
                });
                (part, worker)
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|(part, w)| {
                w.join().unwrap_or_else(|_| {
                    // Never silently: a loader that panicked fails its sessions.
                    part.iter()
                        .map(|(id, _)| (id.clone(), Err("its loader panicked".to_string())))
                        .collect()
                })
            })
            .collect()
    })
}

/// The event an applied change publishes: the observation as answered, the
/// id retracted, or the new site's summary with how many observations were
/// replayed onto it.
fn event_of(
    applied: &Applied,
    answer: Option<&Remembered>,
    session: &Session,
) -> Result<(EventKind, EventData), serde_json::Error> {
    Ok(match applied {
        Applied::Observed(_) => (
            EventKind::Observation,
            match answer.map(|a| &a.answer) {
                Some(Answer::Observation(o)) => EventData::Observation(o.clone()),
                _ => answer.map_or_else(String::new, Remembered::body).into(),
            },
        ),
        Applied::Retracted(id) => (
            EventKind::Retraction,
            serde_json::json!({ "id": id }).to_string().into(),
        ),
        Applied::Site { replayed, dropped } => (
            EventKind::Site,
            serde_json::to_string(&serde_json::json!({
                "site": session.twin().map(|t| SiteSummary::of(t)),
                "replayed": replayed,
                "dropped": dropped,
            }))?
            .into(),
        ),
    })
}

/// The answer a checked change gives, if it has one: an observation's 201.
fn answer_of(
    slot: &SessionEntry,
    checked: &Checked,
    claim: Option<&Claim>,
    now: u64,
) -> Result<Option<Remembered>, serde_json::Error> {
    let Checked::Observe(o) = checked else {
        return Ok(None);
    };
    let location = format!("/v1/sessions/{}/observations/{}", slot.id, o.id);
    Ok(Some(Remembered::created(
        claim,
        location,
        Answer::Observation(o.clone()),
        now,
    )))
}

/// Applies a change that was checked and kept (as number `seq`) to
/// `slot`'s session at `now`, and publishes it to the session's events
/// (under the lock, so events keep the changes' order).
fn commit(
    slot: &SessionEntry,
    session: &mut Session,
    checked: Checked,
    answer: Option<&Remembered>,
    seq: u64,
    now: u64,
) -> Result<Applied, serde_json::Error> {
    if let Checked::Retract(id) = checked {
        slot.events.let_go(id);
    }
    let applied = session.apply(checked, now);
    slot.seq.store(seq, Ordering::SeqCst);
    let (kind, data) = event_of(&applied, answer, session)?;
    slot.events.publish(kind, data);
    Ok(applied)
}

/// Journals `change` of `slot`'s session with `remember`; a no-op in
/// memory. Called under the session's write lock, before the commit.
fn persist(
    disk: Option<&Disk>,
    slot: &SessionEntry,
    change: Change,
    remember: Option<Remembered>,
) -> Result<(), PersistError> {
    if slot.removed.load(Ordering::SeqCst) {
        return Err(PersistError::Removed(slot.id.clone()));
    }
    let (Some(disk), Some(files)) = (disk, &slot.files) else {
        return Ok(());
    };
    let started = std::time::Instant::now();
    lock(files).append(vec![change], remember, disk.policy)?;
    crate::metric::JOURNAL_APPEND
        .get()
        .record(started.elapsed().as_secs_f64());
    Ok(())
}

/// Folds the journal into a snapshot when it has grown enough. Called under
/// the session's write lock, after the commit. A failure is logged: the
/// journal still holds everything.
fn compact_if_due(disk: Option<&Disk>, slot: &SessionEntry, session: &Session) {
    let (Some(disk), Some(files)) = (disk, &slot.files) else {
        return;
    };
    let mut files = lock(files);
    if files.snapshot_due(disk.snapshot_every)
        && let Err(e) = files.snapshot(session, idempotency::answers(&slot.keys, session))
    {
        tracing::error!(session = %slot.id, error = %e, "snapshot failed; the journal keeps growing");
    }
}

/// Grid cells of gain changes that ageing does on the async executor rather
/// than on the blocking pool: at most about 150 µs (~4.5 ns a cell when the
/// distances are computed; about 1 ns once the field keeps the obstacle's
/// kernel), near what the hop to a blocking thread and back costs.
pub const INLINE_AGEING_CELLS: usize = 32_768;

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests;
