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

mod problem;
mod run;
mod trial;

pub use problem::*;
pub use run::*;
pub use trial::*;

/// Failing R_a points remembered to be tried first in later trials.
const FAILURE_MEMORY: usize = 32;
/// R_a points checked per parallel batch in a trial: small, so that a trial stops soon after a failure.
pub const TRIAL_BATCH: usize = 16;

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
