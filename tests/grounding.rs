//! Words land on what they name, on real BIM: the embedded sensor against
//! prompts about the elements and rooms of real IFC exports (the shared
//! FZK-Haus, duplex and BSI wall files, read in place), in English, Spanish
//! and German (`tests/prompts/bim*.jsonl`); and, through the HTTP service,
//! that a prompt moves only what it concerns and that rooms imported as
//! zones leave every plan as it was until evidence raises one.
//!
//! Each suite line names a prompt, what it must move (`raises` or `lowers`)
//! and what it must not concern (`not`): an IFC class by prefix
//! (`IfcStair` covers `IfcStairFlight`), `room:NAME` for the zone of a room
//! whose name holds NAME, or `name:NAME` for elements whose name holds it.
//! Every obstacle a `raises` target covers must be concerned and score above
//! the prior's mean (so its belief rises), every one a `lowers` target covers
//! below it, and no obstacle a `not` target covers may be concerned.

mod common;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use common::{OBSERVATIONS, OBSTACLES, PLANS, PROMPTS, Server, route};
use reqwest::StatusCode;
use serde::Deserialize;
use serde_json::{Value, json};
use twinpath::formats::{self, ImportOptions};
use twinpath::sensor::{Language, Lexicon, ObstacleBrief, Understanding};
use twinpath::site::Site;

/// The shared IFC files the suites speak of.
const FILES: [&str; 3] = [
    "AC20-FZK-Haus",
    "duplex_A_20110907",
    "bsi-wall-standard-case",
];

fn ifc_path(stem: &str) -> String {
    format!("{}/../shared/ifc/{stem}.ifc", env!("CARGO_MANIFEST_DIR"))
}

fn ifc_bytes(stem: &str) -> Vec<u8> {
    let path = ifc_path(stem);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The site a shared file imports as, with its rooms (the default).
fn site(stem: &str) -> &'static Site {
    static SITES: OnceLock<BTreeMap<&'static str, Site>> = OnceLock::new();
    let sites = SITES.get_or_init(|| {
        FILES
            .iter()
            .map(|stem| {
                let bytes = ifc_bytes(stem);
                let name = format!("{stem}.ifc");
                let options = ImportOptions::default();
                let import = formats::detect(None, Some(&name), &bytes)
                    .and_then(|f| formats::import(f, &bytes, &options))
                    .and_then(|i| i.build())
                    .unwrap_or_else(|e| panic!("{stem}: {e}"));
                (*stem, import.0)
            })
            .collect()
    });
    &sites[stem]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    file: String,
    prompt: String,
    raises: Option<String>,
    lowers: Option<String>,
    not: Option<String>,
}

/// Whether obstacle `o` is what `target` names.
fn covers(target: &str, o: &ObstacleBrief) -> bool {
    let holds = |field: &str, part: &str| field.to_lowercase().contains(&part.to_lowercase());
    if let Some(room) = target.strip_prefix("room:") {
        o.ifc_class.as_deref() == Some("IfcSpace") && holds(&o.name, room)
    } else if let Some(name) = target.strip_prefix("name:") {
        holds(&o.name, name)
    } else {
        o.ifc_class
            .as_deref()
            .is_some_and(|c| c.starts_with(target))
    }
}

/// How many lines `file` has and how many of them the lexicon misreads, in
/// `language`, with why.
fn misread(file: &str, language: Language) -> (usize, usize, Vec<String>) {
    let path = format!("{}/tests/prompts/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = 0;
    let mut wrong = Vec::new();
    let mut wrong_lines = 0;
    for raw in text.lines().filter(|l| !l.trim().is_empty()) {
        lines += 1;
        let line: Line = serde_json::from_str(raw).unwrap_or_else(|e| panic!("{raw}: {e}"));
        let briefs = ObstacleBrief::all(site(&line.file));
        let Understanding::Read { assessments, .. } =
            Lexicon.understand(&line.prompt, &briefs, Some(language))
        else {
            wrong.push(format!("{raw}: not read"));
            continue;
        };
        let read: Vec<_> = briefs.iter().zip(&assessments).collect();
        let before = wrong.len();
        let mut fail = |why: String| wrong.push(format!("{}: {why}", line.prompt));
        for (target, up) in [(&line.raises, true), (&line.lowers, false)] {
            let Some(target) = target else { continue };
            let covered: Vec<_> = read.iter().filter(|(o, _)| covers(target, o)).collect();
            if covered.is_empty() {
                fail(format!("`{target}` covers nothing in {}", line.file));
            }
            for (o, a) in covered {
                let moved = if up { a.score > 0.5 } else { a.score < 0.5 };
                if !a.concerned || !moved {
                    fail(format!(
                        "{} {}: {:.2} ({})",
                        o.name, o.id, a.score, a.reason
                    ));
                }
            }
        }
        if let Some(target) = &line.not {
            for (o, a) in read.iter().filter(|(o, _)| covers(target, o)) {
                if a.concerned {
                    fail(format!("{} must not be concerned: {}", o.name, a.reason));
                }
            }
        }
        wrong_lines += usize::from(wrong.len() > before);
    }
    (lines, wrong_lines, wrong)
}

fn grounds(file: &str, language: Language, at_least: usize) {
    let (lines, wrong_lines, wrong) = misread(file, language);
    assert!(lines >= at_least, "{file}: {lines} lines");
    println!(
        "grounding, {}: {}/{lines} lines right",
        language.name(),
        lines - wrong_lines
    );
    assert!(wrong.is_empty(), "{file}:\n{}", wrong.join("\n"));
}

#[test]
fn english_prompts_land_on_the_elements_and_rooms_they_name() {
    grounds("bim.jsonl", Language::English, 30);
}

#[test]
fn spanish_prompts_land_on_the_elements_and_rooms_they_name() {
    grounds("bim.es.jsonl", Language::Spanish, 20);
}

#[test]
fn german_prompts_land_on_the_elements_and_rooms_they_name() {
    grounds("bim.de.jsonl", Language::German, 20);
}

#[test]
fn a_window_word_never_lands_on_a_stair_and_reasons_name_the_field() {
    let briefs = ObstacleBrief::all(site("AC20-FZK-Haus"));
    let assessed = Lexicon.assess("The windows are being cleaned.", &briefs);
    for (o, a) in briefs.iter().zip(&assessed) {
        let window = o.ifc_class.as_deref() == Some("IfcWindow");
        assert_eq!(a.concerned, window, "{}: {}", o.name, a.reason);
        if window {
            assert!(
                a.reason.contains("named by \"windows\" (class)"),
                "{}",
                a.reason
            );
        }
    }
    // The German element name still works, and says it matched the name.
    let assessed = Lexicon.assess("The Wendeltreppe is busy.", &briefs);
    let (stair, a) = briefs
        .iter()
        .zip(&assessed)
        .find(|(o, _)| o.name == "Wendeltreppe")
        .unwrap();
    assert!(a.score > 0.8 && a.concerned, "{}: {}", stair.name, a.reason);
    assert!(a.reason.contains("(name)"), "{}", a.reason);
}

// Through the service.

/// A server and a session holding the shared file `stem` (with `query` on
/// the upload), in `settings`.
async fn session_on(s: &Server, stem: &str, query: &str, settings: Value) -> String {
    let id = s.create(json!({"settings": settings})).await;
    let path = format!("{}{query}", route(&id, "/site"));
    let (status, body) = s
        .put_raw(common::SITE, &path, "model/ifc", ifc_bytes(stem))
        .await;
    assert_eq!(status, StatusCode::OK, "{stem}: {body}");
    id
}

/// One obstacle's belief as the service lists it.
#[derive(Debug, Clone, PartialEq)]
struct Listed {
    alpha: f64,
    beta: f64,
    class: String,
    name: String,
}

impl Listed {
    fn mean(&self) -> f64 {
        self.alpha / (self.alpha + self.beta)
    }
}

/// Every obstacle of session `id`, by id.
async fn beliefs(s: &Server, id: &str) -> BTreeMap<String, Listed> {
    let (status, body) = s.get(OBSTACLES, &route(id, "/obstacles")).await;
    assert_eq!(status, StatusCode::OK);
    let text = |v: &Value| v.as_str().unwrap_or("").to_string();
    body["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let listed = Listed {
                alpha: o["alpha"].as_f64().unwrap(),
                beta: o["beta"].as_f64().unwrap(),
                class: text(&o["ifc_class"]),
                name: text(&o["name"]),
            };
            (text(&o["id"]), listed)
        })
        .collect()
}

async fn prompt(s: &Server, id: &str, text: &str) -> Value {
    let (status, body) = s
        .post(PROMPTS, &route(id, "/prompts"), json!({"text": text}))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body
}

#[tokio::test]
async fn the_stairs_are_busy_raises_the_stair_and_moves_nothing_else_on_each_file() {
    let s = Server::start().await;
    for stem in FILES {
        let id = session_on(&s, stem, "", json!({})).await;
        let before = beliefs(&s, &id).await;
        let seen = prompt(&s, &id, "The stairs are busy.").await;
        let after = beliefs(&s, &id).await;
        let missing = seen["missing"].as_array().unwrap();
        let mut raised = 0;
        for (oid, was) in &before {
            let now = &after[oid];
            if was.class.starts_with("IfcStair") {
                assert!(
                    now.mean() > was.mean(),
                    "{stem}: the stair {oid} did not rise"
                );
                raised += 1;
            } else if !was.name.to_lowercase().contains("stair") {
                // Only the stair, and what is named as part of it (the
                // duplex's stringers, its room called "Stair"), may move.
                assert_eq!(was, now, "{stem}: {} {oid} moved", was.class);
                assert!(missing.contains(&json!(oid)), "{stem}: {oid} not missing");
            }
        }
        assert_eq!(raised > 0, stem != "bsi-wall-standard-case", "{stem}");
    }
}

#[tokio::test]
async fn a_prompt_about_windows_leaves_every_wall_as_it_was() {
    let s = Server::start().await;
    for stem in ["AC20-FZK-Haus", "duplex_A_20110907"] {
        let id = session_on(&s, stem, "", json!({})).await;
        let before = beliefs(&s, &id).await;
        for _ in 0..10 {
            prompt(&s, &id, "The windows are busy.").await;
        }
        let after = beliefs(&s, &id).await;
        let mut walls = 0;
        for (oid, was) in &before {
            let now = &after[oid];
            if was.class.starts_with("IfcWall") {
                walls += 1;
                assert_eq!(was, now, "{stem}: wall {oid} moved");
            } else if was.class == "IfcWindow" {
                assert!(now.alpha > was.alpha, "{stem}: window {oid} did not rise");
            }
        }
        assert!(walls > 0, "{stem}");
    }
}

#[tokio::test]
async fn base_rate_keeps_the_papers_reading_of_every_obstacle() {
    let s = Server::start().await;
    let id = session_on(&s, "AC20-FZK-Haus", "", json!({"unmentioned": "base_rate"})).await;
    let seen = prompt(&s, &id, "The windows are busy.").await;
    assert_eq!(seen["missing"], json!([]), "every obstacle is scored");
    let after = beliefs(&s, &id).await;
    let wall = after
        .values()
        .find(|o| o.class.starts_with("IfcWall"))
        .unwrap();
    assert!(
        wall.alpha + wall.beta > 2.0,
        "the wall's base rate was fused: {wall:?}"
    );
}

/// The path and cost of a plan from `start` to `goal` in session `id`.
async fn plan(s: &Server, id: &str, start: [f64; 2], goal: [f64; 2]) -> (Value, f64) {
    let (status, body) = s
        .post(
            PLANS,
            &route(id, "/plans"),
            json!({"start": start, "goal": goal}),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{body}");
    (
        body["path"].clone(),
        body["metrics"]["cost"].as_f64().unwrap(),
    )
}

#[tokio::test]
async fn rooms_change_no_plan_until_one_is_raised() {
    let s = Server::start().await;
    let with = session_on(&s, "AC20-FZK-Haus", "", json!({})).await;
    let without = session_on(&s, "AC20-FZK-Haus", "?spaces=false", json!({})).await;
    let rooms: Vec<String> = beliefs(&s, &with)
        .await
        .into_iter()
        .filter(|(_, o)| o.class == "IfcSpace")
        .map(|(id, _)| id)
        .collect();
    assert!(rooms.len() >= 5, "{rooms:?}");
    assert!(
        beliefs(&s, &without)
            .await
            .values()
            .all(|o| o.class != "IfcSpace")
    );
    // Kitchen to living room, office to bedroom through the hall, kitchen
    // to hall.
    let pairs = [
        ([1.5, 1.5], [10.0, 2.0]),
        ([2.0, 8.0], [10.0, 8.0]),
        ([1.5, 2.5], [6.0, 5.0]),
    ];
    for (start, goal) in pairs {
        assert_eq!(
            plan(&s, &with, start, goal).await,
            plan(&s, &without, start, goal).await,
            "{start:?} → {goal:?}"
        );
    }
    // The same prompt about a wall moves both the same way.
    for id in [&with, &without] {
        prompt(&s, id, "The walls are being drilled.").await;
    }
    for (start, goal) in pairs {
        assert_eq!(
            plan(&s, &with, start, goal).await,
            plan(&s, &without, start, goal).await
        );
    }
    // A busy kitchen adds cost in and near it: some plan now differs.
    for _ in 0..3 {
        prompt(&s, &with, "The kitchen is very busy.").await;
    }
    let mut changed = 0;
    for (start, goal) in pairs {
        if plan(&s, &with, start, goal).await != plan(&s, &without, start, goal).await {
            changed += 1;
        }
    }
    assert!(changed > 0, "a raised room changed no plan");
    let (status, body) = s.get(OBSERVATIONS, &route(&with, "/observations")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(body.to_string().contains("kitchen"), "{body}");
}
