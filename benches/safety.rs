//! Criterion benchmarks of safety verdicts: the exposure report of a plan
//! against the search that found it (the three fixtures, and MHA* corner to
//! corner on the 2000 × 2000 bench site), and a `route_too_dangerous` verdict
//! with `clears_at` against one plan on the same corridor site (the one
//! `tests/safety.rs` builds), with the searches and probes it takes.

mod common;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twinpath::field::InfluenceRadius;
use twinpath::planner::{Scratch, SearchParams, search};
use twinpath::safety::{self, Fading, MaxRisk, Safety, Searcher};
use twinpath::scenario;
use twinpath::site::Point;
use twinpath::stop::Stop;

fn exposure_on_fixtures(c: &mut Criterion) {
    let mut g = c.benchmark_group("exposure_fixtures");
    let params = SearchParams::default();
    for s in scenario::scenarios() {
        let twin = scenario::twin(&s, InfluenceRadius::default());
        let (start, goal) = (
            Point::new(s.start[0], s.start[1]),
            Point::new(s.goal[0], s.goal[1]),
        );
        let space = twin.space(&params);
        let (a, b) = space.endpoints(start, goal).unwrap();
        let mut scratch = Scratch::new();
        let route = search(&space, &params, a, b, &mut scratch).unwrap();
        let points: Vec<Point> = route.cells.iter().map(|&c| twin.grid().center(c)).collect();
        let name = s.site.trim_end_matches(".site.json").to_string();
        g.bench_function(format!("search_{name}"), |bench| {
            bench.iter(|| black_box(search(&space, &params, a, b, &mut scratch).unwrap()))
        });
        g.bench_function(format!("exposure_{name}"), |bench| {
            bench.iter(|| black_box(twin.exposure(&points)))
        });
    }
    g.finish();
}

fn exposure_on_the_big_site(c: &mut Criterion) {
    let twin = common::big_twin();
    let (start, goal) = common::corners();
    let params = SearchParams::default();
    let space = twin.space(&params);
    let (a, b) = space.endpoints(start, goal).unwrap();
    let mut scratch = Scratch::new();
    let route = search(&space, &params, a, b, &mut scratch).unwrap();
    let points: Vec<Point> = route.cells.iter().map(|&c| twin.grid().center(c)).collect();
    let report = twin.exposure(&points);
    eprintln!(
        "2000² path: {} cells, {} obstacles exposed, risk {:.3}",
        points.len(),
        report.exposure.len(),
        report.risk
    );
    let mut g = c.benchmark_group("exposure_2000x2000");
    g.sample_size(10);
    g.bench_function("mha_corner_to_corner", |bench| {
        bench.iter(|| black_box(search(&space, &params, a, b, &mut scratch).unwrap()))
    });
    g.bench_function("exposure_corner_to_corner", |bench| {
        bench.iter(|| black_box(twin.exposure(&points)))
    });
    g.finish();
}

fn too_dangerous_with_clears_at(c: &mut Criterion) {
    const NOW: u64 = 1_800_000_000_000;
    let ends = (Point::new(1.0, 3.0), Point::new(9.0, 3.0));
    let params = SearchParams::default();
    let mut twin = scenario::corridor();
    let mut scratch = Scratch::new();
    let prior = twin.plan(ends.0, ends.1, &params, &mut scratch).unwrap();
    let safety = Safety {
        max_risk: Some(MaxRisk::new(2.0 * prior.exposure.risk).unwrap()),
        ..Safety::default()
    };
    let ageing = twinpath::scenario::corridor_busy_welding(NOW);
    twin.set_aged(&ageing.at(NOW, 3).unwrap());
    let fading = Fading {
        ageing: &ageing,
        now_ms: NOW,
    };
    let mut verdict = |fading: Option<Fading<'_>>| {
        let never = Stop::never();
        let mut searcher = Searcher::new(&mut scratch, &never);
        let refused = safety::assess(&twin, ends, &params, &safety, false, fading, &mut searcher);
        (refused, searcher.effort)
    };
    let (refused, effort) = verdict(Some(fading));
    let Err(safety::Refusal::TooDangerous(d)) = refused else {
        panic!("busy welding by the door is too dangerous");
    };
    let (_, alone) = verdict(None);
    eprintln!(
        "route_too_dangerous: clears after {:.1} min; {} probes, {} searches, {} expansions \
         (without clears_at: {} searches)",
        (d.clears_at_ms.unwrap() - NOW) as f64 / 60_000.0,
        effort.probes,
        effort.searches,
        effort.expansions,
        alone.searches
    );
    let mut g = c.benchmark_group("route_too_dangerous");
    let mut own = Scratch::new();
    g.bench_function("one_plan", |bench| {
        bench.iter(|| black_box(twin.plan(ends.0, ends.1, &params, &mut own).unwrap()))
    });
    g.bench_function("refusal_without_clears_at", |bench| {
        bench.iter(|| black_box(verdict(None)))
    });
    g.bench_function("refusal_with_clears_at", |bench| {
        bench.iter(|| black_box(verdict(Some(fading))))
    });
    g.finish();
}

criterion_group!(
    benches,
    exposure_on_fixtures,
    exposure_on_the_big_site,
    too_dangerous_with_clears_at
);
criterion_main!(benches);
