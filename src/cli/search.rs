//! `grasplab search SPEC.json [--plot-progress FILE] [--plot-strategy FILE]`.

use super::{Failure, Progress, print_json, read_document};
use crate::plot::{RegionFigure, region_figure, search_figure};
use crate::spec::{parse_search_spec, solve_search};
use anyhow::Context;
use grasplab_search::search::robustness_lattice;
use grasplab_search::{Control, Method, evaluate};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `search`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The SearchSpec document (`-` for standard input).
    pub spec: PathBuf,
    /// Draw the search's progress, as Fig. 16 (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    pub plot_progress: Option<PathBuf>,
    /// Draw the optimal strategy's finger paths with R_a and its R_g, as Fig. 17 (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    pub plot_strategy: Option<PathBuf>,
}

/// Runs `search`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let (progress_format, strategy_format) =
        (super::plot_format(&args.plot_progress)?, super::plot_format(&args.plot_strategy)?);
    let spec = parse_search_spec(&read_document(&args.spec)?)?;
    let started = Instant::now();
    let search = spec.search();
    super::log(&format!(
        "search: {} strategies, {} pre-checked infeasible, {} R_a points, method {} (prepared in {:.3} s)",
        search.strategies().len(),
        search.outcome().prechecked,
        spec.problem.ra_points.len(),
        search.method().name(),
        started.elapsed().as_secs_f64()
    ));
    let progress = Progress::new("search", spec.max_trials as u64)?;
    let control = Control { cancel: progress.cancel_flag(), progress: &|_, _| {} };
    let clock = || started.elapsed().as_secs_f64();
    let solved = solve_search(&spec, search, &control, &clock, &mut |s| {
        progress.update(s.trials().len() as u64, spec.max_trials as u64)
    })
    .map_err(|_| progress.cancelled())?;
    progress.finish();
    let (search, doc) = (solved.search, solved.doc);
    if let Some(c) = &doc.certificate {
        super::log(&format!(
            "certificate: the optimum's R_g ({} points, {} permissible), {} points re-simulated at dt/2, {} changed, \
             {} unconverged, R_a {}covered, {} simulations in {:.3} s",
            c.total,
            c.permissible,
            c.region.checked,
            c.region.changed,
            c.region.unconverged,
            if c.ra_covered { "" } else { "not " },
            c.simulations,
            solved.certify_seconds
        ));
    }
    super::log(&format!(
        "search: {} trials, {} simulations in {:.3} s; optimum {}",
        doc.trials.len(),
        doc.evaluations,
        started.elapsed().as_secs_f64(),
        match &doc.optimum {
            Some(o) => format!(
                "T = {:.4} s at trial {}{}",
                o.time,
                doc.trials_to_optimum.unwrap_or(0),
                if doc.certified { ", certified" } else { "" }
            ),
            None => "none".into(),
        }
    ));
    if let (Some(path), Some(format)) = (&args.plot_progress, progress_format) {
        let title = format!("Fig. 16: search by the {} method", doc.method);
        let optimum = search.outcome().optimum.and_then(|o| search.strategies()[o].scenario.as_ref());
        super::write_figure(path, search_figure(&doc, optimum.map(|s| &s.motion), &title, format))?;
    }
    if let (Some(path), Some(format)) = (&args.plot_strategy, strategy_format) {
        let optimum = search.outcome().optimum.context("no feasible strategy to draw")?;
        let scenario = search.strategies()[optimum].scenario.clone().context("the optimum has a scenario")?;
        let lattice = robustness_lattice(search.problem(), &scenario);
        let region = evaluate(&scenario, &lattice, Method::Full, &control).map_err(|_| progress.cancelled())?;
        let figure = RegionFigure {
            region: &region,
            scenario: &scenario,
            ra: Some(&spec.ra),
            title: "Fig. 17: optimal robust grasping strategy, with R_a and its R_g",
        };
        super::write_figure(path, region_figure(&figure, format))?;
    }
    print_json(&doc)?;
    Ok(())
}
