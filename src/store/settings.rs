//! Per-session settings: what a session plans and fuses with, and the patch a
//! request gives to change them.

use serde::{Deserialize, Serialize};

use crate::belief::{HalfLife, Trust};
use crate::field::InfluenceRadius;
use crate::grid::Connectivity;
use crate::planner::{CostModel, Gamma, SearchParams, Weight};
use crate::site::{Prior, Site};
use crate::twin::Twin;

/// Validated per-session settings (`design.md`, "Session settings").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Settings {
    /// Trust N of a reading that names none.
    pub trust: Trust,
    /// Prior of obstacles whose site gives none.
    pub prior: Prior,
    /// Search defaults: algorithm, γ, w1, w2, heuristic, cost model, connectivity.
    #[serde(flatten)]
    pub search: SearchParams,
    /// Cut-off of each repulsive term, metres.
    pub influence_radius: InfluenceRadius,
    /// Half-life of readings that name none, seconds; `None`: they never age.
    pub half_life_s: Option<HalfLife>,
}

impl Settings {
    /// The twin `site` has under these settings, before any history: the slow
    /// part of [`Session::set_site`], which needs no session lock.
    pub fn twin(&self, site: Site) -> Twin {
        Twin::with_prior(site, self.influence_radius, self.prior)
    }
}

/// Parsed settings from a request, with session defaults for what it leaves out.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsPatch {
    /// Trust N.
    pub trust: Option<f64>,
    /// Default prior.
    pub prior: Option<Prior>,
    /// γ.
    pub gamma: Option<f64>,
    /// w1.
    pub w1: Option<f64>,
    /// w2.
    pub w2: Option<f64>,
    /// Cost model.
    pub cost_model: Option<CostModel>,
    /// Influence radius, metres.
    pub influence_radius: Option<f64>,
    /// Connectivity, 4 or 8.
    pub connectivity: Option<Connectivity>,
    /// Default algorithm.
    pub algorithm: Option<crate::planner::Algorithm>,
    /// MHA*'s informed heuristic.
    pub heuristic: Option<crate::planner::Heuristic>,
    /// Half-life of readings, seconds.
    pub half_life_s: Option<f64>,
}

/// A setting was out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting `{field}`: {message}")]
pub struct SettingError {
    /// The setting.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl SettingsPatch {
    /// `base` with this patch applied, every value checked.
    pub fn apply(&self, base: Settings) -> Result<Settings, SettingError> {
        let bad = |field: &'static str| {
            move |e: &dyn std::fmt::Display| SettingError {
                field,
                message: e.to_string(),
            }
        };
        let mut s = base;
        if let Some(v) = self.trust {
            s.trust = Trust::new(v).map_err(|e| bad("trust")(&e))?;
        }
        if let Some(p) = self.prior {
            if !p.is_valid() {
                return Err(bad("prior")(&"alpha and beta must be in [0.001, 1e6]"));
            }
            s.prior = p;
        }
        if let Some(v) = self.gamma {
            s.search.gamma = Gamma::new(v).map_err(|e| bad("gamma")(&e))?;
        }
        if let Some(v) = self.w1 {
            s.search.w1 = Weight::new("w1", v).map_err(|e| bad("w1")(&e))?;
        }
        if let Some(v) = self.w2 {
            s.search.w2 = Weight::new("w2", v).map_err(|e| bad("w2")(&e))?;
        }
        if let Some(v) = self.influence_radius {
            s.influence_radius =
                InfluenceRadius::new(v).map_err(|e| bad("influence_radius")(&e))?;
        }
        if let Some(m) = self.cost_model {
            s.search.cost_model = m;
        }
        if let Some(c) = self.connectivity {
            s.search.connectivity = c;
        }
        if let Some(a) = self.algorithm {
            s.search.algorithm = a;
        }
        if let Some(h) = self.heuristic {
            s.search.heuristic = h;
        }
        if let Some(v) = self.half_life_s {
            s.half_life_s = Some(HalfLife::new(v).map_err(|e| bad("half_life_s")(&e))?);
        }
        Ok(s)
    }

    /// The patch that gives `s` when applied to the defaults: how settings
    /// are journaled, so that reading them back checks them again.
    pub fn of(s: &Settings) -> SettingsPatch {
        SettingsPatch {
            trust: Some(s.trust.get()),
            prior: Some(s.prior),
            gamma: Some(s.search.gamma.get()),
            w1: Some(s.search.w1.get()),
            w2: Some(s.search.w2.get()),
            cost_model: Some(s.search.cost_model),
            influence_radius: Some(s.influence_radius.get()),
            connectivity: Some(s.search.connectivity),
            algorithm: Some(s.search.algorithm),
            heuristic: Some(s.search.heuristic),
            half_life_s: s.half_life_s.map(HalfLife::seconds),
        }
    }
}
