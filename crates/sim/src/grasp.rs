//! The grasp simulation of section III-C: the hand follows its motion, the object moves by the
//! quasi-static pushing solution, and the run ends in one of the outcomes of [`Outcome`].
//!
//! # Time stepping
//!
//! The object's pose obeys the ODE `d(x_cof, y_cof, theta)/dt = q(pose, t)`, with `q` the pushing
//! solution ([`crate::pushing`]). Between contact events `q` is a smooth function of the pose and time,
//! so the simulator integrates it with an error-controlled Dormand–Prince 5(4) method rather than the
//! paper's fixed first-order step, and handles the non-smooth moments as events:
//!
//! - **free phases** (no finger touches): the object stands still, so the simulator jumps straight to
//!   the next contact, located by conservative advancement on the analytic finger trajectories (a
//!   finger cannot close a gap g faster than its speed bound allows) accelerated by Newton steps;
//! - **contact onset** during a contact phase: after each step the gaps of the other fingers are
//!   checked at the step's midpoint and end (cubic Hermite dense output); a crossing is located by
//!   the Illinois method and the step is retaken up to it;
//! - **separation**: the pushing solution lets a force fall to zero continuously; the error control
//!   shortens steps around the kink and the finger leaves the contact set once its gap opens;
//! - **squeezing**: when the contacts admit no motion the hand is blocked and stops.
//!
//! After every step the pose is projected back onto the active contacts (one Gauss–Newton step on the
//! gaps), so penetration never accumulates. Steps are also capped so that no finger travels more than
//! a quarter of the smaller of the finger and object radii in one step, which keeps the midpoint and
//! end checks from stepping over a contact.
//!
//! The nominal time step `dt` of the scenario sets the accuracy: every step's local error estimate is
//! at most `dt × LOCAL_ERROR_RATE` (1e-9 m at the default dt = 1e-3 s), and the contact tolerances
//! scale with it, so results converge as `dt -> 0`.

use crate::contact::{
    Contact, EdgeSet, Reach, finger_contacts, finger_gap, free_flight, gap_to_other_edges, touched_edges,
};
use crate::friction::Support;
use crate::frictional::{Blocked, ContactMode, FingerContact, FrictionalSolution, FrictionalSolver};
use crate::geometry::{Pose, Twist, Vec2, perp, rotation};
use crate::motion::{MAX_FINGERS, Motion};
use crate::pushing::{Constraint, MAX_CONTACTS, ROTATION_FREE_TOLERANCE, Solution, Solver, Squeezed};
use crate::shape::Shape;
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
/// The largest factor by which the step may grow after an accepted step.
const MAX_GROWTH: f64 = 5.0;
/// Angles (rad) up to which the hand's phase is rotated from its anchor by a series instead of computed
/// in full; the series below is exact to rounding there.
const SMALL_PHASE: f64 = 0.5;
/// Secant corrections of a located onset on the integrated state.
const MAX_ONSET_REFINEMENTS: usize = 3;
/// Points along a step at which fingers that could reach the object are checked for onset.
const ONSET_SAMPLES: usize = 8;
/// Free-flight advancement steps before a grazing finger is handed to the integrator.
const MAX_FREE_ITERATIONS: usize = 10_000;
/// A step shorter than this fraction of the motion's duration means the hand cannot proceed.
const MIN_STEP_FRACTION: f64 = 1e-13;

/// The result of one grasp simulation (the outcomes of a SimulationResult).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Outcome {
    /// The object ends at the goal pose within tolerance, held by the fingers.
    Grasped,
    /// The hand finished its motion and the object is not at the goal.
    Escaped,
    /// A finger overlaps the object at t = 0.
    Interference,
    /// The fingers were blocked before the planned configuration, with the object away from the goal.
    Jammed,
    /// The simulation exceeded its step budget.
    Timeout,
}

impl Outcome {
    /// The one-letter code of RegionResult rows: G, E, I, J or T.
    pub fn letter(self) -> char {
        match self {
            Outcome::Grasped => 'G',
            Outcome::Escaped => 'E',
            Outcome::Interference => 'I',
            Outcome::Jammed => 'J',
            Outcome::Timeout => 'T',
        }
    }

    /// The outcome of a letter code.
    pub fn from_letter(c: char) -> Option<Self> {
        Some(match c {
            'G' => Outcome::Grasped,
            'E' => Outcome::Escaped,
            'I' => Outcome::Interference,
            'J' => Outcome::Jammed,
            'T' => Outcome::Timeout,
            _ => return None,
        })
    }

    /// The outcome of a lowercase JSON name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Outcome::Grasped, Outcome::Escaped, Outcome::Interference, Outcome::Jammed, Outcome::Timeout]
            .into_iter()
            .find(|o| o.name() == name)
    }

    /// The lowercase name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Grasped => "grasped",
            Outcome::Escaped => "escaped",
            Outcome::Interference => "interference",
            Outcome::Jammed => "jammed",
            Outcome::Timeout => "timeout",
        }
    }
}

/// Why a scenario is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The finger radius is not a finite number > 0.
    #[error("must be a finite number > 0")]
    FingerRadius,
    /// The nominal time step is not a finite number > 0.
    #[error("must be a finite number > 0")]
    TimeStep,
    /// A tolerance is not a finite number > 0.
    #[error("must be a finite number > 0")]
    Tolerance,
    /// A pose component is not finite.
    #[error("must be a finite number")]
    Pose,
    /// A fingertip friction coefficient is not a finite number >= 0.
    #[error("must be a finite number >= 0")]
    Friction,
}

/// The Coulomb friction coefficient `mu_c` between each fingertip and the object (default: 0 for
/// every finger, the paper's frictionless fingertips).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerFriction([f64; MAX_FINGERS]);

impl Default for FingerFriction {
    fn default() -> Self {
        FingerFriction([0.0; MAX_FINGERS])
    }
}

impl FingerFriction {
    /// The same coefficient for every finger.
    pub fn uniform(mu: f64) -> Self {
        FingerFriction([mu; MAX_FINGERS])
    }

    /// One coefficient per finger (fingers past the list are frictionless).
    pub fn per_finger(mu: &[f64]) -> Self {
        let mut f = FingerFriction::default();
        for (slot, m) in f.0.iter_mut().zip(mu) {
            *slot = *m;
        }
        f
    }

    /// Finger `j`'s coefficient.
    pub fn of(&self, j: usize) -> f64 {
        self.0.get(j).copied().unwrap_or(0.0)
    }

    /// Whether every fingertip is frictionless.
    pub fn is_frictionless(&self) -> bool {
        self.0.iter().all(|&m| m == 0.0)
    }
}

/// The planned-grasp tolerance: how close to the goal pose counts as success.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Position tolerance (default: 1e-4 m).
    pub position: f64,
    /// Orientation tolerance, ignored for discs (default: 1e-3 rad).
    pub angle: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { position: 1e-4, angle: 1e-3 }
    }
}

/// An object: its footprint and the friction model of its support.
#[derive(Debug, Clone)]
pub struct Object {
    shape: Shape,
    support: Support,
}

impl Object {
    /// A uniformly loaded object of the given footprint.
    pub fn new(shape: Shape) -> Self {
        let support = Support::uniform(&shape);
        Object { shape, support }
    }

    /// An object of the given footprint standing on `support` (e.g. [`Support::points`]).
    pub fn with_support(shape: Shape, support: Support) -> Self {
        Object { shape, support }
    }

    /// The footprint.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The friction model.
    pub fn support(&self) -> &Support {
        &self.support
    }
}

/// One grasp simulation's inputs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The object.
    pub object: Object,
    /// Radius r_F of every finger (m).
    pub finger_radius: f64,
    /// Coulomb friction between each fingertip and the object (default: none).
    pub finger_friction: FingerFriction,
    /// The grasping strategy.
    pub motion: Motion,
    /// The object frame's pose at t = 0.
    pub initial_pose: Pose,
    /// The planned grasp configuration (default: the world origin, theta 0).
    pub goal: Pose,
    /// How close to the goal counts as success.
    pub tolerance: Tolerance,
    /// Nominal time step (default: 1e-3 s); sets the integration accuracy.
    pub dt: f64,
}

impl Scenario {
    /// A scenario with the default goal, tolerance and time step.
    pub fn new(object: Object, finger_radius: f64, motion: Motion, initial_pose: Pose) -> Result<Self, ScenarioError> {
        let s = Scenario {
            object,
            finger_radius,
            finger_friction: FingerFriction::default(),
            motion,
            initial_pose,
            goal: Pose::IDENTITY,
            tolerance: Tolerance::default(),
            dt: 1e-3,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks every number the simulator relies on.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.finger_radius) {
            return Err(ScenarioError::FingerRadius);
        }
        if self.finger_friction.0.iter().any(|m| !(m.is_finite() && *m >= 0.0)) {
            return Err(ScenarioError::Friction);
        }
        if !pos(self.dt) {
            return Err(ScenarioError::TimeStep);
        }
        if !(pos(self.tolerance.position) && pos(self.tolerance.angle)) {
            return Err(ScenarioError::Tolerance);
        }
        let finite = |p: &Pose| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite();
        if !(finite(&self.initial_pose) && finite(&self.goal)) {
            return Err(ScenarioError::Pose);
        }
        Ok(())
    }

    /// The same scenario from another initial pose.
    pub fn with_initial_pose(&self, pose: Pose) -> Scenario {
        Scenario { initial_pose: pose, ..self.clone() }
    }
}

/// Limits of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Accepted integration steps before the run is a timeout (default: 200 000).
    pub max_steps: u64,
}

impl Default for Params {
    fn default() -> Self {
        Params { max_steps: 200_000 }
    }
}

/// What a grasp simulation returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimResult {
    /// How it ended.
    pub outcome: Outcome,
    /// When the hand reached its final configuration or stopped (s).
    pub time: f64,
    /// The object frame's pose at the end.
    pub final_pose: Pose,
    /// Accepted integration steps.
    pub steps: u64,
    /// Pushing problems solved (velocity evaluations).
    pub evaluations: u64,
    /// Frictional pushing problems that had several consistent solutions (resolved by least power).
    pub ambiguous: u64,
    /// Whether the hand was blocked by friction locking the object (wedging) rather than by a squeeze.
    pub wedged: bool,
}

impl SimResult {
    /// Whether the grasp succeeded.
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Grasped
    }
}

/// A contact with its force, as reported to an [`Observer`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// The geometric contact.
    pub contact: Contact,
    /// Normal force magnitude in units of `mu N` (multiply by `mu m g` for newtons).
    pub force: f64,
    /// Tangential (friction) force along `J n` in units of `mu N`; 0 for frictionless fingertips.
    pub tangent_force: f64,
    /// Whether the contact separates, sticks or slides.
    pub mode: ContactMode,
}

/// Receives the state of a run as it progresses (for trajectories and animations).
pub trait Observer {
    /// Whether the observer records anything; `false` lets the simulator skip all reporting work.
    fn enabled(&self) -> bool {
        true
    }
    /// The longest time between two samples the observer wants; `None` records only steps and events.
    fn sample_interval(&self) -> Option<f64> {
        None
    }
    /// Called at t = 0, after every step, at events, and at `sample_interval` spacing.
    fn record(&mut self, t: f64, pose: Pose, fingers: &[Vec2], contacts: &[ContactForce]);
}

/// An observer that records nothing (the fast path).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn enabled(&self) -> bool {
        false
    }
    fn record(&mut self, _: f64, _: Pose, _: &[Vec2], _: &[ContactForce]) {}
}

/// Runs one grasp simulation.
pub fn simulate(scenario: &Scenario) -> SimResult {
    simulate_observed(scenario, &Params::default(), &mut NoObserver)
}

/// Runs one grasp simulation from `initial_pose` instead of the scenario's own (no copy of the
/// scenario: the form used over lattices of initial poses).
pub fn simulate_at(scenario: &Scenario, initial_pose: Pose) -> SimResult {
    Integrator::new(scenario, &Params::default()).run_from(initial_pose, &mut NoObserver)
}

/// Runs one grasp simulation, reporting its progress to `observer`.
pub fn simulate_observed(scenario: &Scenario, params: &Params, observer: &mut impl Observer) -> SimResult {
    Integrator::new(scenario, params).run_from(scenario.initial_pose, observer)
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

#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    Finished,
    Blocked,
    Timeout,
}

struct Integrator<'a> {
    s: &'a Scenario,
    params: &'a Params,
    solver: Solver,
    /// The solver for frictional fingertips or point supports.
    frictional_solver: FrictionalSolver,
    /// Whether the frictional solver is needed (friction at some fingertip, or a point support).
    frictional: bool,
    frictional_contacts: Vec<FingerContact>,
    /// The last frictional solution, also the frictional solver's output slot (a solution is a few
    /// hundred bytes: it is written in place, not moved through a `Result`). Read only by observers.
    last_frictional: Option<FrictionalSolution>,
    /// Why the last failed pushing solve failed.
    last_block: Option<Blocked>,
    contacts: Vec<Contact>,
    /// The centres and velocities of the fingers whose contacts `contacts` holds.
    finger_velocities: Vec<(usize, Vec2, Vec2)>,
    constraints: Vec<Constraint>,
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
    last: Option<Solution>,
    /// Fingers whose force was positive in the last pushing solution.
    pushing_fingers: u32,
    /// Whether the object is convex (a disc or a convex polygon).
    convex: bool,
    /// Whether to keep each pushing solution (its forces are reported to an observer).
    keep_solution: bool,
    /// The phase anchor `(t bits, sin, cos)`: the last instant whose phase was computed in full.
    phase: std::cell::Cell<(u64, f64, f64)>,
    /// The phase at the last instant asked for (many queries share an instant).
    last_phase: std::cell::Cell<(u64, f64, f64)>,
}

impl<'a> Integrator<'a> {
    fn new(s: &'a Scenario, params: &'a Params) -> Self {
        let tol = s.dt * LOCAL_ERROR_RATE;
        Integrator {
            s,
            params,
            solver: Solver::new(),
            frictional_solver: FrictionalSolver::new(),
            frictional: !s.finger_friction.is_frictionless() || !s.object.support.is_smooth(),
            // Allocated on first use: frictionless runs never touch it.
            frictional_contacts: Vec::new(),
            last_frictional: None,
            last_block: None,
            contacts: Vec::with_capacity(MAX_CONTACTS),
            finger_velocities: Vec::with_capacity(MAX_FINGERS),
            constraints: Vec::with_capacity(MAX_CONTACTS),
            mode: 0,
            centroid: s.object.support.centre_of_friction(),
            // The farthest point of the footprint from the centre of friction is at most this far.
            length: s.object.shape.radius()
                + (s.object.support.centre_of_friction() - s.object.shape.centroid()).norm(),
            tol,
            reach: CONTACT_REACH_FACTOR * tol,
            t_end: s.motion.end_time(),
            evaluations: 0,
            steps: 0,
            last: None,
            pushing_fingers: 0,
            phase: std::cell::Cell::new((0.0f64.to_bits(), 0.0, 1.0)),
            last_phase: std::cell::Cell::new((f64::NAN.to_bits(), 0.0, 1.0)),
            keep_solution: false,
            convex: match s.object.shape() {
                Shape::Disc { .. } => true,
                Shape::Polygon(p) => p.is_convex(),
            },
        }
    }

    fn fingers(&self) -> usize {
        self.s.motion.finger_count()
    }

    /// Centre and velocity of finger `j` at `t`, sharing the hand's phase between calls at one instant.
    fn finger(&self, j: usize, t: f64) -> (Vec2, Vec2) {
        self.s.motion.finger_at_phase(j, t, self.phase_at(t))
    }

    /// The hand's phase at `t`: rotated from the anchor (the last instant computed in full) by the small
    /// angle between them, so that the many instants of one step cost one sine and cosine in all.
    fn phase_at(&self, t: f64) -> (f64, f64) {
        let (last_bits, ls, lc) = self.last_phase.get();
        if last_bits == t.to_bits() {
            return (ls, lc);
        }
        let (bits, s, c) = self.phase.get();
        let delta = self.s.motion.angular_rate() * (t - f64::from_bits(bits));
        let p = if bits == t.to_bits() {
            (s, c)
        } else if delta.abs() <= SMALL_PHASE {
            let (sd, cd) = small_sin_cos(delta);
            (s * cd + c * sd, c * cd - s * sd)
        } else {
            let p = self.s.motion.phase(t);
            self.phase.set((t.to_bits(), p.0, p.1));
            p
        };
        self.last_phase.set((t.to_bits(), p.0, p.1));
        p
    }

    /// Computes the phase at `t` in full and makes it the anchor (once per step).
    fn anchor_phase(&self, t: f64) {
        let p = self.s.motion.phase(t);
        self.phase.set((t.to_bits(), p.0, p.1));
        self.last_phase.set((t.to_bits(), p.0, p.1));
    }

    fn pose_of(&self, y: &State) -> Pose {
        if self.centroid == Vec2::zeros() {
            return Pose::new(y.x, y.y, y.z);
        }
        let c = rotation(y.z) * self.centroid;
        Pose::new(y.x - c.x, y.y - c.y, y.z)
    }

    fn state_of(&self, pose: &Pose) -> State {
        let c = pose.transform_point(self.centroid);
        State::new(c.x, c.y, pose.theta)
    }

    fn gap(&self, j: usize, y: &State, t: f64) -> f64 {
        let p = self.finger(j, t).0;
        finger_gap(&self.s.object.shape, &self.pose_of(y), p, self.s.finger_radius)
    }

    /// The fingers within reach of the object.
    fn mode_at(&self, y: &State, t: f64) -> u32 {
        (0..self.fingers()).fold(0, |m, j| if self.gap(j, y, t) <= self.reach { m | (1 << j) } else { m })
    }

    /// Fills `self.contacts` with the contacts of the fingers in `mode`.
    fn collect_contacts(&mut self, y: &State, t: f64, mode: u32) {
        self.contacts.clear();
        self.finger_velocities.clear();
        let pose = self.pose_of(y);
        for j in 0..self.fingers() {
            if mode & (1 << j) != 0 {
                let (p, v) = self.finger(j, t);
                self.finger_velocities.push((j, p, v));
                finger_contacts(
                    &self.s.object.shape,
                    &pose,
                    j,
                    p,
                    self.s.finger_radius,
                    Reach::Closest(self.reach),
                    &mut self.contacts,
                );
            }
        }
        self.contacts.truncate(MAX_CONTACTS);
    }

    /// The object's twist at the centre of friction (= dy/dt) with the current contact set.
    fn velocity(&mut self, y: &State, t: f64) -> Result<Twist, Squeezed> {
        if self.frictional {
            return self.frictional_velocity(y, t);
        }
        self.collect_contacts(y, t, self.mode);
        self.constraints.clear();
        let cof = Vec2::new(y.x, y.y);
        for c in &self.contacts {
            let w = c.wrench(cof);
            let v_f =
                self.finger_velocities.iter().find(|(j, _, _)| *j == c.finger).map_or(Vec2::zeros(), |(_, _, v)| *v);
            self.constraints.push(Constraint { a: Twist::new(w[0], w[1], w[2]), b: c.normal.dot(&v_f) });
        }
        self.evaluations += 1;
        let solution = self.solver.solve(&self.constraints, &self.s.object.support, y.z)?;
        self.pushing_fingers = self
            .contacts
            .iter()
            .zip(&solution.forces)
            .fold(0, |m, (c, &f)| if f > 0.0 { m | (1 << c.finger) } else { m });
        if self.keep_solution {
            self.last = Some(solution);
        }
        Ok(solution.twist)
    }

    /// [`Integrator::velocity`] with fingertip friction or a point support.
    fn frictional_velocity(&mut self, y: &State, t: f64) -> Result<Twist, Squeezed> {
        self.collect_contacts(y, t, self.mode);
        self.frictional_contacts.clear();
        let cof = Vec2::new(y.x, y.y);
        // Chuck fingers are fixed to the hand: their surfaces also turn at the hand's rate.
        let finger_spin = self.s.motion.angular_rate();
        let mut per_finger = [0usize; MAX_FINGERS];
        for c in &self.contacts {
            let (centre, v_f) = self
                .finger_velocities
                .iter()
                .find(|(j, _, _)| *j == c.finger)
                .map_or((Vec2::zeros(), Vec2::zeros()), |(_, p, v)| (*p, *v));
            let surface = v_f + perp(c.point - centre) * finger_spin;
            let tangent = perp(c.normal);
            let arm = c.point - cof;
            let order = per_finger[c.finger];
            per_finger[c.finger] += 1;
            self.frictional_contacts.push(FingerContact {
                id: c.finger * MAX_CONTACTS + order,
                normal: Twist::new(c.normal.x, c.normal.y, crate::geometry::cross(arm, c.normal)),
                tangent: Twist::new(tangent.x, tangent.y, crate::geometry::cross(arm, tangent)),
                normal_speed: c.normal.dot(&surface),
                tangent_speed: tangent.dot(&surface),
                mu: self.s.finger_friction.of(c.finger),
            });
        }
        self.evaluations += 1;
        // A blocked solve leaves the slot as it was: the last solution stays the last one.
        let solution = self.last_frictional.get_or_insert(FrictionalSolution::AT_REST);
        if let Err(blocked) =
            self.frictional_solver.solve_into(&self.frictional_contacts, &self.s.object.support, y.z, solution)
        {
            self.last_block = Some(blocked);
            return Err(Squeezed);
        }
        self.pushing_fingers = self
            .contacts
            .iter()
            .zip(&solution.normal_forces)
            .fold(0, |m, (c, &f)| if f > 0.0 { m | (1 << c.finger) } else { m });
        Ok(solution.twist)
    }

    fn run_from(mut self, initial_pose: Pose, observer: &mut impl Observer) -> SimResult {
        self.keep_solution = observer.enabled();
        let mut y = self.state_of(&initial_pose);
        let n = self.fingers();
        if (0..n).any(|j| self.gap(j, &y, 0.0) < -INTERFERENCE_TOLERANCE) {
            return self.result(Outcome::Interference, 0.0, &y);
        }
        self.mode = self.mode_at(&y, 0.0);
        let mut t = 0.0;
        self.observe(observer, t, &y);
        let min_step = MIN_STEP_FRACTION * self.t_end.max(self.s.dt);
        let mut h = self.s.dt;
        let mut k1: Option<Twist> = None;
        let interval = if observer.enabled() { observer.sample_interval() } else { None };
        let end = loop {
            if t >= self.t_end {
                break End::Finished;
            }
            if self.steps >= self.params.max_steps {
                break End::Timeout;
            }
            if self.mode == 0 {
                let next = self.next_contact_static(&y, t);
                if let Some(dt_sample) = interval {
                    self.observe_static(observer, t, next.map_or(self.t_end, |(tc, _)| tc), dt_sample, &y);
                }
                match next {
                    None => {
                        t = self.t_end;
                        break End::Finished;
                    }
                    Some((tc, j)) => {
                        t = tc;
                        self.mode = self.mode_at(&y, t) | (1 << j);
                        k1 = None;
                        self.steps += 1;
                        self.observe(observer, t, &y);
                        continue;
                    }
                }
            }
            self.anchor_phase(t);
            let f1 = match k1 {
                Some(k) => k,
                None => match self.velocity(&y, t) {
                    Ok(q) => q,
                    Err(Squeezed) => break End::Blocked,
                },
            };
            let cap = self.travel_cap(&y, t, &f1);
            let mut h_try = h.min(cap).min(self.t_end - t);
            let mut event: Option<usize> = None;
            let mut located = 0u32;
            let mut refinements = 0;
            let mut rejected = false;
            let step = loop {
                if h_try < min_step {
                    break None;
                }
                match self.dp5(&y, t, h_try, f1) {
                    Err(Squeezed) => h_try *= 0.25,
                    Ok((y5, err, f7)) => {
                        if err > 1.0 {
                            rejected = true;
                            h_try *= (0.9 * err.powf(-0.2)).max(0.1);
                            continue;
                        }
                        // Retaking a step up to one finger's onset can reveal another finger's earlier
                        // one: check again, leaving out the fingers already located.
                        if let Some((tau, j)) = self.onset_within(&y, &f1, &y5, &f7, t, h_try, located) {
                            h_try = tau;
                            event = Some(j);
                            located |= 1 << j;
                            refinements = 0;
                            continue;
                        }
                        // The onset was located on the step's interpolant: correct it on the integrated
                        // state by secant steps until the finger's gap closes to the local tolerance.
                        if let Some(j) = event.filter(|j| self.mode & (1 << j) == 0) {
                            let g_end = self.gap(j, &y5, t + h_try);
                            if g_end.abs() > self.tol && refinements < MAX_ONSET_REFINEMENTS {
                                let g_start = self.gap(j, &y, t);
                                let next = h_try * g_start / (g_start - g_end);
                                if next.is_finite() && next > 0.0 && next < h_try * 1.5 {
                                    h_try = next;
                                    refinements += 1;
                                    continue;
                                }
                            }
                        }
                        // Grow by at most MAX_GROWTH, and not at all right after a rejection (contact
                        // switches make the error jump; growing fast past them costs rejected steps).
                        let growth = if rejected { 1.0 } else { MAX_GROWTH };
                        h = h_try * if err > 0.0 { (0.9 * err.powf(-0.2)).clamp(0.2, growth) } else { growth };
                        break Some((y5, f7));
                    }
                }
            };
            let Some((y5, f7)) = step else {
                // The hand cannot advance even by a vanishing step: the contacts block it.
                break End::Blocked;
            };
            let t_prev = t;
            let y_prev = y;
            t = if (self.t_end - (t + h_try)).abs() <= min_step { self.t_end } else { t + h_try };
            y = y5;
            self.steps += 1;
            // Every finger now within reach (or just located) is in contact: close their gaps, then
            // settle the contact set on the projected pose.
            let event_mask = event.map_or(0, |j| 1 << j);
            let within = self.mode | self.mode_at(&y, t) | event_mask;
            let projected = self.project(&mut y, t, within, event);
            let mode = self.mode_at(&y, t) | event_mask;
            k1 = if projected || mode != self.mode { None } else { Some(f7) };
            let previous_mode = self.mode;
            self.mode = mode;
            if let Some(dt_sample) = interval {
                let new_mode = self.mode;
                self.mode = previous_mode;
                self.observe_dense(observer, (t_prev, &y_prev, &f1), t, dt_sample);
                self.mode = new_mode;
            }
            self.observe(observer, t, &y);
        };
        let outcome = self.classify(&y, t, end);
        self.result(outcome, t.min(self.t_end), &y)
    }

    fn result(&self, outcome: Outcome, time: f64, y: &State) -> SimResult {
        SimResult {
            outcome,
            time,
            final_pose: self.pose_of(y),
            steps: self.steps,
            evaluations: self.evaluations,
            ambiguous: self.frictional_solver.ambiguous,
            wedged: outcome == Outcome::Jammed && self.last_block == Some(Blocked::Wedged),
        }
    }

    fn classify(&self, y: &State, t: f64, end: End) -> Outcome {
        if end == End::Timeout {
            return Outcome::Timeout;
        }
        let pose = self.pose_of(y);
        let goal = self.s.goal;
        let tol = self.s.tolerance;
        let position_ok = (pose.translation() - goal.translation()).norm() <= tol.position;
        let angle_ok =
            matches!(self.s.object.shape, Shape::Disc { .. }) || wrap_angle(pose.theta - goal.theta).abs() <= tol.angle;
        let held = (0..self.fingers()).all(|j| self.gap(j, y, t.min(self.t_end)) <= tol.position);
        if position_ok && angle_ok && held {
            Outcome::Grasped
        } else if end == End::Blocked {
            Outcome::Jammed
        } else {
            Outcome::Escaped
        }
    }

    /// One Dormand–Prince 5(4) step: the 5th-order solution, its error estimate relative to the local
    /// tolerance, and the derivative at its end (first-same-as-last).
    fn dp5(&mut self, y: &State, t: f64, h: f64, k1: Twist) -> Result<(State, f64, Twist), Squeezed> {
        const C2: f64 = 1.0 / 5.0;
        const C3: f64 = 3.0 / 10.0;
        const C4: f64 = 4.0 / 5.0;
        const C5: f64 = 8.0 / 9.0;
        const A21: f64 = 1.0 / 5.0;
        const A31: f64 = 3.0 / 40.0;
        const A32: f64 = 9.0 / 40.0;
        const A41: f64 = 44.0 / 45.0;
        const A42: f64 = -56.0 / 15.0;
        const A43: f64 = 32.0 / 9.0;
        const A51: f64 = 19372.0 / 6561.0;
        const A52: f64 = -25360.0 / 2187.0;
        const A53: f64 = 64448.0 / 6561.0;
        const A54: f64 = -212.0 / 729.0;
        const A61: f64 = 9017.0 / 3168.0;
        const A62: f64 = -355.0 / 33.0;
        const A63: f64 = 46732.0 / 5247.0;
        const A64: f64 = 49.0 / 176.0;
        const A65: f64 = -5103.0 / 18656.0;
        const B1: f64 = 35.0 / 384.0;
        const B3: f64 = 500.0 / 1113.0;
        const B4: f64 = 125.0 / 192.0;
        const B5: f64 = -2187.0 / 6784.0;
        const B6: f64 = 11.0 / 84.0;
        const E1: f64 = 71.0 / 57600.0;
        const E3: f64 = -71.0 / 16695.0;
        const E4: f64 = 71.0 / 1920.0;
        const E5: f64 = -17253.0 / 339200.0;
        const E6: f64 = 22.0 / 525.0;
        const E7: f64 = -1.0 / 40.0;
        let k2 = self.velocity(&(y + k1 * (h * A21)), t + C2 * h)?;
        let k3 = self.velocity(&(y + (k1 * A31 + k2 * A32) * h), t + C3 * h)?;
        let k4 = self.velocity(&(y + (k1 * A41 + k2 * A42 + k3 * A43) * h), t + C4 * h)?;
        let k5 = self.velocity(&(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h), t + C5 * h)?;
        let k6 = self.velocity(&(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h), t + h)?;
        let y5 = y + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
        let k7 = self.velocity(&y5, t + h)?;
        let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let err = e.x.abs().max(e.y.abs()).max(e.z.abs() * self.length) / self.tol;
        Ok((y5, err, k7))
    }

    /// The longest step that keeps the onset checks at the step's midpoint and end from missing a
    /// contact: a finger outside the contact set may travel, relative to the object, at most its gap
    /// plus a quarter of min(r_F, r_O).
    fn travel_cap(&self, y: &State, t: f64, q: &Twist) -> f64 {
        let relative_speed = self.s.motion.speed_bound() + q.xy().norm() + q.z.abs() * self.length;
        // Onset is checked at ONSET_SAMPLES points along the step: between two of them a finger may
        // travel a quarter of the smaller radius. On a non-convex part a finger already in contact can
        // also slide into a notch, which the step's own error control does not see: keep its steps short.
        let samples = if self.convex { ONSET_SAMPLES as f64 } else { 1.0 };
        let allowance = samples * TRAVEL_FRACTION * self.s.finger_radius.min(self.length);
        (0..self.fingers())
            .filter(|j| self.mode & (1 << j) == 0)
            .map(|j| (self.gap(j, y, t).max(0.0) + allowance) / relative_speed)
            .fold(f64::INFINITY, f64::min)
    }

    /// The earliest time within the step at which a finger outside the contact set reaches the object,
    /// as `(tau, finger)` with `tau` measured from the step's start.
    /// For a finger in the contact set, only the polygon edges it did not touch at the step's start
    /// count (a finger sliding into a notch meets a second edge).
    #[allow(clippy::too_many_arguments)]
    fn onset_within(
        &self,
        y0: &State,
        f0: &Twist,
        y1: &State,
        f1: &Twist,
        t: f64,
        h: f64,
        skip: u32,
    ) -> Option<(f64, usize)> {
        let penetration = self.reach;
        let mut earliest: Option<(f64, usize)> = None;
        let reach_speed =
            self.s.motion.speed_bound() + f0.xy().norm().max(f1.xy().norm()) + f0.z.abs().max(f1.z.abs()) * self.length;
        let convex = self.convex;
        // The sample instants along the step, shared by every finger: time, pose and hand phase. The last
        // is the step's end, taken from the step itself rather than the interpolant.
        let mut samples: Option<[Instant; ONSET_SAMPLES]> = None;
        let at = |tau: f64, y: &State| (t + tau, self.pose_of(y), self.phase_at(t + tau));
        for j in 0..self.fingers() {
            let in_mode = self.mode & (1 << j) != 0;
            if skip & (1 << j) != 0 || (in_mode && convex) {
                // A finger on a convex object only ever touches it at its closest point.
                continue;
            }
            let shape = &self.s.object.shape;
            let r_f = self.s.finger_radius;
            let touched = if in_mode {
                touched_edges(shape, &self.pose_of(y0), self.finger(j, t).0, r_f, self.reach)
            } else {
                EdgeSet::default()
            };
            let gap = |(tt, pose, phase): &Instant| {
                let p = self.s.motion.finger_at_phase(j, *tt, *phase).0;
                if in_mode {
                    gap_to_other_edges(shape, pose, p, r_f, &touched)
                } else {
                    finger_gap(shape, pose, p, r_f)
                }
            };
            let g0 = gap(&at(0.0, y0));
            // A finger that cannot cover its gap within the step needs no look; one that can is checked
            // at ONSET_SAMPLES points along the step, so that a brief graze past a corner is seen.
            if g0 > reach_speed * h {
                continue;
            }
            let samples = samples.get_or_insert_with(|| {
                std::array::from_fn(|i| {
                    let k = i + 1;
                    let s = k as f64 / ONSET_SAMPLES as f64;
                    if k == ONSET_SAMPLES { at(h, y1) } else { at(h * s, &hermite(y0, f0, y1, f1, h, s)) }
                })
            });
            let Some(k) = samples.iter().position(|s| gap(s) < -penetration) else {
                continue;
            };
            let (hi, g_hi) = (h * (k + 1) as f64 / ONSET_SAMPLES as f64, gap(&samples[k]));
            let gap_at = |tau: f64| gap(&at(tau, &hermite(y0, f0, y1, f1, h, tau / h)));
            let tau = illinois(gap_at, 0.0, g0, hi, g_hi, self.tol, h * 1e-12);
            if earliest.is_none_or(|(e, _)| tau < e) {
                earliest = Some((tau, j));
            }
        }
        earliest
    }

    /// With the object at rest, the first time after `t0` (up to the end of the motion) at which a
    /// finger comes within reach, and which finger ([`free_flight`] advancement: never overshoots).
    fn next_contact_static(&self, y: &State, t0: f64) -> Option<(f64, usize)> {
        let pose = self.pose_of(y);
        let motion = &self.s.motion;
        let mut t = t0;
        for _ in 0..MAX_FREE_ITERATIONS {
            let (speed, accel) = (motion.speed_bound_after(t), motion.acceleration_bound_after(t));
            let mut step = f64::INFINITY;
            for j in 0..self.fingers() {
                let (p, v) = self.finger(j, t);
                let (gap, safe) = free_flight(&self.s.object.shape, &pose, p, v, speed, accel, self.s.finger_radius);
                if gap <= self.reach {
                    return Some((t, j));
                }
                step = step.min(safe);
            }
            if t >= self.t_end {
                return None;
            }
            t = (t + step).min(self.t_end);
        }
        // Creeping along a finger that grazes the object without touching: resume integrating there.
        Some((t, (0..self.fingers()).min_by(|&a, &b| self.gap(a, y, t).total_cmp(&self.gap(b, y, t)))?))
    }

    /// Moves the pose the least distance that closes the gaps of the contacts that push (and of the
    /// contact just made), so that penetration and separation drift cannot accumulate. Returns whether
    /// the pose changed.
    fn project(&mut self, y: &mut State, t: f64, mode: u32, event: Option<usize>) -> bool {
        self.collect_contacts(y, t, mode);
        let pushing_fingers = self.pushing_fingers;
        let cof = Vec2::new(y.x, y.y);
        let mut rows: Vec<(Vector3<f64>, f64)> = Vec::new();
        let mut worst: f64 = 0.0;
        for c in &self.contacts {
            let pushing = pushing_fingers & (1 << c.finger) != 0;
            if c.gap < 0.0 || pushing || Some(c.finger) == event {
                let w = c.wrench(cof);
                // A normal through the centre of friction cannot turn the object (see `pushing`).
                let arm = if w[2].abs() <= ROTATION_FREE_TOLERANCE * self.length { 0.0 } else { w[2] };
                let row = Vector3::new(w[0], w[1], arm / self.length);
                if rows.len() < 3 && rows.iter().all(|(r, _)| r.normalize().dot(&row.normalize()).abs() < 1.0 - 1e-9) {
                    rows.push((row, -c.gap));
                    worst = worst.max(c.gap.abs());
                }
            }
        }
        if rows.is_empty() || worst <= self.tol {
            return false;
        }
        let k = rows.len();
        let mut g = Matrix3::identity();
        for a in 0..k {
            for b in 0..k {
                g[(a, b)] = rows[a].0.dot(&rows[b].0);
            }
        }
        let Some(inv) = g.fixed_view::<3, 3>(0, 0).into_owned().try_inverse() else { return false };
        let rhs = Vector3::from_fn(|i, _| if i < k { rows[i].1 } else { 0.0 });
        let lambda = inv * rhs;
        let mut delta = Vector3::zeros();
        for (i, (row, _)) in rows.iter().enumerate() {
            delta += row * lambda[i];
        }
        y.x += delta.x;
        y.y += delta.y;
        y.z += delta.z / self.length;
        true
    }

    fn finger_positions(&self, t: f64) -> Vec<Vec2> {
        (0..self.fingers()).map(|j| self.finger(j, t.min(self.t_end)).0).collect()
    }

    fn observe(&mut self, observer: &mut impl Observer, t: f64, y: &State) {
        if !observer.enabled() {
            return;
        }
        let fingers = self.finger_positions(t);
        // Reporting must not disturb the run: keep its counters, warm start and last solution.
        let (evaluations, last, last_frictional, pushing, solver, frictional_solver, block) = (
            self.evaluations,
            self.last,
            self.last_frictional,
            self.pushing_fingers,
            self.solver.clone(),
            self.frictional_solver.clone(),
            self.last_block,
        );
        let ok = self.velocity(y, t).is_ok();
        let (solved, solved_frictional) = (self.last.filter(|_| ok), self.last_frictional.filter(|_| ok));
        self.evaluations = evaluations;
        self.last = last;
        self.last_frictional = last_frictional;
        self.pushing_fingers = pushing;
        self.solver = solver;
        self.frictional_solver = frictional_solver;
        self.last_block = block;
        let frictional = self.frictional;
        let forces: Vec<ContactForce> = self
            .contacts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if frictional {
                    let s = solved_frictional;
                    ContactForce {
                        contact: *c,
                        force: s.map_or(0.0, |s| s.normal_forces[i]),
                        tangent_force: s.map_or(0.0, |s| s.tangent_forces[i]),
                        mode: s.map_or(ContactMode::Separating, |s| s.modes[i]),
                    }
                } else {
                    let force = solved.map_or(0.0, |s| s.forces[i]);
                    let mode = if force > 0.0 { ContactMode::SlidingPositive } else { ContactMode::Separating };
                    ContactForce { contact: *c, force, tangent_force: 0.0, mode }
                }
            })
            .collect();
        observer.record(t, self.pose_of(y), &fingers, &forces);
    }

    fn observe_static(&mut self, observer: &mut impl Observer, t0: f64, t1: f64, interval: f64, y: &State) {
        let mut t = t0 + interval;
        while t < t1 {
            observer.record(t, self.pose_of(y), &self.finger_positions(t), &[]);
            t += interval;
        }
    }

    /// Samples inside an accepted step, each by its own Dormand–Prince step from the step's start: more
    /// faithful than an interpolant, but not error-controlled themselves, so where a contact switches
    /// inside the step a sample may overlap the object by up to ~1e-6 m that the step's end does not.
    fn observe_dense(
        &mut self,
        observer: &mut impl Observer,
        (t0, y0, f0): (f64, &State, &Twist),
        t1: f64,
        interval: f64,
    ) {
        let (evaluations, last, pushing, mode, solver, frictional_solver) = (
            self.evaluations,
            self.last,
            self.pushing_fingers,
            self.mode,
            self.solver.clone(),
            self.frictional_solver.clone(),
        );
        let mut t = t0 + interval;
        while t < t1 {
            self.mode = mode;
            if let Ok((y, _, _)) = self.dp5(y0, t0, t - t0, *f0) {
                self.observe(observer, t, &y);
            }
            t += interval;
        }
        self.evaluations = evaluations;
        self.last = last;
        self.pushing_fingers = pushing;
        self.solver = solver;
        self.frictional_solver = frictional_solver;
    }
}

/// Cubic Hermite interpolation of the state at fraction `s` of a step of length `h`.
fn hermite(y0: &State, f0: &Twist, y1: &State, f1: &Twist, h: f64, s: f64) -> State {
    let s2 = s * s;
    let s3 = s2 * s;
    y0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + f0 * (h * (s3 - 2.0 * s2 + s))
        + y1 * (-2.0 * s3 + 3.0 * s2)
        + f1 * (h * (s3 - s2))
}

/// The Illinois variant of regula falsi on a bracket `[a, b]` with `fa > 0 > fb`: returns a point where
/// `|f| <= tol`, or the bracket's upper end once it is narrower than `x_tol`.
fn illinois(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
    x_tol: f64,
) -> f64 {
    let mut side = 0;
    for _ in 0..100 {
        if b - a <= x_tol {
            break;
        }
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c.is_finite() && c > a && c < b { c } else { 0.5 * (a + b) };
        let fc = f(c);
        if fc.abs() <= tol {
            return c;
        }
        if fc > 0.0 {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// `(sin d, cos d)` for `|d| <= SMALL_PHASE` by their Taylor series to order 17 and 16 (truncation
/// below 1e-19).
fn small_sin_cos(d: f64) -> (f64, f64) {
    // 1/((2k)(2k+1)) and 1/((2k−1)(2k)) for k = 1..=8: the nested (Horner) forms of the two series.
    const SIN: [f64; 8] =
        [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0, 1.0 / 156.0, 1.0 / 210.0, 1.0 / 272.0];
    const COS: [f64; 8] =
        [1.0 / 2.0, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0, 1.0 / 132.0, 1.0 / 182.0, 1.0 / 240.0];
    let d2 = d * d;
    let mut s = 1.0;
    let mut c = 1.0;
    for k in (0..8).rev() {
        s = 1.0 - d2 * SIN[k] * s;
        c = 1.0 - d2 * COS[k] * c;
    }
    (d * s, c)
}

/// An angle wrapped into (−pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}
