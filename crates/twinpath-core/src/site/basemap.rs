//! A base occupancy layer under the semantic obstacles: a raster of occupied
//! pixels, as a Nav2 map gives one. It carries no belief and no repulsive
//! potential; its occupied cells block, inflated centre to centre as
//! `nav2_costmap_2d`'s inflation layer measures (`docs/method.md`, "Grid and
//! inflation").
//!
//! An importer hands [`Site::build`](super::Site::build) the map as it was
//! drawn; the site keeps it [resampled](BaseMap::resample) onto its own
//! cells, so that from then on pixel `(x, y)` is cell `(x, y)`.

use std::ops::Range;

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

    /// The occupancy, one flag per pixel, row-major from the south row
    /// (`y * width + x`).
    pub fn occupied(&self) -> &[bool] {
        &self.occupied
    }

    /// The map on a grid of `width × height` cells of side `resolution` whose
    /// lower-left corner is `origin` (positive and finite, as a site's grid
    /// is): a cell is occupied when an occupied pixel overlaps it with
    /// positive area; cells beyond the map are free.
    ///
    /// A pixel that lies on the grid's lines (same origin and resolution, to
    /// [`ALIGNMENT`] of a cell) is exactly one cell, so a map drawn at the
    /// site's resolution keeps every pixel as it was. A pixel narrower than
    /// the alignment tolerance still occupies the cell holding its centre.
    pub fn resample(&self, origin: Point, resolution: f64, width: usize, height: usize) -> BaseMap {
        if self.origin == origin && self.resolution == resolution && self.size() == (width, height)
        {
            return self.clone();
        }
        let columns = self.spans(self.origin.x, origin.x, resolution, self.width, width);
        let rows = self.spans(self.origin.y, origin.y, resolution, self.height, height);
        let mut occupied = vec![false; width * height];
        for (py, ys) in rows.iter().enumerate() {
            let line = &self.occupied[py * self.width..(py + 1) * self.width];
            for (_, xs) in line.iter().zip(&columns).filter(|(o, _)| **o) {
                for y in ys.clone() {
                    occupied[y * width + xs.start..y * width + xs.end].fill(true);
                }
            }
        }
        BaseMap {
            origin,
            resolution,
            width,
            height,
            occupied,
        }
    }

    /// For each of `pixels` pixels along one axis from `from`, the cells of
    /// `cells` from `to` of side `side` it overlaps.
    fn spans(
        &self,
        from: f64,
        to: f64,
        side: f64,
        pixels: usize,
        cells: usize,
    ) -> Vec<Range<usize>> {
        let at = |k: usize| (from + k as f64 * self.resolution - to) / side;
        let clamp = |v: f64| v.clamp(0.0, cells as f64) as usize;
        (0..pixels)
            .map(|k| {
                let (lo, hi) = (at(k), at(k + 1));
                let span = clamp((lo + ALIGNMENT).floor())..clamp((hi - ALIGNMENT).ceil());
                if span.is_empty() && (0.0..cells as f64).contains(&((lo + hi) / 2.0)) {
                    let centre = clamp(((lo + hi) / 2.0).floor());
                    centre..centre + 1
                } else {
                    span
                }
            })
            .collect()
    }
}

/// How far, in cells, a pixel edge may miss a cell edge and still be taken
/// to lie on it: map origins and resolutions written in decimal come back a
/// few ulp off the site's, which must not spread a pixel into a neighbour.
pub const ALIGNMENT: f64 = 1e-9;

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

    /// The cells of `map` resampled, as strings of `#` and `.`, top row first.
    fn drawn(map: &BaseMap) -> Vec<String> {
        let (w, h) = map.size();
        (0..h)
            .rev()
            .map(|y| {
                (0..w)
                    .map(|x| if map.is_occupied(x, y) { '#' } else { '.' })
                    .collect()
            })
            .collect()
    }

    /// A map drawn as rows of `#` and `.`, top row first.
    fn map(origin: Point, resolution: f64, rows: &[&str]) -> BaseMap {
        let (w, h) = (rows[0].len(), rows.len());
        let occupied = (0..h)
            .flat_map(|y| rows[h - 1 - y].bytes().map(|b| b == b'#'))
            .collect();
        BaseMap::new(origin, resolution, w, h, occupied).unwrap()
    }

    #[test]
    fn resampling_keeps_aligned_pixels_and_blocks_every_cell_a_pixel_overlaps() {
        let m = map(Point::new(0.0, 0.0), 0.1, &["#...", "..#.", "...."]);
        // Same grid, or the same lines a few ulp off: every pixel is its cell.
        assert_eq!(m.resample(Point::new(0.0, 0.0), 0.1, 4, 3), m);
        let nudged = m.resample(Point::new(1e-12, -1e-12), 0.1 + 1e-15, 4, 3);
        assert_eq!(drawn(&nudged), drawn(&m));
        // A larger grid: the pixels where they were, the rest free.
        assert_eq!(
            drawn(&m.resample(Point::new(-0.1, 0.0), 0.1, 6, 3)),
            [".#....", "...#..", "......"]
        );
        // Coarser cells: a cell is blocked when any occupied pixel is in it.
        assert_eq!(
            drawn(&m.resample(Point::new(0.0, 0.0), 0.2, 2, 2)),
            ["#.", ".#"]
        );
        // Half a pixel off: each occupied pixel overlaps two cells across.
        assert_eq!(
            drawn(&m.resample(Point::new(-0.05, 0.0), 0.1, 5, 3)),
            ["##...", "..##.", "....."]
        );
        // Finer cells: each pixel is four.
        assert_eq!(
            drawn(&m.resample(Point::new(0.0, 0.0), 0.05, 8, 6))[..2],
            ["##......", "##......"]
        );
    }
}
