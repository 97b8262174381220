//! Nav2 occupancy maps, both ways. Out: the map server's YAML and a trinary
//! PGM of the grid's occupancy, and the cost field as a costmap image on
//! Nav2's 0–254 scale, so a ROS 2 robot can load what the twin plans on. In:
//! a map's YAML and image as a base layer of occupied pixels.
//!
//! Conventions are those of the ROS map format as Nav2's `map_server`
//! (`nav2_map_server`'s `map_io`) reads and `map_saver` writes it: the
//! image's first row is the largest y; `origin` is the world pose of the
//! lower-left pixel; trinary pixels are 0 (occupied), 254 (free) and 205
//! (unknown) with `negate: 0`, `occupied_thresh: 0.65`, `free_thresh: 0.25`.
//! Costmap values follow `nav2_costmap_2d`: 0 free, 1–252 graded cost, 254
//! lethal.

use thiserror::Error;

use super::image::{ImageError, decode};
use crate::grid::{Grid, Occupancy};
use crate::site::Point;
use crate::site::basemap::{BaseMap, BaseMapError};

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

/// A Nav2 map's YAML, as `map_server` reads it.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct MapYaml {
    /// The image file, relative to the YAML.
    pub image: String,
    /// Metres per pixel.
    pub resolution: f64,
    /// Pose of the lower-left pixel: x, y, yaw.
    pub origin: [f64; 3],
    /// 1 when white means occupied.
    #[serde(default)]
    pub negate: u8,
    /// Occupancy probability above which a pixel is occupied.
    #[serde(default = "default_occupied")]
    pub occupied_thresh: f64,
    /// Occupancy probability below which a pixel is free.
    #[serde(default = "default_free")]
    pub free_thresh: f64,
    /// `trinary` (default), `scale` or `raw`.
    #[serde(default)]
    pub mode: MapMode,
}

fn default_occupied() -> f64 {
    0.65
}

fn default_free() -> f64 {
    0.25
}

/// How pixel values become occupancy (`map_io`'s `MapMode`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied, free or unknown by the thresholds.
    #[default]
    Trinary,
    /// As trinary here: a base layer only needs occupied or not.
    Scale,
    /// The pixel value is the occupancy in percent (255 unknown).
    Raw,
}

/// Why a Nav2 map cannot be read. The message names the field or the byte.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapError {
    /// The YAML does not parse, or lacks a field.
    #[error("Nav2 map: map YAML: {0}")]
    Yaml(String),
    /// `resolution` is not a positive number.
    #[error("Nav2 map: resolution must be positive, got {0}")]
    Resolution(f64),
    /// `origin` holds a NaN or infinity.
    #[error("Nav2 map: origin must be finite")]
    Origin,
    /// `origin`'s yaw is not 0: the map would be rotated.
    #[error("Nav2 map: origin yaw {0} is not supported: rotate the map so its yaw is 0")]
    Yaw(f64),
    /// The thresholds are out of order or outside [0, 1].
    #[error("Nav2 map: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1")]
    Thresholds,
    /// The image cannot be decoded.
    #[error("Nav2 map: {0}")]
    Image(ImageError),
    /// The image and YAML give no valid raster.
    #[error("Nav2 map: {0}")]
    Raster(BaseMapError),
}

impl MapYaml {
    /// Parses the YAML text; one nesting deeper than
    /// [`MAX_YAML_DEPTH`](super::depth::MAX_YAML_DEPTH) is refused before
    /// it is parsed.
    pub fn parse(text: &str) -> Result<MapYaml, MapError> {
        let depth = super::depth::yaml_depth(text);
        if depth > super::depth::MAX_YAML_DEPTH {
            return Err(MapError::Yaml(format!(
                "nests {depth} levels deep, more than the {} a map YAML may",
                super::depth::MAX_YAML_DEPTH
            )));
        }
        let y: MapYaml = serde_norway::from_str(text).map_err(|e| MapError::Yaml(e.to_string()))?;
        if !(y.resolution.is_finite() && y.resolution > 0.0) {
            return Err(MapError::Resolution(y.resolution));
        }
        if y.origin.iter().any(|v| !v.is_finite()) {
            return Err(MapError::Origin);
        }
        if y.origin[2].abs() > 1e-9 {
            return Err(MapError::Yaw(y.origin[2]));
        }
        let thresholds = 0.0..=1.0;
        if !thresholds.contains(&y.free_thresh)
            || !thresholds.contains(&y.occupied_thresh)
            || y.free_thresh > y.occupied_thresh
        {
            return Err(MapError::Thresholds);
        }
        Ok(y)
    }

    /// Whether a pixel of grey `value` blocks: occupied, or unknown (a robot
    /// keeps out of what the map does not know).
    pub fn blocks(&self, value: u8) -> bool {
        match self.mode {
            MapMode::Raw => value == 255 || f64::from(value) >= 100.0 * self.occupied_thresh,
            MapMode::Trinary | MapMode::Scale => {
                let v = f64::from(value) / 255.0;
                let p = if self.negate != 0 { v } else { 1.0 - v };
                p >= self.free_thresh
            }
        }
    }
}

/// The base layer a Nav2 map describes: `yaml` and the bytes of the image it
/// names (PGM or PNG; first image row the largest y). An image of more than
/// `max_pixels` pixels is refused from its header, before it is decoded.
pub fn read(yaml: &MapYaml, image: &[u8], max_pixels: usize) -> Result<BaseMap, MapError> {
    let grey = decode(image, max_pixels).map_err(MapError::Image)?;
    let (w, h) = (grey.width, grey.height);
    let mut occupied = vec![false; w * h];
    for row in 0..h {
        for x in 0..w {
            // Image row 0 is the top: the map's row h - 1.
            occupied[(h - 1 - row) * w + x] = yaml.blocks(grey.values[row * w + x]);
        }
    }
    let origin = Point::new(yaml.origin[0], yaml.origin[1]);
    BaseMap::new(origin, yaml.resolution, w, h, occupied).map_err(MapError::Raster)
}

#[cfg(test)]
mod read_tests {
    use super::*;
    use crate::formats::nav2::image::MAX_MAP_PIXELS;

    fn yaml(extra: &str) -> MapYaml {
        MapYaml::parse(&format!(
            "image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\n{extra}"
        ))
        .unwrap()
    }

    #[test]
    fn pgm_rows_come_from_the_top_and_thresholds_decide() {
        // 3 x 2: top row black, white, mid-grey; bottom row white, black, unknown grey.
        let p5 = [
            b"P5\n# c\n3 2\n255\n".as_slice(),
            &[0, 255, 128, 254, 0, 205],
        ]
        .concat();
        // map_saver's 205 is unknown under its free_thresh of 0.196.
        let m = read(&yaml("free_thresh: 0.196"), &p5, MAX_MAP_PIXELS).unwrap();
        assert_eq!(m.size(), (3, 2));
        let row = |y| (0..3).map(|x| m.is_occupied(x, y)).collect::<Vec<_>>();
        assert_eq!(row(1), vec![true, false, true], "top row is the largest y");
        assert_eq!(row(0), vec![false, true, true], "unknown blocks");
        assert!(
            !read(&yaml(""), &p5, MAX_MAP_PIXELS)
                .unwrap()
                .is_occupied(2, 0),
            "205 is free under 0.25"
        );
        let e = m.extent();
        assert_eq!((e.min.x, e.min.y, e.max.x, e.max.y), (1.0, 2.0, 2.5, 3.0));
        let p2 = b"P2\n3 2\n255\n0 255 128\n254 0 205\n";
        assert_eq!(
            read(&yaml("free_thresh: 0.196"), p2, MAX_MAP_PIXELS).unwrap(),
            m
        );
        // negate: white is occupied.
        let n = read(&yaml("negate: 1"), &p5, MAX_MAP_PIXELS).unwrap();
        assert!(n.is_occupied(1, 1) && !n.is_occupied(0, 1));
    }

    #[test]
    fn png_reads_like_pgm() {
        let mut png_bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png_bytes, 3, 2);
            enc.set_color(png::ColorType::Grayscale);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[0, 255, 128, 254, 0, 205]).unwrap();
        }
        let p5 = [b"P5\n3 2\n255\n".as_slice(), &[0, 255, 128, 254, 0, 205]].concat();
        assert_eq!(
            read(&yaml(""), &png_bytes, MAX_MAP_PIXELS).unwrap(),
            read(&yaml(""), &p5, MAX_MAP_PIXELS).unwrap()
        );
    }

    #[test]
    fn bad_maps_say_what_is_wrong() {
        let bad = |y: &str| MapYaml::parse(y).unwrap_err().to_string();
        assert!(bad("image: m.pgm\nresolution: 0\norigin: [0, 0, 0]").contains("resolution"));
        assert!(bad("image: m.pgm\nresolution: 1\norigin: [0, 0, 0.5]").contains("yaw"));
        assert!(bad("resolution: 1\norigin: [0, 0, 0]").contains("image"));
        let y = yaml("");
        assert!(
            read(&y, b"P5\n3 2\n255\n\x00\x01", MAX_MAP_PIXELS)
                .unwrap_err()
                .to_string()
                .contains("needs 6")
        );
        assert!(
            read(&y, b"GIF89a", MAX_MAP_PIXELS)
                .unwrap_err()
                .to_string()
                .contains("neither")
        );
        assert!(
            read(&y, b"P5\nx 2\n255\n", MAX_MAP_PIXELS)
                .unwrap_err()
                .to_string()
                .contains("not a number")
        );
        assert!(read(&y, b"P5\n0 2\n255\n", MAX_MAP_PIXELS).is_err());
    }
}
