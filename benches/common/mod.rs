//! The benchmark site: 100 m × 100 m at 0.05 m (2000 × 2000 cells) with 1,000
//! rectangular obstacles from a fixed seed, and helpers shared by the benches.

// Each bench binary compiles this module and uses only part of it.
#![allow(dead_code)]

use twinpath::field::InfluenceRadius;
use twinpath::scenario::Xorshift;
use twinpath::site::footprint::OrientedBox;
use twinpath::site::{Footprint, ObstacleDraft, ObstacleKind, Point, Site, SiteDraft, SiteLimits};
use twinpath::twin::Twin;

/// `n` rectangles of 0.2–2 m sides, any rotation, every third one a zone,
/// kept clear of the two corners the searches run between.
pub fn big_site(n: usize) -> Site {
    let mut rng = Xorshift::new(0x5eed_1234_abcd_0001);
    let mut obstacles = Vec::with_capacity(n);
    while obstacles.len() < n {
        let c = Point::new(rng.unit() * 100.0, rng.unit() * 100.0);
        if (c - Point::new(1.0, 1.0)).norm() < 4.0 || (c - Point::new(99.0, 99.0)).norm() < 4.0 {
            continue;
        }
        let size = [0.2 + rng.unit() * 1.8, 0.2 + rng.unit() * 1.8];
        let i = obstacles.len();
        obstacles.push(ObstacleDraft {
            id: format!("o{i}"),
            family: "Bench".into(),
            name: None,
            description: None,
            ifc_class: None,
            material: None,
            room: None,
            gain_rule: Default::default(),
            kind: if i % 3 == 0 {
                ObstacleKind::Zone
            } else {
                ObstacleKind::Solid
            },
            gain: None,
            prior: None,
            footprint: OrientedBox::new(c, size, rng.unit() * 90.0).map(Footprint::Rectangle),
        });
    }
    let draft = SiteDraft {
        name: Some("bench".into()),
        resolution: Some(0.05),
        robot_radius: Some(0.15),
        bounds: Some(([0.0, 0.0], [100.0, 100.0])),
        obstacles,
        base: None,
        georeference: None,
    };
    Site::build(draft, &SiteLimits::default()).expect("bench site is valid")
}

/// The twin of the bench site with the benchmark's 3 m influence radius.
pub fn big_twin() -> Twin {
    Twin::new(
        big_site(1000),
        InfluenceRadius::new(3.0).expect("3 m is a radius"),
    )
}

/// Corner-to-corner endpoints of the bench site.
pub fn corners() -> (Point, Point) {
    (Point::new(1.0, 1.0), Point::new(99.0, 99.0))
}

/// A 2000 × 2000 Nav2 map at 0.05 m, zipped (`map.yaml`, `map.pgm`): rooms
/// of 2 m behind one-pixel walls, each wall with a 0.15 m door, and 2% of the
/// room pixels cluttered, from a fixed seed: 6.5% of the pixels occupied.
pub fn big_nav2_zip() -> Vec<u8> {
    use std::io::Write;
    const SIDE: usize = 2000;
    let mut rng = Xorshift::new(0x5eed_0000_0000_0a02);
    let mut occupied = vec![false; SIDE * SIDE];
    for y in 0..SIDE {
        for x in 0..SIDE {
            let wall = x % 40 == 0 || y % 40 == 0;
            let door = (x % 40 == 0 && (17..20).contains(&(y % 40)))
                || (y % 40 == 0 && (17..20).contains(&(x % 40)));
            occupied[y * SIDE + x] = (wall && !door) || rng.unit() < 0.02;
        }
    }
    let mut pgm = format!("P5\n{SIDE} {SIDE}\n255\n").into_bytes();
    pgm.extend(occupied.iter().map(|&o| if o { 0u8 } else { 254 }));
    let yaml = "image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n\
                negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";
    let mut out = std::io::Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    for (name, bytes) in [("map.yaml", yaml.as_bytes()), ("map.pgm", &pgm)] {
        zip.start_file(name, zip::write::SimpleFileOptions::default())
            .expect("a zip entry");
        zip.write_all(bytes).expect("written to memory");
    }
    zip.finish().expect("a zip");
    out.into_inner()
}
