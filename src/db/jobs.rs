//! The job queue: region and search jobs, their leases, progress and results.

use super::{Backend, Db, DbError, Page, now, now_ms};
use sqlx::Row;

/// A job's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// An R_g region.
    Region,
    /// A strategy search.
    Search,
}

impl JobKind {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Region => "region",
            JobKind::Search => "search",
        }
    }

    fn parse(s: &str) -> JobKind {
        if s == "search" { JobKind::Search } else { JobKind::Region }
    }
}

/// A stored job.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Its id.
    pub id: String,
    /// Region or search.
    pub kind: JobKind,
    /// A name for people.
    pub name: String,
    /// `queued`, `running`, `completed`, `failed` or `cancelled`.
    pub status: String,
    /// The validated specification document (JSON).
    pub spec: String,
    /// `simulation` or `bench`.
    pub oracle: String,
    /// Created (RFC 3339).
    pub created_at: String,
    /// Last changed.
    pub updated_at: String,
    /// First claimed.
    pub started_at: Option<String>,
    /// Ended.
    pub finished_at: Option<String>,
    /// How many times it was claimed.
    pub attempts: i64,
    /// Whether a cancellation was asked for.
    pub cancel_requested: bool,
    /// A search's proposal waiting for bench outcomes (JSON).
    pub awaiting: Option<String>,
    /// Units done (trials or lattice points).
    pub progress_done: i64,
    /// Units in all.
    pub progress_total: i64,
    /// Grasp simulations run.
    pub simulations: i64,
    /// The best strategy so far (JSON).
    pub best: Option<String>,
    /// The result document (JSON), once completed.
    pub result: Option<String>,
    /// Why it failed.
    pub error: Option<String>,
}

const COLUMNS: &str = "id, kind, name, status, spec, oracle, created_at, updated_at, started_at, finished_at, \
    attempts, cancel_requested, awaiting, progress_done, progress_total, simulations, best, result, error";

fn from_row(r: &sqlx::any::AnyRow) -> Job {
    Job {
        id: r.get("id"),
        kind: JobKind::parse(&r.get::<String, _>("kind")),
        name: r.get("name"),
        status: r.get("status"),
        spec: r.get("spec"),
        oracle: r.get("oracle"),
        created_at: r.get("created_at"),
        updated_at: r.get("updated_at"),
        started_at: r.get("started_at"),
        finished_at: r.get("finished_at"),
        attempts: r.get("attempts"),
        cancel_requested: r.get::<i64, _>("cancel_requested") != 0,
        awaiting: r.get("awaiting"),
        progress_done: r.get("progress_done"),
        progress_total: r.get("progress_total"),
        simulations: r.get("simulations"),
        best: r.get("best"),
        result: r.get("result"),
        error: r.get("error"),
    }
}

/// A job to enqueue.
#[derive(Debug, Clone)]
pub struct NewJob<'a> {
    /// Its id.
    pub id: &'a str,
    /// Its kind.
    pub kind: JobKind,
    /// Its name.
    pub name: &'a str,
    /// The validated specification (JSON).
    pub spec: &'a str,
    /// `simulation` or `bench`.
    pub oracle: &'a str,
    /// Units in all, for progress.
    pub total: i64,
    /// An idempotency key: the same key makes one job.
    pub idempotency_key: Option<&'a str>,
}

/// Stores a queued job, or returns the id of the job already stored under the same idempotency key.
pub async fn insert(db: &Db, j: &NewJob<'_>) -> Result<String, DbError> {
    let t = now();
    let inserted = sqlx::query(
        "INSERT INTO jobs (id, kind, name, status, spec, oracle, created_at, updated_at, progress_total, idempotency_key) \
         VALUES ($1, $2, $3, 'queued', $4, $5, $6, $6, $7, $8) ON CONFLICT (idempotency_key) DO NOTHING RETURNING id",
    )
    .bind(j.id)
    .bind(j.kind.as_str())
    .bind(j.name)
    .bind(j.spec)
    .bind(j.oracle)
    .bind(&t)
    .bind(j.total)
    .bind(j.idempotency_key)
    .fetch_optional(db.pool())
    .await?;
    match inserted {
        Some(row) => Ok(row.get("id")),
        None => {
            let existing: String = sqlx::query_scalar("SELECT id FROM jobs WHERE idempotency_key = $1")
                .bind(j.idempotency_key)
                .fetch_one(db.pool())
                .await?;
            Ok(existing)
        }
    }
}

/// One job of a kind.
pub async fn get(db: &Db, kind: JobKind, id: &str) -> Result<Option<Job>, DbError> {
    let row = sqlx::query(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM jobs WHERE id = $1 AND kind = $2")))
        .bind(id)
        .bind(kind.as_str())
        .fetch_optional(db.pool())
        .await?;
    Ok(row.as_ref().map(from_row))
}

/// Jobs of a kind, with the given status (if any), newest first, and how many match.
pub async fn list(db: &Db, kind: JobKind, status: Option<&str>, page: Page) -> Result<(Vec<Job>, i64), DbError> {
    let status = status.unwrap_or("%");
    let rows = sqlx::query(sqlx::AssertSqlSafe(format!(
        "SELECT {COLUMNS} FROM jobs WHERE kind = $1 AND status LIKE $2 ORDER BY created_at DESC, id LIMIT $3 OFFSET $4"
    )))
    .bind(kind.as_str())
    .bind(status)
    .bind(page.limit)
    .bind(page.offset)
    .fetch_all(db.pool())
    .await?;
    let total: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM jobs WHERE kind = $1 AND status LIKE $2")
        .bind(kind.as_str())
        .bind(status)
        .fetch_one(db.pool())
        .await?;
    Ok((rows.iter().map(from_row).collect(), total))
}

/// Claims the oldest claimable job for `owner` for `lease_ms`: a queued job, or a running one whose
/// lease has expired (its worker died), that is neither cancelled nor waiting for bench outcomes.
/// On PostgreSQL concurrent claimers skip each other's locked rows.
pub async fn claim(db: &Db, owner: &str, lease_ms: i64) -> Result<Option<Job>, DbError> {
    let lock = match db.backend() {
        Backend::Postgres => "FOR UPDATE SKIP LOCKED",
        Backend::Sqlite => "",
    };
    let now_ms = now_ms();
    let row = sqlx::query(sqlx::AssertSqlSafe(format!(
        "UPDATE jobs SET status = 'running', lease_owner = $1, lease_expires = $2, attempts = attempts + 1, \
             interrupt = 0, started_at = COALESCE(started_at, $3), updated_at = $3 \
         WHERE id = (SELECT id FROM jobs WHERE awaiting IS NULL AND cancel_requested = 0 \
             AND (status = 'queued' OR (status = 'running' AND lease_expires < $4)) \
             ORDER BY created_at, id LIMIT 1 {lock}) \
         RETURNING {COLUMNS}"
    )))
    .bind(owner)
    .bind(now_ms + lease_ms)
    .bind(now())
    .bind(now_ms)
    .fetch_optional(db.pool())
    .await?;
    Ok(row.as_ref().map(from_row))
}

/// Extends `owner`'s lease on a job. Returns whether the owner still holds it, and whether a
/// cancellation or an interruption was asked for.
pub async fn heartbeat(db: &Db, id: &str, owner: &str, lease_ms: i64) -> Result<Option<(bool, bool)>, DbError> {
    let row = sqlx::query(
        "UPDATE jobs SET lease_expires = $1 WHERE id = $2 AND lease_owner = $3 AND status = 'running' \
         RETURNING cancel_requested, interrupt",
    )
    .bind(now_ms() + lease_ms)
    .bind(id)
    .bind(owner)
    .fetch_optional(db.pool())
    .await?;
    Ok(row.map(|r| (r.get::<i64, _>("cancel_requested") != 0, r.get::<i64, _>("interrupt") != 0)))
}

/// Progress of a running job, written only while `owner` holds it.
pub async fn progress(
    db: &Db,
    id: &str,
    owner: &str,
    done: i64,
    total: i64,
    simulations: i64,
    best: Option<&str>,
) -> Result<(), DbError> {
    sqlx::query(
        "UPDATE jobs SET progress_done = $1, progress_total = $2, simulations = $3, best = COALESCE($4, best), \
         updated_at = $5 WHERE id = $6 AND lease_owner = $7",
    )
    .bind(done)
    .bind(total)
    .bind(simulations)
    .bind(best)
    .bind(now())
    .bind(id)
    .bind(owner)
    .execute(db.pool())
    .await?;
    Ok(())
}

/// Ends a job held by `owner` as `completed` (with its result), `failed` (with an error) or
/// `cancelled`. Returns whether the owner still held it.
pub async fn finish(
    db: &Db,
    id: &str,
    owner: &str,
    status: &str,
    result: Option<&str>,
    error: Option<&str>,
) -> Result<bool, DbError> {
    let t = now();
    let r = sqlx::query(
        "UPDATE jobs SET status = $1, result = $2, error = $3, finished_at = $4, updated_at = $4, \
         lease_owner = NULL, lease_expires = NULL WHERE id = $5 AND lease_owner = $6",
    )
    .bind(status)
    .bind(result)
    .bind(error)
    .bind(&t)
    .bind(id)
    .bind(owner)
    .execute(db.pool())
    .await?;
    Ok(r.rows_affected() > 0)
}

/// Gives a job back to the queue (interrupted, or waiting for bench outcomes with `awaiting` set).
pub async fn release(db: &Db, id: &str, owner: &str, awaiting: Option<&str>) -> Result<bool, DbError> {
    let status = if awaiting.is_some() { "running" } else { "queued" };
    let r = sqlx::query(
        "UPDATE jobs SET status = $1, awaiting = $2, lease_owner = NULL, lease_expires = NULL, interrupt = 0, \
         updated_at = $3 WHERE id = $4 AND lease_owner = $5",
    )
    .bind(status)
    .bind(awaiting)
    .bind(now())
    .bind(id)
    .bind(owner)
    .execute(db.pool())
    .await?;
    Ok(r.rows_affected() > 0)
}

/// Asks for a job's cancellation: a queued (or bench-waiting) job is cancelled at once, a running one
/// when its worker sees the flag. Returns the status after the request, or `None` for no such job.
pub async fn request_cancel(db: &Db, kind: JobKind, id: &str) -> Result<Option<String>, DbError> {
    let t = now();
    sqlx::query(
        "UPDATE jobs SET status = 'cancelled', cancel_requested = 1, awaiting = NULL, finished_at = $1, updated_at = $1 \
         WHERE id = $2 AND kind = $3 AND (status = 'queued' OR (status = 'running' AND lease_owner IS NULL))",
    )
    .bind(&t)
    .bind(id)
    .bind(kind.as_str())
    .execute(db.pool())
    .await?;
    sqlx::query(
        "UPDATE jobs SET cancel_requested = 1, updated_at = $1 WHERE id = $2 AND kind = $3 AND status = 'running'",
    )
    .bind(&t)
    .bind(id)
    .bind(kind.as_str())
    .execute(db.pool())
    .await?;
    let status: Option<String> = sqlx::query_scalar("SELECT status FROM jobs WHERE id = $1 AND kind = $2")
        .bind(id)
        .bind(kind.as_str())
        .fetch_optional(db.pool())
        .await?;
    Ok(status)
}

/// Asks the worker running a job to stop and queue it again (it resumes from its stored trials).
pub async fn request_interrupt(db: &Db, id: &str) -> Result<(), DbError> {
    sqlx::query("UPDATE jobs SET interrupt = 1 WHERE id = $1 AND status = 'running' AND lease_owner IS NOT NULL")
        .bind(id)
        .execute(db.pool())
        .await?;
    Ok(())
}

/// Sets a search's oracle and, if it was waiting for bench outcomes, queues it again.
pub async fn set_oracle(db: &Db, id: &str, oracle: &str) -> Result<(), DbError> {
    let t = now();
    sqlx::query("UPDATE jobs SET oracle = $1, updated_at = $2 WHERE id = $3")
        .bind(oracle)
        .bind(&t)
        .bind(id)
        .execute(db.pool())
        .await?;
    sqlx::query(
        "UPDATE jobs SET awaiting = NULL, status = 'queued', updated_at = $1 \
         WHERE id = $2 AND awaiting IS NOT NULL AND $3 = 'simulation'",
    )
    .bind(&t)
    .bind(id)
    .bind(oracle)
    .execute(db.pool())
    .await?;
    Ok(())
}

/// Clears a search's bench proposal once its outcomes are stored, and queues it again.
pub async fn resume_after_bench(db: &Db, id: &str) -> Result<(), DbError> {
    sqlx::query(
        "UPDATE jobs SET awaiting = NULL, status = 'queued', updated_at = $1 WHERE id = $2 AND awaiting IS NOT NULL",
    )
    .bind(now())
    .bind(id)
    .execute(db.pool())
    .await?;
    Ok(())
}

/// With an embedded database no other process can be running its jobs: at start-up every job left
/// `running` by a killed server is queued again at once (rather than after its lease expires).
pub async fn requeue_orphans(db: &Db) -> Result<u64, DbError> {
    let r = sqlx::query(
        "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires = NULL, updated_at = $1 \
         WHERE status = 'running' AND awaiting IS NULL",
    )
    .bind(now())
    .execute(db.pool())
    .await?;
    Ok(r.rows_affected())
}

/// Jobs by status, for metrics.
pub async fn counts(db: &Db) -> Result<Vec<(String, String, i64)>, DbError> {
    let rows =
        sqlx::query("SELECT kind, status, COUNT(*) AS n FROM jobs GROUP BY kind, status").fetch_all(db.pool()).await?;
    Ok(rows.iter().map(|r| (r.get("kind"), r.get("status"), r.get("n"))).collect())
}
