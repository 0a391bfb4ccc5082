//! The SimulationResult document and the trajectory recorder behind `--trajectory`.

use super::{PoseDoc, Setup};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{ContactForce, FingerFriction, Observer, Params, SimResult, simulate_observed};
use serde::Serialize;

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

/// CONTRACT.md's SimulationResult.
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
    /// Whether the fingers' friction cones locked the object (wedging) before the planned grasp.
    pub wedged: bool,
    /// Frictional pushing problems with several consistent solutions (the least-power one was taken).
    pub ambiguous_solves: u64,
    /// The centre of friction in the object frame (m): the centroid under uniform pressure.
    pub centre_of_friction: [f64; 2],
    /// The samples, with `--trajectory`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Vec<TrajectoryPoint>>,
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
            ambiguous_solves: r.ambiguous,
            centre_of_friction: pair(setup.scenario.object.support().centre_of_friction()),
            trajectory,
        }
    }
}

/// Records trajectory samples at a fixed interval (plus every step and event).
#[derive(Debug)]
pub struct Recorder {
    interval: f64,
    force_unit: f64,
    friction: FingerFriction,
    /// The samples so far.
    pub points: Vec<TrajectoryPoint>,
}

impl Recorder {
    /// A recorder sampling every `interval` seconds, reporting forces in units of `force_unit` N.
    pub fn new(interval: f64, force_unit: f64, friction: FingerFriction) -> Self {
        Recorder { interval, force_unit, friction, points: Vec::new() }
    }
}

fn pair(v: Vec2) -> [f64; 2] {
    [v.x, v.y]
}

impl Observer for Recorder {
    fn sample_interval(&self) -> Option<f64> {
        Some(self.interval)
    }

    fn record(&mut self, t: f64, pose: Pose, fingers: &[Vec2], contacts: &[ContactForce]) {
        // Steps, events and samples can coincide: keep one point per instant.
        if self.points.last().is_some_and(|p| (p.t - t).abs() < 1e-12) {
            self.points.pop();
        }
        self.points.push(TrajectoryPoint {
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
        });
    }
}

/// Runs the simulation of a validated scenario, with its trajectory when `sample_interval` is given.
pub fn run_simulation(setup: &Setup, sample_interval: Option<f64>) -> SimulationResultDoc {
    match sample_interval {
        Some(interval) => {
            let mut recorder = Recorder::new(interval, setup.force_unit, setup.scenario.finger_friction);
            let r = simulate_observed(&setup.scenario, &Params::default(), &mut recorder);
            SimulationResultDoc::new(setup, &r, Some(recorder.points))
        }
        None => SimulationResultDoc::new(setup, &grasplab_sim::simulate(&setup.scenario), None),
    }
}
