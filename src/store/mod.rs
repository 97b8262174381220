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

pub mod durable;
pub mod idempotency;
pub mod session;
pub mod settings;

use std::collections::HashMap;
use std::io;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::Duration;

pub use durable::{Change, Disk, SiteDoc};
pub use idempotency::{KeyPolicy, KeyTable, Remembered};
pub use session::{
    BeliefSnapshot, Observation, ObservationKind, ObstacleUpdate, Reading, Session, SessionError,
    Stored,
};
pub use settings::{SettingError, Settings, SettingsPatch};

use crate::clock::Clock;
use crate::journal::FsyncPolicy;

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
    /// Its idempotency keys.
    pub keys: KeyTable,
    files: Option<Mutex<durable::SessionFiles>>,
    /// Set once the session is deleted: a writer that waited for its lock
    /// through the deletion must not write.
    removed: std::sync::atomic::AtomicBool,
}

impl Slot {
    fn new(
        id: String,
        created_at: String,
        now: u64,
        session: Session,
        keys: KeyTable,
        files: Option<durable::SessionFiles>,
    ) -> Slot {
        Slot {
            id,
            created_at,
            last_used_ms: AtomicU64::new(now),
            state: Arc::new(tokio::sync::RwLock::new(session)),
            keys,
            files: files.map(Mutex::new),
            removed: Default::default(),
        }
    }

    fn idle_for(&self, now: u64) -> Duration {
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
    clock: Arc<dyn Clock>,
    key_policy: KeyPolicy,
    /// Keys of `POST /v1/sessions`, which has no session yet to hold them.
    pub create_keys: KeyTable,
    disk: Option<Disk>,
}

/// What [`Store::open`] found on disk.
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
            create_keys: idempotency::table(key_policy),
            disk: None,
        }
    }

    /// A store kept in `data_dir`: every session found there is replayed
    /// and served as it was. A session whose files are damaged is logged and
    /// skipped; the others load.
    pub fn open(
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
                    let slot = Slot::new(
                        loaded.id,
                        loaded.created_at,
                        now,
                        loaded.session,
                        keys,
                        Some(loaded.files),
                    );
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
        self.max_sessions = self.max_sessions.max(map.len());
        self.sessions = RwLock::new(map);
        self.disk = Some(disk);
        Ok((self, recovery))
    }

    /// The fsync policy, when on disk.
    pub fn fsync_policy(&self) -> Option<FsyncPolicy> {
        self.disk.as_ref().map(|d| d.policy)
    }

    /// Now, by the store's clock.
    pub fn now_ms(&self) -> u64 {
        self.clock.now_ms()
    }

    /// Adds a session, journaling its creation (site included) first, with
    /// the answer `remember` gives for its id, creation time and state;
    /// fails, adding nothing, when the store is full or the write fails.
    pub fn insert(
        &self,
        session: Session,
        remember: impl FnOnce(&str, &str, &Session) -> Option<Remembered>,
    ) -> Result<(Arc<Slot>, Option<Remembered>), StoreError> {
        if self.len() >= self.max_sessions {
            return Err(SessionLimit(self.max_sessions).into());
        }
        let now = self.now_ms();
        let id = uuid::Uuid::new_v4().to_string();
        let created_at = crate::clock::rfc3339(now);
        let answer = remember(&id, &created_at, &session);
        let files = match &self.disk {
            None => None,
            Some(disk) => {
                let changes = vec![Change::Created {
                    name: session.name.clone(),
                    settings: SettingsPatch::of(&session.settings),
                    created_at: created_at.clone(),
                    site: session.twin().map(|t| Box::new(SiteDoc::of(t.site()))),
                }];
                Some(disk.create(&id, &created_at, changes, answer.clone())?)
            }
        };
        let keys = idempotency::table(self.key_policy);
        let slot = Arc::new(Slot::new(id.clone(), created_at, now, session, keys, files));
        // The files were written with no lock held; the limit is checked
        // again now that the map is locked.
        let mut map = self.sessions.write().unwrap_or_else(|e| e.into_inner());
        if map.len() >= self.max_sessions {
            drop(map);
            if let Some(disk) = &self.disk
                && let Err(e) = disk.delete(&id)
            {
                tracing::error!(session = %id, error = %e,
                    "a session refused for the limit could not be deleted from disk");
            }
            return Err(SessionLimit(self.max_sessions).into());
        }
        map.insert(id, slot.clone());
        Ok((slot, answer))
    }

    /// Journals `changes` of `slot`'s session, the last with `remember`; a
    /// no-op in memory. Call under the session's write lock, before the commit.
    pub fn persist(
        &self,
        slot: &Slot,
        changes: Vec<Change>,
        remember: Option<Remembered>,
    ) -> Result<(), PersistError> {
        if slot.removed.load(Ordering::SeqCst) {
            return Err(PersistError::Removed(slot.id.clone()));
        }
        let (Some(disk), Some(files)) = (&self.disk, &slot.files) else {
            return Ok(());
        };
        let started = std::time::Instant::now();
        lock(files).append(changes, remember, disk.policy)?;
        metrics::histogram!("twinpath_journal_append_seconds")
            .record(started.elapsed().as_secs_f64());
        Ok(())
    }

    /// Folds the journal into a snapshot when it has grown enough. Call under
    /// the session's write lock, after the commit. A failure is logged: the
    /// journal still holds everything.
    pub fn compact_if_due(&self, slot: &Slot, session: &Session) {
        let (Some(disk), Some(files)) = (&self.disk, &slot.files) else {
            return;
        };
        let mut files = lock(files);
        if files.snapshot_due(disk.snapshot_every)
            && let Err(e) = files.snapshot(session, idempotency::answers(&slot.keys))
        {
            tracing::error!(session = %slot.id, error = %e, "snapshot failed; the journal keeps growing");
        }
    }

    /// Flushes every journal with unflushed appends (the `interval` policy's
    /// tick); how many failed.
    pub fn flush(&self) -> usize {
        let slots: Vec<Arc<Slot>> = self.read_map().values().cloned().collect();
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
    pub fn get(&self, id: &str) -> Option<Arc<Slot>> {
        let slot = self.read_map().get(id).cloned()?;
        slot.last_used_ms.store(self.now_ms(), Ordering::Relaxed);
        Some(slot)
    }

    /// Drops a session, from disk too; whether it existed. Blocking: it
    /// waits for the session's writes in flight, so none is acknowledged
    /// after it is gone (call it off the async executor).
    pub fn remove(&self, id: &str) -> io::Result<bool> {
        self.remove_if(id, |_| true)
    }

    /// [`Store::remove`], if `still` holds of the slot once its writes in
    /// flight are done.
    fn remove_if(&self, id: &str, still: impl Fn(&Slot) -> bool) -> io::Result<bool> {
        let Some(slot) = self.read_map().get(id).cloned() else {
            return Ok(false);
        };
        // Writers hold the session lock from check to commit: taking it
        // waits for them, and the mark stops any that was already waiting
        // for it from writing after.
        let _writers = slot.state.blocking_write();
        if slot.removed.load(Ordering::SeqCst) || !still(&slot) {
            return Ok(false);
        }
        if let Some(disk) = &self.disk {
            disk.delete(id)?;
        }
        slot.removed.store(true, Ordering::SeqCst);
        self.sessions
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .remove(id);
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
                match self.remove_if(id, |s| s.idle_for(self.now_ms()) > idle) {
                    Ok(gone) => gone,
                    Err(e) => {
                        tracing::error!(session = %id, error = %e, "expired session not deleted from disk");
                        false
                    }
                }
            })
            .count()
    }

    /// Number of sessions.
    pub fn len(&self) -> usize {
        self.read_map().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn read_map(&self) -> std::sync::RwLockReadGuard<'_, HashMap<String, Arc<Slot>>> {
        self.sessions.read().unwrap_or_else(|e| e.into_inner())
    }
}

/// Loads sessions on every core: each is independent, and a restart of many
/// is parse- and build-bound.
fn load_all(
    sessions: Vec<(String, std::path::PathBuf)>,
    now: u64,
) -> Vec<(String, Result<durable::Loaded, String>)> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = sessions.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let workers: Vec<_> = sessions
            .chunks(chunk)
            .map(|part| {
                let worker = scope.spawn(move || {
                    part.iter()
                        .map(|(id, dir)| (id.clone(), durable::load(id, dir, now)))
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

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests;
