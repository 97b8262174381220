//! The `twinpath` command line: `serve` runs the HTTP service, `healthcheck`
//! probes it (for container health checks), `demo` reproduces the paper's
//! scenarios, `plan` plans once offline on a site file.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use serde::Serialize;

use twinpath::belief::{Score, Trust};
use twinpath::field::InfluenceRadius;
use twinpath::formats::ifc::{Band, IfcOptions};
use twinpath::formats::{self, ImportOptions, geojson, native, nav2};
use twinpath::grid::Connectivity;
use twinpath::planner::exposure::Exposure;
use twinpath::planner::{Algorithm, CostModel, Gamma, Heuristic, Scratch, SearchParams, Weight};
use twinpath::safety::keepout::{Above, KeepoutDistance};
use twinpath::safety::{self, Keepout, MaxDetour, MaxRisk, Refusal, Searcher};
use twinpath::scenario;
use twinpath::sensor::{Lexicon, ObstacleBrief, Unmentioned};
use twinpath::site::Point;
use twinpath::store::{Settings, SettingsPatch};
use twinpath::twin::{BeliefState, Plan, Twin};

#[derive(Parser)]
#[command(
    name = "twinpath",
    version,
    about = "Danger-aware path planning for construction-site robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP service.
    Serve(Box<twinpath::config::ServeConfig>),
    /// Exit 0 when the service at --url answers /healthz, else 1.
    Healthcheck {
        /// Base URL of the service; by default the address `serve` would bind.
        #[arg(long, env = "TWINPATH_HEALTHCHECK_URL")]
        url: Option<String>,
        /// Address `serve` binds, to derive the URL from.
        #[arg(long, env = "TWINPATH_BIND", default_value = "127.0.0.1:8080")]
        bind: std::net::SocketAddr,
    },
    /// Run the paper's three scenarios and print their tables.
    Demo {
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// Plan one path on a site file, offline.
    Plan(PlanArgs),
    /// Convert a site file: any site format in, GeoJSON or a Nav2 map out.
    Convert(ConvertArgs),
}

#[derive(clap::Args)]
struct ConvertArgs {
    /// Site file: native JSON, GeoJSON, IFC or a zipped Nav2 map, by its
    /// extension (`.geojson`, `.ifc`, `.zip`) or else its content.
    site: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    to: ConvertTo,
    /// Where: a file for `geojson` and `native` (default standard output), a
    /// directory for `nav2` (it receives map.yaml and map.pgm).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    cut: CutArgs,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ConvertTo {
    /// GeoJSON (RFC 7946), in site metres.
    Geojson,
    /// A Nav2 map: map.yaml and map.pgm.
    Nav2,
    /// Native site JSON, every setting explicit: reads back as the same site.
    Native,
}

/// Where an IFC model is cut and whether its spaces are zones, as the HTTP
/// upload's `storey`, `band_low`, `band_high` and `spaces` queries; other
/// formats ignore it.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct CutArgs {
    /// IFC: the storey to cut, by name or elevation in metres [default: the
    /// one nearest 0 that holds elements].
    #[arg(long)]
    storey: Option<String>,
    /// IFC: the robot's height band above the storey, metres: LOW,HIGH
    /// [default: 0.05,1.8].
    #[arg(long, value_parser = parse_band, allow_hyphen_values = true)]
    band: Option<Band>,
    /// IFC: whether the storey's spaces become zones, which cost nothing
    /// until evidence raises them (they name each element's room either
    /// way) [default: true].
    #[arg(long, value_name = "true|false")]
    spaces: Option<bool>,
}

impl CutArgs {
    /// The import options these flags give.
    fn options(&self) -> ImportOptions {
        ImportOptions {
            ifc: IfcOptions {
                band: self.band.unwrap_or_default(),
                storey: self.storey.clone(),
                spaces: self.spaces.unwrap_or(IfcOptions::default().spaces),
            },
            ..ImportOptions::default()
        }
    }
}

fn parse_band(s: &str) -> Result<Band, String> {
    let p = parse_point(s).map_err(|_| format!("expected LOW,HIGH metres, got `{s}`"))?;
    Band::new(p.x, p.y).map_err(|e| e.to_string())
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct PlanArgs {
    /// Site file: native JSON, GeoJSON, IFC or a zipped Nav2 map, by its
    /// extension (`.geojson`, `.ifc`, `.zip`) or else its content.
    #[arg(long)]
    site: PathBuf,
    /// Start, metres: X,Y.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    start: Point,
    /// Goal, metres: X,Y.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    goal: Point,
    /// Danger scores to fuse first: ID=S,ID=S (S in [0, 1]).
    #[arg(long, value_delimiter = ',')]
    scores: Vec<String>,
    /// A site prompt to read with the embedded sensor and fuse first (before
    /// any --scores).
    #[arg(long)]
    prompt: Option<String>,
    /// What --prompt fuses for the obstacles it does not concern: skip
    /// (nothing: silence is not evidence) or base-rate (their base rate, as
    /// the paper scores every obstacle) [default: skip].
    #[arg(long, value_parser = named::<Unmentioned>)]
    unmentioned: Option<Unmentioned>,
    /// Trust N of those scores [default: 5].
    #[arg(long, value_parser = number(Trust::new))]
    trust: Option<Trust>,
    /// Search algorithm: mha, astar or dijkstra [default: mha].
    #[arg(long, value_parser = named::<Algorithm>)]
    algorithm: Option<Algorithm>,
    /// Weight γ of the potential in the step cost [default: 3].
    #[arg(long, value_parser = number(Gamma::new))]
    gamma: Option<Gamma>,
    /// Heuristic inflation w1 (>= 1) [default: 1].
    #[arg(long, value_parser = number(|w| Weight::new("w1", w)))]
    w1: Option<Weight>,
    /// Informed-queue factor w2 (>= 1) [default: 2].
    #[arg(long, value_parser = number(|w| Weight::new("w2", w)))]
    w2: Option<Weight>,
    /// The informed queue's heuristic (MHA* only): guided (h1 = h0 + F, the
    /// octile distance left plus the potential at the cell) or potential
    /// (the paper's h1 = F) [default: guided].
    #[arg(long, value_parser = named::<Heuristic>)]
    heuristic: Option<Heuristic>,
    /// How the potential enters a step's cost: per-metre or per-cell
    /// [default: per-metre].
    #[arg(long, value_parser = named::<CostModel>)]
    cost_model: Option<CostModel>,
    /// Moves between cells: 8 (with diagonals, no corner cutting) or 4
    /// [default: 8].
    #[arg(long, value_parser = named::<Connectivity>)]
    connectivity: Option<Connectivity>,
    /// Cut-off of each repulsive term, metres [default: 0.6].
    #[arg(long, value_parser = number(InfluenceRadius::new))]
    influence_radius: Option<InfluenceRadius>,
    /// Risk budget: a plan whose risk is over it gives way to a detour that
    /// meets it, or is refused [default: none].
    #[arg(long, value_parser = number(MaxRisk::new))]
    max_risk: Option<MaxRisk>,
    /// Longest detour the budget may ask for, a multiple of the shortest
    /// path [default: 3].
    #[arg(long, value_parser = number(MaxDetour::new))]
    max_detour: Option<MaxDetour>,
    /// Keep-out zones: ABOVE,DISTANCE (obstacles whose mean is at least
    /// ABOVE block every cell within DISTANCE metres plus the robot radius).
    #[arg(long, value_parser = parse_keepout)]
    keepout: Option<Keepout>,
    /// Print JSON (the HTTP contract's field names) instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    cut: CutArgs,
}

impl PlanArgs {
    /// The settings the flags give, on top of a session's defaults: the
    /// same patch, applied in the same place, as an HTTP session's.
    fn settings(&self) -> Result<Settings> {
        let patch = SettingsPatch {
            trust: self.trust,
            gamma: self.gamma,
            w1: self.w1,
            w2: self.w2,
            cost_model: self.cost_model,
            influence_radius: self.influence_radius,
            connectivity: self.connectivity,
            algorithm: self.algorithm,
            heuristic: self.heuristic,
            max_risk: self.max_risk,
            max_detour: self.max_detour,
            keepout: self.keepout,
            unmentioned: self.unmentioned,
            ..SettingsPatch::default()
        };
        Ok(patch.apply(Settings::default())?)
    }
}

/// A numeric flag, checked by its parameter's own constructor.
fn number<T, E: std::fmt::Display>(
    new: impl Fn(f64) -> Result<T, E> + Clone + Send + Sync + 'static,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a number"))?;
        new(v).map_err(|e| e.to_string())
    }
}

/// A named choice, spelled as the HTTP API spells it (`per_metre`, `8`), or
/// with `-` for `_` as flags are usually written.
fn named<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, String> {
    serde_json::from_str(s)
        .or_else(|_| serde_json::from_value(serde_json::Value::String(s.replace('-', "_"))))
        .map_err(|e: serde_json::Error| e.to_string())
}

fn parse_keepout(s: &str) -> Result<Keepout, String> {
    let (above, distance) = s
        .split_once(',')
        .ok_or_else(|| format!("expected ABOVE,DISTANCE, got `{s}`"))?;
    Ok(Keepout {
        above: number(Above::new)(above)?,
        distance: number(KeepoutDistance::new)(distance)?,
    })
}

fn parse_point(s: &str) -> Result<Point, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!("expected X,Y, got `{s}`"));
    };
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` is not a finite number"))
    };
    Ok(Point::new(num(x)?, num(y)?))
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("twinpath: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Serve(config) => serve(*config),
        Command::Healthcheck { url, bind } => healthcheck(url, bind),
        Command::Demo { json } => demo(json),
        Command::Plan(args) => plan(args),
        Command::Convert(args) => convert(args),
    }
}

fn serve(config: twinpath::config::ServeConfig) -> Result<()> {
    init_logging(config.log_format);
    tokio::runtime::Runtime::new()?.block_on(twinpath::server::serve(config))
}

fn init_logging(format: twinpath::config::LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // Colours only for a person at a terminal: a file, a pipe or a container
    // log gets plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    match format {
        twinpath::config::LogFormat::Json => builder.json().init(),
        twinpath::config::LogFormat::Text => builder.init(),
    }
}

fn healthcheck(url: Option<String>, bind: std::net::SocketAddr) -> Result<()> {
    let url = url.unwrap_or_else(|| {
        // A wildcard bind is reached on loopback.
        let ip = if bind.ip().is_unspecified() {
            "127.0.0.1".parse().expect("loopback")
        } else {
            bind.ip()
        };
        format!("http://{}", std::net::SocketAddr::new(ip, bind.port()))
    });
    let probe = async {
        let client = reqwest::Client::builder()
            .timeout(std::time::Duration::from_secs(3))
            .build()?;
        let r = client
            .get(format!("{}/healthz", url.trim_end_matches('/')))
            .send()
            .await?;
        anyhow::ensure!(
            r.status().is_success(),
            "{url}/healthz answered {}",
            r.status()
        );
        let body: serde_json::Value = r.json().await?;
        // Degraded is alive: NATS out of reach is not mended by a restart.
        if body["status"] == "degraded" {
            eprintln!("twinpath: degraded: {}", body["detail"]);
            return Ok(());
        }
        anyhow::ensure!(body["status"] == "ok", "{url}/healthz said {body}");
        Ok(())
    };
    match tokio::runtime::Runtime::new()?.block_on(probe) {
        Ok(()) => Ok(()),
        Err(e) => {
            eprintln!("twinpath: unhealthy: {e:#}");
            std::process::exit(1)
        }
    }
}

fn demo(json: bool) -> Result<()> {
    let params = SearchParams::default();
    let mut all = Vec::new();
    for s in scenario::scenarios() {
        let rows = scenario::run(&s, &params, InfluenceRadius::default())?;
        if json {
            all.push(serde_json::json!({"scenario": s.name, "rows": rows}));
        } else {
            println!("{}", scenario::table(&s, &rows));
        }
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&all)?);
    }
    Ok(())
}

#[derive(Serialize)]
struct PlanOutput {
    #[serde(flatten)]
    plan: Plan,
    algorithm: twinpath::planner::Algorithm,
    detour: bool,
    keepout: Vec<String>,
    baseline: Plan,
    obstacles: Vec<ObstacleOutput>,
}

#[derive(Serialize)]
struct ObstacleOutput {
    id: String,
    family: String,
    #[serde(flatten)]
    belief: BeliefState,
}

/// A site file in any format, named by its extension or, where that names
/// none (`.json`), by its content: an IFC model cut where `options` say, its
/// warnings printed.
fn read_site(path: &std::path::Path, options: &ImportOptions) -> Result<twinpath::site::Site> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy());
    let site = formats::detect(None, name.as_deref(), &bytes)
        .and_then(|format| formats::import(format, &bytes, options))
        .and_then(|import| {
            // Elements that could not be cut are named, never dropped silently.
            for w in import.report.ifc.iter().flat_map(|i| &i.warnings) {
                let line = w.line.map(|l| format!("line {l}, ")).unwrap_or_default();
                let entity = w
                    .entity
                    .map(|e| format!("entity #{e} "))
                    .unwrap_or_default();
                eprintln!(
                    "warning: {line}{entity}{} {}: {}",
                    w.class, w.global_id, w.reason
                );
            }
            import.build()
        });
    site.map(|(site, _)| site)
        .with_context(|| format!("site {}", path.display()))
}

fn convert(args: ConvertArgs) -> Result<()> {
    let site = read_site(&args.site, &args.cut.options())?;
    let write = |text: String| -> Result<()> {
        match &args.out {
            Some(path) => {
                std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
            }
            None => {
                println!("{text}");
                Ok(())
            }
        }
    };
    match args.to {
        ConvertTo::Geojson => write(geojson::write(&site, |_| serde_json::Map::new()).to_string())?,
        ConvertTo::Native => {
            if site.base().is_some() {
                bail!("a site over a Nav2 map has no native JSON form: convert it --to nav2");
            }
            write(serde_json::to_string_pretty(&native::write(&site))?)?
        }
        ConvertTo::Nav2 => {
            let dir = args
                .out
                .as_ref()
                .ok_or_else(|| anyhow!("--to nav2 needs --out DIR"))?;
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let grid = twinpath::grid::Grid::for_site(&site);
            let occupancy = twinpath::grid::Occupancy::footprints(&grid, &site);
            std::fs::write(dir.join("map.yaml"), nav2::map_yaml(&grid, "map.pgm"))?;
            std::fs::write(dir.join("map.pgm"), nav2::occupancy_pgm(&grid, &occupancy))?;
        }
    }
    Ok(())
}

fn plan(args: PlanArgs) -> Result<()> {
    let site = read_site(&args.site, &args.cut.options())?;
    let settings = args.settings()?;
    let mut twin = settings.twin(site);
    let trust = settings.trust;
    if let Some(text) = args.prompt.as_deref().filter(|t| !t.trim().is_empty()) {
        let briefs = ObstacleBrief::all(twin.site());
        let every = settings.unmentioned == Unmentioned::BaseRate;
        let read: Vec<(usize, Score)> = Lexicon
            .assess(text, &briefs)
            .iter()
            .enumerate()
            .filter(|(_, a)| a.concerned || every)
            .map(|(i, a)| Score::new(a.score).map(|s| (i, s)))
            .collect::<Result<_, _>>()?;
        twin.fuse(&read, trust);
    }
    let readings = parse_scores(&twin, &args.scores)?;
    twin.fuse(&readings, trust);
    let params = settings.search;
    let mut scratch = Scratch::new();
    let never = twinpath::stop::Stop::never();
    let mut searcher = Searcher::new(&mut scratch, &never);
    let ends = (args.start, args.goal);
    let verdict = safety::assess(
        &twin,
        ends,
        &params,
        &settings.safety,
        true,
        None,
        &mut searcher,
    )
    .map_err(|r| refusal(&twin, r))?;
    let ids = |v: &[usize]| -> Vec<String> {
        v.iter()
            .map(|&i| twin.site().obstacles()[i].id.clone())
            .collect()
    };
    let out = PlanOutput {
        keepout: ids(&verdict.keepout),
        plan: verdict.plan,
        algorithm: verdict.algorithm,
        detour: verdict.detour,
        baseline: verdict.baseline.context("the baseline was asked for")?,
        obstacles: twin
            .site()
            .obstacles()
            .iter()
            .enumerate()
            .map(|(i, o)| ObstacleOutput {
                id: o.id.clone(),
                family: o.family.clone(),
                belief: twin.belief_state(i),
            })
            .collect(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_plan(&out);
    }
    Ok(())
}

/// A refused plan as an error that says why.
fn refusal(twin: &Twin, r: Refusal) -> anyhow::Error {
    let id = |i: usize| twin.site().obstacles()[i].id.clone();
    match r {
        Refusal::KeptOut(k) if k.blocked_by.is_empty() => k.error.into(),
        Refusal::KeptOut(k) => {
            let by: Vec<String> = k.blocked_by.iter().map(|&i| id(i)).collect();
            anyhow!("{}: kept out by {}", k.error, by.join(", "))
        }
        Refusal::TooDangerous(d) => {
            let named: Vec<String> = d
                .obstacles
                .iter()
                .map(|o| format!("{} (exposure {:.3}, mean {:.3})", o.id, o.exposure, o.mean))
                .collect();
            anyhow!(
                "route too dangerous: the least risky route found has risk {:.3}, over the budget of {:.3}; most exposed: {}",
                d.risk,
                d.max_risk,
                named.join(", ")
            )
        }
    }
}

fn print_exposure(exposure: &[Exposure]) {
    if exposure.is_empty() {
        return;
    }
    println!(
        "\n{:<16} {:>6} {:>8} {:>7} {:>9}",
        "exposed to", "mean", "closest", "within", "exposure"
    );
    for e in exposure {
        println!(
            "{:<16} {:>6.3} {:>8.3} {:>7.2} {:>9.4}",
            e.id, e.mean, e.closest, e.within, e.exposure
        );
    }
}

fn parse_scores(twin: &Twin, raw: &[String]) -> Result<Vec<(usize, Score)>> {
    raw.iter()
        .filter(|s| !s.trim().is_empty())
        .map(|item| {
            let (id, value) = item
                .split_once('=')
                .ok_or_else(|| anyhow!("score `{item}` is not ID=S"))?;
            let index = twin
                .site()
                .index_of(id.trim())
                .ok_or_else(|| anyhow!("no obstacle has id `{}`", id.trim()))?;
            let value: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("score of `{id}`"))?;
            Ok((index, Score::new(value)?))
        })
        .collect::<Result<Vec<_>>>()
        .and_then(|readings| {
            let mut ids: Vec<usize> = readings.iter().map(|r| r.0).collect();
            ids.sort_unstable();
            if ids.windows(2).any(|w| w[0] == w[1]) {
                bail!("an obstacle is scored twice");
            }
            Ok(readings)
        })
}

fn print_plan(out: &PlanOutput) {
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    println!(
        "{:<12} {:>8} {:>9} {:>9} {:>10} {:>7} {:>10} {:>9}",
        "path", "length", "min clr", "mean clr", "cost", "risk", "expanded", "ms"
    );
    let planned = if out.detour { "detour" } else { "planned" };
    for (name, p) in [(planned, &out.plan), ("A* baseline", &out.baseline)] {
        let m = &p.metrics;
        println!(
            "{:<12} {:>8.2} {:>9} {:>9} {:>10.3} {:>7.3} {:>10} {:>9.2}",
            name,
            m.length,
            opt(m.min_clearance),
            opt(m.mean_clearance),
            m.cost,
            p.exposure.risk,
            m.expansions,
            m.millis
        );
    }
    if !out.keepout.is_empty() {
        println!("\nkeep-out: {}", out.keepout.join(", "));
    }
    print_exposure(&out.plan.exposure.exposure);
    println!(
        "\n{:<16} {:<20} {:>7} {:>7} {:>6} {:>6}",
        "obstacle", "family", "alpha", "beta", "mean", "gain"
    );
    for o in &out.obstacles {
        let b = &o.belief;
        println!(
            "{:<16} {:<20} {:>7.2} {:>7.2} {:>6.3} {:>6.3}",
            o.id, o.family, b.alpha, b.beta, b.mean, b.gain
        );
    }
}
