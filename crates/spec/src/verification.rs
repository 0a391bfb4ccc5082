//! Bench verification (the paper's section IV-B and Fig. 14): physical grasp outcomes checked against a
//! simulated R_g, and any two sets of verdicts on initial poses compared side by side.
//!
//! A bench pose on the region's lattice takes the simulated cell's outcome; a pose off the lattice is
//! simulated on its own with the region's scenario, so uploads need not match the lattice (the paper
//! tested a 2 mm grid against a 0.5 mm region). Poses where the simulation finds interference are
//! excluded from the agreement, as the paper leaves them out of Fig. 14.
//!
//! Each fingertip label may have a model of its own (the paper's bearing and normal fingertips differ
//! by their friction, Fig. 14 (a) and (b)): an outcome whose label has one is simulated with that
//! model, every other outcome is compared with the region's.

use crate::BenchOutcome;
use crate::simulate_until;
use grasplab_search::agreement::{Confusion, Verdict, lattice_index};
use grasplab_search::{Lattice, Region};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Outcome, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// Most disagreeing poses listed in an agreement (the counts cover all).
pub const MAX_LISTED: usize = 1000;

/// A bench outcome with its simulated counterpart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CheckedOutcome {
    /// Initial x (m).
    pub x: f64,
    /// Initial y (m).
    pub y: f64,
    /// Initial orientation (rad).
    pub theta: f64,
    /// Whether the physical grasp succeeded.
    pub success: bool,
    /// The fingertip label (empty when not given).
    pub fingertip: String,
    /// Notes.
    pub notes: String,
    /// The simulated outcome from this pose.
    pub simulated: String,
    /// Whether the pose is a lattice point of the region (else it was simulated on its own).
    pub on_lattice: bool,
    /// Whether simulation and bench agree (null when the simulation excludes the pose).
    pub agrees: Option<bool>,
    /// The fingertip label whose model simulated this pose; empty for the region's own model.
    #[serde(default)]
    pub model: String,
}

/// The index of `pose` in `lattice`, if it is a lattice point.
pub fn lattice_point(lattice: &Lattice, pose: &Pose) -> Option<usize> {
    let a = lattice_index(pose.x, lattice.x.step)?;
    let b = lattice_index(pose.y, lattice.y.step)?;
    let c = match lattice.theta {
        Some(t) => lattice_index(pose.theta, t.step)?,
        None if pose.theta.abs() <= grasplab_search::agreement::SAME_POSE => 0,
        None => return None,
    };
    lattice.index_of(a, b, c)
}

/// The verdict of a simulated outcome.
pub fn verdict_of(outcome: Outcome) -> Verdict {
    match outcome {
        Outcome::Grasped => Verdict::Success,
        Outcome::Interference => Verdict::Excluded,
        _ => Verdict::Failure,
    }
}

/// Pairs every bench outcome with the simulated outcome from its pose (simulating off-lattice poses in
/// parallel on the current rayon pool).
///
/// `models` maps fingertip labels to the scenario of their own fingertips (see the module docs).
pub fn check(
    region: &Region,
    scenario: &Scenario,
    models: &BTreeMap<String, Scenario>,
    outcomes: &[BenchOutcome],
    cancel: &AtomicBool,
) -> Vec<CheckedOutcome> {
    outcomes
        .par_iter()
        .map(|o| {
            let model = models.get_key_value(&o.fingertip);
            let index = if model.is_some() { None } else { lattice_point(&region.lattice, &o.pose) };
            // Once the caller has gone, the poses left are not simulated and the one running stops
            // at its next step: the result is dropped.
            let simulated = match (index, model) {
                (Some(i), _) => region.outcome(i),
                _ if cancel.load(Ordering::Relaxed) => Outcome::Timeout,
                (None, Some((_, s))) => simulate_until(s, o.pose, cancel).outcome,
                (None, None) => simulate_until(scenario, o.pose, cancel).outcome,
            };
            let agrees = match verdict_of(simulated) {
                Verdict::Excluded => None,
                v => Some(v == Verdict::of(o.success)),
            };
            CheckedOutcome {
                x: o.pose.x,
                y: o.pose.y,
                theta: o.pose.theta,
                success: o.success,
                fingertip: o.fingertip.clone(),
                notes: o.notes.clone(),
                simulated: simulated.name().to_string(),
                on_lattice: index.is_some(),
                agrees,
                model: model.map(|(label, _)| label.clone()).unwrap_or_default(),
            }
        })
        .collect()
}

/// Counts of a confusion matrix with its rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct AgreementCounts {
    /// Poses compared (not excluded).
    pub compared: u64,
    /// Poses excluded (interference at t = 0 in the simulation, or not in both sides).
    pub excluded: u64,
    /// Simulated permissible, bench success.
    pub true_positive: u64,
    /// Simulated permissible, bench failure.
    pub false_positive: u64,
    /// Simulated not permissible, bench failure.
    pub true_negative: u64,
    /// Simulated not permissible, bench success.
    pub false_negative: u64,
    /// (TP + TN) / compared.
    pub accuracy: f64,
    /// TP / (TP + FP + FN): the overlap of the two permissible sets.
    pub iou: f64,
    /// TP / (TP + FP).
    pub precision: f64,
    /// TP / (TP + FN).
    pub recall: f64,
}

impl From<Confusion> for AgreementCounts {
    fn from(c: Confusion) -> Self {
        AgreementCounts {
            compared: c.compared(),
            excluded: c.excluded,
            true_positive: c.true_positive,
            false_positive: c.false_positive,
            true_negative: c.true_negative,
            false_negative: c.false_negative,
            accuracy: c.accuracy(),
            iou: c.iou(),
            precision: c.precision(),
            recall: c.recall(),
        }
    }
}

/// How a bench run agrees with the simulation (docs/formats/bench.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct AgreementDoc {
    /// Poses uploaded.
    pub points: u64,
    /// Poses off the region's lattice, simulated on their own.
    pub simulated_off_lattice: u64,
    /// Over all fingertips.
    #[serde(flatten)]
    pub counts: AgreementCounts,
    /// Per fingertip label, when the upload names fingertips (Fig. 14 (a) and (b)).
    pub by_fingertip: BTreeMap<String, AgreementCounts>,
    /// Poses where they disagree, `[x, y]` or `[x, y, theta]` (at most 1000).
    pub disagreements: Vec<Vec<f64>>,
}

/// The agreement of checked outcomes.
pub fn agreement(checked: &[CheckedOutcome], with_theta: bool) -> AgreementDoc {
    let mut all = Confusion::default();
    let mut tips: BTreeMap<String, Confusion> = BTreeMap::new();
    let mut disagreements = Vec::new();
    for c in checked {
        let predicted = match c.agrees {
            None => Verdict::Excluded,
            Some(_) => Verdict::of(c.simulated == Outcome::Grasped.name()),
        };
        let observed = Verdict::of(c.success);
        if all.add(predicted, observed) && disagreements.len() < MAX_LISTED {
            disagreements.push(if with_theta { vec![c.x, c.y, c.theta] } else { vec![c.x, c.y] });
        }
        if !c.fingertip.is_empty() {
            tips.entry(c.fingertip.clone()).or_default().add(predicted, observed);
        }
    }
    AgreementDoc {
        points: checked.len() as u64,
        simulated_off_lattice: checked.iter().filter(|c| !c.on_lattice).count() as u64,
        counts: all.into(),
        by_fingertip: tips.into_iter().map(|(k, v)| (k, v.into())).collect(),
        disagreements,
    }
}

/// One side of a comparison: a verdict per pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Side {
    /// The verdicts.
    pub verdicts: Vec<(Pose, Verdict)>,
    /// Whether poses carry an orientation worth reporting.
    pub with_theta: bool,
}

impl Side {
    /// The verdicts of a region's cells.
    pub fn of_region(region: &Region) -> Side {
        Side {
            verdicts: (0..region.lattice.len())
                .map(|i| (region.lattice.pose(i), verdict_of(region.outcome(i))))
                .collect(),
            with_theta: region.lattice.theta.is_some(),
        }
    }

    /// The bench verdicts of a verification (poses the simulation excludes stay excluded).
    pub fn of_bench(checked: &[CheckedOutcome], with_theta: bool) -> Side {
        Side {
            verdicts: checked
                .iter()
                .map(|c| {
                    let v = if c.agrees.is_none() { Verdict::Excluded } else { Verdict::of(c.success) };
                    (Pose::new(c.x, c.y, c.theta), v)
                })
                .collect(),
            with_theta,
        }
    }
}

/// Two sides compared on the poses they share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ComparisonCounts {
    /// Poses of the first side.
    pub a_points: u64,
    /// Poses of the second side.
    pub b_points: u64,
    /// Poses both sides hold.
    pub shared: u64,
    /// On the shared poses, the first read as the prediction and the second as the observation.
    pub agreement: AgreementCounts,
    /// Shared poses permissible in the first only.
    pub only_a: Vec<Vec<f64>>,
    /// Shared poses permissible in the second only.
    pub only_b: Vec<Vec<f64>>,
}

/// Compares two sides on the poses both hold (matched within [`grasplab_search::agreement::SAME_POSE`]).
pub fn compare(a: &Side, b: &Side) -> ComparisonCounts {
    // Index b by rounded coordinates: poses are lattice points or uploads, and exact matching within
    // SAME_POSE after rounding to 1e-9 m finds the same ones as a pairwise search.
    let key = |p: &Pose| ((p.x * 1e9).round() as i64, (p.y * 1e9).round() as i64, (p.theta * 1e9).round() as i64);
    let mut index: std::collections::HashMap<(i64, i64, i64), Verdict> = std::collections::HashMap::new();
    for (p, v) in &b.verdicts {
        index.insert(key(p), *v);
    }
    let with_theta = a.with_theta || b.with_theta;
    let mut confusion = Confusion::default();
    let (mut shared, mut only_a, mut only_b) = (0, Vec::new(), Vec::new());
    for (p, va) in &a.verdicts {
        let Some(vb) = index.get(&key(p)) else { continue };
        shared += 1;
        let point = if with_theta { vec![p.x, p.y, p.theta] } else { vec![p.x, p.y] };
        if confusion.add(*va, *vb) {
            match va {
                Verdict::Success if only_a.len() < MAX_LISTED => only_a.push(point),
                Verdict::Failure if only_b.len() < MAX_LISTED => only_b.push(point),
                _ => {}
            }
        }
    }
    ComparisonCounts {
        a_points: a.verdicts.len() as u64,
        b_points: b.verdicts.len() as u64,
        shared,
        agreement: confusion.into(),
        only_a,
        only_b,
    }
}
