//! The optimal robust grasping strategy (section V): over a lattice of strategies, maximise the
//! objective 1/T subject to R_a ⊆ R_g, by trials.
//!
//! The search is an ask/tell state machine: [`Search::ask`] proposes the next trial (a strategy and the
//! order in which to try R_a's lattice points), [`Search::tell_trial`] takes its outcome, from the
//! simulator ([`run`]) or from a bench. Given the same tells it asks the same questions, so a search is
//! resumed by replaying its stored trials, and simulated and physical trials can be mixed.
//! [`Search::ask_excluding`] asks while other questions are out, so that several workers can run one
//! search's trials in parallel without proposing the same strategy twice.
//!
//! Every method uses what is exact and free: the objective is known before any trial (analytically or
//! from one simulation at the goal, [`strategy_time`]); a strategy whose fingers overlap the object at
//! some R_a point at t = 0 is infeasible without a trial (the pre-check, counted apart); and a trial stops
//! at its first failing R_a point. They differ in the order of trials and in when they stop:
//!
//! - `exhaustive` tries the strategies in lattice order (the reference),
//! - `random` in a seeded random order,
//! - `noda` in the order of eq. (10) ([`crate::noda`]),
//! - `active` in the order of the objective, best first;
//!
//! and every one stops as soon as the optimum is certified: a feasible strategy is known and every
//! strategy with a better or equal objective has been tried (or pre-checked). The strategies left then
//! are all strictly slower than the optimum (dominated in T), so none of them can be the optimum or tie
//! with it: skipping them changes neither. The exhaustive search's trials are therefore the first trials
//! of one that tries every strategy in lattice order, up to the last strategy at least as fast as the
//! optimum; with no feasible strategy it tries them all. Ties in the objective are
//! then broken by robustness, the measure of the strategy's whole R_g (see [`robustness_lattice`]),
//! which is asked for as [`Ask::Robustness`]. `active` additionally tries first the R_a points that
//! failed most recently, which a neighbouring strategy usually fails too, and settles without a trial
//! every strategy that moves the fingers along the same paths as one that failed (only at another
//! rate: the same ratio theta_dot/l_dot for a chuck, any speed scale for a linear hand).

use crate::coverage::{self, Mode};
use crate::lattice::{Axis, Lattice};
use crate::noda::NodaModel;
use crate::region::{Cancelled, Control, Method};
use crate::strategy::{MotionTemplate, Param, Space, TIME_TIE_TOLERANCE, path_key, reach_radius, strategy_time};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Scenario, interferes_at};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

/// Failing R_a points remembered to be tried first in later trials.
const FAILURE_MEMORY: usize = 32;
/// R_a points checked per parallel batch in a trial: small, so that a trial stops soon after a failure.
pub const TRIAL_BATCH: usize = 16;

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

/// An ask/tell search over a strategy lattice.
#[derive(Debug)]
pub struct Search {
    problem: Problem,
    method: MethodKind,
    strategies: Vec<Strategy>,
    status: Vec<Status>,
    trials: Vec<Trial>,
    robustness: BTreeMap<usize, (f64, u64)>,
    /// The order of trials for the methods that have one.
    order: Vec<usize>,
    memory: Vec<usize>,
    noda: Option<NodaModel>,
    max_trials: usize,
}

impl Search {
    /// Prepares a search: builds every strategy, its time and its pre-check (in parallel).
    pub fn new(problem: Problem, method: MethodKind, seed: u64, max_trials: usize) -> Self {
        let strategies: Vec<Strategy> =
            (0..problem.space.len()).into_par_iter().map(|i| build_strategy(&problem, i)).collect();
        let status = strategies
            .iter()
            .map(|s| if s.precheck == Precheck::Passed { Status::Untested } else { Status::Prechecked })
            .collect();
        let mut order: Vec<usize> = (0..strategies.len()).collect();
        match method {
            MethodKind::Exhaustive | MethodKind::Noda => {}
            MethodKind::Random => order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed)),
            MethodKind::Active => {
                order.sort_by(|&a, &b| strategies[a].time.total_cmp(&strategies[b].time).then(a.cmp(&b)))
            }
        }
        let noda = (method == MethodKind::Noda).then(|| NodaModel::new(&problem.space));
        Search {
            problem,
            method,
            strategies,
            status,
            trials: Vec::new(),
            robustness: BTreeMap::new(),
            order,
            memory: Vec::new(),
            noda,
            max_trials,
        }
    }

    /// The problem.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The method.
    pub fn method(&self) -> MethodKind {
        self.method
    }

    /// Every strategy of the space.
    pub fn strategies(&self) -> &[Strategy] {
        &self.strategies
    }

    /// The state of every strategy.
    pub fn status(&self) -> &[Status] {
        &self.status
    }

    /// The trials so far.
    pub fn trials(&self) -> &[Trial] {
        &self.trials
    }

    /// The robustness measures (and their simulations) so far.
    pub fn robustness(&self) -> &BTreeMap<usize, (f64, u64)> {
        &self.robustness
    }

    /// The best feasible time found so far.
    pub fn best_time(&self) -> Option<f64> {
        (0..self.strategies.len())
            .filter(|&i| self.status[i] == Status::Feasible)
            .map(|i| self.strategies[i].time)
            .min_by(f64::total_cmp)
    }

    fn tied(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= TIME_TIE_TOLERANCE * a.abs().max(b.abs())
    }

    /// Whether the best feasible strategy is proved optimal (every strategy at least as good has been
    /// decided); with no feasible strategy, whether every strategy has been decided.
    pub fn certified(&self) -> bool {
        let untested = |i: usize| self.status[i] == Status::Untested;
        match self.best_time() {
            None => !(0..self.strategies.len()).any(untested),
            Some(best) => !(0..self.strategies.len())
                .any(|i| untested(i) && (self.strategies[i].time < best || self.tied(self.strategies[i].time, best))),
        }
    }

    /// The feasible strategies tied with the best time, in index order.
    pub fn ties(&self) -> Vec<usize> {
        let Some(best) = self.best_time() else { return Vec::new() };
        (0..self.strategies.len())
            .filter(|&i| self.status[i] == Status::Feasible && self.tied(self.strategies[i].time, best))
            .collect()
    }

    /// The next thing the search needs.
    pub fn ask(&self) -> Ask {
        self.ask_excluding(&Pending::default()).expect("with nothing pending there is always a next question")
    }

    /// The next thing the search needs while the questions of `pending` are out being answered (by other
    /// workers, their results not told yet), or `None` when everything it can use next is already out:
    /// wait for one of those results and ask again.
    ///
    /// With nothing pending it is [`Search::ask`]. Otherwise it skips the pending strategies and, in the
    /// active search, every untried strategy along the hand path of a pending trial (that trial will
    /// most likely settle them); a trial budget counts the pending trials too. Workers asking this way
    /// run trials speculatively in parallel: a trial may turn out unnecessary once a faster strategy is
    /// found feasible, so a parallel search may run a few more trials than a sequential one, and number
    /// them in another order. It returns the same certified optimum and ties: certification asks that
    /// every strategy at least as fast as the best be decided, whatever the order, and a feasible
    /// strategy is only decided by its own trial.
    pub fn ask_excluding(&self, pending: &Pending) -> Option<Ask> {
        let done_or_ties = || {
            let ties = self.ties();
            if ties.len() > 1 {
                let mut unmeasured = ties.iter().copied().filter(|s| !self.robustness.contains_key(s)).peekable();
                if unmeasured.peek().is_some() {
                    return unmeasured
                        .find(|s| !pending.robustness.contains(s))
                        .map(|strategy| Ask::Robustness { strategy });
                }
            }
            Some(Ask::Done)
        };
        if self.certified() {
            return done_or_ties();
        }
        // Pending trials of strategies decided meanwhile (inferred) still end as trials.
        let out = pending.trials.iter().filter(|&&s| !matches!(self.status[s], Status::Feasible | Status::Infeasible));
        let out = out.count();
        if self.trials.len() + out >= self.max_trials {
            return if out == 0 { Some(Ask::Done) } else { None };
        }
        let paths: Vec<&[i64]> = if self.method == MethodKind::Active {
            pending
                .trials
                .iter()
                .filter(|&&s| self.status[s] == Status::Untested)
                .map(|&s| self.strategies[s].path.as_slice())
                .collect()
        } else {
            Vec::new()
        };
        let available = |i: usize| {
            self.status[i] == Status::Untested
                && !pending.trials.contains(&i)
                && !paths.contains(&self.strategies[i].path.as_slice())
        };
        let next = match self.method {
            MethodKind::Exhaustive | MethodKind::Random | MethodKind::Active => {
                self.order.iter().copied().find(|&i| available(i))
            }
            MethodKind::Noda => self.noda_next(&available),
        };
        match next {
            Some(strategy) => Some(Ask::Trial { strategy, points: self.point_order() }),
            None if out > 0 => None,
            None => done_or_ties(),
        }
    }

    fn noda_next(&self, available: &dyn Fn(usize) -> bool) -> Option<usize> {
        let model = self.noda.as_ref()?;
        let labelled: Vec<(usize, f64)> = (0..self.strategies.len())
            .filter_map(|i| match self.status[i] {
                Status::Feasible => Some((i, 1.0)),
                Status::Infeasible | Status::Prechecked | Status::Inferred => Some((i, -1.0)),
                Status::Untested => None,
            })
            .collect();
        let candidates: Vec<usize> = (0..self.strategies.len()).filter(|&i| available(i)).collect();
        model.choose(&labelled, &candidates, &|i| self.strategies[i].objective())
    }

    /// R_a's points in trial order: recently failing points first (active search), then outermost first.
    fn point_order(&self) -> Vec<usize> {
        let n = self.problem.ra_points.len();
        if self.method != MethodKind::Active {
            return (0..n).collect();
        }
        let mut seen = vec![false; n];
        let mut out = Vec::with_capacity(n);
        for &p in &self.memory {
            if !seen[p] {
                seen[p] = true;
                out.push(p);
            }
        }
        out.extend((0..n).filter(|&p| !seen[p]));
        out
    }

    /// Records a trial's outcome. In the active search an infeasible strategy settles every untried
    /// strategy along the same hand path as infeasible too (rate independence of quasi-static
    /// pushing, tested in `tests/search.rs`); a feasible one is still tried itself, so that an optimum is
    /// always a strategy that was simulated.
    pub fn tell_trial(&mut self, strategy: usize, outcome: TrialOutcome) {
        self.status[strategy] = if outcome.feasible { Status::Feasible } else { Status::Infeasible };
        if self.method == MethodKind::Active && !outcome.feasible {
            let path = &self.strategies[strategy].path;
            for i in 0..self.strategies.len() {
                if self.status[i] == Status::Untested && self.strategies[i].path == *path {
                    self.status[i] = Status::Inferred;
                }
            }
        }
        for &p in outcome.failed_points.iter().rev() {
            self.memory.retain(|&q| q != p);
            self.memory.insert(0, p);
        }
        self.memory.truncate(FAILURE_MEMORY);
        self.trials.push(Trial { index: self.trials.len() + 1, strategy, outcome });
    }

    /// Records a tied strategy's robustness: the measure of its whole R_g and the simulations it took.
    pub fn tell_robustness(&mut self, strategy: usize, measure: f64, simulations: u64) {
        self.robustness.insert(strategy, (measure, simulations));
    }

    /// What the search has found so far.
    pub fn outcome(&self) -> SearchOutcome {
        let ties = self.ties();
        let optimum = most_robust(&ties, &|s| self.robustness.get(&s).map(|r| r.0));
        let trials_to_optimum = optimum.and_then(|o| self.trials.iter().find(|t| t.strategy == o).map(|t| t.index));
        let evaluations = self.trials.iter().map(|t| t.outcome.simulations).sum::<u64>()
            + self.robustness.values().map(|r| r.1).sum::<u64>();
        SearchOutcome {
            optimum,
            ties,
            certified: self.certified() && !matches!(self.ask(), Ask::Robustness { .. }),
            trials_to_optimum,
            evaluations,
            prechecked: self.status.iter().filter(|s| **s == Status::Prechecked).count(),
            inferred: self.status.iter().filter(|s| **s == Status::Inferred).count(),
        }
    }
}

/// The optimum among tied feasible strategies: the one whose R_g measure (`measure`, `None` when not
/// measured) is largest, the lowest index among equals; a single tie needs no measure.
pub fn most_robust(ties: &[usize], measure: &dyn Fn(usize) -> Option<f64>) -> Option<usize> {
    if ties.len() <= 1 {
        return ties.first().copied();
    }
    ties.iter().copied().max_by(|&a, &b| {
        let ra = measure(a).unwrap_or(f64::NEG_INFINITY);
        let rb = measure(b).unwrap_or(f64::NEG_INFINITY);
        ra.total_cmp(&rb).then(b.cmp(&a))
    })
}

/// Strategy `index` of the problem's space, with its time and pre-check: what [`Search::new`] builds
/// for every strategy, for a worker that runs one trial without the whole search.
pub fn build_strategy(problem: &Problem, index: usize) -> Strategy {
    let params = problem.space.params(index);
    let motion = match problem.template.instantiate(&params) {
        Ok(m) => m,
        Err(e) => {
            return Strategy {
                params,
                scenario: None,
                time: f64::INFINITY,
                path: Vec::new(),
                analytic_time: true,
                precheck: Precheck::Invalid(e.to_string()),
            };
        }
    };
    let path = path_key(&motion);
    let scenario = Scenario { motion, ..problem.scenario.clone() };
    let (time, analytic_time) = strategy_time(&scenario);
    let precheck = match problem.ra_points.iter().position(|(_, pose)| interferes_at(&scenario, *pose)) {
        Some(p) => Precheck::Interference(p),
        None => Precheck::Passed,
    };
    Strategy { params, scenario: Some(scenario), time, path, analytic_time, precheck }
}

/// The lattice on which a strategy's robustness (the measure of its whole R_g) is counted: R_a's step
/// over the square of half-size [`reach_radius`] about the goal (the object cannot be touched from
/// farther), and for a 3-D R_a its orientation step over R_a's orientation range widened by its own
/// width on each side (at least five steps).
pub fn robustness_lattice(problem: &Problem, scenario: &Scenario) -> Lattice {
    let r = reach_radius(scenario);
    let g = scenario.goal;
    let axis = |c: f64| Axis::new(c - r, c + r, problem.step).expect("a finite range");
    let theta = match (problem.ra_theta, problem.theta_step) {
        (Some([a, b]), Some(ts)) => {
            let widen = (b - a).max(5.0 * ts);
            Some(Axis::new(a - widen, b + widen, ts).expect("a finite range"))
        }
        _ => None,
    };
    Lattice { x: axis(g.x), y: axis(g.y), theta }
}

/// Answers a trial by simulation: R_a's points in the asked order, stopping at the first failure.
pub fn simulate_trial(
    problem: &Problem,
    strategy: &Strategy,
    points: &[usize],
    control: &Control<'_>,
) -> Result<TrialOutcome, Cancelled> {
    let scenario = strategy.scenario.as_ref().expect("only valid strategies are tried");
    let ordered: Vec<([i64; 3], Pose)> = points.iter().map(|&p| problem.ra_points[p]).collect();
    if !problem.models.is_empty() {
        // Feasible only when every model covers R_a; each model stops at its first failure.
        let mut outcome = TrialOutcome {
            feasible: true,
            failed_points: Vec::new(),
            simulations: 0,
            seconds: 0.0,
            oracle: Oracle::Simulation,
        };
        for &mu in &problem.models {
            let model = crate::calibration::with_friction(scenario, mu);
            let c = coverage::check(&model, &ordered, None, Mode::Verdict, TRIAL_BATCH, control)?;
            outcome.feasible &= c.covered;
            outcome.simulations += c.simulated;
            for (position, _, _) in &c.failures {
                if !outcome.failed_points.contains(&points[*position]) {
                    outcome.failed_points.push(points[*position]);
                }
            }
        }
        return Ok(outcome);
    }
    let c = coverage::check(scenario, &ordered, None, Mode::Verdict, TRIAL_BATCH, control)?;
    Ok(TrialOutcome {
        feasible: c.covered,
        failed_points: c.failures.iter().map(|(position, _, _)| points[*position]).collect(),
        simulations: c.simulated,
        seconds: 0.0,
        oracle: Oracle::Simulation,
    })
}

/// The outcome that a simulated trial asked with its R_a points in the order `asked` would have had
/// with them in the order `points`, when `outcome` (the trial's outcome in the order `asked`) decides
/// it; `None` when the new order needs a point that trial did not simulate.
///
/// A trial simulates its points in batches of [`TRIAL_BATCH`] and stops after the batch holding the
/// first failure, which alone it reports ([`simulate_trial`]): every point before that failure is
/// known grasped, the points after it in its batch are unknown. Replayed batch by batch in the new
/// order, a batch of known grasps passes, a batch whose first failure is known before any unknown
/// point ends the trial there, and one with an unknown point first needs the simulator. A parallel
/// search uses it to take over a speculative trial (asked before earlier trials moved their failing
/// points to the front) as the trial the sequential search asks, with exactly its outcome.
pub fn replay_trial(asked: &[usize], outcome: &TrialOutcome, points: &[usize]) -> Option<TrialOutcome> {
    if outcome.oracle != Oracle::Simulation || asked.len() != points.len() {
        return None;
    }
    // Some(true): grasped, Some(false): the first failure, None: not simulated.
    let mut known: BTreeMap<usize, bool> = BTreeMap::new();
    match outcome.failed_points.first() {
        None if outcome.feasible => known.extend(asked.iter().map(|&p| (p, true))),
        Some(&first) if !outcome.feasible => {
            let position = asked.iter().position(|&p| p == first)?;
            known.extend(asked[..position].iter().map(|&p| (p, true)));
            known.insert(first, false);
        }
        _ => return None,
    }
    let replay = |order: &[usize]| -> Option<(bool, Vec<usize>, u64)> {
        let mut simulated = 0u64;
        for batch in order.chunks(TRIAL_BATCH) {
            simulated += batch.len() as u64;
            for &p in batch {
                match known.get(&p) {
                    Some(true) => {}
                    Some(false) => return Some((false, vec![p], simulated)),
                    None => return None,
                }
            }
        }
        Some((true, Vec::new(), simulated))
    };
    // The outcome must be the one its own order gives (every point simulated, none looked up).
    if replay(asked) != Some((outcome.feasible, outcome.failed_points.clone(), outcome.simulations)) {
        return None;
    }
    let (feasible, failed_points, simulations) = replay(points)?;
    Some(TrialOutcome { feasible, failed_points, simulations, ..outcome.clone() })
}

/// Answers a robustness question by simulation: `(measure, simulations)`.
pub fn simulate_robustness(
    problem: &Problem,
    strategy: &Strategy,
    control: &Control<'_>,
) -> Result<(f64, u64), Cancelled> {
    let scenario = strategy.scenario.as_ref().expect("only feasible strategies are measured");
    let lattice = robustness_lattice(problem, scenario);
    let region = crate::region::evaluate(scenario, &lattice, Method::Full, control)?;
    Ok((region.measure(), region.stats.simulated))
}

/// Runs a search to its end with the simulator as oracle. `clock()` returns seconds (the pure crate has
/// no clock of its own); `observe` sees the search after every trial.
///
/// The exhaustive and random searches ask their strategies in an order fixed in advance, each with the
/// same R_a point order, and a trial's outcome depends on its strategy alone; so their trials are run
/// ahead of the asks, [`SPECULATION_PER_THREAD`] per thread at once (and each over its R_a points in
/// parallel batches), and told in the order asked. The search, its trials and their numbers are those
/// of one trial at a time whatever the scheduling: a trial run ahead that the search does not ask
/// (it was certified first) is dropped.
pub fn run(
    search: &mut Search,
    control: &Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<(), Cancelled> {
    if matches!(search.method, MethodKind::Exhaustive | MethodKind::Random) {
        return run_ahead(search, control, clock, observe);
    }
    loop {
        match search.ask() {
            Ask::Trial { strategy, points } => {
                let started = clock();
                let mut outcome = simulate_trial(&search.problem, &search.strategies[strategy], &points, control)?;
                outcome.seconds = clock() - started;
                search.tell_trial(strategy, outcome);
            }
            Ask::Robustness { strategy } => {
                let (measure, simulations) =
                    simulate_robustness(&search.problem, &search.strategies[strategy], control)?;
                search.tell_robustness(strategy, measure, simulations);
            }
            Ask::Done => return Ok(()),
        }
        observe(search);
    }
}

/// Trials run at once per thread by [`run`] ahead of the asks of a search with a fixed order: enough
/// that a thread finishing a short trial (one that fails in its first batch) finds another while a
/// long one (a feasible strategy, every R_a point) runs, few enough that little is run past the
/// certified optimum.
pub const SPECULATION_PER_THREAD: usize = 2;

/// [`run`] for the searches whose order is fixed ([`MethodKind::Exhaustive`], [`MethodKind::Random`]).
fn run_ahead(
    search: &mut Search,
    control: &Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<(), Cancelled> {
    let width = SPECULATION_PER_THREAD * rayon::current_num_threads().max(1);
    let mut ahead: BTreeMap<usize, TrialOutcome> = BTreeMap::new();
    loop {
        match search.ask() {
            Ask::Trial { strategy, points } => {
                if let Some(outcome) = ahead.remove(&strategy) {
                    search.tell_trial(strategy, outcome);
                    observe(search);
                    continue;
                }
                // The strategies the search asks next unless it is certified first: the one asked and
                // the untried ones after it, in its order. Their R_a points come in the same order.
                let start =
                    search.order.iter().position(|&i| i == strategy).expect("an asked strategy is in the order");
                let batch: Vec<usize> = search.order[start..]
                    .iter()
                    .copied()
                    .filter(|&i| search.status[i] == Status::Untested && !ahead.contains_key(&i))
                    .take(width.min(search.max_trials.saturating_sub(search.trials.len())).max(1))
                    .collect();
                let (problem, strategies) = (&search.problem, &search.strategies);
                let outcomes = batch
                    .par_iter()
                    .map(|&i| {
                        let started = clock();
                        let mut outcome = simulate_trial(problem, &strategies[i], &points, control)?;
                        outcome.seconds = clock() - started;
                        Ok((i, outcome))
                    })
                    .collect::<Result<Vec<_>, Cancelled>>()?;
                ahead.extend(outcomes);
            }
            Ask::Robustness { strategy } => {
                let (measure, simulations) =
                    simulate_robustness(&search.problem, &search.strategies[strategy], control)?;
                search.tell_robustness(strategy, measure, simulations);
                observe(search);
            }
            Ask::Done => return Ok(()),
        }
    }
}
