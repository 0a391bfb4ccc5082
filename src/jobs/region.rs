//! Region jobs as units: a full evaluation is cut into ranges of [`POINTS_PER_UNIT`] lattice points,
//! which any workers evaluate in parallel, and a `finish` unit (queued when the last range is stored)
//! puts the grid together, certifies its time step when the spec asks for it, checks R_a and stores
//! the grid and the RegionResult. Adaptive evaluation refines sequentially, so an adaptive region is
//! one unit (certified in the same unit).

use super::model::UnitPayload;
use super::{Failure, Output, Plan, UnitRun};
use crate::db::Db;
use crate::db::grids::GridRow;
use crate::db::jobs::Job;
use crate::db::units::{self, NewUnit, UnitKind};
use crate::spec::{RegionResultDoc, RegionSpec, evaluate_region_spec, region_result};
use grasplab_search::{Control, Lattice, Method, Region, RegionStats, evaluate_range};
use std::sync::atomic::AtomicBool;

/// Lattice points per unit of a full region: Table I's 14,641 points make 8 units of a few tens of
/// milliseconds each, Fig. 11's 65,025 make 32 of about a second of one core.
pub(crate) const POINTS_PER_UNIT: usize = 2048;

/// A range unit's result as stored.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct PointsResult {
    cells: String,
    simulated: u64,
    prechecked: u64,
}

/// Cuts a queued region into units.
pub(super) async fn plan(jobs: &super::Jobs, db: &Db, job: &Job) -> anyhow::Result<Plan> {
    // Parsed into the process's cache, which the job's units then read instead of parsing again.
    let spec = match jobs.spec::<RegionSpec>(job).await {
        Ok(s) => s,
        Err(e) => {
            super::lifecycle::fail_unplannable(db, &job.id, &format!("the stored spec is invalid: {e}")).await?;
            return Ok(Plan::Nothing);
        }
    };
    let n = spec.lattice.len();
    let new: Vec<NewUnit> = match spec.method {
        // A model set evaluates one region per model: one whole unit (its models run one after another).
        _ if !spec.models.is_empty() => vec![UnitPayload::Whole.unit(UnitKind::Region, 0)],
        Method::Full if n > 0 => (0..n.div_ceil(POINTS_PER_UNIT))
            .map(|k| {
                let (start, end) = (k * POINTS_PER_UNIT, ((k + 1) * POINTS_PER_UNIT).min(n));
                UnitPayload::Points { start, end }.unit(UnitKind::Points, k as i64)
            })
            .collect(),
        Method::Full => vec![UnitPayload::Whole.unit(UnitKind::Finish, 0)],
        Method::Adaptive { .. } => vec![UnitPayload::Whole.unit(UnitKind::Region, 0)],
    };
    let plan = super::queue_units(db, job, &new).await?;
    tracing::info!(job = %job.id, units = new.len(), "region cut into units");
    Ok(plan)
}

fn panicked(e: anyhow::Error) -> Failure {
    Failure::Job(format!("{e:#}"))
}

/// Evaluates a range of lattice points.
pub(super) async fn points(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<RegionSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::Points { start, end } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a points unit without a range".into()));
    };
    let evaluated = jobs
        .compute(move || {
            let control = Control { cancel: &cancel, progress: &|_, _| {} };
            evaluate_range(&spec.setup.scenario, &spec.lattice, start..end, &control)
        })
        .await
        .map_err(panicked)?;
    let Ok((cells, stats)) = evaluated else { return Err(Failure::Stopped) };
    let result = PointsResult {
        cells: cells.iter().map(|c| c.letter()).collect(),
        simulated: stats.simulated,
        prechecked: stats.prechecked,
    };
    let output = Output::Points {
        result: crate::spec::json::to_string(&result),
        points: cells.len() as i64,
        simulations: stats.simulated as i64,
    };
    Ok((output, stats.simulated))
}

/// Puts a full region together from its ranges and finishes it.
pub(super) async fn finish(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<RegionSpec>().await?;
    let UnitRun { jobs, db, unit, cancel } = run;
    let parts = units::results(db, &unit.job_id, UnitKind::Points).await?;
    let mut cells = Vec::with_capacity(spec.lattice.len());
    let mut stats = RegionStats { total: spec.lattice.len() as u64, ..RegionStats::default() };
    for (_, text) in &parts {
        let part: PointsResult =
            serde_json::from_str(text).map_err(|e| Failure::Job(format!("a corrupt range result: {e}")))?;
        for c in part.cells.chars() {
            cells.push(grasplab_sim::Outcome::from_letter(c).ok_or(Failure::Job("a corrupt range result".into()))?);
        }
        stats.simulated += part.simulated;
        stats.prechecked += part.prechecked;
    }
    if cells.len() != spec.lattice.len() {
        return Err(Failure::Job(format!("the ranges hold {} of {} points", cells.len(), spec.lattice.len())));
    }
    stats.inferred = stats.total - stats.simulated - stats.prechecked;
    let region = Region { lattice: spec.lattice, cells, stats };
    let job_id = unit.job_id.clone();
    jobs.compute(move || complete(&job_id, &spec, region, &cancel)).await.map_err(panicked)?
}

/// Evaluates a whole (adaptive) region and finishes it.
pub(super) async fn whole(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<RegionSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let job_id = unit.job_id.clone();
    jobs.compute(move || {
        let control = Control { cancel: &cancel, progress: &|_, _| {} };
        let (region, doc) = evaluate_region_spec(&spec, &control).map_err(|_| Failure::Stopped)?;
        let ran = doc.stats.simulations;
        Ok((output(&job_id, &spec, &region, &doc), ran))
    })
    .await
    .map_err(panicked)?
}

/// Certifies the time step when the spec asks for it, checks R_a against a region put together from
/// its ranges and makes the job's result; returns it with the simulations this unit ran (the
/// certificate's and R_a points off the lattice), charged to the job like any unit's. The unit
/// stores nothing until it is done, so a crash during certification redoes it from the ranges.
fn complete(job_id: &str, spec: &RegionSpec, region: Region, cancel: &AtomicBool) -> Result<(Output, u64), Failure> {
    let control = Control { cancel, progress: &|_, _| {} };
    let evaluated = region.stats.simulated;
    let (region, doc) = region_result(spec, region, &control).map_err(|_| Failure::Stopped)?;
    let ran = doc.stats.simulations - evaluated;
    Ok((output(job_id, spec, &region, &doc), ran))
}

/// A finished region's unit output: its grid and its RegionResult.
fn output(job_id: &str, spec: &RegionSpec, region: &Region, doc: &RegionResultDoc) -> Output {
    let value = serde_json::to_value(doc).unwrap_or_default();
    let summary = super::summary::summarise(crate::db::jobs::JobKind::Region, value);
    Output::Region {
        grid: grid_row(job_id, -1, region),
        result: crate::spec::json::to_string(doc),
        summary: crate::spec::json::to_string(&summary),
        total: spec.lattice.len() as i64,
        simulations: doc.stats.simulations as i64,
    }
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
    crate::spec::json::to_string(&v)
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
