//! `grasplab worker`: runs jobs without serving HTTP. Any number of workers, on any machines, share
//! the jobs of one PostgreSQL database with `grasplab serve` (which may run none itself:
//! `serve --workers 0`). SIGTERM or SIGINT: stop claiming, give unfinished units back, exit.

use super::Failure;
use super::serve::{init_logging, shutdown_signal};
use crate::config::WorkerConfig;
use crate::jobs::{JobConfig, Jobs};
use anyhow::Context;
use std::time::Duration;
use tokio::sync::watch;

/// Longest wait for running units to stop after a signal (they stop within one batch).
const STOP_GRACE: Duration = Duration::from_secs(20);

/// Arguments of `worker`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The worker's configuration.
    #[command(flatten)]
    pub config: WorkerConfig,
    /// Log lines as `text` or `json` (filter with `RUST_LOG`, default `info`).
    #[arg(long, env = "GRASPLAB_LOG_FORMAT", default_value = "text", value_parser = ["text", "json"])]
    pub log_format: String,
}

/// Runs `worker` until SIGINT or SIGTERM.
pub fn run(args: Args) -> Result<(), Failure> {
    init_logging(&args.log_format);
    let config = args.config;
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build().context("starting the runtime")?;
    runtime.block_on(async move {
        let db = config.database.connect(config.db_connections).await?;
        let jobs = Jobs::new(config.units.threads)?;
        let (stop_tx, stop_rx) = watch::channel(false);
        let job_config = JobConfig {
            workers: config.units.workers.max(1),
            lease: config.units.lease(),
            poll: Duration::from_millis(config.poll_ms.max(10)),
        };
        let tasks = jobs.start(db, job_config, stop_rx);
        tracing::info!(
            workers = job_config.workers,
            threads = jobs.threads(),
            lease_seconds = job_config.lease.as_secs(),
            "worker ready"
        );
        shutdown_signal().await;
        let _ = stop_tx.send(true);
        let stopped = async {
            for t in tasks {
                let _ = t.await;
            }
        };
        if tokio::time::timeout(STOP_GRACE, stopped).await.is_err() {
            tracing::warn!("stopping without waiting longer for running units; their leases will expire");
        }
        anyhow::Ok(())
    })?;
    Ok(())
}
