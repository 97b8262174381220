//! JSON Pointers (RFC 6901): where in a JSON document a fault is, as
//! problem+json's `pointer` member names it (RFC 9457 §3.1 examples use
//! them). `/start/1` is the second item of the member `start`; `""` is the
//! whole document.

use std::fmt;

/// An RFC 6901 JSON Pointer: `""`, or each reference token after a `/`,
/// with `~` written `~0` and `/` written `~1`. A pointer that exists is
/// well-formed: it is only built from tokens.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct JsonPointer(String);

impl JsonPointer {
    /// The whole document (`""`).
    pub fn root() -> JsonPointer {
        JsonPointer::default()
    }

    /// The pointer through `tokens`, in order (each a member name or an
    /// array index written in decimal).
    pub fn of<T: AsRef<str>>(tokens: impl IntoIterator<Item = T>) -> JsonPointer {
        tokens
            .into_iter()
            .fold(JsonPointer::root(), |p, t| p.then(t.as_ref()))
    }

    /// The pointer where `path` (a serde path) ends. A segment serde could
    /// not name ends it early, at the nearest location it can name.
    pub fn at(path: &serde_path_to_error::Path) -> JsonPointer {
        use serde_path_to_error::Segment;
        let mut pointer = JsonPointer::root();
        for segment in path {
            pointer = match segment {
                Segment::Seq { index } => pointer.then(&index.to_string()),
                Segment::Map { key } => pointer.then(key),
                Segment::Enum { variant } => pointer.then(variant),
                Segment::Unknown => break,
            };
        }
        pointer
    }

    /// This pointer, one token deeper.
    pub fn then(mut self, token: &str) -> JsonPointer {
        self.0.push('/');
        for c in token.chars() {
            match c {
                '~' => self.0.push_str("~0"),
                '/' => self.0.push_str("~1"),
                c => self.0.push(c),
            }
        }
        self
    }

    /// This pointer as it reads inside member `token` of an outer document
    /// (a site under a session's `site`).
    pub fn under(&self, token: &str) -> JsonPointer {
        let mut outer = JsonPointer::root().then(token);
        outer.0.push_str(&self.0);
        outer
    }

    /// Whether it names the whole document.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }

    /// The pointer as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for JsonPointer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl PartialEq<&str> for JsonPointer {
    fn eq(&self, other: &&str) -> bool {
        self.0 == *other
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use serde_json::{Value, json};

    /// The value `pointer` names in `doc`, read by serde_json's own RFC 6901
    /// reader: the oracle.
    fn resolve<'a>(doc: &'a Value, pointer: &JsonPointer) -> Option<&'a Value> {
        doc.pointer(pointer.as_str())
    }

    #[test]
    fn tokens_are_escaped_as_rfc_6901_says() {
        let p = JsonPointer::of(["scores", "a/b~c", "0"]);
        assert_eq!(p, "/scores/a~1b~0c/0");
        let doc = json!({"scores": {"a/b~c": [7]}});
        assert_eq!(resolve(&doc, &p), Some(&json!(7)));
        assert!(JsonPointer::root().is_root());
        assert_eq!(JsonPointer::of(["1"]).under("site"), "/site/1");
    }

    #[test]
    fn a_serde_fault_is_pointed_at_where_it_is() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Plan {
            start: [f64; 2],
        }
        let body = r#"{"start": [1, "x"]}"#;
        let de = &mut serde_json::Deserializer::from_str(body);
        let e = serde_path_to_error::deserialize::<_, Plan>(de).unwrap_err();
        let p = JsonPointer::at(e.path());
        assert_eq!(p, "/start/1");
        let doc: Value = serde_json::from_str(body).unwrap();
        assert_eq!(resolve(&doc, &p), Some(&json!("x")));
    }

    proptest! {
        /// Any member names and indices: the pointer built from them finds
        /// the value placed there.
        #[test]
        fn a_pointer_finds_what_its_tokens_name(
            keys in proptest::collection::vec("[a-z~/ .\\[\\]0-9]{0,6}", 1..5),
            leaf in any::<i64>(),
        ) {
            let mut doc = json!(leaf);
            for key in keys.iter().rev() {
                doc = json!({ key.as_str(): doc });
            }
            let p = JsonPointer::of(&keys);
            prop_assert_eq!(resolve(&doc, &p), Some(&json!(leaf)));
        }
    }
}
