//! A base occupancy layer under the semantic obstacles: a raster of occupied
//! pixels, as a Nav2 map gives one. Its pixels block like solid footprints but
//! carry no belief and no repulsive potential.

use super::footprint::{Aabb, Point};
use serde::{Deserialize, Serialize};

/// Occupied pixels of a raster map, row 0 at the south edge.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMap {
    origin: Point,
    resolution: f64,
    width: usize,
    height: usize,
    occupied: Vec<bool>,
}

/// A base map as a document: its geometry and its pixels run-length coded,
/// alternating free and occupied runs, free first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaseMapDoc {
    /// Lower-left corner, metres.
    pub origin: [f64; 2],
    /// Pixel side, metres.
    pub resolution: f64,
    /// Pixels across.
    pub width: usize,
    /// Pixels up.
    pub height: usize,
    /// Run lengths.
    pub runs: Vec<usize>,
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

    /// The map as a document.
    pub fn to_doc(&self) -> BaseMapDoc {
        let mut runs = Vec::new();
        let (mut value, mut run) = (false, 0);
        for &o in &self.occupied {
            if o != value {
                runs.push(run);
                (value, run) = (o, 0);
            }
            run += 1;
        }
        runs.push(run);
        BaseMapDoc {
            origin: [self.origin.x, self.origin.y],
            resolution: self.resolution,
            width: self.width,
            height: self.height,
            runs,
        }
    }

    /// The map a document describes, checked as [`BaseMap::new`] checks.
    pub fn from_doc(doc: &BaseMapDoc) -> Result<BaseMap, BaseMapError> {
        let total = doc.width.saturating_mul(doc.height);
        let mut occupied = Vec::with_capacity(total.min(1 << 26));
        for (k, &run) in doc.runs.iter().enumerate() {
            if occupied.len().saturating_add(run) > total {
                break;
            }
            occupied.extend(std::iter::repeat_n(k % 2 == 1, run));
        }
        BaseMap::new(
            Point::new(doc.origin[0], doc.origin[1]),
            doc.resolution,
            doc.width,
            doc.height,
            occupied,
        )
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documents_round_trip() {
        let occupied: Vec<bool> = (0..35)
            .map(|i| i % 7 == 0 || (10..14).contains(&i))
            .collect();
        let map = BaseMap::new(Point::new(-1.5, 2.0), 0.05, 7, 5, occupied).unwrap();
        let doc = map.to_doc();
        assert_eq!(doc.runs[0], 0, "free first: pixel 0 is occupied");
        assert_eq!(BaseMap::from_doc(&doc).unwrap(), map);
        let short = BaseMapDoc {
            runs: vec![3],
            ..doc
        };
        assert!(BaseMap::from_doc(&short).is_err());
    }
}
