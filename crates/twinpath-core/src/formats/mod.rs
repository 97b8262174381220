//! Site formats in one place: every file a site comes in or goes out as,
//! read into the [`crate::site`] model and written from it.
//!
//! - [`native`]: twinpath's native site JSON (`docs/formats.md`, "Site JSON");
//! - [`geojson`]: GeoJSON, RFC 7946;
//! - [`ifc`]: IFC (ISO 16739) models in STEP files (ISO 10303-21), in only;
//! - [`nav2`]: the ROS map format of Nav2's `map_server` (YAML, PGM, PNG),
//!   alone or as a zip bundle with a site over the map;
//! - [`png`]: PNG (ISO/IEC 15948) images, out only.
//!
//! Every caller imports through one entry: [`detect`] names the [`Format`]
//! (by media type, else file name, else content) and [`import`] reads it
//! under [`ImportOptions`] into an [`Import`], or an [`ImportError`] saying
//! why not. Data flows one way: formats read and write the `site` and
//! `grid` types and know nothing of the service (`api`, `store`).

pub mod error;
pub mod format;
pub mod geojson;
pub mod ifc;
mod import;
mod json;
pub mod native;
pub mod nav2;
pub mod options;
pub mod png;
mod shape;

pub use error::ImportError;
pub use format::{Format, detect};
pub use import::{Import, Report, import, import_bundle};
pub use options::{ImportOptions, MemoryGate, Overrides};
