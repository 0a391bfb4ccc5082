//! `grasplab region SPEC.json [--plot FILE.svg|FILE.png]`.

use super::{Failure, Progress, print_json, read_document};
use crate::plot::{RegionFigure, region_figure};
use crate::spec::{evaluate_region_spec, parse_region_spec};
use grasplab_search::Control;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `region`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The RegionSpec document (`-` for standard input).
    pub spec: PathBuf,
    /// Also draw the region, as Fig. 9 (2-D) or Fig. 11 (3-D); the extension picks SVG or PNG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `region`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let format = super::plot_format(&args.plot)?;
    let spec = parse_region_spec(&read_document(&args.spec)?)?;
    let started = Instant::now();
    let progress = Progress::new("region", (spec.lattice.len() * spec.models.len().max(1)) as u64)?;
    let control = Control { cancel: progress.cancel_flag(), progress: &|done, total| progress.update(done, total) };
    let (region, doc) = evaluate_region_spec(&spec, &control).map_err(|_| progress.cancelled())?;
    progress.finish();
    let seconds = started.elapsed().as_secs_f64();
    super::log(&format!(
        "region: {} points, {} simulated, {} pre-checked, {} inferred in {seconds:.3} s ({:.0} simulations/s)",
        region.stats.total,
        doc.stats.simulations,
        region.stats.prechecked,
        region.stats.inferred,
        doc.stats.simulations as f64 / seconds.max(1e-9),
    ));
    if let Some(c) = &doc.certificate {
        super::log(&format!(
            "certificate: {} points re-simulated at dt/2 ({} on the boundary, {} in R_a), {} changed, {} unconverged, \
             agreed by dt = {:e} s, {} simulations{}",
            c.checked,
            c.boundary,
            c.ra,
            c.changed,
            c.unconverged,
            c.agreed_dt,
            c.simulations,
            if c.settled { "" } else { "; boundary not settled" },
        ));
    }
    if let (Some(path), Some(format)) = (&args.plot, format) {
        let figure = RegionFigure {
            region: &region,
            scenario: &spec.setup.scenario,
            ra: spec.ra.as_ref(),
            title: if spec.lattice.theta.is_some() {
                "Fig. 11: permissible initial pose error region over (x, y, theta)"
            } else {
                "Fig. 9: permissible initial pose error region R_g"
            },
        };
        super::write_figure(path, region_figure(&figure, format))?;
    }
    print_json(&doc)?;
    Ok(())
}
