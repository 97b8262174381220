//! Swept solids along their whole directrix, mitred at its vertices:
//! `IfcSweptDiskSolid`, `IfcSurfaceCurveSweptAreaSolid` and
//! `IfcFixedReferenceSweptAreaSolid` (ISO 16739, after ISO 10303-42's
//! `swept_disk_solid` and `surface_curve_swept_area_solid`).
//!
//! Registered with the mesher in place of its own sweeps, which place the
//! section at a vertex of the directrix square to the mean tangent without
//! stretching it, so every bend narrows the solid (a 0.2 m parapet is 0.14 m
//! wide between two right-angled corners), and which end a polyline at its
//! `EndParam` read as a vertex index, so an exporter's `0., 1.` sweeps the
//! first segment only. IfcOpenShell sweeps the whole curve and mitres its
//! bends; so does this module:
//!
//! - the directrix is sampled whole when it is bounded (polyline, composite
//!   or trimmed curve, indexed poly curve); the solid's own parameters bound
//!   only an unbounded line or a full conic;
//! - arcs are chords no more than 0.5 mm from the arc (the mesher's
//!   sampling, at most 128 chords an arc);
//! - the section rolls about the tangent as ISO 10303-42 says: profile x
//!   along the reference (an `IfcPlane`'s normal, the `FixedReference`, an
//!   `IfcSurfaceOfLinearExtrusion`'s normal), profile y along tangent × x;
//!   with no reference it is carried along by the rotation-minimising frame;
//! - at a vertex the section is the segment's section projected along its
//!   tangent onto the bisecting (mitre) plane, so both segments meet it
//!   exactly; a disk is a polygon around the circle (never inside it);
//! - a turn sharper than [`MITRE_LIMIT`] cannot be mitred within reason: its
//!   mitre is clamped, the solid is thinner there, and the element is
//!   warned of ([`Notes`]).

use std::cell::RefCell;
use std::rc::Rc;

use ifc_lite_core::{DecodedEntity, EntityDecoder, IfcSchema, IfcType};
use ifc_lite_geometry::placement::Axis2Placement;
use ifc_lite_geometry::{
    Error, GeometryProcessor, GeometryRouter, Matrix4, Mesh, Point2, Point3, Profile2D,
    ProfileProcessor, Result, TessellationQuality, Vector3,
};

/// The sharpest turn a mitre is drawn for: 150°, where the mitre plane
/// stretches the section by 1/cos(75°) ≈ 3.9 (SVG's default miter limit is
/// 4). Past it the stretch is held at that.
pub const MITRE_LIMIT: f64 = 150.0;

/// The farthest a disk's polygon strays outside its circle, metres.
const DISK_TOLERANCE: f64 = 5e-4;

/// Sweeps known to be incomplete, by the entity id of their solid, read
/// after each element is meshed.
#[derive(Debug, Default, Clone)]
pub struct Notes(Rc<RefCell<Vec<String>>>);

impl Notes {
    /// What was noted since the last call.
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut self.0.borrow_mut())
    }

    fn note(&self, what: String) {
        self.0.borrow_mut().push(what);
    }
}

/// Registers the sweeps of this module with `router`, for a file whose
/// length unit is `scale` metres; what they note is read from the answer.
pub fn register(router: &mut GeometryRouter, scale: f64) -> Notes {
    let notes = Notes::default();
    router.register(Box::new(Sweeps {
        profiles: ProfileProcessor::new(IfcSchema::new()),
        scale,
        notes: notes.clone(),
    }));
    notes
}

struct Sweeps {
    profiles: ProfileProcessor,
    /// Metres per file unit.
    scale: f64,
    notes: Notes,
}

/// What fixes the roll of the section about the tangent.
#[derive(Debug, Clone, Copy)]
enum Roll {
    /// Profile x along this vector made square to the tangent.
    Projected(Vector3<f64>),
    /// Profile x along tangent × this (the extrusion direction of a
    /// surface of linear extrusion: its normal).
    Across(Vector3<f64>),
    /// Carried along the curve by the rotation-minimising frame.
    Minimal,
}

impl GeometryProcessor for Sweeps {
    fn process(
        &self,
        entity: &DecodedEntity,
        decoder: &mut EntityDecoder,
        _schema: &IfcSchema,
        quality: TessellationQuality,
    ) -> Result<Mesh> {
        let disk = entity.ifc_type == IfcType::IfcSweptDiskSolid;
        // Attribute slots: a disk is (Directrix, Radius, InnerRadius,
        // StartParam, EndParam); a swept area (SweptArea, Position,
        // Directrix, StartParam, EndParam, reference).
        let (directrix_slot, params) = if disk { (0, 3) } else { (2, 3) };
        let directrix = decoder
            .resolve_optional(entity, directrix_slot)?
            .ok_or_else(|| Error::geometry(format!("#{}: no directrix", entity.id)))?;
        let (start, end) = if bounded(&directrix.ifc_type) {
            (None, None)
        } else {
            (entity.get_float(params), entity.get_float(params + 1))
        };
        let mut points = self
            .profiles
            .get_directrix_points(&directrix, decoder, start, end, quality)?;
        let (regions, roll) = if disk {
            (vec![self.disk(entity)?], Roll::Minimal)
        } else {
            let position = position(entity, decoder)?;
            for p in &mut points {
                *p = position.transform_point(p);
            }
            let roll = reference(entity, decoder)?.map_or(Roll::Minimal, |r| match r {
                Roll::Projected(v) => Roll::Projected(position.transform_vector(&v)),
                Roll::Across(v) => Roll::Across(position.transform_vector(&v)),
                Roll::Minimal => Roll::Minimal,
            });
            (self.area(entity, decoder, quality)?, roll)
        };
        let points = distinct(points);
        if points.len() < 2 || regions.is_empty() {
            return Ok(Mesh::new());
        }
        let frames = frames(&points, roll);
        let mut mesh = Mesh::new();
        let mut clamped = 0;
        for region in &regions {
            let (part, c) = sweep(region, &points, &frames);
            clamped = clamped.max(c);
            mesh.merge(&part);
        }
        if clamped > 0 {
            self.notes.note(format!(
                "its sweep #{} turns sharper than {MITRE_LIMIT}° at {clamped} vertices of its \
                 directrix, where it is drawn thinner than its section",
                entity.id
            ));
        }
        ifc_lite_geometry::calculate_normals(&mut mesh);
        Ok(mesh)
    }

    fn supported_types(&self) -> Vec<IfcType> {
        vec![
            IfcType::IfcSweptDiskSolid,
            IfcType::IfcSurfaceCurveSweptAreaSolid,
            IfcType::IfcFixedReferenceSweptAreaSolid,
        ]
    }
}

impl Sweeps {
    /// A disk's section: a polygon whose edges touch its circle from
    /// outside, less a polygon inside the inner circle if it is hollow, each
    /// within [`DISK_TOLERANCE`] of its circle.
    fn disk(&self, entity: &DecodedEntity) -> Result<Profile2D> {
        let radius = entity
            .get_float(1)
            .filter(|r| r.is_finite() && *r > 0.0)
            .ok_or_else(|| Error::geometry(format!("#{}: no radius", entity.id)))?;
        let sides = |r: f64| {
            let rel = (DISK_TOLERANCE / (r * self.scale)).clamp(1e-6, 0.5);
            ((std::f64::consts::PI / (1.0 - rel).acos()).ceil() as usize).clamp(8, 64)
        };
        let n = sides(radius);
        let outer = ring(radius / (std::f64::consts::PI / n as f64).cos(), n);
        let mut profile = Profile2D::new(outer);
        if let Some(inner) = entity.get_float(2).filter(|r| *r > 0.0 && *r < radius) {
            let mut hole = ring(inner, sides(inner));
            hole.reverse();
            profile.holes.push(hole);
        }
        Ok(profile)
    }

    /// A swept area's section: its profile's regions, outer rings with their
    /// holes.
    fn area(
        &self,
        entity: &DecodedEntity,
        decoder: &mut EntityDecoder,
        quality: TessellationQuality,
    ) -> Result<Vec<Profile2D>> {
        let profile = decoder
            .resolve_optional(entity, 0)?
            .ok_or_else(|| Error::geometry(format!("#{}: no swept area", entity.id)))?;
        self.profiles.arm_solid_budget();
        let mut regions = self.profiles.process_regions(&profile, decoder, quality)?;
        regions.retain(|r| r.outer.len() >= 3);
        Ok(regions)
    }
}

/// Whether a directrix of this type has its own ends, so that a solid's
/// parameters need not (and, written by exporters as `0., 1.`, must not)
/// bound it.
fn bounded(t: &IfcType) -> bool {
    !matches!(
        t,
        IfcType::IfcLine | IfcType::IfcCircle | IfcType::IfcEllipse
    )
}

/// The solid's Position (slot 1) as a matrix, identity when absent.
fn position(entity: &DecodedEntity, decoder: &mut EntityDecoder) -> Result<Matrix4<f64>> {
    Ok(match decoder.resolve_optional(entity, 1)? {
        Some(p) => Axis2Placement::read_3d(&p, decoder)
            .map_err(|e| Error::geometry(e.to_string()))?
            .matrix(),
        None => Matrix4::identity(),
    })
}

/// The roll slot 5 gives, in the solid's own frame; `None` when it gives
/// none this module reads.
fn reference(entity: &DecodedEntity, decoder: &mut EntityDecoder) -> Result<Option<Roll>> {
    if entity.ifc_type == IfcType::IfcFixedReferenceSweptAreaSolid {
        return Ok(decoder
            .direction3_at(entity, 5)?
            .map(|d| Roll::Projected(Vector3::from(d))));
    }
    let Some(surface) = decoder.resolve_optional(entity, 5)? else {
        return Ok(None);
    };
    let frame = |slot: usize, decoder: &mut EntityDecoder| -> Result<Matrix4<f64>> {
        Ok(match decoder.resolve_optional(&surface, slot)? {
            Some(p) => Axis2Placement::read_3d(&p, decoder)
                .map_err(|e| Error::geometry(e.to_string()))?
                .matrix(),
            None => Matrix4::identity(),
        })
    };
    Ok(match surface.ifc_type {
        // Position (0): the plane's normal is its local z.
        IfcType::IfcPlane => {
            let f = frame(0, decoder)?;
            Some(Roll::Projected(f.transform_vector(&Vector3::z())))
        }
        // SweptCurve (0), Position (1), ExtrudedDirection (2): the normal is
        // the curve's tangent × the extrusion, square to both.
        IfcType::IfcSurfaceOfLinearExtrusion => {
            let f = frame(1, decoder)?;
            decoder
                .direction3_at(&surface, 2)?
                .map(|d| Roll::Across(f.transform_vector(&Vector3::from(d))))
        }
        _ => None,
    })
}

/// `points` without consecutive repeats, which have no tangent.
fn distinct(points: Vec<Point3<f64>>) -> Vec<Point3<f64>> {
    let mut out: Vec<Point3<f64>> = Vec::with_capacity(points.len());
    for p in points {
        if p.iter().all(|c| c.is_finite()) && out.last().is_none_or(|q| (p - q).norm() > 1e-9) {
            out.push(p);
        }
    }
    out
}

/// One frame per segment of the directrix: its tangent and the directions
/// profile x and y are laid along.
#[derive(Debug, Clone, Copy)]
struct Frame {
    tangent: Vector3<f64>,
    x: Vector3<f64>,
    y: Vector3<f64>,
}

/// The frames of the segments of `points` under `roll`; the
/// rotation-minimising frame wherever the reference runs along a tangent.
fn frames(points: &[Point3<f64>], roll: Roll) -> Vec<Frame> {
    let tangents: Vec<Vector3<f64>> = points
        .windows(2)
        .map(|w| (w[1] - w[0]).normalize())
        .collect();
    let referenced: Option<Vec<Vector3<f64>>> = tangents
        .iter()
        .map(|t| {
            let x = match roll {
                Roll::Projected(r) => r - t * t.dot(&r),
                Roll::Across(d) => t.cross(&d),
                Roll::Minimal => return None,
            };
            x.try_normalize(1e-9)
        })
        .collect();
    let xs = referenced.unwrap_or_else(|| minimal(&tangents));
    tangents
        .iter()
        .zip(xs)
        .map(|(t, x)| Frame {
            tangent: *t,
            x,
            y: t.cross(&x),
        })
        .collect()
}

/// Profile x carried from segment to segment by the rotation that takes one
/// tangent to the next (for a polyline, the rotation-minimising frame
/// exactly), starting square to the first tangent, as near up as it can.
fn minimal(tangents: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let first = tangents[0];
    let start = [Vector3::z(), Vector3::x()]
        .into_iter()
        .find_map(|up| (up - first * first.dot(&up)).try_normalize(1e-6))
        .unwrap_or_else(Vector3::y);
    let mut xs = vec![start];
    for w in tangents.windows(2) {
        let x = xs[xs.len() - 1];
        let axis = w[0].cross(&w[1]);
        let next = match axis.try_normalize(1e-12) {
            Some(k) => {
                let angle = axis.norm().atan2(w[0].dot(&w[1]));
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(k), angle) * x
            }
            None => x,
        };
        xs.push((next - w[1] * w[1].dot(&next)).normalize());
    }
    xs
}

/// `region` swept along `points` in `frames`, mitred at every inner vertex;
/// and how many vertices had their mitre clamped.
fn sweep(region: &Profile2D, points: &[Point3<f64>], frames: &[Frame]) -> (Mesh, usize) {
    let loops: Vec<&[Point2<f64>]> = std::iter::once(region.outer.as_slice())
        .chain(region.holes.iter().map(Vec::as_slice))
        .collect();
    let ring_len: usize = loops.iter().map(|l| l.len()).sum();
    let n = points.len();
    let mut mesh = Mesh::with_capacity(n * ring_len, 0);
    let mut clamped = 0;
    let normal = Vector3::z();
    for (k, p) in points.iter().enumerate() {
        // The section of the segment ending here (or of the first, at the
        // start), pushed along that segment onto the mitre plane.
        let f = frames[k.saturating_sub(1)];
        let mitre = if k == 0 || k == n - 1 {
            None
        } else {
            let bisector = f.tangent + frames[k].tangent;
            let cos_half = bisector.norm() / 2.0;
            let limit = ((180.0 - MITRE_LIMIT) / 2.0).to_radians().sin();
            if cos_half < limit {
                clamped += 1;
            }
            bisector
                .try_normalize(1e-9)
                .map(|m| (m, f.tangent.dot(&m).max(limit)))
        };
        for q in loops.iter().flat_map(|l| l.iter()) {
            let mut v = p + f.x * q.x + f.y * q.y;
            if let Some((m, cos_half)) = mitre {
                v -= f.tangent * ((v - p).dot(&m) / cos_half);
            }
            mesh.add_vertex(v, normal);
        }
    }
    for k in 0..n - 1 {
        let (a, b) = ((k * ring_len) as u32, ((k + 1) * ring_len) as u32);
        let mut first = 0u32;
        for l in &loops {
            let m = l.len() as u32;
            for j in 0..m {
                let jn = (j + 1) % m;
                mesh.add_triangle(a + first + j, b + first + jn, b + first + j);
                mesh.add_triangle(a + first + j, a + first + jn, b + first + jn);
            }
            first += m;
        }
    }
    if let Ok(caps) = region.triangulate() {
        let last = ((n - 1) * ring_len) as u32;
        for t in caps.indices.chunks_exact(3) {
            let (i, j, k) = (t[0] as u32, t[1] as u32, t[2] as u32);
            mesh.add_triangle(i, k, j);
            mesh.add_triangle(last + i, last + j, last + k);
        }
    }
    (mesh, clamped)
}

/// `n` points on a circle of radius `r` about the origin, counter-clockwise.
fn ring(r: f64, n: usize) -> Vec<Point2<f64>> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(h: f64) -> Profile2D {
        Profile2D::new(vec![
            Point2::new(-h, -h),
            Point2::new(h, -h),
            Point2::new(h, h),
            Point2::new(-h, h),
        ])
    }

    #[test]
    fn a_right_angled_bend_keeps_its_width_to_the_mitre() {
        // A 0.2 m square along (0,0) → (4,0) → (4,3): the corner ring lies
        // on the mitre plane, its outer vertex at (4.1, -0.1).
        let points = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(4.0, 0.0, 0.0),
            Point3::new(4.0, 3.0, 0.0),
        ];
        let frames = frames(&points, Roll::Projected(Vector3::z()));
        let (mesh, clamped) = sweep(&square(0.1), &points, &frames);
        assert_eq!(clamped, 0);
        let corner: Vec<[f32; 3]> = mesh
            .positions
            .chunks_exact(3)
            .skip(4)
            .take(4)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let xs: Vec<f32> = corner.iter().map(|c| c[0]).collect();
        let ys: Vec<f32> = corner.iter().map(|c| c[1]).collect();
        let near = |a: f32, b: f64| (f64::from(a) - b).abs() < 1e-6;
        assert!(
            xs.iter().any(|x| near(*x, 4.1)) && xs.iter().any(|x| near(*x, 3.9)),
            "{corner:?}"
        );
        assert!(
            ys.iter().any(|y| near(*y, -0.1)) && ys.iter().any(|y| near(*y, 0.1)),
            "{corner:?}"
        );
    }

    #[test]
    fn a_hairpin_is_clamped_and_counted() {
        let points = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(4.0, 0.0, 0.0),
            Point3::new(0.0, 0.5, 0.0),
        ];
        let frames = frames(&points, Roll::Minimal);
        let (mesh, clamped) = sweep(&square(0.1), &points, &frames);
        assert_eq!(clamped, 1);
        assert!(
            mesh.positions
                .iter()
                .all(|c| c.is_finite() && c.abs() < 10.0)
        );
    }

    #[test]
    fn the_minimal_frame_stays_square_to_each_tangent() {
        let points = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 1.0),
            Point3::new(0.0, 2.0, 1.0),
        ];
        for f in frames(&points, Roll::Minimal) {
            assert!(f.tangent.dot(&f.x).abs() < 1e-12 && (f.x.norm() - 1.0).abs() < 1e-12);
            assert!((f.y.norm() - 1.0).abs() < 1e-12);
        }
    }
}
