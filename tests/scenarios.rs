//! Golden and direction tests of the paper's three scenarios, and the
//! calibration check of the defaults on synthetic rooms.
//!
//! The golden file `fixtures/golden/demo.json` holds the figures `twinpath demo`
//! printed when the defaults were chosen; regenerate it with
//! `TWINPATH_BLESS=1 cargo test --test scenarios` after a deliberate change.

use std::collections::BTreeMap;

use twinpath::field::InfluenceRadius;
use twinpath::planner::{Algorithm, SearchParams};
use twinpath::scenario::{self, Row};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/golden/demo.json");

fn all_rows() -> BTreeMap<String, Vec<Row>> {
    scenario::scenarios()
        .iter()
        .map(|s| {
            (
                s.name.clone(),
                scenario::run(s, &SearchParams::default(), InfluenceRadius::default()).unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_papers_directions_hold_on_every_scenario() {
    for (name, rows) in all_rows() {
        let (calm, alarmed, baseline) = (&rows[0].metrics, &rows[1].metrics, &rows[2].metrics);
        assert!(
            alarmed.length > 1.02 * calm.length,
            "{name}: alarmed path not longer"
        );
        assert!(
            alarmed.mean_clearance > calm.mean_clearance,
            "{name}: alarmed path not clearer"
        );
        assert!(
            calm.length <= 1.05 * baseline.length,
            "{name}: calm path strays from the baseline"
        );
        assert!(
            baseline.length <= calm.length + 1e-9,
            "{name}: baseline is not the shortest"
        );
        assert_eq!(rows[2].variant, "A* baseline");
    }
}

#[test]
fn posteriors_are_the_papers() {
    // (1 + 5s) / 7 for each scored family; unscored families keep the prior 0.5.
    for s in scenario::scenarios() {
        let rows = scenario::run(&s, &SearchParams::default(), InfluenceRadius::default()).unwrap();
        assert!(rows.last().unwrap().posteriors.is_empty());
        for (v, row) in s.variants.iter().zip(&rows) {
            for (family, mean) in &row.posteriors {
                let expected = v.scores.get(family).map_or(0.5, |s| (1.0 + 5.0 * s) / 7.0);
                assert!(
                    (mean - expected).abs() < 1e-12,
                    "{}/{}/{family}",
                    s.name,
                    v.name
                );
            }
        }
    }
}

#[test]
fn figures_match_the_golden_file() {
    let rows = all_rows();
    let figures: BTreeMap<&String, Vec<serde_json::Value>> = rows
        .iter()
        .map(|(name, rows)| {
            let v = rows
                .iter()
                .map(|r| {
                    let m = &r.metrics;
                    serde_json::json!({"variant": r.variant, "length": m.length, "min_clearance": m.min_clearance,
                                       "mean_clearance": m.mean_clearance, "cost": m.cost, "cells": r.path.len()})
                })
                .collect();
            (name, v)
        })
        .collect();
    let now = serde_json::to_value(&figures).unwrap();
    if std::env::var_os("TWINPATH_BLESS").is_some() {
        std::fs::create_dir_all(std::path::Path::new(GOLDEN).parent().unwrap()).unwrap();
        std::fs::write(GOLDEN, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
    }
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(GOLDEN).unwrap()).unwrap();
    assert_close(&golden, &now, "");
}

fn assert_close(golden: &serde_json::Value, now: &serde_json::Value, at: &str) {
    use serde_json::Value::*;
    match (golden, now) {
        (Number(a), Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                "{at}: golden {a}, now {b}"
            );
        }
        (Array(a), Array(b)) => {
            assert_eq!(a.len(), b.len(), "{at}: length");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Object(a), Object(b)) => {
            assert_eq!(
                a.keys().collect::<Vec<_>>(),
                b.keys().collect::<Vec<_>>(),
                "{at}: keys"
            );
            for (k, x) in a {
                assert_close(x, &b[k], &format!("{at}.{k}"));
            }
        }
        (a, b) => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn defaults_hold_the_directions_on_synthetic_rooms() {
    // The calibration of `docs/method.md`: on 60 seeded rooms the defaults hold the
    // directions in 44 of the 56 valid ones under A* (the cost's optimum) and
    // 40 under the default MHA*; a change that loses more than a few is a
    // change of behaviour, not of numbers.
    for (algorithm, floor) in [(Algorithm::Astar, 75), (Algorithm::Mha, 68)] {
        let params = SearchParams {
            algorithm,
            ..Default::default()
        };
        let results: Vec<_> = (0..60)
            .filter_map(scenario::room)
            .filter_map(|room| scenario::directions(&room, &params, InfluenceRadius::default()))
            .collect();
        let held = results.iter().filter(|d| d.hold()).count();
        assert!(
            results.len() >= 50,
            "only {} rooms were plannable",
            results.len()
        );
        assert!(
            held * 100 >= results.len() * floor,
            "{algorithm:?}: directions held in {held} of {}",
            results.len()
        );
        // Where they do not, the alarmed path still keeps its distance.
        let clearer = results
            .iter()
            .filter(|d| d.alarmed_clearance >= d.calm_clearance)
            .count();
        eprintln!(
            "{algorithm:?}: held {held}, clearer {clearer} of {}",
            results.len()
        );
        assert!(
            clearer * 100 >= results.len() * 85,
            "{algorithm:?}: clearer in {clearer} of {}",
            results.len()
        );
    }
}
