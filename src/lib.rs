//! # grasplab
//!
//! The application around the pure crates `grasplab-sim` (physics) and `grasplab-search` (regions and
//! strategy search): the JSON documents of `docs/formats/` with their validation ([`spec`]),
//! JSON output with plain decimals ([`json`]), and the command line ([`cli`]). The HTTP service is
//! built on the same layers.

pub mod bench;
pub mod cli;
pub mod config;
pub mod db;
pub mod http;
pub mod jobs;
pub mod json;
pub mod plot;
pub mod spec;
