//! IFC (STEP; IFC2X3 and IFC4) in: the elements of one storey become obstacles
//! whose footprint is the plan of their part inside the robot's height band.
//!
//! Meshing is `ifc-lite` (pinned: it agrees with IfcOpenShell on the shared
//! files, see the README): world coordinates in metres, openings subtracted.
//! This module picks the storey, walks containment, and sections each mesh:
//! the plan of a solid's part inside a slab `lo ≤ z ≤ hi` is the projection of
//! its non-vertical faces clipped to the slab together with its horizontal
//! cross-sections at the slab's limits. Projecting faces alone loses walls,
//! whose faces are vertical; a full-height projection closes every doorway
//! under its lintel.

use std::collections::{HashMap, HashSet};

use geo::{Area, Contains, Coord, LineString, MultiPolygon, Polygon as GeoPolygon, Simplify};
use ifc_lite_core::{
    EntityDecoder, EntityScanner, IfcType, build_entity_index, has_geometry_by_name,
};
use ifc_lite_geometry::{GeometryRouter, void_index_from_content};
use serde::Serialize;

use super::footprint::{Footprint, Polygon};
use super::{ObstacleDraft, ObstacleKind, SiteDraft, SiteError};

/// Classes that are never obstacles: voids, spaces, passable doors, notes.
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

/// Where and how high to cut.
#[derive(Debug, Clone, PartialEq)]
pub struct IfcOptions {
    /// The robot's height band above the storey's elevation, metres.
    pub band: [f64; 2],
    /// The storey: its name, or an elevation in metres (the nearest); `None`
    /// for the ground floor.
    pub storey: Option<String>,
}

impl Default for IfcOptions {
    fn default() -> Self {
        IfcOptions {
            band: [0.05, 1.8],
            storey: None,
        }
    }
}

/// A storey of the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Storey {
    /// Name.
    pub name: String,
    /// Elevation, metres.
    pub elevation: f64,
    /// Elements it holds, directly, in its spaces, or as their parts.
    pub elements: usize,
}

/// An element whose geometry could not be read: reported, never dropped
/// silently.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// GlobalId.
    pub global_id: String,
    /// IFC class.
    pub class: String,
    /// What went wrong.
    pub reason: String,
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
    /// Elements whose geometry could not be read.
    pub warnings: Vec<Warning>,
    /// Elements with no part inside the band (slabs below it, ceilings above).
    pub outside_band: usize,
}

fn invalid(message: impl Into<String>) -> SiteError {
    SiteError::Ifc(message.into())
}

/// Reads an IFC file.
pub fn read(text: &str, options: &IfcOptions) -> Result<IfcImport, SiteError> {
    // The mesher skips what it cannot scan; a malformed file is refused
    // first, by line and entity.
    super::step::check(text).map_err(|e| invalid(format!("malformed STEP file: {e}")))?;
    let index = build_entity_index(text);
    let mut decoder = EntityDecoder::with_index(text, index);
    let scale = decoder.length_unit_scale();
    let router = GeometryRouter::with_units(text, &mut decoder);
    let voids = void_index_from_content(text, &mut decoder);
    let model = Model::scan(text, &mut decoder, scale);
    let (storey, members) = model.choose(options)?;
    let elevation = storey.as_ref().map_or(0.0, |s| s.elevation);
    let band = [elevation + options.band[0], elevation + options.band[1]];
    let mut obstacles = Vec::new();
    let mut warnings = Vec::new();
    let mut outside_band = 0;
    let mut broken = Vec::new();
    for id in members {
        let Some(class) = model.class.get(&id) else {
            continue;
        };
        if SKIP.contains(&class.as_str()) || !has_geometry_by_name(class) {
            continue;
        }
        let ifc_class = display_class(class);
        let entity = match decoder.decode_by_id(id) {
            Ok(e) => e,
            Err(e) => {
                // A broken record is named, not skipped in silence.
                broken.push(format!("entity #{id} ({ifc_class}): {e}"));
                continue;
            }
        };
        let global_id = entity.get_string(0).unwrap_or("").to_string();
        let warn = |reason: String| Warning {
            global_id: global_id.clone(),
            class: ifc_class.clone(),
            reason,
        };
        if entity.get_ref(6).is_none() {
            // No body of its own: an aggregate (a stair) whose parts are
            // members in their own right.
            continue;
        }
        let mesh = match router.process_element_with_voids(&entity, &mut decoder, &voids) {
            Ok(m) => m,
            Err(e) => {
                warnings.push(warn(format!("geometry not read: {e}")));
                continue;
            }
        };
        if mesh.indices.is_empty() {
            warnings.push(warn("the representation meshes to nothing".into()));
            continue;
        }
        let o = mesh.origin;
        let vertices: Vec<[f64; 3]> = mesh
            .positions
            .chunks_exact(3)
            .map(|c| {
                [
                    o[0] + f64::from(c[0]),
                    o[1] + f64::from(c[1]),
                    o[2] + f64::from(c[2]),
                ]
            })
            .collect();
        let plan = section(&vertices, &mesh.indices, band);
        if plan.unsigned_area() < 1e-8 {
            outside_band += 1;
            continue;
        }
        let footprint = match footprint(&plan) {
            Ok(f) => f,
            Err(e) => {
                warnings.push(warn(format!("its section is not a valid polygon: {e}")));
                continue;
            }
        };
        let name = entity.get_string(2).map(str::to_string);
        obstacles.push(ObstacleDraft {
            family: model.family(id, &entity, &ifc_class),
            description: None,
            ifc_class: Some(ifc_class),
            id: global_id,
            name,
            kind: ObstacleKind::Solid,
            gain: None,
            prior: None,
            footprint: Ok(footprint),
        });
    }
    if obstacles.is_empty()
        && let Some(first) = broken.first()
    {
        return Err(invalid(format!(
            "no element could be read; the first bad record is {first}"
        )));
    }
    warnings.extend(broken.into_iter().map(|reason| Warning {
        global_id: String::new(),
        class: String::new(),
        reason,
    }));
    Ok(IfcImport {
        draft: SiteDraft {
            name: model.project.clone(),
            obstacles,
            ..Default::default()
        },
        storeys: model.levels.iter().map(|l| l.storey.clone()).collect(),
        storey,
        warnings,
        outside_band,
    })
}

/// A storey of the file: its description and what it holds, kept together
/// so that one cannot be paired with another's.
struct Level {
    storey: Storey,
    members: Vec<u32>,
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
    project: Option<String>,
}

impl Model {
    fn scan(text: &str, decoder: &mut EntityDecoder, scale: f64) -> Model {
        let mut m = Model {
            class: HashMap::new(),
            levels: Vec::new(),
            contained: HashMap::new(),
            parts: HashMap::new(),
            type_name: HashMap::new(),
            project: None,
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
                | "IFCRELDEFINESBYTYPE" => relations.push((id, class.clone())),
                "IFCPROJECT" => {
                    m.project = decoder
                        .decode_by_id(id)
                        .ok()
                        .and_then(|e| e.get_string(2).map(str::to_string))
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
                        m.contained.entry(structure).or_default().extend(elements);
                    }
                }
                "IFCRELAGGREGATES" => {
                    if let (Some(whole), Some(parts)) = (e.get_ref(4), e.get_refs(5)) {
                        m.parts.entry(whole).or_default().extend(parts);
                    }
                }
                _ => {
                    let name = e
                        .get_ref(5)
                        .and_then(|t| decoder.decode_by_id(t).ok())
                        .and_then(|t| t.get_string(2).map(str::to_string));
                    if let (Some(objects), Some(name)) = (e.get_refs(4), name) {
                        for o in objects {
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
            let members = m.members(id);
            let storey = Storey {
                name: e.get_string(2).unwrap_or("").to_string(),
                elevation: e.get_float(9).unwrap_or(0.0) * scale,
                elements: members.len(),
            };
            m.levels.push(Level { storey, members });
        }
        m
    }

    /// Everything a structure holds: its contained elements, those of the
    /// spatial elements aggregated under it (spaces), and their parts.
    fn members(&self, structure: u32) -> Vec<u32> {
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        let mut stack = vec![structure];
        while let Some(s) = stack.pop() {
            if !seen.insert(s) {
                continue;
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
                if s != structure || self.class.get(p).is_some_and(|c| c != "IFCSPACE") {
                    out.push(*p);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    fn is_storey(&self, id: u32) -> bool {
        self.class
            .get(&id)
            .is_some_and(|c| c == "IFCBUILDINGSTOREY")
    }

    /// The storey to cut and its members.
    fn choose(&self, options: &IfcOptions) -> Result<(Option<Storey>, Vec<u32>), SiteError> {
        if self.levels.is_empty() {
            // No storeys (a single-element file): every product, in file
            // order so that obstacles come out in the same order every time.
            let mut all: Vec<u32> = self.class.keys().copied().collect();
            all.sort_unstable();
            return Ok((None, all));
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
                        let names: Vec<&str> =
                            self.levels.iter().map(|l| l.storey.name.as_str()).collect();
                        return Err(invalid(format!(
                            "no storey `{want}`: the file has {}",
                            names.join(", ")
                        )));
                    }
                }
            }
            None => self.nearest(0.0, true),
        };
        let level = &self.levels[pick];
        Ok((Some(level.storey.clone()), level.members.clone()))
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
    fn family(&self, id: u32, e: &ifc_lite_core::DecodedEntity, ifc_class: &str) -> String {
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

/// Sutherland–Hodgman clip of a polygon to `z ≥ at` (`above`) or `z ≤ at`.
fn clip(poly: &[[f64; 3]], at: f64, above: bool) -> Vec<[f64; 3]> {
    let inside = |p: &[f64; 3]| if above { p[2] >= at } else { p[2] <= at };
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if inside(&a) {
            out.push(a);
        }
        if inside(&a) != inside(&b) {
            let t = (at - a[2]) / (b[2] - a[2]);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), at]);
        }
    }
    out
}

/// Whether a triangle is (nearly) vertical: it projects to a sliver, which
/// the cross-sections already cover, and slivers make polygon unions fragile.
fn steep(t: &[[f64; 3]]) -> bool {
    let (u, v) = (
        [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]],
        [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]],
    );
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    len == 0.0 || n[2].abs() < 1e-3 * len
}

fn ring(points: &[[f64; 2]]) -> GeoPolygon<f64> {
    let coords: Vec<Coord<f64>> = points.iter().map(|p| Coord { x: p[0], y: p[1] }).collect();
    GeoPolygon::new(LineString::from(coords), vec![])
}

/// The plan of the mesh's part inside `band`.
fn section(vertices: &[[f64; 3]], indices: &[u32], band: [f64; 2]) -> MultiPolygon<f64> {
    let mut pieces: Vec<GeoPolygon<f64>> = Vec::new();
    for t in indices.chunks_exact(3) {
        let tri: Vec<[f64; 3]> = t.iter().map(|i| vertices[*i as usize]).collect();
        let (zmin, zmax) = tri
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[2]), hi.max(v[2]))
            });
        if zmax < band[0] || zmin > band[1] || steep(&tri) {
            continue;
        }
        let clipped = clip(&clip(&tri, band[0], true), band[1], false);
        if clipped.len() < 3 {
            continue;
        }
        let flat: Vec<[f64; 2]> = clipped.iter().map(|p| [p[0], p[1]]).collect();
        let p = ring(&flat);
        if p.unsigned_area() > 1e-10 {
            pieces.push(p);
        }
    }
    for z in [band[0] + 1e-5, band[1] - 1e-5] {
        pieces.extend(cross_section(vertices, indices, z));
    }
    if pieces.is_empty() {
        return MultiPolygon::new(vec![]);
    }
    union_all(&pieces)
}

/// The union of `pieces`, pairwise in a balanced tree. (`geo::unary_union`
/// came out empty on some furniture meshes of the shared files where
/// pairwise unions give IfcOpenShell's area exactly.)
pub fn union_all(pieces: &[GeoPolygon<f64>]) -> MultiPolygon<f64> {
    use geo::BooleanOps;
    match pieces {
        [] => MultiPolygon::new(vec![]),
        [one] => MultiPolygon::new(vec![one.clone()]),
        _ => {
            let (a, b) = pieces.split_at(pieces.len() / 2);
            union_all(a).union(&union_all(b))
        }
    }
}

/// The regions a horizontal plane at `z` cuts from the mesh: its triangles'
/// segments chained into loops, filled.
fn cross_section(vertices: &[[f64; 3]], indices: &[u32], z: f64) -> Vec<GeoPolygon<f64>> {
    // Meshes repeat a vertex per face, so segment ends are matched by
    // position (to a micrometre), each computed from its edge's ends in a
    // fixed order so that coincident edges give the same point.
    type Key = (i64, i64);
    let point = |a: [f64; 3], b: [f64; 3]| {
        let (p, q) = if (a[0], a[1], a[2]) <= (b[0], b[1], b[2]) {
            (a, b)
        } else {
            (b, a)
        };
        let t = (z - p[2]) / (q[2] - p[2]);
        [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]
    };
    let key = |p: [f64; 2]| -> Key { ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64) };
    let mut next: HashMap<Key, Vec<Key>> = HashMap::new();
    let mut at: HashMap<Key, [f64; 2]> = HashMap::new();
    for t in indices.chunks_exact(3) {
        let v = [
            vertices[t[0] as usize],
            vertices[t[1] as usize],
            vertices[t[2] as usize],
        ];
        let ends: Vec<[f64; 2]> = [(0, 1), (1, 2), (2, 0)]
            .into_iter()
            .filter(|(i, j)| (v[*i][2] < z) != (v[*j][2] < z))
            .map(|(i, j)| point(v[i], v[j]))
            .collect();
        if let [p, q] = ends[..] {
            let (kp, kq) = (key(p), key(q));
            if kp == kq {
                continue;
            }
            at.entry(kp).or_insert(p);
            at.entry(kq).or_insert(q);
            next.entry(kp).or_default().push(kq);
            next.entry(kq).or_default().push(kp);
        }
    }
    let mut visited: HashSet<Key> = HashSet::new();
    let mut loops = Vec::new();
    let mut starts: Vec<Key> = next.keys().copied().collect();
    starts.sort_unstable();
    for start in starts {
        if visited.contains(&start) {
            continue;
        }
        let mut points = Vec::new();
        let mut cur = start;
        loop {
            visited.insert(cur);
            points.push(at[&cur]);
            match next[&cur].iter().find(|n| !visited.contains(*n)) {
                Some(n) => cur = *n,
                None => break,
            }
        }
        if points.len() >= 3 {
            loops.push(ring(&points));
        }
    }
    // Loops are filled and merged: meshes repeat faces (coincident faces
    // around cut openings), under which an even-odd fill would cancel solid
    // regions. A hole inside one element's section is filled, which errs on
    // the side of blocking.
    loops.retain(|l| l.unsigned_area() > 1e-10);
    union_all(&loops).0
}

/// Ramer–Douglas–Peucker tolerance for a section's rings, metres: 0.1 mm,
/// 500 times below the default grid cell.
const SPIKE: f64 = 1e-4;

/// A footprint of the plan's polygons.
///
/// Unions of meshes touch themselves: a ring may pass one vertex twice (a
/// stair's treads meeting at a corner), which the site's polygon rules
/// refuse. Such rings are split there into simple loops, each loop of an
/// exterior its own polygon; a hole that still breaks the rules is filled,
/// which errs on the side of blocking. First, spikes of f32 mesh noise
/// (micrometres tall, folding a ring across itself) are simplified away at
/// [`SPIKE`], far below any grid cell.
fn footprint(plan: &MultiPolygon<f64>) -> Result<Footprint, super::footprint::FootprintError> {
    let plan = plan.simplify(SPIKE);
    let mut polygons = Vec::new();
    for p in plan.0.iter().filter(|p| p.unsigned_area() > 1e-8) {
        let holes: Vec<Vec<[f64; 2]>> = p.interiors().iter().flat_map(simple_loops).collect();
        for exterior in simple_loops(p.exterior()) {
            let outline = ring(&exterior);
            let mut rings = vec![exterior];
            rings.extend(
                holes
                    .iter()
                    .filter(|h| {
                        outline.contains(&Coord {
                            x: h[0][0],
                            y: h[0][1],
                        })
                    })
                    .cloned(),
            );
            match Polygon::new(&rings) {
                Ok(polygon) => polygons.push(polygon),
                Err(_) if rings.len() > 1 => polygons.push(Polygon::new(&rings[..1])?),
                Err(e) => return Err(e),
            }
        }
    }
    Footprint::polygons(polygons)
}

/// A closed ring split at the vertices it passes more than once into simple
/// loops of positive area (a loop of fewer than three vertices is a spike,
/// dropped).
fn simple_loops(closed: &LineString<f64>) -> Vec<Vec<[f64; 2]>> {
    let mut coords: Vec<[f64; 2]> = closed.coords().map(|c| [c.x, c.y]).collect();
    if coords.len() > 1 && coords.first() == coords.last() {
        coords.pop();
    }
    let key = |p: &[f64; 2]| (p[0].to_bits(), p[1].to_bits());
    let mut loops = Vec::new();
    let mut stack: Vec<[f64; 2]> = Vec::with_capacity(coords.len());
    let mut seen: HashMap<(u64, u64), usize> = HashMap::new();
    for p in coords {
        if let Some(&at) = seen.get(&key(&p)) {
            // The stack from `at` is a closed loop; `p` stays as its start.
            let closed: Vec<[f64; 2]> = stack.drain(at + 1..).collect();
            for q in &closed {
                seen.remove(&key(q));
            }
            let mut l = vec![stack[at]];
            l.extend(closed);
            loops.push(l);
        } else {
            seen.insert(key(&p), stack.len());
            stack.push(p);
        }
    }
    loops.push(stack);
    loops.retain(|l| l.len() >= 3 && ring(l).unsigned_area() > 1e-10);
    loops
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(points: &[[f64; 2]]) -> LineString<f64> {
        ring(points).exterior().clone()
    }

    #[test]
    fn a_ring_touching_itself_splits_into_simple_loops() {
        // Two unit squares meeting at (1, 1), walked as one figure-eight.
        let points = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [1.0, 1.0],
            [0.0, 1.0],
        ];
        assert!(
            Polygon::new(&[points.to_vec()]).is_err(),
            "the site refuses it"
        );
        let eight = closed(&points);
        let loops = simple_loops(&eight);
        assert_eq!(loops.len(), 2, "{loops:?}");
        for l in &loops {
            assert!((ring(l).unsigned_area() - 1.0).abs() < 1e-12, "{l:?}");
        }
        let plan = MultiPolygon(vec![GeoPolygon::new(eight, vec![])]);
        let Footprint::Polygons(parts) = footprint(&plan).unwrap() else {
            panic!("polygons expected");
        };
        assert_eq!(parts.len(), 2);
    }

    #[test]
    fn micrometre_spikes_are_cleaned_and_holes_kept() {
        // A 2 m square with a 10 µm spike folding back across its bottom edge,
        // as f32 mesh noise leaves them, around a 1 m hole.
        let points = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.000_001, 0.000_01],
            [0.999_999, 0.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(
            Polygon::new(&[points.to_vec()]).is_err(),
            "the site refuses it"
        );
        let outer = closed(&points);
        let hole = closed(&[[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]);
        let plan = MultiPolygon(vec![GeoPolygon::new(outer, vec![hole])]);
        let Footprint::Polygons(parts) = footprint(&plan).unwrap() else {
            panic!("polygons expected");
        };
        assert_eq!(parts.len(), 1);
        assert!((parts[0].area() - 3.0).abs() < 1e-9, "{}", parts[0].area());
    }
}
