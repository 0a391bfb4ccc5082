//! The records the job layer stores as JSON text: what each unit computes (its payload) and the
//! proposal a bench search waits for. Every record is written and read through these types, so the
//! planner that writes one and the worker or handler that reads it cannot disagree on its fields.
//! The JSON shapes are the ones stored before the types existed, so a database keeps working.

use crate::db::units::{NewUnit, Unit, UnitKind};
use crate::spec::ParamsDoc;
use grasplab_search::search::Search;
use serde::{Deserialize, Serialize};

/// What a unit computes, one variant per unit kind.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitPayload {
    /// `points`: lattice points `start..end` of a region.
    Points {
        /// The first point.
        start: usize,
        /// One past the last point.
        end: usize,
    },
    /// `trial`: strategy `strategy` at R_a points `points`, in order (`params` for people reading
    /// the queue).
    Trial {
        /// The strategy's index in the space.
        strategy: usize,
        /// Its parameters, by name in the space's order.
        params: ParamsDoc,
        /// The R_a points to try.
        points: Vec<usize>,
    },
    /// `robustness`: the whole R_g of a tied strategy.
    Robustness {
        /// The strategy's index in the space.
        strategy: usize,
    },
    /// `certify`: the time-step certificate of a search's optimum.
    Certify {
        /// The optimum's index in the space.
        strategy: usize,
    },
    /// `part_search`: a design's search of part `part` for hand `hand`, up to `limit` (s) when given.
    PartSearch {
        /// The candidate hand (index in the spec's order).
        hand: usize,
        /// The part (index in the family).
        part: usize,
        /// Strategies slower than this need not be tried.
        limit: Option<f64>,
    },
    /// `part_robustness`, `part_optimum`: the whole R_g of strategy `strategy` of part `part` for hand
    /// `hand` (a tied strategy, or the best hand's chosen one).
    PartRobustness {
        /// The candidate hand.
        hand: usize,
        /// The part.
        part: usize,
        /// The strategy's index in the part's space.
        strategy: usize,
    },
    /// `finish`, `region`, `calibration`: the job's spec says what to do.
    Whole,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Range {
    start: usize,
    end: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Trial {
    strategy: usize,
    params: ParamsDoc,
    points: Vec<usize>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Strategy {
    strategy: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartSearch {
    hand: usize,
    part: usize,
    limit: Option<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartStrategy {
    hand: usize,
    part: usize,
    strategy: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Nothing {}

impl UnitPayload {
    /// The unit of kind `kind` (and number `seq`) that computes this; a payload of another kind is
    /// a bug.
    pub fn unit(self, kind: UnitKind, seq: i64) -> NewUnit {
        assert!(self.fits(kind), "a {kind:?} unit cannot carry {self:?}");
        let payload = match self {
            UnitPayload::Points { start, end } => crate::spec::json::to_string(&Range { start, end }),
            UnitPayload::Trial { strategy, params, points } => {
                crate::spec::json::to_string(&Trial { strategy, params, points })
            }
            UnitPayload::Robustness { strategy } | UnitPayload::Certify { strategy } => {
                crate::spec::json::to_string(&Strategy { strategy })
            }
            UnitPayload::PartSearch { hand, part, limit } => {
                crate::spec::json::to_string(&PartSearch { hand, part, limit })
            }
            UnitPayload::PartRobustness { hand, part, strategy } => {
                crate::spec::json::to_string(&PartStrategy { hand, part, strategy })
            }
            UnitPayload::Whole => crate::spec::json::to_string(&Nothing {}),
        };
        NewUnit { kind, seq, payload }
    }

    /// What a stored unit computes, or why its payload does not fit its kind.
    pub fn of(unit: &Unit) -> Result<UnitPayload, String> {
        Self::parse(unit.kind, &unit.payload)
    }

    /// What a unit of kind `kind` whose payload is `text` computes, or why the payload does not fit.
    pub fn parse(kind: UnitKind, text: &str) -> Result<UnitPayload, String> {
        let corrupt = |e: serde_json::Error| format!("a corrupt {} unit: {e}", kind.as_str());
        Ok(match kind {
            UnitKind::Points => {
                let r: Range = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::Points { start: r.start, end: r.end }
            }
            UnitKind::Trial => {
                let t: Trial = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::Trial { strategy: t.strategy, params: t.params, points: t.points }
            }
            UnitKind::Robustness | UnitKind::Optimum => {
                let s: Strategy = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::Robustness { strategy: s.strategy }
            }
            UnitKind::Certify => {
                let s: Strategy = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::Certify { strategy: s.strategy }
            }
            UnitKind::PartSearch => {
                let p: PartSearch = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::PartSearch { hand: p.hand, part: p.part, limit: p.limit }
            }
            UnitKind::PartRobustness | UnitKind::PartOptimum => {
                let p: PartStrategy = serde_json::from_str(text).map_err(corrupt)?;
                UnitPayload::PartRobustness { hand: p.hand, part: p.part, strategy: p.strategy }
            }
            UnitKind::Finish | UnitKind::Region | UnitKind::Calibration => {
                serde_json::from_str::<Nothing>(text).map_err(corrupt)?;
                UnitPayload::Whole
            }
        })
    }

    fn fits(&self, kind: UnitKind) -> bool {
        matches!(
            (self, kind),
            (UnitPayload::Points { .. }, UnitKind::Points)
                | (UnitPayload::Trial { .. }, UnitKind::Trial)
                | (UnitPayload::Robustness { .. }, UnitKind::Robustness | UnitKind::Optimum)
                | (UnitPayload::Certify { .. }, UnitKind::Certify)
                | (UnitPayload::PartSearch { .. }, UnitKind::PartSearch)
                | (UnitPayload::PartRobustness { .. }, UnitKind::PartRobustness | UnitKind::PartOptimum)
                | (UnitPayload::Whole, UnitKind::Finish | UnitKind::Region | UnitKind::Calibration)
        )
    }
}

/// The trial a bench search waits for (`jobs.awaiting`): written by the planner when it asks for a
/// bench trial, read by `GET …/proposal` and by `POST …/bench-trials`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Proposal {
    /// The trial's number.
    pub trial_index: i64,
    /// The strategy's index in the space.
    pub strategy: usize,
    /// Its parameters, by name in the space's order.
    pub params: ParamsDoc,
    /// Its time T (s).
    pub time: f64,
    /// The R_a points to try, by index, in order.
    pub point_indices: Vec<usize>,
    /// The same points as poses: `[x, y]` or `[x, y, theta]`.
    pub points: Vec<Vec<f64>>,
}

impl Proposal {
    /// The proposal of trying `strategy` at R_a points `points` as the search's next trial.
    pub fn new(search: &Search, strategy: usize, points: &[usize]) -> Self {
        let with_theta = search.problem().theta_step.is_some();
        let poses = points
            .iter()
            .map(|&p| {
                let pose = search.problem().ra_points[p].1;
                if with_theta { vec![pose.x, pose.y, pose.theta] } else { vec![pose.x, pose.y] }
            })
            .collect();
        Proposal {
            trial_index: search.trials().len() as i64 + 1,
            strategy,
            params: ParamsDoc::of(search, strategy),
            time: search.strategies()[strategy].time,
            point_indices: points.to_vec(),
            points: poses,
        }
    }

    /// The stored proposal of a job, if it waits for one (`None` for no text or a corrupt one).
    pub fn stored(text: Option<&str>) -> Option<Self> {
        serde_json::from_str(text?).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stored(kind: UnitKind, payload: UnitPayload) -> Unit {
        let new = payload.unit(kind, 0);
        Unit { id: "u".into(), job_id: "j".into(), kind: new.kind, seq: new.seq, payload: new.payload, attempt: 1 }
    }

    #[test]
    fn every_payload_reads_back_as_written_and_keeps_the_stored_shape() {
        let cases = [
            (UnitKind::Points, UnitPayload::Points { start: 3, end: 9 }, r#"{"start":3,"end":9}"#),
            (
                UnitKind::Trial,
                UnitPayload::Trial { strategy: 4, params: ParamsDoc(vec![("l0", 0.03)]), points: vec![1, 2] },
                r#"{"strategy":4,"params":{"l0":0.03},"points":[1,2]}"#,
            ),
            (UnitKind::Robustness, UnitPayload::Robustness { strategy: 7 }, r#"{"strategy":7}"#),
            (UnitKind::Certify, UnitPayload::Certify { strategy: 5 }, r#"{"strategy":5}"#),
            (UnitKind::Finish, UnitPayload::Whole, "{}"),
        ];
        for (kind, payload, text) in cases {
            let unit = stored(kind, payload.clone());
            assert_eq!(unit.payload, text);
            assert_eq!(UnitPayload::of(&unit), Ok(payload));
        }
    }

    #[test]
    fn a_payload_that_does_not_fit_its_kind_is_corrupt() {
        let mut unit = stored(UnitKind::Points, UnitPayload::Points { start: 0, end: 1 });
        unit.payload = r#"{"strategy": 1}"#.into();
        assert!(UnitPayload::of(&unit).unwrap_err().contains("corrupt points unit"));
    }
}
