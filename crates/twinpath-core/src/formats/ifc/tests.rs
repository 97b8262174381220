//! The importer on the public sample files the tests read in place beside
//! the checkout (FZK-Haus, the Duplex, the BSI wall): spaces as zones, the
//! room and material of each element, names as the file spells them, and
//! plans a room at its prior leaves as they were.

use ifc_lite_core::{EntityDecoder, build_entity_index};

use super::{IfcImport, IfcOptions, read, step, zone_bounds};
use crate::belief::{Score, Trust};
use crate::field::InfluenceRadius;
use crate::planner::{Scratch, SearchParams};
use crate::site::footprint::{Footprint, OrientedBox};
use crate::site::{GainRule, Obstacle, ObstacleDraft, ObstacleKind, Point, Site, SiteLimits};
use crate::twin::Twin;

fn text(stem: &str) -> String {
    let path = format!(
        "{}/../../../shared/ifc/{stem}.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn import(stem: &str, spaces: bool) -> IfcImport {
    let options = IfcOptions {
        spaces,
        ..IfcOptions::default()
    };
    read(&text(stem), &options).unwrap()
}

fn site(import: IfcImport) -> Site {
    Site::build(import.draft, &SiteLimits::default()).unwrap()
}

fn is_space(o: &Obstacle) -> bool {
    o.ifc_class.as_deref() == Some("IfcSpace")
}

#[test]
fn strings_come_decoded_from_the_reader() {
    // ISO 10303-21 §7.3.3 as the pinned reader decodes it, so that the
    // importer never decodes again: UTF-16 (with a surrogate pair), UCS-4,
    // an ISO 8859-1 byte, `\S\` on the default and a switched code page,
    // a doubled apostrophe and a doubled reverse solidus.
    let file = "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
        #1=IFCSPACE('g',$,'K\\X2\\00FC\\X0\\che','\\X4\\0001F600\\X0\\|\\X\\E4|\\S\\D|\\PA\\x|O''Brien|a\\\\b|\\X2\\D83DDE00\\X0\\',\
        $,$,$,'\\PB\\\\S\\D',.ELEMENT.,$,$);\nENDSEC;\nEND-ISO-10303-21;\n";
    let mut decoder = EntityDecoder::with_index(file, build_entity_index(file));
    let e = decoder.decode_by_id(1).unwrap();
    assert_eq!(e.get_string(2), Some("Küche"));
    assert_eq!(
        e.get_string(3),
        Some("\u{1F600}|ä|Ä|x|O'Brien|a\\b|\u{1F600}")
    );
    assert_eq!(e.get_string(7), Some("Ä"));
    assert_eq!(super::space_name(&e).as_deref(), Some("Ä Küche"));
}

#[test]
fn the_houses_spaces_are_zones_named_as_their_rooms() {
    let fzk = import("AC20-FZK-Haus", true);
    assert_eq!(fzk.storey.as_ref().unwrap().name, "Erdgeschoss");
    let spaces: Vec<_> = fzk
        .draft
        .obstacles
        .iter()
        .filter(|o| o.ifc_class.as_deref() == Some("IfcSpace"))
        .collect();
    let names: Vec<&str> = spaces.iter().filter_map(|o| o.name.as_deref()).collect();
    assert_eq!(
        names,
        [
            "Schlafzimmer 4",
            "Bad 3",
            "Buero 2",
            "Wohnen 5",
            "Flur 1",
            "Küche 6"
        ]
    );
    for s in &spaces {
        assert_eq!(
            (s.kind, s.gain_rule),
            (ObstacleKind::Zone, GainRule::AbovePrior)
        );
        // The house's spaces have a type, "Allgemeines" (general).
        assert_eq!(s.family, "Allgemeines");
        assert!(s.room.is_none(), "a room stands in no room");
        assert!(s.footprint.as_ref().unwrap().area() > 1.0, "{:?}", s.name);
    }
    // The elements are today's: 19 of them, the same with and without spaces.
    let site = site(fzk);
    let elements: Vec<&Obstacle> = site.obstacles().iter().filter(|o| !is_space(o)).collect();
    assert_eq!(elements.len(), 19);
    let without = self::site(import("AC20-FZK-Haus", false));
    assert_eq!(elements, without.obstacles().iter().collect::<Vec<_>>());
    // Nothing is left encoded, anywhere.
    for o in site.obstacles() {
        for s in [
            Some(&o.name),
            Some(&o.family),
            o.material.as_ref(),
            o.room.as_ref(),
        ]
        .into_iter()
        .flatten()
        {
            assert!(!s.contains('\\'), "{}: {s}", o.id);
        }
    }
    assert!(site.obstacles().iter().any(|o| o.name == "Küche 6"));
}

#[test]
fn the_duplex_ground_floor_has_its_rooms_and_its_furniture_stands_in_them() {
    let duplex = import("duplex_A_20110907", true);
    assert_eq!(duplex.storey.as_ref().unwrap().name, "Level 1");
    let site = site(duplex);
    let rooms: Vec<&str> = site
        .obstacles()
        .iter()
        .filter(|o| is_space(o))
        .map(|o| o.name.as_str())
        .collect();
    for room in [
        "Kitchen A103",
        "Kitchen B103",
        "Foyer A101",
        "Stair A105",
        "Living Room A102",
    ] {
        assert!(rooms.contains(&room), "{room} in {rooms:?}");
    }
    assert!(
        !rooms
            .iter()
            .any(|r| r.starts_with("Hallway") || r.starts_with("Bedroom")),
        "Level 2's: {rooms:?}"
    );
    let elements: Vec<&Obstacle> = site.obstacles().iter().filter(|o| !is_space(o)).collect();
    assert_eq!(elements.len(), 72);
    let without = self::site(import("duplex_A_20110907", false));
    assert_eq!(elements, without.obstacles().iter().collect::<Vec<_>>());
    // Furniture is contained in its space: every piece has its room.
    let furniture: Vec<_> = elements
        .iter()
        .filter(|o| o.ifc_class.as_deref() == Some("IfcFurnishingElement"))
        .collect();
    assert_eq!(furniture.len(), 41);
    for f in &furniture {
        let room = f
            .room
            .as_deref()
            .unwrap_or_else(|| panic!("{} has no room", f.id));
        assert!(rooms.contains(&room), "{room}");
    }
    let in_kitchen = furniture
        .iter()
        .filter(|f| f.room.as_deref() == Some("Kitchen A103"))
        .count();
    assert_eq!(in_kitchen, 15);
}

/// The roomiest cell centre of obstacle `i`'s footprint: the one farthest
/// from every other obstacle.
fn inside(twin: &Twin, i: usize) -> Point {
    let (grid, site) = (twin.grid(), twin.site());
    let footprint = &site.obstacles()[i].footprint;
    (0..grid.len())
        .filter(|&c| footprint.distance(grid.center(c)) == 0.0)
        .max_by(|&a, &b| {
            let d = |c: usize| twin.field().clearance(grid, site, c);
            d(a).total_cmp(&d(b))
        })
        .map(|c| grid.center(c))
        .unwrap()
}

#[test]
fn a_room_at_its_prior_leaves_every_plan_as_it_was() {
    for stem in ["AC20-FZK-Haus", "duplex_A_20110907"] {
        let with = Twin::new(site(import(stem, true)), InfluenceRadius::default());
        let without = Twin::new(site(import(stem, false)), InfluenceRadius::default());
        assert_eq!(with.site().bounds(), without.site().bounds(), "{stem}");
        assert!(with.occupancy() == without.occupancy(), "{stem}");
        assert!(
            with.field().potential() == without.field().potential(),
            "{stem}"
        );
        // From room to room, the roomiest point of each.
        let rooms: Vec<usize> = (0..with.site().obstacles().len())
            .filter(|&i| is_space(&with.site().obstacles()[i]))
            .collect();
        let points: Vec<Point> = rooms.iter().map(|&i| inside(&with, i)).collect();
        let params = SearchParams::default();
        let mut scratch = Scratch::default();
        let mut planned = 0;
        for pair in points
            .windows(2)
            .chain([[points[0], points[points.len() - 1]].as_slice()])
        {
            let plan = |t: &Twin, s: &mut Scratch| {
                t.plan(pair[0], pair[1], &params, s).map(|p| {
                    let m = p.metrics;
                    (
                        p.path,
                        m.length,
                        m.cost,
                        m.min_clearance,
                        m.mean_clearance,
                        p.exposure,
                    )
                })
            };
            let theirs = plan(&without, &mut scratch);
            assert_eq!(plan(&with, &mut scratch), theirs, "{stem}: {pair:?}");
            planned += usize::from(theirs.is_ok());
        }
        assert!(planned >= 3, "{stem}: {planned} plans");
        // Raised above its prior, a room costs inside it; at its prior, nothing.
        let mut raised = with.clone();
        let room = rooms[0];
        raised.fuse(&[(room, Score::new(1.0).unwrap())], Trust::default());
        let cell = raised.grid().cell_at(points[0]).unwrap();
        let at = |t: &Twin| t.field().potential()[cell];
        assert!(at(&raised) > at(&with), "{stem}");
        assert!(raised.belief_state(room).gain > 0.0);
        assert_eq!(with.belief_state(room).gain, 0.0);
        assert_eq!(at(&with), at(&without));
    }
}

#[test]
fn the_bounds_are_the_elements_and_a_space_beyond_them_is_left_out() {
    let square = |id: &str, x: f64, y: f64| ObstacleDraft {
        id: id.into(),
        family: "F".into(),
        name: None,
        description: None,
        ifc_class: None,
        material: None,
        room: None,
        kind: ObstacleKind::Zone,
        gain: None,
        gain_rule: GainRule::AbovePrior,
        prior: None,
        footprint: Ok(Footprint::Rectangle(
            OrientedBox::new(Point::new(x, y), [1.0, 1.0], 0.0).unwrap(),
        )),
    };
    let checked = step::check(&text("bsi-wall-standard-case")).unwrap();
    let wall = [square("wall", 0.5, 0.5)];
    // A terrace reaching past the margin, and a garden wholly beyond it.
    let mut zones = vec![
        (1, square("terrace", 2.3, 0.5)),
        (2, square("garden", 9.0, 9.0)),
    ];
    let mut warnings = Vec::new();
    let bounds = zone_bounds(&wall, &mut zones, &mut warnings, &checked);
    assert_eq!(bounds, Some(([-1.0, -1.0], [2.0, 2.0])));
    assert_eq!(zones.len(), 1);
    assert_eq!(zones[0].1.id, "terrace");
    assert_eq!(warnings.len(), 1);
    assert_eq!(warnings[0].global_id, "garden");
    assert!(
        warnings[0].reason.contains("outside the site's bounds"),
        "{:?}",
        warnings[0]
    );
    // No zones: the site's own rule.
    assert_eq!(
        zone_bounds(&wall, &mut Vec::new(), &mut warnings, &checked),
        None
    );
}
