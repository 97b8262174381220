//! twinpath: a planning service for construction-site robots.
//!
//! A site's BIM geometry becomes a cost field; what people say about the site
//! becomes evidence about each obstacle's danger; Beta–Bernoulli fusion turns the
//! evidence into repulsive gains; Multi-Heuristic A* plans on the field. The
//! method, its formulas and the source paper are in `docs/method.md`; how the
//! code is laid out, and how a request flows through it, in `docs/architecture.md`.
//!
//! The planning core is its own crate, `twinpath-core`, pure and synchronous;
//! its modules are re-exported here under the same names ([`site`],
//! [`formats`], [`grid`], [`field`], [`belief`], [`planner`], [`safety`],
//! [`twin`], [`render`], [`scenario`], [`param`], [`pointer`], [`stop`]).
//!
//! Around it, the service: [`config`] (settings), [`server`] (the listener,
//! its connections, timers and signals), [`api`] (the axum layer), [`store`]
//! (sessions in memory, on disk or on NATS JetStream: the one place state
//! changes), [`sensor`] (danger sensors), [`work`] (CPU-heavy jobs off the
//! executor, bounded in count and memory) and [`metric`] (the registry of
//! what `/metrics` exposes).
#![deny(missing_docs)]

pub use twinpath_core::{
    belief, field, formats, grid, param, planner, pointer, render, safety, scenario, site, stop,
    twin,
};

pub mod api;
pub mod config;
pub mod metric;
pub mod sensor;
pub mod server;
pub mod store;
pub mod work;
