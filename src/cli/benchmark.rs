//! `grasplab search-benchmark SPEC.json...`: every search method on every problem, as a table.

use super::{Failure, read_document};
use crate::spec::{SearchResultDoc, parse_search_spec};
use grasplab_search::search::{self, MethodKind, Search};
use grasplab_search::{Control, no_control};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `search-benchmark`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// SearchSpec documents; each is solved by every method (its own `method` is ignored).
    #[arg(required = true)]
    pub specs: Vec<PathBuf>,
}

const METHODS: [MethodKind; 4] = [MethodKind::Exhaustive, MethodKind::Random, MethodKind::Noda, MethodKind::Active];

/// Runs the benchmark and prints a Markdown table on stdout; fails if a method misses the exhaustive
/// optimum.
pub fn run(args: &Args) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    let write = |out: &mut std::io::StdoutLock<'_>, line: String| writeln!(out, "{line}").map_err(anyhow::Error::from);
    write(&mut out, "| problem | strategies | pre-checked | method | trials to optimum | trials | inferred | simulations | wall [s] | optimum | T [s] |".into())?;
    write(&mut out, "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |".into())?;
    let mut mismatches = Vec::new();
    for path in &args.specs {
        let spec = parse_search_spec(&read_document(path)?)?;
        let name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned());
        let mut reference: Option<String> = None;
        for method in METHODS {
            let started = Instant::now();
            let mut s = Search::new(spec.problem.clone(), method, spec.seed, spec.problem.space.len());
            let control: Control<'_> = no_control();
            let clock = || started.elapsed().as_secs_f64();
            search::run(&mut s, &control, &clock, &mut |_: &Search| {}).map_err(|_| Failure::Cancelled)?;
            let seconds = started.elapsed().as_secs_f64();
            let doc = SearchResultDoc::new(&s);
            let optimum = doc.optimum.as_ref().map_or("none".to_string(), |o| crate::spec::json::to_string(&o.params));
            let time = doc.optimum.as_ref().map_or("-".to_string(), |o| format!("{:.4}", o.time));
            match &reference {
                None => reference = Some(optimum.clone()),
                Some(r) if *r != optimum => {
                    mismatches.push(format!("{name}: {} found {optimum}, exhaustive {r}", method.name()))
                }
                Some(_) => {}
            }
            write(
                &mut out,
                format!(
                    "| {name} | {} | {} | {} | {} | {} | {} | {} | {seconds:.2} | `{optimum}` | {time} |",
                    doc.space_size,
                    doc.prechecked,
                    method.name(),
                    doc.trials_to_optimum.map_or("-".into(), |t| t.to_string()),
                    doc.trials.len(),
                    doc.inferred,
                    doc.evaluations,
                ),
            )?;
        }
    }
    if mismatches.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!("methods disagree: {}", mismatches.join("; ")).into())
    }
}
