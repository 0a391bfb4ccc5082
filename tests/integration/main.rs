//! grasplab's integration tests: one binary, driving the real `grasplab` executable (and, in later
//! modules, a real server on an ephemeral port with a fresh database per test).

mod cli;
