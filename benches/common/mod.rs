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
