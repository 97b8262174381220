//! A base occupancy layer under the semantic obstacles: a raster of occupied
//! pixels, as a Nav2 map gives one. Its pixels block like solid footprints but
//! carry no belief and no repulsive potential.

use super::footprint::{Aabb, Point};

/// Occupied pixels of a raster map, row 0 at the south edge.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMap {
    origin: Point,
    resolution: f64,
    width: usize,
    height: usize,
    occupied: Vec<bool>,
}

/// Why a raster is not a base map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaseMapError {
    /// Resolution not a positive finite number, or origin not finite.
    #[error("a map needs a positive resolution and a finite origin")]
    Geometry,
    /// No pixels, or a pixel count that does not match the size.
    #[error("a map of {width} x {height} pixels needs {width}·{height} values, got {got}")]
    Size {
        /// Pixels across.
        width: usize,
        /// Pixels up.
        height: usize,
        /// Values given.
        got: usize,
    },
}

impl BaseMap {
    /// A map of `width × height` pixels of side `resolution` whose lower-left
    /// corner is `origin`; `occupied[y * width + x]`, row 0 the southmost.
    pub fn new(
        origin: Point,
        resolution: f64,
        width: usize,
        height: usize,
        occupied: Vec<bool>,
    ) -> Result<BaseMap, BaseMapError> {
        if !(resolution.is_finite()
            && resolution > 0.0
            && origin.x.is_finite()
            && origin.y.is_finite())
        {
            return Err(BaseMapError::Geometry);
        }
        if width == 0 || height == 0 || width.checked_mul(height) != Some(occupied.len()) {
            return Err(BaseMapError::Size {
                width,
                height,
                got: occupied.len(),
            });
        }
        Ok(BaseMap {
            origin,
            resolution,
            width,
            height,
            occupied,
        })
    }

    /// Pixel side, metres.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Pixels across and up.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The area the map covers.
    pub fn extent(&self) -> Aabb {
        Aabb {
            min: self.origin,
            max: Point::new(
                self.origin.x + self.width as f64 * self.resolution,
                self.origin.y + self.height as f64 * self.resolution,
            ),
        }
    }

    /// Whether pixel (`x`, `y`) is occupied.
    pub fn is_occupied(&self, x: usize, y: usize) -> bool {
        self.occupied[y * self.width + x]
    }

    /// The squares of the occupied pixels.
    pub fn occupied_squares(&self) -> impl Iterator<Item = Aabb> + '_ {
        self.occupied
            .iter()
            .enumerate()
            .filter(|(_, o)| **o)
            .map(|(i, _)| {
                let (x, y) = (i % self.width, i / self.width);
                let min = Point::new(
                    self.origin.x + x as f64 * self.resolution,
                    self.origin.y + y as f64 * self.resolution,
                );
                Aabb {
                    min,
                    max: Point::new(min.x + self.resolution, min.y + self.resolution),
                }
            })
    }
}
