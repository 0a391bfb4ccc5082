//! grasplab's integration tests: one binary, driving the real `grasplab` executable and real servers
//! on ephemeral ports, each with a fresh database file.

/// Runs each of the module's tests `NAME(db: Database)` it is given on both backends:
/// `MODULE::sqlite::NAME` on a fresh SQLite file, `MODULE::postgres::NAME` on a fresh PostgreSQL
/// database when `GRASPLAB_TEST_POSTGRES_URL` is set when the tests are built (`build.rs` sets
/// `cfg(postgres_tests)`; ignored, and listed as ignored, otherwise). The module must have
/// `Database` in scope.
macro_rules! on_both_backends {
    ($($name:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    super::$name(super::Database::new()).await
                }
            )*
        }
        mod postgres {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                #[cfg_attr(
                    not(postgres_tests),
                    ignore = "set GRASPLAB_TEST_POSTGRES_URL to run against PostgreSQL"
                )]
                async fn $name() {
                    super::$name(super::Database::postgres().await).await
                }
            )*
        }
    };
}

mod api;
mod bench_api;
mod budgets;
mod calibration;
mod certify;
mod cli;
mod connections;
mod crash;
mod dashboard_types;
mod design;
mod design_jobs;
mod errors;
mod figures;
mod friction;
mod hardening;
mod outlived;
mod part;
mod process;
mod readme;
mod security;
mod server;
mod workers;
