//! Agreement between two verdicts on the same initial poses: a simulated R_g against bench trials
//! (the paper's Fig. 14), or any two regions or bench runs against each other.
//!
//! Each side says, per pose, whether the planned grasp succeeds; poses either side excludes (a finger
//! overlapping the object at t = 0 cannot be tried, and the paper leaves them out of Fig. 14) are
//! counted apart. The first side is read as the prediction and the second as the observation, so a
//! *false positive* is a pose the prediction calls permissible where the observation failed.

use grasplab_sim::geometry::Pose;

/// What one side says about one pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The grasp succeeds from this pose.
    Success,
    /// It does not.
    Failure,
    /// The pose is not compared (interference at t = 0, or not tested).
    Excluded,
}

impl Verdict {
    /// The verdict of a success flag.
    pub fn of(success: bool) -> Self {
        if success { Verdict::Success } else { Verdict::Failure }
    }
}

/// A confusion matrix, prediction against observation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Confusion {
    /// Both succeed.
    pub true_positive: u64,
    /// Predicted success, observed failure.
    pub false_positive: u64,
    /// Both fail.
    pub true_negative: u64,
    /// Predicted failure, observed success.
    pub false_negative: u64,
    /// Poses either side excludes.
    pub excluded: u64,
}

impl Confusion {
    /// Counts one pose; returns whether the two sides disagree on it.
    pub fn add(&mut self, predicted: Verdict, observed: Verdict) -> bool {
        match (predicted, observed) {
            (Verdict::Excluded, _) | (_, Verdict::Excluded) => {
                self.excluded += 1;
                false
            }
            (Verdict::Success, Verdict::Success) => {
                self.true_positive += 1;
                false
            }
            (Verdict::Success, Verdict::Failure) => {
                self.false_positive += 1;
                true
            }
            (Verdict::Failure, Verdict::Failure) => {
                self.true_negative += 1;
                false
            }
            (Verdict::Failure, Verdict::Success) => {
                self.false_negative += 1;
                true
            }
        }
    }

    /// Poses compared (not excluded).
    pub fn compared(&self) -> u64 {
        self.true_positive + self.false_positive + self.true_negative + self.false_negative
    }

    /// The fraction of compared poses on which the sides agree (1 when nothing was compared).
    pub fn accuracy(&self) -> f64 {
        ratio(self.true_positive + self.true_negative, self.compared())
    }

    /// Intersection over union of the two permissible sets (1 when both are empty).
    pub fn iou(&self) -> f64 {
        ratio(self.true_positive, self.true_positive + self.false_positive + self.false_negative)
    }

    /// The fraction of predicted successes observed (1 when nothing was predicted to succeed).
    pub fn precision(&self) -> f64 {
        ratio(self.true_positive, self.true_positive + self.false_positive)
    }

    /// The fraction of observed successes predicted (1 when nothing was observed to succeed).
    pub fn recall(&self) -> f64 {
        ratio(self.true_positive, self.true_positive + self.false_negative)
    }
}

/// `a / b`, with an empty denominator read as perfect agreement (there is nothing to disagree on).
fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 { 1.0 } else { a as f64 / b as f64 }
}

/// Poses within this distance (m, and rad for orientation) are the same pose.
pub const SAME_POSE: f64 = 1e-9;

/// Whether two poses are the same lattice pose.
pub fn same_pose(a: &Pose, b: &Pose) -> bool {
    (a.x - b.x).abs() <= SAME_POSE && (a.y - b.y).abs() <= SAME_POSE && (a.theta - b.theta).abs() <= SAME_POSE
}

/// The whole-number lattice coordinates of `value` for a lattice of spacing `step`, if `value` lies on
/// the lattice (within [`SAME_POSE`]).
pub fn lattice_index(value: f64, step: f64) -> Option<i64> {
    let a = (value / step).round();
    ((a * step - value).abs() <= SAME_POSE && a.abs() < 1e15).then_some(a as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_confusion_matrix_reads_the_first_side_as_the_prediction() {
        let mut c = Confusion::default();
        assert!(!c.add(Verdict::Success, Verdict::Success));
        assert!(c.add(Verdict::Success, Verdict::Failure));
        assert!(c.add(Verdict::Failure, Verdict::Success));
        assert!(!c.add(Verdict::Failure, Verdict::Failure));
        assert!(!c.add(Verdict::Failure, Verdict::Failure));
        assert!(!c.add(Verdict::Excluded, Verdict::Success));
        assert_eq!(
            c,
            Confusion { true_positive: 1, false_positive: 1, true_negative: 2, false_negative: 1, excluded: 1 }
        );
        assert_eq!(c.compared(), 5);
        assert!((c.accuracy() - 0.6).abs() < 1e-15);
        assert!((c.iou() - 1.0 / 3.0).abs() < 1e-15);
        assert!((c.precision() - 0.5).abs() < 1e-15);
        assert!((c.recall() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn nothing_compared_is_perfect_agreement_not_a_division_by_zero() {
        let c = Confusion::default();
        assert_eq!((c.accuracy(), c.iou(), c.precision(), c.recall()), (1.0, 1.0, 1.0, 1.0));
    }

    #[test]
    fn lattice_indices_accept_rounded_decimals_and_reject_off_lattice_values() {
        assert_eq!(lattice_index(0.0035, 0.0005), Some(7));
        assert_eq!(lattice_index(-0.03, 0.0005), Some(-60));
        assert_eq!(lattice_index(0.00351, 0.0005), None);
    }
}
