//! grasplab's integration tests: one binary, driving the real `grasplab` executable and real servers
//! on ephemeral ports, each with a fresh database file.

mod api;
mod calibration;
mod cli;
mod crash;
mod dashboard_types;
mod errors;
mod figures;
mod friction;
mod hardening;
mod process;
mod readme;
mod security;
mod server;
mod workers;
