//! Validation of a DesignSpec: every (hand, part) pair as the SearchSpec it amounts to, its errors
//! moved to the design's own pointers.

use super::*;
use crate::search::{MethodDoc, SearchSpecDoc, SpaceDoc};
use crate::{
    Errors, FieldError, FingerList, FingersDoc, FrictionDoc, Invalid, MAX_FINGER_FRICTION, MAX_SIZE, MIN_SIZE,
    MotionDoc, MotionKind,
};
use grasplab_search::design::DesignMethod;
use grasplab_sim::motion::MAX_FINGERS;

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

/// Values listed twice in a hand list make the same candidate twice.
fn distinct<T: PartialEq + Copy>(at: &str, values: &[T], errors: &mut Errors) {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            errors.push(format!("{at}/{i}"), "is listed twice (every candidate hand must differ)");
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
    let doc: DesignSpecDoc = crate::parse(text)?;
    doc.validate()
}
