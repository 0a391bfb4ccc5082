//! # grasplab
//!
//! The application around the pure crates `grasplab-sim` (physics), `grasplab-search` (regions and
//! strategy search) and `grasplab-spec` (the JSON documents of `docs/formats/`, their validation and
//! the use cases that run them): the command line ([`cli`]), figures ([`plot`]) and the HTTP service
//! ([`http`], [`jobs`], [`db`]) built on the same layers.

pub mod app;
pub mod cli;
pub mod config;
pub mod db;
pub mod http;
pub mod jobs;
pub mod plot;

/// The documents, re-exported so that the service and the command line name them in one place.
pub use grasplab_spec as spec;
