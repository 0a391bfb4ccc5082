//! The writes of storing a unit's result, inside the transaction that holds its job's row lock
//! (`crate::jobs::lifecycle::store` locks it, checks that the job still runs and decides what the
//! result changes): the unit marked done only if its claim still holds it (`attempt` is the
//! fencing token), and the accounting of a search's speculative trials.

use super::{Unit, UnitKind, UnitStatus};
use crate::db::{DbError, Tx, now};

/// Marks a claimed unit done with its result (JSON) and simulations, if the claim still holds it
/// (it did not expire and go to another worker). Returns whether it did.
pub async fn mark_done(tx: &mut Tx, unit: &Unit, result: Option<&str>, simulations: i64) -> Result<bool, DbError> {
    let r = sqlx::query(
        "UPDATE job_units SET status = $6, result = $1, simulations = $2, lease_owner = NULL, lease_expires = NULL, \
         updated_at = $3 WHERE id = $4 AND attempt = $5 AND status = $7",
    )
    .bind(result)
    .bind(simulations)
    .bind(now())
    .bind(&unit.id)
    .bind(unit.attempt)
    .bind(UnitStatus::Done)
    .bind(UnitStatus::Running)
    .execute(&mut **tx)
    .await?;
    Ok(r.rows_affected() > 0)
}

/// How many of a job's units of `kind` are not done.
pub async fn not_done(tx: &mut Tx, job_id: &str, kind: UnitKind) -> Result<i64, DbError> {
    sqlx::query_scalar("SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND kind = $2 AND status <> $3")
        .bind(job_id)
        .bind(kind)
        .bind(UnitStatus::Done)
        .fetch_one(&mut **tx)
        .await
}

/// Counts a trial unit's stored answer as speculative until the search takes it over as a trial
/// ([`uncount_speculative`]), unless its strategy is a stored trial already.
pub async fn count_speculative(tx: &mut Tx, unit: &Unit, simulations: i64) -> Result<(), DbError> {
    sqlx::query(
        "UPDATE jobs SET speculative_trials = speculative_trials + 1, \
             speculative_simulations = speculative_simulations + $1 \
         WHERE id = $2 AND NOT EXISTS (SELECT 1 FROM trials WHERE job_id = $2 AND strategy = $3)",
    )
    .bind(simulations)
    .bind(&unit.job_id)
    .bind(unit.seq)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// The answers of a job's done trial units whose strategy is not a stored trial yet: `(strategy,
/// payload, answer)`, both JSON (inside the transaction that holds the job's lock).
pub async fn trial_answers(tx: &mut Tx, job_id: &str) -> Result<Vec<(i64, String, String)>, DbError> {
    sqlx::query_as(
        "SELECT u.seq, u.payload, u.result FROM job_units u WHERE u.job_id = $1 AND u.kind = $2 \
             AND u.status = $3 AND u.result IS NOT NULL \
             AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq) \
         ORDER BY u.seq",
    )
    .bind(job_id)
    .bind(UnitKind::Trial)
    .bind(UnitStatus::Done)
    .fetch_all(&mut **tx)
    .await
}

/// Stops counting strategy `strategy`'s done trial unit as speculative (`jobs.speculative_trials`),
/// if it is counted: its answer becomes a trial, or the unit is asked again. Inside the transaction
/// that holds the job's lock, before the trial is stored or the unit claimed.
pub async fn uncount_speculative(tx: &mut Tx, job_id: &str, strategy: i64) -> Result<(), DbError> {
    const COUNTED: &str = "FROM job_units u WHERE u.job_id = $1 AND u.kind = $3 AND u.seq = $2 \
        AND u.status = $4 AND u.result IS NOT NULL \
        AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq)";
    sqlx::query(sqlx::AssertSqlSafe(format!(
        "UPDATE jobs SET speculative_trials = speculative_trials - 1, \
             speculative_simulations = speculative_simulations - (SELECT u.simulations {COUNTED}) \
         WHERE id = $1 AND EXISTS (SELECT 1 {COUNTED})"
    )))
    .bind(job_id)
    .bind(strategy)
    .bind(UnitKind::Trial)
    .bind(UnitStatus::Done)
    .execute(&mut **tx)
    .await?;
    Ok(())
}
