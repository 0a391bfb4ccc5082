//! The constraint of eq. (10): R_a ⊆ R_g, tested on R_a's lattice points.

use crate::region::{Cancelled, Control, Region};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Outcome, Params, Scenario, interferes_at, simulate_at_with};
use rayon::prelude::*;

/// What a coverage check must find.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Only the verdict: stop at the first failing point.
    Verdict,
    /// Every failing point.
    AllFailures,
}

/// The result of a coverage check.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Whether every checked point is permissible (only meaningful for a complete check).
    pub covered: bool,
    /// Failing points — their position in the checked list, pose and outcome — in check order (just
    /// the first one in [`Mode::Verdict`]).
    pub failures: Vec<(usize, Pose, Outcome)>,
    /// Grasp simulations run.
    pub simulated: u64,
    /// Points settled without simulating (pre-check, or read from a region).
    pub looked_up: u64,
}

/// Checks that every pose of `points` (lattice coordinates and pose, in the order given: put the
/// likeliest failures first) leads to a grasp. Points found in `region` (which must share the points'
/// lattice steps) are read from it; the others are pre-checked for interference, then
/// simulated in parallel batches. In [`Mode::Verdict`] the check stops after the batch holding the
/// first failure, and reports that failure (the first in order, whatever the thread count).
pub fn check(
    scenario: &Scenario,
    points: &[([i64; 3], Pose)],
    region: Option<&Region>,
    mode: Mode,
    batch: usize,
    control: &Control<'_>,
) -> Result<Coverage, Cancelled> {
    let mut result = Coverage { covered: true, failures: Vec::new(), simulated: 0, looked_up: 0 };
    let total = points.len() as u64;
    let mut done = 0u64;
    for (chunk_index, chunk) in points.chunks(batch.max(1)).enumerate() {
        if control.cancelled() {
            return Err(Cancelled);
        }
        let outcomes: Vec<(Outcome, bool)> = chunk
            .par_iter()
            .map(|([a, b, c], pose)| {
                if let Some(i) = region.and_then(|r| r.lattice.index_of(*a, *b, *c)) {
                    return (region.unwrap().outcome(i), false);
                }
                if interferes_at(scenario, *pose) {
                    (Outcome::Interference, false)
                } else {
                    (simulate_at_with(scenario, &Params::outcome_only(), *pose).outcome, true)
                }
            })
            .collect();
        for (offset, ((_, pose), (outcome, simulated))) in chunk.iter().zip(outcomes).enumerate() {
            if simulated {
                result.simulated += 1;
            } else {
                result.looked_up += 1;
            }
            if outcome != Outcome::Grasped {
                result.covered = false;
                if mode == Mode::AllFailures || result.failures.is_empty() {
                    result.failures.push((chunk_index * batch.max(1) + offset, *pose, outcome));
                }
            }
        }
        done += chunk.len() as u64;
        (control.progress)(done, total);
        if mode == Mode::Verdict && !result.covered {
            break;
        }
    }
    Ok(result)
}
