//! The source paper's three scenarios (`method.md` §5), embedded so `twinpath
//! demo` and the golden tests run anywhere.
//!
//! Each scenario is a site from `fixtures/`, a start and goal, and prompt
//! variants with the per-family danger scores that reproduce the paper's
//! posteriors under N = 5 and a Beta(1, 1) prior (`(1 + 5s)/7`: 0.1 → 0.21,
//! 0.2 → 0.29, 0.3 → 0.36, 0.6 → 0.57, 0.8 → 0.71, 1.0 → 0.86).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::belief::{Score, Trust};
use crate::field::InfluenceRadius;
use crate::planner::metrics::Metrics;
use crate::planner::{PlanError, Scratch, SearchParams};
use crate::site::{Point, SiteLimits, native};
use crate::twin::{Plan, Twin};

const SCENARIOS: &str = include_str!("../fixtures/scenarios.json");

/// Embedded site fixtures by file name.
pub const SITES: [(&str, &str); 3] = [
    (
        "work-zone.site.json",
        include_str!("../fixtures/work-zone.site.json"),
    ),
    ("mep.site.json", include_str!("../fixtures/mep.site.json")),
    (
        "cement.site.json",
        include_str!("../fixtures/cement.site.json"),
    ),
];

/// One prompt variant: the prompt and the scores a faithful sensor gives it.
#[derive(Debug, Clone, Deserialize)]
pub struct Variant {
    /// Short name ("busy").
    pub name: String,
    /// The prompt of the paper's experiment.
    pub prompt: String,
    /// Danger score per family; families not named keep their prior.
    pub scores: BTreeMap<String, f64>,
}

/// A scenario: a fixture site, where the robot starts and goes, and variants.
#[derive(Debug, Clone, Deserialize)]
pub struct Scenario {
    /// Display name.
    pub name: String,
    /// File name of the site under `fixtures/`.
    pub site: String,
    /// Start, metres.
    pub start: [f64; 2],
    /// Goal, metres.
    pub goal: [f64; 2],
    /// Prompt variants, calmest first.
    pub variants: Vec<Variant>,
}

/// One row of a scenario's table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Variant name, or "A* baseline".
    pub variant: String,
    /// The plan's figures.
    pub metrics: Metrics,
    /// Posterior mean per family after the variant's scores.
    pub posteriors: BTreeMap<String, f64>,
    /// The path, metres.
    pub path: Vec<[f64; 2]>,
}

/// The embedded scenarios.
pub fn scenarios() -> Vec<Scenario> {
    serde_json::from_str(SCENARIOS).expect("fixtures/scenarios.json is valid")
}

/// The twin of a scenario's site with its priors, as the paper starts.
pub fn twin(scenario: &Scenario, radius: InfluenceRadius) -> Twin {
    let text = SITES
        .iter()
        .find(|(name, _)| *name == scenario.site)
        .map(|(_, text)| *text)
        .expect("scenario names an embedded site");
    Twin::new(
        native::parse(text, &SiteLimits::default()).expect("fixture sites are valid"),
        radius,
    )
}

/// Plans every variant of `scenario` (each from the priors) and the A* baseline.
pub fn run(
    scenario: &Scenario,
    params: &SearchParams,
    radius: InfluenceRadius,
) -> Result<Vec<Row>, PlanError> {
    let mut scratch = Scratch::new();
    let (start, goal) = (
        Point::new(scenario.start[0], scenario.start[1]),
        Point::new(scenario.goal[0], scenario.goal[1]),
    );
    let mut rows = Vec::new();
    for v in &scenario.variants {
        let mut twin = twin(scenario, radius);
        let readings: Vec<_> = twin
            .site()
            .obstacles()
            .iter()
            .enumerate()
            .filter_map(|(i, o)| v.scores.get(&o.family).map(|s| (i, *s)))
            .map(|(i, s)| (i, Score::new(s).expect("fixture scores are in [0, 1]")))
            .collect();
        twin.fuse(&readings, Trust::default());
        let plan = twin.plan(start, goal, params, &mut scratch)?;
        rows.push(row(&v.name, &twin, plan));
    }
    let twin = twin(scenario, radius);
    let plan = twin.plan(start, goal, &params.baseline(), &mut scratch)?;
    rows.push(row("A* baseline", &twin, plan));
    Ok(rows)
}

fn row(variant: &str, twin: &Twin, plan: Plan) -> Row {
    let mut posteriors = BTreeMap::new();
    for (o, b) in twin.site().obstacles().iter().zip(twin.beliefs()) {
        posteriors.insert(o.family.clone(), b.mean());
    }
    Row {
        variant: variant.into(),
        metrics: plan.metrics,
        posteriors,
        path: plan.path,
    }
}

/// Renders a scenario's rows as the paper's table.
pub fn table(scenario: &Scenario, rows: &[Row]) -> String {
    let families: Vec<&String> = rows
        .first()
        .map(|r| r.posteriors.keys().collect())
        .unwrap_or_default();
    let mut out = format!(
        "{}: start ({:.2}, {:.2}) -> goal ({:.2}, {:.2})\n",
        scenario.name, scenario.start[0], scenario.start[1], scenario.goal[0], scenario.goal[1]
    );
    out += &format!(
        "  {:<14} {:>7} {:>9} {:>9} {:>8}",
        "variant", "length", "min clr", "mean clr", "expanded"
    );
    for f in &families {
        out += &format!(" {:>16}", f);
    }
    out += "\n";
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for r in rows {
        let m = &r.metrics;
        out += &format!(
            "  {:<14} {:>7.2} {:>9} {:>9} {:>8}",
            r.variant,
            m.length,
            opt(m.min_clearance),
            opt(m.mean_clearance),
            m.expansions
        );
        for f in &families {
            out += &format!(" {:>16.2}", r.posteriors[*f]);
        }
        out += "\n";
    }
    out
}
