//! The public types of a grasp simulation: its inputs ([`Scenario`], [`Object`], [`FingerFriction`],
//! [`Tolerance`], [`Params`]), its result ([`SimResult`], [`Outcome`]) and the [`Observer`] of a run.

use super::*;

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
pub struct FingerFriction(pub(super) [f64; MAX_FINGERS]);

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
    pub(super) shape: Shape,
    pub(super) support: Support,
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
    /// Whether a scenario that a specialised path reproduces takes it (default: true): a uniformly
    /// loaded disc with frictionless fingertips, run without an observer, takes the translation-only
    /// disc path, which returns the general integrator's result to rounding at a fraction of its cost.
    /// `false` always runs the general integrator (to compare the two).
    pub specialised: bool,
    /// Whether a run that stops at a suspected wedge proves it with a certificate (default: true).
    /// `false` leaves it unproved (`wedged` false, `unproved_wedge` true): for callers that read
    /// only the outcome, which a proof never changes, and which run many simulations.
    pub prove_wedges: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params { max_steps: 200_000, specialised: true, prove_wedges: true }
    }
}

impl Params {
    /// The default limits on the general integrator alone (no specialised path).
    pub fn general() -> Self {
        Params { specialised: false, ..Params::default() }
    }

    /// The defaults for a caller that reads only the outcome: no wedge is proved.
    pub fn outcome_only() -> Self {
        Params { prove_wedges: false, ..Params::default() }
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
    /// Whether the hand was blocked by friction locking the object (wedging) rather than by a squeeze:
    /// only when it was proved at the state where the run stopped (to rounding: the last failed solve
    /// of a vanishing step):
    /// the frictionless problem there moves the object, no frictional mode is consistent even to
    /// the confirming enumeration of [`crate::frictional`], and a [`crate::frictional::WedgeCertificate`]
    /// proves that none exists.
    pub wedged: bool,
    /// Whether the run stopped where neither enumeration found a consistent frictional mode but no
    /// certificate proved that none exists: a jam that is not reported as a wedge (`wedged` is false).
    pub unproved_wedge: bool,
    /// Accepted steps across which a pushing finger's line of force passed through a foot of a point
    /// support that stood still at the step's start: the instants where pivoting about that foot
    /// would take an unbounded rate, crossed by step control (0 under uniform pressure).
    pub singular_crossings: u64,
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
    /// Whether the run should end now; asked once per step, even when the observer is not
    /// [`enabled`](Observer::enabled). `true` ends it as a [`Outcome::Timeout`] at that step: a caller
    /// that stops a run (its request has gone) has no use for the result.
    fn should_stop(&mut self) -> bool {
        false
    }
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
