//! IFC in (ISO 16739: IFC2X3 and IFC4, written as ISO 10303-21 STEP files):
//! the elements of one storey become obstacles whose footprint is the plan
//! of their part inside the robot's height band, and its spaces (`IfcSpace`)
//! zones that cost nothing until evidence raises them (`docs/method.md`,
//! "Rooms as zones"). Each element is named by the room it stands in and
//! by its material (`IfcRelAssociatesMaterial`).
//!
//! Meshing is `ifc-lite` (pinned: it agrees with IfcOpenShell on the shared
//! files, see `docs/formats.md`): world coordinates in metres, openings subtracted.
//! This module checks the file ([`step`]), picks the storey and walks
//! containment (IFC's `IfcRelContainedInSpatialStructure` and
//! `IfcRelAggregates`); `section.rs` cuts each element's mesh at the band;
//! `sweep.rs` meshes swept solids along their whole directrix. Strings come
//! decoded from the reader (ISO 10303-21 §7.3.3: `\X2\00FC\X0\` is ü, and
//! the `\X4\`, `\X\`, `\S\` and `\P?\` directives), so they are never
//! decoded again here: a second pass would corrupt a name holding a `\`.
//!
//! A file is read leniently, as IfcOpenShell reads it: a broken record
//! (bad syntax inside it, a dangling reference, a cycle) is a warning
//! naming its line and entity; an element whose placement, geometry or
//! openings depend on one is skipped with a warning naming both; the file
//! fails only when it is not STEP, is truncated, or nothing usable remains.

pub mod step;

mod section;
mod sweep;
#[cfg(test)]
mod tests;

use std::collections::{HashMap, HashSet};

use geo::{Area, Centroid, Contains, InteriorPoint, MultiPolygon};
use ifc_lite_core::{
    DecodedEntity, EntityDecoder, EntityScanner, IfcType, build_entity_index, has_geometry_by_name,
};
use ifc_lite_geometry::{GeometryRouter, Mesh, void_index_from_content};
use serde::Serialize;
use thiserror::Error;

use crate::site::footprint::{Aabb, Footprint};
use crate::site::georef::Georeference;
use crate::site::{DEFAULT_MARGIN, GainRule, ObstacleDraft, ObstacleKind, SiteDraft};
use crate::stop::{Stop, Stopped};
pub use section::union_all;
pub use step::BrokenRecord;
use step::{Checked, StepError};
pub use sweep::MITRE_LIMIT;

/// Classes that are never solid obstacles: voids, spaces (zones of their
/// own, [`IfcOptions::spaces`]), passable doors, notes.
const SKIP: &[&str] = &[
    "IFCOPENINGELEMENT",
    "IFCOPENINGSTANDARDCASE",
    "IFCSPACE",
    "IFCSITE",
    "IFCBUILDING",
    "IFCBUILDINGSTOREY",
    "IFCDOOR",
    "IFCDOORSTANDARDCASE",
    "IFCANNOTATION",
    "IFCVIRTUALELEMENT",
    "IFCGRID",
];

/// The robot's height band above a storey's elevation, metres: both ends
/// finite, the bottom below the top.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    low: f64,
    high: f64,
}

/// A band that is not one.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("the band must be finite with band_low < band_high, got {low} to {high}")]
pub struct BandError {
    /// Bottom given.
    pub low: f64,
    /// Top given.
    pub high: f64,
}

impl Band {
    /// Parses a band from `low` to `high` metres above the storey.
    pub fn new(low: f64, high: f64) -> Result<Band, BandError> {
        if low.is_finite() && high.is_finite() && low < high {
            Ok(Band { low, high })
        } else {
            Err(BandError { low, high })
        }
    }

    /// Bottom, metres above the storey.
    pub fn low(&self) -> f64 {
        self.low
    }

    /// Top, metres above the storey.
    pub fn high(&self) -> f64 {
        self.high
    }
}

impl Default for Band {
    /// From 5 cm, over kerbs and thresholds, to 1.8 m, a robot with a mast.
    fn default() -> Self {
        Band {
            low: 0.05,
            high: 1.8,
        }
    }
}

/// Where and how high to cut, and whether rooms are zones.
#[derive(Debug, Clone, PartialEq)]
pub struct IfcOptions {
    /// The robot's height band above the storey's elevation.
    pub band: Band,
    /// The storey: its name, or an elevation in metres (the nearest); `None`
    /// for the ground floor.
    pub storey: Option<String>,
    /// Whether the storey's spaces become zones ([`GainRule::AbovePrior`]).
    /// Either way they name the room each element stands in.
    pub spaces: bool,
}

impl Default for IfcOptions {
    /// The default band, the ground floor, spaces as zones.
    fn default() -> Self {
        IfcOptions {
            band: Band::default(),
            storey: None,
            spaces: true,
        }
    }
}

/// A storey of the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Storey {
    /// Its name as the file gives it (`IfcBuildingStorey.Name`).
    pub name: String,
    /// Elevation, metres.
    pub elevation: f64,
    /// Elements it holds, directly, in its spaces, or as their parts.
    pub elements: usize,
}

/// What was not read, or not read whole: an element whose geometry could
/// not be cut, or is known to be incomplete, or a broken record of the
/// file. Reported, never dropped silently.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// The element's GlobalId; empty for a broken record.
    pub global_id: String,
    /// IFC class, as the schema spells it (`IfcWindowStyle`).
    pub class: String,
    /// Its instance number in the file, if known.
    pub entity: Option<u32>,
    /// The line its record starts on, if known.
    pub line: Option<usize>,
    /// What went wrong.
    pub reason: String,
}

impl Warning {
    /// A broken record, as a warning.
    fn broken(b: &BrokenRecord) -> Warning {
        Warning {
            global_id: String::new(),
            class: display_class(&b.class),
            entity: b.entity,
            line: Some(b.line),
            reason: format!("the record is broken, left out: {}", b.reason),
        }
    }
}

/// Why an IFC file cannot be read at all.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IfcError {
    /// It is not a well-formed STEP file.
    #[error("IFC: malformed STEP file: {0}")]
    Step(StepError),
    /// It has no storey by the name or elevation asked for.
    #[error("IFC: no storey `{wanted}`: the file has {}",
        if .storeys.is_empty() { "none".to_string() } else { .storeys.join(", ") })]
    NoStorey {
        /// The storey asked for.
        wanted: String,
        /// The names of the storeys it has, in file order.
        storeys: Vec<String>,
    },
    /// Records are broken and no element could be read.
    #[error("IFC: no element could be read; the first bad record is {0}")]
    NothingRead(BrokenRecord),
    /// Nothing in the file (or the storey asked for) is a building element
    /// with geometry: faces, curves or types alone.
    #[error("IFC: no building elements on {}: nothing to cut",
        .0.as_ref().map_or("any storey".to_string(), |s| format!("storey `{s}`")))]
    NoElements(Option<String>),
    /// The caller stopped the read (its request timed out or went away).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// What an IFC file gave.
#[derive(Debug, Clone)]
pub struct IfcImport {
    /// The obstacles, before the site rules.
    pub draft: SiteDraft,
    /// Every storey found.
    pub storeys: Vec<Storey>,
    /// The storey cut, if the file has storeys.
    pub storey: Option<Storey>,
    /// The band it was cut at.
    pub band: Band,
    /// Elements whose geometry could not be read.
    pub warnings: Vec<Warning>,
    /// Elements with no part inside the band (slabs below it, ceilings above).
    pub outside_band: usize,
}

/// What an IFC import reports beside its draft; serialised as the
/// `ifc` member of a site upload's answer (the band is the request's own,
/// so it is not repeated there).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IfcReport {
    /// The storey cut, if the file has storeys.
    pub storey: Option<Storey>,
    /// Every storey found.
    pub storeys: Vec<Storey>,
    /// Elements whose geometry could not be read.
    pub warnings: Vec<Warning>,
    /// Elements with no part inside the band.
    pub outside_band: usize,
    /// The band it was cut at.
    #[serde(skip)]
    pub band: Band,
}

impl IfcImport {
    /// The draft, and the report of what was cut.
    pub fn into_parts(self) -> (SiteDraft, IfcReport) {
        let report = IfcReport {
            storey: self.storey,
            storeys: self.storeys,
            warnings: self.warnings,
            outside_band: self.outside_band,
            band: self.band,
        };
        (self.draft, report)
    }
}

/// An element's section at the band, before it is an obstacle.
struct Section {
    entity: DecodedEntity,
    /// IFC class, as the schema spells it.
    ifc_class: String,
    /// The plan inside the band, as cut.
    plan: MultiPolygon<f64>,
    /// The plan as the site's footprint rules accept it.
    footprint: Footprint,
    /// What is known to be missing from it.
    incomplete: Vec<Warning>,
}

/// A space of the storey: its id, its obstacle name (the room's name), and
/// its area and plan when it has a section in the band.
struct Room {
    id: u32,
    name: String,
    plan: Option<(f64, MultiPolygon<f64>)>,
}

/// What one element of the storey gave.
enum Cut {
    /// Its section, and warnings of what is known to be missing from it.
    Section(Box<Section>),
    /// Its geometry could not be read, or depends on a broken record.
    Warning(Warning),
    /// Nothing of it is inside the band.
    OutsideBand,
    /// Not an obstacle by its class, a body-less aggregate, or a broken
    /// record (warned of as one).
    Skipped,
}

/// Reads an IFC file: fails when it is not STEP or truncated
/// ([`IfcError::Step`]), names no storey it has ([`IfcError::NoStorey`]),
/// holds no building element there ([`IfcError::NoElements`]), or every
/// element is broken ([`IfcError::NothingRead`]); anything less is a
/// [`Warning`] beside what was read.
pub fn read(text: &str, options: &IfcOptions) -> Result<IfcImport, IfcError> {
    read_until(text, options, &Stop::never())
}

/// [`read`], giving up with [`IfcError::Stopped`] once `stop` is raised: it
/// is looked at between the passes over the file and before each element
/// is meshed and cut, the steps whose time grows with the file.
pub fn read_until(text: &str, options: &IfcOptions, stop: &Stop) -> Result<IfcImport, IfcError> {
    // The mesher skips what it cannot scan, silently; the check names every
    // broken record first, and the mesher is shown the file without them.
    let checked = step::check(text).map_err(IfcError::Step)?;
    stop.check()?;
    let clean = checked.sanitized(text);
    let text = clean.as_ref();
    let index = build_entity_index(text);
    let mut decoder = EntityDecoder::with_index(text, index);
    let scale = decoder.length_unit_scale();
    let mut router = GeometryRouter::with_units(text, &mut decoder);
    let notes = sweep::register(&mut router, scale);
    stop.check()?;
    let voids = void_index_from_content(text, &mut decoder);
    stop.check()?;
    let model = Model::scan(text, &mut decoder, scale);
    stop.check()?;
    if let Some(b) = model.units.and_then(|u| checked.fault_under(u)) {
        // Every length of the file is in its units.
        return Err(IfcError::NothingRead(b.clone()));
    }
    let mesh = |e: &DecodedEntity, d: &mut EntityDecoder| {
        let mesh = router.process_element_with_voids(e, d, &voids);
        let mut incomplete = notes.take();
        let dropped = router.take_unsupported_items();
        if !dropped.is_empty() {
            let mut items: Vec<String> = dropped
                .iter()
                .map(|(class, n)| format!("{} × {n}", display_class(class)))
                .collect();
            items.sort();
            incomplete.push(format!(
                "representation items not meshed ({}): it is smaller than drawn",
                items.join(", ")
            ));
        }
        mesh.map(|m| (m, incomplete))
    };
    let Chosen {
        storey,
        members,
        spaces,
    } = model.choose(options)?;
    let elevation = storey.as_ref().map_or(0.0, |s| s.elevation);
    let band = [elevation + options.band.low, elevation + options.band.high];
    // Spaces first: the elements need their plans to know their rooms.
    let mut rooms = Vec::new();
    let mut zones = Vec::new();
    let mut space_warnings = Vec::new();
    for id in spaces {
        stop.check()?;
        let Ok(entity) = decoder.decode_by_id(id) else {
            continue;
        };
        let global_id = entity.get_string(0).unwrap_or("").to_string();
        let name = space_name(&entity);
        let mut room = Room {
            id,
            name: name.clone().unwrap_or_else(|| global_id.clone()),
            plan: None,
        };
        match model.section(id, &mut decoder, &checked, mesh, band) {
            Cut::Section(s) => {
                let zone = ObstacleDraft {
                    family: model.family(id, &s.entity, &s.ifc_class),
                    description: None,
                    name,
                    ifc_class: Some(s.ifc_class),
                    material: model.material(id, &mut decoder),
                    room: None,
                    gain_rule: GainRule::AbovePrior,
                    id: global_id,
                    kind: ObstacleKind::Zone,
                    gain: None,
                    prior: None,
                    footprint: Ok(s.footprint),
                };
                zones.push((id, zone));
                space_warnings.extend(s.incomplete);
                room.plan = Some((s.plan.unsigned_area(), s.plan));
            }
            Cut::Warning(w) => space_warnings.push(w),
            Cut::OutsideBand | Cut::Skipped => {}
        }
        rooms.push(room);
    }
    let mut obstacles = Vec::new();
    let mut warnings = Vec::new();
    let mut outside_band = 0;
    let mut elements = 0;
    for id in members {
        stop.check()?;
        let cut = model.cut(id, &mut decoder, &checked, mesh, band);
        elements += usize::from(!matches!(cut, Cut::Skipped));
        match cut {
            Cut::Section(s) => {
                let room = model.room(id, &s.plan, &rooms);
                let s = *s;
                warnings.extend(s.incomplete);
                obstacles.push(ObstacleDraft {
                    family: model.family(id, &s.entity, &s.ifc_class),
                    description: None,
                    name: s.entity.get_string(2).map(str::to_string),
                    ifc_class: Some(s.ifc_class),
                    material: model.material(id, &mut decoder),
                    room,
                    gain_rule: GainRule::Mean,
                    id: s.entity.get_string(0).unwrap_or("").to_string(),
                    kind: ObstacleKind::Solid,
                    gain: None,
                    prior: None,
                    footprint: Ok(s.footprint),
                });
            }
            Cut::Warning(w) => warnings.push(w),
            Cut::OutsideBand => outside_band += 1,
            Cut::Skipped => {}
        }
    }
    if obstacles.is_empty()
        && let Some(first) = checked.broken.first()
    {
        return Err(IfcError::NothingRead(first.clone()));
    }
    if elements == 0 {
        return Err(IfcError::NoElements(options.storey.clone()));
    }
    let mut bounds = None;
    if options.spaces {
        warnings.extend(space_warnings);
        bounds = zone_bounds(&obstacles, &mut zones, &mut warnings, &checked);
        obstacles.extend(zones.into_iter().map(|(_, z)| z));
    }
    warnings.extend(checked.broken.iter().map(Warning::broken));
    Ok(IfcImport {
        draft: SiteDraft {
            name: model.project.clone(),
            obstacles,
            bounds,
            georeference: model.georeference(&mut decoder),
            ..Default::default()
        },
        storeys: model.levels.iter().map(|l| l.storey.clone()).collect(),
        storey,
        band: options.band,
        warnings,
        outside_band,
    })
}

/// The bounds of a site of `elements` and `zones`: the elements' extent plus
/// [`DEFAULT_MARGIN`], as the site would take from the elements alone, so
/// that a space reaching past the walls (an exterior space, a terrace) neither
/// widens nor moves the grid and every plan stays as it was without spaces.
/// A zone wholly outside them is left out with a warning. `None` (the site's
/// own rule) when either is empty.
fn zone_bounds(
    elements: &[ObstacleDraft],
    zones: &mut Vec<(u32, ObstacleDraft)>,
    warnings: &mut Vec<Warning>,
    checked: &Checked,
) -> Option<([f64; 2], [f64; 2])> {
    if zones.is_empty() {
        return None;
    }
    let bbox = |o: &ObstacleDraft| o.footprint.as_ref().ok().map(Footprint::bbox);
    // The same folds `Site::build` takes the extent by, so the bounds are
    // bit for bit the ones the elements alone would give.
    let extent = elements
        .iter()
        .filter_map(bbox)
        .reduce(|a, b| a.union(&b))?
        .inflate(DEFAULT_MARGIN);
    zones.retain(|(entity, z)| {
        let inside = bbox(z).is_some_and(|b: Aabb| b.intersects(&extent));
        if !inside {
            warnings.push(Warning {
                global_id: z.id.clone(),
                class: "IfcSpace".into(),
                entity: Some(*entity),
                line: checked.line_of(*entity),
                reason: format!(
                    "the space lies wholly outside the site's bounds (the storey's \
                     elements' extent plus {DEFAULT_MARGIN} m), left out"
                ),
            });
        }
        inside
    });
    Some(([extent.min.x, extent.min.y], [extent.max.x, extent.max.y]))
}

/// A space's obstacle name: its LongName and Name (its number) joined with a
/// space when both are given and differ (`Küche 6`, `Foyer A101`), else
/// whichever is given; `None` when neither is.
fn space_name(e: &DecodedEntity) -> Option<String> {
    match (label(e, 7), label(e, 2)) {
        (Some(long), Some(number)) if long != number => Some(format!("{long} {number}")),
        (Some(one), _) | (None, Some(one)) => Some(one),
        (None, None) => None,
    }
}

/// String attribute `slot` of `e`, trimmed; `None` when absent or blank.
fn label(e: &DecodedEntity, slot: usize) -> Option<String> {
    e.get_string(slot)
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
}

/// The mesh's vertices in world coordinates: its f32 positions about its
/// f64 origin.
fn world_vertices(mesh: &Mesh) -> Vec<[f64; 3]> {
    let o = mesh.origin;
    mesh.positions
        .chunks_exact(3)
        .map(|c| {
            [
                o[0] + f64::from(c[0]),
                o[1] + f64::from(c[1]),
                o[2] + f64::from(c[2]),
            ]
        })
        .collect()
}

/// A storey of the file: its description and what it holds, kept together
/// so that one cannot be paired with another's.
struct Level {
    storey: Storey,
    members: Vec<u32>,
    /// Its spaces (`IfcSpace`), aggregated under it or under its spaces.
    spaces: Vec<u32>,
}

/// What [`Model::choose`] picks: the storey (none in a file without
/// storeys), the elements to cut and the spaces to cut.
struct Chosen {
    storey: Option<Storey>,
    members: Vec<u32>,
    spaces: Vec<u32>,
}

/// The relations of the file that choosing and naming need.
struct Model {
    class: HashMap<u32, String>,
    /// The storeys that decode, in file order.
    levels: Vec<Level>,
    /// Structure → elements contained in it.
    contained: HashMap<u32, Vec<u32>>,
    /// Whole → parts.
    parts: HashMap<u32, Vec<u32>>,
    /// Element → the name of its type.
    type_name: HashMap<u32, String>,
    /// Element → its type object.
    type_of: HashMap<u32, u32>,
    /// Element or type → the material it is associated with, the first
    /// `IfcRelAssociatesMaterial` naming it.
    material: HashMap<u32, u32>,
    /// Element → the spatial structure containing it.
    container: HashMap<u32, u32>,
    /// Part → its whole.
    whole: HashMap<u32, u32>,
    /// Element → the openings voiding it.
    voids: HashMap<u32, Vec<u32>>,
    project: Option<String>,
    /// The project's unit assignment, which every length depends on.
    units: Option<u32>,
    /// The project's first representation context (its true north).
    context: Option<u32>,
    /// The first `IfcMapConversion` and `IfcSite`, for the georeference.
    map_conversion: Option<u32>,
    site: Option<u32>,
    /// Metres per file length unit.
    scale: f64,
}

impl Model {
    fn scan(text: &str, decoder: &mut EntityDecoder, scale: f64) -> Model {
        let mut m = Model {
            class: HashMap::new(),
            levels: Vec::new(),
            contained: HashMap::new(),
            parts: HashMap::new(),
            type_name: HashMap::new(),
            type_of: HashMap::new(),
            material: HashMap::new(),
            container: HashMap::new(),
            whole: HashMap::new(),
            voids: HashMap::new(),
            project: None,
            units: None,
            context: None,
            map_conversion: None,
            site: None,
            scale,
        };
        let mut scanner = EntityScanner::new(text);
        let mut relations = Vec::new();
        let mut storey_ids = Vec::new();
        while let Some((id, class, _, _)) = scanner.next_entity() {
            let class = class.to_ascii_uppercase();
            match class.as_str() {
                "IFCBUILDINGSTOREY" => storey_ids.push(id),
                "IFCRELCONTAINEDINSPATIALSTRUCTURE"
                | "IFCRELAGGREGATES"
                | "IFCRELDEFINESBYTYPE"
                | "IFCRELASSOCIATESMATERIAL"
                | "IFCRELVOIDSELEMENT" => relations.push((id, class.clone())),
                "IFCPROJECT" => {
                    let project = decoder.decode_by_id(id).ok();
                    m.project = project
                        .as_ref()
                        .and_then(|e| e.get_string(2).map(str::to_string));
                    m.units = project.as_ref().and_then(|e| e.get_ref(8));
                    m.context = project
                        .as_ref()
                        .and_then(|e| e.get_refs(7))
                        .and_then(|c| c.first().copied());
                }
                "IFCMAPCONVERSION" => {
                    m.map_conversion.get_or_insert(id);
                }
                "IFCSITE" => {
                    m.site.get_or_insert(id);
                }
                _ => {}
            }
            m.class.insert(id, class);
        }
        for (id, class) in relations {
            let Ok(e) = decoder.decode_by_id(id) else {
                continue;
            };
            match class.as_str() {
                "IFCRELCONTAINEDINSPATIALSTRUCTURE" => {
                    if let (Some(elements), Some(structure)) = (e.get_refs(4), e.get_ref(5)) {
                        for &element in &elements {
                            m.container.entry(element).or_insert(structure);
                        }
                        m.contained.entry(structure).or_default().extend(elements);
                    }
                }
                "IFCRELAGGREGATES" => {
                    if let (Some(whole), Some(parts)) = (e.get_ref(4), e.get_refs(5)) {
                        for &part in &parts {
                            m.whole.entry(part).or_insert(whole);
                        }
                        m.parts.entry(whole).or_default().extend(parts);
                    }
                }
                "IFCRELASSOCIATESMATERIAL" => {
                    if let (Some(objects), Some(material)) = (e.get_refs(4), e.get_ref(5)) {
                        for o in objects {
                            m.material.entry(o).or_insert(material);
                        }
                    }
                }
                "IFCRELVOIDSELEMENT" => {
                    if let (Some(host), Some(opening)) = (e.get_ref(4), e.get_ref(5)) {
                        m.voids.entry(host).or_default().push(opening);
                    }
                }
                _ => {
                    let Some(t) = e.get_ref(5) else {
                        continue;
                    };
                    let name = decoder
                        .decode_by_id(t)
                        .ok()
                        .and_then(|t| t.get_string(2).map(str::to_string));
                    for o in e.get_refs(4).into_iter().flatten() {
                        m.type_of.insert(o, t);
                        if let Some(name) = &name {
                            m.type_name.insert(o, name.clone());
                        }
                    }
                }
            }
        }
        for id in storey_ids {
            let Ok(e) = decoder.decode_by_id(id) else {
                continue;
            };
            let (members, spaces) = m.members(id);
            let storey = Storey {
                name: e.get_string(2).unwrap_or("").to_string(),
                elevation: e.get_float(9).unwrap_or(0.0) * scale,
                elements: members.len(),
            };
            m.levels.push(Level {
                storey,
                members,
                spaces,
            });
        }
        m
    }

    /// Where the model lies on the Earth: its `IfcMapConversion` to a map
    /// CRS named by an EPSG code, else its site's reference latitude and
    /// longitude with the true north of its context; `None` when neither
    /// reads.
    fn georeference(&self, decoder: &mut EntityDecoder) -> Option<Georeference> {
        if let Some(g) = self.map_conversion.and_then(|id| self.map(id, decoder)) {
            return Some(g);
        }
        let site = decoder.decode_by_id(self.site?).ok()?;
        // IfcCompoundPlaneAngleMeasure: degrees, minutes, seconds and
        // millionths of a second, all of one sign.
        let angle = |slot: usize| -> Option<f64> {
            let parts: Vec<f64> = site
                .get_list(slot)?
                .iter()
                .filter_map(|v| v.as_float())
                .collect();
            let scale = [1.0, 60.0, 3600.0, 3.6e9];
            (!parts.is_empty()).then(|| parts.iter().zip(scale).map(|(p, s)| p / s).sum())
        };
        let (latitude, longitude) = (angle(9)?, angle(10)?);
        let true_north = self
            .context
            .and_then(|c| decoder.decode_by_id(c).ok())
            .and_then(|c| c.get_ref(5))
            .and_then(|d| decoder.decode_by_id(d).ok())
            .and_then(|d| {
                let r = d.get_list(0)?;
                Some([r.first()?.as_float()?, r.get(1)?.as_float()?])
            })
            .unwrap_or([0.0, 1.0]);
        let g = Georeference::ReferencePoint {
            latitude,
            longitude,
            true_north,
        };
        g.check().is_ok().then_some(g)
    }

    /// An `IfcMapConversion` (SourceCRS, TargetCRS, Eastings, Northings,
    /// OrthogonalHeight, XAxisAbscissa, XAxisOrdinate, Scale) to a CRS named
    /// `EPSG:n`.
    fn map(&self, id: u32, decoder: &mut EntityDecoder) -> Option<Georeference> {
        let e = decoder.decode_by_id(id).ok()?;
        let crs = decoder.decode_by_id(e.get_ref(1)?).ok()?;
        let name = crs.get_string(0)?.trim().to_ascii_uppercase();
        let epsg = name.strip_prefix("EPSG:")?.trim().parse().ok()?;
        let g = Georeference::MapConversion {
            epsg,
            eastings: e.get_float(2)?,
            northings: e.get_float(3)?,
            x_axis: [e.get_float(5).unwrap_or(1.0), e.get_float(6).unwrap_or(0.0)],
            // Scale takes file units to map metres; a site metre is
            // 1 / scale file units.
            scale: e.get_float(7).unwrap_or(1.0) / self.scale,
        };
        g.check().is_ok().then_some(g)
    }

    /// Everything a structure holds: its contained elements, those of the
    /// spatial elements aggregated under it (spaces), and their parts; and
    /// apart, the spaces among them.
    fn members(&self, structure: u32) -> (Vec<u32>, Vec<u32>) {
        let mut out = Vec::new();
        let mut spaces = Vec::new();
        let mut seen = HashSet::new();
        let mut stack = vec![structure];
        while let Some(s) = stack.pop() {
            if !seen.insert(s) {
                continue;
            }
            if s != structure && self.is_space(s) {
                spaces.push(s);
            }
            for e in self.contained.get(&s).into_iter().flatten() {
                stack.push(*e);
                if !self.is_storey(*e) {
                    out.push(*e);
                }
            }
            for p in self.parts.get(&s).into_iter().flatten() {
                // A storey's sub-storeys are storeys of their own.
                if self.is_storey(*p) {
                    continue;
                }
                stack.push(*p);
                if s != structure || !self.is_space(*p) {
                    out.push(*p);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        spaces.sort_unstable();
        (out, spaces)
    }

    fn is_storey(&self, id: u32) -> bool {
        self.class
            .get(&id)
            .is_some_and(|c| c == "IFCBUILDINGSTOREY")
    }

    fn is_space(&self, id: u32) -> bool {
        self.class.get(&id).is_some_and(|c| c == "IFCSPACE")
    }

    /// The storey to cut, its members and its spaces.
    fn choose(&self, options: &IfcOptions) -> Result<Chosen, IfcError> {
        if self.levels.is_empty() {
            if let Some(want) = &options.storey {
                return Err(IfcError::NoStorey {
                    wanted: want.clone(),
                    storeys: Vec::new(),
                });
            }
            // No storeys (a single-element file): every product, in file
            // order so that obstacles come out in the same order every time.
            let mut all: Vec<u32> = self.class.keys().copied().collect();
            all.sort_unstable();
            let spaces = all.iter().copied().filter(|&i| self.is_space(i)).collect();
            return Ok(Chosen {
                storey: None,
                members: all,
                spaces,
            });
        }
        let pick = match &options.storey {
            Some(want) => {
                let by_name = self
                    .levels
                    .iter()
                    .position(|l| l.storey.name.eq_ignore_ascii_case(want.trim()));
                match (by_name, want.trim().parse::<f64>()) {
                    (Some(i), _) => i,
                    (None, Ok(z)) if z.is_finite() => self.nearest(z, false),
                    _ => {
                        return Err(IfcError::NoStorey {
                            wanted: want.clone(),
                            storeys: self.levels.iter().map(|l| l.storey.name.clone()).collect(),
                        });
                    }
                }
            }
            None => self.nearest(0.0, true),
        };
        let level = &self.levels[pick];
        Ok(Chosen {
            storey: Some(level.storey.clone()),
            members: level.members.clone(),
            spaces: level.spaces.clone(),
        })
    }

    /// What element `id` gives when its mesh is cut at `band` (absolute
    /// elevations); `mesh` meshes a decoded element, openings subtracted,
    /// and says what it knows to be missing from the mesh. A class of
    /// [`SKIP`] (a space among them) gives [`Cut::Skipped`].
    fn cut<E: std::fmt::Display>(
        &self,
        id: u32,
        decoder: &mut EntityDecoder,
        checked: &Checked,
        mesh: impl Fn(&DecodedEntity, &mut EntityDecoder) -> Result<(Mesh, Vec<String>), E>,
        band: [f64; 2],
    ) -> Cut {
        let Some(class) = self.class.get(&id) else {
            return Cut::Skipped;
        };
        if SKIP.contains(&class.as_str()) || !has_geometry_by_name(class) {
            return Cut::Skipped;
        }
        self.section(id, decoder, checked, mesh, band)
    }

    /// [`Model::cut`] whatever the class: the section of product `id`'s
    /// mesh at `band`.
    fn section<E: std::fmt::Display>(
        &self,
        id: u32,
        decoder: &mut EntityDecoder,
        checked: &Checked,
        mesh: impl Fn(&DecodedEntity, &mut EntityDecoder) -> Result<(Mesh, Vec<String>), E>,
        band: [f64; 2],
    ) -> Cut {
        let Some(class) = self.class.get(&id) else {
            return Cut::Skipped;
        };
        let ifc_class = display_class(class);
        let warning = |global_id: &str, reason: String| Warning {
            global_id: global_id.to_string(),
            class: ifc_class.clone(),
            entity: Some(id),
            line: checked.line_of(id),
            reason,
        };
        let entity = match decoder.decode_by_id(id) {
            Ok(e) => e,
            Err(e) => return Cut::Warning(warning("", format!("its record does not decode: {e}"))),
        };
        if entity.get_ref(6).is_none() {
            // No body of its own: an aggregate (a stair) whose parts are
            // members in their own right.
            return Cut::Skipped;
        }
        let global_id = entity.get_string(0).unwrap_or("");
        let warn = |reason: String| Cut::Warning(warning(global_id, reason));
        if let Some(reason) = self.depends_on_broken(&entity, checked, decoder) {
            return warn(reason);
        }
        let (mesh, incomplete) = match mesh(&entity, decoder) {
            Ok((m, _)) if m.indices.is_empty() => {
                return warn("the representation meshes to nothing".into());
            }
            Ok(m) => m,
            Err(e) => return warn(format!("geometry not read: {e}")),
        };
        let plan = section::section(&world_vertices(&mesh), &mesh.indices, band);
        if plan.unsigned_area() < 1e-8 {
            return Cut::OutsideBand;
        }
        let footprint = match section::footprint(&plan) {
            Ok(f) => f,
            Err(e) => return warn(format!("its section is not a valid polygon: {e}")),
        };
        let incomplete = incomplete
            .into_iter()
            .map(|r| warning(global_id, r))
            .collect();
        Cut::Section(Box::new(Section {
            entity,
            ifc_class,
            plan,
            footprint,
            incomplete,
        }))
    }

    /// The room element `id` stands in, by name: the space containing it
    /// (`IfcRelContainedInSpatialStructure`, directly or as a part of what
    /// is), else the smallest of `rooms` whose plan holds a point of its
    /// section `plan` (its centroid, or a point inside when that falls
    /// outside); `None` for an element on the rooms' boundaries, as a wall
    /// between two rooms is.
    fn room(&self, id: u32, plan: &MultiPolygon<f64>, rooms: &[Room]) -> Option<String> {
        if let Some(space) = self.container_space(id) {
            return rooms.iter().find(|r| r.id == space).map(|r| r.name.clone());
        }
        let point = plan
            .centroid()
            .filter(|c| plan.contains(c))
            .or_else(|| plan.interior_point())?;
        rooms
            .iter()
            .filter_map(|r| r.plan.as_ref().map(|(area, p)| (r, *area, p)))
            .filter(|(_, _, p)| p.contains(&point))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(r, _, _)| r.name.clone())
    }

    /// The space containing element `id`, or containing the whole it is a
    /// part of; `None` when its container is another structure.
    fn container_space(&self, id: u32) -> Option<u32> {
        let mut at = id;
        // Bounded: a broken file may aggregate in a cycle.
        for _ in 0..32 {
            if let Some(&structure) = self.container.get(&at) {
                return self.is_space(structure).then_some(structure);
            }
            at = *self.whole.get(&at)?;
        }
        None
    }

    /// The name of element `id`'s material: of the material associated
    /// with it, else with its type.
    fn material(&self, id: u32, decoder: &mut EntityDecoder) -> Option<String> {
        let own = self.material.get(&id).copied();
        let typed = self
            .type_of
            .get(&id)
            .and_then(|t| self.material.get(t))
            .copied();
        [own, typed]
            .into_iter()
            .flatten()
            .find_map(|m| self.material_name(m, decoder, 0))
    }

    /// The name a material definition gives (`IfcMaterialSelect`): an
    /// `IfcMaterial`'s own; a layer set's (or its usage's) thickest layer's,
    /// the first of equals; a list's, constituent set's or profile set's (or
    /// its usage's) first that has one.
    fn material_name(&self, id: u32, decoder: &mut EntityDecoder, depth: u8) -> Option<String> {
        // Bounded: a broken file may refer in a cycle.
        if depth > 6 {
            return None;
        }
        let e = decoder.decode_by_id(id).ok()?;
        let first = |ids: Vec<u32>, decoder: &mut EntityDecoder| {
            ids.into_iter()
                .find_map(|m| self.material_name(m, decoder, depth + 1))
        };
        match self.class.get(&id)?.as_str() {
            "IFCMATERIAL" => label(&e, 0),
            "IFCMATERIALLAYERSETUSAGE"
            | "IFCMATERIALPROFILESETUSAGE"
            | "IFCMATERIALPROFILESETUSAGETAPERING" => {
                first(e.get_ref(0).into_iter().collect(), decoder)
            }
            "IFCMATERIALLAYER" => first(e.get_ref(0).into_iter().collect(), decoder),
            "IFCMATERIALLAYERSET" => {
                let mut layers: Vec<(f64, u32)> = Vec::new();
                for layer in e.get_refs(0).unwrap_or_default() {
                    let Ok(l) = decoder.decode_by_id(layer) else {
                        continue;
                    };
                    if let Some(m) = l.get_ref(0) {
                        layers.push((l.get_float(1).unwrap_or(0.0), m));
                    }
                }
                // Stable: the first of equally thick layers stays first.
                layers.sort_by(|a, b| b.0.total_cmp(&a.0));
                first(layers.into_iter().map(|(_, m)| m).collect(), decoder)
            }
            "IFCMATERIALLIST" => first(e.get_refs(0).unwrap_or_default(), decoder),
            "IFCMATERIALCONSTITUENTSET" | "IFCMATERIALPROFILESET" => {
                first(e.get_refs(2).unwrap_or_default(), decoder)
            }
            "IFCMATERIALCONSTITUENT" | "IFCMATERIALPROFILE" => {
                first(e.get_ref(2).into_iter().collect(), decoder)
            }
            _ => None,
        }
    }

    /// Why an element cannot be cut as the file means it: its placement
    /// (slot 5), its geometry (slot 6) or an opening cut from it depends on
    /// a broken record. Its owner history and type do not count.
    fn depends_on_broken(
        &self,
        element: &DecodedEntity,
        checked: &Checked,
        decoder: &mut EntityDecoder,
    ) -> Option<String> {
        if checked.broken.is_empty() {
            return None;
        }
        let under =
            |slot: usize, e: &DecodedEntity| e.get_ref(slot).and_then(|r| checked.fault_under(r));
        for (slot, what) in [(5, "placement"), (6, "geometry")] {
            if let Some(b) = under(slot, element) {
                return Some(format!(
                    "skipped: its {what} depends on a broken record, {b}"
                ));
            }
        }
        for &opening in self.voids.get(&element.id).into_iter().flatten() {
            let fault = match decoder.decode_by_id(opening) {
                Ok(o) => under(5, &o).or_else(|| under(6, &o)),
                Err(_) => checked.fault_under(opening),
            };
            if let Some(b) = fault {
                return Some(format!(
                    "skipped: its opening #{opening} depends on a broken record, {b}"
                ));
            }
        }
        None
    }

    /// The storey nearest elevation `z`, among those holding elements if
    /// `occupied` (a foundation level below the ground floor holds none).
    fn nearest(&self, z: f64, occupied: bool) -> usize {
        (0..self.levels.len())
            .filter(|i| !occupied || self.levels[*i].storey.elements > 0)
            .min_by(|a, b| {
                let d = |i: &usize| (self.levels[*i].storey.elevation - z).abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(0)
    }

    /// The family an element reads as: its type's name, else its ObjectType,
    /// else its Name; a Revit "Family:Type:Id" gives its family part. Else
    /// its class, `ifc_class`.
    fn family(&self, id: u32, e: &DecodedEntity, ifc_class: &str) -> String {
        let revit = |name: &str| match name.split(':').collect::<Vec<_>>()[..] {
            [family, _, tag] if !family.is_empty() && tag.chars().all(|c| c.is_ascii_digit()) => {
                family.to_string()
            }
            _ => name.to_string(),
        };
        let type_name = self.type_name.get(&id).map(String::as_str);
        let object_type = e.get_string(4);
        match type_name.or(object_type).filter(|t| !t.is_empty()) {
            Some(t) => revit(t),
            None => match e.get_string(2) {
                Some(name) if name.split(':').count() == 3 => revit(name),
                _ => ifc_class.to_string(),
            },
        }
    }
}

/// `IFCWALLSTANDARDCASE` as the schema spells it, `IfcWallStandardCase`;
/// a class no schema knows keeps its STEP keyword.
fn display_class(class: &str) -> String {
    IfcType::from_str(class).name().to_string()
}
