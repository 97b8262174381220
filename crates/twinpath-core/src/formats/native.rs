//! Native site JSON in and out: twinpath's own site document, described in
//! `docs/formats.md` ("Site JSON") and in `openapi.yaml` (schema `Site`); its
//! `Polygon` and `MultiPolygon` footprints are RFC 7946 geometries, beside
//! the `Rectangle` and `Circle` shorthands (both read and written in
//! `shape.rs`, which GeoJSON shares).
//!
//! Unknown fields are rejected, so a misspelt `robot_raduis` is an error naming
//! the field rather than a silently ignored setting.

use serde::Deserialize;
use serde_json::{Value, json};

use super::json::typed;
use super::shape::{RawFootprint, geometry};
use crate::site::footprint::Footprint;
use crate::site::georef::Georeference;
use crate::site::{
    GainRule, MAX_SITE_VERTICES, ObstacleDraft, ObstacleKind, Prior, Site, SiteDraft, SiteError,
    SiteLimits,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSite {
    name: Option<String>,
    resolution: Option<f64>,
    robot_radius: Option<f64>,
    bounds: Option<RawBounds>,
    georeference: Option<Georeference>,
    obstacles: Vec<RawObstacle>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    min: [f64; 2],
    max: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    id: String,
    family: String,
    name: Option<String>,
    description: Option<String>,
    ifc_class: Option<String>,
    material: Option<String>,
    room: Option<String>,
    #[serde(default)]
    kind: ObstacleKind,
    gain: Option<f64>,
    #[serde(default)]
    gain_rule: GainRule,
    prior: Option<Prior>,
    footprint: RawFootprint,
}

/// Parses native site JSON and checks it against `limits`.
pub fn parse(json: &str, limits: &SiteLimits) -> Result<Site, SiteError> {
    read(&mut serde_json::Deserializer::from_str(json), limits)
}

/// Parses a native site from an already-parsed JSON value.
pub fn from_value(value: serde_json::Value, limits: &SiteLimits) -> Result<Site, SiteError> {
    read(value, limits)
}

fn read<'de, D: serde::Deserializer<'de>>(de: D, limits: &SiteLimits) -> Result<Site, SiteError> {
    Site::build(draft_of(de)?, limits)
}

/// The draft a native site document describes, before the site rules: for
/// importers that add to it (a Nav2 map under the obstacles).
pub fn draft(value: serde_json::Value) -> Result<SiteDraft, SiteError> {
    draft_of(value)
}

fn draft_of<'de, D: serde::Deserializer<'de>>(de: D) -> Result<SiteDraft, SiteError> {
    let raw: RawSite = typed(de)?;
    // Counted before any ring is checked: the simplicity check is what the
    // limit protects, so it must not run first.
    let vertices: usize = raw
        .obstacles
        .iter()
        .map(|o| o.footprint.vertex_count())
        .sum();
    if vertices > MAX_SITE_VERTICES {
        return Err(SiteError::TooManyVertices(vertices));
    }
    Ok(raw.into_draft())
}

impl RawSite {
    fn into_draft(self) -> SiteDraft {
        SiteDraft {
            name: self.name,
            resolution: self.resolution,
            robot_radius: self.robot_radius,
            bounds: self.bounds.map(|b| (b.min, b.max)),
            obstacles: self
                .obstacles
                .into_iter()
                .map(|o| ObstacleDraft {
                    footprint: o.footprint.parse(),
                    id: o.id,
                    family: o.family,
                    name: o.name,
                    description: o.description,
                    ifc_class: o.ifc_class,
                    material: o.material,
                    room: o.room,
                    gain_rule: o.gain_rule,
                    kind: o.kind,
                    gain: o.gain,
                    prior: o.prior,
                })
                .collect(),
            base: None,
            georeference: self.georeference,
        }
    }
}

/// The site as native JSON that [`parse`] reads back to an equal site: every
/// field explicit (bounds, resolution, radius, gains), footprints as they
/// were parsed. A base map is not part of native JSON (see
/// [`crate::site::basemap`]).
pub fn write(site: &Site) -> Value {
    write_with(site, |i| site.obstacles()[i].prior)
}

/// The site as native JSON as [`write`] writes it, each obstacle `i` with
/// the prior `prior(i)` gives (none: the session's): an export of a session
/// gives each its current belief, so the document uploaded to a new session
/// starts where this one stands.
pub fn write_with(site: &Site, prior: impl Fn(usize) -> Option<Prior>) -> Value {
    let b = site.bounds().aabb();
    let obstacles: Vec<Value> = site
        .obstacles()
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut v = json!({
                "id": o.id, "family": o.family, "name": o.name, "kind": o.kind,
                "gain": o.base_gain, "footprint": footprint(&o.footprint),
            });
            if let Some(d) = &o.description {
                v["description"] = json!(d);
            }
            if let Some(c) = &o.ifc_class {
                v["ifc_class"] = json!(c);
            }
            if let Some(m) = &o.material {
                v["material"] = json!(m);
            }
            if let Some(r) = &o.room {
                v["room"] = json!(r);
            }
            if o.gain_rule != GainRule::Mean {
                v["gain_rule"] = json!(o.gain_rule);
            }
            if let Some(p) = prior(i) {
                v["prior"] = json!(p);
            }
            v
        })
        .collect();
    let mut doc = json!({
        "name": site.name(),
        "resolution": site.resolution(),
        "robot_radius": site.robot_radius(),
        "bounds": {"min": [b.min.x, b.min.y], "max": [b.max.x, b.max.y]},
        "obstacles": obstacles,
    });
    if let Some(g) = site.georeference() {
        doc["georeference"] = json!(g);
    }
    doc
}

fn footprint(f: &Footprint) -> Value {
    match f {
        Footprint::Rectangle(r) => json!({
            "type": "Rectangle", "center": [r.center().x, r.center().y],
            "size": r.size(), "angle_deg": r.angle_deg(),
        }),
        Footprint::Circle(c) => json!({
            "type": "Circle", "center": [c.center().x, c.center().y], "radius": c.radius(),
        }),
        Footprint::Polygons(_) => geometry(f),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::FootprintError;
    use serde_json::json;

    fn site(obstacles: serde_json::Value) -> serde_json::Value {
        json!({"name": "t", "resolution": 0.05, "bounds": {"min": [0, 0], "max": [8, 5]},
               "obstacles": obstacles})
    }

    #[test]
    fn written_sites_read_back_equal() {
        let limits = SiteLimits::default();
        let fixtures = [
            include_str!("../../../../fixtures/work-zone.site.json"),
            include_str!("../../../../fixtures/cement.site.json"),
            include_str!("../../../../fixtures/mep.site.json"),
        ];
        let mut sites: Vec<Site> = fixtures
            .iter()
            .map(|text| parse(text, &limits).unwrap())
            .collect();
        // (An imported IFC site is checked the same way in tests/ifc.rs.)
        let circle = site(json!([{"id": "c", "family": "Tank", "description": "water",
            "prior": {"alpha": 2.0, "beta": 3.0}, "gain": 0.7, "kind": "zone",
            "footprint": {"type": "Circle", "center": [3.3, 1.1], "radius": 0.45}},
            {"id": "r", "family": "Pallet",
             "footprint": {"type": "Rectangle", "center": [5.0, 2.0], "size": [0.3, 0.7], "angle_deg": 33.3}}]));
        sites.push(from_value(circle, &limits).unwrap());
        for s in sites {
            let back = from_value(write(&s), &limits).unwrap();
            assert_eq!(back, s, "{}", s.name());
        }
    }

    fn rect(id: &str, cx: f64) -> serde_json::Value {
        json!({"id": id, "family": "Workstations",
               "footprint": {"type": "Rectangle", "center": [cx, 2.5], "size": [0.8, 0.8]}})
    }

    fn err(v: serde_json::Value) -> SiteError {
        parse(&v.to_string(), &SiteLimits::default()).unwrap_err()
    }

    #[test]
    fn design_example_parses_with_defaults() {
        let v = json!({
          "name": "work zone", "resolution": 0.05, "robot_radius": 0.15,
          "bounds": {"min": [0, 0], "max": [8, 5]},
          "obstacles": [
            {"id": "ws-1", "family": "Workstations", "name": "Workstation A",
             "kind": "solid", "gain": 1.0, "prior": {"alpha": 1, "beta": 1},
             "footprint": {"type": "Rectangle", "center": [4, 2.5], "size": [0.8, 0.8], "angle_deg": 0}},
            {"id": "cement", "family": "Floor-Cement", "kind": "zone",
             "footprint": {"type": "Polygon", "coordinates": [[[1,1],[3,1],[3,2],[1,2],[1,1]]]}}
          ]
        });
        let s = parse(&v.to_string(), &SiteLimits::default()).unwrap();
        assert_eq!(s.grid_size(), (160, 100));
        assert_eq!(s.obstacles()[1].kind, ObstacleKind::Zone);
        assert_eq!(s.obstacles()[1].name, "cement");
        assert_eq!(s.obstacles()[1].base_gain, crate::site::DEFAULT_BASE_GAIN);
        assert!((s.obstacles()[1].footprint.area() - 2.0).abs() < 1e-12);
        assert_eq!(s.index_of("cement"), Some(1));
    }

    #[test]
    fn bounds_default_to_extent_plus_margin() {
        let v = json!({"obstacles": [rect("a", 4.0)]});
        let s = parse(&v.to_string(), &SiteLimits::default()).unwrap();
        let b = s.bounds().aabb();
        assert!((b.min.x - 2.6).abs() < 1e-12 && (b.max.y - 3.9).abs() < 1e-12);
        assert_eq!(err(json!({"obstacles": []})), SiteError::NoBounds);
    }

    #[test]
    fn malformed_json_names_the_path() {
        let mut v = site(json!([rect("a", 4.0)]));
        v["obstacles"][0]["footprint"]["size"] = json!("big");
        match err(v) {
            // serde buffers tagged enums, so the path ends at the footprint.
            SiteError::Malformed { path, message } => {
                assert_eq!(path, "/obstacles/0/footprint");
                assert!(message.contains("big"), "{message}");
            }
            e => panic!("{e:?}"),
        }
        let mut v = site(json!([]));
        v["robot_raduis"] = json!(0.2);
        assert!(matches!(err(v), SiteError::Malformed { .. }));
    }

    #[test]
    fn every_rule_has_its_error() {
        assert_eq!(
            err(site(json!([rect("a", 2.0), rect("a", 5.0)]))),
            SiteError::DuplicateId("a".into())
        );
        assert_eq!(
            err(site(json!([rect(" ", 2.0)]))),
            SiteError::EmptyId { index: 0 }
        );
        assert_eq!(
            err(site(json!([rect("far", 50.0)]))),
            SiteError::OutsideBounds("far".into())
        );
        let mut v = site(json!([]));
        v["resolution"] = json!(0);
        assert_eq!(err(v), SiteError::Resolution(0.0));
        let mut v = site(json!([]));
        v["robot_radius"] = json!(-0.1);
        assert_eq!(err(v), SiteError::RobotRadius(-0.1));
        let mut v = site(json!([]));
        v["bounds"] = json!({"min": [0, 0], "max": [0, 5]});
        assert!(matches!(err(v), SiteError::EmptyBounds { .. }));
        let mut o = rect("g", 2.0);
        o["gain"] = json!(-1);
        assert!(matches!(err(site(json!([o]))), SiteError::Gain { .. }));
        let mut o = rect("p", 2.0);
        o["prior"] = json!({"alpha": 0, "beta": 1});
        assert_eq!(
            err(site(json!([o]))),
            SiteError::Prior {
                obstacle: "p".into()
            }
        );
        let bowtie = json!({"id": "x", "family": "F", "footprint": {"type": "Polygon",
            "coordinates": [[[1,1],[2,2],[2,1],[1,2]]]}});
        match err(site(json!([bowtie]))) {
            SiteError::Footprint { obstacle, source } => {
                assert_eq!(obstacle, "x");
                assert!(matches!(source, FootprintError::SelfIntersecting { .. }));
            }
            e => panic!("{e:?}"),
        }
        let empty = json!({"id": "m", "family": "F", "footprint": {"type": "MultiPolygon", "coordinates": []}});
        assert!(matches!(
            err(site(json!([empty]))),
            SiteError::Footprint { .. }
        ));
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        // JSON cannot spell NaN; overflowing literals are the way infinities arrive.
        let mut v = site(json!([]));
        v["resolution"] = json!(0.05);
        let text = v.to_string().replace("0.05", "1e999");
        assert!(matches!(
            parse(&text, &SiteLimits::default()),
            Err(SiteError::Malformed { .. } | SiteError::NonFinite { .. })
        ));
        let draft = SiteDraft {
            resolution: Some(f64::NAN),
            bounds: Some(([0.0, 0.0], [1.0, 1.0])),
            ..Default::default()
        };
        assert_eq!(
            Site::build(draft, &SiteLimits::default()),
            Err(SiteError::NonFinite {
                field: "resolution".into()
            })
        );
        let draft = SiteDraft {
            bounds: Some(([0.0, f64::INFINITY], [1.0, 1.0])),
            ..Default::default()
        };
        assert!(matches!(
            Site::build(draft, &SiteLimits::default()),
            Err(SiteError::NonFinite { .. })
        ));
    }

    #[test]
    fn limits_are_enforced() {
        let limits = SiteLimits {
            max_cells: 1000,
            max_obstacles: 1,
        };
        let e = parse(&site(json!([])).to_string(), &limits).unwrap_err();
        assert_eq!(
            e,
            SiteError::TooManyCells {
                width: 160,
                height: 100,
                limit: 1000
            }
        );
        assert_eq!(e.code(), "grid_too_large");
        let limits = SiteLimits {
            max_cells: 1 << 20,
            max_obstacles: 1,
        };
        let e = parse(
            &site(json!([rect("a", 2.0), rect("b", 5.0)])).to_string(),
            &limits,
        )
        .unwrap_err();
        assert_eq!(e, SiteError::TooManyObstacles { count: 2, limit: 1 });
        let ring: Vec<[f64; 2]> = (0..140_000).map(|k| [k as f64 * 1e-3, 0.0]).collect();
        let poly = |id: &str| json!({"id": id, "family": "F", "footprint": {"type": "Polygon", "coordinates": [ring.clone()]}});
        let e = parse(
            &site(json!([poly("a"), poly("b")])).to_string(),
            &SiteLimits::default(),
        )
        .unwrap_err();
        assert_eq!(e, SiteError::TooManyVertices(280_000));
        assert_eq!(e.code(), "too_many_obstacles");
        let mut v = site(json!([]));
        v["resolution"] = json!(1e-300);
        assert!(matches!(
            parse(&v.to_string(), &limits),
            Err(SiteError::TooManyCells { .. })
        ));
    }
}
