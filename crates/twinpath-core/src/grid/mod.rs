//! The cell grid over a site: world ↔ cell transforms, moves and rasterisation.
//!
//! Cells are squares of side `resolution` stored row-major in flat arrays, row 0 at
//! the south edge (`index = y · width + x`). A cell's value is its centre's.
//!
//! Two rules block cells (`docs/method.md`, "Grid and inflation"), one for
//! each kind of occupancy a site holds:
//!
//! - **Vector footprints**: a cell is blocked when its centre lies within
//!   `robot_radius + resolution/2` of a solid footprint. The half cell makes
//!   every wall, however thin, a barrier that an 8-connected path without
//!   corner cutting cannot slip through.
//! - **Raster occupancy** (a base map, already on the site's cells): a cell
//!   is blocked when its centre lies within `robot_radius` of the centre of
//!   an occupied cell, as `nav2_costmap_2d`'s inflation layer measures
//!   (`InflationLayer`, distances from cell to cell). At radius 0 exactly the
//!   occupied cells block: the pixels are the cells, and need no half cell.
//!
//! An occupied raster cell that a solid footprint covers (its centre within
//! half a cell of it) counts as that footprint's, not the raster's: the
//! vector rule blocks everything the raster rule would around it, and its
//! distances are the footprint's. So a site exported as a Nav2 map, whose
//! image shows the footprints' cells beside their GeoJSON, reads back as the
//! same site.

use std::ops::Range;

use crate::site::{Footprint, ObstacleKind, Point, Site};

pub mod edt;

/// Which moves a path may make between cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub enum Connectivity {
    /// North, south, east, west.
    Four,
    /// Also the diagonals, each only when both cells it passes beside are free.
    #[default]
    Eight,
}

impl TryFrom<u8> for Connectivity {
    type Error = String;

    fn try_from(n: u8) -> Result<Self, String> {
        match n {
            4 => Ok(Connectivity::Four),
            8 => Ok(Connectivity::Eight),
            _ => Err(format!("connectivity must be 4 or 8, got {n}")),
        }
    }
}

impl From<Connectivity> for u8 {
    fn from(c: Connectivity) -> u8 {
        match c {
            Connectivity::Four => 4,
            Connectivity::Eight => 8,
        }
    }
}

/// One move between neighbouring cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Cells east.
    pub dx: i32,
    /// Cells north.
    pub dy: i32,
    /// Length, metres.
    pub length: f64,
}

impl Connectivity {
    /// The moves, orthogonal ones first, lengths for cells of side `resolution`.
    pub fn moves(self, resolution: f64) -> Vec<Move> {
        let diagonal = resolution * std::f64::consts::SQRT_2;
        let mut moves: Vec<Move> = [(1, 0), (0, 1), (-1, 0), (0, -1)]
            .into_iter()
            .map(|(dx, dy)| Move {
                dx,
                dy,
                length: resolution,
            })
            .collect();
        if self == Connectivity::Eight {
            moves.extend(
                [(1, 1), (-1, 1), (-1, -1), (1, -1)]
                    .into_iter()
                    .map(|(dx, dy)| Move {
                        dx,
                        dy,
                        length: diagonal,
                    }),
            );
        }
        moves
    }
}

/// Geometry of the grid over a site's bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    origin: Point,
    resolution: f64,
    width: usize,
    height: usize,
}

impl Grid {
    /// A grid of `width × height` cells of side `resolution` from `origin`;
    /// `resolution` must be finite and positive (as a [`Site`]'s always is).
    pub fn new(origin: Point, resolution: f64, width: usize, height: usize) -> Grid {
        assert!(
            resolution.is_finite() && resolution > 0.0,
            "resolution must be positive"
        );
        Grid {
            origin,
            resolution,
            width,
            height,
        }
    }

    /// The grid covering `site`'s bounds at its resolution.
    pub fn for_site(site: &Site) -> Grid {
        let (width, height) = site.grid_size();
        Grid {
            origin: site.bounds().aabb().min,
            resolution: site.resolution(),
            width,
            height,
        }
    }

    /// Cells across.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Cells up.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// Whether the grid has no cells (never, for a grid of a valid site).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell side, metres.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// South-west corner of cell 0, metres.
    pub fn origin(&self) -> Point {
        self.origin
    }

    /// Flat index of cell `(x, y)`; both must be in range.
    #[inline]
    pub fn index(&self, x: usize, y: usize) -> usize {
        y * self.width + x
    }

    /// `(x, y)` of a flat index.
    #[inline]
    pub fn coords(&self, index: usize) -> (usize, usize) {
        (index % self.width, index / self.width)
    }

    /// Centre of a cell, metres.
    pub fn center(&self, index: usize) -> Point {
        let (x, y) = self.coords(index);
        Point::new(self.center_x(x), self.center_y(y))
    }

    fn center_x(&self, x: usize) -> f64 {
        self.origin.x + (x as f64 + 0.5) * self.resolution
    }

    fn center_y(&self, y: usize) -> f64 {
        self.origin.y + (y as f64 + 0.5) * self.resolution
    }

    /// The cell containing `p`, or `None` outside the grid or for a non-finite point.
    pub fn cell_at(&self, p: Point) -> Option<usize> {
        let fx = ((p.x - self.origin.x) / self.resolution).floor();
        let fy = ((p.y - self.origin.y) / self.resolution).floor();
        let inside = |f: f64, n: usize| f >= 0.0 && f < n as f64;
        (inside(fx, self.width) && inside(fy, self.height))
            .then(|| self.index(fx as usize, fy as usize))
    }

    /// Index range of the cells along one axis whose centres lie in `[lo, hi]`.
    fn axis_span(&self, lo: f64, hi: f64, origin: f64, n: usize) -> Range<usize> {
        let first = ((lo - origin) / self.resolution - 0.5).ceil().max(0.0);
        let last = ((hi - origin) / self.resolution - 0.5)
            .floor()
            .min(n as f64 - 1.0);
        if first <= last {
            first as usize..last as usize + 1
        } else {
            0..0
        }
    }

    /// Rows of cells within `margin` of `footprint`'s bounding box.
    pub fn rows_near(&self, footprint: &Footprint, margin: f64) -> Range<usize> {
        let b = footprint.bbox();
        self.axis_span(
            b.min.y - margin,
            b.max.y + margin,
            self.origin.y,
            self.height,
        )
    }

    /// Sets `blocked[i]` for every cell whose centre lies within `reach` of
    /// `footprint` (`buf` is scratch for the row distances): how solids, and
    /// keep-out zones, block.
    pub fn block_near(
        &self,
        footprint: &Footprint,
        reach: f64,
        blocked: &mut [bool],
        buf: &mut Vec<f64>,
    ) {
        for span in self.spans_near(footprint, reach, 0..self.height) {
            let ds = span.distances(footprint, buf);
            for (cell, d) in blocked[span.cells()].iter_mut().zip(ds) {
                *cell |= *d <= reach;
            }
        }
    }

    /// The runs of cells, one per row of `rows`, that hold every cell whose
    /// centre lies within `margin` of the footprint: a rounded rectangle around
    /// its bounding box, padded by one cell so rounding at the edge never drops
    /// a cell. Callers decide each cell by its exact distance.
    pub fn spans_near(
        &self,
        footprint: &Footprint,
        margin: f64,
        rows: Range<usize>,
    ) -> impl Iterator<Item = RowSpan> + use<> {
        let b = footprint.bbox();
        let margin = margin + self.resolution;
        let near = self.rows_near(footprint, margin);
        let grid = *self;
        (near.start.max(rows.start)..near.end.min(rows.end)).filter_map(move |y| {
            let cy = grid.center_y(y);
            let dy = (b.min.y - cy).max(cy - b.max.y).max(0.0);
            let reach = (margin * margin - dy * dy).max(0.0).sqrt();
            let cols = grid.axis_span(b.min.x - reach, b.max.x + reach, grid.origin.x, grid.width);
            (!cols.is_empty()).then(|| RowSpan {
                start: grid.index(cols.start, y),
                first: cols.start,
                len: cols.len(),
                y: cy,
                origin_x: grid.origin.x,
                step: grid.resolution,
            })
        })
    }
}

/// A run of cells along one row: flat indices `start..start + len`, columns
/// `first..first + len`, centres at `(origin_x + (column + ½)·step, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowSpan {
    /// Flat index of the first cell.
    pub start: usize,
    /// Column of the first cell.
    pub first: usize,
    /// Number of cells.
    pub len: usize,
    /// Centre y of the row, metres.
    pub y: f64,
    /// West edge of the grid, metres.
    pub origin_x: f64,
    /// Cell side, metres.
    pub step: f64,
}

impl RowSpan {
    /// The flat index range.
    pub fn cells(&self) -> Range<usize> {
        self.start..self.start + self.len
    }

    /// Fills `buf` with the distance from each cell centre to `footprint`.
    #[inline(always)]
    pub fn distances<'b>(&self, footprint: &Footprint, buf: &'b mut Vec<f64>) -> &'b [f64] {
        buf.resize(self.len, 0.0);
        footprint.distances_along_row(self.y, self.origin_x, self.first, self.step, buf);
        buf
    }
}

/// Sites drawn in millimetres on a grid of whole centimetres put cell centres
/// exactly at the blocking distance, where the last bit of rounding (a
/// rectangle's formula against the same rectangle as a polygon) would decide.
/// A nanometre of tolerance makes such ties block, however they are computed.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// Which cells a robot centre may not enter.
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    blocked: Vec<bool>,
}

impl Occupancy {
    /// Blocks every cell whose centre is within `robot_radius +
    /// resolution/2` of a solid footprint, or within `robot_radius` of the
    /// centre of an occupied base-map cell (both plus [`TIE_TOLERANCE`]);
    /// zones block nothing. `raster` must be the site's
    /// [`RasterDistance::of`] (the field keeps it: [`crate::field::PotentialField::raster`]).
    pub fn rasterise(grid: &Grid, site: &Site, raster: Option<&RasterDistance>) -> Occupancy {
        let mut blocked = vec![false; grid.len()];
        mark_solids(
            grid,
            site,
            site.robot_radius() + grid.resolution() / 2.0,
            &mut blocked,
        );
        if let Some(raster) = raster {
            let reach = raster.reach(site.robot_radius());
            for (cell, &d) in blocked.iter_mut().zip(&raster.squared) {
                *cell |= f64::from(d) <= reach;
            }
        }
        Occupancy { blocked }
    }

    /// The cells the site's solids themselves cover: centres within half a
    /// cell of a solid footprint, and the occupied base-map cells; no robot
    /// radius. What a map of the site, as Nav2's `map_saver` writes one,
    /// shows; a robot's size is for its costmap to add.
    pub fn footprints(grid: &Grid, site: &Site) -> Occupancy {
        let mut blocked = vec![false; grid.len()];
        mark_solids(grid, site, grid.resolution() / 2.0, &mut blocked);
        if let Some(base) = site.base() {
            for (cell, &o) in blocked.iter_mut().zip(base.occupied()) {
                *cell |= o;
            }
        }
        Occupancy { blocked }
    }

    /// Whether cell `index` is blocked.
    #[inline]
    pub fn is_blocked(&self, index: usize) -> bool {
        self.blocked[index]
    }

    /// The flat blocked mask, one entry per cell.
    pub fn as_slice(&self) -> &[bool] {
        &self.blocked
    }

    /// Number of blocked cells.
    pub fn blocked_count(&self) -> usize {
        self.blocked.iter().filter(|b| **b).count()
    }
}

/// Sets every cell whose centre lies within `reach` (plus
/// [`TIE_TOLERANCE`]) of a solid footprint.
fn mark_solids(grid: &Grid, site: &Site, reach: f64, cells: &mut [bool]) {
    let reach = reach + TIE_TOLERANCE;
    let mut buf = Vec::new();
    for o in site
        .obstacles()
        .iter()
        .filter(|o| o.kind == ObstacleKind::Solid)
    {
        grid.block_near(&o.footprint, reach, cells, &mut buf);
    }
}

/// Distances from each cell's centre to the centre of the nearest occupied
/// base-map cell that no solid footprint covers: the raster's own
/// occupancy, measured cell to cell as `nav2_costmap_2d` measures it, by the
/// exact distance transform ([`crate::grid::edt`]). Its blocking rule
/// ([`Occupancy::rasterise`]) and the clearance the field reports
/// ([`crate::field::PotentialField::clearance`]) both read it, so they
/// cannot disagree.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterDistance {
    /// Squared distances in cells, [`edt::FAR`] at and beyond 65,536 cells.
    squared: Vec<u32>,
    resolution: f64,
}

impl RasterDistance {
    /// The distances of `site`'s base map on `grid` (the site's own grid),
    /// or `None` when it has no base map or every occupied cell of it lies
    /// under a solid footprint.
    pub fn of(grid: &Grid, site: &Site) -> Option<RasterDistance> {
        let base = site.base()?;
        assert_eq!(
            base.size(),
            (grid.width(), grid.height()),
            "the site's grid"
        );
        let solid = |o: &crate::site::Obstacle| o.kind == ObstacleKind::Solid;
        let own: std::borrow::Cow<'_, [bool]> = if site.obstacles().iter().any(solid) {
            let mut covered = vec![false; grid.len()];
            mark_solids(grid, site, grid.resolution() / 2.0, &mut covered);
            for (c, &o) in covered.iter_mut().zip(base.occupied()) {
                *c = o && !*c;
            }
            covered.into()
        } else {
            base.occupied().into()
        };
        own.contains(&true).then(|| RasterDistance {
            squared: edt::squared(grid.width(), grid.height(), &own),
            resolution: grid.resolution(),
        })
    }

    /// Distance from cell `index`'s centre to the nearest occupied raster
    /// cell's centre, metres (0 on one; exact, but read as 65,536 cells at
    /// most).
    #[inline]
    pub fn metres(&self, index: usize) -> f64 {
        f64::from(self.squared[index]).sqrt() * self.resolution
    }

    /// The squared distance in cells within which `radius` metres (plus
    /// [`TIE_TOLERANCE`]) reach.
    fn reach(&self, radius: f64) -> f64 {
        ((radius + TIE_TOLERANCE) / self.resolution).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::basemap::BaseMap;
    use crate::site::footprint::OrientedBox;
    use crate::site::{ObstacleDraft, SiteDraft, SiteLimits};

    /// A rectangle obstacle: id, family, kind, centre, size, angle.
    type Rect<'a> = (&'a str, &'a str, ObstacleKind, [f64; 2], [f64; 2], f64);

    /// A 4 × 3 m site of 0.1 m cells with these rectangles.
    fn site(rects: &[Rect], radius: f64) -> Site {
        let obstacles = rects
            .iter()
            .map(|&(id, family, kind, [x, y], size, angle)| ObstacleDraft {
                id: id.into(),
                family: family.into(),
                name: None,
                description: None,
                ifc_class: None,
                material: None,
                room: None,
                gain_rule: Default::default(),
                kind,
                gain: None,
                prior: None,
                footprint: OrientedBox::new(Point::new(x, y), size, angle)
                    .map(Footprint::Rectangle),
            })
            .collect();
        let draft = SiteDraft {
            resolution: Some(0.1),
            robot_radius: Some(radius),
            bounds: Some(([0.0, 0.0], [4.0, 3.0])),
            obstacles,
            ..SiteDraft::default()
        };
        Site::build(draft, &SiteLimits::default()).unwrap()
    }

    #[test]
    fn world_cell_round_trip() {
        let g = Grid::for_site(&site(&[], 0.0));
        assert_eq!((g.width(), g.height(), g.len()), (40, 30, 1200));
        for idx in [0, 39, 40, 617, 1199] {
            assert_eq!(g.cell_at(g.center(idx)), Some(idx));
        }
        assert_eq!(g.cell_at(Point::new(0.0, 0.0)), Some(0));
        assert_eq!(g.cell_at(Point::new(3.99, 2.99)), Some(1199));
        assert_eq!(g.cell_at(Point::new(4.0, 1.0)), None);
        assert_eq!(g.cell_at(Point::new(-0.01, 1.0)), None);
        assert_eq!(g.cell_at(Point::new(f64::NAN, 1.0)), None);
        let c = g.center(g.index(3, 2));
        assert!((c.x - 0.35).abs() < 1e-12 && (c.y - 0.25).abs() < 1e-12);
    }

    #[test]
    fn solids_are_inflated_and_zones_do_not_block() {
        let s = site(
            &[
                (
                    "w",
                    "Wall",
                    ObstacleKind::Solid,
                    [1.0, 1.5],
                    [0.2, 1.0],
                    0.0,
                ),
                (
                    "z",
                    "Floor-Cement",
                    ObstacleKind::Zone,
                    [3.0, 1.5],
                    [1.0, 1.0],
                    0.0,
                ),
            ],
            0.3,
        );
        let g = Grid::for_site(&s);
        let occ = Occupancy::rasterise(&g, &s, RasterDistance::of(&g, &s).as_ref());
        let at = |x: f64, y: f64| occ.is_blocked(g.cell_at(Point::new(x, y)).unwrap());
        assert!(at(1.0, 1.5));
        // Blocked within 0.1 + 0.3 + 0.05 = 0.45 of the centre line: the cell
        // centred 0.35 from it is blocked, the one centred 0.55 from it is free.
        assert!(at(1.36, 1.5) && !at(1.56, 1.5));
        assert!(!at(3.0, 1.5));
        // Everything blocked lies within the reach of the wall, checked brute force.
        for idx in 0..g.len() {
            let d = s.obstacles()[0].footprint.distance(g.center(idx));
            assert_eq!(occ.is_blocked(idx), d <= 0.35 + TIE_TOLERANCE, "cell {idx}");
        }
    }

    #[test]
    fn a_wall_thinner_than_a_cell_still_blocks() {
        let s = site(
            &[(
                "w",
                "Wall",
                ObstacleKind::Solid,
                [2.0, 1.5],
                [0.01, 3.0],
                37.0,
            )],
            0.0,
        );
        let g = Grid::for_site(&s);
        let occ = Occupancy::rasterise(&g, &s, RasterDistance::of(&g, &s).as_ref());
        assert!(occ.blocked_count() > 20);
    }

    /// `s` with a base map of `occupied` cells on its own grid.
    fn with_base(s: &Site, occupied: Vec<bool>) -> Site {
        let (w, h) = s.grid_size();
        let b = s.bounds().aabb();
        let obstacles = s
            .obstacles()
            .iter()
            .map(|o| ObstacleDraft {
                id: o.id.clone(),
                family: o.family.clone(),
                name: None,
                description: None,
                ifc_class: None,
                material: None,
                room: None,
                gain_rule: Default::default(),
                kind: o.kind,
                gain: Some(o.base_gain),
                prior: o.prior,
                footprint: Ok(o.footprint.clone()),
            })
            .collect();
        let draft = SiteDraft {
            resolution: Some(s.resolution()),
            robot_radius: Some(s.robot_radius()),
            bounds: Some(([b.min.x, b.min.y], [b.max.x, b.max.y])),
            obstacles,
            base: Some(BaseMap::new(b.min, s.resolution(), w, h, occupied).unwrap()),
            ..SiteDraft::default()
        };
        Site::build(draft, &SiteLimits::default()).unwrap()
    }

    /// Random rotated rectangles, solid and zone, on the 4 × 3 m site.
    fn random_rects(seed: u64, n: usize) -> Vec<Rect<'static>> {
        let mut rng = crate::scenario::Xorshift::new(seed);
        (0..n)
            .map(|i| {
                let kind = if i % 3 == 2 {
                    ObstacleKind::Zone
                } else {
                    ObstacleKind::Solid
                };
                let ids = ["a", "b", "c", "d", "e", "f"];
                let centre = [rng.unit() * 4.0, rng.unit() * 3.0];
                let size = [0.02 + rng.unit() * 0.6, 0.02 + rng.unit() * 0.6];
                (ids[i], "F", kind, centre, size, rng.unit() * 90.0)
            })
            .collect()
    }

    /// Random occupancy, `p` of the cells occupied.
    fn random_cells(seed: u64, n: usize, p: f64) -> Vec<bool> {
        let mut rng = crate::scenario::Xorshift::new(seed ^ 0x9e37_79b9);
        (0..n).map(|_| rng.unit() < p).collect()
    }

    fn twin_parts(s: &Site) -> (Grid, Occupancy, crate::field::PotentialField) {
        let g = Grid::for_site(s);
        let field = crate::field::PotentialField::build(
            &g,
            s,
            &vec![1.0; s.obstacles().len()],
            crate::field::InfluenceRadius::default(),
        );
        let occ = Occupancy::rasterise(&g, s, field.raster());
        (g, occ, field)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]

        /// A raster cell blocks exactly itself at radius 0, and beyond it
        /// every cell whose centre is within the radius of its centre; the
        /// clearance is the distance between centres.
        #[test]
        fn raster_cells_block_centre_to_centre(seed in proptest::prelude::any::<u64>(), k in 0usize..6) {
            let radius = [0.0, 0.1, 0.13, 0.2, 0.25, 0.35][k];
            let plain = site(&[], radius);
            let occupied = random_cells(seed, 1200, 0.03);
            let s = with_base(&plain, occupied.clone());
            let (g, occ, field) = twin_parts(&s);
            let marked: Vec<Point> = (0..g.len()).filter(|&i| occupied[i]).map(|i| g.center(i)).collect();
            for i in 0..g.len() {
                let nearest = marked.iter().map(|&m| (g.center(i) - m).norm()).fold(f64::INFINITY, f64::min);
                proptest::prop_assert_eq!(occ.is_blocked(i), nearest <= radius + TIE_TOLERANCE, "cell {}", i);
                let clearance = field.clearance(&g, &s, i);
                proptest::prop_assert!((clearance - nearest).abs() < 1e-9 || clearance == nearest, "cell {}: {} vs {}", i, clearance, nearest);
            }
            if radius == 0.0 {
                proptest::prop_assert_eq!(occ.as_slice(), &occupied[..]);
            }
        }

        /// A site whose base map is its own footprints' map (what the Nav2
        /// export writes) blocks the same cells, with the same clearance
        /// and potential, as the site itself.
        #[test]
        fn the_footprints_map_under_the_footprints_changes_nothing(
            seed in proptest::prelude::any::<u64>(), n in 0usize..6, k in 0usize..4, base in proptest::prelude::any::<bool>()
        ) {
            let radius = [0.0, 0.1, 0.15, 0.3][k];
            let mut a = site(&random_rects(seed, n), radius);
            if base {
                a = with_base(&a, random_cells(seed, 1200, 0.02));
            }
            let g = Grid::for_site(&a);
            let b = with_base(&a, Occupancy::footprints(&g, &a).as_slice().to_vec());
            let (ga, occ_a, field_a) = twin_parts(&a);
            let (_, occ_b, field_b) = twin_parts(&b);
            proptest::prop_assert_eq!(occ_a.as_slice(), occ_b.as_slice());
            proptest::prop_assert_eq!(field_a.potential(), field_b.potential());
            for i in 0..ga.len() {
                proptest::prop_assert_eq!(field_a.clearance(&ga, &a, i), field_b.clearance(&ga, &b, i));
            }
        }

        /// Raster cells that a solid covers are left to the solid: the
        /// vector rule already blocks every cell the raster rule would
        /// around them.
        #[test]
        fn covered_raster_cells_block_nothing_more(seed in proptest::prelude::any::<u64>(), n in 1usize..6, k in 0usize..4) {
            let radius = [0.0, 0.1, 0.15, 0.3][k];
            let s = with_base(&site(&random_rects(seed, n), radius), random_cells(seed, 1200, 0.05));
            let (g, occ, _) = twin_parts(&s);
            let every = edt::squared(g.width(), g.height(), s.base().unwrap().occupied());
            let reach = ((radius + TIE_TOLERANCE) / g.resolution()).powi(2);
            for (i, &d) in every.iter().enumerate() {
                if f64::from(d) <= reach {
                    proptest::prop_assert!(occ.is_blocked(i), "cell {}", i);
                }
            }
        }
    }

    #[test]
    fn moves_have_metric_lengths() {
        let m = Connectivity::Eight.moves(0.05);
        assert_eq!(m.len(), 8);
        assert!((m[7].length - 0.05 * 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(Connectivity::Four.moves(0.05).len(), 4);
    }
}
