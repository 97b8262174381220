//! The IFC importer against an independent reader: per-element band
//! footprints of the shared IFC files, and of the project's own sweep
//! fixture, as IfcOpenShell computes them (`scripts/ifc_golden.py`, written
//! to `fixtures/golden/ifc/`); and files with broken records read leniently.

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};
use serde_json::Value;
use twinpath::formats::ifc::{self, IfcOptions};
use twinpath::site::footprint::{Footprint, Point};

fn multipolygon(v: &Value) -> MultiPolygon<f64> {
    let ring = |r: &Value| -> LineString<f64> {
        r.as_array()
            .unwrap()
            .iter()
            .map(|p| Coord {
                x: p[0].as_f64().unwrap(),
                y: p[1].as_f64().unwrap(),
            })
            .collect::<Vec<_>>()
            .into()
    };
    let polys = v["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|rings| {
            let rings = rings.as_array().unwrap();
            Polygon::new(ring(&rings[0]), rings[1..].iter().map(ring).collect())
        })
        .collect();
    MultiPolygon::new(polys)
}

fn ours(f: &Footprint) -> MultiPolygon<f64> {
    let Footprint::Polygons(ps) = f else {
        panic!("IFC footprints are polygons")
    };
    MultiPolygon::new(
        ps.iter()
            .map(|p| {
                let ring = |r: &Vec<Point>| -> LineString<f64> {
                    r.iter()
                        .map(|q| Coord { x: q.x, y: q.y })
                        .collect::<Vec<_>>()
                        .into()
                };
                Polygon::new(
                    ring(&p.rings()[0]),
                    p.rings()[1..].iter().map(ring).collect(),
                )
            })
            .collect(),
    )
}

fn golden(stem: &str) -> Value {
    let path = format!(
        "{}/fixtures/golden/ifc/{stem}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The text of a shared IFC file (read in place), or of one of the
/// project's own fixtures in `fixtures/ifc/`.
fn text(stem: &str) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let own = format!("{root}/fixtures/ifc/{stem}.ifc");
    let path = if std::path::Path::new(&own).exists() {
        own
    } else {
        format!("{root}/../shared/ifc/{stem}.ifc")
    };
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The elements alone, as the golden files list them: spaces (zones of
/// their own) are left out, and checked in the core's own tests.
fn elements() -> IfcOptions {
    IfcOptions {
        spaces: false,
        ..IfcOptions::default()
    }
}

fn import(stem: &str) -> ifc::IfcImport {
    ifc::read(&text(stem), &elements()).unwrap()
}

/// Intersection over union of each golden element of `classes` with ours
/// (0 when we have no such obstacle), by GlobalId.
fn ious(stem: &str, classes: &dyn Fn(&str) -> bool) -> Vec<(String, f64)> {
    let g = golden(stem);
    let got = import(stem);
    let by_id: std::collections::HashMap<&str, MultiPolygon<f64>> = got
        .draft
        .obstacles
        .iter()
        .map(|o| (o.id.as_str(), ours(o.footprint.as_ref().unwrap())))
        .collect();
    g["elements"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| classes(e["class"].as_str().unwrap()))
        .map(|e| {
            let theirs = multipolygon(&e["footprint"]);
            let id = e["GlobalId"].as_str().unwrap();
            let iou = by_id.get(id).map_or(0.0, |mine| {
                mine.intersection(&theirs).unsigned_area() / mine.union(&theirs).unsigned_area()
            });
            (id.to_string(), iou)
        })
        .collect()
}

#[test]
fn wall_sections_match_ifcopenshell() {
    // Walls are closed solids, cut by their openings: the cross-sections at
    // the band limits carry them. Furniture, windows and stairs are open
    // meshes, read next (see `docs/formats.md`, "IFC").
    for stem in [
        "bsi-wall-standard-case",
        "AC20-FZK-Haus",
        "duplex_A_20110907",
    ] {
        let walls = ious(stem, &|c| c.starts_with("IfcWall"));
        let good = walls.iter().filter(|(_, iou)| *iou >= 0.95).count();
        assert!(!walls.is_empty());
        assert!(
            good * 100 >= walls.len() * 95,
            "{stem}: {good} of {} walls and furnishings at IoU >= 0.95: {walls:?}",
            walls.len()
        );
    }
    // The millimetre file comes out in metres: the wall is 1.35 m².
    let bsi = import("bsi-wall-standard-case");
    let wall = ours(bsi.draft.obstacles[0].footprint.as_ref().unwrap());
    assert!(
        (wall.unsigned_area() - 1.35).abs() < 0.01,
        "{}",
        wall.unsigned_area()
    );
    // Doors are passable: their centres lie outside every section.
    for stem in ["AC20-FZK-Haus", "duplex_A_20110907"] {
        let import = import(stem);
        let all: Vec<Polygon<f64>> = import
            .draft
            .obstacles
            .iter()
            .flat_map(|o| ours(o.footprint.as_ref().unwrap()).0)
            .collect();
        let union = ifc::union_all(&all);
        for d in golden(stem)["doors"].as_array().unwrap() {
            use geo::Contains;
            let c = geo::Point::new(
                d["centre"][0].as_f64().unwrap(),
                d["centre"][1].as_f64().unwrap(),
            );
            assert!(!union.contains(&c), "{stem}: door {} is closed", d["Name"]);
        }
        // What could not be cut is reported by GlobalId, never dropped silently.
        for w in &import.warnings {
            assert!(!w.global_id.is_empty() && !w.reason.is_empty());
        }
    }
}

#[test]
fn the_ground_floor_is_chosen_and_storeys_are_listed() {
    let duplex = import("duplex_A_20110907");
    let storey = duplex.storey.as_ref().unwrap();
    assert_eq!(storey.name, "Level 1");
    assert!(storey.elevation.abs() < 1e-9);
    assert!(
        duplex.storeys.iter().any(|s| s.elevation < -1.0),
        "the foundation is listed"
    );
    assert!(
        duplex.outside_band > 0,
        "slabs below the band are not obstacles"
    );
    let fzk = import("AC20-FZK-Haus");
    assert_eq!(fzk.storey.as_ref().unwrap().name, "Erdgeschoss");
    // A storey named, and one that is not there.
    let path = format!(
        "{}/../shared/ifc/AC20-FZK-Haus.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    let upper = fzk.storeys.iter().find(|s| s.elevation > 1.0).unwrap();
    let opts = IfcOptions {
        storey: Some(upper.name.clone()),
        ..Default::default()
    };
    assert_eq!(
        ifc::read(&text, &opts).unwrap().storey.unwrap().name,
        upper.name
    );
    let opts = IfcOptions {
        storey: Some("Penthouse".into()),
        ..Default::default()
    };
    assert!(
        ifc::read(&text, &opts)
            .unwrap_err()
            .to_string()
            .contains("Penthouse")
    );
}

#[test]
fn malformed_files_are_errors_not_panics() {
    for bad in [
        "",
        "hello",
        "ISO-10303-21;\nHEADER;\nENDSEC;\n",
        "ISO-10303-21;\nDATA;\n#1=IFCWALL(#2,#3",
    ] {
        let e = ifc::read(bad, &IfcOptions::default()).unwrap_err();
        assert!(e.to_string().contains("line "), "{bad:?}: {e}");
    }
    // Truncated real files: any prefix reads or fails, never panics.
    let path = format!(
        "{}/../shared/ifc/AC20-FZK-Haus.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    for cut in [100, 5_000, 200_000, 1_000_000, text.len() - 10] {
        let mut end = cut.min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let e = ifc::read(&text[..end], &IfcOptions::default()).unwrap_err();
        assert!(e.to_string().contains("truncated"), "cut at {cut}: {e}");
    }
    // Not STEP at all, and a file with storeys asked for one it lacks.
    let e = ifc::read("<html></html>", &IfcOptions::default()).unwrap_err();
    assert!(e.to_string().contains("not a STEP file"), "{e}");
    let opts = IfcOptions {
        storey: Some("Ground".into()),
        ..Default::default()
    };
    let e = ifc::read(&crate::text("bsi-wall-standard-case"), &opts).unwrap_err();
    assert!(
        e.to_string()
            .contains("no storey `Ground`: the file has none"),
        "{e}"
    );
}

/// The line a record `#id=` starts on in `text`.
fn line_of(text: &str, id: u32) -> usize {
    let at = text
        .find(&format!("\n#{id}="))
        .or_else(|| text.find(&format!("\n#{id} =")))
        .unwrap();
    text[..at].lines().count() + 1
}

/// `text` with record `#id`'s text after `=` replaced by `record`.
fn with_record(text: &str, id: u32, record: &str) -> String {
    let at = text.find(&format!("\n#{id}=")).unwrap() + 1;
    let end = at + text[at..].find(';').unwrap() + 1;
    format!("{}#{id}={record};{}", &text[..at], &text[end..])
}

/// Obstacles by id with their footprints' areas.
fn areas(import: &ifc::IfcImport) -> std::collections::BTreeMap<String, f64> {
    import
        .draft
        .obstacles
        .iter()
        .map(|o| {
            (
                o.id.clone(),
                ours(o.footprint.as_ref().unwrap()).unsigned_area(),
            )
        })
        .collect()
}

#[test]
fn a_broken_record_no_geometry_needs_is_a_warning() {
    let duplex = text("duplex_A_20110907");
    let whole = areas(&import("duplex_A_20110907"));
    // The window style refers to a property set the file never defines, as
    // the sample the issue names does; in another copy its record is cut
    // short by a stray byte; in a third two records refer in a cycle.
    let style = 6413;
    let dangling = duplex.replacen("(#6412),(#6410,#6411)", "(#9999990),(#6410,#6411)", 1);
    let syntax = duplex.replacen("(#6412),(#6410,#6411)", "(#6412 ?),(#6410,#6411)", 1);
    let cycle = duplex.replacen(
        "ENDSEC;\nEND-ISO",
        "#9999991=IFCLABEL(#9999992);\n#9999992=IFCLABEL((#6413,#9999991));\nENDSEC;\nEND-ISO",
        1,
    );
    for (file, entity, says) in [
        (&dangling, style, "#9999990"),
        (&syntax, style, "'?'"),
        (&cycle, 9999991, "#9999991 → #9999992 → #9999991"),
    ] {
        let read = ifc::read(file, &elements()).unwrap();
        assert_eq!(areas(&read), whole, "every element is read as before");
        let w = read
            .warnings
            .iter()
            .find(|w| w.entity == Some(entity))
            .unwrap_or_else(|| panic!("no warning for #{entity}: {:?}", read.warnings));
        assert_eq!(w.line, Some(line_of(file, entity)), "{w:?}");
        assert!(w.reason.contains(says), "{w:?}");
        if entity == style {
            assert_eq!(w.class, "IfcWindowStyle");
        }
    }
}

#[test]
fn an_element_on_a_broken_record_is_skipped_with_a_warning() {
    let fzk = text("AC20-FZK-Haus");
    let whole = areas(&import("AC20-FZK-Haus"));
    // The wall's body (#15037) refers to a representation that is not there.
    let wall = "2XPyKWY018sA1ygZKgQPtU";
    let broken = with_record(&fzk, 15037, " IFCPRODUCTDEFINITIONSHAPE($,$,(#9999990))");
    let read = ifc::read(&broken, &elements()).unwrap();
    let mut expected = whole.clone();
    assert!(expected.remove(wall).is_some());
    assert_eq!(areas(&read), expected, "only the wall is left out");
    let skipped = read.warnings.iter().find(|w| w.global_id == wall).unwrap();
    assert_eq!(skipped.class, "IfcWallStandardCase");
    assert_eq!(skipped.line, Some(line_of(&broken, 15042)));
    assert!(
        skipped.reason.contains("geometry") && skipped.reason.contains("#15037"),
        "{skipped:?}"
    );
    let record = read
        .warnings
        .iter()
        .find(|w| w.entity == Some(15037))
        .unwrap();
    assert_eq!(record.line, Some(line_of(&broken, 15037)));
    // A placement broken by bad syntax skips the same way.
    let placement = with_record(&fzk, 14983, " IFCLOCALPLACEMENT(#38,#14982 .X.)");
    let read = ifc::read(&placement, &elements()).unwrap();
    let skipped = read.warnings.iter().find(|w| w.global_id == wall).unwrap();
    assert!(skipped.reason.contains("placement"), "{skipped:?}");
    assert!(!areas(&read).contains_key(wall));
}

#[test]
fn nothing_usable_left_is_an_error_naming_the_record() {
    let bsi = text("bsi-wall-standard-case");
    let first = bsi.find("IFCWALLSTANDARDCASE(").unwrap();
    let id: u32 = {
        let hash = bsi[..first].rfind('#').unwrap();
        bsi[hash + 1..first]
            .trim_end_matches(['=', ' '])
            .parse()
            .unwrap()
    };
    let broken = bsi.replacen("IFCWALLSTANDARDCASE(", "IFCWALLSTANDARDCASE(?,", 1);
    let e = ifc::read(&broken, &IfcOptions::default()).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains(&format!("line {}, entity #{id}", line_of(&broken, id))),
        "{shown}"
    );
}

#[test]
fn a_file_of_faces_alone_has_no_building_elements() {
    let faces = "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('f','',(''),(''),'','','');\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
        #1=IFCCARTESIANPOINT((0.,0.,0.));\n#2=IFCCARTESIANPOINT((1.,0.,0.));\n#3=IFCCARTESIANPOINT((0.,1.,0.));\n\
        #4=IFCPOLYLOOP((#1,#2,#3));\n#5=IFCFACEOUTERBOUND(#4,.T.);\n#6=IFCFACE((#5));\nENDSEC;\nEND-ISO-10303-21;\n";
    let e = ifc::read(faces, &IfcOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("no building elements on any storey"),
        "{e}"
    );
}

#[test]
fn sweeps_follow_their_whole_directrix_as_ifcopenshell() {
    // Polylines (with and without the solid's parameters), a composite
    // curve with an arc, a trimmed circle and a hollow disk; each cut at
    // the band as IfcOpenShell cuts it, and never smaller.
    let read = import("sweeps");
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
    let golden = golden("sweeps");
    let elements = golden["elements"].as_array().unwrap();
    assert_eq!(elements.len(), 6);
    let ours_by_id = areas(&read);
    for (id, iou) in ious("sweeps", &|_| true) {
        let theirs = elements
            .iter()
            .find(|e| e["GlobalId"] == id.as_str())
            .unwrap()["area"]
            .as_f64()
            .unwrap();
        let mine = ours_by_id[&id];
        assert!(
            iou >= 0.97,
            "{id}: IoU {iou}, {mine} m² against {theirs} m²"
        );
        assert!(
            mine >= theirs * 0.999,
            "{id}: {mine} m² is smaller than IfcOpenShell's {theirs} m²"
        );
    }
}

#[test]
fn a_hairpin_sweep_is_warned_of() {
    // The parapet's polyline turned back on itself: a 170° turn.
    let sharp = text("sweeps").replacen(
        "#114=IFCCARTESIANPOINT((2.,4.,0.));",
        "#114=IFCCARTESIANPOINT((5.3,0.,0.));",
        1,
    );
    let read = ifc::read(&sharp, &elements()).unwrap();
    let w = read
        .warnings
        .iter()
        .find(|w| w.global_id == "1SwpParapet00000000000")
        .unwrap_or_else(|| panic!("{:?}", read.warnings));
    assert!(w.reason.contains("sharper than"), "{w:?}");
    assert!(
        areas(&read).contains_key("1SwpParapet00000000000"),
        "still an obstacle"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Mutated files (bytes cut, swapped for STEP's own punctuation, or
    /// records cut short) read or fail; they never panic or hang.
    #[test]
    fn mutated_files_never_panic(
        edits in proptest::collection::vec((0usize..3535, 0usize..8), 1..12),
    ) {
        let path = format!("{}/../shared/ifc/bsi-wall-standard-case.ifc", env!("CARGO_MANIFEST_DIR"));
        let mut bytes = std::fs::read(path).unwrap();
        for (at, what) in edits {
            // One byte left is as cut as a file gets (and `%` needs a length).
            if bytes.len() <= 1 {
                break;
            }
            let at = at % bytes.len();
            match what {
                0 => { bytes.truncate(at.max(1)); }
                1 => { bytes.remove(at); }
                _ => bytes[at] = b"#(),;'$="[what % 8],
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = ifc::read(&text, &IfcOptions::default());
    }
}

#[test]
fn every_element_is_read_with_its_class() {
    // Stairs, members and railings union into rings that touch themselves or
    // carry micrometre spikes; they are split and cleaned, not refused.
    for stem in [
        "bsi-wall-standard-case",
        "AC20-FZK-Haus",
        "duplex_A_20110907",
    ] {
        let import = import(stem);
        assert!(import.warnings.is_empty(), "{stem}: {:?}", import.warnings);
        // Their spaces, as zones, are read without a warning too.
        let zoned = ifc::read(&text(stem), &IfcOptions::default()).unwrap();
        assert!(zoned.warnings.is_empty(), "{stem}: {:?}", zoned.warnings);
        let ours: std::collections::BTreeMap<&str, Option<&str>> = import
            .draft
            .obstacles
            .iter()
            .map(|o| (o.id.as_str(), o.ifc_class.as_deref()))
            .collect();
        let golden = golden(stem);
        let theirs: std::collections::BTreeMap<&str, Option<&str>> = golden["elements"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (e["GlobalId"].as_str().unwrap(), e["class"].as_str()))
            .collect();
        assert_eq!(ours, theirs, "{stem}: the same elements, of the same class");
        let all = ious(stem, &|_| true);
        let good = all.iter().filter(|(_, iou)| *iou >= 0.95).count();
        // Every class, not only walls and furnishings (all 92 match today).
        assert!(
            good * 100 >= all.len() * 95,
            "{stem}: {good} of {} elements at IoU >= 0.95: {all:?}",
            all.len()
        );
    }
}

#[test]
fn an_imported_house_written_as_native_json_reads_back_equal() {
    use twinpath::formats::native;
    use twinpath::site::{Site, SiteLimits};
    let limits = SiteLimits::default();
    // With its rooms: their gain rule, and each element's room and material.
    let house = ifc::read(&text("AC20-FZK-Haus"), &IfcOptions::default()).unwrap();
    let s = Site::build(house.draft, &limits).unwrap();
    assert!(s.obstacles().iter().any(|o| o.room.is_some()));
    assert!(s.obstacles().iter().any(|o| o.material.is_some()));
    let back = native::from_value(native::write(&s), &limits).unwrap();
    assert_eq!(back, s, "{}", s.name());
}
