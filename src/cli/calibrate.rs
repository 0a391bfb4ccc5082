//! `grasplab calibrate SPEC.json [--bench FILE.csv] [--plot FILE.svg|FILE.png]`.

use super::{Failure, Progress, print_json, read_document};
use crate::plot::calibration_figure;
use crate::spec::{CalibrationResultDoc, parse_calibration_spec, parse_outcomes_csv};
use grasplab_search::Control;
use grasplab_search::calibration::{CalibrationError, calibrate};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The CalibrationSpec document (`-` for standard input).
    pub spec: PathBuf,
    /// The bench trials as CSV (columns x, y, success and optionally theta, fingertip, notes) instead of
    /// the document's `bench`.
    #[arg(long, value_name = "FILE.csv")]
    pub bench: Option<PathBuf>,
    /// Also draw the profile likelihood; the extension picks SVG or PNG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `calibrate`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let format = super::plot_format(&args.plot)?;
    let csv = match &args.bench {
        Some(path) => Some(parse_outcomes_csv(&read_document(path)?)?),
        None => None,
    };
    let spec = parse_calibration_spec(&read_document(&args.spec)?, csv.as_deref())?;
    let trials: usize = spec.groups.iter().map(|g| g.observations.len()).sum();
    let started = Instant::now();
    let progress = Progress::new("calibrate", spec.settings.grid as u64 + 2)?;
    let control = Control { cancel: progress.cancel_flag(), progress: &|done, total| progress.update(done, total) };
    let calibration = match calibrate(&spec.groups, &spec.settings, &control) {
        Ok(c) => c,
        Err(CalibrationError::Cancelled) => return Err(progress.cancelled()),
        Err(e) => return Err(Failure::Other(anyhow::anyhow!("{e}"))),
    };
    progress.finish();
    let doc = CalibrationResultDoc::new(&calibration, spec.settings.parameter, trials);
    let seconds = started.elapsed().as_secs_f64();
    super::log(&format!(
        "calibrate: {trials} trials, {} simulations in {seconds:.3} s; {} = {:.4} in [{:.4}, {:.4}] at {:.0} %",
        calibration.simulations,
        spec.settings.parameter.name(),
        calibration.estimate,
        calibration.confidence.0,
        calibration.confidence.1,
        100.0 * calibration.level
    ));
    if let (Some(path), Some(format)) = (&args.plot, format) {
        super::write_figure(path, calibration_figure(&doc, format))?;
    }
    print_json(&doc)?;
    Ok(())
}
