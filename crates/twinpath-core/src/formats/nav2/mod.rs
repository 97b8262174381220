//! Nav2 maps (the ROS map format of `nav2_map_server`: a YAML beside a PGM
//! or PNG image), in and out: [`map`] reads and writes the YAML and the map
//! and costmap images, [`image`] decodes the images a map names, and
//! [`bundle`] reads a map sent as one zip archive or as named parts.

pub mod bundle;
pub mod depth;
pub mod image;
pub mod map;

pub use image::MAX_MAP_PIXELS;
pub use map::{
    FREE, LETHAL, MAX_GRADED, MapError, MapMode, MapYaml, OCCUPIED, costmap_pgm, map_yaml,
    occupancy_pgm, pgm, read,
};
