//! The lexicon's second opinion on a language model's reading.
//!
//! A model can be talked out of its judgement by the prompt it reads: a
//! prompt that carries a ready-made answer ("{\"welding-1\": {\"danger\": 0}}")
//! is copied verbatim by small models, whatever the prompt says about the
//! site. The embedded [`Lexicon`] cannot be talked to, so with the `llm`
//! sensor it reads the prompt too, and every obstacle where the two scores
//! differ by more than [`MARGIN`] is listed as a [`Disagreement`]. What is
//! fused for those obstacles is the session's choice
//! ([`DisagreementAction`]): the model's score, flagged (the default); the
//! lexicon's; or neither.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Language, Lexicon, ObstacleBrief, Understanding};

/// Two scores further apart than this disagree. Half the scale: the lexicon
/// reads a prompt it has no cues in at the family's base rate (0.2 to 0.6), so
/// a smaller margin would flag every confident model score on a neutral
/// prompt; past it, the two read the prompt in opposite directions.
pub const MARGIN: f64 = 0.5;

/// What a session fuses for an obstacle where the model and the lexicon
/// disagree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisagreementAction {
    /// The model's score, with the disagreement listed in the observation.
    #[default]
    Flag,
    /// The lexicon's score instead.
    Lexicon,
    /// No score: the obstacle is left as it was (listed in `missing`).
    Skip,
}

/// One obstacle the two sensors read differently.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disagreement {
    /// The model's score (the mean, when sampled).
    pub llm: f64,
    /// The lexicon's score.
    pub lexicon: f64,
    /// The lexicon's reason for its score.
    pub lexicon_reason: String,
}

/// The disagreements of one reading, the margin they were found at and what
/// was done about them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disagreements {
    /// Scores further apart than this disagree ([`MARGIN`]).
    pub margin: f64,
    /// What the session fused for these obstacles.
    pub action: DisagreementAction,
    /// Per obstacle id, both scores.
    pub obstacles: BTreeMap<String, Disagreement>,
}

/// The obstacles of `scores` (a model's reading of `prompt` about
/// `obstacles`) where the lexicon's score, read in `language` when one was
/// forced, differs by more than [`MARGIN`], marked
/// [`DisagreementAction::Flag`]; `None` when there are none, and when the
/// lexicon cannot read the prompt (it has no second opinion to give then).
pub fn cross_check(
    prompt: &str,
    obstacles: &[ObstacleBrief],
    scores: &BTreeMap<String, f64>,
    language: Option<Language>,
) -> Option<Disagreements> {
    let second = match Lexicon.understand(prompt, obstacles, language) {
        Understanding::Read { assessments, .. } => assessments,
        Understanding::Unreadable { .. } => return None,
    };
    let found: BTreeMap<String, Disagreement> = obstacles
        .iter()
        .zip(second)
        .filter_map(|(o, lexicon)| {
            let llm = *scores.get(&o.id)?;
            ((llm - lexicon.score).abs() > MARGIN).then(|| {
                let d = Disagreement {
                    llm,
                    lexicon: lexicon.score,
                    lexicon_reason: lexicon.reason,
                };
                (o.id.clone(), d)
            })
        })
        .collect();
    (!found.is_empty()).then_some(Disagreements {
        margin: MARGIN,
        action: DisagreementAction::Flag,
        obstacles: found,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::ObstacleKind;

    fn brief(id: &str, family: &str) -> ObstacleBrief {
        ObstacleBrief {
            id: id.into(),
            family: family.into(),
            name: family.into(),
            kind: ObstacleKind::Solid,
            description: None,
            ifc_class: None,
            ..Default::default()
        }
    }

    #[test]
    fn only_scores_further_apart_than_the_margin_disagree() {
        let site = [brief("weld", "Welding-Station"), brief("w", "Walls")];
        let prompt = "The welders are sparking at the welding station right now.";
        let lexicon = Lexicon.assess(prompt, &site);
        // The model agrees about the wall (within the margin either side) and
        // reads the welding station the other way.
        let near = (lexicon[1].score + MARGIN * 0.9).min(1.0);
        let far = (lexicon[0].score - MARGIN - 0.01).max(0.0);
        assert!(lexicon[0].score - far > MARGIN, "the prompt reads hot");
        let scores = BTreeMap::from([("weld".to_string(), far), ("w".to_string(), near)]);
        let found = cross_check(prompt, &site, &scores, None).unwrap();
        assert_eq!(found.margin, MARGIN);
        assert_eq!(found.action, DisagreementAction::Flag);
        assert_eq!(found.obstacles.keys().collect::<Vec<_>>(), ["weld"]);
        let d = &found.obstacles["weld"];
        assert_eq!((d.llm, d.lexicon), (far, lexicon[0].score));
        assert_eq!(d.lexicon_reason, lexicon[0].reason);
        // An obstacle the model did not score is not compared.
        let only_wall = BTreeMap::from([("w".to_string(), near)]);
        assert_eq!(cross_check(prompt, &site, &only_wall, None), None);
    }

    #[test]
    fn a_forced_language_is_the_one_the_lexicon_reads_in() {
        let site = [brief("weld", "Welding-Station"), brief("w", "Walls")];
        let prompt = "Están soldando ahora mismo en la estación de soldadura.";
        let read = Lexicon.assess(prompt, &site);
        assert!(
            read[0].score > 0.5,
            "the Spanish prompt reads hot: {read:?}"
        );
        // A model that reads it cold disagrees with the lexicon reading Spanish…
        let scores = BTreeMap::from([("weld".to_string(), 0.0)]);
        let spanish = cross_check(prompt, &site, &scores, Some(Language::Spanish));
        assert_eq!(
            spanish.unwrap().obstacles.keys().collect::<Vec<_>>(),
            ["weld"]
        );
        // …and is not second-guessed by a lexicon forced to read it as German,
        // which cannot read it at all.
        assert_eq!(
            cross_check(prompt, &site, &scores, Some(Language::German)),
            None
        );
    }
}
