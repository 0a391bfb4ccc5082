//! Queuing a job: a region, a search, a calibration or a design. Each kind's document is validated
//! here once ([`Submission::region`], …), its worst-case simulations are checked against the budget,
//! and [`submit`] stores it as validated, with an idempotency key when the caller gave one.

use super::AppError;
use crate::db::Db;
use crate::db::jobs::{self as jobs_db, JobKind, JobStatus, NewJob, Oracle};
use crate::jobs::Jobs;
use crate::spec::{CalibrationJobDoc, DesignSpecDoc, RegionSpecDoc, SearchSpecDoc};

/// Simulations a calibration runs per trial: the profile grid, about 40 refinement steps, and the
/// before and after agreements (the budget check's estimate).
const CALIBRATION_REFINEMENT_STEPS: u64 = 42;

/// The most simulations one job may run (`--max-job-cost`): a job whose worst case exceeds it is
/// refused before it is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget(pub u64);

impl Budget {
    /// Refuses a job of up to `cost` simulations beyond the budget, at `pointer`, saying what the
    /// cost counts.
    fn check(self, pointer: &str, cost: u64, what: &str) -> Result<(), AppError> {
        if cost > self.0 {
            return Err(AppError::field(
                pointer,
                format!(
                    "the job would run up to {cost} simulations ({what}); the budget is {} (--max-job-cost)",
                    self.0
                ),
            ));
        }
        Ok(())
    }
}

/// A validated job, ready to be stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Submission {
    kind: JobKind,
    /// The document as validated (JSON).
    spec: String,
    /// Its units of progress in all (lattice points, trials, profile steps, (hand, part) pairs).
    total: i64,
    /// Who answers its trials.
    oracle: Oracle,
    /// A name for people.
    pub name: String,
    /// The same key makes one job; reused with another document, a conflict.
    pub idempotency_key: Option<String>,
}

impl Submission {
    fn new(kind: JobKind, spec: String, total: i64) -> Self {
        Submission { kind, spec, total, oracle: Oracle::Simulation, name: String::new(), idempotency_key: None }
    }

    /// A region job: R_g on the spec's lattice.
    pub fn region(doc: &RegionSpecDoc, budget: Budget) -> Result<Self, AppError> {
        let spec = doc.validate()?;
        budget.check("/lattice", spec.cost(), "lattice points and R_a points off the lattice, under each model")?;
        Ok(Submission::new(JobKind::Region, crate::spec::json::to_string(doc), spec.lattice.len() as i64))
    }

    /// A search job, its trials answered by `oracle`.
    pub fn search(doc: &SearchSpecDoc, oracle: Oracle, budget: Budget) -> Result<Self, AppError> {
        let spec = doc.validate()?;
        let total = spec.max_trials.min(spec.problem.space.len()) as i64;
        budget.check("/space", spec.cost(), "trials times R_a points under each model, and the tie-breaking R_g")?;
        Ok(Submission { oracle, ..Submission::new(JobKind::Search, crate::spec::json::to_string(doc), total) })
    }

    /// A calibration job.
    pub fn calibration(job: &CalibrationJobDoc, budget: Budget) -> Result<Self, AppError> {
        let spec = job.validate()?;
        let trials: u64 = spec.groups.iter().map(|g| g.observations.len() as u64).sum();
        let cost = trials.saturating_mul(spec.settings.grid as u64 + CALIBRATION_REFINEMENT_STEPS);
        budget.check("/bench", cost, "trials × profile steps")?;
        let total = spec.settings.grid as i64 + 2;
        Ok(Submission::new(JobKind::Calibration, crate::spec::json::to_string(job), total))
    }

    /// A design job: one (hand, part) search per pair at most, each within the budget's share.
    pub fn design(doc: &DesignSpecDoc, budget: Budget) -> Result<Self, AppError> {
        let spec = doc.validate()?;
        let cost = spec.specs.iter().flatten().map(|s| s.cost()).fold(0u64, u64::saturating_add);
        budget.check(
            "/hands",
            cost,
            "every (hand, part) search: its trials times R_a points under each model, and its tie-breaking R_g",
        )?;
        let pairs = (spec.hands.len() * spec.parts.len()) as i64;
        Ok(Submission::new(JobKind::Design, crate::spec::json::to_string(doc), pairs))
    }

    /// The job's kind.
    pub fn kind(&self) -> JobKind {
        self.kind
    }
}

/// A job stored (or found under its idempotency key).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Accepted {
    /// Its kind.
    pub kind: JobKind,
    /// Its id.
    pub id: String,
    /// Where it is in its life.
    pub status: JobStatus,
}

/// Stores a validated job and wakes this process's workers.
pub async fn submit(db: &Db, jobs: &Jobs, s: &Submission) -> Result<Accepted, AppError> {
    let id = uuid::Uuid::new_v4().to_string();
    let new = NewJob {
        id: &id,
        kind: s.kind,
        name: &s.name,
        spec: &s.spec,
        oracle: s.oracle,
        total: s.total,
        idempotency_key: s.idempotency_key.as_deref(),
    };
    let stored = match jobs_db::insert(db, &new).await? {
        jobs_db::Inserted::New(id) | jobs_db::Inserted::Existing(id) => id,
        jobs_db::Inserted::Conflict(other) => {
            return Err(AppError::Conflict(format!(
                "the Idempotency-Key was used for job {other} with a different request; send a new key for a new job"
            )));
        }
    };
    jobs.notify();
    let status = jobs_db::get(db, s.kind, &stored).await?.map_or(JobStatus::Queued, |j| j.status);
    Ok(Accepted { kind: s.kind, id: stored, status })
}
