//! A session's events: each change the store commits, numbered, kept in a
//! bounded ring so that a client reconnecting with `Last-Event-ID` resumes
//! without a gap, and announced to its subscribers through a
//! [`tokio::sync::watch`] channel that carries the newest number.
//!
//! The model is the WHATWG HTML Standard's server-sent events (§9.2): an
//! event has an `id`, a type and data; a reconnecting client sends the last id
//! it saw. Events are published by the [`Store`](super::Store) under the
//! session's write lock, after the change is committed, so their order is the
//! order of the changes; a journal replayed at start publishes nothing.
//!
//! An id reads `{stream}-{seq}`: `seq` counts the session's events from 1,
//! and `stream` is drawn afresh each time the session is created or loaded,
//! so an id from before a restart, or of another session, is recognised as
//! foreign. A subscriber whose id is foreign, or older than the ring, is sent
//! a [`Item::Reset`] first: what it missed is gone, and it must read the state
//! again. One ring serves every subscriber: there is no per-subscriber queue
//! to overflow, and a slow reader that falls behind the ring is reset, never
//! silently skipped.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use serde::Serialize;
use tokio::sync::watch;

/// Events kept for resuming unless told otherwise (`--events-replay`).
pub const DEFAULT_REPLAY: usize = 128;

/// Subscribers one session may have unless told otherwise
/// (`--events-max-subscribers`).
pub const DEFAULT_MAX_SUBSCRIBERS: usize = 16;

/// What a change was.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// An observation was fused; the data is the observation.
    Observation,
    /// An observation was retracted; the data names it.
    Retraction,
    /// The site was replaced; the data is its summary.
    Site,
    /// The session is gone (deleted or expired); the last event of a stream.
    Deleted,
}

impl EventKind {
    /// The event type as the stream names it.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Observation => "observation",
            EventKind::Retraction => "retraction",
            EventKind::Site => "site",
            EventKind::Deleted => "deleted",
        }
    }
}

/// One published change.
#[derive(Debug, PartialEq)]
pub struct Event {
    /// Its number in the session, from 1.
    pub seq: u64,
    /// What changed.
    pub kind: EventKind,
    /// The change, as JSON text when sent.
    pub data: EventData,
}

/// What an event says: its JSON text, or the observation it is the JSON of,
/// shared with the history and written out when sent (the ring would
/// otherwise hold megabytes of text per reading of a large site).
#[derive(Debug, Clone)]
pub enum EventData {
    /// The JSON text itself.
    Text(String),
    /// An observation fused: its JSON.
    Observation(Arc<super::Observation>),
}

impl EventData {
    /// The JSON text.
    pub fn text(&self) -> std::borrow::Cow<'_, str> {
        match self {
            EventData::Text(t) => t.as_str().into(),
            EventData::Observation(o) => serde_json::to_string(&**o)
                .expect("an observation serialises")
                .into(),
        }
    }
}

impl From<String> for EventData {
    fn from(text: String) -> EventData {
        EventData::Text(text)
    }
}

/// Equal as sent.
impl PartialEq for EventData {
    fn eq(&self, other: &EventData) -> bool {
        self.text() == other.text()
    }
}

/// The bounds of a session's events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventLimits {
    /// Most events kept for resuming (at least 1).
    pub replay: usize,
    /// Most subscribers at once (at least 1).
    pub max_subscribers: usize,
}

impl Default for EventLimits {
    fn default() -> EventLimits {
        EventLimits {
            replay: DEFAULT_REPLAY,
            max_subscribers: DEFAULT_MAX_SUBSCRIBERS,
        }
    }
}

/// Why a subscription was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubscribeError {
    /// The session has its limit of subscribers.
    #[error("the session has its limit of {0} event subscribers")]
    Full(usize),
    /// The session is gone.
    #[error("the session is gone")]
    Gone,
}

/// A session's events and subscribers.
#[derive(Debug)]
pub struct Events {
    stream: String,
    limits: EventLimits,
    ring: Mutex<Ring>,
    newest: watch::Sender<u64>,
    subscribers: AtomicUsize,
}

#[derive(Debug)]
struct Ring {
    events: VecDeque<Arc<Event>>,
    /// The number of the newest event; 0 before any.
    newest: u64,
    /// Set by the `deleted` event: nothing follows it.
    closed: bool,
}

/// Where a subscriber stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cursor {
    /// It has seen every event up to this number.
    At(u64),
    /// Its id is not of this stream: it must be reset.
    Foreign,
}

/// What a subscriber receives.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// The next change.
    Event(Arc<Event>),
    /// Events were missed (the id was foreign, or older than the ring): read
    /// the state again. The subscriber now stands at `seq`, the newest event.
    Reset {
        /// The newest event's number.
        seq: u64,
    },
}

impl Events {
    /// No events yet, under `limits`.
    pub fn new(limits: EventLimits) -> Events {
        let id = uuid::Uuid::new_v4().simple().to_string();
        Events {
            stream: id[..12].to_string(),
            limits: EventLimits {
                replay: limits.replay.max(1),
                max_subscribers: limits.max_subscribers.max(1),
            },
            ring: Mutex::new(Ring {
                events: VecDeque::new(),
                newest: 0,
                closed: false,
            }),
            newest: watch::Sender::new(0),
            subscribers: AtomicUsize::new(0),
        }
    }

    /// The id of event `seq` as the stream spells it.
    pub fn id_of(&self, seq: u64) -> String {
        format!("{}-{seq}", self.stream)
    }

    /// Subscribers now.
    pub fn subscribers(&self) -> usize {
        self.subscribers.load(Ordering::SeqCst)
    }

    /// Publishes a change; nothing after the session is gone. Called by the
    /// store under the session's write lock, once the change is committed.
    pub(super) fn publish(&self, kind: EventKind, data: EventData) {
        let mut ring = self.ring();
        if ring.closed {
            return;
        }
        ring.newest += 1;
        let seq = ring.newest;
        ring.events.push_back(Arc::new(Event { seq, kind, data }));
        while ring.events.len() > self.limits.replay {
            ring.events.pop_front();
        }
        ring.closed = kind == EventKind::Deleted;
        drop(ring);
        self.newest.send_replace(seq);
    }

    /// Writes out, as text, the events that hold observation `id`, so that
    /// once it is retracted only what still needs it (an idempotency key)
    /// holds it, and the session counts it while that lasts. Called by the
    /// store under the session's write lock, before the retraction.
    pub(super) fn let_go(&self, id: u64) {
        let mut ring = self.ring();
        for e in ring.events.iter_mut() {
            if let EventData::Observation(o) = &e.data
                && o.id == id
            {
                *e = Arc::new(Event {
                    seq: e.seq,
                    kind: e.kind,
                    data: EventData::Text(e.data.text().into_owned()),
                });
            }
        }
    }

    /// A subscription that starts after the event named `last_event_id`,
    /// or at the newest event when none is given. Refused when the session
    /// has its limit of subscribers, or is gone.
    pub fn subscribe(
        self: &Arc<Self>,
        last_event_id: Option<&str>,
    ) -> Result<Subscription, SubscribeError> {
        let max = self.limits.max_subscribers;
        self.subscribers
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < max).then_some(n + 1)
            })
            .map_err(|_| SubscribeError::Full(max))?;
        // Counted from here: dropping it gives the place back on every path.
        let mut subscription = Subscription {
            events: self.clone(),
            cursor: Cursor::At(0),
            newest: self.newest.subscribe(),
            pending: VecDeque::new(),
            ended: false,
        };
        crate::metric::EVENT_SUBSCRIBERS.get().increment(1.0);
        let ring = self.ring();
        if ring.closed {
            return Err(SubscribeError::Gone);
        }
        subscription.cursor = match last_event_id {
            None => Cursor::At(ring.newest),
            Some(id) => self.cursor_of(id),
        };
        Ok(subscription)
    }

    fn cursor_of(&self, id: &str) -> Cursor {
        id.trim()
            .strip_prefix(self.stream.as_str())
            .and_then(|rest| rest.strip_prefix('-'))
            .and_then(|seq| seq.parse().ok())
            .map_or(Cursor::Foreign, Cursor::At)
    }

    /// What follows `cursor`: the events after it, a reset, or nothing yet.
    fn after(&self, cursor: Cursor) -> Option<Vec<Item>> {
        let ring = self.ring();
        let oldest = ring.events.front().map_or(ring.newest + 1, |e| e.seq);
        match cursor {
            Cursor::At(seq) if seq == ring.newest => None,
            // The ring holds every event after `seq`.
            Cursor::At(seq) if seq < ring.newest && seq + 1 >= oldest => Some(
                ring.events
                    .iter()
                    .filter(|e| e.seq > seq)
                    .cloned()
                    .map(Item::Event)
                    .collect(),
            ),
            _ => Some(vec![Item::Reset { seq: ring.newest }]),
        }
    }

    fn ring(&self) -> std::sync::MutexGuard<'_, Ring> {
        self.ring.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// One subscriber's place in a session's events; dropping it gives the place
/// under the subscriber limit back.
#[derive(Debug)]
pub struct Subscription {
    events: Arc<Events>,
    cursor: Cursor,
    newest: watch::Receiver<u64>,
    pending: VecDeque<Item>,
    ended: bool,
}

impl Subscription {
    /// The next item, waiting for one; `None` once the `deleted` event has
    /// been given. Cancel-safe: a dropped call loses nothing.
    pub async fn next(&mut self) -> Option<Item> {
        loop {
            if let Some(item) = self.pending.pop_front() {
                return Some(item);
            }
            if self.ended {
                return None;
            }
            // Marked seen before the ring is read: a publish after the read
            // wakes the wait below.
            self.newest.borrow_and_update();
            match self.events.after(self.cursor) {
                Some(items) => self.queue(items),
                None => {
                    if self.newest.changed().await.is_err() {
                        return None;
                    }
                }
            }
        }
    }

    fn queue(&mut self, items: Vec<Item>) {
        for item in &items {
            match item {
                Item::Event(e) => {
                    self.cursor = Cursor::At(e.seq);
                    self.ended |= e.kind == EventKind::Deleted;
                }
                Item::Reset { seq } => self.cursor = Cursor::At(*seq),
            }
        }
        self.pending.extend(items);
    }

    /// The id of event `seq` of this subscription's stream.
    pub fn id_of(&self, seq: u64) -> String {
        self.events.id_of(seq)
    }
}

impl Drop for Subscription {
    fn drop(&mut self) {
        self.events.subscribers.fetch_sub(1, Ordering::SeqCst);
        crate::metric::EVENT_SUBSCRIBERS.get().decrement(1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events(replay: usize, max_subscribers: usize) -> Arc<Events> {
        Arc::new(Events::new(EventLimits {
            replay,
            max_subscribers,
        }))
    }

    fn seqs(items: &[Item]) -> Vec<Option<u64>> {
        items
            .iter()
            .map(|i| match i {
                Item::Event(e) => Some(e.seq),
                Item::Reset { .. } => None,
            })
            .collect()
    }

    async fn take(s: &mut Subscription, n: usize) -> Vec<Item> {
        let mut out = Vec::new();
        for _ in 0..n {
            out.push(s.next().await.unwrap());
        }
        out
    }

    #[tokio::test]
    async fn a_subscriber_sees_what_follows_it_in_order() {
        let e = events(8, 4);
        e.publish(EventKind::Observation, EventData::Text("{}".into()));
        let mut s = e.subscribe(None).unwrap();
        for _ in 0..3 {
            e.publish(EventKind::Observation, EventData::Text("{}".into()));
        }
        assert_eq!(seqs(&take(&mut s, 3).await), [Some(2), Some(3), Some(4)]);
    }

    #[tokio::test]
    async fn a_resume_inside_the_ring_has_no_gap_and_one_past_it_resets() {
        let e = events(3, 4);
        for _ in 0..5 {
            e.publish(EventKind::Observation, EventData::Text("{}".into()));
        }
        // The ring holds 3, 4, 5: a client that saw 2 misses nothing.
        let mut s = e.subscribe(Some(&e.id_of(2))).unwrap();
        assert_eq!(seqs(&take(&mut s, 3).await), [Some(3), Some(4), Some(5)]);
        // One that saw 1 missed event 2, which is gone.
        let mut s = e.subscribe(Some(&e.id_of(1))).unwrap();
        assert_eq!(s.next().await, Some(Item::Reset { seq: 5 }));
        e.publish(EventKind::Site, EventData::Text("{}".into()));
        assert_eq!(seqs(&take(&mut s, 1).await), [Some(6)]);
    }

    #[tokio::test]
    async fn a_foreign_or_future_id_resets() {
        let e = events(8, 4);
        e.publish(EventKind::Observation, EventData::Text("{}".into()));
        let other = events(8, 4);
        for id in [other.id_of(1), e.id_of(9), "nonsense".into()] {
            let mut s = e.subscribe(Some(&id)).unwrap();
            assert_eq!(s.next().await, Some(Item::Reset { seq: 1 }), "{id}");
        }
    }

    #[tokio::test]
    async fn the_deleted_event_ends_every_stream_and_refuses_new_ones() {
        let e = events(8, 4);
        let mut s = e.subscribe(None).unwrap();
        e.publish(EventKind::Deleted, EventData::Text("{}".into()));
        e.publish(EventKind::Observation, EventData::Text("{}".into()));
        let items = take(&mut s, 1).await;
        assert!(matches!(&items[0], Item::Event(ev) if ev.kind == EventKind::Deleted));
        assert_eq!(s.next().await, None);
        assert_eq!(e.subscribe(None).unwrap_err(), SubscribeError::Gone);
        assert_eq!(e.subscribers(), 1);
    }

    #[tokio::test]
    async fn subscribers_are_bounded_and_give_their_place_back() {
        let e = events(8, 2);
        let a = e.subscribe(None).unwrap();
        let _b = e.subscribe(None).unwrap();
        assert_eq!(e.subscribe(None).unwrap_err(), SubscribeError::Full(2));
        drop(a);
        assert_eq!(e.subscribers(), 1);
        assert!(e.subscribe(None).is_ok());
    }
}
