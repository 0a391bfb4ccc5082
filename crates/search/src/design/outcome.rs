//! What a design reports: each candidate's standing, each part's state and outcome, the best hand.

use super::*;

/// A candidate's standing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CandidateStatus {
    /// The best hand.
    Optimal,
    /// Every part served; not the best.
    Feasible,
    /// Some part has no feasible strategy.
    Infeasible,
    /// Its lower bound exceeds the best total.
    Pruned,
    /// Not decided yet (a design stopped early).
    Open,
}

/// How far a part of a candidate was searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartState {
    /// Its optimal time is proved.
    Solved,
    /// No strategy serves it (by its search, or by the pre-check alone).
    Infeasible,
    /// Searched up to a time limit its optimum exceeds.
    AboveLimit,
    /// Not searched: its hand was decided without it.
    NotSearched,
}

/// One part of a candidate in the outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct PartOutcome {
    /// How far it was searched.
    pub state: PartState,
    /// The chosen strategy: the most robust tie where the ties were measured, else the first.
    pub optimum: Option<usize>,
    /// Its time T (s).
    pub time: Option<f64>,
    /// The feasible strategies tied with it.
    pub ties: Vec<usize>,
    /// The R_g measure of the chosen strategy, when measured.
    pub measure: Option<f64>,
    /// The smallest T in the space among strategies that pass the pre-check (s; infinite: none).
    pub lower_bound: f64,
    /// Grasp simulations spent on it.
    pub evaluations: u64,
    /// Trials spent on it.
    pub trials: usize,
}

/// One candidate hand in the outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateOutcome {
    /// Its standing.
    pub status: CandidateStatus,
    /// Its weighted total time, when every part is solved (s).
    pub total: Option<f64>,
    /// The proved lower bound on its total (s): the total itself when complete.
    pub bound: f64,
    /// The parts that no strategy serves.
    pub infeasible_parts: Vec<usize>,
    /// The smallest ratio of a part's R_g measure to its R_a measure, when every part was measured.
    pub robustness: Option<f64>,
    /// Per part.
    pub parts: Vec<PartOutcome>,
    /// Grasp simulations spent on it.
    pub evaluations: u64,
}

/// What a design found.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOutcome {
    /// The best candidate, if any is feasible.
    pub best: Option<usize>,
    /// Every candidate, in the given order.
    pub candidates: Vec<CandidateOutcome>,
    /// Grasp simulations in all.
    pub evaluations: u64,
    /// (hand, part) searches run (a search resumed past an earlier limit counts once).
    pub searches: usize,
    /// Whether no candidate can beat `best` (every candidate decided, every search certified).
    pub certified: bool,
}

impl Design {
    /// What the design has found so far.
    pub fn outcome(&self) -> DesignOutcome {
        let incumbent = self.incumbent();
        let best = self.best();
        let candidates: Vec<CandidateOutcome> = (0..self.hands())
            .map(|h| {
                let infeasible_parts = self.infeasible_parts(h);
                let total = self.total(h);
                let status = if best == Some(h) {
                    CandidateStatus::Optimal
                } else if self.open(h, incumbent) {
                    CandidateStatus::Open
                } else if !infeasible_parts.is_empty() {
                    CandidateStatus::Infeasible
                } else if total.is_some() {
                    CandidateStatus::Feasible
                } else {
                    CandidateStatus::Pruned
                };
                let parts: Vec<PartOutcome> = (0..self.parts()).map(|p| self.part_outcome(h, p)).collect();
                let evaluations = parts.iter().map(|p| p.evaluations).sum::<u64>() + self.measure_evaluations[h];
                CandidateOutcome {
                    status,
                    total,
                    bound: self.hand_bound(h),
                    infeasible_parts,
                    robustness: self.robustness(h),
                    parts,
                    evaluations,
                }
            })
            .collect();
        let searches = self.solutions.iter().flatten().filter(|s| s.is_some()).count();
        let settled = candidates.iter().all(|c| c.status != CandidateStatus::Open);
        let proved = self.solutions.iter().flatten().flatten().all(|s| s.certified);
        DesignOutcome {
            best,
            evaluations: candidates.iter().map(|c| c.evaluations).sum(),
            candidates,
            searches,
            certified: settled && proved && self.measures_needed().is_empty(),
        }
    }

    fn part_outcome(&self, hand: usize, part: usize) -> PartOutcome {
        let solution = self.solutions[hand][part].as_ref();
        let (evaluations, trials) = solution.map_or((0, 0), |s| (s.evaluations, s.trials));
        let mut out = PartOutcome {
            state: PartState::NotSearched,
            optimum: None,
            time: None,
            ties: Vec::new(),
            measure: None,
            lower_bound: self.bounds[hand][part],
            evaluations,
            trials,
        };
        match solution.map(|s| &s.verdict) {
            _ if self.prechecked_out(hand, part) => out.state = PartState::Infeasible,
            None => {}
            Some(Verdict::Infeasible) => out.state = PartState::Infeasible,
            Some(Verdict::AboveLimit { .. }) => out.state = PartState::AboveLimit,
            Some(Verdict::Solved { time, ties, .. }) => {
                let (optimum, measure) = self.chosen(hand, part).expect("a solved part has a tie");
                out = PartOutcome {
                    state: PartState::Solved,
                    optimum: Some(optimum),
                    time: Some(*time),
                    ties: ties.clone(),
                    measure,
                    ..out
                };
            }
        }
        out
    }
}
