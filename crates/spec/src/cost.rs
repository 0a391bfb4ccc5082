//! What one grasp simulation may cost, estimated from its document before it runs, so that a
//! request can refuse a simulation it could not finish in its time instead of starting it.
//!
//! The number of steps of an adaptive run depends on the physics: Fig. 4 takes 35 steps at
//! `dt = 1e-3 s`, a disc spun at 1000 rad/s runs to the cap. Nothing short of running it tells which,
//! so the estimate takes every step the run may take ([`Params::max_steps`]) at the cost its document
//! implies for one step: the fingers against the object's features (the contacts, gaps and onsets of
//! a step), the terms of the floor's friction (a foot each, or a vertex each for a polygon under
//! uniform pressure) that every velocity evaluation sums, and the mode enumeration of frictional
//! fingertips.
//!
//! The coefficients are seconds of the optimised simulator, measured per accepted step (rejected
//! and retaken steps included) with `grasplab simulate` of the test profile, which builds the
//! simulator at opt-level 3 as the release build does, on a 2-core machine shared with other builds,
//! over polygons of 6 to 256 vertices, 3 to 16 fingers, frictionless and frictional fingertips,
//! uniform pressure and 8 to 64 feet. Each is rounded up so that the estimate bounds every measured
//! step: each was 0.37 to 0.97 of its estimate. A run that outlasts its estimate on a slower machine
//! is still stopped at its request's deadline.

use grasplab_sim::friction::Support;
use grasplab_sim::grasp::{Params, Scenario};
use grasplab_sim::shape::Shape;
use std::fmt;

/// The stepper's own work in a step (s): the Dormand–Prince stages, projection and outcome checks.
const STEP: f64 = 20e-6;
/// Each finger against each feature of the object (s): a disc is one feature, a polygon one per
/// vertex (the contacts, gaps, corner distances and onset samples of a step).
const FINGER_FEATURE: f64 = 0.45e-6;
/// Each vertex of a polygon under uniform pressure (s): its floor friction is integrated over the
/// footprint at every velocity evaluation.
const PRESSURE_VERTEX: f64 = 4e-6;
/// A uniformly loaded disc's floor friction (s), closed-form (counted as one term).
const PRESSURE_DISC: f64 = 4e-6;
/// Each foot of a point support (s): one norm per velocity evaluation.
const FOOT: f64 = 1.5e-6;
/// With frictional fingertips, the floor's terms cost this many times more (the mode enumeration
/// evaluates the floor once per candidate mode).
const FRICTION_FLOOR_FACTOR: f64 = 2.5;
/// With frictional fingertips, the enumeration's own work in a step (s).
const FRICTION_STEP: f64 = 50e-6;

/// The worst case of one simulation: every step it may take, each at its document's cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationCost {
    /// The most steps the run may take ([`Params::max_steps`]).
    pub steps: u64,
    /// The estimated cost of one step (s).
    pub step_seconds: f64,
    /// Fingers of the hand.
    pub fingers: usize,
    /// Vertices of the object (0 for a disc).
    pub vertices: usize,
    /// Feet of a point support (0 for uniform pressure).
    pub feet: usize,
    /// Whether any fingertip has friction.
    pub friction: bool,
}

impl SimulationCost {
    /// The worst case of simulating `scenario` under the default limits.
    pub fn of(scenario: &Scenario) -> Self {
        Self::with_params(scenario, &Params::default())
    }

    /// The worst case of simulating `scenario` under `params`.
    pub fn with_params(scenario: &Scenario, params: &Params) -> Self {
        let fingers = scenario.motion.finger_count();
        let object = &scenario.object;
        let vertices = match object.shape() {
            Shape::Disc { .. } => 0,
            Shape::Polygon(p) => p.vertices().len(),
        };
        let feet = object.support().feet().len();
        let friction = (0..fingers).any(|j| scenario.finger_friction.of(j) > 0.0);
        let floor = match object.support() {
            Support::Points(_) => FOOT * feet as f64,
            Support::Polygon(_) => PRESSURE_VERTEX * vertices as f64,
            Support::Disc(_) => PRESSURE_DISC,
        };
        let contacts = FINGER_FEATURE * (fingers * vertices.max(1)) as f64;
        let step_seconds = match friction {
            true => STEP + contacts + FRICTION_FLOOR_FACTOR * floor + FRICTION_STEP,
            false => STEP + contacts + floor,
        };
        SimulationCost { steps: params.max_steps, step_seconds, fingers, vertices, feet, friction }
    }

    /// The estimate in seconds: every step at its cost.
    pub fn seconds(&self) -> f64 {
        self.steps as f64 * self.step_seconds
    }
}

impl fmt::Display for SimulationCost {
    /// `up to 247 s (200000 steps at up to 1.232 ms each: 8 fingers against 256 vertices, 64 feet,
    /// fingertip friction)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let object = match self.vertices {
            0 => "a disc".to_string(),
            n => format!("{n} vertices"),
        };
        let floor = match self.feet {
            0 => "uniform pressure".to_string(),
            n => format!("{n} feet"),
        };
        let tips = if self.friction { "fingertip friction" } else { "frictionless fingertips" };
        write!(
            f,
            "up to {:.0} s ({} steps at up to {:.3} ms each: {} fingers against {object}, {floor}, {tips})",
            self.seconds().ceil(),
            self.steps,
            self.step_seconds * 1e3,
            self.fingers
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_scenario;

    fn cost(doc: serde_json::Value) -> SimulationCost {
        SimulationCost::of(&parse_scenario(doc.to_string().as_bytes()).expect("a valid scenario").scenario)
    }

    fn polygon(n: usize) -> Vec<[f64; 2]> {
        let a = |k: usize| std::f64::consts::TAU * k as f64 / n as f64;
        (0..n).map(|k| [0.01 * a(k).cos(), 0.01 * a(k).sin()]).collect()
    }

    #[test]
    fn every_term_of_a_document_adds_to_its_step_cost() {
        let disc = serde_json::json!({
            "object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005},
            "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.0},
            "initial_pose": {"x": 0.004, "y": 0.003, "theta": 0.0}
        });
        let base = cost(disc.clone());
        assert_eq!((base.steps, base.fingers, base.vertices, base.feet, base.friction), (200_000, 3, 0, 0, false));
        let mut more = disc.clone();
        more["motion"]["fingers"] = serde_json::json!(8);
        assert!(cost(more).step_seconds > base.step_seconds);
        let mut gon = disc.clone();
        gon["object"] = serde_json::json!({"shape": "polygon", "vertices": polygon(64)});
        let gon_cost = cost(gon.clone());
        assert_eq!(gon_cost.vertices, 64);
        assert!(gon_cost.step_seconds > base.step_seconds);
        let mut rough = gon.clone();
        rough["fingers"]["friction"] = serde_json::json!(0.3);
        let rough_cost = cost(rough);
        assert!(rough_cost.friction && rough_cost.step_seconds > gon_cost.step_seconds);
        assert!(rough_cost.to_string().contains("fingertip friction"), "{rough_cost}");
    }
}
