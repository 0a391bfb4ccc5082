//! Search trials: stored once each, numbered in the search's own order (the command line's): a
//! search's planner stores them under the job's lock as its search asks for them, from the answers
//! of trial units ([`super::units::trial_answers`]) or a bench.

use super::jobs::Oracle;
use super::{Arg, Db, DbError, List, Page, Tx, now};
use sqlx::Row;

/// A stored trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    /// 1-based trial number.
    pub trial_index: i64,
    /// The strategy's index in the space.
    pub strategy: i64,
    /// Its parameters (JSON object).
    pub params: String,
    /// Whether R_a ⊆ R_g.
    pub feasible: bool,
    /// The strategy's time T (s).
    pub time: f64,
    /// Failing R_a point indices (JSON array).
    pub failed_points: String,
    /// Simulations (or physical grasps).
    pub simulations: i64,
    /// Wall time (s).
    pub seconds: f64,
    /// Who answered it.
    pub oracle: Oracle,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for TrialRow {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        Ok(TrialRow {
            trial_index: r.try_get("trial_index")?,
            strategy: r.try_get("strategy")?,
            params: r.try_get("params")?,
            feasible: r.try_get::<i64, _>("feasible")? != 0,
            time: r.try_get("time")?,
            failed_points: r.try_get("failed_points")?,
            simulations: r.try_get("simulations")?,
            seconds: r.try_get("seconds")?,
            oracle: super::jobs::decode(r, "oracle")?,
        })
    }
}

const COLUMNS: &str = "trial_index, strategy, params, feasible, time, failed_points, simulations, seconds, oracle";

/// Binds a trial's fields, from its strategy to its creation time, after the placeholders a query
/// has bound already (the job, and a bench trial's number).
fn bind_trial<'q>(
    query: sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments>,
    t: &'q TrialRow,
) -> sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments> {
    query
        .bind(t.strategy)
        .bind(&t.params)
        .bind(i64::from(t.feasible))
        .bind(t.time)
        .bind(&t.failed_points)
        .bind(t.simulations)
        .bind(t.seconds)
        .bind(t.oracle)
        .bind(now())
}

/// Stores a bench trial of job `job_id` under the index of its proposal, unless that trial is stored
/// already (inside the transaction that holds the job's lock: `crate::jobs::lifecycle::record_bench`
/// resumes the job with it, and rolls back when nothing was stored). Returns whether it was stored.
pub async fn insert_bench(tx: &mut Tx, job_id: &str, t: &TrialRow) -> Result<bool, DbError> {
    super::units::uncount_speculative(tx, job_id, t.strategy).await?;
    let query = sqlx::query(
        "INSERT INTO trials (job_id, trial_index, strategy, params, feasible, time, failed_points, simulations, \
             seconds, oracle, created_at) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) \
         ON CONFLICT DO NOTHING",
    )
    .bind(job_id)
    .bind(t.trial_index);
    let r = bind_trial(query, t).execute(&mut **tx).await?;
    Ok(r.rows_affected() > 0)
}

/// Stores a trial as the job's next one (numbered after the last stored, whatever `t.trial_index`
/// says), unless its strategy is stored already; inside the transaction that holds the job's lock,
/// so that numbers never collide. Returns whether it was stored.
pub async fn insert_next(tx: &mut Tx, job_id: &str, t: &TrialRow) -> Result<bool, DbError> {
    super::units::uncount_speculative(tx, job_id, t.strategy).await?;
    let query = sqlx::query(
        "INSERT INTO trials (job_id, trial_index, strategy, params, feasible, time, failed_points, simulations, \
             seconds, oracle, created_at) \
         SELECT $1, COALESCE(MAX(trial_index), 0) + 1, $2, $3, $4, $5, $6, $7, $8, $9, $10 \
         FROM trials WHERE job_id = $1 \
         ON CONFLICT DO NOTHING",
    )
    .bind(job_id);
    let r = bind_trial(query, t).execute(&mut **tx).await?;
    Ok(r.rows_affected() > 0)
}

/// The trials of a job numbered after `index`, in order.
pub async fn after(tx: &mut Tx, job_id: &str, index: i64) -> Result<Vec<TrialRow>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {COLUMNS} FROM trials WHERE job_id = $1 AND trial_index > $2 ORDER BY trial_index"
    )))
    .bind(job_id)
    .bind(index)
    .fetch_all(&mut **tx)
    .await
}

/// Every trial of a job, in order.
pub async fn all(db: &Db, job_id: &str) -> Result<Vec<TrialRow>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM trials WHERE job_id = $1 ORDER BY trial_index")))
        .bind(job_id)
        .fetch_all(db.pool())
        .await
}

/// A page of a job's trials, optionally only feasible or infeasible ones, and how many match.
pub async fn page(db: &Db, job_id: &str, feasible: Option<bool>, page: Page) -> Result<(Vec<TrialRow>, i64), DbError> {
    let (lo, hi) = match feasible {
        None => (0, 1),
        Some(f) => (i64::from(f), i64::from(f)),
    };
    let list = List {
        columns: COLUMNS,
        table: "trials",
        filter: "job_id = $1 AND feasible BETWEEN $2 AND $3".into(),
        order: "trial_index",
    };
    list.page(db, &[Arg::Text(job_id), Arg::Int(lo), Arg::Int(hi)], page).await
}
