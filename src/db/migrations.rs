//! The schema's migrations, embedded in the binary: one list of files for both backends, in the
//! form sqlx's `migrate!` would give (version and description from the file name, the file's SQL and
//! its checksum), so databases migrated by earlier builds are recognised as they are. They are
//! written out here rather than found by the `migrate!` macro because the macro makes a second, host
//! copy of sqlx and both database drivers, SQLite's C library included, part of every build; a test
//! checks that every file of `migrations/` is listed, and that the two directories hold the same files.

use sqlx::SqlSafeStr;
use sqlx::migrate::{Migration, MigrationType, Migrator};

/// `(file name, SQL)` of a migration, in version order.
type Files = [(&'static str, &'static str)];

/// Both schemas' migrations from one list of file names: `migrations/sqlite` and `migrations/postgres`
/// hold the same files, each in its own dialect.
macro_rules! migrations {
    ($($file:literal),+ $(,)?) => {
        /// The SQLite schema's migrations.
        pub(super) const SQLITE: &Files = &[$(($file, include_str!(concat!("../../migrations/sqlite/", $file)))),+];
        /// The PostgreSQL schema's migrations.
        pub(super) const POSTGRES: &Files =
            &[$(($file, include_str!(concat!("../../migrations/postgres/", $file)))),+];
    };
}

migrations!(
    "0001_init.sql",
    "0002_api_tokens.sql",
    "0003_job_units.sql",
    "0004_grid_roles.sql",
    "0005_unit_crashes.sql",
    "0006_job_summaries.sql",
    "0007_speculative_counts.sql",
);

/// The migrator of `files`: `<version>_<description>.sql`, the description's underscores read as
/// spaces, a file beginning `-- no-transaction` run outside a transaction (as sqlx reads a directory).
pub(super) fn migrator(files: &'static Files) -> Migrator {
    let migrations = files
        .iter()
        .map(|&(file, sql)| {
            let (version, description) = file
                .strip_suffix(".sql")
                .and_then(|stem| stem.split_once('_'))
                .expect("a migration file is named <version>_<description>.sql");
            let version: i64 = version.parse().expect("a migration's version is a whole number");
            let no_tx = sql.starts_with("-- no-transaction");
            let description = description.replace('_', " ").into();
            Migration::new(version, description, MigrationType::Simple, sqlx::AssertSqlSafe(sql).into_sql_str(), no_tx)
        })
        .collect();
    Migrator::with_migrations(migrations)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files_in(dir: &str) -> Vec<String> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations").join(dir);
        let mut names: Vec<String> = std::fs::read_dir(&path)
            .expect("the migrations directory exists")
            .map(|e| e.expect("a directory entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn every_migration_file_is_embedded_in_version_order() {
        for (dir, files) in [("sqlite", SQLITE), ("postgres", POSTGRES)] {
            let listed: Vec<String> = files.iter().map(|(f, _)| f.to_string()).collect();
            assert_eq!(listed, files_in(dir), "migrations/{dir} and its list differ");
            let versions: Vec<i64> = migrator(files).iter().map(|m| m.version).collect();
            assert_eq!(versions, (1..=files.len() as i64).collect::<Vec<_>>(), "{dir}");
        }
    }

    #[test]
    fn an_embedded_migration_has_the_description_and_checksum_sqlx_gives_a_directory() {
        for (dir, files) in [("sqlite", SQLITE), ("postgres", POSTGRES)] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations").join(dir);
            let resolved = sqlx::migrate::resolve_blocking(&path).expect("sqlx reads the directory");
            let embedded = migrator(files);
            assert_eq!(resolved.len(), embedded.iter().count(), "{dir}");
            for ((from_dir, _), ours) in resolved.iter().zip(embedded.iter()) {
                let key = |m: &Migration| (m.version, m.description.clone(), m.checksum.clone(), m.no_tx);
                assert_eq!(key(from_dir), key(ours), "{dir}");
            }
        }
    }
}
