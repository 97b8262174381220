//! The site model: obstacles with footprints and semantics, the plan bounds,
//! and a base map under them. The model only: reading and writing it in a
//! file format is the work of the `formats` module.
//!
//! A [`Site`] that exists is valid (`docs/method.md`, "Site model"): every number is finite, ids are
//! unique, footprints are simple, every obstacle's bounding box touches the bounds,
//! and the grid it implies fits the cell limit. Each importer (native JSON,
//! GeoJSON, IFC, Nav2 maps) fills a [`SiteDraft`] and hands it to
//! [`Site::build`], the one place the rules are checked.

pub mod basemap;
pub mod footprint;
pub mod georef;

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use footprint::{Aabb, Footprint, FootprintError, Point};

/// Grid cell size when a site names none, metres (the paper's node spacing).
pub const DEFAULT_RESOLUTION: f64 = 0.05;
/// Robot radius when a site names none, metres.
pub const DEFAULT_ROBOT_RADIUS: f64 = 0.15;
/// Base repulsive gain λ⁰ when an obstacle names none; see `docs/method.md`, "Defaults and calibration".
pub const DEFAULT_BASE_GAIN: f64 = 1.0;
/// Free margin around the obstacles when a site gives no bounds, metres.
pub const DEFAULT_MARGIN: f64 = 1.0;
/// Largest coordinate magnitude accepted, metres: far beyond any site, and small
/// enough that no distance or area computed from coordinates overflows.
pub const MAX_COORDINATE: f64 = 1e7;
/// Largest base gain and prior count accepted, for the same reason.
pub const MAX_GAIN: f64 = 1e6;
/// Smallest prior count accepted: below it the Beta function underflows and
/// its quantiles are not computable.
pub const MIN_PRIOR: f64 = 1e-3;
/// Most polygon vertices in one site, over all obstacles.
pub const MAX_SITE_VERTICES: usize = 262_144;

/// Whether the robot may drive over an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleKind {
    /// Blocks the cells it covers, inflated by the robot radius.
    #[default]
    Solid,
    /// Drivable, but repels (a fresh cement floor, a marked work area).
    Zone,
}

/// How an obstacle's belief scales its repulsive gain (`docs/method.md`,
/// "Rooms as zones").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GainRule {
    /// `λ = E[p] · λ⁰`: the paper's rule; an obstacle repels from the start.
    #[default]
    Mean,
    /// `λ = λ⁰ · max(0, E[p] − m₀) / (1 − m₀)`, `m₀` its prior's mean: no
    /// cost until evidence raises it above its prior (a room, which must not
    /// push the robot out of rooms by being there).
    AbovePrior,
}

/// A Beta(α, β) prior over "this obstacle is dangerous now"; both positive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prior {
    /// Pseudo-count of dangerous readings.
    pub alpha: f64,
    /// Pseudo-count of safe readings.
    pub beta: f64,
}

impl Prior {
    /// Whether both counts are in [[`MIN_PRIOR`], [`MAX_GAIN`]].
    pub fn is_valid(&self) -> bool {
        let positive = |v: f64| v.is_finite() && (MIN_PRIOR..=MAX_GAIN).contains(&v);
        positive(self.alpha) && positive(self.beta)
    }
}

impl Default for Prior {
    fn default() -> Self {
        Prior {
            alpha: 1.0,
            beta: 1.0,
        }
    }
}

/// Axis-aligned plan bounds of the site, `min < max` in both axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds(Aabb);

impl Bounds {
    /// Parses bounds; both extents must be positive and finite.
    pub fn new(min: [f64; 2], max: [f64; 2]) -> Result<Self, SiteError> {
        if ![min[0], min[1], max[0], max[1]]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(SiteError::NonFinite {
                field: "bounds".into(),
            });
        }
        if max[0] <= min[0] || max[1] <= min[1] {
            return Err(SiteError::EmptyBounds { min, max });
        }
        Ok(Bounds(Aabb {
            min: Point::new(min[0], min[1]),
            max: Point::new(max[0], max[1]),
        }))
    }

    /// The bounds as a box.
    pub fn aabb(&self) -> Aabb {
        self.0
    }
}

/// Limits a site must fit; the service sets them from its configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SiteLimits {
    /// Largest number of grid cells (width × height).
    pub max_cells: usize,
    /// Largest number of obstacles.
    pub max_obstacles: usize,
}

impl Default for SiteLimits {
    fn default() -> Self {
        SiteLimits {
            max_cells: 4_194_304,
            max_obstacles: 10_000,
        }
    }
}

/// One obstacle of a valid site.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Unique, non-empty id.
    pub id: String,
    /// Family or type name from the BIM ("Workstations", "Basic Wall").
    pub family: String,
    /// Display name; the id when the source gives none.
    pub name: String,
    /// Free-text description, shown to the sensor.
    pub description: Option<String>,
    /// The IFC class it was imported as (`IfcWallStandardCase`), if any.
    pub ifc_class: Option<String>,
    /// Its material's name, when the source gives one ("Leichtbeton").
    pub material: Option<String>,
    /// The name of the room it stands in, when the source places it in one.
    pub room: Option<String>,
    /// Whether it blocks.
    pub kind: ObstacleKind,
    /// Design-time base gain λ⁰ ≥ 0.
    pub base_gain: f64,
    /// How its belief scales that gain.
    pub gain_rule: GainRule,
    /// Prior belief about its danger, when the site gives one; otherwise the
    /// session's default prior applies.
    pub prior: Option<Prior>,
    /// Plan-view region.
    pub footprint: Footprint,
}

impl Obstacle {
    /// Its repulsive gain under belief `b`, by its [`GainRule`].
    pub fn gain(&self, b: &crate::belief::Belief) -> f64 {
        b.gain(self.base_gain, self.gain_rule)
    }

    /// Its danger under belief `b`, in [0, 1], by its [`GainRule`]
    /// ([`crate::belief::Belief::danger`]).
    pub fn danger(&self, b: &crate::belief::Belief) -> f64 {
        b.danger(self.gain_rule)
    }

    /// Whether it counts in clearance: every obstacle but one that costs
    /// nothing by being there ([`GainRule::AbovePrior`], a room), which is
    /// where the robot drives, not a thing it passes.
    pub fn has_clearance(&self) -> bool {
        self.gain_rule == GainRule::Mean
    }
}

/// An obstacle as an importer read it, before the site's rules are checked.
#[derive(Debug, Clone)]
pub struct ObstacleDraft {
    /// Id as given.
    pub id: String,
    /// Family as given.
    pub family: String,
    /// Name, if given.
    pub name: Option<String>,
    /// Description, if given.
    pub description: Option<String>,
    /// IFC class, if given.
    pub ifc_class: Option<String>,
    /// Material name, if given.
    pub material: Option<String>,
    /// Room name, if given.
    pub room: Option<String>,
    /// Kind; solid when not given.
    pub kind: ObstacleKind,
    /// Base gain, if given.
    pub gain: Option<f64>,
    /// Gain rule; [`GainRule::Mean`] when not given.
    pub gain_rule: GainRule,
    /// Prior, if given.
    pub prior: Option<Prior>,
    /// The footprint, or why it could not be built.
    pub footprint: Result<Footprint, FootprintError>,
}

/// A whole site as an importer read it.
#[derive(Debug, Clone, Default)]
pub struct SiteDraft {
    /// Site name, if given.
    pub name: Option<String>,
    /// Cell size, if given.
    pub resolution: Option<f64>,
    /// Robot radius, if given.
    pub robot_radius: Option<f64>,
    /// Bounds, if given; else the obstacles' extent plus [`DEFAULT_MARGIN`].
    pub bounds: Option<([f64; 2], [f64; 2])>,
    /// Obstacles in source order.
    pub obstacles: Vec<ObstacleDraft>,
    /// A raster of occupied pixels under the obstacles (a Nav2 map), as it
    /// was drawn; when given, its extent is the default bounds and its
    /// resolution the default cell size, so cells and pixels align. The site
    /// keeps it resampled onto its cells ([`basemap::BaseMap::resample`]).
    pub base: Option<basemap::BaseMap>,
    /// Where the site's metres lie on the Earth, if the source says.
    pub georeference: Option<georef::Georeference>,
}

/// Why a site is not valid. Each variant names the offending field or obstacle.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SiteError {
    /// The document is not the expected JSON; `path` is where it went wrong.
    #[error("malformed site JSON at `{path}`: {message}")]
    Malformed {
        /// Where the fault is (`/obstacles/2/footprint`).
        path: crate::pointer::JsonPointer,
        /// What the parser expected.
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("`{field}` is not a finite number")]
    NonFinite {
        /// The field.
        field: String,
    },
    /// The cell size is zero or negative.
    #[error("resolution must be positive, got {0}")]
    Resolution(f64),
    /// The robot radius is negative.
    #[error("robot_radius must be zero or positive, got {0}")]
    RobotRadius(f64),
    /// Bounds with no area.
    #[error("bounds are empty: min {min:?}, max {max:?}")]
    EmptyBounds {
        /// Given minimum.
        min: [f64; 2],
        /// Given maximum.
        max: [f64; 2],
    },
    /// Neither bounds nor obstacles to take them from.
    #[error("a site with no obstacles needs explicit bounds")]
    NoBounds,
    /// An obstacle id is empty.
    #[error("obstacle #{index} has an empty id")]
    EmptyId {
        /// Position in the obstacle list.
        index: usize,
    },
    /// Two obstacles share an id.
    #[error("obstacle id `{0}` is used twice")]
    DuplicateId(String),
    /// A text field is longer than its limit ([`TextLimits`]).
    #[error("{field} is {len} characters long; at most {max} are allowed")]
    TextTooLong {
        /// The field: `name`, or `obstacle #3 (`w-1…`) description`.
        field: String,
        /// Its length, characters.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// An obstacle's footprint is invalid.
    #[error("obstacle `{obstacle}`: {source}")]
    Footprint {
        /// Obstacle id.
        obstacle: String,
        /// What is wrong with it.
        source: FootprintError,
    },
    /// An obstacle's gain is negative, not finite or above [`MAX_GAIN`].
    #[error("obstacle `{obstacle}`: gain must be in [0, 1e6], got {value}")]
    Gain {
        /// Obstacle id.
        obstacle: String,
        /// Given gain.
        value: f64,
    },
    /// An obstacle's prior has a count outside [[`MIN_PRIOR`], [`MAX_GAIN`]].
    #[error("obstacle `{obstacle}`: prior alpha and beta must be in [0.001, 1e6]")]
    Prior {
        /// Obstacle id.
        obstacle: String,
    },
    /// A coordinate beyond ±[`MAX_COORDINATE`].
    #[error("`{field}` has a coordinate beyond ±1e7 m")]
    FarAway {
        /// The field or obstacle.
        field: String,
    },
    /// An obstacle lies wholly outside the bounds.
    #[error("obstacle `{0}` lies outside the site bounds")]
    OutsideBounds(String),
    /// The grid would have more cells than allowed.
    #[error("grid of {width} x {height} cells exceeds the limit of {limit} cells")]
    TooManyCells {
        /// Cells across.
        width: usize,
        /// Cells up.
        height: usize,
        /// The limit.
        limit: usize,
    },
    /// More polygon vertices than [`MAX_SITE_VERTICES`].
    #[error("{0} polygon vertices exceed the limit of 262144")]
    TooManyVertices(usize),
    /// The base map is not a valid raster.
    #[error("base map: {0}")]
    Map(#[from] basemap::BaseMapError),
    /// The georeference has a number out of range.
    #[error(transparent)]
    Georeference(#[from] georef::GeorefError),
    /// More obstacles than allowed.
    #[error("{count} obstacles exceed the limit of {limit}")]
    TooManyObstacles {
        /// Obstacles given.
        count: usize,
        /// The limit.
        limit: usize,
    },
}

impl SiteError {
    /// Stable machine code for this error (the HTTP `code` field).
    pub fn code(&self) -> &'static str {
        match self {
            SiteError::Malformed { .. } => "malformed_json",
            SiteError::TooManyCells { .. } => "grid_too_large",
            SiteError::TooManyObstacles { .. } | SiteError::TooManyVertices(_) => {
                "too_many_obstacles"
            }
            _ => "invalid_site",
        }
    }
}

/// A valid site: see the module docs for what that guarantees.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    name: String,
    resolution: f64,
    robot_radius: f64,
    bounds: Bounds,
    obstacles: Vec<Obstacle>,
    /// Obstacle indices in the order of their ids: [`Site::index_of`] by
    /// bisection, so resolving every id of a reading is `n log n`, not `n²`.
    by_id: Vec<u32>,
    base: Option<std::sync::Arc<basemap::BaseMap>>,
    georeference: Option<georef::Georeference>,
}

impl Site {
    /// Checks a draft against the site rules and `limits`.
    pub fn build(draft: SiteDraft, limits: &SiteLimits) -> Result<Site, SiteError> {
        let resolution = draft
            .resolution
            .or(draft.base.as_ref().map(|b| b.resolution()))
            .unwrap_or(DEFAULT_RESOLUTION);
        let robot_radius = draft.robot_radius.unwrap_or(DEFAULT_ROBOT_RADIUS);
        finite("resolution", resolution)?;
        finite("robot_radius", robot_radius)?;
        if resolution <= 0.0 {
            return Err(SiteError::Resolution(resolution));
        }
        if robot_radius < 0.0 {
            return Err(SiteError::RobotRadius(robot_radius));
        }
        bounded(|| "name".into(), draft.name.as_deref(), TextLimits::NAME)?;
        if draft.obstacles.len() > limits.max_obstacles {
            return Err(SiteError::TooManyObstacles {
                count: draft.obstacles.len(),
                limit: limits.max_obstacles,
            });
        }
        let vertices: usize = draft
            .obstacles
            .iter()
            .filter_map(|o| o.footprint.as_ref().ok())
            .map(Footprint::vertex_count)
            .sum();
        if vertices > MAX_SITE_VERTICES {
            return Err(SiteError::TooManyVertices(vertices));
        }
        if let Some(g) = &draft.georeference {
            g.check()?;
        }
        let obstacles = build_obstacles(draft.obstacles)?;
        let bounds = match (draft.bounds, &draft.base) {
            (Some((min, max)), _) => Bounds::new(min, max)?,
            (None, Some(base)) => {
                let e = base.extent();
                Bounds::new([e.min.x, e.min.y], [e.max.x, e.max.y])?
            }
            (None, None) => extent(&obstacles)?,
        };
        if !near(&bounds.aabb()) {
            return Err(SiteError::FarAway {
                field: "bounds".into(),
            });
        }
        if let Some(o) = obstacles
            .iter()
            .find(|o| !o.footprint.bbox().intersects(&bounds.aabb()))
        {
            return Err(SiteError::OutsideBounds(o.id.clone()));
        }
        let mut by_id: Vec<u32> = (0..obstacles.len() as u32).collect();
        by_id.sort_unstable_by(|&a, &b| obstacles[a as usize].id.cmp(&obstacles[b as usize].id));
        let mut site = Site {
            name: draft.name.unwrap_or_else(|| "site".into()),
            resolution,
            robot_radius,
            bounds,
            obstacles,
            by_id,
            base: None,
            georeference: draft.georeference,
        };
        let (width, height) = site.grid_size();
        // Searches index cells with u32.
        if width.saturating_mul(height) > limits.max_cells.min(u32::MAX as usize) {
            return Err(SiteError::TooManyCells {
                width,
                height,
                limit: limits.max_cells,
            });
        }
        // Only now that the grid is known to fit: resampling allocates it.
        site.base = draft.base.map(|b| {
            let origin = bounds.aabb().min;
            std::sync::Arc::new(b.resample(origin, resolution, width, height))
        });
        Ok(site)
    }

    /// Site name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Cell size, metres (> 0).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Robot radius, metres (≥ 0).
    pub fn robot_radius(&self) -> f64 {
        self.robot_radius
    }

    /// Plan bounds.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// Obstacles in source order; their positions are the obstacle indices used
    /// by beliefs and fields.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The base occupancy layer, if the site has one, on the site's own
    /// cells: its pixel `(x, y)` is cell `(x, y)` of the grid over the
    /// bounds ([`Site::grid_size`] pixels, origin the bounds' south-west
    /// corner, side [`Site::resolution`]).
    pub fn base(&self) -> Option<&basemap::BaseMap> {
        self.base.as_deref()
    }

    /// Where the site's metres lie on the Earth, if its source said.
    pub fn georeference(&self) -> Option<&georef::Georeference> {
        self.georeference.as_ref()
    }

    /// Index of the obstacle with this id, by bisection (`O(log n)`).
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.by_id
            .binary_search_by(|&i| self.obstacles[i as usize].id.as_str().cmp(id))
            .ok()
            .map(|k| self.by_id[k] as usize)
    }

    /// Obstacle indices in the order of their ids (byte-wise, as a
    /// `BTreeMap<String, _>` orders them).
    pub fn by_id(&self) -> &[u32] {
        &self.by_id
    }

    /// Cells across and up that cover the bounds.
    pub fn grid_size(&self) -> (usize, usize) {
        let b = self.bounds.aabb();
        let cells = |extent: f64| {
            let n = (extent / self.resolution - 1e-9).ceil();
            // Saturating: a huge count is caught by the cell limit, not by overflow.
            if n >= usize::MAX as f64 {
                usize::MAX
            } else {
                (n as usize).max(1)
            }
        };
        (cells(b.max.x - b.min.x), cells(b.max.y - b.min.y))
    }
}

fn finite(field: &str, v: f64) -> Result<(), SiteError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SiteError::NonFinite {
            field: field.into(),
        })
    }
}

/// Most characters of each text a site (and a session) holds: enough for any name a BIM tool
/// writes (an IFC GlobalId is 22 characters, a Revit family and type name
/// rarely 100), small enough that 10,000 obstacles of text stay a few
/// megabytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextLimits;

impl TextLimits {
    /// An obstacle id.
    pub const ID: usize = 256;
    /// A name: the site's, an obstacle's, its family, IFC class, material
    /// and room.
    pub const NAME: usize = 1024;
    /// An obstacle's description.
    pub const DESCRIPTION: usize = 4096;
    /// Who or what a reading came from (`source`).
    pub const SOURCE: usize = 256;
}

/// `text` (the field `field`) when it is at most `max` characters.
fn bounded(
    field: impl FnOnce() -> String,
    text: Option<&str>,
    max: usize,
) -> Result<(), SiteError> {
    match text.and_then(|t| crate::param::chars_over(t, max)) {
        Some(len) => Err(SiteError::TextTooLong {
            field: field(),
            len,
            max,
        }),
        None => Ok(()),
    }
}

/// Checks every text of obstacle `d`, #`index`, against [`TextLimits`].
fn bounded_texts(index: usize, d: &ObstacleDraft) -> Result<(), SiteError> {
    let id: String = d.id.chars().take(40).collect();
    let at = |what: &str| format!("obstacle #{index} (`{id}`) {what}");
    bounded(|| at("id"), Some(&d.id), TextLimits::ID)?;
    bounded(|| at("family"), Some(&d.family), TextLimits::NAME)?;
    bounded(|| at("name"), d.name.as_deref(), TextLimits::NAME)?;
    bounded(|| at("ifc_class"), d.ifc_class.as_deref(), TextLimits::NAME)?;
    bounded(|| at("material"), d.material.as_deref(), TextLimits::NAME)?;
    bounded(|| at("room"), d.room.as_deref(), TextLimits::NAME)?;
    bounded(
        || at("description"),
        d.description.as_deref(),
        TextLimits::DESCRIPTION,
    )
}

fn build_obstacles(drafts: Vec<ObstacleDraft>) -> Result<Vec<Obstacle>, SiteError> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::with_capacity(drafts.len());
    for (index, d) in drafts.into_iter().enumerate() {
        if d.id.trim().is_empty() {
            return Err(SiteError::EmptyId { index });
        }
        bounded_texts(index, &d)?;
        if !seen.insert(d.id.clone()) {
            return Err(SiteError::DuplicateId(d.id));
        }
        let footprint = d.footprint.map_err(|source| SiteError::Footprint {
            obstacle: d.id.clone(),
            source,
        })?;
        if !near(&footprint.bbox()) {
            return Err(SiteError::FarAway {
                field: format!("obstacle `{}`", d.id),
            });
        }
        let base_gain = d.gain.unwrap_or(DEFAULT_BASE_GAIN);
        if !base_gain.is_finite() || !(0.0..=MAX_GAIN).contains(&base_gain) {
            return Err(SiteError::Gain {
                obstacle: d.id,
                value: base_gain,
            });
        }
        if d.prior.is_some_and(|p| !p.is_valid()) {
            return Err(SiteError::Prior { obstacle: d.id });
        }
        let prior = d.prior;
        out.push(Obstacle {
            name: d.name.unwrap_or_else(|| d.id.clone()),
            id: d.id,
            family: d.family,
            description: d.description,
            ifc_class: d.ifc_class,
            material: d.material,
            room: d.room,
            kind: d.kind,
            base_gain,
            gain_rule: d.gain_rule,
            prior,
            footprint,
        });
    }
    Ok(out)
}

fn near(b: &Aabb) -> bool {
    [b.min.x, b.min.y, b.max.x, b.max.y]
        .iter()
        .all(|v| v.abs() <= MAX_COORDINATE)
}

fn extent(obstacles: &[Obstacle]) -> Result<Bounds, SiteError> {
    let b = obstacles
        .iter()
        .map(|o| o.footprint.bbox())
        .reduce(|a, b| a.union(&b))
        .ok_or(SiteError::NoBounds)?
        .inflate(DEFAULT_MARGIN);
    Bounds::new([b.min.x, b.min.y], [b.max.x, b.max.y])
}
