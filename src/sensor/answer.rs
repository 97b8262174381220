//! Reading a language model's answer: the list of scores it was asked for,
//! or the first JSON found in a code fence or in prose (servers that ignore
//! `response_format`), matched to the site's obstacles by id, then by the key
//! of a group it was listed in ([`super::groups`]: the score is every
//! member's), then by family or name, case-insensitively; the more specific
//! name wins where two cover one obstacle.
//!
//! An obstacle the answer does not name gets no score: the sensor was told to
//! leave out what the prompt says nothing about, so silence is not evidence.
//! An empty list of scores is an answer (the prompt concerns nothing listed);
//! an answer with no scores at all, or naming only things the site does not
//! have, is an error. A score that is not a number is an error, not a guess.
//! A number outside [0, 1] is clamped, and listed with its raw value; when
//! most of an answer's numbers are outside [0, 1], the model answered on
//! another scale (0 to 100, say) and no number of it can be read as a
//! danger, so the answer is an error. Names that match nothing are returned
//! as ignored.

use std::collections::{BTreeMap, HashMap};

use serde_json::Value;

use super::ObstacleBrief;
use super::groups::Groups;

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

/// Reads `content` against `obstacles`, listed to the model as `groups`
/// (made from these obstacles); the error says what was wrong.
pub fn read(
    content: &str,
    obstacles: &[ObstacleBrief],
    groups: &Groups,
) -> Result<Matched, String> {
    let values = json_values(content);
    let entries = match values.iter().map(entries).find(|e| !e.is_empty()) {
        Some(entries) => entries,
        None if values.iter().any(lists_none) => return Ok(Matched::default()),
        None => return Err("the answer holds no JSON object of scores".to_string()),
    };
    let raw: Vec<f64> = entries
        .iter()
        .map(|e| number(&e.name, &e.score))
        .collect::<Result<_, _>>()?;
    on_the_unit_scale(&raw)?;
    let names = Names::of(obstacles);
    let mut matched = Matched::default();
    // Per obstacle index, by how specifically the answer named it.
    let (mut by_id, mut by_group, mut by_word) =
        (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    for (e, &raw) in entries.iter().zip(&raw) {
        let key = e.name.trim().to_lowercase();
        let scored = (raw, e.reason.clone());
        if let Some(&i) = names.ids.get(&key) {
            by_id.insert(i, scored);
        } else if let Some(g) = groups.find(&key) {
            for &i in &g.members {
                by_group.insert(i, scored.clone());
            }
        } else if let Some(covered) = names.words.get(&key) {
            for &i in covered {
                by_word.insert(i, scored.clone());
            }
        } else {
            matched.ignored.push(e.name.clone());
        }
    }
    // An id beats the group that holds it, and a group a family or name
    // that also covers its members.
    by_word.extend(by_group);
    by_word.extend(by_id);
    if by_word.is_empty() {
        return Err(format!(
            "the answer scores none of the site's obstacles (it named {})",
            matched.ignored.join(", ")
        ));
    }
    for (i, (raw, reason)) in by_word {
        let id = obstacles[i].id.clone();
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

/// The site's obstacles by the names an answer may give them, lowercased:
/// built once per answer, so matching stays linear in a site of thousands.
struct Names {
    /// Index per id; the first, where ids differ only in case.
    ids: HashMap<String, usize>,
    /// Indices per family and per name.
    words: HashMap<String, Vec<usize>>,
}

impl Names {
    fn of(obstacles: &[ObstacleBrief]) -> Names {
        let mut names = Names {
            ids: HashMap::with_capacity(obstacles.len()),
            words: HashMap::new(),
        };
        for (i, o) in obstacles.iter().enumerate() {
            names.ids.entry(o.id.to_lowercase()).or_insert(i);
            let (family, name) = (o.family.to_lowercase(), o.name.to_lowercase());
            if !name.is_empty() && name != family {
                names.words.entry(name).or_default().push(i);
            }
            if !family.is_empty() {
                names.words.entry(family).or_default().push(i);
            }
        }
        names
    }
}

/// Whether `v` is an object whose list of scores is there and empty.
fn lists_none(v: &Value) -> bool {
    LIST_FIELDS.iter().any(|f| {
        v.get(*f)
            .and_then(Value::as_array)
            .is_some_and(Vec::is_empty)
    })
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
    use crate::sensor::groups::MAX_GROUPS;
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

    /// `content` read against [`site`], listed one obstacle an entry.
    fn read_site(content: &str) -> Result<Matched, String> {
        let site = site();
        read(content, &site, &Groups::of(&site, MAX_GROUPS))
    }

    /// Thirty walls in a hall, listed as one group `g1`, beside `ws-1`.
    fn hall() -> Vec<ObstacleBrief> {
        let mut hall: Vec<ObstacleBrief> = (0..30)
            .map(|i| ObstacleBrief {
                id: format!("wall-{i}"),
                family: "Walls".into(),
                name: format!("Basic Wall {i}"),
                room: Some("Hall".into()),
                ..Default::default()
            })
            .collect();
        hall.push(site()[0].clone());
        hall
    }

    #[test]
    fn the_asked_for_shape() {
        let m = read_site(
            r#"{"scores": [{"id": "ws-1", "danger": 0.9, "reason": "busy"}, {"id": "w", "danger": 0.3, "reason": "static"}]}"#,
        )
        .unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["w"]), (0.9, 0.3));
        assert_eq!(m.reasons["ws-1"], "busy");
        assert!(!m.scores.contains_key("ws-2"), "left out, so not scored");
        assert!(m.ignored.is_empty());
    }

    #[test]
    fn a_groups_score_is_every_members_and_a_members_id_wins() {
        let site = hall();
        let groups = Groups::of(&site, MAX_GROUPS);
        assert_eq!(groups.len(), 2, "{groups:?}");
        let m = read(
            r#"{"scores": [{"id": "G1", "danger": 0.7, "reason": "in the hall"}, {"id": "wall-3", "danger": 0.1, "reason": "finished"}]}"#,
            &site,
            &groups,
        )
        .unwrap();
        assert_eq!(m.scores.len(), 30, "every wall, and not ws-1");
        assert_eq!(
            (m.scores["wall-0"], m.reasons["wall-29"].as_str()),
            (0.7, "in the hall")
        );
        assert_eq!(
            (m.scores["wall-3"], m.reasons["wall-3"].as_str()),
            (0.1, "finished")
        );
        // A group beats the family that also covers its members, and the
        // family fallback still reaches them all.
        let m = read(r#"{"walls": 0.2, "g1": 0.6}"#, &site, &groups).unwrap();
        assert!(m.scores.values().all(|&s| s == 0.6));
        let m = read(r#"{"Walls": 0.2}"#, &site, &groups).unwrap();
        assert_eq!((m.scores.len(), m.scores["wall-9"]), (30, 0.2));
        // A key the request did not list is nobody's.
        let m = read(r#"{"g1": 0.6, "g2": 0.9}"#, &site, &groups).unwrap();
        assert_eq!(m.ignored, ["g2"]);
    }

    #[test]
    fn an_empty_list_of_scores_scores_nothing() {
        let m = read_site(r#"{"scores": []}"#).unwrap();
        assert_eq!(m, Matched::default());
        let m =
            read_site("Nothing here concerns the site: ```json\n{\"scores\": []}\n```").unwrap();
        assert!(m.scores.is_empty());
    }

    #[test]
    fn the_keyed_shape() {
        let m = read_site(
            r#"{"ws-1": {"danger": 0.9, "reason": "busy"}, "ws-2": {"danger": 0.2, "reason": "idle"}, "w": {"danger": 0.3, "reason": "static"}}"#,
        )
        .unwrap();
        assert_eq!(m.scores["ws-1"], 0.9);
        assert_eq!(m.reasons["ws-2"], "idle");
        assert!(m.ignored.is_empty());
    }

    #[test]
    fn fences_prose_lists_and_families() {
        let fenced = "Here you go:\n```json\n{\"WS-1\": 0.8, \"Walls\": 0.1}\n```\nStay safe.";
        let m = read_site(fenced).unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["w"]), (0.8, 0.1));
        assert!(!m.scores.contains_key("ws-2"), "skipped ids stay out");
        let prose = "I think {\"scores\": [{\"id\": \"ws-2\", \"score\": 1.7}, {\"id\": \"crane\", \"score\": 0.5}]} is right.";
        let m = read_site(prose).unwrap();
        assert_eq!(m.scores["ws-2"], 1.0, "clamped");
        assert_eq!(m.ignored, vec!["crane"]);
        // A family covers its members; an id beside it wins for its own.
        let m = read_site(r#"{"workstations": 0.6, "ws-1": 0.1}"#).unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["ws-2"]), (0.1, 0.6));
    }

    #[test]
    fn clamped_scores_are_listed_with_their_raw_numbers() {
        let m = read_site(r#"{"ws-1": 1.5, "walls": -2, "ws-2": 0.4, "crane": 0.5}"#).unwrap();
        assert_eq!((m.scores["ws-1"], m.scores["w"]), (1.0, 0.0));
        // By id, and for each member of a family scored as one.
        assert_eq!(
            m.clamped,
            BTreeMap::from([("ws-1".to_string(), 1.5), ("w".to_string(), -2.0)])
        );
        let m = read_site(r#"{"ws-1": 1, "ws-2": 0, "w": 0.5}"#).unwrap();
        assert!(m.clamped.is_empty(), "the ends of [0, 1] are on the scale");
    }

    #[test]
    fn an_answer_mostly_off_the_unit_scale_is_refused() {
        // Half outside is still read (clamped); more than half is refused,
        // whatever names the numbers are given under.
        let half = r#"{"ws-1": 80, "ws-2": 0.2, "w": 0.1, "crane": 95}"#;
        assert_eq!(read_site(half).unwrap().clamped.len(), 1);
        let most = r#"{"ws-1": 80, "ws-2": 20, "w": 0.1, "crane": 0.5, "hoist": -39473}"#;
        let e = read_site(most).unwrap_err();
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
            r#"{"results": {}}"#,
            r#"{"scores": [{"id": "crane", "danger": 0.5}]}"#,
            r#"{"ws-1": NaN}"#,
        ] {
            assert!(read_site(bad).is_err(), "{bad}");
        }
    }
}
