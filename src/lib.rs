//! twinpath: a planning service for construction-site robots.
//!
//! A site's BIM geometry becomes a cost field; what people say about the site
//! becomes evidence about each obstacle's danger; Beta–Bernoulli fusion turns the
//! evidence into repulsive gains; Multi-Heuristic A* plans on the field. The
//! method, its formulas and the source paper are in `docs/method.md`; how the
//! code is laid out, and how a request flows through it, in `docs/architecture.md`.
//!
//! The planning core is pure and synchronous (no I/O, no async, no globals):
//!
//! - [`site`]: the site model;
//! - [`formats`]: the site's file formats in and out (native JSON, GeoJSON,
//!   IFC, Nav2 maps, PNG), behind one import entry;
//! - [`grid`]: cells, transforms and rasterisation;
//! - [`edt`]: the exact Euclidean distance transform of a mask of cells;
//! - [`field`]: distances and the summed potential field;
//! - [`belief`]: Beta–Bernoulli beliefs;
//! - [`ageing`]: ageing evidence summed incrementally;
//! - [`planner`]: MHA*, A*, Dijkstra, path metrics and exposure;
//! - [`safety`]: keep-out zones, the risk budget and when a route clears;
//! - [`twin`]: the site, beliefs and field kept together, the core's front door;
//! - [`scenario`]: the paper's three scenarios, for the demo and golden tests;
//! - [`render`]: cost-map images of a twin's layers.
//!
//! - [`param`]: range-checked parameters that parse through serde;
//! - [`pointer`]: RFC 6901 JSON pointers, naming where a fault is.
//!
//! Around it, the service: [`config`] (settings), [`store`] (sessions in
//! memory and, through [`journal`], on disk; the one place state changes),
//! [`sensor`] (danger sensors), [`api`] (the axum layer), [`task`] (blocking
//! work off the executor) and [`clock`] (time, injectable for tests).
#![deny(missing_docs)]

pub mod ageing;
pub mod api;
pub mod belief;
pub mod budget;
pub mod clock;
pub mod config;
pub mod edt;
pub mod field;
pub mod formats;
pub mod grid;
pub mod journal;
pub mod param;
pub mod planner;
pub mod pointer;
pub mod render;
pub mod safety;
pub mod scenario;
pub mod sensor;
pub mod site;
pub mod stop;
pub mod store;
pub mod task;
pub mod twin;
pub mod work;
