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
//!
//! A site, its twin, one reading fused and a plan, as the service does for
//! each request:
//!
//! ```
//! use twinpath_core::belief::{Score, Trust};
//! use twinpath_core::field::InfluenceRadius;
//! use twinpath_core::planner::{Scratch, SearchParams};
//! use twinpath_core::site::Point;
//! use twinpath_core::twin::Twin;
//!
//! // An 8 × 5 m room with one workstation in the middle (native site JSON).
//! let site = twinpath_core::formats::native::from_value(
//!     serde_json::json!({
//!         "resolution": 0.1,
//!         "robot_radius": 0.15,
//!         "bounds": {"min": [0, 0], "max": [8, 5]},
//!         "obstacles": [{"id": "ws-1", "family": "Workstations", "kind": "solid",
//!             "footprint": {"type": "Rectangle", "center": [4, 2.5], "size": [0.8, 0.8]}}]
//!     }),
//!     &Default::default(),
//! )?;
//! let mut twin = Twin::new(site, InfluenceRadius::default());
//!
//! // "The work zone is busy": a danger score of 0.75 at the default trust
//! // N = 5 adds 3.75 to α and 1.25 to β; the prior Beta(1, 1) becomes
//! // Beta(4.75, 2.25), and the obstacle's gain its posterior mean 0.68.
//! let ws = twin.site().index_of("ws-1").unwrap();
//! twin.fuse(&[(ws, Score::new(0.75)?)], Trust::default());
//! let belief = twin.belief_state(ws);
//! assert_eq!((belief.alpha, belief.beta), (4.75, 2.25));
//! assert!((belief.mean - 4.75 / 7.0).abs() < 1e-12);
//!
//! // MHA* on step length + γ·F, within w1·w2 of the optimum.
//! let params = SearchParams::default();
//! let plan = twin.plan(Point::new(0.5, 0.5), Point::new(7.5, 4.5), &params, &mut Scratch::new())?;
//! let [x, y] = plan.path[0];
//! assert!((x - 0.55).abs() < 1e-9 && (y - 0.55).abs() < 1e-9, "the start cell's centre");
//! assert!(plan.metrics.length > 7.0_f64.hypot(4.0));
//! assert!(plan.metrics.min_clearance.unwrap() >= 0.15);
//! assert_eq!(plan.metrics.suboptimality_bound, params.w1.get() * params.w2.get());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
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
