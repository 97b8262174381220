//! Per-session settings: what a session plans and fuses with, and the patch a
//! request gives to change them.

use serde::{Deserialize, Serialize};

use crate::belief::{HalfLife, Trust};
use crate::field::InfluenceRadius;
use crate::grid::Connectivity;
use crate::planner::{
    Algorithm, CostModel, Gamma, Heuristic, SearchParams, SearchParamsPatch, Weight,
};
use crate::safety::{Keepout, MaxDetour, MaxRisk, Safety};
use crate::sensor::{DisagreementAction, Unmentioned};
use crate::site::{Prior, Site};
use crate::stop::{Stop, Stopped};
use crate::twin::Twin;

/// Validated per-session settings (`docs/api.md`, "Session settings").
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
    /// What is fused where the `llm` sensor and the lexicon disagree.
    pub disagreements: DisagreementAction,
    /// What is fused for the obstacles a prompt does not concern.
    pub unmentioned: Unmentioned,
    /// Plan rules: risk budget, longest detour, keep-out zones.
    #[serde(flatten)]
    pub safety: Safety,
}

impl Settings {
    /// The twin `site` has under these settings, before any history: the slow
    /// part of [`Session::set_site`], which needs no session lock.
    pub fn twin(&self, site: Site) -> Twin {
        Twin::with_prior(site, self.influence_radius, self.prior)
    }

    /// [`Settings::twin`], given up once `stop` is raised.
    pub fn twin_until(&self, site: Site, stop: &Stop) -> Result<Twin, Stopped> {
        Twin::with_prior_until(site, self.influence_radius, self.prior, stop)
    }
}

/// Settings from a request, each value parsed in range, with session
/// defaults for what it leaves out.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsPatch {
    /// Trust N: pseudo-counts each reading adds, in (0, 10⁶].
    pub trust: Option<Trust>,
    /// The prior of obstacles whose site names none.
    pub prior: Option<Prior>,
    /// γ: the potential's weight in the step cost, ≥ 0.
    pub gamma: Option<Gamma>,
    /// w1: MHA*'s heuristic inflation, ≥ 1.
    pub w1: Option<Weight>,
    /// w2: MHA*'s bound on the inadmissible queues, ≥ 1.
    pub w2: Option<Weight>,
    /// Cost model.
    pub cost_model: Option<CostModel>,
    /// Influence radius, metres.
    pub influence_radius: Option<InfluenceRadius>,
    /// Connectivity, 4 or 8.
    pub connectivity: Option<Connectivity>,
    /// Default algorithm.
    pub algorithm: Option<Algorithm>,
    /// MHA*'s informed heuristic.
    pub heuristic: Option<Heuristic>,
    /// Half-life of readings, seconds.
    pub half_life_s: Option<HalfLife>,
    /// What is fused where the `llm` sensor and the lexicon disagree.
    pub disagreements: Option<DisagreementAction>,
    /// What is fused for the obstacles a prompt does not concern.
    pub unmentioned: Option<Unmentioned>,
    /// Risk budget of plans.
    pub max_risk: Option<MaxRisk>,
    /// Longest detour, as a multiple of the shortest path.
    pub max_detour: Option<MaxDetour>,
    /// Keep-out rule.
    pub keepout: Option<Keepout>,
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
    /// `base` with this patch applied; fails on a prior out of range.
    pub fn apply(&self, base: Settings) -> Result<Settings, SettingError> {
        if let Some(p) = self.prior
            && !p.is_valid()
        {
            return Err(SettingError {
                field: "prior",
                message: "alpha and beta must be in [0.001, 1e6]".into(),
            });
        }
        Ok(Settings {
            trust: self.trust.unwrap_or(base.trust),
            prior: self.prior.unwrap_or(base.prior),
            search: self.search().apply(base.search),
            influence_radius: self.influence_radius.unwrap_or(base.influence_radius),
            half_life_s: self.half_life_s.or(base.half_life_s),
            disagreements: self.disagreements.unwrap_or(base.disagreements),
            unmentioned: self.unmentioned.unwrap_or(base.unmentioned),
            safety: Safety {
                max_risk: self.max_risk.or(base.safety.max_risk),
                max_detour: self.max_detour.unwrap_or(base.safety.max_detour),
                keepout: self.keepout.or(base.safety.keepout),
            },
        })
    }

    /// The search overrides this patch gives.
    fn search(&self) -> SearchParamsPatch {
        SearchParamsPatch {
            algorithm: self.algorithm,
            gamma: self.gamma,
            w1: self.w1,
            w2: self.w2,
            heuristic: self.heuristic,
            cost_model: self.cost_model,
            connectivity: self.connectivity,
        }
    }

    /// The patch that gives `s` when applied to the defaults: how settings
    /// are journaled, so that reading them back checks them again.
    pub fn of(s: &Settings) -> SettingsPatch {
        let search = SearchParamsPatch::of(&s.search);
        SettingsPatch {
            trust: Some(s.trust),
            prior: Some(s.prior),
            gamma: search.gamma,
            w1: search.w1,
            w2: search.w2,
            cost_model: search.cost_model,
            influence_radius: Some(s.influence_radius),
            connectivity: search.connectivity,
            algorithm: search.algorithm,
            heuristic: search.heuristic,
            half_life_s: s.half_life_s,
            disagreements: Some(s.disagreements),
            unmentioned: Some(s.unmentioned),
            max_risk: s.safety.max_risk,
            max_detour: Some(s.safety.max_detour),
            keepout: s.safety.keepout,
        }
    }
}
