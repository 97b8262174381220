//! `POST /v1/sessions/{id}/plans`: a path with its metrics and exposure,
//! optionally the A* baseline beside it, under the session's safety rules
//! (keep-out zones, the risk budget): the core's [`safety::assess`] decides,
//! this module shapes its verdict or refusal.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, State};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::AppState;
use super::error::{ApiError, Code};
use super::extract::{JsonBody, QueryParams, SessionNow};
use super::site::geo_json;
use crate::formats::geojson;
use crate::grid::Connectivity;
use crate::metric;
use crate::planner::{
    Algorithm, CostModel, Gamma, Heuristic, SearchParams, SearchParamsPatch, Weight,
};
use crate::safety::{
    self, Effort, Fading, Keepout, MaxDetour, MaxRisk, Refusal, Safety, Searcher, Verdict, Zones,
};
use crate::site::Point;
use crate::twin::{Plan, Twin};
use crate::work::Work;

/// Body of `POST .../plans`: endpoints, and overrides of the session's settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// Start, metres.
    pub start: [f64; 2],
    /// Goal, metres.
    pub goal: [f64; 2],
    algorithm: Option<Algorithm>,
    gamma: Option<Gamma>,
    w1: Option<Weight>,
    w2: Option<Weight>,
    heuristic: Option<Heuristic>,
    cost_model: Option<CostModel>,
    connectivity: Option<Connectivity>,
    #[serde(default)]
    baseline: bool,
    max_risk: Option<MaxRisk>,
    max_detour: Option<MaxDetour>,
    keepout: Option<Keepout>,
}

impl PlanRequest {
    /// The search this request asks for, on top of the session's defaults.
    pub fn params(&self, base: SearchParams) -> SearchParams {
        SearchParamsPatch {
            algorithm: self.algorithm,
            gamma: self.gamma,
            w1: self.w1,
            w2: self.w2,
            heuristic: self.heuristic,
            cost_model: self.cost_model,
            connectivity: self.connectivity,
        }
        .apply(base)
    }

    /// The rules this request plans under, on top of the session's.
    pub fn safety(&self, base: Safety) -> Safety {
        Safety {
            max_risk: self.max_risk.or(base.max_risk),
            max_detour: self.max_detour.unwrap_or(base.max_detour),
            keepout: self.keepout.or(base.keepout),
        }
    }
}

/// A plan's answer.
#[derive(Debug, Serialize)]
pub struct PlanAnswer {
    #[serde(flatten)]
    plan: Plan,
    algorithm: Algorithm,
    /// Whether the path is a detour the risk budget asked for.
    detour: bool,
    /// Ids of the obstacles whose keep-out is active.
    keepout: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline: Option<Plan>,
}

impl PlanAnswer {
    fn of(twin: &Twin, v: Verdict) -> PlanAnswer {
        PlanAnswer {
            plan: v.plan,
            algorithm: v.algorithm,
            detour: v.detour,
            keepout: ids(twin, &v.keepout),
            baseline: v.baseline,
        }
    }
}

/// The ids of obstacles `indices` of `twin`'s site.
fn ids(twin: &Twin, indices: &[usize]) -> Vec<String> {
    indices
        .iter()
        .map(|&i| twin.site().obstacles()[i].id.clone())
        .collect()
}

/// Plans on `twin` from `start` to `goal` within `zones` on a worker's
/// scratch, until the worker's stop is raised; counted as a verdict.
pub fn plan_on(
    twin: &Twin,
    zones: &Zones,
    ends: (Point, Point),
    params: &SearchParams,
    work: &mut Work<'_>,
) -> Result<Plan, ApiError> {
    let result = zones.plan(twin, ends, params, work.scratch, work.stop);
    let effort = Effort {
        searches: 1,
        expansions: match &result {
            Ok(plan) => plan.metrics.expansions,
            Err(k) => match k.error {
                crate::planner::PlanError::Cancelled { expansions } => expansions,
                _ => 0,
            },
        },
        probes: 0,
    };
    let refusal = result.as_ref().err().cloned().map(Refusal::KeptOut);
    count(params.algorithm, &effort, refusal.as_ref());
    result.map_err(|k| refused(twin, k.into()))
}

/// Counts a verdict: the plan by the search that answered it, the cells its
/// searches expanded, and a cancellation.
fn count(algorithm: Algorithm, effort: &Effort, refusal: Option<&Refusal>) {
    match refusal {
        None => {
            metric::PLANS.with([algorithm.as_str()]).increment(1);
            metric::PLAN_EXPANSIONS
                .get()
                .record(effort.expansions as f64);
        }
        Some(Refusal::KeptOut(k))
            if matches!(k.error, crate::planner::PlanError::Cancelled { .. }) =>
        {
            metric::SEARCH_CANCELLED.get().increment(1);
        }
        Some(_) => {}
    }
    metric::SEARCH_EXPANSIONS.get().increment(effort.expansions);
}

/// A refusal as problem+json: the plan's own code, with `blocked_by` when
/// keep-outs are to blame; `route_too_dangerous` with its reasons.
pub fn refused(twin: &Twin, refusal: Refusal) -> ApiError {
    match refusal {
        Refusal::KeptOut(k) if k.blocked_by.is_empty() => k.error.into(),
        Refusal::KeptOut(k) => {
            let by = ids(twin, &k.blocked_by);
            let mut e = ApiError::from(k.error);
            e.detail = format!("{}: kept out by {}", e.detail, by.join(", "));
            e.with("blocked_by", json!(by))
        }
        Refusal::TooDangerous(d) => {
            let named: Vec<String> = d
                .obstacles
                .iter()
                .map(|o| format!("{} ({:.3})", o.id, o.exposure))
                .collect();
            let e = ApiError::new(
                Code::RouteTooDangerous,
                format!(
                    "the least risky route found has risk {:.3}, over the budget of {:.3}; most exposed: {}",
                    d.risk,
                    d.max_risk,
                    named.join(", ")
                ),
            )
            .with("risk", json!(d.risk))
            .with("max_risk", json!(d.max_risk))
            .with("obstacles", json!(d.obstacles))
            .with("path", json!(d.path.path))
            .with("keepout", json!(ids(twin, &d.keepout)));
            match d.clears_at_ms {
                Some(t) => e.with("clears_at", json!(crate::store::clock::rfc3339(t))),
                None => e,
            }
        }
    }
}

/// How a plan is answered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlanFormat {
    /// The contract's JSON.
    #[default]
    Json,
    /// A GeoJSON FeatureCollection of LineStrings: the plan, then the baseline.
    GeoJson,
}

/// Query of `POST .../plans`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanQuery {
    #[serde(default)]
    format: PlanFormat,
}

impl PlanAnswer {
    /// The plan and its baseline as LineString features with their metrics.
    fn geojson(&self) -> serde_json::Value {
        let feature = |role: &str, algorithm: Algorithm, plan: &Plan| {
            geojson::line_string(
                &plan.path,
                json!({"role": role, "algorithm": algorithm, "metrics": plan.metrics,
                    "exposure": plan.exposure.exposure, "risk": plan.exposure.risk}),
            )
        };
        let mut features = vec![feature("plan", self.algorithm, &self.plan)];
        if let Some(b) = &self.baseline {
            features.push(feature("baseline", Algorithm::Astar, b));
        }
        json!({"type": "FeatureCollection", "features": features})
    }
}

/// `POST .../plans`, on the work pool within the session's share.
pub async fn create(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionNow(now): SessionNow,
    QueryParams(q): QueryParams<PlanQuery>,
    JsonBody(body): JsonBody<PlanRequest>,
) -> Result<Response, ApiError> {
    let params = body.params(now.settings.search);
    let safety = body.safety(now.settings.safety);
    let ends = (
        Point::new(body.start[0], body.start[1]),
        Point::new(body.goal[0], body.goal[1]),
    );
    let job = move |w: &mut Work<'_>| -> Result<PlanAnswer, ApiError> {
        let fading = now.ageing.as_deref().map(|ageing| Fading {
            ageing,
            now_ms: now.now_ms,
        });
        let mut searcher = Searcher::new(w.scratch, w.stop);
        let verdict = safety::assess(
            &now.twin,
            ends,
            &params,
            &safety,
            body.baseline,
            fading,
            &mut searcher,
        );
        let algorithm = verdict.as_ref().map_or(params.algorithm, |v| v.algorithm);
        count(algorithm, &searcher.effort, verdict.as_ref().err());
        match verdict {
            Ok(v) => Ok(PlanAnswer::of(&now.twin, v)),
            Err(refusal) => Err(refused(&now.twin, refusal)),
        }
    };
    let answer = state.work(Some(&id), job).await??;
    Ok(match q.format {
        PlanFormat::Json => Json(answer).into_response(),
        PlanFormat::GeoJson => geo_json(answer.geojson().to_string()),
    })
}
