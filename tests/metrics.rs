//! `/metrics` as Prometheus reads it, scraped right after start-up: every
//! family has its `# HELP` and `# TYPE`, is one of `src/metric.rs`'s table,
//! and every series whose label values are known is there at 0, so `rate()`
//! has data from the first scrape. One test in a binary of its own: the
//! recorder is process-wide, and no other test may count before it scrapes.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::Server;
use twinpath::metric::{ALL, Kind, Metric, Values, known_series};

/// One sample line: its series name, labels and value.
#[derive(Debug)]
struct Sample {
    name: String,
    labels: BTreeMap<String, String>,
    value: f64,
}

/// A scrape: `# HELP` and `# TYPE` by family, and the samples.
#[derive(Debug, Default)]
struct Scrape {
    help: BTreeMap<String, String>,
    types: BTreeMap<String, String>,
    samples: Vec<Sample>,
}

fn parse(text: &str) -> Scrape {
    let mut scrape = Scrape::default();
    for line in text.lines().filter(|l| !l.is_empty()) {
        if let Some(rest) = line.strip_prefix("# HELP ") {
            let (name, help) = rest.split_once(' ').expect("HELP has a text");
            let dup = scrape.help.insert(name.to_string(), help.to_string());
            assert!(dup.is_none(), "two HELP lines for {name}");
        } else if let Some(rest) = line.strip_prefix("# TYPE ") {
            let (name, kind) = rest.split_once(' ').expect("TYPE has a type");
            let dup = scrape.types.insert(name.to_string(), kind.to_string());
            assert!(dup.is_none(), "two TYPE lines for {name}");
        } else {
            assert!(!line.starts_with('#'), "an unexpected comment: {line}");
            scrape.samples.push(sample(line));
        }
    }
    scrape
}

/// `name{k="v",...} value`, label values escaped as the text format says.
fn sample(line: &str) -> Sample {
    let end = line.find(['{', ' ']).expect("a sample has a value");
    let name = line[..end].to_string();
    let mut labels = BTreeMap::new();
    let mut rest = &line[end..];
    if let Some(inner) = rest.strip_prefix('{') {
        let mut chars = inner.char_indices();
        let (mut key, mut value, mut in_value) = (String::new(), String::new(), false);
        loop {
            let (i, c) = chars.next().expect("labels close");
            match (in_value, c) {
                (false, '}') => {
                    rest = &inner[i + 1..];
                    break;
                }
                (false, ',') => {}
                (false, '=') => {
                    assert_eq!(chars.next().map(|(_, c)| c), Some('"'), "{line}");
                    in_value = true;
                }
                (false, c) => key.push(c),
                (true, '\\') => match chars.next().map(|(_, c)| c) {
                    Some('n') => value.push('\n'),
                    Some(c) => value.push(c),
                    None => panic!("a dangling escape: {line}"),
                },
                (true, '"') => {
                    labels.insert(std::mem::take(&mut key), std::mem::take(&mut value));
                    in_value = false;
                }
                (true, c) => value.push(c),
            }
        }
    }
    let value = rest.trim().parse().expect("a numeric value");
    Sample {
        name,
        labels,
        value,
    }
}

/// The family a series belongs to: a histogram's `_bucket`, `_sum` and
/// `_count` are its family's.
fn family_of<'a>(scrape: &Scrape, series: &'a str) -> &'a str {
    for suffix in ["_bucket", "_sum", "_count"] {
        if let Some(family) = series.strip_suffix(suffix)
            && scrape.types.get(family).is_some_and(|t| t == "histogram")
        {
            return family;
        }
    }
    series
}

fn table(name: &str) -> &'static Metric {
    ALL.iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("{name} is exposed but not in src/metric.rs's table"))
}

/// Every family exposed is the table's, with its HELP and TYPE, and every
/// sample has exactly its family's labels.
fn check_families(scrape: &Scrape) {
    assert_eq!(
        scrape.help.keys().collect::<Vec<_>>(),
        scrape.types.keys().collect::<Vec<_>>(),
        "every family has both HELP and TYPE"
    );
    for (name, kind) in &scrape.types {
        let m = table(name);
        assert_eq!(kind, m.kind.as_str(), "{name}'s TYPE");
        assert_eq!(scrape.help[name], m.help, "{name}'s HELP");
    }
    for s in &scrape.samples {
        let family = family_of(scrape, &s.name);
        assert!(
            scrape.types.contains_key(family),
            "{} has no TYPE line",
            s.name
        );
        let m = table(family);
        let mut want: BTreeSet<&str> = m.labels.iter().map(|l| l.name).collect();
        if s.name.ends_with("_bucket") && m.kind == Kind::Histogram {
            want.insert("le");
        }
        let got: BTreeSet<&str> = s.labels.keys().map(String::as_str).collect();
        assert_eq!(got, want, "{}'s labels", s.name);
    }
}

/// The samples of `name` whose labels are `labels`.
fn value(scrape: &Scrape, name: &str, labels: &BTreeMap<String, String>) -> Option<f64> {
    scrape
        .samples
        .iter()
        .find(|s| s.name == name && &s.labels == labels)
        .map(|s| s.value)
}

#[tokio::test]
async fn every_family_is_described_and_every_known_series_is_there_at_start() {
    let s = Server::start().await;
    let first = parse(&s.text("/metrics").await);
    check_families(&first);

    let open = |m: &Metric| m.labels.iter().any(|l| l.values == Values::Open);
    for m in ALL.iter().filter(|m| !open(m)) {
        assert!(
            first.types.contains_key(m.name),
            "{} is missing from the first scrape",
            m.name
        );
        for series in known_series(m) {
            let labels: BTreeMap<String, String> = series
                .iter()
                .map(|l| (l.key().to_string(), l.value().to_string()))
                .collect();
            let name = match m.kind {
                Kind::Histogram => format!("{}_count", m.name),
                _ => m.name.to_string(),
            };
            let got = value(&first, &name, &labels)
                .unwrap_or_else(|| panic!("{name}{labels:?} is missing from the first scrape"));
            if m.kind != Kind::Gauge {
                assert_eq!(got, 0.0, "{name}{labels:?} starts at 0");
            }
        }
    }
    let version = BTreeMap::from([("version".to_string(), env!("CARGO_PKG_VERSION").to_string())]);
    assert_eq!(value(&first, "twinpath_build_info", &version), Some(1.0));

    // The first scrape was counted: the families with open labels now have
    // series, described like the rest.
    let second = parse(&s.text("/metrics").await);
    check_families(&second);
    let exposed: Vec<&str> = second.types.keys().map(String::as_str).collect();
    let table: Vec<&str> = {
        let mut names: Vec<&str> = ALL.iter().map(|m| m.name).collect();
        names.sort_unstable();
        names
    };
    assert_eq!(exposed, table, "every family of the table is exposed");
    let scrape = BTreeMap::from([
        ("method".to_string(), "GET".to_string()),
        ("route".to_string(), "/metrics".to_string()),
        ("status".to_string(), "200".to_string()),
    ]);
    assert_eq!(
        value(&second, "twinpath_http_requests_total", &scrape),
        Some(1.0)
    );
}
