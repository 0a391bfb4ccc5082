//! One hand for a family of parts: among candidate hands, the one whose optimal robust strategies give
//! the shortest weighted cycle time `sum_p w_p T_p`, with a certificate that no candidate beats it.
//!
//! A design is an ask/tell planner over units of work, like [`Search`](crate::search::Search) over trials: [`Design::ask`]
//! names the next (hand, part) search with a time limit ([`Task`]), or a tied strategy's R_g to measure;
//! [`Design::tell_search`] and [`Design::tell_robustness`] take the answers, which [`solve_part`] and
//! [`crate::search::simulate_robustness`] compute (or a worker elsewhere: every unit is independent
//! given its hand and part). [`run`] drives it to its end on one machine.
//!
//! With [`DesignMethod::Active`] it does much less than brute force, and proves it lost nothing:
//!
//! - **Bounds.** A part's time T is known for every strategy before any trial (analytically, or from
//!   one simulation at the goal), so the smallest T among the strategies that pass the pre-check is a
//!   lower bound on the part's optimal time for that hand ([`lower_bound`]); a hand's bound is the
//!   weighted sum of its parts' bounds, raised to the exact time as each part is solved.
//! - **Best first.** The open hand with the smallest bound is worked on next, so the likely-best hands
//!   are completed and certified first, and the first complete total is a strong incumbent.
//! - **Pruning.** A hand whose bound exceeds the incumbent total (and is not tied with it) is pruned
//!   with that bound; a part that no strategy serves makes its hand infeasible at once.
//! - **Limits.** A part's search is told the largest T that could still keep its hand within the
//!   incumbent (given its other parts' bounds) and stops, without an optimum, as soon as every
//!   strategy at most that fast is decided infeasible ([`Verdict::AboveLimit`]): its smallest
//!   undecided T then raises the bound past the incumbent. The limit is widened by [`LIMIT_SLACK`] so
//!   that a hand tied with the incumbent is always completed.
//! - **Ties, lazily.** A part search certifies its optimal time and its tied strategies; R_g is
//!   measured to choose among them only for the best hand's parts, and for hands tied with the best
//!   total only as far as the tie-break needs (best first: a hand's robustness is at most that of
//!   any part measured), never for a hand that lost on time.
//!
//! **Tie-break.** Hands whose totals are within [`TIME_TIE_TOLERANCE`] of the best are ranked by
//! robustness: the smallest, over the parts, of the ratio of the chosen strategy's R_g measure (counted
//! on the part's [`crate::search::robustness_lattice`]) to R_a's measure (its lattice points times the
//! cell); the largest wins, and among equals the first candidate in the given order.
//!
//! [`DesignMethod::Exhaustive`] is the reference: every part of every hand searched exhaustively to
//! its end, ties measured inside each search, nothing pruned or limited.

mod outcome;
mod run;

pub use outcome::*;
pub use run::{lower_bound, run, solve_part, time_simulations};

use crate::search::most_robust;
use crate::strategy::TIME_TIE_TOLERANCE;
use std::collections::{BTreeMap, BTreeSet};

/// Relative slack on the incumbent total when a part's time limit is computed: twice the tie
/// tolerance, so that a part time which would make its hand's total tied with the incumbent (the
/// totals summed in another order, with their rounding) is always within the limit.
pub const LIMIT_SLACK: f64 = 2.0 * TIME_TIE_TOLERANCE;

/// How a design explores the candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignMethod {
    /// Bounds, best first, pruning and limits, active searches per part (certified).
    Active,
    /// Brute force: every hand and part, exhaustive searches (the reference).
    Exhaustive,
}

impl DesignMethod {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            DesignMethod::Active => "active",
            DesignMethod::Exhaustive => "exhaustive",
        }
    }
}

/// What the design knows of a part beyond its searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartInfo {
    /// Its weight in the cycle (> 0).
    pub weight: f64,
    /// The measure of its R_a on its lattice: points × step² (× theta_step for a 3-D R_a).
    pub ra_measure: f64,
}

/// What one (hand, part) search found.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// A feasible strategy is proved fastest.
    Solved {
        /// The optimal time T (s).
        time: f64,
        /// Every feasible strategy tied with it (indices in the part's space).
        ties: Vec<usize>,
        /// R_g measures of tied strategies that the search took (exhaustive searches measure them).
        measured: Vec<(usize, f64)>,
    },
    /// No strategy of the space is feasible.
    Infeasible,
    /// Every strategy within the task's limit is infeasible; the fastest undecided one takes this long.
    AboveLimit {
        /// The smallest T among the undecided strategies (s): a lower bound on the part's time.
        lower_bound: f64,
    },
}

/// The answer to a [`Task`].
#[derive(Debug, Clone, PartialEq)]
pub struct PartSolution {
    /// What was found.
    pub verdict: Verdict,
    /// Grasp simulations this answer took (trials and any R_g measures).
    pub evaluations: u64,
    /// Trials this answer took.
    pub trials: usize,
    /// Whether the search proved its verdict (false only when a trial budget stopped it).
    pub certified: bool,
}

/// Search part `part` for hand `hand`; strategies slower than `limit` (s) need not be tried.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    /// The candidate hand (index in the given order).
    pub hand: usize,
    /// The part (index in the family).
    pub part: usize,
    /// The largest T that can still matter, if any strategy could be too slow to.
    pub limit: Option<f64>,
}

/// A unit of work handed out and not answered yet (for [`Design::ask_excluding`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    /// A (hand, part) search.
    Search {
        /// The hand.
        hand: usize,
        /// The part.
        part: usize,
    },
    /// A tied strategy's R_g measure.
    Robustness {
        /// The hand.
        hand: usize,
        /// The part.
        part: usize,
        /// The strategy (index in the part's space).
        strategy: usize,
    },
}

/// The next thing a design needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DesignAsk {
    /// Run this search ([`solve_part`]) and tell its solution.
    Search(Task),
    /// Measure this tied strategy's whole R_g ([`crate::search::simulate_robustness`]).
    Robustness {
        /// The hand.
        hand: usize,
        /// The part.
        part: usize,
        /// The strategy.
        strategy: usize,
    },
    /// Nothing more: the design is over.
    Done,
}

/// An ask/tell design over candidate hands × parts.
#[derive(Debug, Clone)]
pub struct Design {
    method: DesignMethod,
    parts: Vec<PartInfo>,
    /// Per hand, per part: the smallest T among strategies that pass the pre-check.
    bounds: Vec<Vec<f64>>,
    solutions: Vec<Vec<Option<PartSolution>>>,
    /// Per hand, per part: R_g measures of tied strategies, by strategy.
    measures: Vec<Vec<BTreeMap<usize, f64>>>,
    /// Per hand: simulations of the R_g measures the design asked for.
    measure_evaluations: Vec<u64>,
}

fn tied(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_TIE_TOLERANCE * a.abs().max(b.abs())
}

impl Design {
    /// A design over the hands whose per-part lower bounds are `bounds[hand][part]` ([`lower_bound`]
    /// of each (hand, part) search; infinite when no strategy passes the pre-check).
    pub fn new(method: DesignMethod, parts: Vec<PartInfo>, bounds: Vec<Vec<f64>>) -> Self {
        assert!(bounds.iter().all(|b| b.len() == parts.len()), "one bound per part for every hand");
        let (hands, n) = (bounds.len(), parts.len());
        Design {
            method,
            parts,
            bounds,
            solutions: vec![vec![None; n]; hands],
            measures: vec![vec![BTreeMap::new(); n]; hands],
            measure_evaluations: vec![0; hands],
        }
    }

    /// The method.
    pub fn method(&self) -> DesignMethod {
        self.method
    }

    /// Number of candidate hands.
    pub fn hands(&self) -> usize {
        self.bounds.len()
    }

    /// Number of parts.
    pub fn parts(&self) -> usize {
        self.parts.len()
    }

    /// Pairs settled: every pair of a decided hand, and the searched pairs of a hand still open (for
    /// progress: all of them once the design is over).
    pub fn settled(&self) -> usize {
        let outcome = self.outcome();
        outcome
            .candidates
            .iter()
            .enumerate()
            .map(|(h, c)| match c.status {
                CandidateStatus::Open => (0..self.parts()).filter(|&p| self.solutions[h][p].is_some()).count(),
                _ => self.parts(),
            })
            .sum()
    }

    /// The solution told for (hand, part), if any.
    pub fn solution(&self, hand: usize, part: usize) -> Option<&PartSolution> {
        self.solutions[hand][part].as_ref()
    }

    /// Whether the pre-check alone leaves the part no strategy for the hand.
    fn prechecked_out(&self, hand: usize, part: usize) -> bool {
        self.bounds[hand][part].is_infinite()
    }

    fn verdict(&self, hand: usize, part: usize) -> Option<&Verdict> {
        self.solutions[hand][part].as_ref().map(|s| &s.verdict)
    }

    /// The best known lower bound on the part's time for the hand (its time once solved).
    fn part_bound(&self, hand: usize, part: usize) -> f64 {
        match self.verdict(hand, part) {
            Some(Verdict::Solved { time, .. }) => *time,
            Some(Verdict::AboveLimit { lower_bound }) => lower_bound.max(self.bounds[hand][part]),
            _ => self.bounds[hand][part],
        }
    }

    /// The hand's proved lower bound on its total: the weighted sum of its parts' bounds.
    fn hand_bound(&self, hand: usize) -> f64 {
        (0..self.parts()).map(|p| self.parts[p].weight * self.part_bound(hand, p)).sum()
    }

    fn infeasible_parts(&self, hand: usize) -> Vec<usize> {
        (0..self.parts())
            .filter(|&p| self.prechecked_out(hand, p) || matches!(self.verdict(hand, p), Some(Verdict::Infeasible)))
            .collect()
    }

    /// The hand's total, when every part is solved.
    fn total(&self, hand: usize) -> Option<f64> {
        let mut total = 0.0;
        for p in 0..self.parts() {
            match self.verdict(hand, p) {
                Some(Verdict::Solved { time, .. }) => total += self.parts[p].weight * time,
                _ => return None,
            }
        }
        Some(total)
    }

    /// The smallest complete total so far.
    fn incumbent(&self) -> Option<f64> {
        (0..self.hands()).filter_map(|h| self.total(h)).min_by(f64::total_cmp)
    }

    fn pruned(&self, hand: usize, incumbent: Option<f64>) -> bool {
        let Some(best) = incumbent else { return false };
        let bound = self.hand_bound(hand);
        self.method == DesignMethod::Active && bound > best && !tied(bound, best)
    }

    /// Whether the hand still needs a search.
    fn open(&self, hand: usize, incumbent: Option<f64>) -> bool {
        let unsolved = (0..self.parts())
            .any(|p| !self.prechecked_out(hand, p) && !matches!(self.verdict(hand, p), Some(Verdict::Solved { .. })));
        match self.method {
            DesignMethod::Exhaustive => {
                (0..self.parts()).any(|p| !self.prechecked_out(hand, p) && self.solutions[hand][p].is_none())
            }
            DesignMethod::Active => unsolved && self.infeasible_parts(hand).is_empty() && !self.pruned(hand, incumbent),
        }
    }

    /// The hand's next part to search: never searched first (in the active design those infeasible
    /// for most other hands, then the largest gaps seen between time and bound, then the largest
    /// weighted bounds), then parts stopped at an earlier limit.
    fn next_part(&self, hand: usize, pending: &BTreeSet<Unit>) -> Option<usize> {
        let free = |p: usize| !self.prechecked_out(hand, p) && !pending.contains(&Unit::Search { hand, part: p });
        let fresh: Vec<usize> = (0..self.parts()).filter(|&p| free(p) && self.solutions[hand][p].is_none()).collect();
        if self.method == DesignMethod::Exhaustive {
            return fresh.first().copied();
        }
        let score = |p: usize| {
            let w = self.parts[p].weight;
            let mut failures = 0usize;
            let mut gap = 0.0_f64;
            for h in (0..self.hands()).filter(|&h| h != hand) {
                match self.verdict(h, p) {
                    Some(Verdict::Infeasible) => failures += 1,
                    Some(Verdict::Solved { time, .. }) => gap = gap.max(w * (time - self.bounds[h][p])),
                    _ => {}
                }
            }
            (failures, gap, w * self.bounds[hand][p])
        };
        let best = |candidates: Vec<usize>| {
            candidates.into_iter().max_by(|&a, &b| {
                let (fa, ga, ba) = score(a);
                let (fb, gb, bb) = score(b);
                fa.cmp(&fb).then(ga.total_cmp(&gb)).then(ba.total_cmp(&bb)).then(b.cmp(&a))
            })
        };
        best(fresh).or_else(|| {
            let above = (0..self.parts())
                .filter(|&p| free(p) && matches!(self.verdict(hand, p), Some(Verdict::AboveLimit { .. })))
                .collect();
            best(above)
        })
    }

    /// The largest time of `part` that could keep `hand` within the incumbent.
    fn limit(&self, hand: usize, part: usize, incumbent: Option<f64>) -> Option<f64> {
        let best = incumbent.filter(|_| self.method == DesignMethod::Active)?;
        let rest: f64 =
            (0..self.parts()).filter(|&q| q != part).map(|q| self.parts[q].weight * self.part_bound(hand, q)).sum();
        let limit = (best * (1.0 + LIMIT_SLACK) - rest) / self.parts[part].weight;
        // A part stopped at an earlier limit is asked again only when its hand is still open (the
        // rounding of a sum can leave it so): the new limit reaches its next strategy, so it advances.
        match self.verdict(hand, part) {
            Some(Verdict::AboveLimit { lower_bound }) => Some(limit.max(*lower_bound)),
            _ => Some(limit),
        }
    }

    /// The next thing the design needs.
    pub fn ask(&self) -> DesignAsk {
        self.ask_excluding(&BTreeSet::new()).expect("with nothing pending there is always a next question")
    }

    /// The next thing the design needs while the units of `pending` are out (being answered by other
    /// workers), or `None` when everything it can use next is out: wait for an answer and ask again.
    /// Any order of answers gives the same certified best and total: a limit only ever shrinks as the
    /// incumbent falls, and an answer to an older, wider limit is still a valid bound.
    pub fn ask_excluding(&self, pending: &BTreeSet<Unit>) -> Option<DesignAsk> {
        let incumbent = self.incumbent();
        let mut open: Vec<(f64, usize)> =
            (0..self.hands()).filter(|&h| self.open(h, incumbent)).map(|h| (self.hand_bound(h), h)).collect();
        open.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, hand) in &open {
            if let Some(part) = self.next_part(hand, pending) {
                return Some(DesignAsk::Search(Task { hand, part, limit: self.limit(hand, part, incumbent) }));
            }
        }
        let searching = pending.iter().any(|u| matches!(u, Unit::Search { .. }));
        if !open.is_empty() || searching {
            return None;
        }
        let needed = self.measures_needed();
        if let Some(&Unit::Robustness { hand, part, strategy }) = needed.iter().find(|u| !pending.contains(u)) {
            return Some(DesignAsk::Robustness { hand, part, strategy });
        }
        if pending.is_empty() { Some(DesignAsk::Done) } else { None }
    }

    /// The hands tied with the best complete total (every one with each part solved).
    fn tied_best(&self) -> Vec<usize> {
        let Some(best) = self.incumbent() else { return Vec::new() };
        (0..self.hands()).filter(|&h| self.total(h).is_some_and(|t| tied(t, best))).collect()
    }

    /// The ratio of a solved part's most robust tie's R_g to its R_a, once every tie is measured.
    fn part_ratio(&self, hand: usize, part: usize) -> Option<f64> {
        let Some(Verdict::Solved { ties, .. }) = self.verdict(hand, part) else { return None };
        let measures = &self.measures[hand][part];
        let mut best = f64::NEG_INFINITY;
        for s in ties {
            best = best.max(*measures.get(s)?);
        }
        Some(best / self.parts[part].ra_measure)
    }

    /// The unmeasured ties of a solved part, as units.
    fn unmeasured(&self, hand: usize, part: usize) -> Vec<Unit> {
        let Some(Verdict::Solved { ties, .. }) = self.verdict(hand, part) else { return Vec::new() };
        ties.iter()
            .filter(|s| !self.measures[hand][part].contains_key(s))
            .map(|&strategy| Unit::Robustness { hand, part, strategy })
            .collect()
    }

    /// The R_g measures the tie-break needs next. A single best hand needs the ties of its parts that
    /// have more than one (to choose each part's optimum as a search does). Among several hands tied
    /// on the total, a hand's robustness is at most its smallest ratio over the parts measured so far,
    /// so they are measured best first: the next part of the hand with the largest such bound (the
    /// first candidate among equals; first the part that came out least robust for another tied hand)
    /// until that hand is measured completely, when its robustness is at least every other's bound
    /// and it wins without measuring the rest.
    fn measures_needed(&self) -> Vec<Unit> {
        let tied = self.tied_best();
        if let [hand] = tied[..] {
            let multiple =
                |p: &usize| matches!(self.verdict(hand, *p), Some(Verdict::Solved { ties, .. }) if ties.len() > 1);
            return (0..self.parts()).filter(multiple).flat_map(|p| self.unmeasured(hand, p)).collect();
        }
        let upper = |h: usize| (0..self.parts()).filter_map(|p| self.part_ratio(h, p)).fold(f64::INFINITY, f64::min);
        let Some(leader) = tied.iter().copied().max_by(|&a, &b| upper(a).total_cmp(&upper(b)).then(b.cmp(&a))) else {
            return Vec::new();
        };
        let elsewhere = |p: usize| {
            tied.iter().filter(|&&h| h != leader).filter_map(|&h| self.part_ratio(h, p)).fold(f64::INFINITY, f64::min)
        };
        let next = (0..self.parts())
            .filter(|&p| self.part_ratio(leader, p).is_none())
            .min_by(|&a, &b| elsewhere(a).total_cmp(&elsewhere(b)).then(a.cmp(&b)));
        next.map_or_else(Vec::new, |p| self.unmeasured(leader, p))
    }

    /// Records the answer to a search task. A part answered before (stopped at a limit) accumulates.
    pub fn tell_search(&mut self, task: &Task, solution: PartSolution) {
        let (h, p) = (task.hand, task.part);
        if let Verdict::Solved { measured, .. } = &solution.verdict {
            self.measures[h][p].extend(measured.iter().copied());
        }
        let merged = match self.solutions[h][p].take() {
            Some(before) => PartSolution {
                evaluations: before.evaluations + solution.evaluations,
                trials: before.trials + solution.trials,
                ..solution
            },
            None => solution,
        };
        self.solutions[h][p] = Some(merged);
    }

    /// Records a tied strategy's R_g measure and the simulations it took.
    pub fn tell_robustness(&mut self, hand: usize, part: usize, strategy: usize, measure: f64, simulations: u64) {
        self.measures[hand][part].insert(strategy, measure);
        self.measure_evaluations[hand] += simulations;
    }

    /// The chosen strategy of a solved part and its R_g measure: the most robust of its ties by the
    /// same rule as a search's optimum ([`most_robust`]).
    fn chosen(&self, hand: usize, part: usize) -> Option<(usize, Option<f64>)> {
        let Some(Verdict::Solved { ties, .. }) = self.verdict(hand, part) else { return None };
        let measures = &self.measures[hand][part];
        let optimum = most_robust(ties, &|s| measures.get(&s).copied())?;
        Some((optimum, measures.get(&optimum).copied()))
    }

    /// The smallest ratio of a part's R_g measure to its R_a measure, when every part is measured.
    fn robustness(&self, hand: usize) -> Option<f64> {
        (0..self.parts()).try_fold(f64::INFINITY, |r, p| Some(r.min(self.part_ratio(hand, p)?)))
    }

    /// The best hand: the smallest total, ties by robustness, then the first candidate.
    fn best(&self) -> Option<usize> {
        let rank = |h: usize| self.robustness(h).unwrap_or(f64::NEG_INFINITY);
        self.tied_best().into_iter().max_by(|&a, &b| rank(a).total_cmp(&rank(b)).then(b.cmp(&a)))
    }
}
