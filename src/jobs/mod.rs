//! The worker pool: any number of workers, in this process and in others on any machine, share the
//! jobs of one database by claiming their units ([`crate::db::units`]) under a lease.
//!
//! A worker with nothing to do first claims a queued unit; failing that it plans one: it cuts a
//! queued region into ranges of lattice points (`region.rs`), or asks a running search or design for
//! its next question under the job's row lock, with every question already handed out as pending
//! (`search.rs`, `design.rs`), and claims the answer itself (`worker.rs`). A unit runs on the rayon pool (never on tokio's
//! threads) with a cancellation flag checked between batches; a heartbeat renews its lease and
//! notices cancellations and interruptions asked by any process; its result is stored fenced by its
//! claim. Idle workers wait for a wake-up — `NOTIFY` on PostgreSQL through a dedicated `LISTEN`
//! connection, this process's own notifications on SQLite — or poll. A reaper returns the units of
//! dead workers (expired leases) to the queue, where another worker redoes just those units.
//!
//! On shutdown the workers stop claiming, their running units stop at the next batch and go back to
//! the queue, and [`Jobs::start`]'s tasks end.

mod calibration;
mod design;
pub mod lifecycle;
pub mod model;
mod planners;
mod pool;
mod region;
mod search;
mod specs;
pub mod summary;
mod worker;

pub use pool::{REQUESTER, requester_share};
pub(crate) use region::{grid_row, region_from_grid};
pub(crate) use search::outcome_of;

use crate::db::grids::GridRow;
use crate::db::units::{self, Unit};
use crate::db::{Db, jobs as jobs_db};
use lifecycle::{Held, Transition};
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::Notify;

/// The label of a unit duration: its kind (`trial`, `points`, `finish`, `region`, `robustness`).
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct UnitLabels {
    /// The unit's kind.
    pub kind: String,
}

/// Unit durations by kind.
pub type UnitDurations = Family<UnitLabels, Histogram, fn() -> Histogram>;

fn unit_histogram() -> Histogram {
    // 1 ms to about 33 min: a trial of the paper's problem takes milliseconds, a 2048-point range of a
    // polygon region seconds.
    Histogram::new(exponential_buckets(0.001, 2.0, 22))
}

/// How the worker pool runs.
#[derive(Debug, Clone, Copy)]
pub struct JobConfig {
    /// Units this process runs at once (0: none, another process does the work).
    pub workers: usize,
    /// How long a claim lasts without a heartbeat.
    pub lease: Duration,
    /// How often idle workers look for work when not woken.
    pub poll: Duration,
}

impl JobConfig {
    fn lease_ms(&self) -> i64 {
        self.lease.as_millis() as i64
    }
}

/// The shared compute pool and the registry of units running in this process.
#[derive(Clone)]
pub struct Jobs {
    inner: Arc<Inner>,
}

struct Inner {
    /// The jobs' compute threads.
    pool: rayon::ThreadPool,
    /// The requests' compute threads, one per permit of `requests`: apart from the jobs' pool, so
    /// that an interactive request starts at once however busy the jobs keep their threads (the
    /// operating system shares the cores between both).
    request_pool: rayon::ThreadPool,
    /// Permits of requests' computations (`compute_cancellable`): fewer than the compute threads, so
    /// that requests, anonymous reads among them, leave threads to the jobs.
    requests: Arc<tokio::sync::Semaphore>,
    /// How many permits `requests` holds in all.
    request_permits: usize,
    /// Each requester's share of the request permits ([`REQUESTER`]), by requester: one address, or
    /// every anonymous request together, computes at most [`requester_share`] at once.
    shares: Mutex<HashMap<Arc<str>, Arc<tokio::sync::Semaphore>>>,
    notify: Notify,
    /// The units this process runs, by unit id: their job and cancellation flag (a std mutex: never
    /// held across an await).
    running: Mutex<HashMap<String, (String, Arc<AtomicBool>)>>,
    /// Grasp simulations run by this process's units, for metrics.
    simulations: Counter,
    /// Computations of requests that stopped early or never started because their request went
    /// away (timed out, or its client disconnected), for metrics.
    cancelled: Counter,
    /// How long this process's units took to compute, by kind (a trial's is a trial's duration).
    unit_seconds: UnitDurations,
    /// Each active search's planner, by job id, behind an async lock so that this process's
    /// workers plan one search one at a time.
    planners: search::Planners,
    /// Each active design's planner, by job id, as `planners` for searches.
    design_planners: design::DesignPlanners,
    /// The parsed specs of recent jobs, shared by their units.
    region_specs: specs::SpecCache<crate::spec::RegionSpec>,
    search_specs: specs::SpecCache<crate::spec::SearchSpec>,
    calibration_specs: specs::SpecCache<crate::spec::CalibrationJobSpec>,
    design_specs: specs::SpecCache<crate::spec::DesignSpec>,
}

impl std::fmt::Debug for Jobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Jobs").field("threads", &self.inner.pool.current_num_threads()).finish_non_exhaustive()
    }
}

/// What a unit's computation is given: this process's jobs, the database, the claimed unit and its
/// cancellation flag.
struct UnitRun<'a> {
    jobs: &'a Jobs,
    db: &'a Db,
    unit: &'a Unit,
    cancel: Arc<AtomicBool>,
}

impl UnitRun<'_> {
    /// The validated spec of the unit's job (parsed once per process).
    async fn spec<T: specs::KeptSpec>(&self) -> Result<Arc<T>, Failure> {
        self.jobs.unit_spec::<T>(self.db, &self.unit.job_id).await
    }
}

/// What a worker does next after looking for work.
#[derive(Debug)]
enum Plan {
    /// Run this unit (claimed).
    Unit(Unit),
    /// Units were queued: claim one.
    Queued,
    /// Nothing here.
    Nothing,
}

/// A unit's result, to store.
#[derive(Debug)]
enum Output {
    /// A range of lattice points: the JSON result, its points and simulations.
    Points { result: String, points: i64, simulations: i64 },
    /// A whole region: its grid, its RegionResult, lattice points and simulations in all.
    Region { grid: GridRow, result: String, summary: String, total: i64, simulations: i64 },
    /// A trial's answer (JSON), which the search's planner takes over as a trial when it asks for it,
    /// and its simulations.
    Trial { answer: String, simulations: i64 },
    /// A tied strategy's robustness grid.
    Robustness(GridRow),
    /// An answer (JSON) stored on its unit for the job's planner to take: a search optimum's
    /// certificate, a design's (hand, part) search or R_g measure; and its simulations.
    Answer { result: String, simulations: i64 },
    /// A finished search's optimum R_g.
    Optimum(GridRow),
    /// A job's whole result (a CalibrationResult), its units of progress and simulations.
    Result { result: String, total: i64, simulations: i64 },
}

/// Starts a queued job with its first `units`, unless another planner got there first (the job row
/// is locked, and a job that already has units or no longer runs is left alone).
async fn queue_units(db: &Db, job: &crate::db::jobs::Job, new: &[units::NewUnit]) -> anyhow::Result<Plan> {
    let Some(mut held) = Held::lock_if(db, &job.id, jobs_db::Locked::plannable).await? else {
        return Ok(Plan::Nothing);
    };
    if units::count(held.tx(), &job.id).await? > 0 {
        held.rollback().await?;
        return Ok(Plan::Nothing);
    }
    held.apply(Transition::Start).await?;
    units::insert_queued(held.tx(), &job.id, new).await?;
    held.commit(true).await?;
    Ok(Plan::Queued)
}

/// Why a unit produced no result.
#[derive(Debug)]
enum Failure {
    /// Its cancellation flag stopped it.
    Stopped,
    /// Its job cannot succeed (an invalid stored spec, a panic): the job fails.
    Job(String),
    /// A passing trouble (the database): the unit goes back to the queue.
    Transient(anyhow::Error),
}

impl From<crate::db::DbError> for Failure {
    fn from(e: crate::db::DbError) -> Self {
        match e {
            // A stored document that does not read back will not read back on a retry either.
            sqlx::Error::ColumnDecode { source, .. } => Failure::Job(source.to_string()),
            e => Failure::Transient(e.into()),
        }
    }
}

impl Jobs {
    /// A pool of `threads` compute threads (0: one per core).
    pub fn new(threads: usize) -> anyhow::Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("grasplab-compute-{i}"))
            // A panicking computation must not take the server down (rayon aborts by default): its
            // job fails and its request gets a 500.
            .panic_handler(|_| tracing::error!("a computation panicked"))
            .build()?;
        let permits = pool::default_request_computations(pool.current_num_threads());
        let requests = Arc::new(tokio::sync::Semaphore::new(permits));
        Ok(Jobs {
            inner: Arc::new(Inner {
                pool,
                request_pool: pool::request_pool(permits)?,
                requests,
                request_permits: permits,
                shares: Mutex::new(HashMap::new()),
                notify: Notify::new(),
                running: Mutex::new(HashMap::new()),
                simulations: Counter::default(),
                cancelled: Counter::default(),
                unit_seconds: UnitDurations::new_with_constructor(unit_histogram),
                planners: search::Planners::default(),
                design_planners: design::DesignPlanners::default(),
                region_specs: specs::SpecCache::default(),
                search_specs: specs::SpecCache::default(),
                calibration_specs: specs::SpecCache::default(),
                design_specs: specs::SpecCache::default(),
            }),
        })
    }

    /// Compute threads.
    pub fn threads(&self) -> usize {
        self.inner.pool.current_num_threads()
    }

    /// Wakes this process's idle workers: work may be waiting.
    pub fn notify(&self) {
        self.inner.notify.notify_waiters();
    }

    /// Jobs with a unit running in this process.
    pub fn running(&self) -> usize {
        self.inner.running.lock().map_or(0, |m| {
            let mut jobs: Vec<&String> = m.values().map(|(job, _)| job).collect();
            jobs.sort();
            jobs.dedup();
            jobs.len()
        })
    }

    /// Simulations run by this process's units.
    pub fn simulations(&self) -> u64 {
        self.inner.simulations.get()
    }

    /// The unit durations, for the metrics registry.
    pub fn unit_durations(&self) -> UnitDurations {
        self.inner.unit_seconds.clone()
    }

    /// The counter behind [`Jobs::simulations`], for the metrics registry.
    pub fn simulation_counter(&self) -> Counter {
        self.inner.simulations.clone()
    }

    /// The counter of request computations stopped because their request went away, for metrics.
    pub fn cancelled_counter(&self) -> Counter {
        self.inner.cancelled.clone()
    }

    /// Stops the units of a job that this process runs (they then store nothing).
    pub fn cancel_local(&self, id: &str) {
        if let Ok(m) = self.inner.running.lock() {
            for (job, flag) in m.values() {
                if job == id {
                    flag.store(true, Ordering::Relaxed);
                }
            }
        }
    }
}
