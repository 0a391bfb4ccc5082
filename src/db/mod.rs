//! Storage: one SQLx pool over SQLite (the embedded default) or PostgreSQL, chosen by the URL, with
//! the same schema on both (`migrations/sqlite`, `migrations/postgres`). Queries are small named
//! functions in the submodules, written in the SQL both databases share (`$n` parameters, `RETURNING`,
//! `ON CONFLICT`); the few that differ branch on [`Backend`]: row locks (`FOR UPDATE`, `SKIP LOCKED`)
//! on PostgreSQL, where many worker processes share the database, and the single writer's lock on
//! SQLite, where one process does.

pub mod grids;
pub mod jobs;
pub mod simulations;
pub mod specs;
pub mod tokens;
pub mod trials;
pub mod units;
pub mod verifications;

use sqlx::AnyPool;
use sqlx::any::AnyPoolOptions;
use std::time::Duration;

/// How long a SQLite connection waits for a lock before giving up (ms).
pub const SQLITE_BUSY_TIMEOUT_MS: u64 = 10_000;

/// The database engine behind a pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// SQLite, embedded.
    Sqlite,
    /// PostgreSQL.
    Postgres,
}

/// The connection pool and its backend.
#[derive(Debug, Clone)]
pub struct Db {
    pool: AnyPool,
    backend: Backend,
    url: String,
}

/// A transaction on the pool.
pub type Tx = sqlx::Transaction<'static, sqlx::Any>;

/// The PostgreSQL channel on which work is announced (`NOTIFY`): a job queued, a unit returned to
/// the queue or a result stored that may let a search propose its next trial.
pub const WORK_CHANNEL: &str = "grasplab_work";

/// A database error.
pub type DbError = sqlx::Error;

impl Db {
    /// Connects to `url` (`sqlite://PATH` or `postgres://…`), creating a SQLite file if needed, with WAL,
    /// a busy timeout and foreign keys on for SQLite, and applies the migrations.
    pub async fn connect(url: &str, max_connections: u32) -> Result<Db, DbError> {
        sqlx::any::install_default_drivers();
        let backend = if url.starts_with("sqlite:") { Backend::Sqlite } else { Backend::Postgres };
        let url = match backend {
            Backend::Sqlite if !url.contains("mode=") => {
                format!("{url}{}mode=rwc", if url.contains('?') { '&' } else { '?' })
            }
            _ => url.to_string(),
        };
        let pool = AnyPoolOptions::new()
            .max_connections(max_connections)
            .acquire_timeout(Duration::from_secs(30))
            .after_connect(move |conn, _| {
                Box::pin(async move {
                    if backend == Backend::Sqlite {
                        let pragmas = format!(
                            "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; \
                             PRAGMA busy_timeout = {SQLITE_BUSY_TIMEOUT_MS}; PRAGMA foreign_keys = ON;"
                        );
                        sqlx::raw_sql(sqlx::AssertSqlSafe(pragmas)).execute(&mut *conn).await?;
                    }
                    Ok(())
                })
            })
            .connect(&url)
            .await?;
        let db = Db { pool, backend, url };
        db.migrate().await?;
        Ok(db)
    }

    async fn migrate(&self) -> Result<(), DbError> {
        match self.backend {
            Backend::Sqlite => sqlx::migrate!("migrations/sqlite").run(&self.pool).await?,
            Backend::Postgres => sqlx::migrate!("migrations/postgres").run(&self.pool).await?,
        }
        Ok(())
    }

    /// The pool.
    pub fn pool(&self) -> &AnyPool {
        &self.pool
    }

    /// The backend.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The URL it was opened with (for the PostgreSQL `LISTEN` connection, which the pool cannot
    /// lend).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Starts a transaction.
    pub async fn begin(&self) -> Result<Tx, DbError> {
        self.pool.begin().await
    }

    /// Whether the database answers.
    pub async fn ping(&self) -> bool {
        sqlx::query("SELECT 1").execute(&self.pool).await.is_ok()
    }
}

/// The current time as RFC 3339 text in UTC with milliseconds (how every timestamp is stored).
/// A `LIKE … ESCAPE '\'` pattern matching every text that contains `text` literally: `%` and `_`
/// in a name are characters, not wildcards.
pub fn contains_pattern(text: &str) -> String {
    let mut pattern = String::with_capacity(text.len() + 2);
    pattern.push('%');
    for c in text.chars() {
        if matches!(c, '%' | '_' | '\\') {
            pattern.push('\\');
        }
        pattern.push(c);
    }
    pattern.push('%');
    pattern
}

pub fn now() -> String {
    let ts = jiff::Timestamp::now();
    format!("{:.3}", ts)
}

/// The current time in milliseconds since the Unix epoch (lease deadlines).
pub fn now_ms() -> i64 {
    jiff::Timestamp::now().as_millisecond()
}

/// A page of a list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Page {
    /// Items skipped.
    pub offset: i64,
    /// Most items returned.
    pub limit: i64,
}

/// Wakes the idle workers of every process: on PostgreSQL a `NOTIFY` on [`WORK_CHANNEL`] (delivered
/// when the surrounding transaction commits); on SQLite nothing, its one process wakes its own.
pub async fn notify_work(conn: &mut sqlx::AnyConnection, backend: Backend) -> Result<(), DbError> {
    if backend == Backend::Postgres {
        sqlx::raw_sql(sqlx::AssertSqlSafe(format!("NOTIFY {WORK_CHANNEL}"))).execute(conn).await?;
    }
    Ok(())
}
