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
    /// The stream sequence of the session's change before it (0: none).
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
    down_since: Arc<Mutex<Option<Instant>>>,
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

impl Nats {
    /// Connects (trying for [`CONNECT_FOR`]) and opens the stream, the bucket
    /// and the object store, creating them when they are missing.
    pub async fn connect(options: &NatsOptions) -> Result<Nats, String> {
        let down_since = Arc::new(Mutex::new(None));
        let (reconnects, reconnected) = tokio::sync::watch::channel(0);
        let reconnects = Arc::new(reconnects);
        let started = Instant::now();
        let client = loop {
            match connect_options(options, down_since.clone(), reconnects.clone())
                .await?
                .connect(options.url.as_str())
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
        let js = jetstream::ContextBuilder::new()
            .timeout(ACK_TIMEOUT)
            .build(client.clone());
        let replicas = options.replicas.clamp(1, 5);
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
        Ok(Nats {
            client,
            js,
            stream,
            snapshots,
            objects,
            max_payload,
            down_since,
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

    /// How long the connection has been down, if it is.
    pub fn down_for(&self) -> Option<Duration> {
        let since = *self.down_since.lock().unwrap_or_else(|e| e.into_inner());
        match self.client.connection_state() {
            State::Connected => None,
            _ => Some(since.map_or(Duration::ZERO, |s| s.elapsed())),
        }
    }

    /// Appends `event` to session `id`'s subject, expecting `prev` to be its
    /// last change (0: the session must have none); its stream sequence
    /// once stored (and, in a cluster, replicated).
    pub async fn append(&self, id: &str, prev: u64, event: &Event) -> Result<u64, AppendError> {
        if self.client.connection_state() != State::Connected {
            return Err(unavailable("not connected"));
        }
        let encoded = event.encode(self.max_payload).map_err(unavailable)?;
        let mut headers = HeaderMap::new();
        headers.insert(
            "Nats-Expected-Last-Subject-Sequence",
            prev.to_string().as_str(),
        );
        headers.insert(event::PREV, prev.to_string().as_str());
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
                jetstream::context::PublishErrorKind::WrongLastSequence => AppendError::Conflict,
                _ => unavailable(e),
            })?;
        Ok(ack.sequence)
    }

    /// Session `id`'s changes after stream sequence `after`, oldest first:
    /// its last change first (one request, and the whole answer when only
    /// one is new, as after most conflicts), then the ones between.
    pub async fn after(&self, id: &str, after: u64) -> Result<Vec<Delivered>, AppendError> {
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
        while last.prev >= from {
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

/// The client options: credentials, unlimited reconnects at most a second
/// apart, and the connection's state kept for [`Nats::down_for`].
async fn connect_options(
    options: &NatsOptions,
    down_since: Arc<Mutex<Option<Instant>>>,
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
            let (down_since, reconnects) = (down_since.clone(), reconnects.clone());
            async move {
                let mut since = down_since.lock().unwrap_or_else(|e| e.into_inner());
                match event {
                    async_nats::Event::Disconnected => {
                        tracing::warn!("NATS connection lost: writes answer 503 until it is back");
                        *since = Some(Instant::now());
                    }
                    async_nats::Event::Connected => {
                        if since.take().is_some() {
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
