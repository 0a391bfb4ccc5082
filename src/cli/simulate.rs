//! `grasplab simulate SPEC.json [--trajectory]`.

use super::{Failure, print_json, read_document};
use crate::spec::{DEFAULT_SAMPLE_INTERVAL, Sampling, parse_scenario, run_simulation};
use std::path::PathBuf;

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The Scenario document (`-` for standard input).
    pub spec: PathBuf,
    /// Include the trajectory: object pose, finger centres and contact forces over time.
    #[arg(long)]
    pub trajectory: bool,
    /// Spacing of trajectory samples in seconds (steps and contact events are always included).
    #[arg(long, default_value_t = DEFAULT_SAMPLE_INTERVAL, requires = "trajectory")]
    pub sample_interval: f64,
}

/// Runs `simulate`.
pub fn run(args: &Args) -> Result<(), Failure> {
    if !(args.sample_interval.is_finite() && args.sample_interval > 0.0) {
        return Err(anyhow::anyhow!("--sample-interval must be a finite number > 0").into());
    }
    let setup = parse_scenario(&read_document(&args.spec)?)?;
    // The command line keeps every sample: the user asked for them on their own machine.
    let sampling = args.trajectory.then_some(Sampling { interval: args.sample_interval, max_samples: None });
    let result = run_simulation(&setup, sampling, &std::sync::atomic::AtomicBool::new(false));
    print_json(&result)?;
    Ok(())
}
