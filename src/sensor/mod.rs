//! Danger sensors: read a site prompt and the obstacles, return a danger score
//! in [0, 1] per obstacle (`method.md` §3: the model is a sensor, never the
//! planner). The service fuses what a sensor returns; a sensor knows nothing of
//! HTTP routing or of beliefs.
//!
//! The embedded `lexicon` sensor is, until the sensor issue lands, a
//! placeholder that reads no scores and says so: it never invents numbers.
//! The `llm` sensor is not built yet and answers `sensor_not_configured`.

use std::collections::BTreeMap;
use std::future::Future;
use std::pin::Pin;

/// What a sensor is told about one obstacle.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObstacleBrief {
    /// Id.
    pub id: String,
    /// Family.
    pub family: String,
    /// Name.
    pub name: String,
    /// `solid` or `zone`.
    pub kind: crate::site::ObstacleKind,
    /// Description, if any.
    pub description: Option<String>,
}

/// A sensor's answer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorReading {
    /// Score per id as the sensor named it (unknown ids are the caller's to sort out).
    pub scores: BTreeMap<String, f64>,
    /// Standard deviation per id over repeated samples, when sampled.
    pub score_sd: Option<BTreeMap<String, f64>>,
    /// A remark to pass on to the client.
    pub note: Option<String>,
}

/// Why a sensor gave no reading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// The server has no such sensor set up: a request the client can change.
    #[error("sensor `{sensor}` is not configured on this server: {reason}")]
    NotConfigured {
        /// Sensor name.
        sensor: String,
        /// Why.
        reason: String,
    },
    /// The sensor cannot be reached or is not configured.
    #[error("sensor `{sensor}` is unavailable: {reason}")]
    Unavailable {
        /// Sensor name.
        sensor: String,
        /// Why.
        reason: String,
    },
}

/// A boxed future, so sensors can sit behind `dyn`.
pub type SensorFuture<'a> =
    Pin<Box<dyn Future<Output = Result<SensorReading, SensorError>> + Send + 'a>>;

/// Reads danger from a prompt.
pub trait DangerSensor: Send + Sync {
    /// The name recorded with each observation.
    fn name(&self) -> &str;

    /// Scores `obstacles` under `prompt`; `samples ≥ 1` asks for repeated reads.
    fn read<'a>(
        &'a self,
        prompt: &'a str,
        obstacles: &'a [ObstacleBrief],
        samples: u32,
    ) -> SensorFuture<'a>;
}

/// The embedded default sensor, for now a placeholder that reads nothing.
#[derive(Debug, Clone, Default)]
pub struct Lexicon;

impl DangerSensor for Lexicon {
    fn name(&self) -> &str {
        "lexicon"
    }

    fn read<'a>(
        &'a self,
        _prompt: &'a str,
        _obstacles: &'a [ObstacleBrief],
        _samples: u32,
    ) -> SensorFuture<'a> {
        Box::pin(async {
            Ok(SensorReading {
                note: Some(
                    "the embedded lexicon sensor is a placeholder in this version: it reads no \
                     scores, so no belief changed; post scores to /observations directly"
                        .into(),
                ),
                ..Default::default()
            })
        })
    }
}

/// The language-model sensor's slot: not built yet, so every read fails clearly.
#[derive(Debug, Clone, Default)]
pub struct Unbuilt;

impl DangerSensor for Unbuilt {
    fn name(&self) -> &str {
        "llm"
    }

    fn read<'a>(
        &'a self,
        _prompt: &'a str,
        _obstacles: &'a [ObstacleBrief],
        _samples: u32,
    ) -> SensorFuture<'a> {
        Box::pin(async {
            Err(SensorError::NotConfigured {
                sensor: "llm".into(),
                reason: "the language-model sensor is not part of this version".into(),
            })
        })
    }
}
