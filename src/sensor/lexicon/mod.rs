//! The embedded danger sensor: a deterministic reader of site prompts in
//! English, Spanish and German that needs no model, no network and no files,
//! so the service works out of the box.
//!
//! It finds the language of the prompt, and of each clause when a prompt mixes
//! them (`detect.rs`), and reads clause by clause with that language's tables
//! (`english.rs`, `spanish.rs`, `german.rs`). In each clause it finds what the
//! clause is about (obstacles named by family, name, id or a synonym, or the
//! whole site), the cues it gives (activity and hazard against calm and
//! completion, with negation flipping the cue it governs, degree words scaling
//! it, and tense and hedges weakening it), and for materials that cure, how
//! long ago they were placed. A clause with no subject of its own continues the
//! one before; an `except` clause says the opposite of it. Each obstacle's
//! score starts from its family's base rate (what a site says of a welding
//! station before anyone speaks) and moves toward 1 or 0 with `tanh` of the
//! evidence, so no single word is certainty. Words within a typo of a known
//! word are read as it; accents are optional; German compounds read as their
//! known parts. A prompt in no language it reads gets no score at all.
//!
//! # Layers
//!
//! Each file imports (its `use super::…` lines) only files listed before it
//! here, so no import goes in a circle; no file of the lexicon imports this
//! one, whose public items the sensor's `mod.rs` re-exports. From outside the
//! lexicon, only this file and `profile.rs` import anything of the sensor's
//! (the [`ObstacleBrief`] read, and here the [`DangerSensor`] implemented).
//!
//! 1. `meaning.rs`: what a wording means ([`Concept`](meaning::Concept),
//!    [`Meaning`](meaning::Meaning), the meanings every language shares).
//!    Imports nothing of the lexicon.
//! 1. `classes.rs`: what an IFC class says an element is. Imports `meaning`.
//! 2. `table.rs`: the shape of one language's tables
//!    ([`LanguageTable`](table::LanguageTable)) and the time units they use.
//!    Imports `meaning`.
//! 3. `english.rs`, `spanish.rs`, `german.rs`: each fills a
//!    [`LanguageTable`](table::LanguageTable). Import `meaning`, `table`.
//! 4. `languages.rs`: [`Language`], and the one table that registers every
//!    language ([`Language::table`]): where a language is added. Imports
//!    `table`, `english`, `spanish`, `german`.
//! 5. `text.rs`: words, numbers and punctuation, grouped into clauses.
//!    Imports `table`.
//! 6. `time.rs`: a language's time words folded, and the age a clause
//!    states. Imports `table`, `text` (its tests, `languages` too).
//! 7. `vocabulary.rs`: each language's vocabulary, built from its table, and
//!    typo correction. Imports `languages`, `meaning`, `table`, `text`,
//!    `time`.
//! 8. `clauses.rs`: a prompt into clauses at the language's joins. Imports
//!    `languages`, `text`, `vocabulary`.
//! 9. `forms.rs`: inflections and compounds of listed words. Imports
//!    `meaning`, `table`, `vocabulary` (its tests, `languages` too).
//! 10. `detect.rs`: the language of a prompt and of each clause. Imports
//!     `clauses`, `forms`, `languages`, `text`, `vocabulary`.
//! 11. `profile.rs`: what the lexicon knows of an obstacle and a site, and
//!     how a score moves ([`shift`](profile::shift)). Imports `classes`,
//!     `clauses`, `detect`, `forms`, `languages`, `meaning`, `text`,
//!     `vocabulary`.
//! 12. `evidence.rs`: what was said of an obstacle, scored
//!     ([`Assessment`]). Imports `languages`, `profile`.
//! 13. `read.rs`: what one clause says. Imports `evidence`, `languages`,
//!     `meaning`, `profile`, `text`, `time`, `vocabulary`.
//! 14. This file: [`Lexicon`], reading a prompt clause by clause. Imports
//!     `detect`, `evidence`, `languages`, `profile`, `read`, `text`.
//!
//! Unit tests follow the same order: a file's tests import only what the
//! file may. `tests.rs` holds the tests of the whole sensor.

mod classes;
mod clauses;
mod detect;
mod english;
mod evidence;
mod forms;
mod german;
mod languages;
mod meaning;
mod profile;
mod read;
mod spanish;
mod table;
mod text;
mod time;
mod vocabulary;

pub use evidence::Assessment;
pub use languages::Language;

use std::collections::BTreeSet;

use self::evidence::Evidence;
use self::profile::Site;
use self::read::{ClauseCue, ClauseReading};
use self::text::Join;
use super::{DangerSensor, ObstacleBrief, SensorFuture, SensorReading};

/// The embedded sensor: reads prompts in the languages of [`Language::ALL`]
/// with no model, network or files. Deterministic: a prompt and a site always
/// read the same.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lexicon;

/// What the lexicon made of a prompt.
#[derive(Debug, Clone, PartialEq)]
pub enum Understanding {
    /// The prompt was read, in one language or clause by clause in several.
    Read {
        /// The languages its clauses were read in, first read first (the
        /// prompt's language alone when it has no words).
        languages: Vec<Language>,
        /// One per obstacle, in their order.
        assessments: Vec<Assessment>,
        /// Clauses in no language the lexicon reads, as written: skipped.
        skipped: Vec<String>,
    },
    /// In no language the lexicon reads (or, when a language was forced, not
    /// in that one): nothing is scored.
    Unreadable {
        /// The language it was told to read the prompt in, if any.
        forced: Option<Language>,
    },
}

impl Lexicon {
    /// Scores every obstacle of `obstacles` under `prompt`, in their order,
    /// in the language detected; empty when the prompt is in no language the
    /// lexicon reads.
    pub fn assess(&self, prompt: &str, obstacles: &[ObstacleBrief]) -> Vec<Assessment> {
        match self.understand(prompt, obstacles, None) {
            Understanding::Read { assessments, .. } => assessments,
            Understanding::Unreadable { .. } => Vec::new(),
        }
    }

    /// Each obstacle's base rate: the danger its kind has before anyone
    /// speaks, in their order.
    pub fn base_rates(&self, obstacles: &[ObstacleBrief]) -> Vec<f64> {
        Site::of(obstacles)
            .profiles
            .iter()
            .map(|p| p.base)
            .collect()
    }

    /// Reads `prompt` about `obstacles`: in `language` when given (every
    /// clause), else in the language detected for each clause.
    pub fn understand(
        &self,
        prompt: &str,
        obstacles: &[ObstacleBrief],
        language: Option<Language>,
    ) -> Understanding {
        let site = Site::of(obstacles);
        let profiles = &site.profiles;
        let known_by = |w: &str| site.known_by(w);
        let detected = match detect::clauses(prompt, language, &known_by) {
            Ok(d) => d,
            Err(u) => return Understanding::Unreadable { forced: u.forced },
        };
        let mut evidence: Vec<Evidence> = vec![Evidence::default(); obstacles.len()];
        let mut previous: Option<ClauseReading> = None;
        let mut carried: BTreeSet<usize> = BTreeSet::new();
        let mut languages: Vec<Language> = Vec::new();
        for (clause, language) in &detected.clauses {
            if !languages.contains(language) {
                languages.push(*language);
            }
            let mut read = ClauseReading::of(clause, *language, &site);
            if clause.join == Join::Exception
                && read.cues.is_empty()
                && let Some(prev) = &previous
            {
                read.cues = prev.cues.iter().map(ClauseCue::opposite).collect();
            }
            if read.cues.is_empty() && read.fallback.is_empty() && read.age.is_none() {
                // A list of subjects whose verb comes in the next clause.
                carried.extend(read.targets.iter().copied());
                continue;
            }
            if read.targets.is_empty() && !read.site && !read.foreign {
                if !carried.is_empty() {
                    read.targets = std::mem::take(&mut carried);
                } else if clause.join != Join::Start
                    && let Some(prev) = &previous
                {
                    read.targets = prev.targets.clone();
                    read.site = prev.site;
                    read.foreign = prev.foreign;
                } else {
                    read.site = true;
                }
            }
            carried.clear();
            read.record(profiles, &mut evidence);
            previous = Some(read);
        }
        if languages.is_empty() {
            languages.push(detected.language);
        }
        let assessments = profiles
            .iter()
            .zip(&evidence)
            .map(|(p, e)| e.assess(p, &languages))
            .collect();
        Understanding::Read {
            languages,
            assessments,
            skipped: detected.skipped,
        }
    }
}

impl DangerSensor for Lexicon {
    fn kind(&self) -> super::SensorKind {
        super::SensorKind::Lexicon
    }

    fn read_in<'a>(
        &'a self,
        prompt: &'a str,
        obstacles: &'a [ObstacleBrief],
        samples: u32,
        language: Option<Language>,
    ) -> SensorFuture<'a> {
        let reading = match self.understand(prompt, obstacles, language) {
            Understanding::Read {
                assessments,
                skipped,
                ..
            } => read_reading(obstacles, assessments, &skipped, samples),
            Understanding::Unreadable { forced } => unread_reading(obstacles, forced),
        };
        Box::pin(std::future::ready(Ok(reading)))
    }
}

/// The reading of a prompt read: a score for each obstacle it concerns, the
/// base rate of each it does not (fused only when a session asks for every
/// obstacle to be scored), and a reason for every one.
fn read_reading(
    obstacles: &[ObstacleBrief],
    assessed: Vec<Assessment>,
    skipped: &[String],
    samples: u32,
) -> SensorReading {
    let mut reading = SensorReading::default();
    for (o, a) in obstacles.iter().zip(assessed) {
        let scores = if a.concerned {
            &mut reading.scores
        } else {
            &mut reading.unmentioned
        };
        scores.insert(o.id.clone(), a.score);
        reading.reasons.insert(o.id.clone(), a.reason);
    }
    let mut notes = Vec::new();
    if !skipped.is_empty() {
        let quoted: Vec<String> = skipped.iter().map(|s| format!("\"{s}\"")).collect();
        notes.push(format!(
            "skipped, in no language the lexicon reads: {}",
            quoted.join(", ")
        ));
    }
    if samples > 1 {
        // Deterministic: every repeat reads the same.
        reading.score_sd = Some(obstacles.iter().map(|o| (o.id.clone(), 0.0)).collect());
        notes.push(format!(
            "the lexicon is deterministic: {samples} samples read the same"
        ));
    }
    reading.note = (!notes.is_empty()).then(|| notes.join("; "));
    reading
}

/// The reading of a prompt not read: no score, every obstacle's reason and the
/// note saying why, so every obstacle is `missing` and no belief moves.
fn unread_reading(obstacles: &[ObstacleBrief], forced: Option<Language>) -> SensorReading {
    let why = match forced {
        Some(l) => format!(
            "not read: the prompt does not read as {} (the language asked for); no score given",
            l.name()
        ),
        None => {
            let names: Vec<&str> = Language::ALL.iter().map(|l| l.name()).collect();
            format!(
                "not read: the prompt is in none of the languages the lexicon reads ({}); no score given",
                names.join(", ")
            )
        }
    };
    SensorReading {
        reasons: obstacles
            .iter()
            .map(|o| (o.id.clone(), why.clone()))
            .collect(),
        note: Some(why),
        ..SensorReading::default()
    }
}

#[cfg(test)]
mod tests;
