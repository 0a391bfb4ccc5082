//! The problem a search solves (strategies, R_a points, models) and the values of its ask/tell
//! protocol: questions, outcomes, trials, statuses.

use super::*;

/// The search methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodKind {
    /// Every strategy, in lattice order.
    Exhaustive,
    /// A seeded random order, until certified.
    Random,
    /// Eq. (10) of the paper, until certified.
    Noda,
    /// Best objective first, until certified.
    Active,
}

impl MethodKind {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            MethodKind::Exhaustive => "exhaustive",
            MethodKind::Random => "random",
            MethodKind::Noda => "noda",
            MethodKind::Active => "active",
        }
    }
}

/// The problem: a scenario whose motion the strategy replaces, the space, and R_a's lattice points.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Object, fingers, goal, tolerance and dt (its motion is replaced by each strategy's).
    pub scenario: Scenario,
    /// The motion with the searched parameters left open.
    pub template: MotionTemplate,
    /// The strategy lattice.
    pub space: Space,
    /// R_a's lattice points, likeliest failures first.
    pub ra_points: Vec<([i64; 3], Pose)>,
    /// The lattice step of R_a's points (m).
    pub step: f64,
    /// The orientation step of R_a's points (rad), for a 3-D R_a.
    pub theta_step: Option<f64>,
    /// R_a's orientation range, for a 3-D R_a.
    pub ra_theta: Option<[f64; 2]>,
    /// The fingertip frictions of a model set under which R_a ⊆ R_g must hold for every model
    /// (empty: the scenario's own model alone).
    pub models: Vec<f64>,
}

/// Why a strategy needed no trial.
#[derive(Debug, Clone, PartialEq)]
pub enum Precheck {
    /// It must be tried.
    Passed,
    /// A finger overlaps the object at this R_a point (index into `ra_points`) at t = 0.
    Interference(usize),
    /// Its parameters make no valid motion.
    Invalid(String),
}

/// A strategy of the space.
#[derive(Debug, Clone)]
pub struct Strategy {
    /// Its parameter values.
    pub params: Vec<(Param, f64)>,
    /// Its scenario, if the parameters make a valid motion.
    pub scenario: Option<Scenario>,
    /// The time T to reach the planned grasp (s); infinite for invalid strategies.
    pub time: f64,
    /// The hand's path ([`path_key`]); strategies that share it share every outcome.
    pub path: Vec<i64>,
    /// Whether T is analytic (else from a simulation at the goal).
    pub analytic_time: bool,
    /// The pre-check's verdict.
    pub precheck: Precheck,
}

impl Strategy {
    /// The objective 1/T.
    pub fn objective(&self) -> f64 {
        1.0 / self.time
    }
}

/// Where a trial's outcome came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Oracle {
    /// The grasp simulator.
    Simulation,
    /// Physical trials on a bench.
    Bench,
}

/// The outcome of one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    /// Whether every R_a point tried was grasped (and all were tried).
    pub feasible: bool,
    /// The failing R_a points found (indices into `ra_points`); a trial may stop at the first.
    pub failed_points: Vec<usize>,
    /// Grasp simulations (or physical grasps) the trial took.
    pub simulations: u64,
    /// Wall time of the trial (s), measured by the caller.
    pub seconds: f64,
    /// Who answered it.
    pub oracle: Oracle,
}

/// A trial: which strategy, and what came of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// 1-based trial number.
    pub index: usize,
    /// The strategy tried (index in the space).
    pub strategy: usize,
    /// Its outcome.
    pub outcome: TrialOutcome,
}

/// The next thing a search needs.
#[derive(Debug, Clone, PartialEq)]
pub enum Ask {
    /// Try a strategy: check R_a's points in this order (indices into `ra_points`).
    Trial {
        /// The strategy.
        strategy: usize,
        /// The R_a points, in the order to try them.
        points: Vec<usize>,
    },
    /// Measure a tied feasible strategy's whole R_g ([`robustness_lattice`]) to break the tie.
    Robustness {
        /// The strategy.
        strategy: usize,
    },
    /// Nothing more: the search is over.
    Done,
}

/// Questions handed out and not answered yet, for [`Search::ask_excluding`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Pending {
    /// Strategies whose trial is out.
    pub trials: BTreeSet<usize>,
    /// Strategies whose robustness region is out.
    pub robustness: BTreeSet<usize>,
}

/// The state of a strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Not tried yet.
    Untested,
    /// Infeasible by the pre-check.
    Prechecked,
    /// Tried: R_a ⊆ R_g.
    Feasible,
    /// Tried: some R_a point fails.
    Infeasible,
    /// Infeasible without a trial: a strategy along the same hand path (only faster or slower) failed
    /// (active search only).
    Inferred,
}

/// What a search found.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOutcome {
    /// The optimum strategy, if a feasible one was found.
    pub optimum: Option<usize>,
    /// Every feasible strategy tied with the optimum's objective (including it).
    pub ties: Vec<usize>,
    /// Whether no untried strategy can beat the optimum (false when stopped by `max_trials`).
    pub certified: bool,
    /// 1-based index of the trial that evaluated the optimum.
    pub trials_to_optimum: Option<usize>,
    /// Grasp simulations in all (trials and robustness regions).
    pub evaluations: u64,
    /// Strategies settled by the pre-check.
    pub prechecked: usize,
    /// Strategies settled as infeasible by a failed strategy along the same hand path.
    pub inferred: usize,
}
