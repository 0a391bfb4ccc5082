//! Work units: the pieces a job is cut into so that many workers, on many machines, can share one
//! job (`migrations/*/0003_job_units.sql`).
//!
//! - **Claims**: a worker takes the oldest queued unit with one `UPDATE … WHERE id = (SELECT … FOR
//!   UPDATE SKIP LOCKED)` on PostgreSQL (concurrent claimers skip each other's rows), the same
//!   statement without the lock clause on SQLite (one process, one writer). A claim increments the
//!   unit's `attempt`, its fencing token.
//! - **Leases**: a claim lasts `lease_ms` by the database's clock (so the workers' clocks need not
//!   agree), renewed by [`heartbeat`]; [`reap`] returns units whose lease expired (their worker
//!   died) to the queue, where another worker claims them again.
//! - **Fencing**: every result is stored by one transaction that locks the job row, checks that the
//!   job still runs, marks the unit `done` only `WHERE id = .. AND attempt = .. AND status =
//!   running` and, only if that changed a row, writes the trial or grid (whose own unique
//!   constraints are the second guard). A worker that lost its lease stores nothing.
//!
//! A unit's status changes only in the single statements below, each guarded in its `WHERE` by the
//! status it leaves, so that the guard and the write are one atomic step; which of them runs, and
//! when, is decided in `crate::jobs` (`lifecycle.rs`, `worker.rs`). Statuses are bound as
//! [`UnitStatus`] parameters, never written into the SQL.
//!
//! Statements that touch both tables lock the job row first and the unit rows second; the reaper
//! and the hand-back touch them in separate statements, so that no two transactions wait on each
//! other in opposite orders.

mod store;

pub use store::*;

use super::jobs::JobStatus;
use super::{Backend, Db, DbError, Tx, notify_work, now};

/// Where a unit is in its life: queued, claimed by a worker (running), done with its result stored,
/// or cancelled (its job ended, or a search dropped it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitStatus {
    /// Waiting for a worker.
    Queued,
    /// Claimed under a lease.
    Running,
    /// Its result is stored.
    Done,
    /// Never run again.
    Cancelled,
}

super::stored_names!(UnitStatus {
    Queued => "queued",
    Running => "running",
    Done => "done",
    Cancelled => "cancelled",
});

/// What a unit computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitKind {
    /// A range of a region's lattice points.
    Points,
    /// A region put together from its ranges, checked against R_a and stored.
    Finish,
    /// A whole region in one unit (adaptive evaluation, which refines sequentially).
    Region,
    /// One trial of a search.
    Trial,
    /// The whole R_g of a tied feasible strategy (a search's tie-break).
    Robustness,
    /// The whole R_g of a finished search's optimum, when no tie-break measured it: computed once,
    /// as the job's last unit, for `GET …/optimum` and `…/strategy-plot`.
    Optimum,
    /// A whole calibration (its profile is sequential: each refinement depends on the last).
    Calibration,
    /// The time-step certificate of a search's optimum (its R_g and R_a coverage), stored on the unit
    /// until the search's planner completes the job with it.
    Certify,
    /// One (hand, part) search of a design, up to a time limit, its answer stored on the unit.
    PartSearch,
    /// The whole R_g of a tied strategy of one (hand, part) of a design (its tie-break).
    PartRobustness,
    /// The whole R_g of the optimum of one part for a finished design's best hand, stored as a grid
    /// (its strategy column the part) for the part's Fig. 17: the design's last units.
    PartOptimum,
}

super::stored_names!(UnitKind {
    Points => "points",
    Finish => "finish",
    Region => "region",
    Trial => "trial",
    Robustness => "robustness",
    Optimum => "optimum",
    Calibration => "calibration",
    Certify => "certify",
    PartSearch => "part_search",
    PartRobustness => "part_robustness",
    PartOptimum => "part_optimum",
});

/// A claimed unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unit {
    /// Its id.
    pub id: String,
    /// Its job.
    pub job_id: String,
    /// What it computes.
    pub kind: UnitKind,
    /// The range's number, or the strategy.
    pub seq: i64,
    /// What to compute (JSON).
    pub payload: String,
    /// The claim's fencing token.
    pub attempt: i64,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for Unit {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(Unit {
            id: r.try_get("id")?,
            job_id: r.try_get("job_id")?,
            kind: super::jobs::decode(r, "kind")?,
            seq: r.try_get("seq")?,
            payload: r.try_get("payload")?,
            attempt: r.try_get("attempt")?,
        })
    }
}

/// A unit to create.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NewUnit {
    /// What it computes.
    pub kind: UnitKind,
    /// The range's number, or the strategy.
    pub seq: i64,
    /// What to compute (JSON).
    pub payload: String,
}

const COLUMNS: &str = "id, job_id, kind, seq, payload, attempt";

/// The database's clock in milliseconds since the epoch, as SQL: leases are set and judged by this
/// one clock, whatever the workers' machines' clocks say.
fn clock_ms(backend: Backend) -> &'static str {
    match backend {
        Backend::Postgres => "CAST(EXTRACT(EPOCH FROM clock_timestamp()) * 1000 AS BIGINT)",
        Backend::Sqlite => "CAST((julianday('now') - 2440587.5) * 86400000.0 AS INTEGER)",
    }
}

/// Claims a queued unit for `owner` for `lease_ms`: of the job with the fewest units running, then of
/// the kind with the fewest running, then the oldest. Jobs of different users and kinds interleave
/// (ten calibrations queued ahead of a region no longer make it wait for all of them), and one job
/// still gets every worker when it is alone.
pub async fn claim(db: &Db, owner: &str, lease_ms: i64) -> Result<Option<Unit>, DbError> {
    let lock = match db.backend() {
        Backend::Postgres => "FOR UPDATE SKIP LOCKED",
        Backend::Sqlite => "",
    };
    let clock = clock_ms(db.backend());
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "UPDATE job_units SET status = $4, lease_owner = $1, lease_expires = {clock} + $2, \
             attempt = attempt + 1, interrupt = 0, updated_at = $3 \
         WHERE id = (SELECT q.id FROM job_units q WHERE q.status = $5 \
             ORDER BY (SELECT COUNT(*) FROM job_units r WHERE r.job_id = q.job_id AND r.status = $4), \
                 (SELECT COUNT(*) FROM job_units r WHERE r.kind = q.kind AND r.status = $4), \
                 q.created_at, q.job_id, q.seq LIMIT 1 {lock}) \
             AND status = $5 \
         RETURNING {COLUMNS}"
    )))
    .bind(owner)
    .bind(lease_ms)
    .bind(now())
    .bind(UnitStatus::Running)
    .bind(UnitStatus::Queued)
    .fetch_optional(db.pool())
    .await
}

/// Queues units of a job (inside the transaction that holds the job's lock).
pub async fn insert_queued(tx: &mut Tx, job_id: &str, units: &[NewUnit]) -> Result<(), DbError> {
    let t = now();
    for u in units {
        sqlx::query(
            "INSERT INTO job_units (id, job_id, kind, seq, payload, status, created_at, updated_at) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $7) ON CONFLICT (job_id, kind, seq) DO NOTHING",
        )
        .bind(uuid::Uuid::new_v4().to_string())
        .bind(job_id)
        .bind(u.kind)
        .bind(u.seq)
        .bind(&u.payload)
        .bind(UnitStatus::Queued)
        .bind(&t)
        .execute(&mut **tx)
        .await?;
    }
    Ok(())
}

/// Creates a unit already claimed by `owner` (a search's next question, asked under the job's lock),
/// or claims again a cancelled one of the same kind and number, or a done trial (its answer, asked in
/// another R_a point order, does not decide the trial the search asks now). `None` if such a unit is
/// still open, or a done unit of another kind.
pub async fn insert_claimed(
    tx: &mut Tx,
    backend: Backend,
    job_id: &str,
    unit: &NewUnit,
    owner: &str,
    lease_ms: i64,
) -> Result<Option<Unit>, DbError> {
    if unit.kind == UnitKind::Trial {
        // A done trial asked again (in another R_a point order) is no longer a speculative answer.
        uncount_speculative(tx, job_id, unit.seq).await?;
    }
    let t = now();
    let clock = clock_ms(backend);
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "INSERT INTO job_units (id, job_id, kind, seq, payload, status, attempt, lease_owner, lease_expires, \
             created_at, updated_at) \
         VALUES ($1, $2, $3, $4, $5, $9, 1, $6, {clock} + $7, $8, $8) \
         ON CONFLICT (job_id, kind, seq) DO UPDATE SET status = $9, attempt = job_units.attempt + 1, \
             payload = excluded.payload, lease_owner = excluded.lease_owner, \
             lease_expires = excluded.lease_expires, interrupt = 0, updated_at = excluded.updated_at \
             WHERE job_units.status = $10 OR (job_units.status = $11 AND job_units.kind = $12) \
         RETURNING {COLUMNS}"
    )))
    .bind(uuid::Uuid::new_v4().to_string())
    .bind(job_id)
    .bind(unit.kind)
    .bind(unit.seq)
    .bind(&unit.payload)
    .bind(owner)
    .bind(lease_ms)
    .bind(&t)
    .bind(UnitStatus::Running)
    .bind(UnitStatus::Cancelled)
    .bind(UnitStatus::Done)
    .bind(UnitKind::Trial)
    .fetch_optional(&mut **tx)
    .await
}

/// What a heartbeat learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signals {
    /// The unit should stop and be dropped (its search switched to bench trials).
    pub interrupt: bool,
    /// Its job was cancelled, or ended without it.
    pub cancel: bool,
}

/// Extends the lease of a claim. `None` when the claim no longer holds the unit (it expired and was
/// taken over, or the unit was cancelled).
pub async fn heartbeat(db: &Db, unit: &Unit, lease_ms: i64) -> Result<Option<Signals>, DbError> {
    let interrupt: Option<i64> = sqlx::query_scalar(sqlx::AssertSqlSafe(format!(
        "UPDATE job_units SET lease_expires = {} + $1 WHERE id = $2 AND attempt = $3 AND status = $4 \
         RETURNING interrupt",
        clock_ms(db.backend())
    )))
    .bind(lease_ms)
    .bind(&unit.id)
    .bind(unit.attempt)
    .bind(UnitStatus::Running)
    .fetch_optional(db.pool())
    .await?;
    let Some(interrupt) = interrupt else { return Ok(None) };
    let job: Option<(JobStatus, i64)> = sqlx::query_as("SELECT status, cancel_requested FROM jobs WHERE id = $1")
        .bind(&unit.job_id)
        .fetch_optional(db.pool())
        .await?;
    let cancel = job.is_none_or(|(status, cancel_requested)| status != JobStatus::Running || cancel_requested != 0);
    Ok(Some(Signals { interrupt: interrupt != 0, cancel }))
}

/// Drops a claimed unit that stopped for a cancellation or an interruption: it is not run again
/// (a search asks its question anew). Returns whether the claim still held it.
pub async fn abandon(db: &Db, unit: &Unit) -> Result<bool, DbError> {
    let mut tx = db.begin().await?;
    let released = release(&mut tx, unit, UnitStatus::Cancelled).await?;
    if released {
        notify_work(&mut tx, db.backend()).await?;
    }
    tx.commit().await?;
    Ok(released)
}

/// Ends a claim in `tx`, leaving the unit `status`; whether the claim still held it. What the
/// release means for the unit's job (another attempt, for a unit given back) is the lifecycle's.
pub async fn release(tx: &mut Tx, unit: &Unit, status: UnitStatus) -> Result<bool, DbError> {
    let r = sqlx::query(
        "UPDATE job_units SET status = $1, lease_owner = NULL, lease_expires = NULL, updated_at = $2 \
         WHERE id = $3 AND attempt = $4 AND status = $5",
    )
    .bind(status)
    .bind(now())
    .bind(&unit.id)
    .bind(unit.attempt)
    .bind(UnitStatus::Running)
    .execute(&mut **tx)
    .await?;
    Ok(r.rows_affected() > 0)
}

/// How many times a unit may be taken back from a worker that died running it before its job is
/// failed: a unit that kills its process (asks for more memory than there is, say) would otherwise
/// be retried forever, taking the process down again after each restart. A few, so that operators
/// restarting or killing a server mid-unit never fail a healthy job.
pub const MAX_UNIT_CRASHES: i64 = 5;

/// The queued units taken back from [`MAX_UNIT_CRASHES`] dead workers: `(job, kind, seq, crashes)`.
pub async fn poisoned(db: &Db) -> Result<Vec<(String, UnitKind, i64, i64)>, DbError> {
    sqlx::query_as(
        "SELECT job_id, kind, seq, crashes FROM job_units WHERE status = $1 AND crashes >= $2 ORDER BY job_id",
    )
    .bind(UnitStatus::Queued)
    .bind(MAX_UNIT_CRASHES)
    .fetch_all(db.pool())
    .await
}

/// Returns every unit whose lease expired to the queue, counting a crash of each; returns the job of
/// each unit, sorted (what that means for the jobs is the lifecycle's).
pub async fn reap(db: &Db) -> Result<Vec<String>, DbError> {
    let mut jobs: Vec<String> = sqlx::query_scalar(sqlx::AssertSqlSafe(format!(
        "UPDATE job_units SET status = $2, lease_owner = NULL, lease_expires = NULL, crashes = crashes + 1, \
             updated_at = $1 \
         WHERE status = $3 AND lease_expires < {} RETURNING job_id",
        clock_ms(db.backend())
    )))
    .bind(now())
    .bind(UnitStatus::Queued)
    .bind(UnitStatus::Running)
    .fetch_all(db.pool())
    .await?;
    jobs.sort();
    Ok(jobs)
}

/// Returns every running unit to the queue, each counting a crash: at the start of the one process
/// of an embedded database, whatever a killed run left running is orphaned. Returns how many.
pub async fn requeue_all(db: &Db) -> Result<u64, DbError> {
    let r = sqlx::query(
        "UPDATE job_units SET status = $2, lease_owner = NULL, lease_expires = NULL, crashes = crashes + 1, \
             updated_at = $1 \
         WHERE status = $3",
    )
    .bind(now())
    .bind(UnitStatus::Queued)
    .bind(UnitStatus::Running)
    .execute(db.pool())
    .await?;
    Ok(r.rows_affected())
}

/// The open (queued or running) units of a job: `(kind, seq)`.
pub async fn open(tx: &mut Tx, job_id: &str) -> Result<Vec<(UnitKind, i64)>, DbError> {
    sqlx::query_as("SELECT kind, seq FROM job_units WHERE job_id = $1 AND status IN ($2, $3)")
        .bind(job_id)
        .bind(UnitStatus::Queued)
        .bind(UnitStatus::Running)
        .fetch_all(&mut **tx)
        .await
}

/// The open (queued or running) units of a job with what they compute: `(kind, seq, payload)`.
pub async fn open_payloads(tx: &mut Tx, job_id: &str) -> Result<Vec<(UnitKind, i64, String)>, DbError> {
    sqlx::query_as("SELECT kind, seq, payload FROM job_units WHERE job_id = $1 AND status IN ($2, $3) ORDER BY seq")
        .bind(job_id)
        .bind(UnitStatus::Queued)
        .bind(UnitStatus::Running)
        .fetch_all(&mut **tx)
        .await
}

/// The done units of a job with their answers, in the order they were asked: `(kind, seq, payload,
/// answer)` (inside the transaction that holds the job's lock).
pub async fn answered(tx: &mut Tx, job_id: &str) -> Result<Vec<(UnitKind, i64, String, String)>, DbError> {
    let rows: Vec<(UnitKind, i64, String, Option<String>)> = sqlx::query_as(
        "SELECT kind, seq, payload, result FROM job_units WHERE job_id = $1 AND status = $2 ORDER BY seq",
    )
    .bind(job_id)
    .bind(UnitStatus::Done)
    .fetch_all(&mut **tx)
    .await?;
    Ok(rows.into_iter().map(|(kind, seq, payload, result)| (kind, seq, payload, result.unwrap_or_default())).collect())
}

/// How many units a job has, in any state.
pub async fn count(tx: &mut Tx, job_id: &str) -> Result<i64, DbError> {
    sqlx::query_scalar("SELECT COUNT(*) FROM job_units WHERE job_id = $1").bind(job_id).fetch_one(&mut **tx).await
}

/// Cancels a job's open units (the job ended, or was cancelled): queued ones are never claimed,
/// running ones stop at their next heartbeat and store nothing.
pub async fn cancel_open(tx: &mut Tx, job_id: &str) -> Result<(), DbError> {
    sqlx::query("UPDATE job_units SET status = $3, updated_at = $1 WHERE job_id = $2 AND status IN ($4, $5)")
        .bind(now())
        .bind(job_id)
        .bind(UnitStatus::Cancelled)
        .bind(UnitStatus::Queued)
        .bind(UnitStatus::Running)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Asks a search's trial units to stop and be dropped (it switched to bench trials): queued ones at
/// once, running ones at their next heartbeat.
pub async fn interrupt_trials(db: &Db, job_id: &str) -> Result<(), DbError> {
    let mut tx = db.begin().await?;
    sqlx::query("UPDATE job_units SET status = $3, updated_at = $1 WHERE job_id = $2 AND kind = $4 AND status = $5")
        .bind(now())
        .bind(job_id)
        .bind(UnitStatus::Cancelled)
        .bind(UnitKind::Trial)
        .bind(UnitStatus::Queued)
        .execute(&mut *tx)
        .await?;
    sqlx::query("UPDATE job_units SET interrupt = 1 WHERE job_id = $1 AND kind = $2 AND status = $3")
        .bind(job_id)
        .bind(UnitKind::Trial)
        .bind(UnitStatus::Running)
        .execute(&mut *tx)
        .await?;
    notify_work(&mut tx, db.backend()).await?;
    tx.commit().await
}

/// The results of a job's done units of a kind, by number.
pub async fn results(db: &Db, job_id: &str, kind: UnitKind) -> Result<Vec<(i64, String)>, DbError> {
    let rows: Vec<(i64, Option<String>)> = sqlx::query_as(
        "SELECT seq, result FROM job_units WHERE job_id = $1 AND kind = $2 AND status = $3 ORDER BY seq",
    )
    .bind(job_id)
    .bind(kind)
    .bind(UnitStatus::Done)
    .fetch_all(db.pool())
    .await?;
    Ok(rows.into_iter().map(|(seq, result)| (seq, result.unwrap_or_default())).collect())
}

/// Asks the workers running a search's trials to stop after their current batch and drop them (it
/// switched to bench trials: the next question becomes a proposal); the trials stored stay.
pub async fn request_interrupt(db: &Db, id: &str) -> Result<(), DbError> {
    interrupt_trials(db, id).await
}
