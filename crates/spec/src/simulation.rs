//! The SimulationResult document and the trajectory recorder behind `--trajectory`.

use super::{PoseDoc, Setup};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{ContactForce, FingerFriction, Observer, Params, SimResult, simulate_observed};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};

/// Default spacing of trajectory samples (s).
pub const DEFAULT_SAMPLE_INTERVAL: f64 = 0.01;

/// One contact in a trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ContactDoc {
    /// Finger index (0-based).
    pub finger: usize,
    /// Contact point on the object boundary (world frame, m).
    pub point: [f64; 2],
    /// Unit normal from the finger into the object.
    pub normal: [f64; 2],
    /// Normal contact force (N).
    pub force: f64,
    /// Tangential (friction) force along the normal turned by +90° (N); 0 for frictionless tips.
    pub tangent_force: f64,
    /// `sticking`, `sliding` or `separating`.
    pub mode: &'static str,
    /// The fingertip's Coulomb coefficient: the friction cone is `|tangent_force| <= friction · force`.
    pub friction: f64,
}

/// One trajectory sample.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TrajectoryPoint {
    /// Time (s).
    pub t: f64,
    /// Object frame pose.
    pub pose: PoseDoc,
    /// Finger centres (m).
    pub fingers: Vec<[f64; 2]>,
    /// Contacts (empty when no finger touches).
    pub contacts: Vec<ContactDoc>,
}

/// A SimulationResult: what one grasp simulation did (docs/formats/simulation-result.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SimulationResultDoc {
    /// `grasped`, `escaped`, `interference`, `jammed` or `timeout`.
    pub outcome: &'static str,
    /// Whether the planned grasp was reached.
    pub success: bool,
    /// When the hand reached its final configuration or stopped (s).
    pub time: f64,
    /// The object frame's final pose.
    pub final_pose: PoseDoc,
    /// Accepted integration steps.
    pub steps: u64,
    /// Pushing problems solved.
    pub evaluations: u64,
    /// Whether the fingers' friction cones locked the object (wedging) before the planned grasp, as
    /// a certificate proves.
    pub wedged: bool,
    /// A jam where no contact mode was consistent but no certificate proved that none is: the
    /// fingers stopped as in a wedge, which is not claimed (never true with `wedged`).
    pub unproved_wedge: bool,
    /// Frictional pushing problems with several consistent solutions (the least-power one was taken).
    pub ambiguous_solves: u64,
    /// Steps across which a pushing finger's line of force passed through a foot that stood still
    /// (pivoting about it would take an unbounded rate), crossed by step control.
    pub singular_crossings: u64,
    /// The centre of friction in the object frame (m): the centroid under uniform pressure.
    pub centre_of_friction: [f64; 2],
    /// The samples, with `--trajectory`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Vec<TrajectoryPoint>>,
    /// How the trajectory was sampled and how many samples were left out, with the trajectory.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory_sampling: Option<TrajectorySampling>,
    /// Valid but implausible values of the scenario, each at its pointer (an angular rate that
    /// looks like degrees per second); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<super::FieldError>,
}

impl SimulationResultDoc {
    /// The document of a result.
    pub fn new(setup: &Setup, r: &SimResult, trajectory: Option<Vec<TrajectoryPoint>>) -> Self {
        SimulationResultDoc {
            outcome: r.outcome.name(),
            success: r.success(),
            time: r.time,
            final_pose: r.final_pose.into(),
            steps: r.steps,
            evaluations: r.evaluations,
            wedged: r.wedged,
            unproved_wedge: r.unproved_wedge,
            ambiguous_solves: r.ambiguous,
            singular_crossings: r.singular_crossings,
            centre_of_friction: pair(setup.scenario.object.support().centre_of_friction()),
            trajectory,
            trajectory_sampling: None,
            warnings: setup.warnings.clone(),
        }
    }
}

/// Most samples a trajectory answered by the service holds. A longer trajectory is thinned to about
/// this many samples spread over the whole motion (the first and last instants always stay), and its
/// `trajectory_sampling` says how many were left out. Ten thousand samples are about 4 MB of JSON:
/// enough to animate any grasp, small enough that one request cannot exhaust the server's memory.
pub const MAX_TRAJECTORY_SAMPLES: usize = 10_000;

/// How to sample a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// The spacing asked for (s).
    pub interval: f64,
    /// Most samples to keep (`None`: every sample, as the command line does).
    pub max_samples: Option<usize>,
}

impl Sampling {
    /// Samples every `interval` seconds, at most [`MAX_TRAJECTORY_SAMPLES`] of them.
    pub fn capped(interval: f64) -> Self {
        Sampling { interval, max_samples: Some(MAX_TRAJECTORY_SAMPLES) }
    }

    /// The spacing to use over a motion of `duration` seconds: the asked one, or wider so that the
    /// regular samples take at most half the cap (the other half is for steps and contact events).
    fn interval_for(&self, duration: f64) -> f64 {
        match self.max_samples {
            Some(n) => self.interval.max(duration / (n / 2).max(1) as f64),
            None => self.interval,
        }
    }
}

/// How a trajectory was sampled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TrajectorySampling {
    /// The spacing asked for (s).
    pub requested_interval: f64,
    /// The spacing used (s): wider than asked when the motion is too long for `max_samples` samples.
    pub sample_interval: f64,
    /// Most samples a trajectory may hold (null: no cap).
    pub max_samples: Option<usize>,
    /// Samples (steps, contact events and regular samples) left out to stay within `max_samples`.
    pub dropped: u64,
}

/// Records trajectory samples at a fixed interval (plus every step and event), thinning them to at
/// most `max_samples`, and stops recording once `cancel` is set (the simulation then runs without
/// any reporting work).
#[derive(Debug)]
pub struct Recorder<'a> {
    interval: f64,
    force_unit: f64,
    friction: FingerFriction,
    max_samples: usize,
    /// Least time between two kept samples (0 until the first thinning).
    spacing: f64,
    points: Vec<TrajectoryPoint>,
    /// The latest sample when it was not kept (closer than `spacing` to the last kept one).
    pending: Option<TrajectoryPoint>,
    /// Distinct instants offered.
    offered: u64,
    cancel: Option<&'a AtomicBool>,
}

impl<'a> Recorder<'a> {
    /// A recorder sampling every `interval` seconds, reporting forces in units of `force_unit` N,
    /// keeping at most `max_samples` samples (`None`: all of them).
    pub fn new(interval: f64, force_unit: f64, max_samples: Option<usize>) -> Self {
        Recorder {
            interval,
            force_unit,
            friction: FingerFriction::default(),
            // Thinning keeps the first and the last sample: fewer than two cannot be honoured.
            max_samples: max_samples.map_or(usize::MAX, |n| n.max(2)),
            spacing: 0.0,
            points: Vec::new(),
            pending: None,
            offered: 0,
            cancel: None,
        }
    }

    /// Reports each contact's friction cone with the fingertips' coefficients `friction`.
    pub fn with_friction(mut self, friction: FingerFriction) -> Self {
        self.friction = friction;
        self
    }

    /// Stops recording once `cancel` is set.
    pub fn with_cancel(mut self, cancel: &'a AtomicBool) -> Self {
        self.cancel = Some(cancel);
        self
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Keeps every other sample's worth: doubles the spacing (at least to an even spread of half the
    /// cap over the span so far) and filters the kept samples with it.
    fn thin(&mut self) {
        let (Some(first), Some(last)) = (self.points.first(), self.points.last()) else { return };
        let span = last.t - first.t;
        self.spacing = (self.spacing * 2.0).max(span / (self.max_samples / 2).max(1) as f64);
        let spacing = self.spacing;
        let mut kept: Vec<TrajectoryPoint> = Vec::with_capacity(self.max_samples / 2 + 1);
        for p in self.points.drain(..) {
            if kept.last().is_none_or(|k| spaced(p.t, k.t, spacing)) {
                kept.push(p);
            }
        }
        self.points = kept;
    }

    /// The kept samples (the last instant recorded always among them) and how they were sampled.
    pub fn finish(mut self, requested_interval: f64) -> (Vec<TrajectoryPoint>, TrajectorySampling) {
        if let Some(p) = self.pending.take() {
            if self.points.len() >= self.max_samples {
                self.points.pop();
            }
            self.points.push(p);
        }
        let sampling = TrajectorySampling {
            requested_interval,
            sample_interval: self.interval,
            max_samples: (self.max_samples != usize::MAX).then_some(self.max_samples),
            dropped: self.offered.saturating_sub(self.points.len() as u64),
        };
        (self.points, sampling)
    }
}

fn pair(v: Vec2) -> [f64; 2] {
    [v.x, v.y]
}

/// Two reports closer than this (s) are one instant: steps, events and samples can coincide.
const SAME_INSTANT: f64 = 1e-12;
/// Relative slack of the thinning spacing, so that samples spaced exactly by it (up to rounding)
/// are all kept rather than every other one.
const SPACING_SLACK: f64 = 1e-6;

/// Whether a sample at `t` is far enough from the last kept one, at `t_kept`.
fn spaced(t: f64, t_kept: f64, spacing: f64) -> bool {
    t - t_kept >= spacing * (1.0 - SPACING_SLACK)
}

impl Observer for Recorder<'_> {
    fn enabled(&self) -> bool {
        !self.cancelled()
    }

    fn should_stop(&mut self) -> bool {
        self.cancelled()
    }

    fn sample_interval(&self) -> Option<f64> {
        Some(self.interval)
    }

    fn record(&mut self, t: f64, pose: Pose, fingers: &[Vec2], contacts: &[ContactForce]) {
        if self.cancelled() {
            return;
        }
        let point = TrajectoryPoint {
            t,
            pose: pose.into(),
            fingers: fingers.iter().copied().map(pair).collect(),
            contacts: contacts
                .iter()
                .map(|c| ContactDoc {
                    finger: c.contact.finger,
                    point: pair(c.contact.point),
                    normal: pair(c.contact.normal),
                    force: c.force * self.force_unit,
                    tangent_force: c.tangent_force * self.force_unit,
                    mode: if c.force > 0.0 { c.mode.name() } else { "separating" },
                    friction: self.friction.of(c.contact.finger),
                })
                .collect(),
        };
        // Keep one point per instant: the latest report of it.
        if self.pending.as_ref().is_some_and(|p| (p.t - t).abs() < SAME_INSTANT) {
            self.pending = Some(point);
            return;
        }
        if self.pending.is_none() && self.points.last().is_some_and(|p| (p.t - t).abs() < SAME_INSTANT) {
            self.points.pop();
            self.points.push(point);
            return;
        }
        self.offered += 1;
        if self.points.last().is_none_or(|k| spaced(t, k.t, self.spacing)) {
            self.points.push(point);
            self.pending = None;
            if self.points.len() > self.max_samples {
                self.thin();
            }
        } else {
            self.pending = Some(point);
        }
    }
}

/// An observer that records nothing and ends the run at its next step once `cancel` is set: a
/// request's single simulation (a replay, a verification's pose off the lattice) that stops when
/// the request goes, not up to 200,000 steps later.
#[derive(Debug, Clone, Copy)]
pub struct StopOn<'a>(pub &'a AtomicBool);

impl Observer for StopOn<'_> {
    fn enabled(&self) -> bool {
        false
    }

    fn record(&mut self, _: f64, _: Pose, _: &[Vec2], _: &[ContactForce]) {}

    fn should_stop(&mut self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The outcome of simulating `scenario` from `pose`, ending early (as a timeout) once `cancel` is
/// set. Its caller reads only the outcome, which a wedge's proof never changes, so none is made.
pub fn simulate_until(scenario: &grasplab_sim::grasp::Scenario, pose: Pose, cancel: &AtomicBool) -> SimResult {
    simulate_observed(&scenario.with_initial_pose(pose), &Params::outcome_only(), &mut StopOn(cancel))
}

/// Runs the simulation of a validated scenario, with its trajectory when `sampling` is given; once
/// `cancel` is set the run ends at its next step (the caller has gone and wants no result).
pub fn run_simulation(setup: &Setup, sampling: Option<Sampling>, cancel: &AtomicBool) -> SimulationResultDoc {
    match sampling {
        Some(sampling) => {
            let interval = sampling.interval_for(setup.scenario.motion.end_time());
            let mut recorder = Recorder::new(interval, setup.force_unit, sampling.max_samples)
                .with_friction(setup.scenario.finger_friction)
                .with_cancel(cancel);
            let r = simulate_observed(&setup.scenario, &Params::default(), &mut recorder);
            let (points, info) = recorder.finish(sampling.interval);
            SimulationResultDoc { trajectory_sampling: Some(info), ..SimulationResultDoc::new(setup, &r, Some(points)) }
        }
        None => {
            let r = simulate_observed(&setup.scenario, &Params::default(), &mut StopOn(cancel));
            SimulationResultDoc::new(setup, &r, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offer(recorder: &mut Recorder<'_>, t: f64) {
        recorder.record(t, Pose::new(t, 0.0, 0.0), &[Vec2::new(0.0, 0.0)], &[]);
    }

    #[test]
    fn a_trajectory_longer_than_the_cap_is_thinned_evenly_and_says_how_many_were_dropped() {
        // A trajectory was as long as the motion over the sample interval, without bound.
        let mut r = Recorder::new(0.001, 1.0, Some(1000));
        for i in 0..=100_000 {
            offer(&mut r, i as f64 * 0.001);
        }
        let (points, info) = r.finish(0.001);
        assert!(points.len() <= 1000, "{}", points.len());
        assert!(points.len() >= 250, "thinning keeps a useful number of samples: {}", points.len());
        assert_eq!(info.dropped, 100_001 - points.len() as u64);
        assert_eq!(info.max_samples, Some(1000));
        assert!(points[0].t.abs() < 1e-12, "the first instant stays");
        assert!((points.last().unwrap().t - 100.0).abs() < 1e-9, "the last instant stays");
        // The last instant is kept whatever its distance to the one before.
        let gaps: Vec<f64> = points[..points.len() - 1].windows(2).map(|w| w[1].t - w[0].t).collect();
        let (min, max) = gaps.iter().fold((f64::MAX, 0.0_f64), |(a, b), g| (a.min(*g), b.max(*g)));
        assert!(max <= 2.0 * min + 1e-9, "samples are spread evenly: gaps in [{min}, {max}]");
    }

    #[test]
    fn a_short_trajectory_keeps_every_sample_and_one_point_per_instant() {
        let mut r = Recorder::new(0.01, 1.0, Some(1000));
        for t in [0.0, 0.01, 0.01, 0.02] {
            offer(&mut r, t);
        }
        let (points, info) = r.finish(0.01);
        assert_eq!(points.len(), 3);
        assert_eq!(info.dropped, 0);
    }

    #[test]
    fn a_cancelled_recorder_stops_recording_and_disables_reporting() {
        let cancel = AtomicBool::new(false);
        let mut r = Recorder::new(0.01, 1.0, None).with_cancel(&cancel);
        offer(&mut r, 0.0);
        assert!(r.enabled());
        cancel.store(true, Ordering::Relaxed);
        assert!(!r.enabled(), "the simulator skips its reporting work");
        offer(&mut r, 0.01);
        assert_eq!(r.finish(0.01).0.len(), 1);
    }

    #[test]
    fn the_sample_interval_widens_so_that_a_long_motion_fits_half_the_cap() {
        let s = Sampling { interval: 0.001, max_samples: Some(10_000) };
        assert!((s.interval_for(4.0) - 0.001).abs() < 1e-15, "a short motion keeps the asked spacing");
        assert!((s.interval_for(500.0) - 0.1).abs() < 1e-12);
        let uncapped = Sampling { interval: 0.001, max_samples: None };
        assert!((uncapped.interval_for(500.0) - 0.001).abs() < 1e-15);
    }
}
