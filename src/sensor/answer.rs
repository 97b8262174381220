//! Reading a language model's answer: the JSON object it was asked for, or the
//! first JSON found in a code fence or in prose (servers that ignore
//! `response_format`), matched to the site's obstacles by id, then by family or
//! name, case-insensitively.
//!
//! A score that is not a number is an error, not a guess. A number outside
//! [0, 1] is clamped, and listed with its raw value; when most of an answer's
//! numbers are outside [0, 1], the model answered on another scale (0 to 100,
//! say) and no number of it can be read as a danger, so the answer is an
//! error. Names that match no obstacle are returned as ignored.

use std::collections::BTreeMap;

use serde_json::Value;

use super::ObstacleBrief;

/// Scores matched to obstacles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Matched {
    /// Score in [0, 1] per obstacle id.
    pub scores: BTreeMap<String, f64>,
    /// The model's reason per obstacle id, when it gave one.
    pub reasons: BTreeMap<String, String>,
    /// Names the answer scored that match no obstacle.
    pub ignored: Vec<String>,
    /// The raw number per obstacle id whose score was outside [0, 1] and was
    /// clamped into it.
    pub clamped: BTreeMap<String, f64>,
}

/// Fields a score may sit under, in the order they are tried.
const SCORE_FIELDS: &[&str] = &["danger", "score", "risk", "value", "probability"];
/// Fields an item may name its obstacle by.
const NAME_FIELDS: &[&str] = &["id", "obstacle", "name", "family"];
/// Fields that may hold the list of items.
const LIST_FIELDS: &[&str] = &["scores", "dangers", "obstacles", "results", "items"];

/// One scored name as the answer gave it.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    name: String,
    score: Value,
    reason: Option<String>,
}

/// Reads `content` against `obstacles`; the error says what was wrong.
pub fn read(content: &str, obstacles: &[ObstacleBrief]) -> Result<Matched, String> {
    let entries = json_values(content)
        .iter()
        .map(entries)
        .find(|e| !e.is_empty())
        .ok_or_else(|| "the answer holds no JSON object of scores".to_string())?;
    let raw: Vec<f64> = entries
        .iter()
        .map(|e| number(&e.name, &e.score))
        .collect::<Result<_, _>>()?;
    on_the_unit_scale(&raw)?;
    let mut matched = Matched::default();
    let mut by_id = BTreeMap::new();
    let mut by_group = BTreeMap::new();
    for (e, &raw) in entries.iter().zip(&raw) {
        let key = e.name.trim().to_lowercase();
        let id = obstacles.iter().find(|o| o.id.to_lowercase() == key);
        let group: Vec<&ObstacleBrief> = obstacles
            .iter()
            .filter(|o| o.family.to_lowercase() == key || o.name.to_lowercase() == key)
            .collect();
        match (id, group.is_empty()) {
            (Some(o), _) => {
                by_id.insert(o.id.clone(), (raw, e.reason.clone()));
            }
            (None, false) => {
                for o in group {
                    by_group.insert(o.id.clone(), (raw, e.reason.clone()));
                }
            }
            (None, true) => matched.ignored.push(e.name.clone()),
        }
    }
    // An id beats a family or name that also covers it.
    by_group.extend(by_id);
    if by_group.is_empty() {
        return Err(format!(
            "the answer scores none of the site's obstacles (it named {})",
            matched.ignored.join(", ")
        ));
    }
    for (id, (raw, reason)) in by_group {
        if let Some(r) = reason {
            matched.reasons.insert(id.clone(), r);
        }
        let score = raw.clamp(0.0, 1.0);
        if score != raw {
            matched.clamped.insert(id.clone(), raw);
        }
        matched.scores.insert(id, score);
    }
    Ok(matched)
}

/// Refuses an answer most of whose numbers are outside [0, 1].
fn on_the_unit_scale(raw: &[f64]) -> Result<(), String> {
    let outside: Vec<f64> = raw
        .iter()
        .copied()
        .filter(|x| !(0.0..=1.0).contains(x))
        .collect();
    if outside.len() * 2 <= raw.len() {
        return Ok(());
    }
    let (low, high) = outside
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    Err(format!(
        "the model answered on another scale: {} of {} scores are outside [0, 1] \
         (from {low} to {high})",
        outside.len(),
        raw.len()
    ))
}

fn number(name: &str, v: &Value) -> Result<f64, String> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("the score of `{name}` is not a number: {v}"))
}

/// Candidate JSON values in `content`: all of it, then each code fence, then
/// each value that starts at a `{` or `[` in prose.
fn json_values(content: &str) -> Vec<Value> {
    let mut out = Vec::new();
    if let Ok(v) = serde_json::from_str::<Value>(content.trim()) {
        out.push(v);
    }
    let mut rest = content;
    while let Some(open) = rest.find("```") {
        let after = &rest[open + 3..];
        let body_start = after.find('\n').map_or(0, |n| n + 1);
        let Some(close) = after[body_start..].find("```") else {
            break;
        };
        if let Ok(v) = serde_json::from_str::<Value>(after[body_start..body_start + close].trim()) {
            out.push(v);
        }
        rest = &after[body_start + close + 3..];
    }
    for (at, _) in content.match_indices(['{', '[']).take(64) {
        let mut stream = serde_json::Deserializer::from_str(&content[at..]).into_iter::<Value>();
        if let Some(Ok(v)) = stream.next() {
            out.push(v);
        }
    }
    out
}

/// The scored names in `v`, in any of the shapes models give.
fn entries(v: &Value) -> Vec<Entry> {
    match v {
        Value::Array(items) => items.iter().filter_map(item).collect(),
        Value::Object(map) => {
            if let Some(list) = LIST_FIELDS.iter().find_map(|f| map.get(*f)) {
                let inner = entries(list);
                if !inner.is_empty() {
                    return inner;
                }
            }
            if let Some(single) = item(v) {
                return vec![single];
            }
            map.iter()
                .filter_map(|(name, value)| keyed(name, value))
                .collect()
        }
        _ => Vec::new(),
    }
}

/// `{"id": ..., "danger": ...}`.
fn item(v: &Value) -> Option<Entry> {
    let map = v.as_object()?;
    let name = NAME_FIELDS
        .iter()
        .find_map(|f| map.get(*f).and_then(Value::as_str))?;
    let score = SCORE_FIELDS.iter().find_map(|f| map.get(*f))?;
    Some(Entry {
        name: name.to_string(),
        score: score.clone(),
        reason: reason(map),
    })
}

/// `"ws-1": 0.7` or `"ws-1": {"danger": 0.7, "reason": ...}`.
fn keyed(name: &str, value: &Value) -> Option<Entry> {
    match value {
        Value::Object(map) => {
            let score = SCORE_FIELDS.iter().find_map(|f| map.get(*f))?;
            Some(Entry {
                name: name.to_string(),
                score: score.clone(),
                reason: reason(map),
            })
        }
        // Text, not a reason: a list of reasons or a note beside the scores.
        Value::Array(_) => None,
        _ if name == "reason" || name == "note" || name == "explanation" => None,
        other => Some(Entry {
            name: name.to_string(),
            score: other.clone(),
            reason: None,
        }),
    }
}

fn reason(map: &serde_json::Map<String, Value>) -> Option<String> {
    ["reason", "why", "explanation", "rationale"]
        .iter()
        .find_map(|f| map.get(*f).and_then(Value::as_str))
        .map(|s| s.chars().take(500).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::ObstacleKind;

    fn site() -> Vec<ObstacleBrief> {
        [
            ("ws-1", "Workstations"),
            ("ws-2", "Workstations"),
            ("w", "Walls"),
        ]
        .iter()
        .map(|(id, family)| ObstacleBrief {
            id: id.to_string(),
            family: family.to_string(),
            name: format!("{family} {id}"),
            kind: ObstacleKind::Solid,
            description: None,
            ifc_class: None,
            ..Default::default()
        })
        .collect()
    }

    #[test]
    fn the_asked_for_shape() {
        let m = read(
            r#"{"ws-1": {"danger": 0.9, "reason": "busy"}, "ws-2": {"danger": 0.2, "reason": "idle"}, "w": {"danger": 0.3, "reason": "static"}}"#,
            &site(),
        )
        .unwrap();
        assert_eq!(m.scores["ws-1"], 0.9);
        assert_eq!(m.reasons["ws-2"], "idle");
        assert!(m.ignored.is_empty());
    }

    #[test]
    fn fences_prose_lists_and_families() {
        let fenced = "Here you go:\n```json\n{\"WS-1\": 0.8, \"Walls\": 0.1}\n```\nStay safe.";
        let m = read(fenced, &site()).unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["w"]), (0.8, 0.1));
        assert!(!m.scores.contains_key("ws-2"), "skipped ids stay out");
        let prose = "I think {\"scores\": [{\"id\": \"ws-2\", \"score\": 1.7}, {\"id\": \"crane\", \"score\": 0.5}]} is right.";
        let m = read(prose, &site()).unwrap();
        assert_eq!(m.scores["ws-2"], 1.0, "clamped");
        assert_eq!(m.ignored, vec!["crane"]);
        // A family covers its members; an id beside it wins for its own.
        let m = read(r#"{"workstations": 0.6, "ws-1": 0.1}"#, &site()).unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["ws-2"]), (0.1, 0.6));
    }

    #[test]
    fn clamped_scores_are_listed_with_their_raw_numbers() {
        let m = read(
            r#"{"ws-1": 1.5, "walls": -2, "ws-2": 0.4, "crane": 0.5}"#,
            &site(),
        )
        .unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["w"]), (1.0, 0.0));
        // By id, and for each member of a family scored as one.
        assert_eq!(
            m.clamped,
            BTreeMap::from([("ws-1".to_string(), 1.5), ("w".to_string(), -2.0)])
        );
        let m = read(r#"{"ws-1": 1, "ws-2": 0, "w": 0.5}"#, &site()).unwrap();
        assert!(m.clamped.is_empty(), "the ends of [0, 1] are on the scale");
    }

    #[test]
    fn an_answer_mostly_off_the_unit_scale_is_refused() {
        // Half outside is still read (clamped); more than half is refused,
        // whatever names the numbers are given under.
        let half = r#"{"ws-1": 80, "ws-2": 0.2, "w": 0.1, "crane": 95}"#;
        assert_eq!(read(half, &site()).unwrap().clamped.len(), 1);
        let most = r#"{"ws-1": 80, "ws-2": 20, "w": 0.1, "crane": 0.5, "hoist": -39473}"#;
        let e = read(most, &site()).unwrap_err();
        assert!(e.contains("another scale"), "{e}");
        assert!(
            e.contains("3 of 5") && e.contains("from -39473 to 80"),
            "{e}"
        );
    }

    #[test]
    fn unreadable_answers_are_errors() {
        for bad in [
            "I cannot help with that.",
            r#"{"ws-1": "high"}"#,
            r#"{"ws-1": {"danger": null}}"#,
            r#"{"crane": 0.5}"#,
            "{}",
            r#"{"ws-1": NaN}"#,
        ] {
            assert!(read(bad, &site()).is_err(), "{bad}");
        }
    }
}
