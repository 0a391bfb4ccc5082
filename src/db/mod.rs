//! Storage: one SQLx pool over SQLite (the embedded default) or PostgreSQL, chosen by the URL, with
//! the same schema on both (`migrations/sqlite`, `migrations/postgres`). Queries are small named
//! functions in the submodules, written in the SQL both databases share (`$n` parameters, `RETURNING`,
//! `ON CONFLICT`); the few that differ branch on [`Backend`]: row locks (`FOR UPDATE`, `SKIP LOCKED`)
//! on PostgreSQL, where many worker processes share the database, and the single writer's lock on
//! SQLite, where one process does.

pub mod grids;
pub mod jobs;
mod migrations;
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
            Backend::Sqlite => migrations::migrator(migrations::SQLITE).run(&self.pool).await?,
            Backend::Postgres => migrations::migrator(migrations::POSTGRES).run(&self.pool).await?,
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

/// A `LIKE … ESCAPE '\'` pattern matching every text that contains `text` literally: `%` and `_`
/// in a name are characters, not wildcards. ASCII letters are lowered: names are matched by
/// `Backend::name_contains`, case-insensitively for ASCII letters on both backends.
pub fn contains_pattern(text: &str) -> String {
    let mut pattern = String::with_capacity(text.len() + 2);
    pattern.push('%');
    for c in text.chars().map(|c| c.to_ascii_lowercase()) {
        if matches!(c, '%' | '_' | '\\') {
            pattern.push('\\');
        }
        pattern.push(c);
    }
    pattern.push('%');
    pattern
}

/// The current time as RFC 3339 text in UTC with milliseconds (how every timestamp is stored).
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

/// Gives an enum stored as its name in a text column its names: `as_str`, `parse` (none for a name
/// it does not have, never a default) and `TryFrom<String>`, whose error names the stored value, so
/// that a row holding a name this build did not write is a decode error (rows read it with
/// [`jobs::decode`]). The enum also binds as a query parameter and decodes from a column (its name,
/// as text, on both backends), so that SQL compares with `status = $1` bound to `JobStatus::Running`,
/// never with a name written into the statement.
macro_rules! stored_names {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// The stored name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }

            /// The value stored as `s`, if any.
            pub fn parse(s: &str) -> Option<$ty> {
                match s {
                    $($name => Some($ty::$variant),)+
                    _ => None,
                }
            }
        }

        impl TryFrom<String> for $ty {
            type Error = String;

            fn try_from(s: String) -> Result<Self, String> {
                Self::parse(&s).ok_or_else(|| format!("unknown value {s:?}"))
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl sqlx::Type<sqlx::Any> for $ty {
            fn type_info() -> sqlx::any::AnyTypeInfo {
                <str as sqlx::Type<sqlx::Any>>::type_info()
            }
        }

        impl<'q> sqlx::Encode<'q, sqlx::Any> for $ty {
            fn encode_by_ref(
                &self,
                buf: &mut <sqlx::Any as sqlx::Database>::ArgumentBuffer,
            ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
                <&str as sqlx::Encode<'q, sqlx::Any>>::encode(self.as_str(), buf)
            }
        }

        impl<'r> sqlx::Decode<'r, sqlx::Any> for $ty {
            fn decode(
                value: <sqlx::Any as sqlx::Database>::ValueRef<'r>,
            ) -> Result<Self, sqlx::error::BoxDynError> {
                let s = <&str as sqlx::Decode<'r, sqlx::Any>>::decode(value)?;
                Self::parse(s).ok_or_else(|| format!("unknown value {s:?}").into())
            }
        }
    };
}
pub(crate) use stored_names;

/// A value a list's filter binds.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Arg<'a> {
    Text(&'a str),
    Int(i64),
}

/// A list query: `SELECT {columns} FROM {table} WHERE {filter} ORDER BY {order}`. Every part is SQL
/// written in this crate (the filter chosen for the backend); the filter's values are bound as `$1`, `$2`, … in the order given.
#[derive(Debug, Clone)]
pub(crate) struct List {
    pub columns: &'static str,
    pub table: &'static str,
    pub filter: String,
    pub order: &'static str,
}

impl Backend {
    /// The filter of `?name=` on a `name` column against a [`contains_pattern`] bound as `$2` or
    /// `$3`: the same matches on both backends. SQLite's `LIKE` ignores the case of ASCII letters
    /// only; PostgreSQL's respects case, so there the name's ASCII letters are lowered (the `C`
    /// collation's `LOWER` leaves other letters alone, as SQLite's `LIKE` does).
    pub(crate) fn name_contains(self, param: u8) -> &'static str {
        match (self, param) {
            (Backend::Sqlite, 2) => "name LIKE $2 ESCAPE '\\'",
            (Backend::Sqlite, _) => "name LIKE $3 ESCAPE '\\'",
            (Backend::Postgres, 2) => "LOWER(name COLLATE \"C\") LIKE $2 ESCAPE '\\'",
            (Backend::Postgres, _) => "LOWER(name COLLATE \"C\") LIKE $3 ESCAPE '\\'",
        }
    }
}

impl List {
    /// One page of the rows the filter matches, and how many it matches.
    pub(crate) async fn page<T>(self, db: &Db, args: &[Arg<'_>], page: Page) -> Result<(Vec<T>, i64), DbError>
    where
        T: for<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> + Send + Unpin,
    {
        let List { columns, table, filter, order } = self;
        let (limit, offset) = (args.len() + 1, args.len() + 2);
        let select =
            format!("SELECT {columns} FROM {table} WHERE {filter} ORDER BY {order} LIMIT ${limit} OFFSET ${offset}");
        let mut rows = sqlx::query_as::<_, T>(sqlx::AssertSqlSafe(select));
        let count = format!("SELECT COUNT(*) FROM {table} WHERE {filter}");
        let mut total = sqlx::query_scalar::<_, i64>(sqlx::AssertSqlSafe(count));
        for arg in args {
            (rows, total) = match *arg {
                Arg::Text(t) => (rows.bind(t), total.bind(t)),
                Arg::Int(i) => (rows.bind(i), total.bind(i)),
            };
        }
        let rows = rows.bind(page.limit).bind(page.offset).fetch_all(db.pool()).await?;
        Ok((rows, total.fetch_one(db.pool()).await?))
    }
}

/// Wakes the idle workers of every process: on PostgreSQL a `NOTIFY` on [`WORK_CHANNEL`] (delivered
/// when the surrounding transaction commits); on SQLite nothing, its one process wakes its own.
pub async fn notify_work(conn: &mut sqlx::AnyConnection, backend: Backend) -> Result<(), DbError> {
    if backend == Backend::Postgres {
        sqlx::raw_sql(sqlx::AssertSqlSafe(format!("NOTIFY {WORK_CHANNEL}"))).execute(conn).await?;
    }
    Ok(())
}
