//! The grasp simulation of section III-C: the hand follows its motion, the object moves by the
//! quasi-static pushing solution, and the run ends in one of the outcomes of [`Outcome`].
//!
//! # Layout
//!
//! - `model`: the contact model. Finger positions, gaps, contact sets and the object's velocity
//!   for a contact set (the pushing problem of [`crate::pushing`] or [`crate::frictional`]). It changes
//!   nothing of a run: a velocity evaluation writes only the solvers (warm starts) and buffers its
//!   caller hands it.
//! - `integrator`: the stepper. Dormand–Prince steps under the model's velocity, the step bounds
//!   below, projection onto the contacts, and the outcome.
//! - `events`: the next contact of a free phase and contact onsets inside a step.
//! - `observe`: what an [`Observer`] sees; forces re-solved with a copy of the run's solvers.
//! - `disc`: the specialised path of a frictionless uniform disc ([`Params::specialised`]).
//!
//! # Time stepping
//!
//! The object's pose obeys the ODE `d(x_cof, y_cof, theta)/dt = q(pose, t)`, with `q` the pushing
//! solution. Between contact events `q` is a smooth function of the pose and time, so the simulator
//! integrates it with an error-controlled Dormand–Prince 5(4) method rather than the paper's fixed
//! first-order step, and handles the non-smooth moments as events:
//!
//! - **free phases** (no finger touches): the object stands still, so the simulator jumps to the next
//!   contact, located by conservative advancement on the analytic finger paths (a finger cannot close
//!   a gap faster than its speed and acceleration bounds allow). A free phase longer than
//!   `MAX_FREE_ITERATIONS` advancement steps pauses and resumes as the run's next step;
//! - **contact onset** during a contact phase: after each step the gaps of the fingers out of
//!   contact are sampled at `ONSET_SAMPLES` (8) points of the step (cubic Hermite dense output, the
//!   last the step's end); a crossing is located by the Illinois method and the step is retaken up
//!   to it, then corrected by secant steps on the integrated state;
//! - **a finger in contact meeting another feature**: on a polygon, a finger already in contact can
//!   reach an edge it did not touch at the step's start (it slides into a notch's corner, or the
//!   turning object swings an adjacent edge onto it). That event has its own locator
//!   (`Integrator::edge_onset_within`): the root of the finger's signed distance to those other
//!   edges, sampled on the same dense output, bracketed and located by the Illinois method, then
//!   corrected by secant steps on the integrated state like any onset;
//! - **separation**: the pushing solution lets a force fall to zero continuously; the error control
//!   shortens steps around the kink and the finger leaves the contact set once its gap opens;
//! - **blocking**: when the contacts admit no motion the hand stops: squeezed, or wedged where the
//!   frictional solver proves it (see [`SimResult::wedged`]).
//!
//! After every step the pose is projected back onto the active contacts (one Gauss–Newton step on the
//! gaps, the deepest overlaps first), so penetration never accumulates.
//!
//! # What bounds a step
//!
//! Besides the error control, a step is bounded from the velocity at its start
//! (`Integrator::travel_cap`) so that, relative to the object,
//! - a finger out of contact travels at most its gap plus a quarter of min(r_F, r_O) per onset sample;
//! - on a polygon, a finger in contact travels at most its distance to the nearest corner plus a
//!   quarter of min(r_F, r_O): it cannot slide past a corner in one step;
//! - the object turns by at most `MAX_TURN` (0.05 rad).
//!
//! On a polygon an accepted step is retaken shorter when its end breaks those bounds by more than
//! `STEP_TRAVEL_SLACK` (the velocity changed within the step) or when closing the contacts' gaps
//! there would move the pose by more than a tenth of that quarter radius (a contact switched inside
//! the step) or would leave any finger, in the contact set or not, inside the object. The penetration property of `tests/grasp.rs` checks the result: no finger ends a step
//! inside the object by more than the contact tolerance. A disc has no corner, and frictionless
//! fingers never turn a uniform disc: its steps are bounded by the fingers out of contact alone.
//!
//! The run's limits (`Params::max_steps`) are checked once per step, at the top of the loop in
//! `Integrator::run_from`: the one place for any other per-step check.
//!
//! The nominal time step `dt` of the scenario sets the accuracy: every step's local error estimate is
//! at most `dt × LOCAL_ERROR_RATE` (1e-9 m at the default dt = 1e-3 s), and the contact tolerances
//! scale with it, so results converge as `dt -> 0`.

mod disc;
mod events;
mod integrator;
mod model;
mod observe;
mod types;

pub use types::*;

use crate::contact::{
    Contact, EdgeSet, Reach, finger_contacts, finger_gap, free_flight, gap_to_other_edges, touched_edges,
    touched_edges_and_other_gap,
};
use crate::friction::Support;
use crate::frictional::{Blocked, ContactMode, FingerContact, FrictionalSolution, FrictionalSolver};
use crate::geometry::{Pose, Twist, Vec2, perp, rotation};
use crate::motion::{MAX_FINGERS, Motion};
use crate::pushing::{Constraint, MAX_CONTACTS, ROTATION_FREE_TOLERANCE, Solver, Squeezed};
use crate::shape::Shape;
use model::{ContactModel, PhaseMemo, Scratch, Solvers};
use nalgebra::{Matrix3, Vector3};

/// Local error allowed per step, per second of nominal time step (m/s): `dt = 1e-3 s` allows 1e-9 m.
pub const LOCAL_ERROR_RATE: f64 = 1e-6;
/// A finger whose gap is within this many local tolerances of the object is in contact.
const CONTACT_REACH_FACTOR: f64 = 10.0;
/// A finger overlapping the object by more than this at t = 0 (m) is interference.
pub const INTERFERENCE_TOLERANCE: f64 = 1e-12;
/// The largest fraction of min(r_F, r_O) a finger may travel relative to the object between two onset
/// samples of a step.
const TRAVEL_FRACTION: f64 = 0.25;
/// The largest angle (rad) the object may turn in one step: a polygon's corners then move by at most
/// 0.05 r_O, and the feet of a point support stay close to where the step's first stage saw them.
const MAX_TURN: f64 = 0.05;
/// How far an accepted step may exceed the travel bounds computed at its start (the velocity changes
/// over the step) before it is retaken shorter.
const STEP_TRAVEL_SLACK: f64 = 2.0;
/// The largest projection onto the contacts an accepted step's end may need on a polygon, as a
/// fraction of the slide allowance ([`TRAVEL_FRACTION`] × min(r_F, r_O)): the drift the projection
/// exists to remove is of the order of the local tolerance, far below this.
const MAX_PROJECTION_FRACTION: f64 = 0.1;
/// The largest factor by which the step may grow after an accepted step.
const MAX_GROWTH: f64 = 5.0;
/// Angles (rad) up to which the hand's phase is rotated from its anchor by a series instead of computed
/// in full; the series below is exact to rounding there.
const SMALL_PHASE: f64 = 0.5;
/// Secant corrections of a located onset on the integrated state.
const MAX_ONSET_REFINEMENTS: usize = 3;
/// Points along a step at which fingers that could reach the object are checked for onset.
const ONSET_SAMPLES: usize = 8;
/// Free-flight advancement steps taken in one go: a longer free phase (a fast hand, whose safe steps
/// are short, or a finger grazing the object) resumes from where it paused as the run's next step, so
/// that the run's step limit bounds it, and no finger out of reach is ever taken for a contact.
const MAX_FREE_ITERATIONS: usize = 10_000;
/// A step shorter than this fraction of the motion's duration means the hand cannot proceed.
const MIN_STEP_FRACTION: f64 = 1e-13;

/// Runs one grasp simulation.
pub fn simulate(scenario: &Scenario) -> SimResult {
    simulate_observed(scenario, &Params::default(), &mut NoObserver)
}

/// Runs one grasp simulation from `initial_pose` instead of the scenario's own (no copy of the
/// scenario: the form used over lattices of initial poses).
pub fn simulate_at(scenario: &Scenario, initial_pose: Pose) -> SimResult {
    run(scenario, &Params::default(), initial_pose, &mut NoObserver)
}

/// [`simulate_at`] with `params`.
pub fn simulate_at_with(scenario: &Scenario, params: &Params, initial_pose: Pose) -> SimResult {
    run(scenario, params, initial_pose, &mut NoObserver)
}

/// Runs one grasp simulation, reporting its progress to `observer`.
pub fn simulate_observed(scenario: &Scenario, params: &Params, observer: &mut impl Observer) -> SimResult {
    run(scenario, params, scenario.initial_pose, observer)
}

/// Runs a simulation on the specialised path that applies to it (a frictionless uniform disc, when
/// nothing is observed: see [`disc`]), else on the general integrator.
fn run(scenario: &Scenario, params: &Params, initial_pose: Pose, observer: &mut impl Observer) -> SimResult {
    if params.specialised && !observer.enabled() && disc::applies(scenario) {
        if let Some(result) = disc::run(scenario, params, initial_pose) {
            return result;
        }
    }
    Integrator::new(scenario, params).run_from(initial_pose, observer)
}

/// Whether a finger overlaps the object at t = 0 (the pre-check that needs no simulation).
pub fn interferes_at_start(scenario: &Scenario) -> bool {
    interferes_at(scenario, scenario.initial_pose)
}

/// Whether a finger overlaps the object placed at `pose` at t = 0.
pub fn interferes_at(scenario: &Scenario, pose: Pose) -> bool {
    (0..scenario.motion.finger_count()).any(|j| {
        let p = scenario.motion.finger(j, 0.0).0;
        finger_gap(&scenario.object.shape, &pose, p, scenario.finger_radius) < -INTERFERENCE_TOLERANCE
    })
}

/// The object state integrated: the centre of friction's world position and the orientation.
type State = Vector3<f64>;

/// An instant of a step for onset checks: its time, the object's pose and the hand's phase.
type Instant = (f64, Pose, (f64, f64));

/// Where a free phase's advancement stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
enum FreeFlight {
    /// Finger `j` came within reach at time `t`.
    Touch(f64, usize),
    /// No finger reached the object up to `t`, where the advancement paused (it resumes there).
    Paused(f64),
    /// No finger reaches the object before the motion ends.
    Clear,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    Finished,
    Blocked,
    Timeout,
}

/// The stepper of one run: its state (time, pose, contact set, step size) lives in
/// `Integrator::run_from`; the fields are what the steps share.
struct Integrator<'a> {
    s: &'a Scenario,
    params: &'a Params,
    model: ContactModel<'a>,
    solvers: Solvers,
    scratch: Scratch,
    /// Why the last failed pushing solve failed.
    last_block: Option<Blocked>,
    /// Whether the run ended blocked at a state whose wedge was proved (see [`SimResult::wedged`]).
    wedged: bool,
    /// Whether the run ended blocked at a suspected wedge that no certificate proved.
    unproved_wedge: bool,
    /// The foot of a point support that stood still in the last pushing solution, if any.
    pivot: Option<usize>,
    /// Accepted steps across which a pushing contact's line passed through the foot that stood still
    /// at the step's start (see [`SimResult::singular_crossings`]).
    singular_crossings: u64,
    /// Fingers in the contact set (bit j for finger j).
    mode: u32,
    /// Centre of friction in the object frame (the centroid under uniform pressure).
    centroid: Vec2,
    /// Characteristic length for angle errors: the object radius (m).
    length: f64,
    tol: f64,
    reach: f64,
    t_end: f64,
    evaluations: u64,
    steps: u64,
    /// Fingers whose force was positive in the last pushing solution.
    pushing_fingers: u32,
    /// Whether the object is convex (a disc or a convex polygon).
    convex: bool,
}

/// An angle wrapped into (−pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}
