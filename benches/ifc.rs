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
    let steel = steel_frame(2000);
    g.bench_function("steel_frame_2000", |b| {
        b.iter(|| black_box(read(&steel, &IfcOptions::default()).unwrap()))
    });
    g.finish();
}

/// A synthetic steel frame in IFC4: `n` hollow members on one storey, half
/// columns (0.2 m square hollow sections, 3 m tall, on a 4 m grid) and half
/// beams (0.3 × 0.15 m hollow sections at 2.7 m spanning the grid), each its
/// own placement, extrusion and profile, as steel exporters write them.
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

criterion_group!(benches, import);
criterion_main!(benches);
