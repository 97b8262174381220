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
use twinpath::formats::{self, ImportOptions, geojson, nav2};
use twinpath::grid::Connectivity;
use twinpath::planner::{Algorithm, CostModel, Gamma, Heuristic, Scratch, SearchParams, Weight};
use twinpath::scenario;
use twinpath::sensor::{Lexicon, ObstacleBrief};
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
    /// Where: a file for `geojson` (default standard output), a directory for
    /// `nav2` (it receives map.yaml and map.pgm).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ConvertTo {
    Geojson,
    Nav2,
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
    /// Print JSON (the HTTP contract's field names) instead of a table.
    #[arg(long)]
    json: bool,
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
    tokio::runtime::Runtime::new()?.block_on(twinpath::api::serve(config))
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
    path: Vec<[f64; 2]>,
    metrics: twinpath::planner::metrics::Metrics,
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
/// none (`.json`), by its content: an IFC model's ground floor at the default
/// band, its warnings printed.
fn read_site(path: &std::path::Path) -> Result<twinpath::site::Site> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy());
    let site = formats::detect(None, name.as_deref(), &bytes)
        .and_then(|format| formats::import(format, &bytes, &ImportOptions::default()))
        .and_then(|import| {
            // Elements that could not be cut are named, never dropped silently.
            for w in import.report.ifc.iter().flat_map(|i| &i.warnings) {
                eprintln!("warning: {} {}: {}", w.class, w.global_id, w.reason);
            }
            import.build()
        });
    site.map(|(site, _)| site)
        .with_context(|| format!("site {}", path.display()))
}

fn convert(args: ConvertArgs) -> Result<()> {
    let site = read_site(&args.site)?;
    match args.to {
        ConvertTo::Geojson => {
            let text = geojson::write(&site, |_| serde_json::Map::new()).to_string();
            match &args.out {
                Some(path) => std::fs::write(path, text)
                    .with_context(|| format!("writing {}", path.display()))?,
                None => println!("{text}"),
            }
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
    let site = read_site(&args.site)?;
    let settings = args.settings()?;
    let mut twin = settings.twin(site);
    let trust = settings.trust;
    if let Some(text) = args.prompt.as_deref().filter(|t| !t.trim().is_empty()) {
        let briefs = ObstacleBrief::all(twin.site());
        let read: Vec<(usize, Score)> = Lexicon
            .assess(text, &briefs)
            .iter()
            .enumerate()
            .map(|(i, a)| Score::new(a.score).map(|s| (i, s)))
            .collect::<Result<_, _>>()?;
        twin.fuse(&read, trust);
    }
    let readings = parse_scores(&twin, &args.scores)?;
    twin.fuse(&readings, trust);
    let params = settings.search;
    let mut scratch = Scratch::new();
    let planned = twin.plan(args.start, args.goal, &params, &mut scratch)?;
    let baseline = twin.plan(args.start, args.goal, &params.baseline(), &mut scratch)?;
    let out = PlanOutput {
        path: planned.path,
        metrics: planned.metrics,
        baseline,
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
        "{:<12} {:>8} {:>9} {:>9} {:>10} {:>10} {:>9}",
        "path", "length", "min clr", "mean clr", "cost", "expanded", "ms"
    );
    for (name, m) in [
        ("planned", &out.metrics),
        ("A* baseline", &out.baseline.metrics),
    ] {
        println!(
            "{:<12} {:>8.2} {:>9} {:>9} {:>10.3} {:>10} {:>9.2}",
            name,
            m.length,
            opt(m.min_clearance),
            opt(m.mean_clearance),
            m.cost,
            m.expansions,
            m.millis
        );
    }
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
