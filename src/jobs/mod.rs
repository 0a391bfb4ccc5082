//! The worker pool: claims queued jobs under a lease, runs them on the rayon pool (never on tokio's
//! threads), stores every trial and grid as it comes, and gives the job back or finishes it.
//!
//! A job's computation runs on a rayon thread and talks to its worker over a channel: progress,
//! trials and grids flow to the worker, which writes them (fenced by the lease, so a worker that lost
//! its lease writes nothing); a cancellation flag flows the other way and is checked between batches.
//! A heartbeat extends the lease and notices cancellation and interruption requests made by any
//! process. A job killed mid-run is claimed again once its lease expires (at once on an embedded
//! database) and resumes from its stored trials: searches replay them, regions start over.

mod region;
mod search;

pub(crate) use region::region_from_grid;
pub(crate) use search::outcome_of;

use crate::db::jobs::{Job, JobKind};
use crate::db::{Db, jobs as jobs_db};
use prometheus_client::metrics::counter::Counter;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{Notify, mpsc, oneshot, watch};

/// How the worker pool runs.
#[derive(Debug, Clone, Copy)]
pub struct JobConfig {
    /// Jobs run at once by this process.
    pub workers: usize,
    /// How long a claim lasts without a heartbeat.
    pub lease: Duration,
    /// How often idle workers look for jobs when not woken.
    pub poll: Duration,
}

/// The shared compute pool and the registry of jobs running in this process.
#[derive(Clone)]
pub struct Jobs {
    inner: Arc<Inner>,
}

struct Inner {
    pool: rayon::ThreadPool,
    notify: Notify,
    /// Cancellation flags of the jobs this process runs, by job id (a std mutex: never held across
    /// an await).
    running: Mutex<HashMap<String, Arc<AtomicBool>>>,
    /// Grasp simulations run by jobs of this process, for metrics.
    simulations: Counter,
}

impl std::fmt::Debug for Jobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Jobs").field("threads", &self.inner.pool.current_num_threads()).finish_non_exhaustive()
    }
}

/// Why a computation stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Cancel,
    Interrupt,
    LostLease,
    Shutdown,
}

/// Why a computation's reports ended without a final event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Drained {
    /// A trial or grid could not be stored even after retries; the computation is abandoned.
    StoreFailed,
    /// The computation ended without a word: it panicked.
    Vanished,
}

/// What a computation reports to its worker.
#[derive(Debug)]
pub(crate) enum Event {
    /// Units done of all, simulations so far, best strategy so far (JSON).
    Progress { done: i64, total: i64, simulations: i64, best: Option<String> },
    /// A trial to store.
    Trial(crate::db::trials::TrialRow),
    /// A grid to store.
    Grid(crate::db::grids::GridRow),
    /// A search waits for bench outcomes on this proposal (JSON).
    Awaiting(String),
    /// The result document (JSON), or why it failed.
    Done(Result<String, String>),
    /// The cancellation flag stopped it.
    Stopped,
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
        Ok(Jobs {
            inner: Arc::new(Inner {
                pool,
                notify: Notify::new(),
                running: Mutex::new(HashMap::new()),
                simulations: Counter::default(),
            }),
        })
    }

    /// Compute threads.
    pub fn threads(&self) -> usize {
        self.inner.pool.current_num_threads()
    }

    /// Wakes an idle worker: a job was queued.
    pub fn notify(&self) {
        self.inner.notify.notify_one();
    }

    /// Jobs running in this process.
    pub fn running(&self) -> usize {
        self.inner.running.lock().map_or(0, |m| m.len())
    }

    /// Simulations run by this process's jobs.
    pub fn simulations(&self) -> u64 {
        self.inner.simulations.get()
    }

    /// The counter behind [`Jobs::simulations`], for the metrics registry.
    pub fn simulation_counter(&self) -> Counter {
        self.inner.simulations.clone()
    }

    /// Stops a job this process runs (its worker then records the cancellation).
    pub fn cancel_local(&self, id: &str) {
        if let Some(flag) = self.inner.running.lock().ok().and_then(|m| m.get(id).cloned()) {
            flag.store(true, Ordering::Relaxed);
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

    /// Starts `config.workers` workers; they stop when `shutdown` turns true, giving running jobs back.
    pub fn start(
        &self,
        db: Db,
        config: JobConfig,
        shutdown: watch::Receiver<bool>,
    ) -> Vec<tokio::task::JoinHandle<()>> {
        (0..config.workers)
            .map(|i| {
                let jobs = self.clone();
                let db = db.clone();
                let mut shutdown = shutdown.clone();
                let owner = format!("{}-{}-w{i}", std::process::id(), uuid::Uuid::new_v4().simple());
                tokio::spawn(async move {
                    loop {
                        if *shutdown.borrow() {
                            return;
                        }
                        match jobs_db::claim(&db, &owner, config.lease.as_millis() as i64).await {
                            Ok(Some(job)) => jobs.run(&db, job, &owner, config, shutdown.clone()).await,
                            Ok(None) => {
                                tokio::select! {
                                    _ = jobs.inner.notify.notified() => {}
                                    _ = tokio::time::sleep(config.poll) => {}
                                    _ = shutdown.changed() => {}
                                }
                            }
                            Err(e) => {
                                tracing::warn!(error = %e, "claiming a job failed");
                                tokio::time::sleep(config.poll).await;
                            }
                        }
                    }
                })
            })
            .collect()
    }

    async fn run(&self, db: &Db, job: Job, owner: &str, config: JobConfig, mut shutdown: watch::Receiver<bool>) {
        let id = job.id.clone();
        tracing::info!(job = %id, kind = job.kind.as_str(), attempt = job.attempts, "job claimed");
        let flag = Arc::new(AtomicBool::new(false));
        if let Ok(mut m) = self.inner.running.lock() {
            m.insert(id.clone(), flag.clone());
        }
        let stop = Arc::new(Mutex::new(None::<Stop>));
        let heartbeat = {
            let (db, id, owner, flag, stop) = (db.clone(), id.clone(), owner.to_string(), flag.clone(), stop.clone());
            tokio::spawn(async move {
                let every = config.lease / 3;
                loop {
                    tokio::select! {
                        _ = tokio::time::sleep(every) => {}
                        _ = shutdown.changed() => {
                            set_stop(&stop, Stop::Shutdown);
                            flag.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                    match jobs_db::heartbeat(&db, &id, &owner, config.lease.as_millis() as i64).await {
                        Ok(Some((cancel, interrupt))) => {
                            if cancel || interrupt {
                                set_stop(&stop, if cancel { Stop::Cancel } else { Stop::Interrupt });
                                flag.store(true, Ordering::Relaxed);
                            }
                        }
                        Ok(None) => {
                            set_stop(&stop, Stop::LostLease);
                            flag.store(true, Ordering::Relaxed);
                            return;
                        }
                        Err(e) => tracing::warn!(job = %id, error = %e, "heartbeat failed"),
                    }
                }
            })
        };
        let (tx, rx) = mpsc::channel(256);
        let spawned = match job.kind {
            JobKind::Region => region::spawn(self, job.clone(), flag.clone(), tx),
            JobKind::Search => search::spawn(self, db, job.clone(), flag.clone(), tx).await,
        };
        let outcome = match spawned {
            Ok(()) => match self.drain(db, &id, owner, rx).await {
                Ok(end) => Some(end),
                Err(Drained::StoreFailed) => {
                    // Stop, and let the next claim replay from what was stored, so that trial
                    // numbers never skip.
                    set_stop(&stop, Stop::Interrupt);
                    flag.store(true, Ordering::Relaxed);
                    None
                }
                Err(Drained::Vanished) => Some(Event::Done(Err("the computation panicked".into()))),
            },
            Err(e) => Some(Event::Done(Err(format!("{e:#}")))),
        };
        heartbeat.abort();
        if let Ok(mut m) = self.inner.running.lock() {
            m.remove(&id);
        }
        // A cancellation asked through this process's API sets the flag directly.
        let reason = *stop.lock().expect("stop lock");
        let written = match outcome {
            Some(Event::Done(Ok(result))) => jobs_db::finish(db, &id, owner, "completed", Some(&result), None).await,
            Some(Event::Done(Err(error))) => {
                tracing::warn!(job = %id, %error, "job failed");
                jobs_db::finish(db, &id, owner, "failed", None, Some(&error)).await
            }
            Some(Event::Awaiting(proposal)) => jobs_db::release(db, &id, owner, Some(&proposal)).await,
            Some(Event::Stopped) | None => match reason {
                Some(Stop::LostLease) => Ok(false),
                Some(Stop::Interrupt) | Some(Stop::Shutdown) => jobs_db::release(db, &id, owner, None).await,
                Some(Stop::Cancel) | None => jobs_db::finish(db, &id, owner, "cancelled", None, None).await,
            },
            Some(_) => Ok(false),
        };
        match written {
            Ok(true) => tracing::info!(job = %id, "job left the worker"),
            Ok(false) => tracing::warn!(job = %id, "the job's lease was lost; another worker owns it now"),
            Err(e) => tracing::error!(job = %id, error = %e, "recording the job's end failed"),
        }
    }

    /// Stores what the computation reports until it ends; returns its final event.
    async fn drain(&self, db: &Db, id: &str, owner: &str, mut rx: mpsc::Receiver<Event>) -> Result<Event, Drained> {
        let mut last_progress = std::time::Instant::now() - Duration::from_secs(1);
        let mut pending: Option<Event> = None;
        while let Some(event) = rx.recv().await {
            match event {
                Event::Progress { .. } => {
                    // Progress is frequent: write it at most five times a second.
                    if last_progress.elapsed() >= Duration::from_millis(200) {
                        self.write_progress(db, id, owner, &event).await;
                        last_progress = std::time::Instant::now();
                        pending = None;
                    } else {
                        pending = Some(event);
                    }
                }
                Event::Trial(t) => {
                    self.inner.simulations.inc_by(t.simulations.max(0) as u64);
                    if let Err(e) = with_retries(|| crate::db::trials::insert(db, id, Some(owner), &t)).await {
                        tracing::error!(job = %id, error = %e, "storing a trial failed; the job goes back to the queue");
                        return Err(Drained::StoreFailed);
                    }
                }
                Event::Grid(g) => {
                    self.inner.simulations.inc_by(g.simulations.max(0) as u64);
                    if let Err(e) = with_retries(|| crate::db::grids::insert(db, owner, &g)).await {
                        tracing::error!(job = %id, error = %e, "storing a grid failed; the job goes back to the queue");
                        return Err(Drained::StoreFailed);
                    }
                }
                end @ (Event::Done(_) | Event::Stopped | Event::Awaiting(_)) => {
                    if let Some(p) = pending.take() {
                        self.write_progress(db, id, owner, &p).await;
                    }
                    return Ok(end);
                }
            }
        }
        Err(Drained::Vanished)
    }

    async fn write_progress(&self, db: &Db, id: &str, owner: &str, event: &Event) {
        if let Event::Progress { done, total, simulations, best } = event {
            if let Err(e) = jobs_db::progress(db, id, owner, *done, *total, *simulations, best.as_deref()).await {
                tracing::warn!(job = %id, error = %e, "storing progress failed");
            }
        }
    }

    pub(crate) fn spawn_compute(&self, work: impl FnOnce() + Send + 'static) {
        self.inner.pool.spawn(work);
    }
}

/// Attempts at a write before a job gives up on it.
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
