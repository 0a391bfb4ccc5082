//! Storing a unit's result: one transaction that locks the job row, checks that the job still runs,
//! marks the unit done only if its claim still holds it (`attempt` is the fencing token), and only
//! then writes what the unit made (a trial's answer, a grid, a range of points, a whole result).

use super::{NewUnit, Unit, UnitKind, cancel_open, insert_queued};
use crate::db::grids::{self, GridRow};
use crate::db::jobs;
use crate::db::{Db, DbError, Tx, notify_work, now};

/// Whether a result was stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stored {
    /// Stored.
    Yes,
    /// The claim no longer holds the unit (it expired and another worker took it over): nothing stored.
    LostLease,
    /// The job was cancelled, failed or completed meanwhile: nothing stored.
    JobEnded,
}

/// Starts a result's transaction: locks the job, checks that it runs, and marks the unit done if
/// the claim still holds it.
async fn fence(db: &Db, unit: &Unit, result: Option<&str>, simulations: i64) -> Result<Result<Tx, Stored>, DbError> {
    let mut tx = db.begin().await?;
    let job = jobs::lock(&mut tx, db.backend(), &unit.job_id).await?;
    if job.is_none_or(|j| j.status != jobs::JobStatus::Running) {
        tx.rollback().await?;
        return Ok(Err(Stored::JobEnded));
    }
    let r = sqlx::query(
        "UPDATE job_units SET status = 'done', result = $1, simulations = $2, lease_owner = NULL, lease_expires = NULL, \
         updated_at = $3 WHERE id = $4 AND attempt = $5 AND status = 'running'",
    )
    .bind(result)
    .bind(simulations)
    .bind(now())
    .bind(&unit.id)
    .bind(unit.attempt)
    .execute(&mut *tx)
    .await?;
    if r.rows_affected() == 0 {
        tx.rollback().await?;
        return Ok(Err(Stored::LostLease));
    }
    Ok(Ok(tx))
}

async fn commit(db: &Db, mut tx: Tx) -> Result<Stored, DbError> {
    notify_work(&mut tx, db.backend()).await?;
    tx.commit().await?;
    Ok(Stored::Yes)
}

/// Stores a trial unit's answer (JSON) on the unit: the search's planner takes it over as a trial
/// when the search asks for it ([`trial_answers`]). A certify unit's certificate is stored the same
/// way, and read back by [`results`](super::results).
pub async fn store_trial(db: &Db, unit: &Unit, answer: &str, simulations: i64) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, Some(answer), simulations).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    // Speculative until the search takes it over as a trial (`uncount_speculative`).
    sqlx::query(
        "UPDATE jobs SET speculative_trials = speculative_trials + 1, \
             speculative_simulations = speculative_simulations + $1 \
         WHERE id = $2 AND NOT EXISTS (SELECT 1 FROM trials WHERE job_id = $2 AND strategy = $3)",
    )
    .bind(simulations)
    .bind(&unit.job_id)
    .bind(unit.seq)
    .execute(&mut *tx)
    .await?;
    commit(db, tx).await
}

/// Stores a unit's answer on the unit, as [`store_trial`] does but counting nothing as speculative:
/// a search optimum's time-step certificate, which the planner completes the job with.
pub async fn store_answer(db: &Db, unit: &Unit, answer: &str, simulations: i64) -> Result<Stored, DbError> {
    let tx = match fence(db, unit, Some(answer), simulations).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    commit(db, tx).await
}

/// The answers of a job's done trial units whose strategy is not a stored trial yet: `(strategy,
/// payload, answer)`, both JSON (inside the transaction that holds the job's lock).
pub async fn trial_answers(tx: &mut Tx, job_id: &str) -> Result<Vec<(i64, String, String)>, DbError> {
    sqlx::query_as(
        "SELECT u.seq, u.payload, u.result FROM job_units u WHERE u.job_id = $1 AND u.kind = 'trial' \
             AND u.status = 'done' AND u.result IS NOT NULL \
             AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq) \
         ORDER BY u.seq",
    )
    .bind(job_id)
    .fetch_all(&mut **tx)
    .await
}

/// Stops counting strategy `strategy`'s done trial unit as speculative (`jobs.speculative_trials`),
/// if it is counted: its answer becomes a trial, or the unit is asked again. Inside the transaction
/// that holds the job's lock, before the trial is stored or the unit claimed.
pub async fn uncount_speculative(tx: &mut Tx, job_id: &str, strategy: i64) -> Result<(), DbError> {
    const COUNTED: &str = "FROM job_units u WHERE u.job_id = $1 AND u.kind = 'trial' AND u.seq = $2 \
        AND u.status = 'done' AND u.result IS NOT NULL \
        AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq)";
    sqlx::query(sqlx::AssertSqlSafe(format!(
        "UPDATE jobs SET speculative_trials = speculative_trials - 1, \
             speculative_simulations = speculative_simulations - (SELECT u.simulations {COUNTED}) \
         WHERE id = $1 AND EXISTS (SELECT 1 {COUNTED})"
    )))
    .bind(job_id)
    .bind(strategy)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// Stores a robustness unit's grid.
pub async fn store_grid(db: &Db, unit: &Unit, grid: &GridRow) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, None, grid.simulations).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    grids::insert(&mut tx, grid).await?;
    commit(db, tx).await
}

/// Stores a search's optimum R_g (role `optimum`: never told to the search as a tie-break).
pub async fn store_optimum(db: &Db, unit: &Unit, grid: &GridRow) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, None, grid.simulations).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    grids::insert_optimum_in(&mut tx, grid).await?;
    commit(db, tx).await
}

/// Stores a range of a region's points (`result`: JSON), adds them to the job's progress and, once
/// every range is done, queues the unit that puts the region together.
pub async fn store_points(
    db: &Db,
    unit: &Unit,
    result: &str,
    points: i64,
    simulations: i64,
) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, Some(result), simulations).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    sqlx::query(
        "UPDATE jobs SET progress_done = progress_done + $1, simulations = simulations + $2, updated_at = $3 WHERE id = $4",
    )
    .bind(points)
    .bind(simulations)
    .bind(now())
    .bind(&unit.job_id)
    .execute(&mut *tx)
    .await?;
    let left: i64 =
        sqlx::query_scalar("SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND kind = 'points' AND status <> 'done'")
            .bind(&unit.job_id)
            .fetch_one(&mut *tx)
            .await?;
    if left == 0 {
        let finish = NewUnit { kind: UnitKind::Finish, seq: 0, payload: "{}".into() };
        insert_queued(&mut tx, &unit.job_id, &[finish]).await?;
    }
    commit(db, tx).await
}

/// Stores a region's grid and result and completes its job.
pub async fn store_region(
    db: &Db,
    unit: &Unit,
    grid: &GridRow,
    result: &str,
    summary: &str,
    total: i64,
    simulations: i64,
) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, None, 0).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    grids::insert(&mut tx, grid).await?;
    jobs::set_progress(&mut tx, &unit.job_id, total, total, simulations, None).await?;
    jobs::complete(&mut tx, &unit.job_id, result, Some(summary)).await?;
    cancel_open(&mut tx, &unit.job_id).await?;
    commit(db, tx).await
}

/// Stores a job's result computed by one unit (a calibration) and completes the job.
pub async fn store_result(db: &Db, unit: &Unit, result: &str, total: i64, simulations: i64) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, None, 0).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    jobs::set_progress(&mut tx, &unit.job_id, total, total, simulations, None).await?;
    jobs::complete(&mut tx, &unit.job_id, result, None).await?;
    cancel_open(&mut tx, &unit.job_id).await?;
    commit(db, tx).await
}

/// Fails a unit's job with `error` (its computation panicked, or its stored spec is invalid).
pub async fn fail(db: &Db, unit: &Unit, error: &str) -> Result<Stored, DbError> {
    let mut tx = match fence(db, unit, None, 0).await? {
        Ok(tx) => tx,
        Err(not) => return Ok(not),
    };
    jobs::fail(&mut tx, &unit.job_id, error).await?;
    cancel_open(&mut tx, &unit.job_id).await?;
    commit(db, tx).await
}

// Operations on a job that reach its units: this module depends on `jobs`, never the other way.

/// Fails a job that cannot be planned (its stored spec is invalid).
pub async fn fail_unplannable(db: &Db, id: &str, error: &str) -> Result<(), DbError> {
    let mut tx = db.begin().await?;
    if jobs::lock(&mut tx, db.backend(), id).await?.is_some_and(|j| j.plannable()) {
        jobs::fail(&mut tx, id, error).await?;
        cancel_open(&mut tx, id).await?;
    }
    tx.commit().await
}
