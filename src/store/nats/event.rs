//! One change of a session as a message on its subject of the replicated
//! log: the change the file journal records ([`Change`]) with the answer its
//! idempotency key remembers, as JSON, and two headers.
//!
//! `Twinpath-Prev` names the stream sequence of the session's change before
//! it (0 for the creation): the same number the publisher sent as
//! `Nats-Expected-Last-Subject-Sequence`, kept so that a follower can tell a
//! gap (the changes before it were folded into a snapshot and purged) from
//! the next change. A change whose JSON would not fit the server's largest
//! message (a large site, a prompt's answer about thousands of obstacles)
//! goes to the object store under its SHA-256, and the message carries only
//! that digest, in `Twinpath-Object` (the NATS object store's own digest is
//! checked by it; this one names the object and is checked again on read).

use bytes::Bytes;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::store::disk::Change;
use crate::store::idempotency::Remembered;

/// The header naming the previous change's sequence.
pub const PREV: &str = "Twinpath-Prev";
/// The header naming the object that holds the change.
pub const OBJECT: &str = "Twinpath-Object";
/// Bytes kept free below the server's largest message for headers and framing.
pub const HEADROOM: usize = 1024;

/// A change with the answer it remembers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// What changed.
    #[serde(flatten)]
    pub change: Change,
    /// The answer an idempotency key remembers, when the request had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remember: Option<Remembered>,
}

/// An event ready to publish.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoded {
    /// The message body: the event's JSON, or empty when it is an object.
    pub body: Bytes,
    /// The object to store first, `(digest, bytes)`, when it did not fit.
    pub object: Option<(String, Bytes)>,
}

/// A message as read back: the event, or the digest of the object holding it.
#[derive(Debug, Clone, PartialEq)]
pub enum Wire {
    /// The event itself.
    Inline(Box<Event>),
    /// The object named by this digest holds it.
    Object(String),
}

/// Why a message is not an event.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The body is not an event's JSON.
    #[error("the event does not parse: {0}")]
    Json(String),
    /// A header is missing or garbled.
    #[error("header `{0}` is missing or not a number")]
    Header(&'static str),
    /// The object's bytes are not the ones its digest names.
    #[error("the object `{0}` does not hold the bytes its digest names")]
    Digest(String),
}

/// SHA-256 of `bytes`, hex.
pub fn digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::with_capacity(64), |mut out, b| {
            use std::fmt::Write;
            let _ = write!(out, "{b:02x}");
            out
        })
}

impl Event {
    /// The event's message for a server whose largest message is
    /// `max_payload` bytes.
    pub fn encode(&self, max_payload: usize) -> Result<Encoded, serde_json::Error> {
        let json = Bytes::from(serde_json::to_vec(self)?);
        if json.len() + HEADROOM <= max_payload {
            return Ok(Encoded {
                body: json,
                object: None,
            });
        }
        Ok(Encoded {
            body: Bytes::new(),
            object: Some((digest(&json), json)),
        })
    }

    /// The event an object named `name` holds, its bytes checked against the name.
    pub fn from_object(name: &str, bytes: &[u8]) -> Result<Event, DecodeError> {
        if digest(bytes) != name {
            return Err(DecodeError::Digest(name.to_string()));
        }
        serde_json::from_slice(bytes).map_err(|e| DecodeError::Json(e.to_string()))
    }
}

impl Wire {
    /// Reads a message's body and its `Twinpath-Object` header.
    pub fn parse(object: Option<&str>, body: &[u8]) -> Result<Wire, DecodeError> {
        match object {
            Some(name) => Ok(Wire::Object(name.to_string())),
            None => serde_json::from_slice(body)
                .map(|e| Wire::Inline(Box::new(e)))
                .map_err(|e| DecodeError::Json(e.to_string())),
        }
    }
}

/// Parses the `Twinpath-Prev` header's value.
pub fn prev(value: Option<&str>) -> Result<u64, DecodeError> {
    value
        .and_then(|v| v.trim().parse().ok())
        .ok_or(DecodeError::Header(PREV))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn retracted(id: u64) -> Event {
        Event {
            change: Change::Retracted { id },
            remember: None,
        }
    }

    fn created(name: &str) -> Event {
        Event {
            change: Change::Created {
                name: Some(name.to_string()),
                settings: Box::default(),
                created_at: "2026-01-01T00:00:00Z".into(),
                site: None,
            },
            remember: Some(Remembered {
                key: "k".into(),
                fingerprint: "f".into(),
                status: 201,
                location: Some("/v1/sessions/x".into()),
                answer: crate::store::Answer::Body("{}".into()),
                at_ms: 7,
            }),
        }
    }

    #[test]
    fn a_small_event_travels_inline_and_reads_back_equal() {
        for event in [retracted(3), created("yard"), {
            let mut e = retracted(1);
            e.change = Change::Expired;
            e
        }] {
            let encoded = event.encode(1 << 20).unwrap();
            assert!(encoded.object.is_none());
            assert_eq!(
                Wire::parse(None, &encoded.body).unwrap(),
                Wire::Inline(Box::new(event))
            );
        }
    }

    #[test]
    fn an_event_past_the_largest_message_goes_to_an_object_named_by_its_digest() {
        let event = created(&"n".repeat(4000));
        let json_len = serde_json::to_vec(&event).unwrap().len();
        // At the limit it still fits; one byte under, it does not.
        let fits = event.encode(json_len + HEADROOM).unwrap();
        assert!(fits.object.is_none());
        let moved = event.encode(json_len + HEADROOM - 1).unwrap();
        assert!(moved.body.is_empty());
        let (name, bytes) = moved.object.unwrap();
        assert_eq!(name, digest(&bytes));
        assert_eq!(
            Wire::parse(Some(&name), b"").unwrap(),
            Wire::Object(name.clone())
        );
        assert_eq!(Event::from_object(&name, &bytes).unwrap(), event);
        let mut tampered = bytes.to_vec();
        tampered[10] ^= 1;
        assert_eq!(
            Event::from_object(&name, &tampered),
            Err(DecodeError::Digest(name))
        );
    }

    #[test]
    fn garbled_messages_are_refused_with_what_is_wrong() {
        assert!(matches!(
            Wire::parse(None, b"{\"change\":\"nonsense\"}"),
            Err(DecodeError::Json(_))
        ));
        assert_eq!(prev(Some(" 42 ")), Ok(42));
        assert_eq!(prev(None), Err(DecodeError::Header(PREV)));
        assert_eq!(prev(Some("x")), Err(DecodeError::Header(PREV)));
    }

    #[test]
    fn the_encoding_is_the_journal_records_without_their_number() {
        let json: serde_json::Value =
            serde_json::from_slice(&retracted(9).encode(1 << 20).unwrap().body).unwrap();
        assert_eq!(json, serde_json::json!({"change": "retracted", "id": 9}));
    }
}
