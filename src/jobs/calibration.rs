//! Calibration jobs: one unit fits the fingertip friction to the job's bench trials (its profile is
//! sequential, each refinement after the last), reporting progress as it goes. A worker that dies
//! mid-fit loses its lease; another claims the unit and fits again from the stored trials, so a
//! calibration survives SIGKILL as regions and searches do.

use super::lifecycle::Held;
use super::{Failure, Output, Plan, UnitRun};
use crate::db::Db;
use crate::db::jobs::{Job, JobStatus, Locked};
use crate::db::units::UnitKind;
use crate::spec::{CalibrationJobSpec, CalibrationResultDoc};
use grasplab_search::Control;
use grasplab_search::calibration::{CalibrationError, calibrate};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// How often a running calibration writes its progress.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(500);

/// Queues a calibration's one unit.
pub(super) async fn plan(jobs: &super::Jobs, db: &Db, job: &Job) -> anyhow::Result<Plan> {
    // Parsed into the process's cache, which the unit then reads instead of parsing again.
    if let Err(e) = jobs.spec::<CalibrationJobSpec>(job).await {
        super::lifecycle::fail_unplannable(db, &job.id, &format!("the stored spec is invalid: {e}")).await?;
        return Ok(Plan::Nothing);
    }
    let unit = super::model::UnitPayload::Whole.unit(UnitKind::Calibration, 0);
    super::queue_units(db, job, &[unit]).await
}

/// Fits the calibration, writing its progress every [`PROGRESS_INTERVAL`].
pub(super) async fn run(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<CalibrationJobSpec>().await?;
    let UnitRun { jobs, db, unit, cancel } = run;
    let total = spec.settings.grid as i64 + 2;
    let trials: usize = spec.groups.iter().map(|g| g.observations.len()).sum();
    let done = Arc::new(AtomicU64::new(0));
    let work = {
        let (done, spec) = (done.clone(), spec.clone());
        jobs.compute(move || {
            let progress = |d: u64, _: u64| done.store(d, Ordering::Relaxed);
            let control = Control { cancel: &cancel, progress: &progress };
            calibrate(&spec.groups, &spec.settings, &control)
        })
    };
    tokio::pin!(work);
    let mut tick = tokio::time::interval(PROGRESS_INTERVAL);
    let fitted = loop {
        tokio::select! {
            out = &mut work => break out,
            _ = tick.tick() => {
                let d = done.load(Ordering::Relaxed) as i64;
                let simulations = d * trials as i64;
                // Only while the job runs: a claim that lost its lease or a cancelled job's unit
                // writes nothing over what the job's end wrote.
                let running = |j: &Locked| j.status == JobStatus::Running;
                if let Some(mut held) = Held::lock_if(db, &unit.job_id, running).await? {
                    held.set_progress(d.min(total - 1), total, simulations, None).await?;
                    held.commit(false).await?;
                }
            }
        }
    };
    let calibration = match fitted.map_err(|e| Failure::Job(format!("{e:#}")))? {
        Ok(c) => c,
        Err(CalibrationError::Cancelled) => return Err(Failure::Stopped),
        Err(e) => return Err(Failure::Job(e.to_string())),
    };
    let doc = CalibrationResultDoc::new(&calibration, spec.settings.parameter, trials);
    let output = Output::Result {
        result: crate::spec::json::to_string(&doc),
        total,
        simulations: calibration.simulations as i64,
    };
    Ok((output, calibration.simulations))
}
