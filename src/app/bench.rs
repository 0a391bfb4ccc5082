//! A bench's answer to a search's proposal: the physical grasps are checked against the proposal
//! they answer (its trial, each of its R_a points once), made into the trial they decide, and stored
//! through the job lifecycle, which resumes the search.

use super::AppError;
use crate::db::Db;
use crate::db::jobs::{Job, Oracle};
use crate::db::trials::TrialRow;
use crate::jobs::Jobs;
use crate::jobs::model::Proposal;
use crate::spec::SearchSpec;
use grasplab_sim::geometry::Pose;
use std::sync::Arc;

/// How far (m, rad) an answered pose may lie from the proposed R_a point it answers: the proposal's
/// coordinates are printed decimals of the lattice's points, read back.
const POSE_MATCH: f64 = 1e-9;

/// One physical grasp of a bench answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchGrasp {
    /// The object's initial pose; `theta` is 0 for a 2-D R_a.
    pub pose: Pose,
    /// Whether the planned grasp was reached.
    pub success: bool,
}

/// The proposal search `job` waits for, or `NotFound` when it waits for none.
pub fn awaited(job: &Job) -> Result<Proposal, AppError> {
    Proposal::stored(job.awaiting.as_deref())
        .ok_or_else(|| AppError::NotFound(format!("search job {} waits for no bench outcomes", job.id)))
}

/// Records the bench's `grasps` as trial `trial_index` of search `job` and wakes the workers, which
/// plan its next question. Returns the stored trial and the search's spec (to describe the trial).
///
/// Refused: an answer to another trial than the one proposed, or to a trial stored already
/// (conflicts); a coordinate that is not a finite number, a pose listed twice (a success and a
/// failure would hide each other), and a proposed point left untried while none failed (invalid:
/// a trial stops at its first failure, so only a failing trial may leave points out).
pub async fn answer_proposal(
    db: &Db,
    jobs: &Jobs,
    job: &Job,
    trial_index: i64,
    grasps: &[BenchGrasp],
) -> Result<(TrialRow, Arc<SearchSpec>), AppError> {
    let proposal = awaited(job)?;
    if proposal.trial_index != trial_index {
        return Err(AppError::Conflict(format!("the proposal is for trial {}", proposal.trial_index)));
    }
    for (k, g) in grasps.iter().enumerate() {
        if !(g.pose.x.is_finite() && g.pose.y.is_finite() && g.pose.theta.is_finite()) {
            return Err(AppError::field(format!("/outcomes/{k}"), "coordinates must be finite numbers"));
        }
    }
    let repeats: Vec<_> = crate::spec::repeated_poses(grasps.iter().map(|g| g.pose))
        .into_iter()
        .map(|(k, j)| crate::spec::repeated_pose_error("/outcomes", k, j))
        .collect();
    if !repeats.is_empty() {
        return Err(AppError::Invalid(repeats));
    }
    let spec = jobs.spec::<SearchSpec>(job).await?;
    let failed = failed_points(&proposal, &spec, grasps)?;
    let row = TrialRow {
        trial_index,
        strategy: proposal.strategy as i64,
        params: crate::spec::json::to_string(&proposal.params),
        feasible: failed.is_empty(),
        time: proposal.time,
        failed_points: crate::spec::json::to_string(&failed),
        simulations: grasps.len() as i64,
        seconds: 0.0,
        oracle: Oracle::Bench,
    };
    if !crate::jobs::lifecycle::record_bench(db, &job.id, &row).await? {
        return Err(AppError::Conflict(format!("trial {trial_index} is already stored")));
    }
    jobs.notify();
    Ok((row, spec))
}

/// The proposed R_a points (by index) whose grasp failed; every proposed point must have been tried
/// unless one failed.
fn failed_points(proposal: &Proposal, spec: &SearchSpec, grasps: &[BenchGrasp]) -> Result<Vec<usize>, AppError> {
    let answer_at = |p: Pose| {
        grasps.iter().find(|g| {
            (g.pose.x - p.x).abs() <= POSE_MATCH
                && (g.pose.y - p.y).abs() <= POSE_MATCH
                && (g.pose.theta - p.theta).abs() <= POSE_MATCH
        })
    };
    let mut failed = Vec::new();
    let mut missing = None;
    for &i in &proposal.point_indices {
        let pose = spec.problem.ra_points[i].1;
        match answer_at(pose) {
            Some(g) if !g.success => failed.push(i),
            Some(_) => {}
            None => {
                missing.get_or_insert(pose);
            }
        }
    }
    match missing {
        Some(pose) if failed.is_empty() => Err(AppError::field(
            "/outcomes",
            format!("every proposed point must be tried unless one fails; ({}, {}) is missing", pose.x, pose.y),
        )),
        _ => Ok(failed),
    }
}
