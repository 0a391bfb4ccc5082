//! What a lifecycle transition writes on a job's locked row (`crate::jobs::lifecycle` decides which and
//! when): its status, taken as a parameter, with what the status keeps, and its progress.

use super::*;

/// Writes a locked job's start: `status`, one more attempt, and its first start time if it has none.
pub async fn set_started(tx: &mut Tx, id: &str, status: JobStatus) -> Result<(), DbError> {
    let t = now();
    sqlx::query(
        "UPDATE jobs SET status = $1, attempts = attempts + 1, started_at = COALESCE(started_at, $2), \
         updated_at = $2 WHERE id = $3",
    )
    .bind(status)
    .bind(&t)
    .bind(id)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// Writes a locked job's progress.
pub async fn set_progress(
    tx: &mut Tx,
    id: &str,
    done: i64,
    total: i64,
    simulations: i64,
    best: Option<&str>,
) -> Result<(), DbError> {
    sqlx::query(
        "UPDATE jobs SET progress_done = $1, progress_total = $2, simulations = $3, best = COALESCE($4, best), \
         updated_at = $5 WHERE id = $6",
    )
    .bind(done)
    .bind(total)
    .bind(simulations)
    .bind(best)
    .bind(now())
    .bind(id)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// Adds a range's points and simulations to a locked job's progress.
pub async fn add_progress(tx: &mut Tx, id: &str, done: i64, simulations: i64) -> Result<(), DbError> {
    sqlx::query(
        "UPDATE jobs SET progress_done = progress_done + $1, simulations = simulations + $2, updated_at = $3 WHERE id = $4",
    )
    .bind(done)
    .bind(simulations)
    .bind(now())
    .bind(id)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// What an ended job keeps: its result and the result's summary for lists, or its error.
#[derive(Debug, Clone, Copy, Default)]
pub struct Ending<'a> {
    /// The result document (JSON).
    pub result: Option<&'a str>,
    /// The result's summary (JSON).
    pub summary: Option<&'a str>,
    /// Why it failed.
    pub error: Option<&'a str>,
}

/// Writes a locked job's end: `status`, what it keeps, and its finish time; its lease is cleared.
pub async fn set_ended(tx: &mut Tx, id: &str, status: JobStatus, ending: Ending<'_>) -> Result<(), DbError> {
    let t = now();
    sqlx::query(
        "UPDATE jobs SET status = $1, result = $2, summary = $3, error = $4, finished_at = $5, updated_at = $5, \
         lease_owner = NULL, lease_expires = NULL WHERE id = $6",
    )
    .bind(status)
    .bind(ending.result)
    .bind(ending.summary)
    .bind(ending.error)
    .bind(&t)
    .bind(id)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// Writes a locked job's cancellation: `status`, the request, no bench proposal, and its finish time.
pub async fn set_cancelled(tx: &mut Tx, id: &str, status: JobStatus) -> Result<(), DbError> {
    let t = now();
    sqlx::query(
        "UPDATE jobs SET status = $1, cancel_requested = 1, awaiting = NULL, finished_at = $2, updated_at = $2, \
         lease_owner = NULL, lease_expires = NULL WHERE id = $3",
    )
    .bind(status)
    .bind(&t)
    .bind(id)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// Writes a locked job's bench proposal (JSON; none once its outcomes are in) and `status`.
pub async fn set_awaiting(tx: &mut Tx, id: &str, status: JobStatus, proposal: Option<&str>) -> Result<(), DbError> {
    sqlx::query("UPDATE jobs SET status = $1, awaiting = $2, updated_at = $3 WHERE id = $4")
        .bind(status)
        .bind(proposal)
        .bind(now())
        .bind(id)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Writes a locked search's oracle.
pub async fn set_oracle(tx: &mut Tx, id: &str, oracle: Oracle) -> Result<(), DbError> {
    sqlx::query("UPDATE jobs SET oracle = $1, updated_at = $2 WHERE id = $3")
        .bind(oracle)
        .bind(now())
        .bind(id)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Counts another attempt of every job left running without a bench proposal out (at the start of
/// the one process of an embedded database, whose previous run was killed). Returns how many.
/// Counts another attempt of job `id` (a unit of it was given back or taken back from a worker).
pub async fn count_attempt(tx: &mut Tx, id: &str) -> Result<(), DbError> {
    sqlx::query("UPDATE jobs SET attempts = attempts + 1 WHERE id = $1").bind(id).execute(&mut **tx).await?;
    Ok(())
}

pub async fn count_orphan_attempts(db: &Db) -> Result<u64, DbError> {
    let r = sqlx::query(
        "UPDATE jobs SET attempts = attempts + 1, lease_owner = NULL, lease_expires = NULL, updated_at = $1 \
         WHERE status = $2 AND awaiting IS NULL",
    )
    .bind(now())
    .bind(JobStatus::Running)
    .execute(db.pool())
    .await?;
    Ok(r.rows_affected())
}
