//! The DesignResult: every candidate hand with its status and total, per part its optimum, and the
//! best hand.

use super::*;
use crate::FieldError;
use crate::search::{OptimumDoc, ParamsDoc};
use grasplab_search::design::{
    CandidateOutcome, CandidateStatus, Design, DesignOutcome, PartOutcome, PartState, time_simulations,
};
use grasplab_search::search::Search;
use serde::Serialize;

/// One part of a candidate in a DesignResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignPartDoc {
    /// The part's name.
    pub name: String,
    /// `solved`, `infeasible`, `above_limit` (searched only up to a time its optimum exceeds) or
    /// `not_searched`.
    pub status: &'static str,
    /// Its optimal robust strategy for this hand, when solved.
    pub optimum: Option<OptimumDoc>,
    /// The parameters of every feasible strategy tied with the optimum's time.
    #[schema(value_type = Vec<std::collections::BTreeMap<String, f64>>)]
    pub ties: Vec<ParamsDoc>,
    /// The measure of the optimum's whole R_g (m², or m²·rad), when it was measured.
    pub rg_area: Option<f64>,
    /// The measure of R_a on its lattice (m², or m²·rad).
    pub ra_area: f64,
    /// The smallest T of the space among strategies that pass the pre-check (s); null when none does.
    pub lower_bound: Option<f64>,
    /// Its weight in the cycle.
    pub weight: f64,
    /// Trials spent on it.
    pub trials: usize,
    /// Grasp simulations spent on it.
    pub evaluations: u64,
}

/// One candidate hand of a DesignResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignCandidateDoc {
    /// The hand.
    pub hand: DesignHandDoc,
    /// `optimal`, `feasible`, `infeasible`, `pruned` (or `open` in a design stopped early).
    pub status: &'static str,
    /// The weighted cycle time, when every part was solved (s).
    pub total_time: Option<f64>,
    /// For a pruned hand, the proved lower bound on its total that exceeds the best (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// The proved lower bound on its total (s); its total when complete, null when a part has no
    /// strategy at all.
    pub lower_bound: Option<f64>,
    /// The parts that no strategy serves with this hand.
    pub infeasible_parts: Vec<String>,
    /// The smallest ratio of a part's R_g area to its R_a area, when every part's was measured.
    pub robustness: Option<f64>,
    /// Per part.
    pub parts: Vec<DesignPartDoc>,
    /// Grasp simulations spent on it.
    pub evaluations: u64,
}

/// The best hand of a DesignResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignBestDoc {
    /// The hand.
    pub hand: DesignHandDoc,
    /// Its weighted cycle time (s).
    pub total_time: f64,
    /// Its robustness, when measured (to break a tie).
    pub robustness: Option<f64>,
    /// Per part, its optimal robust strategy.
    pub parts: Vec<DesignPartDoc>,
}

/// A DesignResult (docs/formats/design.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignResultDoc {
    /// `active` or `exhaustive`.
    pub method: &'static str,
    /// The best hand, or null when none is feasible.
    pub best: Option<DesignBestDoc>,
    /// Every candidate hand, in the order of the hand lists (fingers, then radius, then friction).
    pub candidates: Vec<DesignCandidateDoc>,
    /// Grasp simulations in all (trials and R_g measures).
    pub evaluations: u64,
    /// Simulations from the goal that gave strategy times before any trial (polygons only).
    pub time_simulations: u64,
    /// (hand, part) searches run.
    pub searches: usize,
    /// (hand, part) pairs in all.
    pub pairs: usize,
    /// Whether no candidate's total can be below the best's.
    pub certified: bool,
    /// Valid but implausible values of the spec, each at its pointer; absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<FieldError>,
    /// The brute-force run it was compared with (`grasplab design --compare`), absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brute_force: Option<BruteForceDoc>,
}

/// A comparison with brute force on the same machine.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct BruteForceDoc {
    /// Grasp simulations brute force took.
    pub evaluations: u64,
    /// Its simulations for strategy times.
    pub time_simulations: u64,
    /// Its wall time (s).
    pub seconds: f64,
    /// The design's wall time (s).
    pub design_seconds: f64,
    /// Whether both found the same best hand and total.
    pub same_best: bool,
}

fn status_name(s: CandidateStatus) -> &'static str {
    match s {
        CandidateStatus::Optimal => "optimal",
        CandidateStatus::Feasible => "feasible",
        CandidateStatus::Infeasible => "infeasible",
        CandidateStatus::Pruned => "pruned",
        CandidateStatus::Open => "open",
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl DesignResultDoc {
    /// The document of a design's state.
    pub fn new(spec: &DesignSpec, design: &Design, searches: &[Vec<Search>]) -> Self {
        let outcome: DesignOutcome = design.outcome();
        let part_doc = |h: usize, p: usize, o: &PartOutcome| {
            let search = &searches[h][p];
            DesignPartDoc {
                name: spec.parts[p].name.clone(),
                status: match o.state {
                    PartState::Solved => "solved",
                    PartState::Infeasible => "infeasible",
                    PartState::AboveLimit => "above_limit",
                    PartState::NotSearched => "not_searched",
                },
                optimum: o.optimum.map(|s| OptimumDoc {
                    params: ParamsDoc::of(search, s),
                    time: search.strategies()[s].time,
                    robustness: o.measure,
                }),
                ties: o.ties.iter().map(|&s| ParamsDoc::of(search, s)).collect(),
                rg_area: o.measure,
                ra_area: ra_measure(&spec.specs[h][p]),
                lower_bound: finite(o.lower_bound),
                weight: spec.parts[p].weight,
                trials: o.trials,
                evaluations: o.evaluations,
            }
        };
        let candidate_doc = |h: usize, c: &CandidateOutcome| DesignCandidateDoc {
            hand: spec.hands[h],
            status: status_name(c.status),
            total_time: c.total,
            bound: (c.status == CandidateStatus::Pruned).then_some(c.bound),
            lower_bound: finite(c.bound),
            infeasible_parts: c.infeasible_parts.iter().map(|&p| spec.parts[p].name.clone()).collect(),
            robustness: c.robustness,
            parts: c.parts.iter().enumerate().map(|(p, o)| part_doc(h, p, o)).collect(),
            evaluations: c.evaluations,
        };
        let candidates: Vec<DesignCandidateDoc> =
            outcome.candidates.iter().enumerate().map(|(h, c)| candidate_doc(h, c)).collect();
        let best = outcome.best.map(|b| {
            let c = &candidates[b];
            DesignBestDoc {
                hand: c.hand,
                total_time: c.total_time.expect("the best hand is complete"),
                robustness: c.robustness,
                parts: c.parts.clone(),
            }
        });
        DesignResultDoc {
            method: design.method().name(),
            best,
            candidates,
            evaluations: outcome.evaluations,
            time_simulations: searches.iter().flatten().map(time_simulations).sum(),
            searches: outcome.searches,
            pairs: design.hands() * design.parts(),
            certified: outcome.certified,
            warnings: spec.warnings.clone(),
            brute_force: None,
        }
    }
}
