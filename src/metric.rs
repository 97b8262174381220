//! The registry of metrics: every family `/metrics` exposes, written once as
//! a table with its type, unit, labels and help. The table's constants are
//! the only way to emit a metric, typed by kind and label count, so nothing
//! is reported that the table lacks. [`handle`] installs the recorder,
//! describes every family (`# HELP`, `# TYPE`) and registers, at 0, every
//! series whose label values are all known, so `rate()` has data from the
//! first scrape. `docs/metrics.md` lists the same table; a test keeps the two
//! equal.

use std::sync::OnceLock;

use metrics::{Label, SharedString, Unit};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

use crate::sensor::SensorKind;

use Values::{Build, Known, Open};

/// What a family is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Only goes up; a family name ends in `_total`.
    Counter,
    /// Goes up and down.
    Gauge,
    /// Samples in buckets, with their sum and count.
    Histogram,
}

impl Kind {
    /// As `# TYPE` spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Counter => "counter",
            Kind::Gauge => "gauge",
            Kind::Histogram => "histogram",
        }
    }
}

/// The values a label takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Values {
    /// Every value it can take: each series is registered at 0 at start.
    Known(&'static [&'static str]),
    /// One value, fixed when the binary was built.
    Build(&'static str),
    /// Values only requests reveal (a route, a status): a series appears
    /// when it is first counted.
    Open,
}

/// One label of a family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelDef {
    /// Its name.
    pub name: &'static str,
    /// The values it takes.
    pub values: Values,
}

/// One family, as the table gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// Its name, as exposed.
    pub name: &'static str,
    /// Counter, gauge or histogram.
    pub kind: Kind,
    /// What it measures in, when it measures something.
    pub unit: Option<Unit>,
    /// Its labels, in the order call sites give their values.
    pub labels: &'static [LabelDef],
    /// A histogram's bucket bounds (empty for the others).
    pub buckets: &'static [f64],
    /// The `# HELP` text.
    pub help: &'static str,
}

macro_rules! handles {
    ($($kind:ident => $macro:ident, $handle:ty;)*) => {$(
        #[doc = concat!("A ", stringify!($macro), " of the table with `N` labels.")]
        #[derive(Debug, Clone, Copy)]
        pub struct $kind<const N: usize> {
            name: &'static str,
            labels: [&'static str; N],
        }

        impl<const N: usize> $kind<N> {
            /// The series with these label values, in the table's order.
            pub fn with<V: Into<SharedString>>(&self, values: [V; N]) -> $handle {
                metrics::$macro!(self.name, labelled(self.labels, values))
            }

            /// Its name.
            pub fn name(&self) -> &'static str {
                self.name
            }
        }

        impl $kind<0> {
            /// The family's one series.
            pub fn get(&self) -> $handle {
                metrics::$macro!(self.name)
            }
        }
    )*};
}

handles! {
    Counter => counter, metrics::Counter;
    Gauge => gauge, metrics::Gauge;
    Histogram => histogram, metrics::Histogram;
}

fn labelled<const N: usize, V: Into<SharedString>>(
    names: [&'static str; N],
    values: [V; N],
) -> Vec<Label> {
    names
        .into_iter()
        .zip(values)
        .map(|(name, value)| Label::new(name, value))
        .collect()
}

macro_rules! one {
    ($x:tt) => {
        1
    };
}

macro_rules! unit {
    (None) => {
        None
    };
    ($unit:ident) => {
        Some(Unit::$unit)
    };
}

macro_rules! buckets {
    () => {
        &[]
    };
    ($buckets:expr) => {
        $buckets
    };
}

macro_rules! metrics_table {
    ($(
        $konst:ident: $kind:ident = $name:literal, $unit:ident,
            [$($label:literal: $values:expr),* $(,)?] $(, buckets $buckets:expr)?,
            $help:literal;
    )*) => {
        $(
            #[doc = concat!("`", $name, "`: ", $help, ".")]
            pub const $konst: $kind<{ 0 $(+ one!($label))* }> =
                $kind { name: $name, labels: [$($label),*] };
        )*

        /// Every family, in the order `docs/metrics.md` lists them.
        pub const ALL: &[Metric] = &[$(Metric {
            name: $name,
            kind: Kind::$kind,
            unit: unit!($unit),
            labels: &[$(LabelDef { name: $label, values: $values }),*],
            buckets: buckets!($($buckets)?),
            help: $help,
        }),*];
    };
}

/// Latencies, 0.5 ms to 10 s.
const SECONDS: &[f64] = &[
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0,
];

/// Cells expanded by a plan's searches, 100 to 10 million (a site holds at
/// most `--max-cells`, 4,194,304 by default).
const CELLS: &[f64] = &[100.0, 1e3, 1e4, 3e4, 1e5, 3e5, 1e6, 3e6, 1e7];

/// Every value of `sensor`, as [`SensorKind::as_str`] spells it.
const SENSORS: &[&str] = &[SensorKind::Lexicon.as_str(), SensorKind::Llm.as_str()];

/// Every value of `algorithm`, as [`crate::planner::Algorithm::as_str`]
/// spells it (a test holds them equal).
const ALGORITHMS: &[&str] = &["mha", "astar", "dijkstra"];

/// Every phase a connection can time out in (`Phase::label` in
/// `server/connections.rs`; a test there holds them equal).
pub const TIMEOUT_PHASES: &[&str] = &["idle", "header", "body", "answering"];

/// This build's version, from `Cargo.toml`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

metrics_table! {
    HTTP_REQUESTS: Counter = "twinpath_http_requests_total", Count,
        ["method": Open, "route": Open, "status": Open],
        "HTTP requests answered, by method, route template and status";
    HTTP_REQUEST_DURATION: Histogram = "twinpath_http_request_duration_seconds", Seconds,
        ["method": Open, "route": Open], buckets SECONDS,
        "Time from a request reaching the router to its answer's headers, by method and route template";
    PLANS: Counter = "twinpath_plans_total", Count,
        ["algorithm": Known(ALGORITHMS)],
        "Plans answered, by the search algorithm asked for";
    PLAN_EXPANSIONS: Histogram = "twinpath_plan_expansions", Count,
        [], buckets CELLS,
        "Cells the searches of one answered plan expanded";
    SEARCH_EXPANSIONS: Counter = "twinpath_search_expansions_total", Count,
        [],
        "Cells expanded by every search, cancelled ones included";
    SEARCH_CANCELLED: Counter = "twinpath_search_cancelled_total", Count,
        [],
        "Searches stopped because their request timed out or its client went away";
    WORK_STOPPED: Counter = "twinpath_work_stopped_total", Count,
        [],
        "Site builds, imports and renders given up because their request timed out or its client went away";
    WORK_QUEUE_DEPTH: Gauge = "twinpath_work_queue_depth", Count,
        [],
        "Jobs waiting for the work pool, read when scraped";
    WORK_RUNNING: Gauge = "twinpath_work_running", Count,
        [],
        "Jobs running on the work pool, read when scraped";
    OVERLOADED: Counter = "twinpath_overloaded_total", Count,
        [],
        "Requests answered 503 overloaded: the work queue, the session's share of it or the render memory budget was full";
    RENDER_MEMORY_AVAILABLE: Gauge = "twinpath_render_memory_available_bytes", Bytes,
        [],
        "Memory left in the budget of renders and decodes in flight, read when scraped";
    SENSOR_CALLS: Counter = "twinpath_sensor_calls_total", Count,
        ["sensor": Known(SENSORS)],
        "Prompts given to a danger sensor to read, by sensor";
    SENSOR_FAILURES: Counter = "twinpath_sensor_failures_total", Count,
        ["sensor": Known(SENSORS)],
        "Prompts a danger sensor gave no reading for, by sensor";
    SESSIONS: Gauge = "twinpath_sessions", Count,
        [],
        "Sessions held, read when scraped";
    EVENT_SUBSCRIBERS: Gauge = "twinpath_event_subscribers", Count,
        [],
        "Event streams open";
    JOURNAL_APPEND: Histogram = "twinpath_journal_append_seconds", Seconds,
        [], buckets SECONDS,
        "Time to append one change to a session's journal, its flush included under --fsync always (with a data directory)";
    JOURNAL_FLUSH_FAILURES: Counter = "twinpath_journal_flush_failures_total", Count,
        [],
        "Journal flushes on the timer that failed (--fsync interval)";
    LOG_CONFLICTS: Counter = "twinpath_log_conflicts_total", Count,
        [],
        "Writes to the replicated log tried again because another replica appended first";
    CONNECTIONS_OPEN: Gauge = "twinpath_connections_open", Count,
        [],
        "Connections open";
    CONNECTIONS_TIMED_OUT: Counter = "twinpath_connections_timed_out_total", Count,
        ["phase": Known(TIMEOUT_PHASES)],
        "Connections closed past their phase's deadline, by phase";
    CONNECTIONS_EVICTED: Counter = "twinpath_connections_evicted_total", Count,
        [],
        "Quiet connections closed to make room for a new one at the connection cap";
    CONNECTIONS_REFUSED: Counter = "twinpath_connections_refused_total", Count,
        [],
        "New connections closed at once at the connection cap, every open one being busy";
    UPLOADS_REFUSED: Counter = "twinpath_uploads_refused_total", Count,
        [],
        "Requests answered 503 before their body was read, that many bodies arriving already (--max-uploads)";
    ACCEPT_ERRORS: Counter = "twinpath_accept_errors_total", Count,
        [],
        "Accepts that failed, running out of file descriptors among other causes";
    BUILD_INFO: Gauge = "twinpath_build_info", None,
        ["version": Build(VERSION)],
        "Always 1; its labels name this build";
}

/// The process-wide Prometheus recorder, installed once and shared by every
/// app (tests start several in one process): every family described, and
/// every series whose label values are all known registered at 0
/// (`twinpath_build_info` at 1).
pub fn handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let mut builder = PrometheusBuilder::new();
            for m in ALL.iter().filter(|m| m.kind == Kind::Histogram) {
                builder = builder
                    .set_buckets_for_metric(Matcher::Full(m.name.to_string()), m.buckets)
                    .expect("every histogram of the table has buckets");
            }
            let handle = builder
                .install_recorder()
                .expect("no other metrics recorder is installed");
            for m in ALL {
                describe(m);
                for labels in known_series(m) {
                    match m.kind {
                        Kind::Counter => drop(metrics::counter!(m.name, labels)),
                        Kind::Gauge => drop(metrics::gauge!(m.name, labels)),
                        Kind::Histogram => drop(metrics::histogram!(m.name, labels)),
                    }
                }
            }
            BUILD_INFO.with([VERSION]).set(1.0);
            handle
        })
        .clone()
}

fn describe(m: &Metric) {
    match (m.kind, m.unit) {
        (Kind::Counter, Some(unit)) => metrics::describe_counter!(m.name, unit, m.help),
        (Kind::Counter, None) => metrics::describe_counter!(m.name, m.help),
        (Kind::Gauge, Some(unit)) => metrics::describe_gauge!(m.name, unit, m.help),
        (Kind::Gauge, None) => metrics::describe_gauge!(m.name, m.help),
        (Kind::Histogram, Some(unit)) => metrics::describe_histogram!(m.name, unit, m.help),
        (Kind::Histogram, None) => metrics::describe_histogram!(m.name, m.help),
    }
}

/// Every series of `m` that exists before anything is counted: each
/// combination of its labels' values, or none when a label is open.
pub fn known_series(m: &Metric) -> Vec<Vec<Label>> {
    let mut series = vec![Vec::new()];
    for label in m.labels {
        let values: &[&'static str] = match &label.values {
            Known(values) => values,
            Build(value) => std::slice::from_ref(value),
            Open => return Vec::new(),
        };
        series = series
            .into_iter()
            .flat_map(|set: Vec<Label>| {
                values.iter().map(move |v| {
                    let mut set = set.clone();
                    set.push(Label::new(label.name, *v));
                    set
                })
            })
            .collect();
    }
    series
}

impl Metric {
    /// Its row in `docs/metrics.md`'s table.
    pub fn doc_row(&self) -> String {
        let unit = self.unit.map_or("—", |u| u.as_str());
        let labels = if self.labels.is_empty() {
            "—".to_string()
        } else {
            self.labels
                .iter()
                .map(|l| match l.values {
                    Known(values) => {
                        let values: Vec<String> = values.iter().map(|v| format!("`{v}`")).collect();
                        format!("`{}` ({})", l.name, values.join(", "))
                    }
                    Build(_) => format!("`{}` (this build's)", l.name),
                    Open => format!("`{}`", l.name),
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "| `{}` | {} | {unit} | {labels} | {} |",
            self.name,
            self.kind.as_str(),
            self.help
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn docs_list_exactly_the_table() {
        let listed: Vec<&str> = include_str!("../docs/metrics.md")
            .lines()
            .filter(|l| l.starts_with("| `twinpath_"))
            .collect();
        let table: Vec<String> = ALL.iter().map(Metric::doc_row).collect();
        assert_eq!(
            listed,
            table,
            "docs/metrics.md's table differs from src/metric.rs; its rows should read:\n{}",
            table.join("\n")
        );
    }

    #[test]
    fn names_are_unique_and_follow_the_conventions() {
        let mut names: Vec<&str> = ALL.iter().map(|m| m.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), ALL.len(), "a name is in the table twice");
        for m in ALL {
            assert!(m.name.starts_with("twinpath_"), "{}", m.name);
            assert_eq!(
                m.name.ends_with("_total"),
                m.kind == Kind::Counter,
                "{}: counters, and only counters, end in _total",
                m.name
            );
            assert_eq!(
                m.buckets.is_empty(),
                m.kind != Kind::Histogram,
                "{}: histograms, and only histograms, have buckets",
                m.name
            );
            assert!(m.buckets.is_sorted(), "{}: buckets ascend", m.name);
            assert!(
                !m.help.contains(['\n', '\\', '|']) && !m.help.ends_with('.'),
                "{}: help is one line, no pipe, no full stop",
                m.name
            );
            if m.unit == Some(Unit::Seconds) || m.unit == Some(Unit::Bytes) {
                let unit = m.unit.unwrap().as_str();
                assert!(m.name.ends_with(unit), "{}: named for its unit", m.name);
            }
        }
    }

    #[test]
    fn label_values_are_the_ones_emitted() {
        use crate::planner::Algorithm;
        // A new variant fails to compile here until it is added to the list.
        let every = |a: Algorithm| match a {
            Algorithm::Mha | Algorithm::Astar | Algorithm::Dijkstra => a.as_str(),
        };
        let algorithms: Vec<&str> = [Algorithm::Mha, Algorithm::Astar, Algorithm::Dijkstra]
            .into_iter()
            .map(every)
            .collect();
        assert_eq!(algorithms, ALGORITHMS);
        let sensors = |s: SensorKind| match s {
            SensorKind::Lexicon | SensorKind::Llm => s.as_str(),
        };
        let kinds: Vec<&str> = [SensorKind::Lexicon, SensorKind::Llm]
            .into_iter()
            .map(sensors)
            .collect();
        assert_eq!(kinds, SENSORS);
    }

    #[test]
    fn only_the_table_emits_metrics() {
        fn walk(dir: &std::path::Path, found: &mut Vec<String>) {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    walk(&path, found);
                } else if path.extension().is_some_and(|e| e == "rs")
                    && !path.ends_with("src/metric.rs")
                {
                    let text = std::fs::read_to_string(&path).unwrap();
                    for needle in ["counter!", "gauge!", "histogram!", "describe_"] {
                        if text.contains(needle) {
                            found.push(format!("{} uses {needle}", path.display()));
                        }
                    }
                }
            }
        }
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut found = Vec::new();
        walk(&root.join("src"), &mut found);
        assert!(
            found.is_empty(),
            "metrics are emitted through src/metric.rs's constants only: {found:#?}"
        );
    }

    #[test]
    fn known_series_are_every_combination() {
        let plans = known_series(ALL.iter().find(|m| m.name == PLANS.name()).unwrap());
        assert_eq!(plans.len(), ALGORITHMS.len());
        assert!(known_series(&ALL[0]).is_empty(), "open labels: no series");
        let sessions = known_series(ALL.iter().find(|m| m.name == SESSIONS.name()).unwrap());
        assert_eq!(sessions, vec![Vec::<Label>::new()]);
    }
}
