//! Criterion benchmarks of the planning core on the 2000 × 2000 bench site:
//! field build, one gain change, MHA* corner to corner, and the A* baseline
//! against the `pathfinding` crate's `astar` on the same grid and costs.

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ordered_float::OrderedFloat;
use twinpath::field::{InfluenceRadius, PotentialField};
use twinpath::planner::{Algorithm, Heuristic, Scratch, SearchParams, SearchSpace, search};

fn field(c: &mut Criterion) {
    let twin = common::big_twin();
    let (site, grid) = (twin.site(), twin.grid());
    let gains = twin.field().gains().to_vec();
    let radius = InfluenceRadius::new(3.0).unwrap();
    let mut g = c.benchmark_group("field");
    g.sample_size(10);
    g.bench_function("build_2000x2000_1000_obstacles", |b| {
        b.iter(|| black_box(PotentialField::build(grid, site, &gains, radius)))
    });
    let mut field = twin.field().clone();
    let mut flip = false;
    g.sample_size(100);
    g.bench_function("gain_change_one_obstacle", |b| {
        b.iter(|| {
            flip = !flip;
            black_box(field.set_gain(grid, site, 500, if flip { 0.9 } else { 0.1 }))
        })
    });
    g.finish();
}

fn search_corner_to_corner(c: &mut Criterion) {
    let twin = common::big_twin();
    let (start, goal) = common::corners();
    let mut g = c.benchmark_group("search");
    g.sample_size(10);
    for (name, params) in [
        ("mha_corner_to_corner", SearchParams::default()),
        (
            "mha_potential_corner_to_corner",
            SearchParams {
                heuristic: Heuristic::Potential,
                ..Default::default()
            },
        ),
        (
            "dijkstra_corner_to_corner",
            SearchParams {
                algorithm: Algorithm::Dijkstra,
                ..Default::default()
            },
        ),
    ] {
        let space = twin.space(&params);
        let (s, t) = space.endpoints(start, goal).unwrap();
        let mut scratch = Scratch::new();
        let expansions = search(&space, &params, s, t, &mut scratch)
            .unwrap()
            .expansions;
        g.throughput(Throughput::Elements(expansions));
        g.bench_function(name, |b| {
            b.iter(|| black_box(search(&space, &params, s, t, &mut scratch).unwrap()))
        });
    }
    g.finish();
}

fn baseline_vs_pathfinding(c: &mut Criterion) {
    let twin = common::big_twin();
    let (start, goal) = common::corners();
    let params = SearchParams::default().baseline();
    let space = twin.space(&params);
    let (s, t) = space.endpoints(start, goal).unwrap();
    let mut scratch = Scratch::new();
    let ours = search(&space, &params, s, t, &mut scratch).unwrap();
    let theirs = pathfinding_astar(&space, s, t);
    assert!(
        (ours.cost - theirs).abs() < 1e-6 * theirs,
        "equal path cost: {} vs {theirs}",
        ours.cost
    );
    let mut g = c.benchmark_group("baseline");
    g.sample_size(10);
    g.bench_function("twinpath_astar", |b| {
        b.iter(|| black_box(search(&space, &params, s, t, &mut scratch).unwrap()))
    });
    g.bench_function("pathfinding_astar", |b| {
        b.iter(|| black_box(pathfinding_astar(&space, s, t)))
    });
    g.finish();
}

/// The same graph through `pathfinding::directed::astar`, with the same
/// successor rule, step costs and octile heuristic.
fn pathfinding_astar(space: &SearchSpace<'_>, s: usize, t: usize) -> f64 {
    let goal = space.grid().coords(t);
    let (_, cost) = pathfinding::directed::astar::astar(
        &s,
        |&u| {
            let mut next = Vec::with_capacity(8);
            space.for_each_successor(u, |s| next.push((s.cell, OrderedFloat(s.cost))));
            next
        },
        |&v| OrderedFloat(space.distance_bound(v, goal)),
        |&v| v == t,
    )
    .expect("corners are connected");
    cost.0
}

criterion_group!(
    benches,
    field,
    search_corner_to_corner,
    baseline_vs_pathfinding
);
criterion_main!(benches);
