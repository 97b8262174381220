//! Criterion benchmarks of cost-map images: the work zone at scale 2 (the
//! picture in `docs/api.md`) bare, annotated (paths, marks, legend) and on the danger
//! layer; the 2000 × 2000 bench site at scale 1, bare and on the danger layer;
//! and the entity tag (SHA-256) of each image, against its render.

mod common;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twinpath::api::etag::tag_of;
use twinpath::render::{self, Annotations, Layer, Marker, Overlay};
use twinpath::scenario;
use twinpath::site::Point;
use twinpath::twin::Twin;

/// Renders `layer` of `twin` at `scale`, with the work zone's two paths and
/// marks and a legend when `cells` holds paths.
fn draw(twin: &Twin, layer: Layer, scale: u32, paths: &[Vec<usize>], ends: &[Marker]) -> Vec<u8> {
    let overlays: Vec<Overlay<'_>> = paths
        .iter()
        .zip([[0, 0, 0], [20, 80, 255]])
        .map(|(cells, colour)| Overlay {
            cells,
            colour,
            label: "path",
        })
        .collect();
    let notes = Annotations {
        paths: &overlays,
        markers: ends,
        legend: !paths.is_empty(),
        keepout: &[],
    };
    render::render(twin, layer, 3.0, scale, &notes).unwrap().png
}

fn work_zone(c: &mut Criterion) {
    let twin = scenario::twin(&scenario::scenarios()[0], Default::default());
    let (start, goal) = (Point::new(7.8, 11.25), Point::new(11.86, 11.66));
    let params = twinpath::planner::SearchParams::default();
    let mut scratch = twinpath::planner::Scratch::new();
    let planned = twin.plan(start, goal, &params, &mut scratch).unwrap().cells;
    let baseline = twin
        .plan(start, goal, &params.baseline(), &mut scratch)
        .unwrap()
        .cells;
    let paths = [baseline, planned];
    let ends = Marker::ends(start, goal);
    let mut g = c.benchmark_group("render_work_zone_scale_2");
    g.bench_function("combined_bare", |b| {
        b.iter(|| black_box(draw(&twin, Layer::Combined, 2, &[], &[])))
    });
    g.bench_function("combined_paths_marks_legend", |b| {
        b.iter(|| black_box(draw(&twin, Layer::Combined, 2, &paths, &ends)))
    });
    g.bench_function("danger_paths_marks_legend", |b| {
        b.iter(|| black_box(draw(&twin, Layer::Danger, 2, &paths, &ends)))
    });
    let png = draw(&twin, Layer::Danger, 2, &paths, &ends);
    g.bench_function("etag_of_the_danger_png", |b| {
        b.iter(|| black_box(tag_of(&png)))
    });
    g.finish();
}

fn big_site(c: &mut Criterion) {
    let twin = common::big_twin();
    let mut g = c.benchmark_group("render_2000x2000_scale_1");
    g.sample_size(10);
    g.bench_function("combined_bare", |b| {
        b.iter(|| black_box(draw(&twin, Layer::Combined, 1, &[], &[])))
    });
    g.bench_function("danger_bare", |b| {
        b.iter(|| black_box(draw(&twin, Layer::Danger, 1, &[], &[])))
    });
    let png = draw(&twin, Layer::Combined, 1, &[], &[]);
    println!("the 2000 x 2000 combined PNG: {} bytes", png.len());
    g.bench_function("etag_of_the_combined_png", |b| {
        b.iter(|| black_box(tag_of(&png)))
    });
    g.finish();
}

criterion_group!(benches, work_zone, big_site);
criterion_main!(benches);
