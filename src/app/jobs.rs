//! Commands on a stored job: cancel it, delete it, and switch a search's oracle (a bench trial is
//! recorded by [`super::bench`]). Each is one call of the job lifecycle (`crate::jobs::lifecycle`,
//! which holds the job's row lock) and what this process does beside it (stop its own units, wake
//! its workers).
//! The callers have found the job already, so a job missing here was deleted meanwhile.

use super::AppError;
use crate::db::Db;
use crate::db::jobs::{Job, JobKind, JobStatus, Oracle};
use crate::jobs::Jobs;
use crate::jobs::lifecycle::{self, Deleted};

/// Cancels a job: its status after the request (`cancelled`, or how it ended before the request
/// arrived). Its units running in this process stop at once; elsewhere at their next heartbeat.
pub async fn cancel(db: &Db, jobs: &Jobs, kind: JobKind, id: &str) -> Result<JobStatus, AppError> {
    let status = lifecycle::cancel(db, kind, id).await?.unwrap_or(JobStatus::Cancelled);
    jobs.cancel_local(id);
    Ok(status)
}

/// Deletes a finished job with everything it made; `false` when there is no such job. A job still
/// queued or running, or a region a verification compares with, is a conflict saying what to do
/// first.
pub async fn delete(db: &Db, kind: JobKind, id: &str) -> Result<bool, AppError> {
    match lifecycle::delete(db, kind, id).await? {
        Deleted::Yes => Ok(true),
        Deleted::Missing => Ok(false),
        Deleted::Active => Err(AppError::Conflict(format!(
            "the job is still queued or running: cancel it first (POST /api/{}/{id}/cancel)",
            kind.collection()
        ))),
        Deleted::Verified(ids) => Err(AppError::Conflict(format!(
            "{} verification(s) compare with this region ({}): delete them first",
            ids.len(),
            ids.iter().take(5).cloned().collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// Switches search `job` between simulated and bench trials; it continues from its stored trials.
/// Switching a running search to the bench asks the workers running its trials to drop them after
/// their current batch: its next question becomes a proposal.
pub async fn set_oracle(db: &Db, jobs: &Jobs, job: &Job, oracle: Oracle) -> Result<(), AppError> {
    lifecycle::set_oracle(db, &job.id, oracle).await?;
    if oracle == Oracle::Bench && job.status == JobStatus::Running {
        crate::db::units::request_interrupt(db, &job.id).await?;
    }
    jobs.notify();
    Ok(())
}
