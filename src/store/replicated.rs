//! The store's write protocol on the replicated log ([`super::nats`]): check
//! → append with the session's last applied sequence expected → apply → remember
//! the key → snapshot when due; and the follower that applies every change
//! any replica appended, so that any replica serves any session.
//!
//! The session's writer lock is held from the check to the apply (the
//! state's own lock only to check and to apply, never across a round trip
//! to NATS: reads never wait for the log), and a change is applied only
//! once (a change whose stream sequence is not above the session's is
//! skipped): the follower meeting this replica's own change later finds it
//! applied. A conflict (another replica appended first) is caught up from
//! the session's subject under the same lock, and the request checked
//! again: a retraction that lost the race to another retraction of the
//! same observation is 404, and a retry whose key was answered elsewhere
//! replays that answer.
//!
//! A change whose predecessor this replica has not applied (purged below a
//! snapshot, or missed) is never skipped: the session's subject is read
//! again from the last change applied, or its snapshot loaded; until then
//! it waits, and the session's reads say they are stale. A session this
//! replica does not know is looked up in the log before it is called
//! missing ([`Replica::discover`]).

use std::collections::{HashMap, HashSet, VecDeque};
use std::io;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use futures_util::StreamExt;

use super::disk::{self, Change, Restored, Snapshot};
use super::nats::{AppendError, Delivered, Event, Nats, NatsOptions, Unread};
use super::{
    Answer, Applied, Backend, Checked, Claim, PersistError, Recovery, Remembered, Session,
    SessionEntry, SessionView, Store, StoreError, Write, WriteError, answer_of, commit, event_of,
    idempotency,
};
use crate::twin::Twin;
use crate::work::blocking;

/// Appends tried before a write that keeps meeting newer changes gives up
/// (503 `storage_unavailable`, nothing applied). Each attempt after the
/// first follows a catch-up of one or two round trips to NATS and a random
/// pause ([`backoff`]): the replica that won the last append is current
/// and tends to win the next, and the pause lets the others find a gap.
pub const MAX_ATTEMPTS: usize = 64;

/// How long a replica holds back its next append to a session after
/// another said it lost a race for it.
pub const GIVE_WAY: Duration = Duration::from_millis(3);

/// The longest pause between two attempts.
const MAX_BACKOFF: Duration = Duration::from_millis(8);

/// A random pause before attempt `attempt` (from 1): up to 0.25 ms
/// doubling each time, at most [`MAX_BACKOFF`].
async fn backoff(attempt: usize) {
    let cap = Duration::from_micros(250 << attempt.min(5)).min(MAX_BACKOFF);
    let fraction = (uuid::Uuid::new_v4().as_u128() % 1024) as u32;
    tokio::time::sleep(cap * fraction / 1024).await;
}

/// Snapshots fetched and rebuilt at once when a replica starts.
const LOAD_CONCURRENCY: usize = 16;

/// How long making the follower's consumer may take before it is tried again.
const FOLLOW_WITHIN: Duration = Duration::from_secs(10);

/// Seconds the follower may stay behind the stream's last message with no
/// change delivered before its consumer is made again.
const STUCK_TICKS: u32 = 2;

/// Follower ticks (5 ms each) between two tries to fill a session's gap.
const GAP_RETRY_TICKS: u64 = 50;

/// Where a change from the log stands against what `slot` has applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Order {
    /// Applied already (this replica's own, or caught up).
    Applied,
    /// Appended on an older state than the one applied: it lost a race the
    /// server let through ([`Delivered::prev`]); nobody applies it.
    Void,
    /// Appended on a change this replica has not applied yet.
    Missing,
    /// The next change.
    Next,
}

fn order_of(slot: &SessionEntry, d: &Delivered) -> Order {
    let seq = slot.seq();
    match (d.seq <= seq, d.prev.cmp(&seq)) {
        (true, _) => Order::Applied,
        (false, std::cmp::Ordering::Equal) => Order::Next,
        (false, std::cmp::Ordering::Less) => Order::Void,
        (false, std::cmp::Ordering::Greater) => Order::Missing,
    }
}

/// Records that `slot`'s session has applied change `seq` of the log.
fn applied_at(slot: &SessionEntry, seq: u64) {
    slot.seq.store(seq, Ordering::SeqCst);
    slot.tip.fetch_max(seq, Ordering::SeqCst);
}

/// Whether `id` can name a session's subject: no wildcard, no token
/// separator, as the ids this service draws (a miss is looked up in the
/// log only for those).
fn plausible_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

/// A change from the log waiting in a session's inbox, with the twin of
/// its site built beforehand when it sets one.
#[derive(Debug)]
pub struct Inbound {
    d: Delivered,
    twin: Option<Twin>,
}

impl SessionEntry {
    /// The changes waiting for the session's lock.
    fn waiting(&self) -> std::sync::MutexGuard<'_, VecDeque<Inbound>> {
        self.inbox.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// What applying a delivered change did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// It was applied before (this replica's own, or caught up), or it is void.
    Skipped,
    /// It is applied now.
    Applied,
    /// It removed the session.
    Removed,
}

/// Why a delivered change was not applied.
#[derive(Debug)]
enum Fault {
    /// The changes before it are not here: folded into a snapshot and purged.
    Gap,
    /// It cannot be applied (a bug, or a log written by something else).
    Bad(String),
}

fn log_error(e: AppendError) -> PersistError {
    PersistError::Log(e.to_string())
}

/// A store on the replicated log: connects to NATS, opens (or creates)
/// its stream, bucket and object store, and loads every snapshot. The
/// changes after them are applied by [`Replica::follow`].
pub(super) async fn open(
    mut store: Store,
    options: &NatsOptions,
    snapshot_every: u64,
) -> Result<(Store, Recovery), String> {
    let nats = Arc::new(Nats::connect(options).await?);
    let now = store.now_ms();
    let ids = nats.snapshot_ids().await.map_err(|e| e.to_string())?;
    let loads = futures_util::stream::iter(ids)
        .map(|id| {
            let nats = nats.clone();
            async move {
                let snapshot = nats.snapshot(&id).await.map_err(|e| e.to_string());
                let restored = match snapshot {
                    Ok(Some(s)) => blocking::run(move || disk::restore(Some(s), [], now)).await,
                    Ok(None) => Err("its snapshot was removed while loading".into()),
                    Err(e) => Err(e),
                };
                (id, restored)
            }
        })
        .buffer_unordered(LOAD_CONCURRENCY)
        .collect::<Vec<_>>()
        .await;
    let mut recovery = Recovery::default();
    let mut map = HashMap::new();
    for (id, restored) in loads {
        match restored {
            Ok(r) => {
                idempotency::restore(
                    &store.create_keys,
                    r.create_answer.clone().into_iter().collect(),
                );
                map.insert(id.clone(), Arc::new(entry_of(&store, id, r, now)));
                recovery.loaded += 1;
            }
            Err(e) => {
                tracing::error!(session = %id, error = %e, "snapshot not loaded; its session follows from the log, if the log still holds it");
                recovery.failed.push(id);
            }
        }
    }
    store.sessions = std::sync::RwLock::new(map);
    store.backend = Backend::Nats(nats);
    store.snapshot_every = snapshot_every.max(1);
    Ok((store, recovery))
}

/// The entry of a session rebuilt from the log.
fn entry_of(store: &Store, id: String, r: Restored, now: u64) -> SessionEntry {
    let keys = idempotency::table(store.key_policy);
    idempotency::restore(&keys, r.remembered);
    let mut slot = SessionEntry::new(
        id,
        r.created_at,
        now,
        r.session,
        keys,
        None,
        store.event_limits,
    );
    applied_at(&slot, r.seq);
    slot.create_answer = r.create_answer;
    slot
}

/// The store as one replica of the replicated log: its write protocol
/// (create, write, remove on the log) and the follower that applies what
/// the other replicas append. A view over the store's sessions, made for
/// each call ([`Store::replica`]); the log's handle is the store's backend.
#[derive(Debug, Clone, Copy)]
pub struct Replica<'s> {
    pub(super) store: &'s Store,
}

impl Replica<'_> {
    /// Waits, before appending to `slot`'s session, while another replica
    /// said it lost a race for it ([`GIVE_WAY`]): the replica that won the
    /// last append is current and would win every next one, and the pause
    /// is the gap the other needs.
    async fn give_way(&self, slot: &SessionEntry) {
        let until = slot.give_way_until_ms.load(Ordering::Relaxed);
        let now = self.store.now_ms();
        if until > now {
            tokio::time::sleep(Duration::from_millis(until - now).min(GIVE_WAY)).await;
        }
    }

    /// Shares with the other replicas, for ever, what this one sees: its
    /// uses of sessions (every `every`, the ids used or watched since the
    /// last share; the ids that come in are marked used now, so each
    /// replica's sweep sees a use on any replica), and the races for a
    /// session it lost (the others then give way, [`Replica::give_way`]). A
    /// no-op off the log.
    pub async fn share_with_replicas(&self, every: Duration) {
        let Backend::Nats(nats) = &self.store.backend else {
            return;
        };
        let contended = async {
            loop {
                match nats.contentions().await {
                    Ok(ids) => {
                        let mut ids = std::pin::pin!(ids);
                        while let Some(id) = ids.next().await {
                            let until = self.store.now_ms() + GIVE_WAY.as_millis() as u64;
                            if let Some(slot) = self.store.read_map().get(&id) {
                                slot.give_way_until_ms.fetch_max(until, Ordering::Relaxed);
                            }
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "races of other replicas not heard yet"),
                }
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
        };
        let receive = async {
            loop {
                match nats.uses().await {
                    Ok(uses) => {
                        let mut uses = std::pin::pin!(uses);
                        while let Some(ids) = uses.next().await {
                            let now = self.store.now_ms();
                            let map = self.store.read_map();
                            for slot in ids.iter().filter_map(|id| map.get(id)) {
                                slot.last_used_ms.fetch_max(now, Ordering::Relaxed);
                            }
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "uses of other replicas not heard yet"),
                }
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
        };
        let send = async {
            let mut tick = tokio::time::interval(every);
            let every_ms = every.as_millis() as u64;
            loop {
                tick.tick().await;
                let now = self.store.now_ms();
                let used: Vec<String> = self
                    .store
                    .read_map()
                    .values()
                    .filter(|s| {
                        // Only this replica's own uses: shared ones echoed
                        // back would keep every session alive for ever.
                        let here = s.used_here_ms.load(Ordering::Relaxed);
                        s.events.subscribers() > 0 || now.saturating_sub(here) < every_ms
                    })
                    .map(|s| s.id.clone())
                    .collect();
                if !used.is_empty()
                    && let Err(e) = nats.share_uses(&used).await
                {
                    tracing::debug!(error = %e, "uses not shared this time");
                }
            }
        };
        tokio::join!(receive, send, contended);
    }

    /// Follows the replicated log for ever, applying every change to the
    /// sessions; `ready` is told once the changes that were in the log when
    /// it started are applied (they publish no events: a replay, as a
    /// journal's at start). Reconnects by itself: a consumer that fails is
    /// made again after the last change applied. A no-op off the log.
    pub async fn follow(&self, ready: tokio::sync::oneshot::Sender<u64>) {
        let Backend::Nats(nats) = &self.store.backend else {
            let _ = ready.send(0);
            return;
        };
        let mut ready = Some(ready);
        let empty = loop {
            match nats.is_empty().await {
                Ok(empty) => break empty,
                Err(e) => {
                    tracing::warn!(error = %e, "the log cannot be read yet");
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
            }
        };
        let mut followed = 0;
        // Sessions whose changes wait in their inbox for a writer's lock.
        let mut pending = HashSet::new();
        let mut retry = tokio::time::interval(Duration::from_millis(5));
        let mut ticks = 0u64;
        // Caught up once the change that had none after it is applied (or
        // at once, when the log was empty).
        let tell = |followed: u64, ready: &mut Option<tokio::sync::oneshot::Sender<u64>>| {
            if let Some(r) = ready.take() {
                let _ = r.send(followed);
            }
        };
        if empty {
            tell(followed, &mut ready);
        }
        loop {
            // A consumer a cluster cannot make now (no stream leader) is
            // asked for again, not waited on.
            let made = tokio::time::timeout(FOLLOW_WITHIN, nats.follow(followed + 1)).await;
            match made.unwrap_or_else(|_| Err("the consumer was not made in time".into())) {
                Ok(changes) => {
                    let mut changes = std::pin::pin!(changes);
                    // A consumer may not outlive a server restart: it is made
                    // again at each reconnection.
                    let mut reconnected = std::pin::pin!(nats.reconnected());
                    // Nor a server of a cluster that hosted it: killed, it
                    // leaves a consumer that delivers nothing and reports no
                    // error until its heartbeats are missed. One that stays
                    // behind the stream's last message with no progress
                    // for [`STUCK_TICKS`] seconds is made again.
                    let mut watchdog = tokio::time::interval(Duration::from_secs(1));
                    let (mut seen, mut stuck) = (followed, 0);
                    loop {
                        let change = tokio::select! {
                            change = changes.next() => change,
                            () = &mut reconnected => break,
                            _ = watchdog.tick() => {
                                let behind = nats.last_seq() > followed;
                                stuck = if behind && followed == seen { stuck + 1 } else { 0 };
                                seen = followed;
                                if stuck >= STUCK_TICKS {
                                    tracing::warn!(after = followed, last = nats.last_seq(), "following the log delivers nothing while the stream has more; following again");
                                    break;
                                }
                                continue;
                            }
                            _ = retry.tick(), if !pending.is_empty() => {
                                ticks += 1;
                                self.retry_pending(nats, &mut pending, ready.is_none(), ticks).await;
                                continue;
                            }
                        };
                        let behind = match change {
                            None => break,
                            Some(Ok((d, behind))) => {
                                followed = d.seq;
                                self.apply_delivered(nats, d, ready.is_none(), &mut pending)
                                    .await;
                                behind
                            }
                            // One change that cannot be read must not stop the others.
                            Some(Err(Unread::Damaged { seq, reason })) => {
                                tracing::error!(seq, %reason, "a change in the log cannot be read; skipped");
                                followed = seq;
                                1
                            }
                            Some(Err(Unread::Transient(e))) => {
                                tracing::warn!(after = followed, error = %e, "following the log failed; following again");
                                break;
                            }
                        };
                        if behind == 0 {
                            tell(followed, &mut ready);
                        }
                    }
                }
                Err(e) => tracing::warn!(error = %e, "the log cannot be followed yet"),
            }
            tokio::time::sleep(Duration::from_millis(250)).await;
        }
    }

    /// Applies one change from the log to its session, creating, loading or
    /// removing the session as the change says.
    async fn apply_delivered(
        &self,
        nats: &Nats,
        d: Delivered,
        live: bool,
        pending: &mut HashSet<String>,
    ) {
        let now = self.store.now_ms();
        let found = self.store.read_map().get(&d.id).cloned();
        let slot = match (found, &d.event.change) {
            (Some(slot), _) => slot,
            (None, Change::Created { .. }) => return self.adopt_created(d, now).await,
            (None, Change::Deleted | Change::Expired) => return,
            // Its creation was folded into a snapshot and purged, or this
            // replica missed it: the log has the rest.
            (None, _) => {
                self.discover(nats, &d.id).await;
                match self.store.read_map().get(&d.id).cloned() {
                    Some(slot) => slot,
                    None => {
                        tracing::error!(session = %d.id, seq = d.seq, "a change of a session the log has neither a creation nor a snapshot of; not applied");
                        return;
                    }
                }
            }
        };
        slot.last_used_ms.store(now, Ordering::Relaxed);
        // A site is built before it waits for the lock: it is the slow part.
        let twin = match &d.event.change {
            Change::Site { site } if d.seq > slot.seq() => {
                let (site, settings) = (site.clone(), slot.settings);
                blocking::run(move || site.build().map(|s| settings.twin(s)))
                    .await
                    .ok()
            }
            _ => None,
        };
        slot.waiting().push_back(Inbound { d, twin });
        if !self.drain_now(nats, &slot, live).await {
            pending.insert(slot.id.clone());
        }
    }

    /// Applies what waits in `slot`'s inbox if no writer holds the session
    /// now; whether all of it is applied (else the writer holding it
    /// applies them, or a later try).
    async fn drain_now(&self, nats: &Nats, slot: &SessionEntry, live: bool) -> bool {
        let Ok(_writer) = slot.writer.clone().try_lock_owned() else {
            return false;
        };
        match self.drain(nats, slot, live).await {
            Ok(()) => true,
            Err(e) => {
                tracing::debug!(session = %slot.id, error = %e, "changes from the log wait for the next try");
                false
            }
        }
    }

    /// Waits for the turn to change `slot`'s session: refused at once, and
    /// given up while waiting, when the log is out of reach (a write then
    /// cannot be stored, and waiting would only hold its caller).
    async fn turn(
        &self,
        nats: &Nats,
        slot: &SessionEntry,
    ) -> Result<tokio::sync::OwnedMutexGuard<()>, PersistError> {
        if nats.down_for().is_some() {
            return Err(log_error(nats.refusal()));
        }
        tokio::select! {
            writer = slot.writer.clone().lock_owned() => Ok(writer),
            () = nats.until_down() => Err(log_error(nats.refusal())),
        }
    }

    /// Applies, in order, the changes waiting in `slot`'s inbox (the caller
    /// holds the session's writer lock): the follower's, and the first step
    /// of every write (a write checks the newest state it has). A change
    /// whose predecessors are not applied here waits at the front of the
    /// inbox until the log fills the gap ([`Replica::fill`]): the session is
    /// then marked behind, and this fails.
    async fn drain(
        &self,
        nats: &Nats,
        slot: &SessionEntry,
        live: bool,
    ) -> Result<(), PersistError> {
        let mut applied = false;
        let mut filled = false;
        let result = loop {
            if slot.removed.load(Ordering::SeqCst) {
                slot.waiting().clear();
                break Ok(());
            }
            let Some(Inbound { d, twin }) = slot.waiting().pop_front() else {
                break Ok(());
            };
            if order_of(slot, &d) == Order::Missing {
                let seq = d.seq;
                slot.waiting().push_front(Inbound { d, twin });
                // Once per drain: what the log did not fill now, a later try will.
                let done = !filled && self.fill(nats, slot).await.unwrap_or(false);
                filled = true;
                applied |= done;
                if !done {
                    break Err(self.behind(slot, seq));
                }
                continue;
            }
            let now = self.store.now_ms();
            let outcome = {
                let mut session = slot.state.write().await;
                apply_to(slot, &mut session, d, twin, live, now)
            };
            applied = true;
            match outcome {
                Ok(Outcome::Removed) => {
                    self.store.forget(slot);
                    slot.waiting().clear();
                    break Ok(());
                }
                Ok(_) => {}
                Err(Fault::Gap) => unreachable!("a missing predecessor is filled first"),
                Err(Fault::Bad(e)) => {
                    tracing::error!(session = %slot.id, error = %e, "a change from the log not applied")
                }
            }
        };
        if result.is_ok() && slot.behind_since_ms.swap(0, Ordering::Relaxed) != 0 {
            tracing::info!(session = %slot.id, seq = slot.seq(), "the session caught up with the replicated log");
        }
        if applied {
            self.store.applied.send_modify(|n| *n += 1);
        }
        result
    }

    /// Marks `slot` behind the log (change `seq` cannot be applied yet);
    /// the error a write to it answers meanwhile.
    fn behind(&self, slot: &SessionEntry, seq: u64) -> PersistError {
        let now = self.store.now_ms();
        if slot
            .behind_since_ms
            .compare_exchange(0, now, Ordering::Relaxed, Ordering::Relaxed)
            == Ok(0)
        {
            tracing::warn!(session = %slot.id, applied = slot.seq(), seq, "the session has a change from the log whose predecessors are not here yet; its reads are stale until the log fills the gap");
        }
        PersistError::Log(format!(
            "session `{}` is behind the replicated log (at {}, change {seq} waits for the ones before it)",
            slot.id,
            slot.seq()
        ))
    }

    /// Tries again the sessions whose changes wait for their lock (and,
    /// every [`GAP_RETRY_TICKS`], those waiting for a gap to be filled).
    async fn retry_pending(
        &self,
        nats: &Nats,
        pending: &mut HashSet<String>,
        live: bool,
        ticks: u64,
    ) {
        let ids: Vec<String> = pending.iter().cloned().collect();
        for id in ids {
            let slot = self.store.read_map().get(&id).cloned();
            let done = match slot {
                Some(slot)
                    if slot.behind_since_ms.load(Ordering::Relaxed) != 0
                        && !ticks.is_multiple_of(GAP_RETRY_TICKS) =>
                {
                    false
                }
                Some(slot) => slot.waiting().is_empty() || self.drain_now(nats, &slot, live).await,
                None => true,
            };
            if done {
                pending.remove(&id);
            }
        }
    }

    /// A session another replica created, built from its creation.
    async fn adopt_created(&self, d: Delivered, now: u64) {
        let Delivered { seq, id, event, .. } = d;
        let restored =
            blocking::run(move || disk::restore(None, [(seq, event.change, event.remember)], now))
                .await;
        match restored {
            Ok(r) => {
                idempotency::restore(
                    &self.store.create_keys,
                    r.create_answer.clone().into_iter().collect(),
                );
                let slot = Arc::new(entry_of(self.store, id.clone(), r, now));
                self.store
                    .sessions
                    .write()
                    .unwrap_or_else(|e| e.into_inner())
                    .entry(id)
                    .or_insert(slot);
            }
            Err(e) => {
                tracing::error!(session = %id, error = %e, "a creation from the log not applied")
            }
        }
        self.store.applied.send_modify(|n| *n += 1);
    }

    /// A session known only by its snapshot, loaded.
    async fn adopt_snapshot(&self, nats: &Nats, id: &str, now: u64) -> Option<Arc<SessionEntry>> {
        let snapshot = nats.snapshot(id).await.ok()??;
        let restored = blocking::run(move || disk::restore(Some(snapshot), [], now))
            .await
            .ok()?;
        let slot = Arc::new(entry_of(self.store, id.to_string(), restored, now));
        let mut map = self
            .store
            .sessions
            .write()
            .unwrap_or_else(|e| e.into_inner());
        Some(map.entry(id.to_string()).or_insert(slot).clone())
    }

    /// Looks session `id`, which this replica does not know, up in the log
    /// (its last change, as the stream's leader has it): one that exists
    /// and is not removed is loaded (its snapshot, else its creation) and
    /// caught up, so a write or a read right after a creation on another
    /// replica finds it. A no-op for an id no session could have.
    pub async fn discover(&self, nats: &Nats, id: &str) {
        if !plausible_id(id) {
            return;
        }
        let last = match nats.latest(id).await {
            Ok(Some(last)) => last,
            Ok(None) => return,
            Err(e) => {
                tracing::debug!(session = %id, error = %e, "a session not known here could not be looked up");
                return;
            }
        };
        if matches!(last.event.change, Change::Deleted | Change::Expired) {
            return;
        }
        let now = self.store.now_ms();
        if !self.store.read_map().contains_key(id)
            && self.adopt_snapshot(nats, id, now).await.is_none()
        {
            match nats.after(id, 0).await.map(|all| all.into_iter().next()) {
                Ok(Some(first)) if matches!(first.event.change, Change::Created { .. }) => {
                    self.adopt_created(first, now).await
                }
                Ok(_) => return,
                Err(e) => {
                    tracing::debug!(session = %id, error = %e, "a session in the log could not be loaded");
                    return;
                }
            }
        }
        let found = self.store.read_map().get(id).cloned();
        if let Some(slot) = found {
            self.bring_up(nats, &slot, true).await;
        }
    }

    /// Brings session `id` up to what the log holds now (the follower may
    /// be behind, or have missed a change), unless a writer holds it (it
    /// catches up itself, and a read must not queue behind it); one not
    /// known here is looked up ([`Replica::discover`]).
    pub async fn refresh(&self, nats: &Nats, id: &str) {
        let found = self.store.read_map().get(id).cloned();
        match found {
            Some(slot) => self.bring_up(nats, &slot, false).await,
            None => self.discover(nats, id).await,
        }
    }

    /// Applies, under its writer lock (waited for when `wait`, else only
    /// if free), what the log holds of `slot`'s session that this replica
    /// has not applied yet.
    async fn bring_up(&self, nats: &Nats, slot: &SessionEntry, wait: bool) {
        let writer = match wait {
            true => self.turn(nats, slot).await.ok(),
            false => slot.writer.clone().try_lock_owned().ok(),
        };
        let Some(_writer) = writer else {
            return;
        };
        if let Err(e) = self.catch_up(nats, slot).await {
            tracing::debug!(session = %slot.id, error = %e, "the session could not be caught up with the log");
        }
    }

    /// Replaces `slot`'s session by its snapshot when the snapshot is newer
    /// (the caller holds the session's writer lock); whether it was.
    async fn reload(&self, nats: &Nats, slot: &SessionEntry) -> Result<bool, AppendError> {
        let Some(snapshot) = nats.snapshot(&slot.id).await? else {
            return Ok(false);
        };
        if snapshot.seq <= slot.seq() {
            return Ok(false);
        }
        let now = self.store.now_ms();
        let restored = blocking::run(move || disk::restore(Some(snapshot), [], now))
            .await
            .map_err(AppendError::Unavailable)?;
        let mut session = slot.state.write().await;
        *session = restored.session;
        idempotency::restore(&slot.keys, restored.remembered);
        applied_at(slot, restored.seq);
        Ok(true)
    }

    /// Applies the session's changes after the last one applied here, read
    /// from its subject (the caller holds the session's writer lock), and
    /// its snapshot when the subject was purged below what is missing;
    /// whether nothing the log holds is missing now.
    async fn fill(&self, nats: &Nats, slot: &SessionEntry) -> Result<bool, PersistError> {
        for _ in 0..MAX_ATTEMPTS {
            let mut gap = false;
            let mut applied = false;
            for d in nats.after(&slot.id, slot.seq()).await.map_err(log_error)? {
                if order_of(slot, &d) == Order::Missing {
                    gap = true;
                    break;
                }
                let now = self.store.now_ms();
                let outcome = {
                    let mut session = slot.state.write().await;
                    apply_to(slot, &mut session, d, None, true, now)
                };
                applied = true;
                match outcome {
                    Ok(Outcome::Removed) => {
                        self.store.forget(slot);
                        return Ok(true);
                    }
                    Ok(_) => {}
                    Err(Fault::Gap) => unreachable!("a missing predecessor stops the fold first"),
                    Err(Fault::Bad(e)) => return Err(PersistError::Log(e)),
                }
            }
            if applied {
                self.store.applied.send_modify(|n| *n += 1);
            }
            if !gap {
                return Ok(true);
            }
            if !self.reload(nats, slot).await.map_err(log_error)? {
                // The subject lacks what is missing and no snapshot covers
                // it yet: a snapshot being written, or a copy that lags.
                return Ok(false);
            }
        }
        Ok(false)
    }

    /// Applies the session's changes this replica has not applied yet:
    /// what waits in its inbox, then what its subject holds (the caller
    /// holds the session's writer lock). What a conflict, or an append
    /// that lost, calls for.
    async fn catch_up(&self, nats: &Nats, slot: &SessionEntry) -> Result<(), PersistError> {
        // What the follower brought first: no round trip.
        match self.drain(nats, slot, true).await {
            Ok(()) => {}
            // The subject is read below all the same.
            Err(_) if !slot.removed.load(Ordering::SeqCst) => {}
            Err(e) => return Err(e),
        }
        if slot.removed.load(Ordering::SeqCst) {
            return Ok(());
        }
        if self.fill(nats, slot).await? {
            // What waited for the gap follows it now.
            return self.drain(nats, slot, true).await;
        }
        let seq = slot
            .waiting()
            .front()
            .map_or(slot.tip.load(Ordering::SeqCst), |i| i.d.seq);
        Err(self.behind(slot, seq))
    }

    /// [`Store::create`] on the log: the creation is the session's first
    /// change (expected sequence 0). A keyed request's session id is drawn
    /// from its key and fingerprint, so a retry on another replica meets
    /// the first creation and replays its answer.
    pub(super) async fn create(
        &self,
        nats: &Nats,
        session: Session,
        claim: Option<Claim>,
    ) -> Result<(Arc<SessionEntry>, Remembered), StoreError> {
        let now = self.store.now_ms();
        let id = claim
            .as_ref()
            .map_or_else(|| uuid::Uuid::new_v4().to_string(), Claim::derived_id);
        let created_at = crate::store::clock::rfc3339(now);
        let body = serde_json::to_string(&SessionView::of(&id, &created_at, &session))
            .map_err(io::Error::other)?;
        let answer = Remembered::created(
            claim.as_ref(),
            format!("/v1/sessions/{id}"),
            Answer::Body(body),
            now,
        );
        let remember = claim.is_some().then(|| answer.clone());
        let event = Event {
            change: Change::created(&session, &created_at),
            remember: remember.clone(),
        };
        // A creation expects an empty subject: a check every server makes
        // as it stores, clustered or not, so it needs no check after.
        let seq = match nats.append(&id, 0, 0, &event).await {
            Ok(seq) => seq,
            Err(AppendError::Conflict) => {
                let first = nats
                    .after(&id, 0)
                    .await
                    .map_err(|e| StoreError::Log(e.to_string()))?;
                let first = first.into_iter().next().and_then(|d| d.event.remember);
                return Err(match (first, &claim) {
                    (Some(r), Some(c)) if c.is_for(&r) => StoreError::Answered(Arc::new(r)),
                    _ => StoreError::Log(format!("session id {id} is taken")),
                });
            }
            Err(AppendError::Unavailable(e)) => return Err(StoreError::Log(e)),
        };
        let keys = idempotency::table(self.store.key_policy);
        let mut slot = SessionEntry::new(
            id.clone(),
            created_at,
            now,
            session,
            keys,
            None,
            self.store.event_limits,
        );
        applied_at(&slot, seq);
        slot.create_answer = remember;
        // The follower may have met the creation first.
        let slot = self
            .store
            .sessions
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .entry(id)
            .or_insert(Arc::new(slot))
            .clone();
        if let Some(c) = claim {
            c.complete(answer.clone());
        }
        self.store.applied.send_modify(|n| *n += 1);
        Ok((slot, answer))
    }

    /// [`Store::write`] on the log: refused at once while the log is out of
    /// reach; under the session's writer lock, with its state locked only
    /// to check and to commit.
    pub(super) async fn write(
        &self,
        nats: &Arc<Nats>,
        slot: &Arc<SessionEntry>,
        write: Write,
        claim: Option<Claim>,
    ) -> Result<(Applied, Option<Remembered>), WriteError> {
        let _writer = self.turn(nats, slot).await?;
        self.drain(nats, slot, true).await?;
        // A site's check reads no state: it is made once and kept.
        let (mut site, write) = match write {
            Write::Site(twin) => (Some(twin), None),
            other => (None, Some(other)),
        };
        for attempt in 0..MAX_ATTEMPTS {
            if slot.removed.load(Ordering::SeqCst) {
                return Err(PersistError::Removed(slot.id.clone()).into());
            }
            // A retry whose first attempt was stored after all (its answer
            // lost to a NATS outage), or that another replica answered, met
            // that answer in what was just applied: it is replayed, not run twice.
            if let Some(r) = claim.as_ref().and_then(Claim::answered) {
                return Err(WriteError::Answered(r));
            }
            if attempt > 0 {
                backoff(attempt).await;
                crate::metric::LOG_CONFLICTS.get().increment(1);
            }
            self.give_way(slot).await;
            let now = self.store.now_ms();
            let (checked, answer) = {
                let mut session = slot.state.write().await;
                let checked = match (site.take(), &write) {
                    (Some(twin), _) => Checked::Site(twin),
                    (None, Some(w)) => session.check(again(w), now, self.store.history)?,
                    (None, None) => unreachable!("a write is a site or another change"),
                };
                let answer = answer_of(slot, &checked, claim.as_ref(), now)?;
                (checked, answer)
            };
            let event = Event {
                change: Change::of(&checked),
                remember: claim.is_some().then(|| answer.clone()).flatten(),
            };
            let (prev, tip) = (slot.seq(), slot.tip.load(Ordering::SeqCst));
            let stored = match nats.append(&slot.id, prev, tip, &event).await {
                Ok(seq) => match nats.won(&slot.id, prev, tip, seq).await {
                    Ok(true) => Ok(seq),
                    Ok(false) => Err(AppendError::Conflict),
                    // Stored, but whether it won is not known: the follower
                    // will tell, and a retry with its key replays it if so.
                    Err(e) => Err(e),
                },
                Err(e) => Err(e),
            };
            match stored {
                Ok(seq) => {
                    let applied = {
                        let mut session = slot.state.write().await;
                        commit(slot, &mut session, checked, answer.as_ref(), seq, now)?
                    };
                    slot.tip.fetch_max(seq, Ordering::SeqCst);
                    if let (Some(c), Some(a)) = (claim, &answer) {
                        c.complete(a.clone());
                    }
                    self.store.applied.send_modify(|n| *n += 1);
                    self.snapshot_if_due(nats, slot);
                    return Ok((applied, answer));
                }
                Err(AppendError::Conflict) => {
                    if let Checked::Site(twin) = checked {
                        site = Some(twin);
                    }
                    nats.contend(&slot.id).await;
                    self.catch_up(nats, slot).await?;
                }
                Err(AppendError::Unavailable(e)) => return Err(PersistError::Log(e).into()),
            }
        }
        Err(PersistError::Log(format!(
            "the session kept changing on other replicas through {MAX_ATTEMPTS} attempts"
        ))
        .into())
    }

    /// [`Store::remove_if`] on the log: the removal is appended (whoever
    /// appends first decides it), then the session's subject purged to it
    /// and its snapshot dropped. Blocking, as [`Store::remove`].
    pub(super) fn remove(
        &self,
        nats: &Arc<Nats>,
        slot: &Arc<SessionEntry>,
        why: Change,
        still: impl Fn(&SessionEntry) -> bool,
    ) -> io::Result<bool> {
        let runtime = tokio::runtime::Handle::current();
        let _writer = runtime
            .block_on(self.turn(nats, slot))
            .map_err(io::Error::other)?;
        runtime
            .block_on(self.drain(nats, slot, true))
            .map_err(io::Error::other)?;
        for _ in 0..MAX_ATTEMPTS {
            if slot.removed.load(Ordering::SeqCst) || !still(slot) {
                return Ok(false);
            }
            let event = Event {
                change: why.clone(),
                remember: None,
            };
            let (prev, tip) = (slot.seq(), slot.tip.load(Ordering::SeqCst));
            let stored = runtime.block_on(async {
                let seq = nats.append(&slot.id, prev, tip, &event).await?;
                match nats.won(&slot.id, prev, tip, seq).await? {
                    true => Ok(seq),
                    false => Err(AppendError::Conflict),
                }
            });
            match stored {
                Ok(seq) => {
                    {
                        let _session = runtime.block_on(slot.state.write());
                        applied_at(slot, seq);
                        self.store.forget(slot);
                    }
                    let (nats, id) = (nats.clone(), slot.id.clone());
                    runtime.spawn(async move {
                        if let Err(e) = nats.forget(&id).await {
                            tracing::warn!(session = %id, error = %e, "a removed session's changes not purged yet");
                        }
                    });
                    return Ok(true);
                }
                Err(AppendError::Conflict) => runtime
                    .block_on(self.catch_up(nats, slot))
                    .map_err(io::Error::other)?,
                Err(AppendError::Unavailable(e)) => return Err(io::Error::other(e)),
            }
        }
        Err(io::Error::other(
            "the session kept changing on other replicas",
        ))
    }

    /// Snapshots `slot`'s session when this replica has appended enough
    /// changes to it since its last, in the background: the bucket gets the
    /// session as of its sequence, and the subject is purged below it.
    fn snapshot_if_due(&self, nats: &Arc<Nats>, slot: &Arc<SessionEntry>) {
        if slot.since_snapshot.fetch_add(1, Ordering::SeqCst) + 1 < self.store.snapshot_every {
            return;
        }
        slot.since_snapshot.store(0, Ordering::SeqCst);
        let (nats, slot) = (nats.clone(), slot.clone());
        tokio::spawn(async move {
            let session = slot.state.clone().read_owned().await;
            let seq = slot.seq();
            let remembered = idempotency::answers(&slot.keys, &session);
            let of = slot.clone();
            let snapshot = blocking::run(move || {
                Snapshot::of(
                    seq,
                    &of.created_at,
                    &session,
                    remembered,
                    of.create_answer.clone(),
                )
            })
            .await;
            match nats.save_snapshot(&slot.id, &snapshot).await {
                Ok(()) => {
                    tracing::debug!(session = %slot.id, seq, "snapshot kept; the log purged below it")
                }
                Err(e) => {
                    tracing::warn!(session = %slot.id, error = %e, "snapshot failed; the log keeps every change")
                }
            }
        });
    }
}

/// The change `write` asks for, once more (a check consumes it).
fn again(write: &Write) -> Write {
    match write {
        Write::Observe(r) => Write::Observe(r.clone()),
        Write::Retract(id) => Write::Retract(*id),
        Write::Site(_) => unreachable!("a site's check is kept, not made again"),
    }
}

/// Applies a change from the log to `slot`'s `session` (under its write
/// lock) at `now`, with `twin` built beforehand for a site; publishes it
/// to the session's events when `live`. One applied before, or void
/// ([`Order`]), is skipped; one whose predecessor is not applied is a gap.
fn apply_to(
    slot: &SessionEntry,
    session: &mut Session,
    d: Delivered,
    twin: Option<Twin>,
    live: bool,
    now: u64,
) -> Result<Outcome, Fault> {
    match order_of(slot, &d) {
        Order::Applied => return Ok(Outcome::Skipped),
        Order::Void => {
            tracing::debug!(session = %slot.id, seq = d.seq, prev = d.prev, "a change that lost a race in the log; void");
            slot.tip.fetch_max(d.seq, Ordering::SeqCst);
            return Ok(Outcome::Skipped);
        }
        Order::Missing => return Err(Fault::Gap),
        Order::Next => {}
    }
    let Event { change, remember } = d.event;
    let applied = match (change, twin) {
        (Change::Deleted | Change::Expired, _) => {
            applied_at(slot, d.seq);
            return Ok(Outcome::Removed);
        }
        (Change::Created { .. }, _) => return Err(Fault::Bad("a second creation".into())),
        (Change::Site { .. }, Some(twin)) => {
            let dropped = session.dropped_by(twin.site());
            Applied::Site {
                replayed: session.set_twin(twin, now),
                dropped,
            }
        }
        (change, _) => {
            if let Change::Retracted { id } = change {
                slot.events.let_go(id);
            }
            disk::apply(session, change, now).map_err(Fault::Bad)?
        }
    };
    applied_at(slot, d.seq);
    // The key names the observation just applied: found in the history now.
    let remember = remember.and_then(|r| idempotency::resolve(r, session));
    if live {
        // An observation's event is its answer's body: the observation as JSON.
        let body = match applied {
            Applied::Observed(_) => remember.clone().or_else(|| {
                let o = session.observations().last()?;
                Some(Remembered::created(
                    None,
                    String::new(),
                    Answer::Observation(o.clone()),
                    now,
                ))
            }),
            _ => None,
        };
        match event_of(&applied, body.as_ref(), session) {
            Ok((kind, data)) => slot.events.publish(kind, data),
            Err(e) => tracing::error!(error = %e, "an event not published"),
        }
    }
    if let Some(r) = remember {
        idempotency::remember(&slot.keys, r);
    }
    Ok(Outcome::Applied)
}
