//! The source paper's three scenarios (`docs/method.md`, "Scenarios from the paper"), embedded so `twinpath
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
use crate::formats::native;
use crate::planner::metrics::Metrics;
use crate::planner::{PlanError, Scratch, SearchParams};
use crate::site::{Point, SiteLimits};
use crate::twin::{Plan, Twin};

const SCENARIOS: &str = include_str!("../../../fixtures/scenarios.json");

/// Embedded site fixtures by file name.
pub const SITES: [(&str, &str); 3] = [
    (
        "work-zone.site.json",
        include_str!("../../../fixtures/work-zone.site.json"),
    ),
    (
        "mep.site.json",
        include_str!("../../../fixtures/mep.site.json"),
    ),
    (
        "cement.site.json",
        include_str!("../../../fixtures/cement.site.json"),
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
    /// Posterior mean per family after the variant's scores; empty for the
    /// baseline, which ignores the field.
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

/// The one-door corridor of the safety verdicts (`tests/safety.rs` builds the
/// same site over HTTP): 10 × 6 m at 0.1 m, a wall at x = 5 with a 0.6 m door,
/// and a welding station (obstacle 2) against the wall beside the door, so
/// every route from (1, 3) to (9, 3) passes within 0.45 m of it. Walls are
/// believed safe (prior mean 0.01), the station calm (0.05).
pub fn corridor() -> Twin {
    let rect = |id: &str, c: [f64; 2], size: [f64; 2], beta: f64| {
        serde_json::json!({"id": id, "family": id, "prior": {"alpha": 1, "beta": beta},
            "footprint": {"type": "Rectangle", "center": c, "size": size}})
    };
    let site = serde_json::json!({"resolution": 0.1, "robot_radius": 0.15,
        "bounds": {"min": [0, 0], "max": [10, 6]},
        "obstacles": [rect("wall-s", [5.0, 1.35], [0.1, 2.7], 99.0),
            rect("wall-n", [5.0, 4.65], [0.1, 2.7], 99.0),
            rect("weld", [5.3, 2.35], [0.5, 0.5], 19.0)]});
    let site = native::parse(&site.to_string(), &SiteLimits::default())
        .expect("the corridor is a valid site");
    Twin::new(site, InfluenceRadius::default())
}

/// The corridor's welding station read busy at `now_ms` (score 1 at trust
/// 100) with a ten-minute half-life, as the store holds such a reading:
/// its danger fades, and a route refused now clears within the hour.
pub fn corridor_busy_welding(now_ms: u64) -> crate::belief::ageing::Ageing {
    use crate::belief::{Evidence, HalfLife};
    let mut ageing = crate::belief::ageing::Ageing::new();
    let busy = Evidence::of(Score::new(1.0).unwrap(), Trust::new(100.0).unwrap());
    ageing.add(HalfLife::new(600.0).unwrap(), now_ms, &[(2, busy)]);
    ageing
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
    rows.push(Row {
        posteriors: BTreeMap::new(),
        ..row("A* baseline", &twin, plan)
    });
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
            match r.posteriors.get(*f) {
                Some(p) => out += &format!(" {p:>16.2}"),
                None => out += &format!(" {:>16}", "-"),
            }
        }
        out += "\n";
    }
    out
}

/// xorshift64 (Marsaglia 2003): a tiny, fixed stream so seeded layouts are the
/// same on every machine and in every test.
#[derive(Debug, Clone)]
pub struct Xorshift(u64);

impl Xorshift {
    /// A stream from `seed` (any value; zero is mapped away).
    pub fn new(seed: u64) -> Self {
        Xorshift(seed.wrapping_mul(2_654_435_761).wrapping_add(1) | 1)
    }

    /// The next number, uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic room for calibrating defaults away from the fixtures: perimeter
/// walls, up to two partitions with doorways, clutter, and one target obstacle
/// (solid or zone) between start and goal.
#[derive(Debug, Clone)]
pub struct Room {
    /// The room.
    pub site: crate::site::Site,
    /// Start, metres.
    pub start: Point,
    /// Goal, metres.
    pub goal: Point,
    /// Index of the target obstacle.
    pub target: usize,
}

/// How one room answered a calm and an alarming reading of its target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Directions {
    /// Path length with the target scored 0.1.
    pub calm_length: f64,
    /// Path length with the target scored 1.0.
    pub alarmed_length: f64,
    /// A* baseline length.
    pub baseline_length: f64,
    /// Closest approach to the target, calm.
    pub calm_clearance: f64,
    /// Closest approach to the target, alarmed.
    pub alarmed_clearance: f64,
}

impl Directions {
    /// The paper's directions: the calm path within 5% of the baseline, the
    /// alarmed one at least 2% longer and further from the target.
    pub fn hold(&self) -> bool {
        self.calm_length <= 1.05 * self.baseline_length
            && self.alarmed_length >= 1.02 * self.calm_length
            && self.alarmed_clearance > self.calm_clearance
    }
}

/// The room of `seed`; `None` when the draw is not a valid site.
pub fn room(seed: u64) -> Option<Room> {
    use serde_json::json;
    let mut rng = Xorshift::new(seed);
    let mut unit = move || rng.unit();
    let (w, h) = (6.0 + unit() * 6.0, 4.0 + unit() * 4.0);
    let rect = |c: [f64; 2], s: [f64; 2]| json!({"type": "Rectangle", "center": c, "size": s});
    let mut obstacles = Vec::new();
    let mut wall = |id: String, c, s| {
        obstacles.push(json!({"id": id, "family": "Walls", "footprint": rect(c, s)}))
    };
    wall("s".into(), [w / 2.0, 0.0], [w + 0.12, 0.12]);
    wall("n".into(), [w / 2.0, h], [w + 0.12, 0.12]);
    wall("w".into(), [0.0, h / 2.0], [0.12, h]);
    wall("e".into(), [w, h / 2.0], [0.12, h]);
    for i in 0..(unit() * 3.0) as usize {
        let x = if unit() < 0.5 {
            w * (0.1 + unit() * 0.2)
        } else {
            w * (0.7 + unit() * 0.2)
        };
        let (door, half) = (0.3 * h + unit() * 0.4 * h, 0.45);
        wall(
            format!("p{i}a"),
            [x, (door - half) / 2.0],
            [0.12, door - half],
        );
        wall(
            format!("p{i}b"),
            [x, (h + door + half) / 2.0],
            [0.12, h - door - half],
        );
    }
    let y = h * (0.3 + unit() * 0.4);
    let start = [0.4 + unit() * 0.3, y + (unit() - 0.5) * 0.6];
    let goal = [w - 0.4 - unit() * 0.3, y + (unit() - 0.5) * 0.6];
    let size = [0.5 + unit() * 0.8, 0.5 + unit() * 0.8];
    let kind = if unit() < 0.3 { "zone" } else { "solid" };
    let centre = [
        w / 2.0 + (unit() - 0.5) * 0.8,
        (start[1] + goal[1]) / 2.0 + (unit() - 0.5) * 0.4,
    ];
    obstacles.push(
        json!({"id": "target", "family": "Target", "kind": kind, "footprint": rect(centre, size)}),
    );
    for i in 0..(unit() * 4.0) as usize {
        let c = [0.8 + unit() * (w - 1.6), 0.6 + unit() * (h - 1.2)];
        obstacles.push(json!({"id": format!("c{i}"), "family": "Clutter",
                              "footprint": rect(c, [0.3 + unit() * 0.5, 0.3 + unit() * 0.5])}));
    }
    let v = json!({"resolution": 0.05, "robot_radius": 0.1, "obstacles": obstacles});
    let site = native::from_value(v, &SiteLimits::default()).ok()?;
    let target = site.index_of("target")?;
    Some(Room {
        site,
        start: Point::new(start[0], start[1]),
        goal: Point::new(goal[0], goal[1]),
        target,
    })
}

/// Plans `room` with walls read at 0.2 and the target at 0.1 and at 1.0, and
/// without the field; `None` when an endpoint is blocked or cut off.
pub fn directions(
    room: &Room,
    params: &SearchParams,
    radius: InfluenceRadius,
) -> Option<Directions> {
    let mut scratch = Scratch::new();
    let walls: Vec<_> = room
        .site
        .obstacles()
        .iter()
        .enumerate()
        .filter(|(_, o)| o.family == "Walls")
        .map(|(i, _)| (i, Score::new(0.2).expect("0.2 is a score")))
        .collect();
    let mut read = |score: f64| {
        let mut twin = Twin::new(room.site.clone(), radius);
        twin.fuse(&walls, Trust::default());
        twin.fuse(&[(room.target, Score::new(score).ok()?)], Trust::default());
        let plan = twin
            .plan(room.start, room.goal, params, &mut scratch)
            .ok()?;
        let footprint = &room.site.obstacles()[room.target].footprint;
        let clearance = plan
            .cells
            .iter()
            .map(|&c| footprint.distance(twin.grid().center(c)))
            .fold(f64::INFINITY, f64::min);
        Some((plan.metrics.length, clearance))
    };
    let (calm_length, calm_clearance) = read(0.1)?;
    let (alarmed_length, alarmed_clearance) = read(1.0)?;
    let baseline = Twin::new(room.site.clone(), radius)
        .plan(
            room.start,
            room.goal,
            &params.baseline(),
            &mut Scratch::new(),
        )
        .ok()?;
    Some(Directions {
        calm_length,
        alarmed_length,
        baseline_length: baseline.metrics.length,
        calm_clearance,
        alarmed_clearance,
    })
}

/// A synthetic steel frame in IFC4: `n` hollow members on one storey, half
/// columns (0.2 m square hollow sections, 3 m tall, on a 4 m grid) and half
/// beams (0.3 × 0.15 m hollow sections at 2.7 m spanning the grid), each its
/// own placement, extrusion and profile, as steel exporters write them. The IFC bench reads it, and the
/// timeout tests upload it.
pub fn steel_frame(n: usize) -> String {
    let mut out = String::from(
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [DesignTransferView]'),'2;1');\n\
         FILE_NAME('steel.ifc','',(''),(''),'twinpath bench','','');\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
         #1=IFCPROJECT('0Steel0Project00000000',$,'steel frame',$,$,$,$,(#10),#20);\n\
         #10=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#11,$);\n\
         #11=IFCAXIS2PLACEMENT3D(#12,$,$);\n#12=IFCCARTESIANPOINT((0.,0.,0.));\n\
         #13=IFCGEOMETRICREPRESENTATIONSUBCONTEXT('Body','Model',*,*,*,*,#10,$,.MODEL_VIEW.,$);\n\
         #14=IFCDIRECTION((0.,0.,1.));\n#15=IFCDIRECTION((1.,0.,0.));\n#16=IFCDIRECTION((0.,1.,0.));\n\
         #20=IFCUNITASSIGNMENT((#21));\n#21=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n\
         #30=IFCSITE('0Steel0Site000000000000',$,'site',$,$,#31,$,$,.ELEMENT.,$,$,$,$,$);\n\
         #31=IFCLOCALPLACEMENT($,#11);\n\
         #40=IFCBUILDING('0Steel0Building00000000',$,'hall',$,$,#41,$,$,.ELEMENT.,$,$,$);\n\
         #41=IFCLOCALPLACEMENT(#31,#11);\n\
         #50=IFCBUILDINGSTOREY('0Steel0Storey0000000000',$,'Ground',$,$,#51,$,$,.ELEMENT.,0.);\n\
         #51=IFCLOCALPLACEMENT(#41,#11);\n\
         #60=IFCRELAGGREGATES('0Steel0Agg1000000000000',$,$,$,#1,(#30));\n\
         #61=IFCRELAGGREGATES('0Steel0Agg2000000000000',$,$,$,#30,(#40));\n\
         #62=IFCRELAGGREGATES('0Steel0Agg3000000000000',$,$,$,#40,(#50));\n",
    );
    let side = ((n / 2) as f64).sqrt().ceil() as usize;
    let mut members = Vec::with_capacity(n);
    for k in 0..n {
        let id = 100 + 10 * k;
        let (i, j) = ((k / 2) % side, (k / 2) / side);
        let (x, y) = (4.0 * i as f64, 4.0 * j as f64);
        let column = k % 2 == 0;
        let (class, name, place, profile, depth) = if column {
            (
                "IFCCOLUMN",
                "column",
                format!("({x:.1},{y:.1},0.)"),
                "IFCRECTANGLEHOLLOWPROFILEDEF(.AREA.,'SHS200x10',$,0.2,0.2,0.01,$,$)",
                3.0,
            )
        } else {
            let profile = if k % 4 == 1 {
                "IFCRECTANGLEHOLLOWPROFILEDEF(.AREA.,'RHS300x150x8',$,0.15,0.3,0.008,$,$)"
            } else {
                "IFCCIRCLEHOLLOWPROFILEDEF(.AREA.,'CHS168x8',$,0.084,0.008)"
            };
            (
                "IFCBEAM",
                "beam",
                format!("({x:.1},{:.1},1.2)", y + 0.1),
                profile,
                3.8,
            )
        };
        let axes = if column { "#14,#15" } else { "#15,#16" };
        out.push_str(&format!(
            "#{id}={class}('{:0>22}',$,'{name} {k}',$,$,#{},#{},$,$);\n\
             #{}=IFCLOCALPLACEMENT(#51,#{});\n#{}=IFCAXIS2PLACEMENT3D(#{},{axes});\n#{}=IFCCARTESIANPOINT({place});\n\
             #{}=IFCPRODUCTDEFINITIONSHAPE($,$,(#{}));\n\
             #{}=IFCSHAPEREPRESENTATION(#13,'Body','SweptSolid',(#{}));\n\
             #{}=IFCEXTRUDEDAREASOLID(#{},#11,#14,{depth:.1});\n#{}={profile};\n",
            format!("S{k}"), id + 1, id + 4, id + 1, id + 2, id + 2, id + 3, id + 3, id + 4, id + 5, id + 5, id + 6, id + 6, id + 7, id + 7,
        ));
        members.push(format!("#{id}"));
    }
    out.push_str(&format!(
        "#63=IFCRELCONTAINEDINSPATIALSTRUCTURE('0Steel0Contained0000000',$,$,$,({}),#50);\nENDSEC;\nEND-ISO-10303-21;\n",
        members.join(",")
    ));
    out
}
