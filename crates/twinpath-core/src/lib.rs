//! twinpath's planning core: pure and synchronous (no I/O, no async, no
//! globals), so it can be used, tested and benchmarked as a library.
//!
//! A site's geometry becomes a cost field; evidence about each obstacle's
//! danger becomes a Beta–Bernoulli belief; the posterior mean scales the
//! obstacle's repulsive gain in `F = Σ λ_i exp(−D_i)`; Multi-Heuristic A*
//! plans on `step length + γ·F` within `w1·w2` of the optimum. The method
//! and its source are in the repository's `docs/method.md`.
//!
//! - [`site`]: the site model (a `Site` that exists is valid);
//! - [`formats`]: the site's file formats in and out (native JSON, GeoJSON,
//!   IFC, Nav2 maps, PNG), behind one import entry;
//! - [`grid`]: cells, transforms, rasterisation and the exact distance transform;
//! - [`field`]: distances and the summed potential field;
//! - [`belief`]: Beta–Bernoulli beliefs, and their ageing;
//! - [`planner`]: MHA*, A*, Dijkstra, path metrics and exposure;
//! - [`safety`]: keep-out zones, the risk budget and when a route clears;
//! - [`twin`]: the site, beliefs and field kept together, the core's front door;
//! - [`render`]: cost-map images of a twin's layers;
//! - [`scenario`]: the paper's three scenarios, for the demo and golden tests;
//! - [`param`]: range-checked parameters that parse through serde;
//! - [`pointer`]: RFC 6901 JSON pointers, naming where a fault is;
//! - [`stop`]: cooperative cancellation of long work.
#![deny(missing_docs)]

pub mod belief;
pub mod field;
pub mod formats;
pub mod grid;
pub mod param;
pub mod planner;
pub mod pointer;
pub mod render;
pub mod safety;
pub mod scenario;
pub mod site;
pub mod stop;
pub mod twin;
