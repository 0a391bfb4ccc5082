//! The service's configuration: flags with environment fallbacks, every one documented.

use std::net::SocketAddr;
use std::time::Duration;

/// `grasplab serve` options.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "GRASPLAB_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Database URL: `sqlite://PATH` (the embedded default, created if missing) or `postgres://…`.
    #[arg(long, env = "GRASPLAB_DATABASE_URL", default_value = "sqlite://grasplab.db")]
    pub database_url: String,
    /// Jobs this process runs at once.
    #[arg(long, env = "GRASPLAB_WORKERS", default_value_t = 2)]
    pub workers: usize,
    /// Compute threads shared by all jobs and simulations (0: one per core).
    #[arg(long, env = "GRASPLAB_THREADS", default_value_t = 0)]
    pub threads: usize,
    /// Seconds a worker's claim on a job lasts without a heartbeat; a killed worker's jobs are taken
    /// over after this.
    #[arg(long, env = "GRASPLAB_LEASE_SECONDS", default_value_t = 30)]
    pub lease_seconds: u64,
    /// Largest request body accepted (bytes).
    #[arg(long, env = "GRASPLAB_MAX_BODY_BYTES", default_value_t = 4 * 1024 * 1024)]
    pub max_body_bytes: usize,
    /// Database connections in the pool.
    #[arg(long, env = "GRASPLAB_DB_CONNECTIONS", default_value_t = 8)]
    pub db_connections: u32,
}

impl ServeConfig {
    /// The lease as a duration.
    pub fn lease(&self) -> Duration {
        Duration::from_secs(self.lease_seconds.max(1))
    }
}
