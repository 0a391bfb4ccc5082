//! Running a region job: evaluate R_g, check R_a, store the grid and the RegionResult.

use super::{Event, Jobs};
use crate::db::grids::GridRow;
use crate::db::jobs::Job;
use crate::spec::{RegionResultDoc, parse_region_spec};
use grasplab_search::coverage::{self, Mode};
use grasplab_search::{Control, Lattice, Region, evaluate};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use tokio::sync::mpsc;

/// Starts the job's computation on the compute pool.
pub(super) fn spawn(jobs: &Jobs, job: Job, cancel: Arc<AtomicBool>, tx: mpsc::Sender<Event>) -> anyhow::Result<()> {
    let spec =
        parse_region_spec(job.spec.as_bytes()).map_err(|e| anyhow::anyhow!("the stored spec is invalid: {e}"))?;
    jobs.spawn_compute(move || {
        let total = spec.lattice.len() as i64;
        let progress = |done: u64, _total: u64| {
            let _ = tx.try_send(Event::Progress { done: done as i64, total, simulations: done as i64, best: None });
        };
        let control = Control { cancel: &cancel, progress: &progress };
        let end = match evaluate(&spec.setup.scenario, &spec.lattice, spec.method, &control) {
            Err(_) => Event::Stopped,
            Ok(region) => {
                let points = spec.ra_points();
                let covered = match &spec.ra {
                    Some(_) => {
                        coverage::check(&spec.setup.scenario, &points, Some(&region), Mode::AllFailures, 256, &control)
                            .map(Some)
                    }
                    None => Ok(None),
                };
                match covered {
                    Err(_) => Event::Stopped,
                    Ok(c) => {
                        let doc = RegionResultDoc::new(&spec, &region, c.as_ref());
                        let _ = tx.blocking_send(Event::Grid(grid_row(&job.id, -1, &region)));
                        let _ = tx.blocking_send(Event::Progress {
                            done: total,
                            total,
                            simulations: doc.stats.simulations as i64,
                            best: None,
                        });
                        Event::Done(Ok(crate::json::to_string(&doc)))
                    }
                }
            }
        };
        let _ = tx.blocking_send(end);
    });
    Ok(())
}

/// The stored form of a region's grid.
pub(crate) fn grid_row(job_id: &str, strategy: i64, region: &Region) -> GridRow {
    GridRow {
        id: uuid::Uuid::new_v4().to_string(),
        job_id: job_id.to_string(),
        strategy,
        lattice: lattice_json(&region.lattice),
        cells: region.cells.iter().map(|c| c.letter()).collect(),
        permissible: region.permissible() as i64,
        measure: region.measure(),
        simulations: region.stats.simulated as i64,
    }
}

/// A lattice as stored with its grid.
pub(crate) fn lattice_json(l: &Lattice) -> String {
    let axis = |a: &grasplab_search::Axis| serde_json::json!({"first": a.first, "count": a.count, "step": a.step});
    let mut v = serde_json::json!({"x": axis(&l.x), "y": axis(&l.y)});
    if let Some(t) = &l.theta {
        v["theta"] = axis(t);
    }
    crate::json::to_string(&v)
}

/// The lattice of a stored grid.
pub(crate) fn lattice_from_json(text: &str) -> Option<Lattice> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    let axis = |a: &serde_json::Value| -> Option<grasplab_search::Axis> {
        Some(grasplab_search::Axis {
            first: a["first"].as_i64()?,
            count: a["count"].as_u64()? as usize,
            step: a["step"].as_f64()?,
        })
    };
    Some(Lattice {
        x: axis(&v["x"])?,
        y: axis(&v["y"])?,
        theta: if v["theta"].is_null() { None } else { Some(axis(&v["theta"])?) },
    })
}

/// A stored grid as a region.
pub(crate) fn region_from_grid(g: &GridRow) -> Option<Region> {
    let lattice = lattice_from_json(&g.lattice)?;
    let cells: Option<Vec<_>> = g.cells.chars().map(grasplab_sim::Outcome::from_letter).collect();
    let cells = cells?;
    (cells.len() == lattice.len()).then(|| Region {
        lattice,
        cells,
        stats: grasplab_search::RegionStats {
            total: g.cells.len() as u64,
            simulated: g.simulations as u64,
            ..Default::default()
        },
    })
}
