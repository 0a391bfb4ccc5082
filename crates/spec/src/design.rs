//! DesignSpec and DesignResult (docs/formats/design.md): one hand for a family of parts.
//!
//! A DesignSpec is validated by building, for every candidate hand and every part, the SearchSpec
//! that the pair amounts to (the part's fields, the hand's fingers, the shared space and steps) and
//! validating it as a SearchSpec; its errors are moved to the design's own pointers (`/object/radius`
//! of part 2 is `/parts/2/object/radius`, `/fingers/radius` of the second radius is
//! `/hands/finger_radius/1`).

use super::search::{MethodDoc, OptimumDoc, ParamsDoc, RangeDoc, SearchSpec, SearchSpecDoc, SpaceDoc};
use super::{
    ErrorRegionDoc, Errors, FieldError, FingerList, FingersDoc, FrictionDoc, Invalid, MAX_FINGER_FRICTION, MAX_SIZE,
    MIN_SIZE, ModelSetDoc, MotionDoc, MotionKind, ObjectDoc, PoseDoc, SupportDoc, ToleranceDoc,
};
use grasplab_search::design::{
    CandidateOutcome, CandidateStatus, Design, DesignMethod, DesignOutcome, PartInfo, PartOutcome, PartState,
    lower_bound, time_simulations,
};
use grasplab_search::search::{MethodKind, Search};
use grasplab_sim::motion::MAX_FINGERS;
use serde::{Deserialize, Serialize};

/// Most parts in one family.
pub const MAX_PARTS: usize = 32;
/// Most candidate hands (the product of the hand lists).
pub const MAX_CANDIDATES: usize = 256;
/// Most (hand, part) searches one design may need.
pub const MAX_SEARCHES: usize = 2048;
/// Longest part name.
pub const MAX_PART_NAME: usize = 64;
/// Largest part weight.
pub const MAX_WEIGHT: f64 = 1e6;
/// A part's own range may reach this far (relative to the shared range's width, or absolutely for a
/// single value) beyond the shared range and still count as inside it: the decimals of a document.
pub const NARROWING_TOLERANCE: f64 = 1e-9;

/// The kinds of candidate hands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum HandKind {
    /// A chuck whose fingers close on the origin while turning about it.
    Chuck,
}

/// The candidate hands: every combination of the listed values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignHandsDoc {
    /// The hand kind (`chuck`).
    pub kind: HandKind,
    /// Finger counts.
    pub fingers: Vec<u64>,
    /// Finger radii r_F (m).
    pub finger_radius: Vec<f64>,
    /// Fingertip frictions mu_c (default `[0.0]`). Through the service an entry may instead be
    /// `{"calibration_id": id}`, a completed fingertip-friction calibration standing for its fitted mu_c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Vec<f64>>,
}

/// One part of the family: what a SearchSpec says about it, its name and its weight in the cycle.
/// Through the service `object` and `support` may instead come from a completed centre-of-pressure
/// calibration named by `calibration_id` (the calibrated part on its feet).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignPartSpecDoc {
    /// Unique name.
    pub name: String,
    /// The object.
    pub object: ObjectDoc,
    /// Floor friction and load (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<SupportDoc>,
    /// The error region to absorb.
    pub ra: ErrorRegionDoc,
    /// Its share of the cycle (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// Its own strategy bounds, each within the shared space's (default: the shared ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<std::collections::BTreeMap<String, RangeDoc>>)]
    pub space: Option<SpaceDoc>,
    /// The planned grasp pose (default: the world origin, theta 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_pose: Option<PoseDoc>,
    /// The success tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceDoc>,
    /// Require R_a ⊆ R_g under every model of this set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_set: Option<ModelSetDoc>,
}

/// How the candidates are explored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum DesignMethodDoc {
    /// Bounds, pruning and active searches, certified (default).
    #[default]
    Active,
    /// Brute force: every hand and part searched exhaustively (for checking).
    Exhaustive,
}

/// A DesignSpec: a family of parts, the candidate hands and the shared strategy space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpecDoc {
    /// The parts.
    pub parts: Vec<DesignPartSpecDoc>,
    /// The candidate hands.
    pub hands: DesignHandsDoc,
    /// The strategy space every part is searched over (the hand's limits).
    #[schema(value_type = std::collections::BTreeMap<String, RangeDoc>)]
    pub space: SpaceDoc,
    /// The lattice step on which R_a ⊆ R_g is checked (m).
    pub grid_step: f64,
    /// The orientation step for parts whose R_a has an orientation range (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
    /// Nominal time step (default: 1e-3 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// `active` (default) or `exhaustive`.
    #[serde(default)]
    pub method: DesignMethodDoc,
}

/// A candidate hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignHandDoc {
    /// `chuck`.
    pub kind: HandKind,
    /// Finger count.
    pub fingers: usize,
    /// Finger radius r_F (m).
    pub finger_radius: f64,
    /// Fingertip friction mu_c.
    pub friction: f64,
}

/// A validated part.
#[derive(Debug, Clone)]
pub struct DesignPart {
    /// Its name.
    pub name: String,
    /// Its weight in the cycle.
    pub weight: f64,
}

/// A validated DesignSpec.
#[derive(Debug, Clone)]
pub struct DesignSpec {
    /// The candidate hands, fingers varying slowest, then radius, then friction.
    pub hands: Vec<DesignHandDoc>,
    /// The parts.
    pub parts: Vec<DesignPart>,
    /// The search of each (hand, part): `specs[hand][part]`.
    pub specs: Vec<Vec<SearchSpec>>,
    /// The method.
    pub method: DesignMethod,
    /// Valid but implausible values, each at its pointer.
    pub warnings: Vec<FieldError>,
}

impl DesignSpec {
    /// Every (hand, part) search, prepared (strategies, their times and pre-checks).
    pub fn searches(&self) -> Vec<Vec<Search>> {
        self.specs.iter().map(|row| row.iter().map(SearchSpec::search).collect()).collect()
    }

    /// The same design by another method (each pair's search by the method's own: active or
    /// exhaustive).
    pub fn with_method(&self, method: DesignMethod) -> Self {
        let kind = match method {
            DesignMethod::Active => MethodKind::Active,
            DesignMethod::Exhaustive => MethodKind::Exhaustive,
        };
        let mut out = self.clone();
        out.method = method;
        for spec in out.specs.iter_mut().flatten() {
            spec.method = kind;
        }
        out
    }

    /// A fresh design over the prepared searches.
    pub fn design(&self, searches: &[Vec<Search>]) -> Design {
        let info = self
            .parts
            .iter()
            .zip(&self.specs[0])
            .map(|(part, spec)| PartInfo { weight: part.weight, ra_measure: ra_measure(spec) })
            .collect();
        let bounds = searches.iter().map(|row| row.iter().map(lower_bound).collect()).collect();
        Design::new(self.method, info, bounds)
    }
}

/// R_a's measure on its lattice: points × step² (× theta_step in 3-D), as R_g's is counted.
fn ra_measure(spec: &SearchSpec) -> f64 {
    let p = &spec.problem;
    p.ra_points.len() as f64 * p.step * p.step * p.theta_step.unwrap_or(1.0)
}

/// Values listed twice in a hand list make the same candidate twice.
fn distinct<T: PartialEq + Copy>(at: &str, values: &[T], errors: &mut Errors) {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            errors.push(format!("{at}/{i}"), "is listed twice (every candidate hand must differ)");
        }
    }
}

impl DesignSpecDoc {
    /// Validates the document.
    pub fn validate(&self) -> Result<DesignSpec, Invalid> {
        let mut errors = Errors::default();
        let hands = self.hands(&mut errors);
        let shaped = self.check_parts(&mut errors);
        let mut complete_space = true;
        for name in ["l_dot", "theta_dot", "l0"] {
            if !self.space.0.iter().any(|(n, _)| n == name) {
                errors.push(format!("/space/{name}"), "is required: a design searches every strategy parameter");
                complete_space = false;
            }
        }
        let merged: Vec<Option<SpaceDoc>> =
            self.parts.iter().enumerate().map(|(i, p)| self.part_space(i, p, &mut errors)).collect();
        if self.theta_step.is_some() && !self.parts.iter().any(|p| p.ra.theta.is_some()) {
            errors.push("/theta_step", "applies only to parts whose R_a has an orientation range");
        }
        let Some(hands) = hands.filter(|_| complete_space) else { return Err(Invalid(finish(errors))) };
        // Every pair validated as the SearchSpec it amounts to; an error every hand shares is one
        // error of the part, one that only some hands meet names the first such hand.
        let mut specs = Vec::with_capacity(hands.len());
        // Each error with the hands that meet it, in the order found.
        let mut found: Vec<(FieldError, Vec<usize>)> = Vec::new();
        let mut warnings: Vec<FieldError> = Vec::new();
        for (h, (hand, at)) in hands.iter().enumerate() {
            let mut row = Vec::with_capacity(self.parts.len());
            for (p, part) in self.parts.iter().enumerate() {
                // A part whose shape or own space is refused (already reported) is not validated further.
                let Some(space) = merged[p].clone().filter(|_| shaped[p]) else { continue };
                let doc = self.search_doc(part, space, *hand);
                match doc.validate() {
                    Ok(spec) => {
                        for w in &spec.warnings {
                            let w = FieldError { pointer: relocate(&w.pointer, p, part, at), ..w.clone() };
                            if !warnings.contains(&w) {
                                warnings.push(w);
                            }
                        }
                        row.push(spec);
                    }
                    Err(Invalid(list)) => {
                        for e in list {
                            let e = FieldError { pointer: relocate(&e.pointer, p, part, at), ..e };
                            match found.iter_mut().find(|(f, _)| *f == e) {
                                Some((_, met)) if !met.contains(&h) => met.push(h),
                                Some(_) => {}
                                None => found.push((e, vec![h])),
                            }
                        }
                    }
                }
            }
            specs.push(row);
        }
        for (e, met) in found {
            let message = if met.len() == hands.len() {
                e.message
            } else {
                let hand = hands[met[0]].0;
                format!(
                    "{} (for the hand of {} fingers of radius {} m, friction {})",
                    e.message, hand.fingers, hand.finger_radius, hand.friction
                )
            };
            errors.push(e.pointer, message);
        }
        if !errors.is_empty() {
            return Err(Invalid(finish(errors)));
        }
        let parts =
            self.parts.iter().map(|p| DesignPart { name: p.name.clone(), weight: p.weight.unwrap_or(1.0) }).collect();
        let method = match self.method {
            DesignMethodDoc::Active => DesignMethod::Active,
            DesignMethodDoc::Exhaustive => DesignMethod::Exhaustive,
        };
        Ok(DesignSpec { hands: hands.into_iter().map(|(h, _)| h).collect(), parts, specs, method, warnings })
    }

    /// The candidate hands with the indices of their values in the lists; `None` when a list is
    /// invalid (its errors recorded).
    fn hands(&self, errors: &mut Errors) -> Option<Vec<(DesignHandDoc, [usize; 3])>> {
        let before = errors.len();
        let h = &self.hands;
        let frictions = h.friction.clone().unwrap_or_else(|| vec![0.0]);
        for (name, empty) in [
            ("fingers", h.fingers.is_empty()),
            ("finger_radius", h.finger_radius.is_empty()),
            ("friction", frictions.is_empty()),
        ] {
            if empty {
                errors.push(format!("/hands/{name}"), "needs at least one value");
            }
        }
        for (i, &n) in h.fingers.iter().enumerate() {
            if !(1..=MAX_FINGERS as u64).contains(&n) {
                errors.push(format!("/hands/fingers/{i}"), format!("must be a whole number in [1, {MAX_FINGERS}]"));
            }
        }
        for (i, &r) in h.finger_radius.iter().enumerate() {
            errors.within(&format!("/hands/finger_radius/{i}"), r, MIN_SIZE, MAX_SIZE);
        }
        for (i, &mu) in frictions.iter().enumerate() {
            errors.within(&format!("/hands/friction/{i}"), mu, 0.0, MAX_FINGER_FRICTION);
        }
        distinct("/hands/fingers", &h.fingers, errors);
        distinct("/hands/finger_radius", &h.finger_radius, errors);
        distinct("/hands/friction", &frictions, errors);
        let count = h.fingers.len() * h.finger_radius.len() * frictions.len();
        if count > MAX_CANDIDATES {
            errors.push("/hands", format!("makes {count} candidate hands; at most {MAX_CANDIDATES} are allowed"));
        }
        if count * self.parts.len() > MAX_SEARCHES {
            errors.push(
                "/parts",
                format!(
                    "{} parts for {count} hands make {} searches; at most {MAX_SEARCHES} are allowed",
                    self.parts.len(),
                    count * self.parts.len()
                ),
            );
        }
        if errors.len() > before {
            return None;
        }
        let mut out = Vec::with_capacity(count);
        for (fi, &fingers) in h.fingers.iter().enumerate() {
            for (ri, &finger_radius) in h.finger_radius.iter().enumerate() {
                for (mi, &friction) in frictions.iter().enumerate() {
                    let hand = DesignHandDoc { kind: h.kind, fingers: fingers as usize, finger_radius, friction };
                    out.push((hand, [fi, ri, mi]));
                }
            }
        }
        Some(out)
    }

    /// Checks the family's size, names and weights, and each part's shape (which a SearchSpec's
    /// validation needs before it can say anything else); whether each part's shape is valid.
    fn check_parts(&self, errors: &mut Errors) -> Vec<bool> {
        if self.parts.is_empty() {
            errors.push("/parts", "needs at least one part");
        } else if self.parts.len() > MAX_PARTS {
            errors.push("/parts", format!("holds {} parts; at most {MAX_PARTS} are allowed", self.parts.len()));
        }
        for (i, p) in self.parts.iter().enumerate() {
            let at = format!("/parts/{i}/name");
            if p.name.trim().is_empty() {
                errors.push(&at, "must not be empty");
            }
            errors.at_most_chars(&at, Some(p.name.as_str()), MAX_PART_NAME);
            if self.parts[..i].iter().any(|q| q.name == p.name) {
                errors.push(&at, format!("`{}` names another part too: part names must be unique", p.name));
            }
            if let Some(w) = p.weight
                && !(w.is_finite() && w > 0.0 && w <= MAX_WEIGHT)
            {
                errors.push(format!("/parts/{i}/weight"), format!("must be a finite number in (0, {MAX_WEIGHT}]"));
            }
        }
        let shape =
            |(i, p): (usize, &DesignPartSpecDoc)| p.object.to_shape(&format!("/parts/{i}/object"), errors).is_some();
        self.parts.iter().enumerate().map(shape).collect()
    }

    /// The part's space: the shared one with the part's own ranges in place of the shared ones, each
    /// of which must lie within the shared range.
    fn part_space(&self, index: usize, part: &DesignPartSpecDoc, errors: &mut Errors) -> Option<SpaceDoc> {
        let mut space = self.space.clone();
        let Some(own) = &part.space else { return Some(space) };
        let mut ok = true;
        for (name, range) in &own.0 {
            let at = format!("/parts/{index}/space/{}", name.replace('~', "~0").replace('/', "~1"));
            let Some((_, shared)) = space.0.iter_mut().find(|(n, _)| n == name) else {
                errors.push(at, "is not in the shared /space: a part may only narrow the hand's limits");
                ok = false;
                continue;
            };
            let slack = NARROWING_TOLERANCE * (shared.max - shared.min).abs().max(shared.step.abs());
            if range.min < shared.min - slack || range.max > shared.max + slack {
                errors.push(at, format!("must lie within the shared range [{}, {}]", shared.min, shared.max));
                ok = false;
                continue;
            }
            *shared = *range;
        }
        ok.then_some(space)
    }

    /// The SearchSpec of one part for one hand.
    fn search_doc(&self, part: &DesignPartSpecDoc, space: SpaceDoc, hand: DesignHandDoc) -> SearchSpecDoc {
        SearchSpecDoc {
            object: part.object.clone(),
            support: part.support.clone(),
            fingers: FingersDoc {
                radius: hand.finger_radius,
                friction: Some(FrictionDoc::Uniform(hand.friction)),
                tip: None,
            },
            motion: MotionDoc {
                kind: MotionKind::Chuck,
                fingers: FingerList::Count(hand.fingers as u64),
                l0: None,
                l_dot: None,
                theta_dot: None,
                theta0: None,
                l_final: None,
                duration: None,
                speed_scale: None,
                approach: None,
            },
            goal_pose: part.goal_pose,
            tolerance: part.tolerance,
            dt: self.dt,
            ra: part.ra.clone(),
            grid_step: self.grid_step,
            theta_step: self.theta_step.filter(|_| part.ra.theta.is_some()),
            space,
            method: match self.method {
                DesignMethodDoc::Active => MethodDoc::Active,
                DesignMethodDoc::Exhaustive => MethodDoc::Exhaustive,
            },
            seed: 1,
            max_trials: None,
            model_set: part.model_set.clone(),
            // A design compares hands by their optima; certifying each part's optimum is a search's option.
            certify: None,
        }
    }
}

fn finish(errors: Errors) -> Vec<FieldError> {
    let mut out: Vec<FieldError> = Vec::new();
    for e in errors.into_vec() {
        if !out.contains(&e) {
            out.push(e);
        }
    }
    out
}

/// Moves a pointer of part `part`'s SearchSpec for the hand whose list indices are `at` to the
/// DesignSpec field it came from.
fn relocate(pointer: &str, part: usize, doc: &DesignPartSpecDoc, at: &[usize; 3]) -> String {
    let top = pointer.split('/').nth(1).unwrap_or("");
    match top {
        "" => format!("/parts/{part}"),
        "object" | "support" | "ra" | "goal_pose" | "tolerance" | "model_set" => format!("/parts/{part}{pointer}"),
        "space" => {
            let name = pointer.split('/').nth(2).map(|n| n.replace("~1", "/").replace("~0", "~"));
            let own = name.is_some_and(|n| doc.space.as_ref().is_some_and(|s| s.0.iter().any(|(m, _)| *m == n)));
            if own { format!("/parts/{part}{pointer}") } else { pointer.to_string() }
        }
        "fingers" if pointer.starts_with("/fingers/radius") => format!("/hands/finger_radius/{}", at[1]),
        "fingers" if pointer.starts_with("/fingers/friction") => format!("/hands/friction/{}", at[2]),
        "motion" if pointer == "/motion/fingers" => format!("/hands/fingers/{}", at[0]),
        "fingers" | "motion" => "/hands".into(),
        _ => pointer.to_string(),
    }
}

/// Parses and validates a DesignSpec document.
pub fn parse_design_spec(text: &[u8]) -> Result<DesignSpec, Invalid> {
    let doc: DesignSpecDoc = super::parse(text)?;
    doc.validate()
}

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
