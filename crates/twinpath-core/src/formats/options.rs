//! What a caller asks of an import beside the file: settings that win over
//! the document's, where to cut an IFC model, and the limits the site must
//! fit.

use std::sync::Arc;

use super::error::ImportError;
use super::ifc::IfcOptions;
use crate::site::{SiteDraft, SiteLimits};
use crate::stop::Stop;

/// Settings an upload gives beside the document, winning over its members.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Cell size, metres.
    pub resolution: Option<f64>,
    /// Robot radius, metres.
    pub robot_radius: Option<f64>,
}

impl Overrides {
    /// Sets in `draft` what these settings give, keeping the rest.
    pub fn apply(&self, draft: &mut SiteDraft) {
        draft.resolution = self.resolution.or(draft.resolution);
        draft.robot_radius = self.robot_radius.or(draft.robot_radius);
    }
}

/// Everything an import is told besides the bytes. Every format is handed
/// the whole of it, so a limit added here (inflated bytes, image dimensions,
/// nesting depth, a deadline) reaches every reader without a change of
/// signature.
///
/// The site limits bound the reading too, not only the site built: a map
/// image with more pixels than `limits.max_cells` is refused from its header,
/// before its raster is decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Settings that win over the document's, in every format.
    pub overrides: Overrides,
    /// The storey and band an IFC model is cut at; other formats ignore it.
    pub ifc: IfcOptions,
    /// The limits the site is built against.
    pub limits: SiteLimits,
    /// Most bytes a zipped bundle's entries may inflate to, together.
    pub max_inflated_bytes: u64,
    /// Raised when nobody waits for the import any more: looked at between
    /// its steps (entries, the decode, elements, the build).
    pub stop: Stop,
    /// Where a decode asks for the memory of its raster before allocating it.
    pub memory: MemoryGate,
}

/// What [`MemoryGate::hold`] hands back: room held until dropped.
pub type Held = Box<dyn Send>;

/// Asks a memory budget shared with other work (the service's decodes and
/// renders in flight) for room, without waiting: `None` when there is none.
type Reserve = dyn Fn(u64) -> Option<Held> + Send + Sync;

/// A decode's way to a memory budget; [`MemoryGate::default`] has no budget
/// and always gives room.
#[derive(Clone, Default)]
pub struct MemoryGate(Option<Arc<Reserve>>);

impl MemoryGate {
    /// A gate that asks `reserve`.
    pub fn new(reserve: impl Fn(u64) -> Option<Held> + Send + Sync + 'static) -> MemoryGate {
        MemoryGate(Some(Arc::new(reserve)))
    }

    /// Room for `bytes`, held until the answer is dropped;
    /// [`ImportError::Busy`] when the budget has none now.
    pub fn hold(&self, bytes: u64) -> Result<Option<Held>, ImportError> {
        match &self.0 {
            None => Ok(None),
            Some(reserve) => reserve(bytes).map(Some).ok_or(ImportError::Busy { bytes }),
        }
    }
}

impl std::fmt::Debug for MemoryGate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "MemoryGate(budget)"
        } else {
            "MemoryGate(none)"
        })
    }
}

impl PartialEq for MemoryGate {
    /// The same budget (or both none).
    fn eq(&self, other: &MemoryGate) -> bool {
        match (&self.0, &other.0) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (a, b) => a.is_none() && b.is_none(),
        }
    }
}

impl Default for ImportOptions {
    /// No overrides, the default IFC cut, the default site limits,
    /// [`MAX_INFLATED_BYTES`](super::nav2::bundle::MAX_INFLATED_BYTES), never
    /// stopped, no memory budget.
    fn default() -> Self {
        ImportOptions {
            overrides: Overrides::default(),
            ifc: IfcOptions::default(),
            limits: SiteLimits::default(),
            max_inflated_bytes: super::nav2::bundle::MAX_INFLATED_BYTES,
            stop: Stop::never(),
            memory: MemoryGate::default(),
        }
    }
}
