//! Sessions on NATS JetStream: the replicated log every replica
//! appends to and follows, its snapshots, and the objects too large for a
//! message.
//!
//! One stream, [`STREAM`], over `twinpath.sessions.>`; each session's
//! changes are messages on `twinpath.sessions.<id>` ([`event`]), appended
//! with `Nats-Expected-Last-Subject-Sequence` set to the last change of that
//! session the replica has applied, so two replicas never both append on the
//! same state (JetStream's per-subject optimistic concurrency, ADR-31 of the
//! NATS architecture decisions). A snapshot of a session, with the stream
//! sequence it covers, is a value in the key-value bucket [`SNAPSHOTS`]
//! (or, when larger than a message, an object in [`OBJECTS`] that the value
//! names), and the session's subject is purged below it. The store drives
//! these calls ([`crate::store::Store`]); this module only speaks NATS.
//!
//! In a cluster, a 2.9 server checks that expected sequence against its
//! applied messages only, before the write goes through its Raft group
//! (nats-server 2.9.21's release notes: "fix serializability guarantee for
//! concurrent publish when using expected-last-subject-sequence"): two
//! appends on the same state can both be stored. The log then holds a fork, which every replica reads
//! the same way ([`Delivered::prev`]: the first change on a state wins, a
//! later one on the same state is void), and a writer in a cluster checks
//! that its change won before it answers ([`Nats::won`]).
//!
//! The connection is watched ([`Nats::down_for`]): a lost connection, or a
//! stream that does not answer a probe within [`PROBE_TIMEOUT`] (a server
//! stopped without closing its sockets, a cluster without a stream leader),
//! marks the log unavailable at once, and writes are refused until a probe
//! answers again.

pub mod event;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use async_nats::jetstream::{self, consumer, kv, object_store, stream};
use async_nats::{HeaderMap, connection::State};
use bytes::Bytes;
use futures_util::{Stream, StreamExt};
use serde::{Deserialize, Serialize};
use tokio::io::AsyncReadExt;

use super::disk::Snapshot;
pub use event::{Event, Wire};

/// The stream of every session's changes.
pub const STREAM: &str = "TWINPATH";
/// The subjects it holds: one per session.
pub const SUBJECTS: &str = "twinpath.sessions.>";
/// The key-value bucket of snapshots, by session id.
pub const SNAPSHOTS: &str = "twinpath-snapshots";
/// The object store of changes and snapshots too large for a message.
pub const OBJECTS: &str = "twinpath-objects";
/// The subject on which replicas share which sessions they used: idle
/// expiry is decided once for all, so a use anywhere must count everywhere.
pub const USES: &str = "twinpath.uses";
/// The subject on which a replica says it lost a race for a session: the
/// others give way to it for a moment.
pub const CONTENDED: &str = "twinpath.contended";
/// How long a publish waits for its acknowledgement before the write is
/// answered 503 `storage_unavailable`.
pub const ACK_TIMEOUT: Duration = Duration::from_secs(5);
/// How long `serve` keeps trying to reach NATS at start.
pub const CONNECT_FOR: Duration = Duration::from_secs(30);
/// How often the stream is probed (a request its leader answers).
pub const PROBE_EVERY: Duration = Duration::from_millis(250);
/// How long a probe waits for its answer before the log is called
/// unavailable: with [`PROBE_EVERY`], a partition is seen within 1.25 s.
pub const PROBE_TIMEOUT: Duration = Duration::from_secs(1);

/// The servers of a `--store` value: comma-separated URLs, each
/// `nats://host:port` (or `tls://`), as the client's server list.
pub fn servers(url: &str) -> Result<Vec<async_nats::ServerAddr>, String> {
    url.split(',')
        .map(str::trim)
        .map(|u| match u.parse::<async_nats::ServerAddr>() {
            Ok(addr) if !addr.host().is_empty() => Ok(addr),
            Ok(_) => Err(format!("`{}` names no host", redacted(u))),
            Err(e) => Err(format!("`{}` is not a NATS server URL: {e}", redacted(u))),
        })
        .collect()
}

/// The subject of session `id`.
pub fn subject(id: &str) -> String {
    format!("twinpath.sessions.{id}")
}

/// How to reach NATS: the server and the usual credentials (a `.creds`
/// file, a user and password, or a token). None of it is ever logged.
#[derive(Clone, Default)]
pub struct NatsOptions {
    /// `nats://host:port` (several comma-separated for a cluster).
    pub url: String,
    /// A `.creds` file (JWT and NKey seed).
    pub creds: Option<PathBuf>,
    /// User, with `password`.
    pub user: Option<String>,
    /// Password of `user`.
    pub password: Option<String>,
    /// An authentication token, instead of `user` and `password`.
    pub token: Option<String>,
    /// Copies of the stream, bucket and objects a cluster keeps (1 to 5).
    pub replicas: usize,
}

impl std::fmt::Debug for NatsOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NatsOptions")
            .field("url", &redacted(&self.url))
            .field("replicas", &self.replicas)
            .finish_non_exhaustive()
    }
}

/// `url` without any `user:password@` it carries, for the log.
pub fn redacted(url: &str) -> String {
    url.split(',')
        .map(|u| match (u.find("://"), u.rfind('@')) {
            (Some(scheme), Some(at)) if at > scheme => {
                format!("{}{}", &u[..scheme + 3], &u[at + 1..])
            }
            _ => u.to_string(),
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// Why an append was not stored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AppendError {
    /// The session has changes this replica has not applied yet.
    #[error("the session changed on another replica")]
    Conflict,
    /// NATS did not store it (down, unreachable, or it did not answer in time).
    #[error("the replicated log (NATS) did not store the change: {0}")]
    Unavailable(String),
}

/// Why a change could not be read from the log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unread {
    /// NATS failed: reading again later may succeed.
    #[error("{0}")]
    Transient(String),
    /// The message at this sequence is not a change: reading it again
    /// never will.
    #[error("change {seq}: {reason}")]
    Damaged {
        /// Its stream sequence.
        seq: u64,
        /// What is wrong with it.
        reason: String,
    },
}

impl From<Unread> for AppendError {
    fn from(e: Unread) -> AppendError {
        unavailable(e)
    }
}

/// A change read back from the log.
#[derive(Debug, Clone, PartialEq)]
pub struct Delivered {
    /// Its stream sequence.
    pub seq: u64,
    /// The stream sequence of the session's change it was appended on (0:
    /// none, a creation). Every replica folds a session's messages in
    /// stream order with one rule: a change on the last change applied is
    /// applied; one on an older change is void (it lost a race the server
    /// did not catch, and its writer was told so); one on a newer change
    /// means changes are missing here, to be read again, never skipped.
    pub prev: u64,
    /// The session.
    pub id: String,
    /// The change.
    pub event: Event,
}

/// A snapshot as the bucket holds it: inline, or named in the object store.
#[derive(Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum Held {
    Object {
        seq: u64,
        object: String,
        digest: String,
    },
    Inline(Box<Snapshot>),
}

/// A connection to NATS with the stream, bucket and object store opened.
pub struct Nats {
    client: async_nats::Client,
    js: jetstream::Context,
    stream: stream::Stream,
    snapshots: kv::Store,
    objects: object_store::ObjectStore,
    max_payload: usize,
    /// Whether the server is one of a cluster: its expected-sequence
    /// check can let a fork through, so each append is checked after.
    clustered: bool,
    health: Arc<Health>,
    /// Counts reconnections: a consumer made before one is made again.
    reconnected: tokio::sync::watch::Receiver<u64>,
    /// This replica's name on [`CONTENDED`], drawn at start.
    replica: String,
}

impl std::fmt::Debug for Nats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Nats")
            .field("max_payload", &self.max_payload)
            .finish_non_exhaustive()
    }
}

fn unavailable(e: impl std::fmt::Display) -> AppendError {
    AppendError::Unavailable(e.to_string())
}

/// Since when the log has been out of reach, as the connection's events
/// and the probe see it: the one place writes and reads ask.
#[derive(Debug, Default)]
struct Health {
    /// The connection is lost (its events).
    disconnected: Mutex<Option<Instant>>,
    /// The stream did not answer the last probe in time.
    unanswered: Mutex<Option<Instant>>,
    /// Told `true` whenever the log becomes unavailable: what a write
    /// waiting for its acknowledgement or its turn gives up on.
    down: tokio::sync::watch::Sender<bool>,
    /// The stream's last sequence, as the last probe answered it.
    last_seq: std::sync::atomic::AtomicU64,
}

impl Health {
    fn since(&self, connected: bool) -> Option<Instant> {
        let get = |m: &Mutex<Option<Instant>>| *m.lock().unwrap_or_else(|e| e.into_inner());
        let lost = if connected {
            None
        } else {
            Some(get(&self.disconnected).unwrap_or_else(Instant::now))
        };
        match (lost, get(&self.unanswered)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    fn mark(&self, m: &Mutex<Option<Instant>>, down: bool) {
        let mut since = m.lock().unwrap_or_else(|e| e.into_inner());
        match (down, since.is_some()) {
            (true, false) => *since = Some(Instant::now()),
            (false, true) => *since = None,
            _ => {}
        }
        drop(since);
        self.down.send_if_modified(|d| {
            let now = down
                || self
                    .disconnected
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .is_some()
                || self
                    .unanswered
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .is_some();
            std::mem::replace(d, now) != now
        });
    }
}

/// Probes `stream` every [`PROBE_EVERY`] for as long as `health` is held
/// elsewhere: an answer within [`PROBE_TIMEOUT`] clears the mark, none
/// sets it. A stream-info request, not a ping: its answer comes from the
/// stream's leader, the server every append needs.
async fn probe(stream: stream::Stream, health: std::sync::Weak<Health>) {
    let mut tick = tokio::time::interval(PROBE_EVERY);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        let answer = tokio::time::timeout(PROBE_TIMEOUT, stream.get_info()).await;
        let Some(health) = health.upgrade() else {
            return;
        };
        let answered = match answer {
            Ok(Ok(info)) => {
                health.last_seq.fetch_max(
                    info.state.last_sequence,
                    std::sync::atomic::Ordering::Relaxed,
                );
                true
            }
            _ => false,
        };
        let was = health
            .unanswered
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some();
        if was == answered {
            match answered {
                true => tracing::info!("the replicated log (NATS) answers again"),
                false => tracing::warn!(
                    "the replicated log (NATS) did not answer within {PROBE_TIMEOUT:?}: \
                     writes answer 503 until it does"
                ),
            }
        }
        health.mark(&health.unanswered, !answered);
    }
}

impl Nats {
    /// Connects to any server of `options.url` (trying for [`CONNECT_FOR`])
    /// and opens the stream, the bucket and the object store, creating them
    /// when they are missing (trying again while a new cluster elects its
    /// leaders); then probes the stream in the background.
    pub async fn connect(options: &NatsOptions) -> Result<Nats, String> {
        let servers = servers(&options.url)?;
        let health = Arc::new(Health::default());
        let (reconnects, reconnected) = tokio::sync::watch::channel(0);
        let reconnects = Arc::new(reconnects);
        let started = Instant::now();
        let client = loop {
            match connect_options(options, health.clone(), reconnects.clone())
                .await?
                .connect(servers.clone())
                .await
            {
                Ok(c) => break c,
                Err(e) if started.elapsed() < CONNECT_FOR => {
                    tracing::warn!(url = %redacted(&options.url), error = %e, "NATS not reachable yet; trying again");
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
                Err(e) => {
                    return Err(format!(
                        "NATS at {} is not reachable: {e}",
                        redacted(&options.url)
                    ));
                }
            }
        };
        let max_payload = client.server_info().max_payload;
        let clustered = client.server_info().cluster.is_some();
        let js = jetstream::ContextBuilder::new()
            .timeout(ACK_TIMEOUT)
            .build(client.clone());
        let (stream, snapshots, objects) = loop {
            match open_streams(&js, options.replicas.clamp(1, 5)).await {
                Ok(opened) => break opened,
                Err(e) if started.elapsed() < CONNECT_FOR => {
                    tracing::warn!(error = %e, "the replicated log cannot be opened yet; trying again");
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
                Err(e) => return Err(e),
            }
        };
        tokio::spawn(probe(stream.clone(), Arc::downgrade(&health)));
        Ok(Nats {
            client,
            js,
            stream,
            snapshots,
            objects,
            max_payload,
            clustered,
            health,
            reconnected,
            replica: uuid::Uuid::new_v4().simple().to_string(),
        })
    }

    /// Tells every replica that the sessions `ids` were used here (a read,
    /// a live view): a plain NATS message on [`USES`], not kept in the stream.
    pub async fn share_uses(&self, ids: &[String]) -> Result<(), String> {
        let body = serde_json::to_vec(ids).map_err(|e| e.to_string())?;
        self.client
            .publish(USES, body.into())
            .await
            .map_err(|e| e.to_string())
    }

    /// The uses other replicas share: each message the ids of sessions used there.
    pub async fn uses(&self) -> Result<impl Stream<Item = Vec<String>> + use<>, String> {
        let subscriber = self
            .client
            .subscribe(USES)
            .await
            .map_err(|e| e.to_string())?;
        Ok(subscriber.filter_map(|m| async move { serde_json::from_slice(&m.payload).ok() }))
    }

    /// Tells the other replicas that this one lost a race for session `id`
    /// (a plain NATS message; lost with NATS, which is harmless).
    pub async fn contend(&self, id: &str) {
        let body = format!("{} {id}", self.replica);
        let _ = self.client.publish(CONTENDED, body.into()).await;
    }

    /// The sessions other replicas lost races for, as they say so.
    pub async fn contentions(&self) -> Result<impl Stream<Item = String> + use<>, String> {
        let subscriber = self
            .client
            .subscribe(CONTENDED)
            .await
            .map_err(|e| e.to_string())?;
        let me = self.replica.clone();
        Ok(subscriber.filter_map(move |m| {
            let said = std::str::from_utf8(&m.payload)
                .ok()
                .and_then(|t| t.split_once(' '))
                .filter(|(replica, _)| *replica != me)
                .map(|(_, id)| id.to_string());
            async move { said }
        }))
    }

    /// Resolves at the next reconnection to NATS.
    pub async fn reconnected(&self) {
        let mut r = self.reconnected.clone();
        r.borrow_and_update();
        let _ = r.changed().await;
    }

    /// How long the log has been out of reach, if it is: the connection
    /// lost, or the stream's last probe unanswered ([`PROBE_TIMEOUT`]).
    pub fn down_for(&self) -> Option<Duration> {
        let connected = self.client.connection_state() == State::Connected;
        self.health.since(connected).map(|s| s.elapsed())
    }

    /// The stream's last sequence as the probe last saw it (at most
    /// [`PROBE_EVERY`] old): what the follower checks it is not stuck behind.
    pub fn last_seq(&self) -> u64 {
        self.health
            .last_seq
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Resolves once the log is out of reach (at once if it is now): what
    /// a write waiting for its turn or its acknowledgement gives up on.
    pub async fn until_down(&self) {
        let mut marks = self.health.down.subscribe();
        loop {
            if self.down_for().is_some() {
                return;
            }
            if marks.changed().await.is_err() {
                return std::future::pending().await;
            }
        }
    }

    /// The answer of a write refused because the log is out of reach.
    pub fn refusal(&self) -> AppendError {
        let for_ = self.down_for().unwrap_or_default().as_secs_f64();
        unavailable(format!("NATS has been out of reach for {for_:.1} s"))
    }

    /// Appends `event` to session `id`'s subject on the state of its change
    /// `prev` (0: the session must have none), expecting `tip` to be the
    /// subject's last message (`prev` or a void change after it); its
    /// stream sequence once stored (and, in a cluster, replicated). Refused
    /// at once while the log is out of reach; an acknowledgement that has
    /// not come when the log goes out of reach is not waited for (the
    /// change may be stored all the same: the follower then applies it).
    pub async fn append(
        &self,
        id: &str,
        prev: u64,
        tip: u64,
        event: &Event,
    ) -> Result<u64, AppendError> {
        if self.down_for().is_some() {
            return Err(self.refusal());
        }
        let encoded = event.encode(self.max_payload).map_err(unavailable)?;
        let mut headers = HeaderMap::new();
        headers.insert(
            "Nats-Expected-Last-Subject-Sequence",
            tip.max(prev).to_string().as_str(),
        );
        headers.insert(event::PREV, prev.to_string().as_str());
        let stored = async {
            if let Some((name, bytes)) = &encoded.object {
                self.objects
                    .put(name.as_str(), &mut bytes.as_ref())
                    .await
                    .map_err(unavailable)?;
                headers.insert(event::OBJECT, name.as_str());
            }
            let ack = self
                .js
                .publish_with_headers(subject(id), headers, encoded.body)
                .await
                .map_err(unavailable)?
                .await
                .map_err(|e| match e.kind() {
                    jetstream::context::PublishErrorKind::WrongLastSequence => {
                        AppendError::Conflict
                    }
                    _ => unavailable(e),
                })?;
            Ok(ack.sequence)
        };
        tokio::select! {
            stored = stored => stored,
            () = self.until_down() => Err(self.refusal()),
        }
    }

    /// Whether session `id`'s change `seq`, appended on the state of
    /// change `prev` when the subject's last message was `tip`, won: no
    /// change between `tip` and it was appended on the same state. Always
    /// on a single server (it checks the expected sequence as it stores);
    /// in a cluster, read from the stream's leader, whose messages are the
    /// ones its Raft group applied in order.
    pub async fn won(&self, id: &str, prev: u64, tip: u64, seq: u64) -> Result<bool, AppendError> {
        if !self.clustered {
            return Ok(true);
        }
        let mut from = tip.max(prev) + 1;
        while from < seq {
            let m = self
                .stream
                .get_first_raw_message_by_subject(subject(id), from)
                .await
                .map_err(unavailable)?;
            if m.sequence >= seq {
                break;
            }
            let between = event::prev(m.headers.get(event::PREV).map(|v| v.as_str()));
            if between == Ok(prev) {
                return Ok(false);
            }
            from = m.sequence + 1;
        }
        Ok(true)
    }

    /// Session `id`'s last change as the stream's leader has it (not a
    /// replica that may lag): `None` when the subject holds none.
    pub async fn latest(&self, id: &str) -> Result<Option<Delivered>, AppendError> {
        if self.down_for().is_some() {
            return Err(self.refusal());
        }
        match self
            .stream
            .get_last_raw_message_by_subject(&subject(id))
            .await
        {
            Ok(m) => Ok(Some(
                self.decode(&m.subject, m.sequence, &m.headers, &m.payload)
                    .await?,
            )),
            Err(e) if e.kind() == stream::LastRawMessageErrorKind::NoMessageFound => Ok(None),
            Err(e) => Err(unavailable(e)),
        }
    }

    /// Session `id`'s changes after stream sequence `after`, oldest first:
    /// its last change first (one request, and the whole answer when only
    /// one is new, as after most conflicts), then the ones between. Read
    /// from any copy of the stream (direct gets): one that lags answers
    /// with fewer, never with others.
    pub async fn after(&self, id: &str, after: u64) -> Result<Vec<Delivered>, AppendError> {
        if self.down_for().is_some() {
            return Err(self.refusal());
        }
        let last = match self.stream.direct_get_last_for_subject(subject(id)).await {
            Ok(m) => {
                self.decode(&m.subject, m.sequence, &m.headers, &m.payload)
                    .await?
            }
            Err(e) if e.kind() == stream::DirectGetErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(unavailable(e)),
        };
        if last.seq <= after {
            return Ok(Vec::new());
        }
        let mut out = Vec::new();
        let mut from = after + 1;
        while from < last.seq {
            let m = self
                .stream
                .direct_get_next_for_subject(subject(id), Some(from))
                .await
                .map_err(unavailable)?;
            if m.sequence >= last.seq {
                break;
            }
            from = m.sequence + 1;
            out.push(
                self.decode(&m.subject, m.sequence, &m.headers, &m.payload)
                    .await?,
            );
        }
        out.push(last);
        Ok(out)
    }

    /// Whether the stream holds no change now.
    pub async fn is_empty(&self) -> Result<bool, String> {
        let info = self.stream.get_info().await.map_err(|e| e.to_string())?;
        Ok(info.state.messages == 0)
    }

    /// Every session's changes from stream sequence `from` on, in stream
    /// order, through an ordered consumer, each with how many follow it in
    /// the stream now; the stream ends at the first fault (the caller
    /// starts again after the last change it applied).
    pub async fn follow(
        &self,
        from: u64,
    ) -> Result<impl Stream<Item = Result<(Delivered, u64), Unread>> + '_, String> {
        let consumer = self
            .stream
            .create_consumer(consumer::pull::OrderedConfig {
                filter_subject: SUBJECTS.into(),
                deliver_policy: consumer::DeliverPolicy::ByStartSequence {
                    start_sequence: from.max(1),
                },
                ..Default::default()
            })
            .await
            .map_err(|e| e.to_string())?;
        let messages = consumer.messages().await.map_err(|e| e.to_string())?;
        Ok(messages.then(move |m| async move {
            let m = m.map_err(|e| Unread::Transient(e.to_string()))?;
            let info = m.info().map_err(|e| Unread::Transient(e.to_string()))?;
            let (seq, pending) = (info.stream_sequence, info.pending);
            let headers = m.headers.clone().unwrap_or_default();
            let delivered = self.decode(&m.subject, seq, &headers, &m.payload).await?;
            Ok((delivered, pending))
        }))
    }

    async fn decode(
        &self,
        subject: &str,
        seq: u64,
        headers: &HeaderMap,
        payload: &[u8],
    ) -> Result<Delivered, Unread> {
        let header = |name: &str| headers.get(name).map(|v| v.as_str().to_string());
        let bad = |e: event::DecodeError| Unread::Damaged {
            seq,
            reason: format!("on {subject}: {e}"),
        };
        let prev = event::prev(header(event::PREV).as_deref()).map_err(bad)?;
        let event = match Wire::parse(header(event::OBJECT).as_deref(), payload).map_err(bad)? {
            Wire::Inline(e) => *e,
            Wire::Object(name) => {
                let bytes = self
                    .object(&name)
                    .await
                    .map_err(|e| Unread::Transient(e.to_string()))?;
                Event::from_object(&name, &bytes).map_err(bad)?
            }
        };
        let id = subject
            .strip_prefix("twinpath.sessions.")
            .unwrap_or(subject)
            .to_string();
        Ok(Delivered {
            seq,
            prev,
            id,
            event,
        })
    }

    async fn object(&self, name: &str) -> Result<Vec<u8>, AppendError> {
        let mut object = self.objects.get(name).await.map_err(unavailable)?;
        let mut bytes = Vec::new();
        object.read_to_end(&mut bytes).await.map_err(unavailable)?;
        Ok(bytes)
    }

    /// Keeps `snapshot` as session `id`'s, then purges its subject below it
    /// (all but its last change): the changes it holds are not read again.
    pub async fn save_snapshot(&self, id: &str, snapshot: &Snapshot) -> Result<(), AppendError> {
        let json = serde_json::to_vec(snapshot).map_err(unavailable)?;
        let value = if json.len() + event::HEADROOM <= self.max_payload {
            Bytes::from(json)
        } else {
            let name = format!("snapshot.{id}");
            let digest = event::digest(&json);
            self.objects
                .put(name.as_str(), &mut json.as_slice())
                .await
                .map_err(unavailable)?;
            let held = Held::Object {
                seq: snapshot.seq,
                object: name,
                digest,
            };
            Bytes::from(serde_json::to_vec(&held).map_err(unavailable)?)
        };
        self.snapshots.put(id, value).await.map_err(unavailable)?;
        // The change the snapshot ends at is kept: a subject purged empty
        // has no last sequence, and every append would then conflict.
        self.stream
            .purge()
            .filter(subject(id))
            .sequence(snapshot.seq)
            .await
            .map_err(unavailable)?;
        Ok(())
    }

    /// Session `id`'s snapshot, if it has one.
    pub async fn snapshot(&self, id: &str) -> Result<Option<Snapshot>, AppendError> {
        let Some(value) = self.snapshots.get(id).await.map_err(unavailable)? else {
            return Ok(None);
        };
        let held: Held = serde_json::from_slice(&value).map_err(unavailable)?;
        Ok(Some(match held {
            Held::Inline(s) => *s,
            Held::Object { object, digest, .. } => {
                let bytes = self.object(&object).await?;
                if event::digest(&bytes) != digest {
                    return Err(unavailable(format!(
                        "the snapshot object {object} is damaged"
                    )));
                }
                serde_json::from_slice(&bytes).map_err(unavailable)?
            }
        }))
    }

    /// The ids of every session with a snapshot.
    pub async fn snapshot_ids(&self) -> Result<Vec<String>, AppendError> {
        match self.snapshots.keys().await {
            Ok(keys) => keys
                .map(|k| k.map_err(unavailable))
                .collect::<Vec<_>>()
                .await
                .into_iter()
                .collect(),
            Err(e) => Err(unavailable(e)),
        }
    }

    /// Forgets a removed session: its snapshot, and its changes but the
    /// last (the removal, which a lagging replica must still find).
    pub async fn forget(&self, id: &str) -> Result<(), AppendError> {
        self.stream
            .purge()
            .filter(subject(id))
            .keep(1)
            .await
            .map_err(unavailable)?;
        self.snapshots.purge(id).await.map_err(unavailable)?;
        let _ = self.objects.delete(format!("snapshot.{id}")).await;
        Ok(())
    }
}

/// Opens the stream, the bucket and the object store with `replicas`
/// copies each, creating them when they are missing.
async fn open_streams(
    js: &jetstream::Context,
    replicas: usize,
) -> Result<(stream::Stream, kv::Store, object_store::ObjectStore), String> {
    let stream = js
        .get_or_create_stream(stream::Config {
            name: STREAM.into(),
            subjects: vec![SUBJECTS.into()],
            storage: stream::StorageType::File,
            num_replicas: replicas,
            allow_direct: true,
            ..Default::default()
        })
        .await
        .map_err(|e| format!("the stream {STREAM} cannot be opened: {e}"))?;
    // The bucket's stream, made as the key-value store makes it
    // (ADR-8): `create_key_value` first reads the account's limits, in a
    // form a 2.9 server does not answer in.
    js.get_or_create_stream(stream::Config {
        name: format!("KV_{SNAPSHOTS}"),
        subjects: vec![format!("$KV.{SNAPSHOTS}.>")],
        max_messages_per_subject: 1,
        allow_rollup: true,
        deny_delete: true,
        allow_direct: true,
        discard: stream::DiscardPolicy::New,
        storage: stream::StorageType::File,
        num_replicas: replicas,
        ..Default::default()
    })
    .await
    .map_err(|e| format!("the bucket {SNAPSHOTS} cannot be made: {e}"))?;
    let snapshots = js
        .get_key_value(SNAPSHOTS)
        .await
        .map_err(|e| format!("the bucket {SNAPSHOTS} cannot be opened: {e}"))?;
    let objects = match js.get_object_store(OBJECTS).await {
        Ok(o) => o,
        Err(_) => js
            .create_object_store(object_store::Config {
                bucket: OBJECTS.into(),
                storage: stream::StorageType::File,
                num_replicas: replicas,
                ..Default::default()
            })
            .await
            .map_err(|e| format!("the object store {OBJECTS} cannot be opened: {e}"))?,
    };
    Ok((stream, snapshots, objects))
}

/// The client options: credentials, unlimited reconnects at most a second
/// apart, and the connection's state kept for [`Nats::down_for`].
async fn connect_options(
    options: &NatsOptions,
    health: Arc<Health>,
    reconnects: Arc<tokio::sync::watch::Sender<u64>>,
) -> Result<async_nats::ConnectOptions, String> {
    let mut o = async_nats::ConnectOptions::new();
    if let Some(path) = &options.creds {
        o = o.credentials_file(path).await.map_err(|e| {
            format!(
                "the NATS credentials file {} cannot be read: {e}",
                path.display()
            )
        })?;
    }
    if let (Some(user), Some(password)) = (&options.user, &options.password) {
        o = o.user_and_password(user.clone(), password.clone());
    }
    if let Some(token) = &options.token {
        o = o.token(token.clone());
    }
    Ok(o.name("twinpath")
        .connection_timeout(Duration::from_secs(2))
        .max_reconnects(None)
        .reconnect_delay_callback(|attempts| {
            Duration::from_millis((attempts as u64 * 100).min(1000))
        })
        .event_callback(move |event| {
            let (health, reconnects) = (health.clone(), reconnects.clone());
            async move {
                let lost = health
                    .disconnected
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .is_some();
                match event {
                    async_nats::Event::Disconnected => {
                        tracing::warn!("NATS connection lost: writes answer 503 until it is back");
                        health.mark(&health.disconnected, true);
                    }
                    async_nats::Event::Connected => {
                        health.mark(&health.disconnected, false);
                        if lost {
                            tracing::info!("NATS connection back");
                            reconnects.send_modify(|n| *n += 1);
                        }
                    }
                    other => tracing::debug!(event = %other, "NATS"),
                }
            }
        }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cluster_is_a_comma_separated_list_of_urls() {
        let list = servers("nats://a:4222,nats://b:4223, tls://c:4224").unwrap();
        let shown: Vec<String> = list
            .iter()
            .map(|s| format!("{}:{}", s.host(), s.port()))
            .collect();
        assert_eq!(shown, ["a:4222", "b:4223", "c:4224"]);
        assert_eq!(servers("nats://127.0.0.1:4222").unwrap().len(), 1);
        for bad in [
            "nats://a:4222,http://b:1",
            "nats://a:port",
            "nats://a:4222,",
        ] {
            assert!(servers(bad).is_err(), "{bad}");
        }
        // A password in a refused URL is not repeated in the error.
        let e = servers("nats://u:secret@a:x").unwrap_err();
        assert!(!e.contains("secret"), "{e}");
    }

    #[test]
    fn credentials_in_a_url_never_reach_the_log() {
        assert_eq!(redacted("nats://u:secret@h:4222"), "nats://h:4222");
        assert_eq!(
            redacted("nats://a:4222,nats://tok@b:4223"),
            "nats://a:4222,nats://b:4223"
        );
        let options = NatsOptions {
            url: "nats://u:pw@h:1".into(),
            password: Some("pw".into()),
            token: Some("tk".into()),
            ..Default::default()
        };
        let shown = format!("{options:?}");
        assert!(!shown.contains("pw") && !shown.contains("tk"), "{shown}");
    }
}
