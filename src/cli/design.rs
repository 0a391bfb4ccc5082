//! `grasplab design SPEC.json [--plot FILE] [--compare]`.

use super::{Failure, Progress, print_json, read_document};
use crate::plot::design_figure;
use crate::spec::{BruteForceDoc, DesignResultDoc, DesignSpec, parse_design_spec};
use grasplab_search::Control;
use grasplab_search::design::{self, DesignMethod};
use grasplab_search::strategy::TIME_TIE_TOLERANCE;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `design`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The DesignSpec document (`-` for standard input).
    pub spec: PathBuf,
    /// Draw the candidates against their total cycle time, the best marked (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Also run brute force (every hand and part, exhaustive searches) on the same machine and add
    /// its simulations, its wall time and whether it agrees to the result as `brute_force`.
    #[arg(long)]
    pub compare: bool,
}

/// Runs `design`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let format = super::plot_format(&args.plot)?;
    let spec = parse_design_spec(&read_document(&args.spec)?)?;
    let (mut doc, seconds) = solve(&spec)?;
    if args.compare && spec.method != DesignMethod::Exhaustive {
        let (brute, brute_seconds) = solve(&spec.with_method(DesignMethod::Exhaustive))?;
        let same_best = match (&doc.best, &brute.best) {
            (Some(a), Some(b)) => {
                a.hand == b.hand && (a.total_time - b.total_time).abs() <= TIME_TIE_TOLERANCE * b.total_time
            }
            (None, None) => true,
            _ => false,
        };
        super::log(&format!(
            "design: {} simulations in {seconds:.3} s against brute force's {} in {brute_seconds:.3} s ({:.1}%); {}",
            doc.evaluations,
            brute.evaluations,
            100.0 * doc.evaluations as f64 / brute.evaluations.max(1) as f64,
            if same_best { "the same best hand" } else { "a different best hand" }
        ));
        doc.brute_force = Some(BruteForceDoc {
            evaluations: brute.evaluations,
            time_simulations: brute.time_simulations,
            seconds: brute_seconds,
            design_seconds: seconds,
            same_best,
        });
    }
    if let (Some(path), Some(format)) = (&args.plot, format) {
        super::write_figure(path, design_figure(&doc, format))?;
    }
    print_json(&doc)?;
    Ok(())
}

/// Runs one design to its end with a progress bar; its document and wall time.
fn solve(spec: &DesignSpec) -> Result<(DesignResultDoc, f64), Failure> {
    let started = Instant::now();
    let mut searches = spec.searches();
    let mut design = spec.design(&searches);
    let pairs = (design.hands() * design.parts()) as u64;
    super::log(&format!(
        "design: {} candidate hands × {} parts, method {} (prepared in {:.3} s)",
        design.hands(),
        design.parts(),
        design.method().name(),
        started.elapsed().as_secs_f64()
    ));
    let progress = Progress::new("design", pairs)?;
    let control = Control { cancel: progress.cancel_flag(), progress: &|_, _| {} };
    let clock = || started.elapsed().as_secs_f64();
    design::run(&mut design, &mut searches, &control, &clock, &mut |d| progress.update(d.settled() as u64, pairs))
        .map_err(|_| progress.cancelled())?;
    progress.finish();
    let doc = DesignResultDoc::new(spec, &design, &searches);
    let seconds = started.elapsed().as_secs_f64();
    super::log(&format!(
        "design ({}): {} searches of {pairs} pairs, {} simulations in {seconds:.3} s; best {}",
        doc.method,
        doc.searches,
        doc.evaluations,
        match &doc.best {
            Some(b) => format!(
                "{} fingers of radius {} m, friction {}: total {:.4} s{}",
                b.hand.fingers,
                b.hand.finger_radius,
                b.hand.friction,
                b.total_time,
                if doc.certified { ", certified" } else { "" }
            ),
            None => "none: no candidate serves every part".into(),
        }
    ));
    Ok((doc, seconds))
}
