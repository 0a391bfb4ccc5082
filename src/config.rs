//! The service's configuration: flags with environment fallbacks, every one documented.

use std::net::SocketAddr;
use std::time::Duration;

/// `grasplab serve` options.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "GRASPLAB_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// The database.
    #[command(flatten)]
    pub database: DatabaseConfig,
    /// How this process runs job units (`--workers 0`: none, for a server whose work is done by
    /// `grasplab worker` processes).
    #[command(flatten)]
    pub units: UnitConfig,
    /// Requests whose answer is computed (a simulation, a replay, an R_g, a plot) that run at once;
    /// more wait their turn, within the request time (0: half the compute threads, at least one), so
    /// that reads cannot take every compute thread from the jobs.
    #[arg(long, env = "GRASPLAB_REQUEST_COMPUTATIONS", default_value_t = 0)]
    pub request_computations: usize,
    /// Largest request body accepted (bytes).
    #[arg(long, env = "GRASPLAB_MAX_BODY_BYTES", default_value_t = 4 * 1024 * 1024)]
    pub max_body_bytes: usize,
    /// Database connections in the pool.
    #[arg(long, env = "GRASPLAB_DB_CONNECTIONS", default_value_t = 8)]
    pub db_connections: u32,
    /// Which requests need an API token (`grasplab token create`): `writes` (every POST, PUT,
    /// PATCH and DELETE), `all` (reads too) or `off` (a trusted loopback setup only).
    #[arg(long, env = "GRASPLAB_AUTH", value_enum, default_value_t = AuthMode::Writes)]
    pub auth: AuthMode,
    /// Seconds a request may take before it is answered with 408 (jobs run in the background and
    /// are not bound by it).
    #[arg(long, env = "GRASPLAB_REQUEST_TIMEOUT_SECONDS", default_value_t = 30.0, value_parser = positive_seconds)]
    pub request_timeout_seconds: f64,
    /// Longest a request's simulation may be estimated to take (s): a simulation, a replay or a
    /// verification's pose off the lattice whose worst case (every step up to the cap, each at the
    /// cost its fingers, object, feet and friction imply) exceeds it gets 422 naming the estimate.
    #[arg(long, env = "GRASPLAB_MAX_SIMULATION_SECONDS", default_value_t = 30.0, value_parser = positive_seconds)]
    pub max_simulation_seconds: f64,
    /// Largest job accepted, in grasp simulations: lattice points for a region, trials times R_a
    /// points for a search. Larger jobs get 422 before anything is queued.
    #[arg(long, env = "GRASPLAB_MAX_JOB_COST", default_value_t = 20_000_000)]
    pub max_job_cost: u64,
    /// Requests per second allowed to each client address and to each token (0: no limit).
    #[arg(long, env = "GRASPLAB_RATE_LIMIT", default_value_t = 50)]
    pub rate_limit: u32,
    /// Requests a client may send at once above its rate before it gets 429.
    #[arg(long, env = "GRASPLAB_RATE_BURST", default_value_t = 200)]
    pub rate_burst: u32,
    /// Browser origins allowed to call the API from other sites (comma-separated, exact match;
    /// none by default: the dashboard is served from the same origin and needs none).
    #[arg(long, env = "GRASPLAB_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
    /// Seconds a client has to send a request's head (its request line and headers), from the
    /// connection or the end of the previous response; a slower client is disconnected.
    #[arg(long, env = "GRASPLAB_HEADER_TIMEOUT_SECONDS", default_value_t = 10.0, value_parser = positive_seconds)]
    pub header_timeout_seconds: f64,
    /// Connections open at once in all; one more is answered 503 and closed.
    #[arg(long, env = "GRASPLAB_MAX_CONNECTIONS", default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_connections: u32,
    /// Connections open at once from one client address; one more is answered 429 and closed.
    #[arg(long, env = "GRASPLAB_MAX_CONNECTIONS_PER_ADDRESS", default_value_t = 128, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_connections_per_address: u32,
    /// Seconds a shutdown waits for running jobs to checkpoint before the process exits anyway.
    #[arg(long, env = "GRASPLAB_SHUTDOWN_GRACE_SECONDS", default_value_t = 20)]
    pub shutdown_grace_seconds: u64,
}

/// A finite, positive number of seconds of at most a day.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= 86_400.0 => Ok(s),
        _ => Err(format!("{text:?} is not a number of seconds in (0, 86400]")),
    }
}

/// Which requests need an API token.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AuthMode {
    /// No token is needed.
    Off,
    /// Writes need a token with the `write` scope.
    Writes,
    /// Reads need a token too (any scope); writes need `write`.
    All,
}

impl ServeConfig {
    /// The request time limit as a duration.
    pub fn request_timeout(&self) -> Duration {
        Duration::try_from_secs_f64(self.request_timeout_seconds).unwrap_or(Duration::from_secs(30))
    }

    /// A configuration with every default, on `database_url`, listening on a free loopback port.
    pub fn local(database_url: &str) -> Self {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Wrapper {
            #[command(flatten)]
            config: ServeConfig,
        }
        let mut config = Wrapper::parse_from(["grasplab"]).config;
        config.listen = SocketAddr::from(([127, 0, 0, 1], 0));
        config.database.database_url = database_url.to_string();
        config
    }
}

/// `grasplab worker` options: a process that runs jobs without serving HTTP, beside `grasplab serve`
/// and any number of other workers, on any machines, sharing one database.
#[derive(Debug, Clone, clap::Args)]
pub struct WorkerConfig {
    /// The database: `postgres://…` (shared by every process), or `sqlite://PATH` for a worker on
    /// the one machine of an embedded database.
    #[command(flatten)]
    pub database: DatabaseConfig,
    /// How this process runs job units (at least one).
    #[command(flatten)]
    pub units: UnitConfig,
    /// Database connections in the pool (about one per unit at once, plus two).
    #[arg(long, env = "GRASPLAB_DB_CONNECTIONS", default_value_t = 4)]
    pub db_connections: u32,
    /// Milliseconds between two looks for work when no wake-up comes (PostgreSQL wakes idle workers
    /// with NOTIFY; this is the fallback).
    #[arg(long, env = "GRASPLAB_POLL_MS", default_value_t = 1000)]
    pub poll_ms: u64,
}

/// Where the data lives (`serve`, `worker` and `token` share it).
#[derive(Debug, Clone, clap::Args)]
pub struct DatabaseConfig {
    /// Database URL: `sqlite://PATH` (the embedded default, created if missing) or `postgres://…`
    /// (shared by a server and its workers on many machines).
    #[arg(long, env = "GRASPLAB_DATABASE_URL", default_value = "sqlite://grasplab.db")]
    pub database_url: String,
}

impl DatabaseConfig {
    /// Opens the database with a pool of `connections`, applying the migrations.
    pub async fn connect(&self, connections: u32) -> anyhow::Result<crate::db::Db> {
        use anyhow::Context;
        crate::db::Db::connect(&self.database_url, connections)
            .await
            .with_context(|| format!("opening the database {}", self.database_url))
    }
}

/// How a process runs the units of jobs (`serve` and `worker` share it).
#[derive(Debug, Clone, clap::Args)]
pub struct UnitConfig {
    /// Units of jobs (trials, ranges of lattice points) this process runs at once (`serve --workers
    /// 0` runs none, leaving them to `grasplab worker` processes; a worker runs at least one).
    #[arg(long, env = "GRASPLAB_WORKERS", default_value_t = 2)]
    pub workers: usize,
    /// Compute threads shared by this process's units and requests (0: one per core).
    #[arg(long, env = "GRASPLAB_THREADS", default_value_t = 0)]
    pub threads: usize,
    /// Seconds a claim on a unit lasts without a heartbeat; a killed process's units are redone by
    /// another after this.
    #[arg(long, env = "GRASPLAB_LEASE_SECONDS", default_value_t = 30)]
    pub lease_seconds: u64,
}

impl UnitConfig {
    /// The lease as a duration.
    pub fn lease(&self) -> Duration {
        Duration::from_secs(self.lease_seconds.max(1))
    }
}
