//! The job queue: region and search jobs, their status, progress and results. Workers do not hold
//! whole jobs: they claim the job's units ([`super::units`]), and lock the job's row only while they
//! plan a unit or store a result.
//!
//! These functions store and read; they decide nothing. Which status a job takes, and when, is
//! the lifecycle's (`crate::jobs::lifecycle`): the `set_…` writes (`writes.rs`) take the status to write
//! from it, on a row it has locked ([`lock`]), and bind it as a parameter.

use super::{Arg, Backend, Db, DbError, List, Page, Tx, notify_work, now};
use sqlx::Row;

mod writes;

pub use writes::*;

/// A job's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// An R_g region.
    Region,
    /// A strategy search.
    Search,
    /// A calibration of the model from bench trials.
    Calibration,
    /// One hand for a family of parts.
    Design,
}

super::stored_names!(JobKind {
    Region => "region",
    Search => "search",
    Calibration => "calibration",
    Design => "design",
});

impl JobKind {
    /// Its collection in the API (`/api/regions`, …).
    pub fn collection(self) -> &'static str {
        match self {
            JobKind::Region => "regions",
            JobKind::Search => "searches",
            JobKind::Calibration => "calibrations",
            JobKind::Design => "designs",
        }
    }
}

/// Where a job is in its life (stored as its lowercase name; docs/formats/jobs.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    /// Waiting for a worker.
    Queued,
    /// Claimed by a worker (or waiting for bench outcomes).
    Running,
    /// Ended with a result.
    Completed,
    /// Ended with an error.
    Failed,
    /// Cancelled.
    Cancelled,
}

super::stored_names!(JobStatus {
    Queued => "queued",
    Running => "running",
    Completed => "completed",
    Failed => "failed",
    Cancelled => "cancelled",
});

impl JobStatus {
    /// Whether the job still has work to do (queued or running).
    pub fn is_active(self) -> bool {
        matches!(self, JobStatus::Queued | JobStatus::Running)
    }
}

/// Who answers a search's trials: the simulator, or people at a bench (stored as its lowercase name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Oracle {
    /// Simulated trials.
    Simulation,
    /// Outcomes told by people at a bench.
    Bench,
}

super::stored_names!(Oracle { Simulation => "simulation", Bench => "bench" });

impl From<Oracle> for grasplab_search::search::Oracle {
    fn from(o: Oracle) -> Self {
        match o {
            Oracle::Simulation => grasplab_search::search::Oracle::Simulation,
            Oracle::Bench => grasplab_search::search::Oracle::Bench,
        }
    }
}

/// The value a stored name in `column` names ([`super::stored_names`]); a name that names nothing
/// (the database holds a row this build did not write) is a decode error saying which.
pub(super) fn stored_name<T: TryFrom<String, Error = String>>(column: &str, text: String) -> Result<T, DbError> {
    T::try_from(text).map_err(|e| sqlx::Error::ColumnDecode { index: column.to_string(), source: e.into() })
}

/// Reads a stored enum column.
pub(super) fn decode<T: TryFrom<String, Error = String>>(r: &sqlx::any::AnyRow, column: &str) -> Result<T, DbError> {
    stored_name(column, r.try_get(column)?)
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
    /// Where it is in its life.
    pub status: JobStatus,
    /// The validated specification document (JSON).
    pub spec: String,
    /// Who answers its trials.
    pub oracle: Oracle,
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
    /// The best strategy so far.
    pub best: Option<serde_json::Value>,
    /// The result document, once completed (in a list, its summary).
    pub result: Option<serde_json::Value>,
    /// Why it failed.
    pub error: Option<String>,
    /// A search's speculative trials: done trial units whose answer never became a trial.
    pub speculative_trials: i64,
    /// Their grasp simulations.
    pub speculative_simulations: i64,
    /// How long the stored texts of its spec and result are (bytes): what writing a document made
    /// of the job costs (a large one is written off the async runtime).
    pub stored_bytes: usize,
}

const COLUMNS: &str = "id, kind, name, status, spec, oracle, created_at, updated_at, started_at, finished_at, \
    attempts, cancel_requested, awaiting, progress_done, progress_total, simulations, best, result, error, \
    speculative_trials, speculative_simulations";

/// The columns of a listed job: its `result` is the result's summary where one is stored (see
/// `crate::jobs::summary`), so that a list never reads whole results.
const LIST_COLUMNS: &str = "id, kind, name, status, spec, oracle, created_at, updated_at, started_at, finished_at, \
    attempts, cancel_requested, awaiting, progress_done, progress_total, simulations, best, \
    COALESCE(summary, result) AS result, error, speculative_trials, speculative_simulations";

/// The columns the workers read of a job they may plan: its result and best are never decoded
/// there, so that one corrupt document fails its own job's reads, never every worker's look for
/// work (a planner fails the one job whose spec it cannot read).
const PLAN_COLUMNS: &str = "id, kind, name, status, spec, oracle, created_at, updated_at, started_at, finished_at, \
    attempts, cancel_requested, awaiting, progress_done, progress_total, simulations, NULL AS best, NULL AS result, \
    error, speculative_trials, speculative_simulations";

/// The JSON document stored in `column` of job `id`: text that is not JSON is a decode error naming
/// the job and the column, so that a corrupt row read for a caller is an error, never a `null` in
/// the document made of it.
fn document(id: &str, column: &str, text: Option<&str>) -> Result<Option<serde_json::Value>, sqlx::Error> {
    text.map(|text| {
        serde_json::from_str(text).map_err(|e| sqlx::Error::ColumnDecode {
            index: column.to_string(),
            source: format!("job {id}: the stored {column} is not JSON: {e}").into(),
        })
    })
    .transpose()
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for Job {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        let id: String = r.try_get("id")?;
        let spec: String = r.try_get("spec")?;
        let result: Option<String> = r.try_get("result")?;
        let best: Option<String> = r.try_get("best")?;
        Ok(Job {
            result: document(&id, "result", result.as_deref())?,
            best: document(&id, "best", best.as_deref())?,
            stored_bytes: spec.len() + result.as_ref().map_or(0, String::len),
            kind: decode(r, "kind")?,
            name: r.try_get("name")?,
            status: decode(r, "status")?,
            id,
            spec,
            oracle: decode(r, "oracle")?,
            created_at: r.try_get("created_at")?,
            updated_at: r.try_get("updated_at")?,
            started_at: r.try_get("started_at")?,
            finished_at: r.try_get("finished_at")?,
            attempts: r.try_get("attempts")?,
            cancel_requested: r.try_get::<i64, _>("cancel_requested")? != 0,
            awaiting: r.try_get("awaiting")?,
            progress_done: r.try_get("progress_done")?,
            progress_total: r.try_get("progress_total")?,
            simulations: r.try_get("simulations")?,
            error: r.try_get("error")?,
            speculative_trials: r.try_get("speculative_trials")?,
            speculative_simulations: r.try_get("speculative_simulations")?,
        })
    }
}

impl Job {
    /// Fails, naming the job, when its stored spec is not JSON: a corrupt row read for a caller
    /// ([`get`], [`list`]) is an error, as its result and best are when they do not decode. The spec
    /// stays the validated text (the workers parse that text once per process, and an idempotent
    /// request is compared with it), so it is checked here rather than decoded with the row; the
    /// workers' reads of it stay lenient: a planner fails the one job whose spec it cannot read.
    fn check_spec(&self) -> Result<(), sqlx::Error> {
        if let Err(e) = serde_json::from_str::<serde::de::IgnoredAny>(&self.spec) {
            return Err(sqlx::Error::ColumnDecode {
                index: "spec".to_string(),
                source: format!("job {}: the stored spec is not JSON: {e}", self.id).into(),
            });
        }
        Ok(())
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
    pub oracle: Oracle,
    /// Units in all, for progress.
    pub total: i64,
    /// An idempotency key: the same key makes one job.
    pub idempotency_key: Option<&'a str>,
}

/// What [`insert`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Inserted {
    /// The job was stored under this id.
    New(String),
    /// A job was already stored under the idempotency key, from the same request (kind, name,
    /// oracle and validated spec): this is its id.
    Existing(String),
    /// A job was already stored under the idempotency key from a different request: its id.
    Conflict(String),
}

/// Stores a queued job, or finds the job already stored under the same idempotency key.
pub async fn insert(db: &Db, j: &NewJob<'_>) -> Result<Inserted, DbError> {
    let t = now();
    let inserted = sqlx::query(
        "INSERT INTO jobs (id, kind, name, status, spec, oracle, created_at, updated_at, progress_total, idempotency_key) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $7, $8, $9) ON CONFLICT (idempotency_key) DO NOTHING RETURNING id",
    )
    .bind(j.id)
    .bind(j.kind)
    .bind(j.name)
    .bind(JobStatus::Queued)
    .bind(j.spec)
    .bind(j.oracle)
    .bind(&t)
    .bind(j.total)
    .bind(j.idempotency_key)
    .fetch_optional(db.pool())
    .await?;
    match inserted {
        Some(row) => {
            wake(db).await?;
            Ok(Inserted::New(row.try_get("id")?))
        }
        None => {
            let (id, name, spec, oracle): (String, String, String, String) =
                sqlx::query_as("SELECT id, name, spec, oracle FROM jobs WHERE idempotency_key = $1")
                    .bind(j.idempotency_key)
                    .fetch_one(db.pool())
                    .await?;
            // The stored spec is the validated document, written the one way `json::to_string` writes it.
            let same = name == j.name && spec == j.spec && oracle == j.oracle.as_str();
            Ok(if same { Inserted::Existing(id) } else { Inserted::Conflict(id) })
        }
    }
}

/// One job of a kind.
pub async fn get(db: &Db, kind: JobKind, id: &str) -> Result<Option<Job>, DbError> {
    let job: Option<Job> =
        sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM jobs WHERE id = $1 AND kind = $2")))
            .bind(id)
            .bind(kind.as_str())
            .fetch_optional(db.pool())
            .await?;
    if let Some(j) = &job {
        j.check_spec()?;
    }
    Ok(job)
}

/// Jobs of a kind, with the given status (if any) and a name containing `name` (if given), newest
/// first, and how many match.
pub async fn list(
    db: &Db,
    kind: JobKind,
    status: Option<&str>,
    name: Option<&str>,
    page: Page,
) -> Result<(Vec<Job>, i64), DbError> {
    let name = super::contains_pattern(name.unwrap_or(""));
    let list = List {
        columns: LIST_COLUMNS,
        table: "jobs",
        filter: format!("kind = $1 AND status LIKE $2 AND {}", db.backend().name_contains(3)),
        order: "created_at DESC, id",
    };
    let args = [Arg::Text(kind.as_str()), Arg::Text(status.unwrap_or("%")), Arg::Text(&name)];
    let (jobs, total): (Vec<Job>, i64) = list.page(db, &args, page).await?;
    for j in &jobs {
        j.check_spec()?;
    }
    Ok((jobs, total))
}

/// Deletes a job with its units, trials and grids (the schema's cascades), inside the transaction
/// that holds its row lock (`crate::jobs::lifecycle::delete` decides whether it may go).
pub async fn remove(tx: &mut Tx, id: &str) -> Result<(), DbError> {
    sqlx::query("DELETE FROM jobs WHERE id = $1").bind(id).execute(&mut **tx).await?;
    Ok(())
}

/// What a worker needs of a job it has locked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Locked {
    /// Its kind.
    pub kind: JobKind,
    /// Its status.
    pub status: JobStatus,
    /// Whether a cancellation was asked for.
    pub cancel_requested: bool,
    /// Whether it waits for bench outcomes.
    pub awaiting: bool,
    /// Who answers its trials.
    pub oracle: Oracle,
}

/// Locks a job's row until the transaction ends: `SELECT … FOR UPDATE` on PostgreSQL; on SQLite a
/// write to the row, which takes the database's single write lock. Planning a search's next
/// question and storing a result both hold it, so that no two workers propose the same strategy and
/// trial numbers never collide.
pub async fn lock(tx: &mut Tx, backend: Backend, id: &str) -> Result<Option<Locked>, DbError> {
    let sql = match backend {
        Backend::Postgres => {
            "SELECT kind, status, cancel_requested, awaiting, oracle FROM jobs WHERE id = $1 FOR UPDATE"
        }
        Backend::Sqlite => {
            "UPDATE jobs SET status = status WHERE id = $1 RETURNING kind, status, cancel_requested, awaiting, oracle"
        }
    };
    let row = sqlx::query(sql).bind(id).fetch_optional(&mut **tx).await?;
    row.map(|r| {
        Ok(Locked {
            kind: decode(&r, "kind")?,
            status: decode(&r, "status")?,
            cancel_requested: r.try_get::<i64, _>("cancel_requested")? != 0,
            awaiting: r.try_get::<Option<String>, _>("awaiting")?.is_some(),
            oracle: decode(&r, "oracle")?,
        })
    })
    .transpose()
}

impl Locked {
    /// Whether a worker may plan it: it runs (or waits to), and needs no bench outcome.
    pub fn plannable(&self) -> bool {
        !self.cancel_requested && !self.awaiting && self.status.is_active()
    }
}

/// Most jobs a worker looks at when it has nothing to claim.
const PLANNABLE_LIMIT: i64 = 32;

/// Jobs that may need a worker to plan units, of the kind with the fewest jobs running first, then
/// oldest first: searches and designs that run or wait to run (they hand out one unit per question),
/// and regions and calibrations not cut into units yet. A region queued behind ten calibrations is
/// planned by the next free worker, not after the calibrations (claiming interleaves only units
/// already queued).
pub async fn plannable(db: &Db) -> Result<Vec<Job>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {PLAN_COLUMNS} FROM jobs WHERE cancel_requested = 0 AND awaiting IS NULL \
             AND status IN ($2, $3) \
             AND (kind IN ($4, $5) OR NOT EXISTS (SELECT 1 FROM job_units u WHERE u.job_id = jobs.id)) \
         ORDER BY (SELECT COUNT(*) FROM jobs r WHERE r.kind = jobs.kind AND r.status = $3), \
             created_at, id LIMIT $1"
    )))
    .bind(PLANNABLE_LIMIT)
    .bind(JobStatus::Queued)
    .bind(JobStatus::Running)
    .bind(JobKind::Search)
    .bind(JobKind::Design)
    .fetch_all(db.pool())
    .await
}

/// Writes the summary of every completed job stored without one (before summaries were kept), one
/// job at a time, made by `summarise` from the kind and the stored result. Returns how many.
pub async fn backfill_summaries(db: &Db, summarise: impl Fn(JobKind, &str) -> Option<String>) -> Result<u64, DbError> {
    let missing: Vec<String> =
        sqlx::query_scalar("SELECT id FROM jobs WHERE status = $1 AND summary IS NULL AND result IS NOT NULL")
            .bind(JobStatus::Completed)
            .fetch_all(db.pool())
            .await?;
    let mut written = 0;
    for id in missing {
        let row: Option<(String, String)> =
            sqlx::query_as("SELECT kind, result FROM jobs WHERE id = $1").bind(&id).fetch_optional(db.pool()).await?;
        let Some((kind, result)) = row else { continue };
        let Some(summary) = summarise(stored_name("kind", kind)?, &result) else { continue };
        sqlx::query("UPDATE jobs SET summary = $1 WHERE id = $2").bind(&summary).bind(&id).execute(db.pool()).await?;
        written += 1;
    }
    Ok(written)
}

/// Wakes the idle workers of every process (a job became claimable).
async fn wake(db: &Db) -> Result<(), DbError> {
    let mut conn = db.pool().acquire().await?;
    notify_work(&mut conn, db.backend()).await
}

/// A job's status, if it is one of `kind`.
pub async fn status(db: &Db, kind: JobKind, id: &str) -> Result<Option<JobStatus>, DbError> {
    let status: Option<String> = sqlx::query_scalar("SELECT status FROM jobs WHERE id = $1 AND kind = $2")
        .bind(id)
        .bind(kind)
        .fetch_optional(db.pool())
        .await?;
    status.map(|s| stored_name("status", s)).transpose()
}

/// Jobs by kind and state, for metrics: their status, except that a search waiting for bench
/// outcomes (status `running`, with a proposal out) counts as `waiting`, not `running`: it waits for
/// people, and no worker runs it.
pub async fn counts(db: &Db) -> Result<Vec<(String, String, i64)>, DbError> {
    sqlx::query_as(
        "SELECT kind, state, COUNT(*) AS n FROM \
             (SELECT kind, CASE WHEN status = $1 AND awaiting IS NOT NULL THEN 'waiting' ELSE status END AS state \
              FROM jobs) AS j \
         GROUP BY kind, state",
    )
    .bind(JobStatus::Running)
    .fetch_all(db.pool())
    .await
}
