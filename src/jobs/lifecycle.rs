//! The job lifecycle, written once: every change of a job's status is a `Transition`, applied by
//! `Held` to a job whose row lock it holds, over storage (`crate::db`) that writes what it is
//! told and decides nothing.
//!
//! ```text
//! transition           from                          to
//! start                queued                        running (one more attempt)
//! await bench          running, not awaiting         running, awaiting a proposal's outcomes
//! resume after bench   running, awaiting             queued
//! complete             running, not awaiting         completed
//! fail                 queued or running             failed
//! cancel               queued or running             cancelled
//! ```
//!
//! (`Transition::next`; a transition from anywhere else writes nothing.) Every end cancels the
//! job's open units.
//!
//! **One locking rule.** A transition runs inside the transaction that holds the job's row lock
//! ([`crate::db::jobs::lock`]), the lock planning takes: planning a search's or a design's next
//! question, storing a unit's result, failing, cancelling, a bench trial and its resumption, and a
//! search's oracle switch all take it, so that none of them sees another half done. `Held` is
//! that lock: a transition cannot be written without one.
//!
//! **Units.** A unit goes queued → running (claimed, `db::units::claim`, or created claimed under
//! the job's lock, `insert_claimed`) → done (its result stored, `store`), back to queued (given
//! back by a stopping worker, or reaped after its lease expired) or cancelled (abandoned, or its
//! job ended: every end transition cancels the job's open units). Each is one statement in
//! `db::units` guarded by the status it leaves, so that the guard and the write are one atomic
//! step; this module and the workers decide which runs.

use super::Output;
use crate::db::jobs::{self as jobs_db, Ending, JobKind, JobStatus, Locked, Oracle};
use crate::db::trials::{self, TrialRow};
use crate::db::units::{self, NewUnit, Unit, UnitKind, UnitStatus};
use crate::db::{Backend, Db, DbError, Tx, grids, notify_work, verifications};

/// A change of a job's status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Transition<'a> {
    /// A worker starts a queued job (its first plan, or the first after a resumption): one more
    /// attempt.
    Start,
    /// The job is done, with its result and the result's summary for lists (JSON).
    Complete { result: &'a str, summary: Option<&'a str> },
    /// The job cannot succeed.
    Fail { error: &'a str },
    /// A search's next question is a bench proposal (JSON): it waits for people.
    AwaitBench { proposal: &'a str },
    /// A bench proposal's outcomes are stored (or the search went back to simulation): the search
    /// is queued for its next plan.
    ResumeAfterBench,
    /// Someone cancelled the job.
    Cancel,
}

impl Transition<'_> {
    /// The status the transition takes a job in `status` (waiting for bench outcomes if
    /// `awaiting`) to, or `None` when it does not apply there (then nothing is written).
    pub(crate) fn next(&self, status: JobStatus, awaiting: bool) -> Option<JobStatus> {
        use JobStatus::{Cancelled, Completed, Failed, Queued, Running};
        match (self, status, awaiting) {
            (Transition::Start, Queued, _) => Some(Running),
            (Transition::Complete { .. }, Running, false) => Some(Completed),
            (Transition::Fail { .. }, Queued | Running, _) => Some(Failed),
            (Transition::AwaitBench { .. }, Running, false) => Some(Running),
            (Transition::ResumeAfterBench, Running, true) => Some(Queued),
            (Transition::Cancel, Queued | Running, _) => Some(Cancelled),
            _ => None,
        }
    }
}

/// A job whose row lock this transaction holds, and what the lock read of it.
pub(crate) struct Held {
    tx: Tx,
    backend: Backend,
    id: String,
    job: Locked,
}

impl Held {
    /// Locks job `id`'s row if the job exists and `keep` accepts it; otherwise ends the transaction.
    pub(crate) async fn lock_if(
        db: &Db,
        id: &str,
        keep: impl FnOnce(&Locked) -> bool,
    ) -> Result<Option<Held>, DbError> {
        let mut tx = db.begin().await?;
        match jobs_db::lock(&mut tx, db.backend(), id).await? {
            Some(job) if keep(&job) => Ok(Some(Held { tx, backend: db.backend(), id: id.to_string(), job })),
            _ => {
                tx.rollback().await?;
                Ok(None)
            }
        }
    }

    /// Locks job `id`'s row, if the job exists.
    pub(crate) async fn lock(db: &Db, id: &str) -> Result<Option<Held>, DbError> {
        Held::lock_if(db, id, |_| true).await
    }

    /// The job as locked, with the transitions applied since.
    pub(crate) fn job(&self) -> &Locked {
        &self.job
    }

    /// The transaction, for what is stored beside a transition (trials, grids, units).
    pub(crate) fn tx(&mut self) -> &mut Tx {
        &mut self.tx
    }

    /// The job's id.
    pub(crate) fn job_id(&self) -> &str {
        &self.id
    }

    /// The backend (for statements that differ on it).
    pub(crate) fn backend(&self) -> Backend {
        self.backend
    }

    /// Applies `t` if it applies to the job as it stands; returns whether it did.
    pub(crate) async fn apply(&mut self, t: Transition<'_>) -> Result<bool, DbError> {
        let Some(next) = t.next(self.job.status, self.job.awaiting) else { return Ok(false) };
        let (tx, id) = (&mut self.tx, self.id.as_str());
        match t {
            Transition::Start => jobs_db::set_started(tx, id, next).await?,
            Transition::Complete { result, summary } => {
                let ending = Ending { result: Some(result), summary, error: None };
                jobs_db::set_ended(tx, id, next, ending).await?;
            }
            Transition::Fail { error } => {
                jobs_db::set_ended(tx, id, next, Ending { error: Some(error), ..Ending::default() }).await?
            }
            Transition::AwaitBench { proposal } => jobs_db::set_awaiting(tx, id, next, Some(proposal)).await?,
            Transition::ResumeAfterBench => jobs_db::set_awaiting(tx, id, next, None).await?,
            Transition::Cancel => jobs_db::set_cancelled(tx, id, next).await?,
        }
        if !next.is_active() {
            // Queued units are never claimed; running ones stop at their next heartbeat and store
            // nothing (speculative questions still out are not needed any more).
            units::cancel_open(tx, id).await?;
        }
        self.job.status = next;
        match t {
            Transition::AwaitBench { .. } => self.job.awaiting = true,
            Transition::ResumeAfterBench => self.job.awaiting = false,
            Transition::Cancel => (self.job.awaiting, self.job.cancel_requested) = (false, true),
            _ => {}
        }
        Ok(true)
    }

    /// Writes the job's progress: units done, of, simulations, and the best so far (JSON; the
    /// stored one stays when `None`).
    pub(crate) async fn set_progress(
        &mut self,
        done: i64,
        total: i64,
        simulations: i64,
        best: Option<&str>,
    ) -> Result<(), DbError> {
        jobs_db::set_progress(&mut self.tx, &self.id, done, total, simulations, best).await
    }

    /// Counts another attempt of the job, if it is running (a unit of it was given back or taken back
    /// from a worker; a job that ended meanwhile keeps its count).
    pub(crate) async fn count_attempt(&mut self) -> Result<(), DbError> {
        if self.job.status == JobStatus::Running {
            jobs_db::count_attempt(&mut self.tx, &self.id).await?;
        }
        Ok(())
    }

    /// Commits, waking the idle workers of every process first if `wake` (work may be waiting).
    pub(crate) async fn commit(mut self, wake: bool) -> Result<(), DbError> {
        if wake {
            notify_work(&mut self.tx, self.backend).await?;
        }
        self.tx.commit().await
    }

    /// Ends the transaction without writing anything.
    pub(crate) async fn rollback(self) -> Result<(), DbError> {
        self.tx.rollback().await
    }
}

/// Whether a unit's result was stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stored {
    /// Stored.
    Yes,
    /// The claim no longer holds the unit (it expired and another worker took it over): nothing stored.
    LostLease,
    /// The job was cancelled, failed or completed meanwhile: nothing stored.
    JobEnded,
}

/// Locks a claimed unit's job, checks that it runs, and marks the unit done with `result` if the
/// claim still holds it: the start of storing what a unit made.
async fn fence(db: &Db, unit: &Unit, result: Option<&str>, simulations: i64) -> Result<Result<Held, Stored>, DbError> {
    let Some(mut held) = Held::lock_if(db, &unit.job_id, |j| j.status == JobStatus::Running).await? else {
        return Ok(Err(Stored::JobEnded));
    };
    if !units::mark_done(held.tx(), unit, result, simulations).await? {
        held.rollback().await?;
        return Ok(Err(Stored::LostLease));
    }
    Ok(Ok(held))
}

/// Stores what a unit made and what it changes of its job, in one transaction under the job's
/// lock: a range of points adds to the progress and, once the last range is in, queues the unit
/// that puts the region together; a whole region or calibration completes its job; a trial's
/// answer counts as speculative until its search takes it over; a grid is stored.
pub(super) async fn store(db: &Db, unit: &Unit, output: &Output) -> Result<Stored, DbError> {
    let (answer, simulations) = match output {
        Output::Points { result, simulations, .. } => (Some(result.as_str()), *simulations),
        Output::Trial { answer, simulations } => (Some(answer.as_str()), *simulations),
        Output::Answer { result, simulations } => (Some(result.as_str()), *simulations),
        Output::Robustness(grid) | Output::Optimum(grid) => (None, grid.simulations),
        // The job's progress carries the whole's simulations.
        Output::Region { .. } | Output::Result { .. } => (None, 0),
    };
    let mut held = match fence(db, unit, answer, simulations).await? {
        Ok(held) => held,
        Err(not) => return Ok(not),
    };
    let job = unit.job_id.as_str();
    match output {
        Output::Points { points, simulations, .. } => {
            jobs_db::add_progress(held.tx(), job, *points, *simulations).await?;
            if units::not_done(held.tx(), job, UnitKind::Points).await? == 0 {
                let finish = NewUnit { kind: UnitKind::Finish, seq: 0, payload: "{}".into() };
                units::insert_queued(held.tx(), job, &[finish]).await?;
            }
        }
        Output::Trial { simulations, .. } => units::count_speculative(held.tx(), unit, *simulations).await?,
        Output::Answer { .. } => {}
        Output::Robustness(grid) => {
            grids::insert(held.tx(), grid).await?;
        }
        Output::Optimum(grid) => {
            grids::insert_optimum_in(held.tx(), grid).await?;
        }
        Output::Region { grid, result, summary, total, simulations } => {
            grids::insert(held.tx(), grid).await?;
            held.set_progress(*total, *total, *simulations, None).await?;
            held.apply(Transition::Complete { result, summary: Some(summary) }).await?;
        }
        Output::Result { result, total, simulations } => {
            held.set_progress(*total, *total, *simulations, None).await?;
            held.apply(Transition::Complete { result, summary: None }).await?;
        }
    }
    held.commit(true).await?;
    Ok(Stored::Yes)
}

/// Fails a claimed unit's job with `error` (its computation panicked, or its stored spec is
/// invalid), if the claim still holds the unit.
pub(super) async fn fail_unit(db: &Db, unit: &Unit, error: &str) -> Result<Stored, DbError> {
    let mut held = match fence(db, unit, None, 0).await? {
        Ok(held) => held,
        Err(not) => return Ok(not),
    };
    held.apply(Transition::Fail { error }).await?;
    held.commit(true).await?;
    Ok(Stored::Yes)
}

/// Fails a job that cannot be planned (its stored spec is invalid), if it is still plannable.
pub(super) async fn fail_unplannable(db: &Db, id: &str, error: &str) -> Result<(), DbError> {
    if let Some(mut held) = Held::lock_if(db, id, Locked::plannable).await? {
        held.apply(Transition::Fail { error }).await?;
        held.commit(false).await?;
    }
    Ok(())
}

/// Fails the job of every queued unit taken back from [`units::MAX_UNIT_CRASHES`] dead workers,
/// naming the unit. Returns how many jobs.
async fn fail_poisoned(db: &Db) -> Result<u64, DbError> {
    let mut failed = 0;
    for (job_id, kind, seq, crashes) in units::poisoned(db).await? {
        let Some(mut held) = Held::lock(db, &job_id).await? else { continue };
        let error = format!(
            "its {kind} unit {seq} was running each of the {crashes} times a worker process died (killed, or out \
             of memory); it is not run again"
        );
        if held.apply(Transition::Fail { error: &error }).await? {
            failed += 1;
            tracing::warn!(job = %job_id, unit = %kind, seq, crashes, "a unit outlived its workers: its job failed");
        }
        held.commit(false).await?;
    }
    Ok(failed)
}

/// The reaper's pass: returns every unit whose lease expired to the queue, each one more attempt of
/// its job (one per job and pass, counted under the job's lock), fails the jobs of units that
/// outlived too many workers, and wakes the workers. Returns how many units.
pub(super) async fn reap(db: &Db) -> Result<u64, DbError> {
    let mut jobs = units::reap(db).await?;
    let reaped = jobs.len() as u64;
    jobs.dedup();
    for job in &jobs {
        if let Some(mut held) = Held::lock(db, job).await? {
            held.count_attempt().await?;
            held.commit(false).await?;
        }
    }
    if reaped > 0 {
        fail_poisoned(db).await?;
        let mut conn = db.pool().acquire().await?;
        notify_work(&mut conn, db.backend()).await?;
    }
    Ok(reaped)
}

/// Gives a claimed unit back to the queue (its worker is stopping, or the unit could not run for a
/// reason that passes): one more attempt of its job, counted under the job's lock with the release.
/// Returns whether the claim still held the unit.
pub(super) async fn give_back(db: &Db, unit: &Unit) -> Result<bool, DbError> {
    let Some(mut held) = Held::lock(db, &unit.job_id).await? else { return Ok(false) };
    if !units::release(held.tx(), unit, UnitStatus::Queued).await? {
        held.rollback().await?;
        return Ok(false);
    }
    held.count_attempt().await?;
    held.commit(true).await?;
    Ok(true)
}

/// With an embedded database no other process can be running its jobs: at start-up every unit left
/// running by a killed server is queued again at once (rather than after its lease expires), and
/// every job it left running counts another attempt. Returns how many jobs.
pub async fn requeue_orphans(db: &Db) -> Result<u64, DbError> {
    units::requeue_all(db).await?;
    fail_poisoned(db).await?;
    jobs_db::count_orphan_attempts(db).await
}

/// Cancels a job of `kind`: a queued, running or bench-waiting one at once. Its queued units are
/// never claimed, and its running units stop within one batch (at their next heartbeat, or at once
/// in this process through [`super::Jobs::cancel_local`]) and store nothing. Returns the status
/// after the request, or `None` for no such job.
pub async fn cancel(db: &Db, kind: JobKind, id: &str) -> Result<Option<JobStatus>, DbError> {
    if let Some(mut held) = Held::lock_if(db, id, |j| j.kind == kind).await? {
        held.apply(Transition::Cancel).await?;
        held.commit(false).await?;
    }
    jobs_db::status(db, kind, id).await
}

/// What deleting a job did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Deleted {
    /// It and everything it made (units, trials, grids) are gone.
    Yes,
    /// No such job.
    Missing,
    /// It is queued or running: it must be cancelled first.
    Active,
    /// Verifications compare with it (a region): they must be deleted first. Their ids.
    Verified(Vec<String>),
}

/// Deletes a finished job of `kind` with its units, trials and grids, unless it is still queued or
/// running or a verification compares with it. The job's row is locked first, as a verification's
/// insert locks it ([`crate::db::verifications::insert`]): a verification uploaded meanwhile either
/// is stored first (and the delete refuses) or finds the job gone; it is never deleted with it, and
/// never refused by the database's foreign key.
pub async fn delete(db: &Db, kind: JobKind, id: &str) -> Result<Deleted, DbError> {
    let Some(mut held) = Held::lock_if(db, id, |j| j.kind == kind).await? else { return Ok(Deleted::Missing) };
    if held.job().status.is_active() {
        held.rollback().await?;
        return Ok(Deleted::Active);
    }
    let ids = verifications::of_region(held.tx(), id).await?;
    if !ids.is_empty() {
        held.rollback().await?;
        return Ok(Deleted::Verified(ids));
    }
    jobs_db::remove(held.tx(), id).await?;
    held.commit(false).await?;
    Ok(Deleted::Yes)
}

/// Stores a bench trial of search `job_id` under the index of its proposal and resumes the search,
/// if it waits for bench outcomes and that trial is not stored yet: the trial and the resumption
/// are one transaction under the job's lock, so that no plan sees one without the other. Returns
/// whether it was stored.
pub async fn record_bench(db: &Db, job_id: &str, trial: &TrialRow) -> Result<bool, DbError> {
    let Some(mut held) = Held::lock_if(db, job_id, |j| j.awaiting).await? else { return Ok(false) };
    if !trials::insert_bench(held.tx(), job_id, trial).await? {
        held.rollback().await?;
        return Ok(false);
    }
    held.apply(Transition::ResumeAfterBench).await?;
    held.commit(true).await?;
    Ok(true)
}

/// Sets a search's oracle; a search waiting for bench outcomes that goes back to simulation is
/// resumed (its next plan asks the simulator).
pub async fn set_oracle(db: &Db, id: &str, oracle: Oracle) -> Result<(), DbError> {
    let Some(mut held) = Held::lock(db, id).await? else { return Ok(()) };
    jobs_db::set_oracle(held.tx(), id, oracle).await?;
    if oracle == Oracle::Simulation {
        held.apply(Transition::ResumeAfterBench).await?;
    }
    held.commit(true).await
}

#[cfg(test)]
mod tests {
    use super::Transition;
    use crate::db::jobs::JobStatus::{self, Cancelled, Completed, Failed, Queued, Running};

    const ALL: [JobStatus; 5] = [Queued, Running, Completed, Failed, Cancelled];

    #[test]
    fn an_ended_job_takes_no_transition_at_all() {
        let transitions = [
            Transition::Start,
            Transition::Complete { result: "{}", summary: None },
            Transition::Fail { error: "e" },
            Transition::AwaitBench { proposal: "{}" },
            Transition::ResumeAfterBench,
            Transition::Cancel,
        ];
        for t in transitions {
            for status in [Completed, Failed, Cancelled] {
                for awaiting in [false, true] {
                    assert_eq!(t.next(status, awaiting), None, "{t:?} from {status} (awaiting: {awaiting})");
                }
            }
        }
    }

    #[test]
    fn only_a_queued_job_starts_and_only_a_running_one_completes() {
        let starts: Vec<_> = ALL.into_iter().filter(|s| Transition::Start.next(*s, false).is_some()).collect();
        assert_eq!(starts, [Queued]);
        let complete = Transition::Complete { result: "{}", summary: None };
        let completes: Vec<_> = ALL.into_iter().filter(|s| complete.next(*s, false).is_some()).collect();
        assert_eq!(completes, [Running]);
    }

    #[test]
    fn a_search_waiting_for_the_bench_resumes_queued_and_cannot_complete_meanwhile() {
        assert_eq!(Transition::ResumeAfterBench.next(Running, true), Some(Queued));
        assert_eq!(Transition::ResumeAfterBench.next(Running, false), None);
        assert_eq!(Transition::Complete { result: "{}", summary: None }.next(Running, true), None);
        assert_eq!(Transition::AwaitBench { proposal: "{}" }.next(Running, true), None);
    }

    #[test]
    fn a_queued_or_running_job_can_always_be_cancelled_or_failed() {
        for status in [Queued, Running] {
            for awaiting in [false, true] {
                assert_eq!(Transition::Cancel.next(status, awaiting), Some(Cancelled));
                assert_eq!(Transition::Fail { error: "e" }.next(status, awaiting), Some(Failed));
            }
        }
    }
}
