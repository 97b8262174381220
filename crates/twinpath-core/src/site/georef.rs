//! Where a site's local metres lie on the Earth, when its source says so:
//! an IFC model's `IfcMapConversion` to a projected map CRS (ISO 16739,
//! IFC4 §8.18.3.11), or its `IfcSite` reference latitude and longitude.
//! It turns local (x, y) into WGS 84 longitude and latitude, as RFC 7946
//! GeoJSON requires.
//!
//! - **Map conversion**: map easting and northing are
//!   `E = E₀ + s·(a·x − b·y)`, `N = N₀ + s·(b·x + a·y)`, with (a, b) the
//!   local x axis in map coordinates and s map metres per site metre; the
//!   map CRS (an EPSG code) is inverted to WGS 84 by `proj4rs`.
//! - **Reference point**: the site origin at (latitude, longitude), its true
//!   north a direction in local coordinates; north and east metres become
//!   degrees by the WGS 84 meridional and prime-vertical radii of curvature
//!   at the origin (a local tangent plane: within 1 cm of the ellipsoidal
//!   answer over 1 km, the error growing with the square of the distance).

use proj4rs::Proj;
use proj4rs::transform::{Transform, TransformClosure};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How a site's local metres lie on the Earth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Georeference {
    /// To a projected map CRS.
    MapConversion {
        /// The map CRS's EPSG code (25832 for ETRS89 / UTM zone 32N).
        epsg: u16,
        /// Map easting of the site origin, metres.
        eastings: f64,
        /// Map northing of the site origin, metres.
        northings: f64,
        /// The site's x axis in map coordinates (abscissa, ordinate).
        x_axis: [f64; 2],
        /// Map metres per site metre.
        scale: f64,
    },
    /// The site origin at a point of the WGS 84 ellipsoid.
    ReferencePoint {
        /// Latitude of the origin, degrees north.
        latitude: f64,
        /// Longitude of the origin, degrees east.
        longitude: f64,
        /// True north as a direction in site coordinates.
        true_north: [f64; 2],
    },
}

/// A georeference that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeorefError {
    /// A number out of its range, or not finite.
    #[error("georeference: {0}")]
    Invalid(&'static str),
    /// A CRS the projection table does not know or cannot invert.
    #[error("georeference: the map CRS EPSG:{0} cannot be converted to WGS 84")]
    UnknownCrs(u16),
}

/// WGS 84 semi-major axis, metres, and first eccentricity squared.
const WGS84_A: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

impl Georeference {
    /// Checks the numbers: finite, a scale above 0, axes not zero, a
    /// latitude within ±90° and a longitude within ±180°.
    pub fn check(&self) -> Result<(), GeorefError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Georeference::MapConversion {
                eastings,
                northings,
                x_axis,
                scale,
                ..
            } => {
                if !finite(&[*eastings, *northings, x_axis[0], x_axis[1], *scale]) {
                    return Err(GeorefError::Invalid(
                        "a map conversion number is not finite",
                    ));
                }
                if *scale <= 0.0 || x_axis[0].hypot(x_axis[1]) == 0.0 {
                    return Err(GeorefError::Invalid(
                        "the scale and the x axis must not be 0",
                    ));
                }
            }
            Georeference::ReferencePoint {
                latitude,
                longitude,
                true_north,
            } => {
                if !finite(&[*latitude, *longitude, true_north[0], true_north[1]])
                    || latitude.abs() > 90.0
                    || longitude.abs() > 180.0
                    || true_north[0].hypot(true_north[1]) == 0.0
                {
                    return Err(GeorefError::Invalid(
                        "latitude within ±90°, longitude within ±180°, true north not 0",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The map from site metres to WGS 84 `[longitude, latitude]`, degrees.
    pub fn to_wgs84(&self) -> Result<impl Fn([f64; 2]) -> [f64; 2] + use<>, GeorefError> {
        self.check()?;
        let map = match *self {
            Georeference::MapConversion {
                epsg,
                eastings,
                northings,
                x_axis,
                scale,
            } => {
                let from = Proj::from_epsg_code(epsg).map_err(|_| GeorefError::UnknownCrs(epsg))?;
                let to = Proj::from_proj_string("+proj=longlat +datum=WGS84 +no_defs")
                    .map_err(|_| GeorefError::UnknownCrs(4326))?;
                let len = x_axis[0].hypot(x_axis[1]);
                let (a, b) = (x_axis[0] / len, x_axis[1] / len);
                // One probe: a CRS proj4rs reads but cannot invert fails here.
                project(&from, &to, [eastings, northings]).ok_or(GeorefError::UnknownCrs(epsg))?;
                Mapping::Map {
                    from: Box::new(from),
                    to: Box::new(to),
                    origin: [eastings, northings],
                    axes: [scale * a, scale * b],
                }
            }
            Georeference::ReferencePoint {
                latitude,
                longitude,
                true_north,
            } => {
                let len = true_north[0].hypot(true_north[1]);
                let phi = latitude.to_radians();
                let w = 1.0 - WGS84_E2 * phi.sin().powi(2);
                let meridional = WGS84_A * (1.0 - WGS84_E2) / w.powf(1.5);
                let normal = WGS84_A / w.sqrt();
                Mapping::Point {
                    origin: [longitude, latitude],
                    north: [true_north[0] / len, true_north[1] / len],
                    degrees_per_metre: [
                        (1.0 / (normal * phi.cos())).to_degrees(),
                        (1.0 / meridional).to_degrees(),
                    ],
                }
            }
        };
        Ok(move |p: [f64; 2]| map.apply(p))
    }
}

/// A georeference made ready to apply.
enum Mapping {
    Map {
        from: Box<Proj>,
        to: Box<Proj>,
        origin: [f64; 2],
        axes: [f64; 2],
    },
    Point {
        origin: [f64; 2],
        north: [f64; 2],
        degrees_per_metre: [f64; 2],
    },
}

impl Mapping {
    fn apply(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        match self {
            Mapping::Map {
                from,
                to,
                origin,
                axes: [a, b],
            } => {
                let map = [origin[0] + a * x - b * y, origin[1] + b * x + a * y];
                project(from, to, map).unwrap_or([f64::NAN, f64::NAN])
            }
            Mapping::Point {
                origin,
                north: [nx, ny],
                degrees_per_metre: [per_east, per_north],
            } => {
                // East is north turned a quarter clockwise.
                let (north, east) = (x * nx + y * ny, x * ny - y * nx);
                [origin[0] + east * per_east, origin[1] + north * per_north]
            }
        }
    }
}

/// A map point in `from`, as WGS 84 degrees.
fn project(from: &Proj, to: &Proj, p: [f64; 2]) -> Option<[f64; 2]> {
    let mut point = Xy(p[0], p[1]);
    proj4rs::transform::transform(from, to, &mut point).ok()?;
    let out = [point.0.to_degrees(), point.1.to_degrees()];
    out.iter().all(|v| v.is_finite()).then_some(out)
}

struct Xy(f64, f64);

impl Transform for Xy {
    fn transform_coordinates<F: TransformClosure>(
        &mut self,
        f: &mut F,
    ) -> proj4rs::errors::Result<()> {
        let (x, y, _) = f(self.0, self.1, 0.0)?;
        (self.0, self.1) = (x, y);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_utm_map_conversion_lands_where_the_zone_says() {
        // ETRS89 / UTM 32N: easting 500 000 is the zone's central meridian,
        // 9° E; a northing of 5 540 000 m lies near 50° N.
        let g = Georeference::MapConversion {
            epsg: 25832,
            eastings: 500_000.0,
            northings: 5_540_000.0,
            x_axis: [1.0, 0.0],
            scale: 1.0,
        };
        let f = g.to_wgs84().unwrap();
        let [lon, lat] = f([0.0, 0.0]);
        assert!((lon - 9.0).abs() < 1e-9, "{lon}");
        assert!((lat - 50.0).abs() < 0.05, "{lat}");
        // 100 m east along the map's x axis, turned a quarter: 100 m north.
        let turned = Georeference::MapConversion {
            epsg: 25832,
            eastings: 500_000.0,
            northings: 5_540_000.0,
            x_axis: [0.0, 1.0],
            scale: 1.0,
        };
        let [lon2, lat2] = turned.to_wgs84().unwrap()([100.0, 0.0]);
        assert!((lon2 - lon).abs() < 1e-7 && lat2 > lat, "{lon2} {lat2}");
        let metres = (lat2 - lat).to_radians() * 6_371_000.0;
        assert!((metres - 100.0).abs() < 0.5, "{metres}");
    }

    #[test]
    fn a_reference_point_and_its_true_north() {
        let g = Georeference::ReferencePoint {
            latitude: 49.1,
            longitude: 8.4,
            true_north: [0.0, 1.0],
        };
        let f = g.to_wgs84().unwrap();
        assert_eq!(f([0.0, 0.0]), [8.4, 49.1]);
        let [lon, lat] = f([0.0, 1000.0]);
        // One kilometre north: 1000 / 111 214 m a degree at 49.1°.
        assert!(
            lon == 8.4 && (lat - 49.1 - 1000.0 / 111_214.0).abs() < 1e-5,
            "{lat}"
        );
        // True north along the site's x axis: site x is north.
        let turned = Georeference::ReferencePoint {
            latitude: 49.1,
            longitude: 8.4,
            true_north: [1.0, 0.0],
        };
        let [lon, lat] = turned.to_wgs84().unwrap()([1000.0, 0.0]);
        assert!((lon - 8.4).abs() < 1e-12 && lat > 49.1);
    }

    #[test]
    fn unknown_crs_and_bad_numbers_are_errors() {
        let g = Georeference::MapConversion {
            epsg: 1,
            eastings: 0.0,
            northings: 0.0,
            x_axis: [1.0, 0.0],
            scale: 1.0,
        };
        assert_eq!(g.to_wgs84().err(), Some(GeorefError::UnknownCrs(1)));
        let bad = Georeference::ReferencePoint {
            latitude: 91.0,
            longitude: 0.0,
            true_north: [0.0, 1.0],
        };
        assert!(bad.check().is_err());
    }
}
