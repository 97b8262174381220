//! Why an import failed, whatever the format: one type, so that a caller
//! turns it into its own answer in one place (the HTTP layer's status and
//! code, the command line's message).

use thiserror::Error;

use super::ifc::{BandError, IfcError};
use super::nav2::MapError;
use super::nav2::bundle::BundleError;
use crate::site::SiteError;

/// Why a site file could not be imported. The message names the fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImportError {
    /// A media type that names no site format.
    #[error("`{0}` is not a site format")]
    UnsupportedMediaType(String),
    /// The site the file describes is not valid, or a JSON document is
    /// malformed ([`SiteError::Malformed`], pointing at the fault).
    #[error(transparent)]
    Site(#[from] SiteError),
    /// An IFC band that is not one.
    #[error(transparent)]
    Band(#[from] BandError),
    /// An IFC file that cannot be read.
    #[error(transparent)]
    Ifc(#[from] IfcError),
    /// A Nav2 map (YAML or image) that cannot be read.
    #[error(transparent)]
    Map(#[from] MapError),
    /// A Nav2 bundle whose parts or archive cannot be read.
    #[error(transparent)]
    Bundle(#[from] BundleError),
    /// Nobody waits for the import any more ([`ImportOptions::stop`](super::ImportOptions)).
    #[error(transparent)]
    Stopped(#[from] crate::stop::Stopped),
    /// The memory budget had no room for a decode of `bytes` now.
    #[error("the decodes and renders in flight hold the memory budget; {bytes} bytes are not free")]
    Busy {
        /// The bytes the decode asked for.
        bytes: u64,
    },
}
