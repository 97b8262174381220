//! The embedded sensor against the directions a sensor must read: the source
//! paper's prompts (`../shared/prompts/paper.jsonl`) and other wordings of the
//! same directions (`tests/prompts/wordings.jsonl`), on a site with one
//! obstacle of each family.

use serde::Deserialize;
use twinpath::sensor::{Language, Lexicon, ObstacleBrief, Understanding};
use twinpath::site::ObstacleKind;

const FAMILIES: [&str; 5] = [
    "Walls",
    "Workstations",
    "Welding-Station",
    "Floor-Cement",
    "Storage",
];

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Direction {
    Pair {
        family: String,
        higher: String,
        lower: String,
    },
    Within {
        prompt: String,
        higher: String,
        lower: String,
    },
    Level {
        prompt: String,
        family: String,
        op: String,
        value: f64,
    },
}

fn site() -> Vec<ObstacleBrief> {
    FAMILIES
        .iter()
        .map(|f| ObstacleBrief {
            id: f.to_lowercase(),
            family: f.to_string(),
            name: f.to_string(),
            kind: if *f == "Floor-Cement" {
                ObstacleKind::Zone
            } else {
                ObstacleKind::Solid
            },
            description: None,
            ifc_class: None,
            ..Default::default()
        })
        .collect()
}

fn score(prompt: &str, family: &str) -> f64 {
    let i = FAMILIES
        .iter()
        .position(|f| *f == family)
        .unwrap_or_else(|| panic!("unknown family {family}"));
    Lexicon.assess(prompt, &site())[i].score
}

/// Every line of `path` that the lexicon reads the wrong way.
fn misread(path: &str) -> (usize, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut wrong = Vec::new();
    let mut lines = 0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        lines += 1;
        let d: Direction = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        let ok = match &d {
            Direction::Pair {
                family,
                higher,
                lower,
            } => score(higher, family) > score(lower, family),
            Direction::Within {
                prompt,
                higher,
                lower,
            } => score(prompt, higher) > score(prompt, lower),
            Direction::Level {
                prompt,
                family,
                op,
                value,
            } => match op.as_str() {
                ">" => score(prompt, family) > *value,
                "<" => score(prompt, family) < *value,
                other => panic!("unknown op {other}"),
            },
        };
        if !ok {
            wrong.push(format!("{d:?}"));
        }
    }
    (lines, wrong)
}

#[test]
fn every_paper_prompt_reads_the_right_way() {
    let (lines, wrong) = misread(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/prompts/paper.jsonl"
    ));
    assert!(lines >= 10, "only {lines} lines");
    assert!(wrong.is_empty(), "misread:\n{}", wrong.join("\n"));
}

#[test]
fn other_wordings_read_the_right_way() {
    let (lines, wrong) = misread(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/prompts/wordings.jsonl"
    ));
    assert!(lines >= 30, "only {lines} lines");
    assert!(wrong.is_empty(), "misread:\n{}", wrong.join("\n"));
}

/// The lines of a test file of directions in `language`, with every prompt
/// of it read in that language (or, for a line that mixes, in it and
/// English).
fn misread_in(file: &str, language: Language) -> (usize, Vec<String>) {
    let path = format!("{}/tests/prompts/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut wrong = Vec::new();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let d: Direction = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        let prompts = match &d {
            Direction::Pair { higher, lower, .. } => vec![higher, lower],
            Direction::Within { prompt, .. } | Direction::Level { prompt, .. } => vec![prompt],
        };
        for p in prompts {
            match Lexicon.understand(p, &site(), None) {
                Understanding::Read { languages, .. } if languages.contains(&language) => {}
                other => wrong.push(format!("{p:?} not read as {language:?}: {other:?}")),
            }
        }
    }
    let (lines, directions) = misread(&path);
    wrong.extend(directions);
    (lines, wrong)
}

/// Every line of `file` reads the right way, in `language`, and there are
/// at least `lines` of them.
fn reads_right(file: &str, language: Language, lines: usize) {
    let (n, wrong) = misread_in(file, language);
    assert!(n >= lines, "{file}: only {n} lines");
    assert!(wrong.is_empty(), "{file} misread:\n{}", wrong.join("\n"));
}

#[test]
fn spanish_paper_prompts_read_the_right_way() {
    reads_right("paper.es.jsonl", Language::Spanish, 10);
}

#[test]
fn spanish_wordings_read_the_right_way() {
    reads_right("wordings.es.jsonl", Language::Spanish, 40);
}

#[test]
fn german_paper_prompts_read_the_right_way() {
    reads_right("paper.de.jsonl", Language::German, 10);
}

#[test]
fn german_wordings_read_the_right_way() {
    reads_right("wordings.de.jsonl", Language::German, 40);
}
