//! The workers of a process: each claims a queued unit or plans one, runs it on the compute pool
//! under a heartbeat that renews its lease, and stores its result fenced by its claim; a reaper
//! returns the units of dead workers to the queue; on PostgreSQL a `LISTEN` connection wakes idle
//! workers.

use super::lifecycle::{self, Stored};
use super::{Failure, JobConfig, Jobs, Plan, UnitLabels, UnitRun, calibration, design, region, search};
use crate::db::jobs::{self as jobs_db, JobKind};
use crate::db::units::{self, Unit, UnitKind};
use crate::db::{Backend, Db};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::watch;

/// Longest wait between two heartbeats of a unit, whatever the lease: cancellations asked through
/// another process are seen this soon.
const HEARTBEAT_MAX: Duration = Duration::from_secs(1);

/// Why a unit's computation stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Cancel,
    Interrupt,
    LostLease,
    Shutdown,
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

impl Jobs {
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
                    JobKind::Region => region::plan(self, db, &job).await?,
                    JobKind::Calibration => calibration::plan(self, db, &job).await?,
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
                match with_retries(|| lifecycle::store(db, &unit, &output)).await {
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
                    Some(Stop::Shutdown) => lifecycle::give_back(db, &unit).await,
                    Some(Stop::Cancel) | Some(Stop::Interrupt) | None => units::abandon(db, &unit).await,
                };
                if let Err(e) = done {
                    tracing::warn!(job = %job, error = %e, "recording a stopped unit failed; its lease will expire");
                }
            }
            Err(Failure::Job(error)) => {
                tracing::warn!(job = %job, %error, "job failed");
                if let Err(e) = lifecycle::fail_unit(db, &unit, &error).await {
                    tracing::error!(job = %job, error = %e, "recording the failure failed");
                }
            }
            Err(Failure::Transient(e)) => {
                tracing::warn!(job = %job, error = format!("{e:#}"), "a unit could not run; it goes back to the queue");
                if let Err(e) = lifecycle::give_back(db, &unit).await {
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
            match lifecycle::reap(&db).await {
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
