//! Criterion benchmarks of the IFC importer on the shared files (read in
//! place from `../shared/ifc/`) and on a synthetic steel frame of 2,000
//! hollow columns and beams written here: parse, mesh, pick the storey and
//! cut every element at the robot band. Targets: the 2.4 MB Duplex, and the
//! steel frame, each in at most 1 s.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twinpath::formats::ifc::{IfcOptions, read};

fn import(c: &mut Criterion) {
    let mut g = c.benchmark_group("ifc_import");
    g.sample_size(10);
    for stem in [
        "bsi-wall-standard-case",
        "AC20-FZK-Haus",
        "duplex_A_20110907",
    ] {
        let path = format!("{}/../shared/ifc/{stem}.ifc", env!("CARGO_MANIFEST_DIR"));
        let text =
            std::fs::read_to_string(&path).expect("the shared IFC files are beside the checkout");
        g.bench_function(stem, |b| {
            b.iter(|| black_box(read(&text, &IfcOptions::default()).unwrap()))
        });
    }
    let steel = twinpath::scenario::steel_frame(2000);
    g.bench_function("steel_frame_2000", |b| {
        b.iter(|| black_box(read(&steel, &IfcOptions::default()).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, import);
criterion_main!(benches);
