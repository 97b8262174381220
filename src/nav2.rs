//! Nav2 occupancy maps out: the map server's YAML and a trinary PGM of the
//! grid's occupancy, and the cost field as a costmap image on Nav2's 0–254
//! scale, so a ROS 2 robot can load what the twin plans on.
//!
//! Conventions are those of Nav2's `map_server` (`map_io`): the image's first
//! row is the largest y; `origin` is the world pose of the lower-left pixel;
//! trinary pixels are 0 (occupied), 254 (free) and 205 (unknown) with
//! `negate: 0`, `occupied_thresh: 0.65`, `free_thresh: 0.25`. Costmap values
//! follow `nav2_costmap_2d`: 0 free, 1–252 graded cost, 254 lethal.

use crate::grid::{Grid, Occupancy};

/// Trinary pixel of an occupied cell.
pub const OCCUPIED: u8 = 0;
/// Trinary pixel of a free cell.
pub const FREE: u8 = 254;
/// Costmap value of a blocked cell (`LETHAL_OBSTACLE`).
pub const LETHAL: u8 = 254;
/// Highest graded costmap value (below `INSCRIBED_INFLATED_OBSTACLE`).
pub const MAX_GRADED: u8 = 252;

/// The map server's YAML for an image called `image` of `grid`.
pub fn map_yaml(grid: &Grid, image: &str) -> String {
    let o = grid.origin();
    format!(
        "image: {image}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.25\n",
        grid.resolution(),
        o.x,
        o.y
    )
}

/// A binary PGM (P5) of `grid`'s size whose pixel for cell `i` is `value(i)`,
/// rows from the largest y down.
pub fn pgm(grid: &Grid, value: impl Fn(usize) -> u8) -> Vec<u8> {
    let (w, h) = (grid.width(), grid.height());
    let mut out = format!("P5\n# twinpath\n{w} {h}\n255\n").into_bytes();
    out.reserve(w * h);
    for row in (0..h).rev() {
        out.extend((0..w).map(|x| value(grid.index(x, row))));
    }
    out
}

/// The trinary map image of `occupancy`: for a Nav2 map, the cells the
/// footprints cover ([`Occupancy::footprints`]), not the robot's inflated
/// configuration space, which Nav2's own inflation layer adds.
pub fn occupancy_pgm(grid: &Grid, occupancy: &Occupancy) -> Vec<u8> {
    pgm(grid, |i| {
        if occupancy.is_blocked(i) {
            OCCUPIED
        } else {
            FREE
        }
    })
}

/// The cost field as a costmap image: blocked cells lethal, the others
/// `potential` scaled so its largest value is [`MAX_GRADED`] (0 where it is 0).
pub fn costmap_pgm(grid: &Grid, occupancy: &Occupancy, potential: &[f64]) -> Vec<u8> {
    let top = potential.iter().copied().fold(0.0, f64::max);
    pgm(grid, |i| {
        if occupancy.is_blocked(i) {
            LETHAL
        } else if top > 0.0 && potential[i] > 0.0 {
            // A positive potential never rounds to free.
            (f64::from(MAX_GRADED) * potential[i] / top)
                .round()
                .max(1.0) as u8
        } else {
            0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::Point;

    #[test]
    fn rows_run_from_the_top_and_the_header_is_p5() {
        let g = Grid::new(Point::new(-1.0, 2.0), 0.5, 3, 2);
        let img = pgm(&g, |i| i as u8);
        let header = b"P5\n# twinpath\n3 2\n255\n";
        assert_eq!(&img[..header.len()], header);
        // Row 1 (the top, larger y) first: cells 3, 4, 5; then row 0.
        assert_eq!(&img[header.len()..], &[3, 4, 5, 0, 1, 2]);
        let yaml = map_yaml(&g, "map.pgm");
        assert!(yaml.contains("origin: [-1, 2, 0.0]") && yaml.contains("resolution: 0.5"));
    }
}
