//! Danger sensors: read a site prompt and the obstacles, return a danger score
//! in [0, 1] per obstacle (`docs/method.md`, "The language model as a sensor": the model is a sensor, never the
//! planner). The service fuses what a sensor returns; a sensor knows nothing of
//! HTTP routing or of beliefs.
//!
//! Two sensors sit behind [`DangerSensor`]: the embedded [`Lexicon`], a
//! deterministic reader that needs nothing, and [`llm::Llm`], any
//! OpenAI-compatible Chat Completions endpoint, which lists the site as
//! [`groups`] of alike obstacles and reads its answer with [`answer`].

pub mod answer;
pub mod cross_check;
pub mod groups;
mod lexicon;
pub mod llm;

pub use cross_check::{Disagreement, DisagreementAction, Disagreements};
pub use lexicon::{Assessment, Language, Lexicon, Understanding};

use std::collections::BTreeMap;
use std::future::Future;
use std::pin::Pin;

/// A danger sensor a request or the server's settings may name.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// The embedded, offline sensor.
    Lexicon,
    /// An OpenAI-compatible language model.
    Llm,
}

impl SensorKind {
    /// The name observations, metrics and errors record it by.
    pub const fn as_str(self) -> &'static str {
        match self {
            SensorKind::Lexicon => "lexicon",
            SensorKind::Llm => "llm",
        }
    }
}

/// What a session fuses for the obstacles a prompt does not concern.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unmentioned {
    /// Nothing: they are `missing`, and their beliefs do not move. Silence
    /// is not evidence.
    #[default]
    Skip,
    /// Their base rate, at the reading's trust, as the source paper scores
    /// every obstacle of every prompt.
    BaseRate,
}

/// Who gave an observation's scores: a client posting them directly, or a
/// sensor reading a prompt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReadBy {
    /// Scores posted directly.
    Direct,
    /// The embedded sensor.
    Lexicon,
    /// The language-model sensor.
    Llm,
}

impl From<SensorKind> for ReadBy {
    fn from(kind: SensorKind) -> ReadBy {
        match kind {
            SensorKind::Lexicon => ReadBy::Lexicon,
            SensorKind::Llm => ReadBy::Llm,
        }
    }
}

/// What a sensor is told about one obstacle.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ObstacleBrief {
    /// The obstacle's id, unique in its site: the key its score is returned
    /// under, and a name a prompt may call it by.
    pub id: String,
    /// Its family, as the site names it (`Walls`, `Welding-Station`): what
    /// kind of thing it is, and so its base rate.
    pub family: String,
    /// Its name within the family (`Basic Wall`, `Welding station`): more
    /// words a prompt may call it by.
    pub name: String,
    /// `solid` or `zone`.
    pub kind: crate::site::ObstacleKind,
    /// Description, if any (left out of what a model is sent when there is none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// IFC class, if imported from IFC: a model reads `IfcRailing` well.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ifc_class: Option<String>,
    /// Its material's name, when the site gives one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// The room it stands in, when the site places it in one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub room: Option<String>,
}

impl ObstacleBrief {
    /// What a sensor is told about `o`.
    pub fn of(o: &crate::site::Obstacle) -> ObstacleBrief {
        ObstacleBrief {
            id: o.id.clone(),
            family: o.family.clone(),
            name: o.name.clone(),
            kind: o.kind,
            description: o.description.clone(),
            ifc_class: o.ifc_class.clone(),
            material: o.material.clone(),
            room: o.room.clone(),
        }
    }

    /// What a sensor is told about every obstacle of `site`, in site order.
    pub fn all(site: &crate::site::Site) -> Vec<ObstacleBrief> {
        site.obstacles().iter().map(ObstacleBrief::of).collect()
    }
}

/// A sensor's answer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorReading {
    /// Score in [0, 1] per obstacle id, for the obstacles the prompt
    /// concerns.
    pub scores: BTreeMap<String, f64>,
    /// The base-rate score of each obstacle the prompt does not concern:
    /// silence, fused only under [`Unmentioned::BaseRate`] (the paper's
    /// reading, where every obstacle is scored).
    pub unmentioned: BTreeMap<String, f64>,
    /// Names the sensor scored that match no obstacle.
    pub ignored: Vec<String>,
    /// Standard deviation per id over repeated samples, when sampled.
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// Why each obstacle got its score, in a few words.
    pub reasons: BTreeMap<String, String>,
    /// A remark to pass on to the client.
    pub note: Option<String>,
    /// What a remote model was asked and answered, kept with the observation.
    pub audit: Option<Audit>,
    /// Scores the sensor gave outside [0, 1], with the raw numbers, before
    /// they were clamped.
    pub clamped: Vec<Clamped>,
    /// Obstacles where the lexicon's second opinion differs from the
    /// model's score by more than [`cross_check::MARGIN`].
    pub disagreements: Option<Disagreements>,
    /// Samples that failed when a majority of the others answered.
    pub failed_samples: Vec<FailedSample>,
}

/// A score a model gave outside [0, 1]: fused clamped, listed raw.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Clamped {
    /// The obstacle it was given for.
    pub obstacle: String,
    /// The number the model answered.
    pub raw: f64,
    /// The sample (from 1) that gave it, when the prompt was sampled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample: Option<u32>,
}

/// A sample of a sampled read that gave no reading; the others were fused.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FailedSample {
    /// Which sample, from 1.
    pub sample: u32,
    /// Why it failed.
    pub reason: String,
}

/// The record of a language-model call, for audit: never the key.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Audit {
    /// The model that answered (as it named itself, else as configured).
    pub model: String,
    /// Wall time of the whole read, milliseconds, retries included.
    pub latency_ms: f64,
    /// HTTP requests made, retries included.
    pub attempts: u32,
    /// The raw text of each answer used, one per sample.
    pub answers: Vec<String>,
}

/// Why a sensor gave no reading. No belief changes on any of them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// The server has no such sensor set up: a request the client can change.
    #[error("sensor `{sensor}` is not configured on this server: {reason}")]
    NotConfigured {
        /// The sensor's name, as [`SensorKind::as_str`] spells it.
        sensor: String,
        /// Why it is not set up, in words shown to the client.
        reason: String,
    },
    /// The sensor could not be reached or kept failing.
    #[error("sensor `{sensor}` is unavailable: {reason}")]
    Unavailable {
        /// The sensor's name, as [`SensorKind::as_str`] spells it.
        sensor: String,
        /// What failed (the last failure, when it was retried), in words shown
        /// to the client.
        reason: String,
    },
    /// The sensor did not answer in time, on every attempt.
    #[error("sensor `{sensor}` timed out: {reason}")]
    Timeout {
        /// The sensor's name, as [`SensorKind::as_str`] spells it.
        sensor: String,
        /// What timed out and after how many attempts, in words shown to the
        /// client.
        reason: String,
    },
    /// The sensor answered, but not with scores that can be read.
    #[error("sensor `{sensor}` gave an answer that cannot be read: {reason}")]
    BadAnswer {
        /// The sensor's name, as [`SensorKind::as_str`] spells it.
        sensor: String,
        /// What in the answer could not be read, in words shown to the client.
        reason: String,
        /// The raw text of the answer, its first [`llm::MAX_SHOWN_ANSWER_BYTES`]
        /// bytes, when there was text: shown so a user can see why.
        answer: Option<String>,
    },
}

impl SensorError {
    /// The reason, whichever the kind, to add to it.
    pub fn reason_mut(&mut self) -> &mut String {
        match self {
            SensorError::NotConfigured { reason, .. }
            | SensorError::Unavailable { reason, .. }
            | SensorError::Timeout { reason, .. }
            | SensorError::BadAnswer { reason, .. } => reason,
        }
    }

    /// The model's raw answer, for an answer that could not be read.
    pub fn answer(&self) -> Option<&str> {
        match self {
            SensorError::BadAnswer { answer, .. } => answer.as_deref(),
            _ => None,
        }
    }
}

/// A boxed future, so sensors can sit behind `dyn`.
pub type SensorFuture<'a> =
    Pin<Box<dyn Future<Output = Result<SensorReading, SensorError>> + Send + 'a>>;

/// Reads danger from a prompt.
pub trait DangerSensor: Send + Sync {
    /// Which sensor this is: recorded with each observation it reads.
    fn kind(&self) -> SensorKind;

    /// Its name, as [`SensorKind::as_str`] spells it.
    fn name(&self) -> &'static str {
        self.kind().as_str()
    }

    /// Scores `obstacles` under `prompt`; `samples ≥ 1` asks for repeated
    /// reads. [`DangerSensor::read_in`] with no language given.
    fn read<'a>(
        &'a self,
        prompt: &'a str,
        obstacles: &'a [ObstacleBrief],
        samples: u32,
    ) -> SensorFuture<'a> {
        self.read_in(prompt, obstacles, samples, None)
    }

    /// Scores `obstacles` under `prompt`, with the prompt's language given
    /// or not: `Some` makes a sensor that detects languages (the lexicon)
    /// read every clause in it; a sensor that reads any language by itself
    /// (a model) may ignore it.
    fn read_in<'a>(
        &'a self,
        prompt: &'a str,
        obstacles: &'a [ObstacleBrief],
        samples: u32,
        language: Option<Language>,
    ) -> SensorFuture<'a>;
}
