//! The `grasplab` command line (documents: docs/formats/): `simulate`, `region`, `search`, `design`, `part`,
//! `serve`, `worker`.
//!
//! Every command reads its document from a file or standard input (`-`), prints its result as JSON on
//! stdout and everything else on stderr. Exit status: 0 when the document was valid and the
//! computation ran, 2 for an invalid document (one line naming the field by its JSON pointer), 1 for
//! anything else.

pub mod benchmark;
pub mod calibrate;
pub mod design;
mod isa;
pub mod part;
pub mod region;
pub mod search;
pub mod serve;
pub mod simulate;
pub mod token;
pub mod worker;

use crate::spec::Invalid;
use clap::{Parser, Subcommand};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Design robust grasping strategies under initial object pose errors.
#[derive(Debug, Parser)]
#[command(name = "grasplab", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one grasp: reads a Scenario, prints a SimulationResult.
    Simulate(simulate::Args),
    /// Map the permissible initial pose error region R_g: reads a RegionSpec, prints a RegionResult.
    Region(region::Args),
    /// Find the fastest strategy whose R_g contains R_a: reads a SearchSpec, prints a SearchResult.
    Search(search::Args),
    /// Fit the fingertip friction to bench trials: reads a CalibrationSpec, prints a CalibrationResult.
    Calibrate(calibrate::Args),
    /// Choose one hand for a family of parts, certified: reads a DesignSpec, prints a DesignResult.
    Design(design::Args),
    /// Outline a part drawn in CAD: reads an SVG or DXF drawing, prints an object document (a polygon).
    Part(part::Args),
    /// Run the experiment service: REST API, job workers and storage (embedded SQLite by default).
    Serve(serve::Args),
    /// Run jobs without serving HTTP, beside `serve` and other workers sharing one database.
    Worker(worker::Args),
    /// Print the service's OpenAPI document (what `api/openapi.json` holds).
    Openapi(serve::OpenApiArgs),
    /// Manage the service's API tokens: create, list, revoke.
    Token(token::Args),
    /// Solve SearchSpecs with every method and print a comparison table (a benchmark, not a test).
    SearchBenchmark(benchmark::Args),
}

/// How a command failed.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// The document is invalid (exit status 2).
    #[error("{0}")]
    Invalid(#[from] Invalid),
    /// A drawing or an option of `part` that gives no outline (exit status 2), one line.
    #[error("{0}")]
    Drawing(String),
    /// Interrupted by Ctrl-C (exit status 130).
    #[error("cancelled")]
    Cancelled,
    /// Anything else (exit status 1).
    #[error(transparent)]
    Other(#[from] anyhow::Error),
}

/// Parses the arguments, runs the command and returns the exit status.
pub fn main() -> ExitCode {
    // Before anything else runs: a build for newer processors would otherwise stop here with an
    // illegal instruction at the first one it used.
    if let Some(line) = isa::unsupported_processor() {
        report(&line);
        return ExitCode::from(1);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Region(args) => region::run(&args),
        Command::Search(args) => search::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Design(args) => design::run(&args),
        Command::Part(args) => part::run(&args),
        Command::Serve(args) => serve::run(args),
        Command::Worker(args) => worker::run(args),
        Command::Openapi(args) => serve::openapi(&args),
        Command::SearchBenchmark(args) => benchmark::run(&args),
        Command::Token(args) => token::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Invalid(e)) => {
            report(&e.to_string());
            ExitCode::from(2)
        }
        Err(Failure::Drawing(e)) => {
            report(&e);
            ExitCode::from(2)
        }
        Err(Failure::Cancelled) => {
            report("cancelled");
            ExitCode::from(130)
        }
        Err(Failure::Other(e)) => {
            report(&format!("error: {e:#}"));
            ExitCode::from(1)
        }
    }
}

#[allow(clippy::print_stderr)] // the binary's edge: the one-line diagnostic of docs/formats/errors.md
fn report(line: &str) {
    eprintln!("{line}");
}

/// A log line on stderr (stdout carries only the result document).
pub fn log(line: &str) {
    report(line);
}

/// A progress bar on stderr (drawn only on a terminal) and the Ctrl-C flag of a long computation.
#[derive(Debug)]
pub struct Progress {
    bar: indicatif::ProgressBar,
    cancel: &'static std::sync::atomic::AtomicBool,
}

static CANCEL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

impl Progress {
    /// Starts a bar for `total` units and routes Ctrl-C to the cancellation flag.
    pub fn new(what: &str, total: u64) -> anyhow::Result<Self> {
        static HANDLER: std::sync::Once = std::sync::Once::new();
        let mut installed = Ok(());
        HANDLER.call_once(|| {
            installed = ctrlc::set_handler(|| CANCEL.store(true, std::sync::atomic::Ordering::Relaxed));
        });
        installed.map_err(|e| anyhow::anyhow!("installing the Ctrl-C handler: {e}"))?;
        let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::stderr());
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(what.to_string());
        Ok(Progress { bar, cancel: &CANCEL })
    }

    /// The flag Ctrl-C sets.
    pub fn cancel_flag(&self) -> &'static std::sync::atomic::AtomicBool {
        self.cancel
    }

    /// Reports `done` of `total`.
    pub fn update(&self, done: u64, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(done);
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Clears the bar and reports the cancellation.
    pub fn cancelled(&self) -> Failure {
        self.bar.abandon();
        Failure::Cancelled
    }
}

/// The image format a `--plot FILE` asks for by its extension (none without `--plot`).
pub fn plot_format(plot: &Option<PathBuf>) -> anyhow::Result<Option<crate::plot::Format>> {
    use anyhow::Context;
    plot.as_ref()
        .map(|p| {
            crate::plot::Format::from_path(p).with_context(|| format!("{}: the plot must be .svg or .png", p.display()))
        })
        .transpose()
}

/// Writes a drawn figure to the file its `--plot` option names.
pub fn write_figure(path: &Path, figure: Result<Vec<u8>, crate::plot::PlotError>) -> anyhow::Result<()> {
    use anyhow::Context;
    std::fs::write(path, figure?).with_context(|| format!("writing {}", path.display()))
}

/// Reads a document from `path`, or standard input for `-`.
pub fn read_document(path: &PathBuf) -> anyhow::Result<Vec<u8>> {
    use anyhow::Context;
    if path.as_os_str() == "-" {
        let mut buf = Vec::new();
        std::io::stdin().read_to_end(&mut buf).context("reading standard input")?;
        Ok(buf)
    } else {
        std::fs::read(path).with_context(|| format!("reading {}", path.display()))
    }
}

/// Writes a JSON document (plain decimals) and a newline to standard output.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(&crate::spec::json::to_vec(value))?;
    out.write_all(b"\n")?;
    out.flush()?;
    Ok(())
}
