//! The worker pool: any number of workers, in this process and in others on any machine, share the
//! jobs of one database by claiming their units ([`crate::db::units`]) under a lease.
//!
//! A worker with nothing to do first claims a queued unit; failing that it plans one: it cuts a
//! queued region into ranges of lattice points (`region.rs`), or asks a running search for its next
//! question under the job's row lock, with every question already handed out as pending
//! (`search.rs`), and claims the answer itself. A unit runs on the rayon pool (never on tokio's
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
pub mod model;
mod planners;
mod region;
mod search;
mod specs;
pub mod summary;

pub(crate) use region::{grid_row, region_from_grid};
pub(crate) use search::outcome_of;

use crate::db::grids::GridRow;
use crate::db::jobs::JobKind;
use crate::db::units::{self, Stored, Unit, UnitKind};
use crate::db::{Backend, Db, jobs as jobs_db};
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{Notify, oneshot, watch};

/// Longest wait between two heartbeats of a unit, whatever the lease: cancellations asked through
/// another process are seen this soon.
const HEARTBEAT_MAX: Duration = Duration::from_secs(1);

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

/// Why a unit's computation stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Cancel,
    Interrupt,
    LostLease,
    Shutdown,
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

impl Output {
    async fn store(&self, db: &Db, unit: &Unit) -> Result<Stored, crate::db::DbError> {
        match self {
            Output::Points { result, points, simulations } => {
                units::store_points(db, unit, result, *points, *simulations).await
            }
            Output::Region { grid, result, summary, total, simulations } => {
                units::store_region(db, unit, grid, result, summary, *total, *simulations).await
            }
            Output::Trial { answer, simulations } => units::store_trial(db, unit, answer, *simulations).await,
            Output::Robustness(g) => units::store_grid(db, unit, g).await,
            Output::Answer { result, simulations } => units::store_answer(db, unit, result, *simulations).await,
            Output::Optimum(g) => units::store_optimum(db, unit, g).await,
            Output::Result { result, total, simulations } => {
                units::store_result(db, unit, result, *total, *simulations).await
            }
        }
    }
}

/// Starts a queued job with its first `units`, unless another planner got there first (the job row
/// is locked, and a job that already has units or no longer runs is left alone).
async fn queue_units(db: &Db, job: &crate::db::jobs::Job, new: &[units::NewUnit]) -> anyhow::Result<Plan> {
    let mut tx = db.begin().await?;
    let plannable = jobs_db::lock(&mut tx, db.backend(), &job.id).await?.is_some_and(|j| j.plannable());
    if !plannable || units::count(&mut tx, &job.id).await? > 0 {
        tx.rollback().await?;
        return Ok(Plan::Nothing);
    }
    jobs_db::start(&mut tx, &job.id).await?;
    units::insert_queued(&mut tx, &job.id, new).await?;
    crate::db::notify_work(&mut tx, db.backend()).await?;
    tx.commit().await?;
    Ok(Plan::Queued)
}

/// Requests computing at once by default: half of `threads`, at least one.
fn default_request_computations(threads: usize) -> usize {
    (threads / 2).max(1)
}

tokio::task_local! {
    /// Who the current request computes for (set by the HTTP guard for the request's whole life):
    /// `address:<ip>` for a request with a valid token, `anonymous` for every other request
    /// together. A computation outside any request (a test, the command line) has none.
    pub static REQUESTER: Arc<str>;
}

/// The request permits one requester may hold at once: half of them, at least one. Its next
/// computation waits for its own earlier ones, so that three slow anonymous replays queued ahead of
/// a Fig. 4 simulation hold at most this many permits and the simulation takes the next free one.
pub fn requester_share(permits: usize) -> usize {
    (permits / 2).max(1)
}

/// Most requesters whose shares are kept between their requests (idle ones beyond are dropped).
const SHARES_KEPT: usize = 4096;

/// A pool of `threads` request compute threads.
fn request_pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("grasplab-request-{i}"))
        .panic_handler(|_| tracing::error!("a request's computation panicked"))
        .build()?)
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
        Failure::Transient(e.into())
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
        let permits = default_request_computations(pool.current_num_threads());
        let requests = Arc::new(tokio::sync::Semaphore::new(permits));
        Ok(Jobs {
            inner: Arc::new(Inner {
                pool,
                request_pool: request_pool(permits)?,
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

    /// Lets `n` requests compute at once (0: half the compute threads, at least one). Call it before
    /// the pool is shared.
    pub fn with_request_computations(mut self, n: usize) -> anyhow::Result<Self> {
        let n = if n == 0 { default_request_computations(self.threads()) } else { n };
        let inner = Arc::get_mut(&mut self.inner).expect("configured before it is shared");
        inner.requests = Arc::new(tokio::sync::Semaphore::new(n));
        inner.request_permits = n;
        inner.request_pool = request_pool(n)?;
        Ok(self)
    }

    /// The share of the request permits of the current request's requester, if it has one.
    fn share(&self) -> Option<Arc<tokio::sync::Semaphore>> {
        let who = REQUESTER.try_with(Arc::clone).ok()?;
        let mut shares = self.inner.shares.lock().expect("request shares");
        if shares.len() >= SHARES_KEPT {
            shares.retain(|_, s| Arc::strong_count(s) > 1);
        }
        let share = requester_share(self.inner.request_permits);
        Some(shares.entry(who).or_insert_with(|| Arc::new(tokio::sync::Semaphore::new(share))).clone())
    }

    /// Requests that may compute at once.
    pub fn request_computations(&self) -> usize {
        self.inner.requests.available_permits()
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

    /// Runs CPU work on the compute pool and awaits its result.
    pub async fn compute<T: Send + 'static>(&self, work: impl FnOnce() -> T + Send + 'static) -> anyhow::Result<T> {
        let (tx, rx) = oneshot::channel();
        self.inner.pool.spawn(move || {
            let _ = tx.send(work());
        });
        rx.await.map_err(|_| anyhow::anyhow!("the computation panicked"))
    }

    /// Runs a request's CPU work on the compute pool, handing it a flag that turns true as soon as
    /// the returned future is dropped: when the request timed out or its client disconnected. Work
    /// not started by then is skipped; work that checks the flag (between batches, or through a
    /// recording observer) stops early. Either way it is counted in `cancelled_counter`.
    pub async fn compute_cancellable<T: Send + 'static>(
        &self,
        work: impl FnOnce(&AtomicBool) -> T + Send + 'static,
    ) -> anyhow::Result<T> {
        /// Sets the flag when dropped, so that the work learns its request has gone; counts the
        /// request as cancelled if it went while still waiting for a permit.
        struct CancelOnDrop(Arc<AtomicBool>, Option<Counter>);
        impl Drop for CancelOnDrop {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
                if let Some(waiting) = self.1.take() {
                    waiting.inc();
                }
            }
        }
        let flag = Arc::new(AtomicBool::new(false));
        let cancelled = self.inner.cancelled.clone();
        let mut cancel_on_drop = CancelOnDrop(flag.clone(), Some(cancelled.clone()));
        // Waiting for a permit ends with the request (its future is dropped, at its deadline at the
        // latest); the permits are held until the work ends, even when the request has gone, so the
        // bound holds for CPU, not only for requests. The requester's share first, so that its own
        // computations queue behind each other and not ahead of other requesters'.
        let share = match self.share() {
            Some(s) => Some(s.acquire_owned().await.expect("the semaphore is never closed")),
            None => None,
        };
        let permit = self.inner.requests.clone().acquire_owned().await.expect("the semaphore is never closed");
        let (tx, rx) = oneshot::channel();
        cancel_on_drop.1 = None;
        self.inner.request_pool.spawn(move || {
            let _permits = (permit, share);
            if flag.load(Ordering::Relaxed) {
                cancelled.inc();
                return;
            }
            let out = work(&flag);
            if flag.load(Ordering::Relaxed) {
                cancelled.inc();
            } else {
                let _ = tx.send(out);
            }
        });
        rx.await.map_err(|_| anyhow::anyhow!("the computation panicked"))
    }

    /// Starts `config.workers` workers, with a reaper and (on PostgreSQL) a `LISTEN` connection;
    /// they all stop when `shutdown` turns true, giving running units back to the queue.
    pub fn start(
        &self,
        db: Db,
        config: JobConfig,
        shutdown: watch::Receiver<bool>,
    ) -> Vec<tokio::task::JoinHandle<()>> {
        if config.workers == 0 {
            return Vec::new();
        }
        let tag = uuid::Uuid::new_v4().simple().to_string();
        let mut tasks: Vec<_> = (0..config.workers)
            .map(|i| {
                let owner = format!("{}-{}-w{i}", std::process::id(), &tag[..12]);
                tokio::spawn(self.clone().work(db.clone(), owner, config, shutdown.clone()))
            })
            .collect();
        tasks.push(tokio::spawn(self.clone().reap(db.clone(), config, shutdown.clone())));
        if db.backend() == Backend::Postgres {
            tasks.push(tokio::spawn(self.clone().listen(db.url().to_string(), shutdown)));
        }
        tasks
    }

    /// One worker: claim or plan a unit, run it, store its result; wait when there is nothing.
    async fn work(self, db: Db, owner: String, config: JobConfig, mut shutdown: watch::Receiver<bool>) {
        loop {
            if *shutdown.borrow() {
                return;
            }
            // Registered before looking, so that a wake-up sent while looking is not lost.
            let notified = self.inner.notify.notified();
            tokio::pin!(notified);
            notified.as_mut().enable();
            let wait = match self.next_unit(&db, &owner, config).await {
                Ok(Some(unit)) => {
                    self.run(&db, unit, config, shutdown.clone()).await;
                    continue;
                }
                Ok(None) => true,
                Err(e) => {
                    tracing::warn!(error = format!("{e:#}"), "looking for work failed");
                    false
                }
            };
            tokio::select! {
                _ = &mut notified, if wait => {}
                _ = tokio::time::sleep(config.poll) => {}
                r = shutdown.changed() => if r.is_err() { return },
            }
        }
    }

    /// Claims a queued unit, or plans one.
    async fn next_unit(&self, db: &Db, owner: &str, config: JobConfig) -> anyhow::Result<Option<Unit>> {
        // A region cut into units on the first pass is claimed on the second.
        for _ in 0..2 {
            if let Some(unit) = units::claim(db, owner, config.lease_ms()).await? {
                return Ok(Some(unit));
            }
            let mut queued = false;
            for job in jobs_db::plannable(db).await? {
                let plan = match job.kind {
                    JobKind::Region => region::plan(db, &job).await?,
                    JobKind::Calibration => calibration::plan(db, &job).await?,
                    JobKind::Search => search::plan(self, db, &job, owner, config.lease_ms()).await?,
                    JobKind::Design => design::plan(self, db, &job, owner, config.lease_ms()).await?,
                };
                match plan {
                    Plan::Unit(unit) => return Ok(Some(unit)),
                    Plan::Queued => {
                        self.notify();
                        queued = true;
                        break;
                    }
                    Plan::Nothing => {}
                }
            }
            if !queued {
                break;
            }
        }
        Ok(None)
    }

    /// Runs a claimed unit under its heartbeat and stores its result.
    async fn run(&self, db: &Db, unit: Unit, config: JobConfig, mut shutdown: watch::Receiver<bool>) {
        tracing::debug!(job = %unit.job_id, unit = unit.kind.as_str(), seq = unit.seq, attempt = unit.attempt, "unit claimed");
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut m) = self.inner.running.lock() {
            m.insert(unit.id.clone(), (unit.job_id.clone(), flag.clone()));
        }
        let stop = Arc::new(Mutex::new(None::<Stop>));
        if *shutdown.borrow() {
            set_stop(&stop, Stop::Shutdown);
            flag.store(true, Ordering::Relaxed);
        }
        let heartbeat = {
            let (db, unit, flag, stop) = (db.clone(), unit.clone(), flag.clone(), stop.clone());
            tokio::spawn(async move {
                let every = (config.lease / 3).min(HEARTBEAT_MAX);
                loop {
                    tokio::select! {
                        _ = tokio::time::sleep(every) => {}
                        _ = shutdown.changed() => {
                            set_stop(&stop, Stop::Shutdown);
                            flag.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                    match units::heartbeat(&db, &unit, config.lease_ms()).await {
                        Ok(Some(signals)) => {
                            if signals.cancel || signals.interrupt {
                                set_stop(&stop, if signals.cancel { Stop::Cancel } else { Stop::Interrupt });
                                flag.store(true, Ordering::Relaxed);
                            }
                        }
                        Ok(None) => {
                            set_stop(&stop, Stop::LostLease);
                            flag.store(true, Ordering::Relaxed);
                            return;
                        }
                        Err(e) => tracing::warn!(job = %unit.job_id, error = %e, "heartbeat failed"),
                    }
                }
            })
        };
        let computing = std::time::Instant::now();
        let run = UnitRun { jobs: self, db, unit: &unit, cancel: flag.clone() };
        let outcome = match unit.kind {
            UnitKind::Points => region::points(run).await,
            UnitKind::Finish => region::finish(run).await,
            UnitKind::Region => region::whole(run).await,
            UnitKind::Trial => search::trial(run).await,
            UnitKind::Robustness => search::robustness(run).await,
            UnitKind::Certify => search::certify(run).await,
            UnitKind::Optimum => search::optimum(run).await,
            UnitKind::Calibration => calibration::run(run).await,
            UnitKind::PartSearch => design::part_search(run).await,
            UnitKind::PartRobustness => design::part_robustness(run).await,
            UnitKind::PartOptimum => design::part_optimum(run).await,
        };
        heartbeat.abort();
        if let Ok(mut m) = self.inner.running.lock() {
            m.remove(&unit.id);
        }
        let reason = *stop.lock().expect("stop lock");
        let job = &unit.job_id;
        match outcome {
            Ok((output, ran)) => {
                self.inner.simulations.inc_by(ran);
                let labels = UnitLabels { kind: unit.kind.as_str().to_string() };
                self.inner.unit_seconds.get_or_create(&labels).observe(computing.elapsed().as_secs_f64());
                match with_retries(|| output.store(db, &unit)).await {
                    Ok(Stored::Yes) => {}
                    Ok(Stored::LostLease) => {
                        tracing::warn!(job = %job, "the unit's lease was lost; another worker redoes it")
                    }
                    Ok(Stored::JobEnded) => tracing::debug!(job = %job, "the job ended before the unit's result"),
                    Err(e) => {
                        tracing::error!(job = %job, error = %e, "storing a result failed; the unit is redone when its lease expires")
                    }
                }
            }
            Err(Failure::Stopped) => {
                let done = match reason {
                    Some(Stop::LostLease) => Ok(false),
                    Some(Stop::Shutdown) => units::give_back(db, &unit).await,
                    Some(Stop::Cancel) | Some(Stop::Interrupt) | None => units::abandon(db, &unit).await,
                };
                if let Err(e) = done {
                    tracing::warn!(job = %job, error = %e, "recording a stopped unit failed; its lease will expire");
                }
            }
            Err(Failure::Job(error)) => {
                tracing::warn!(job = %job, %error, "job failed");
                if let Err(e) = units::fail(db, &unit, &error).await {
                    tracing::error!(job = %job, error = %e, "recording the failure failed");
                }
            }
            Err(Failure::Transient(e)) => {
                tracing::warn!(job = %job, error = format!("{e:#}"), "a unit could not run; it goes back to the queue");
                if let Err(e) = units::give_back(db, &unit).await {
                    tracing::warn!(job = %job, error = %e, "giving the unit back failed; its lease will expire");
                }
            }
        }
        // A stored result may let a search propose more: wake this process's idle workers (other
        // processes hear the NOTIFY).
        self.notify();
    }

    /// The reaper: returns units whose lease expired to the queue, every quarter lease.
    async fn reap(self, db: Db, config: JobConfig, mut shutdown: watch::Receiver<bool>) {
        let every = (config.lease / 4).clamp(Duration::from_millis(250), Duration::from_secs(5));
        loop {
            tokio::select! {
                _ = tokio::time::sleep(every) => {}
                _ = shutdown.changed() => return,
            }
            match units::reap(&db).await {
                Ok(0) => {}
                Ok(n) => {
                    tracing::info!(units = n, "returned units whose lease expired to the queue");
                    self.notify();
                }
                Err(e) => tracing::warn!(error = %e, "reaping expired leases failed"),
            }
        }
    }

    /// Wakes this process's workers on every `NOTIFY` of the work channel, on a connection of its
    /// own (a pooled `AnyPool` connection cannot listen); reconnects after a failure. Polling goes
    /// on meanwhile, so a lost notification only costs a poll interval.
    async fn listen(self, url: String, mut shutdown: watch::Receiver<bool>) {
        use sqlx::postgres::PgListener;
        const RETRY: Duration = Duration::from_secs(5);
        loop {
            let listener = async {
                let mut l = PgListener::connect(&url).await?;
                l.listen(crate::db::WORK_CHANNEL).await?;
                Ok::<_, sqlx::Error>(l)
            };
            let mut listener = tokio::select! {
                l = listener => match l {
                    Ok(l) => l,
                    Err(e) => {
                        tracing::warn!(error = %e, "LISTEN failed; polling until it works");
                        tokio::select! {
                            _ = tokio::time::sleep(RETRY) => continue,
                            _ = shutdown.changed() => return,
                        }
                    }
                },
                _ = shutdown.changed() => return,
            };
            loop {
                tokio::select! {
                    n = listener.recv() => match n {
                        Ok(_) => self.notify(),
                        Err(e) => {
                            tracing::warn!(error = %e, "the LISTEN connection failed; reconnecting");
                            break;
                        }
                    },
                    _ = shutdown.changed() => return,
                }
            }
        }
    }
}

/// Attempts at a write before a worker gives up on it.
const WRITE_ATTEMPTS: u32 = 5;

/// Runs a write, retrying with backoff (0.1 s, 0.2 s, …) over a busy or briefly unreachable database.
async fn with_retries<T, F, Fut>(mut write: F) -> Result<T, crate::db::DbError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, crate::db::DbError>>,
{
    let mut attempt = 0;
    loop {
        match write().await {
            Ok(v) => return Ok(v),
            Err(e) if attempt + 1 >= WRITE_ATTEMPTS => return Err(e),
            Err(e) => {
                tracing::warn!(error = %e, attempt, "a write failed; retrying");
                tokio::time::sleep(Duration::from_millis(100 << attempt)).await;
                attempt += 1;
            }
        }
    }
}

fn set_stop(stop: &Mutex<Option<Stop>>, reason: Stop) {
    if let Ok(mut s) = stop.lock() {
        s.get_or_insert(reason);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn requests_compute_within_their_permits_and_leave_the_other_threads_to_jobs() {
        // Regression: anonymous reads that each compute an R_g could take every compute thread.
        let jobs = Jobs::new(2).unwrap();
        assert_eq!(jobs.request_computations(), 1, "half of two threads");
        let (started_tx, started_rx) = std::sync::mpsc::channel();
        let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
        let first = {
            let jobs = jobs.clone();
            tokio::spawn(async move {
                jobs.compute_cancellable(move |_| {
                    let _ = started_tx.send(());
                    let _ = release_rx.recv_timeout(Duration::from_secs(30));
                })
                .await
            })
        };
        tokio::task::spawn_blocking(move || started_rx.recv_timeout(Duration::from_secs(30))).await.unwrap().unwrap();
        // A second request waits for the permit although a thread is free ...
        let second = jobs.compute_cancellable(|_| 2);
        tokio::pin!(second);
        assert!(tokio::time::timeout(Duration::from_millis(100), &mut second).await.is_err());
        // ... which a job's unit gets at once.
        let unit = tokio::time::timeout(Duration::from_secs(10), jobs.compute(|| 3)).await;
        assert_eq!(unit.expect("a job's unit is not starved").unwrap(), 3);
        release_tx.send(()).unwrap();
        first.await.unwrap().unwrap();
        assert_eq!(tokio::time::timeout(Duration::from_secs(10), second).await.unwrap().unwrap(), 2);
        assert_eq!(jobs.cancelled_counter().get(), 0);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_dropped_request_skips_its_queued_work_and_flags_its_running_work() {
        // A 408 (or a client that went away) left its computation running to the end.
        let jobs = Jobs::new(1).unwrap();
        let (started_tx, started_rx) = std::sync::mpsc::channel::<()>();
        let (saw_tx, saw_rx) = std::sync::mpsc::channel::<bool>();
        let running = {
            let jobs = jobs.clone();
            tokio::spawn(async move {
                jobs.compute_cancellable(move |cancel| {
                    let _ = started_tx.send(());
                    let until = std::time::Instant::now() + Duration::from_secs(30);
                    while !cancel.load(Ordering::Relaxed) && std::time::Instant::now() < until {
                        std::thread::yield_now();
                    }
                    let _ = saw_tx.send(cancel.load(Ordering::Relaxed));
                })
                .await
            })
        };
        started_rx.recv_timeout(Duration::from_secs(30)).expect("the first computation starts");
        let ran = Arc::new(AtomicBool::new(false));
        let queued = {
            let ran = ran.clone();
            jobs.compute_cancellable(move |_| ran.store(true, Ordering::Relaxed))
        };
        // The only compute thread is busy: the second computation waits, and its request times out.
        assert!(tokio::time::timeout(Duration::from_millis(50), queued).await.is_err());
        running.abort();
        let saw = tokio::task::spawn_blocking(move || saw_rx.recv_timeout(Duration::from_secs(30))).await.unwrap();
        assert_eq!(saw, Ok(true), "the running computation saw its request go");
        // The pool is free again: a new computation runs; the dropped one never did.
        assert_eq!(jobs.compute_cancellable(|_| 7).await.unwrap(), 7);
        assert!(!ran.load(Ordering::Relaxed), "queued work of a dropped request is skipped");
        assert_eq!(jobs.cancelled_counter().get(), 2);
    }
}
