//! The fingers and their motion: finger radii and friction, the chuck or linear finger paths, the
//! start pose and the contact tolerance.

use super::*;

/// `{"radius": r_F, "friction": mu_c}`: every finger is a disc of that radius; `friction` is the
/// Coulomb coefficient between fingertip and object (default 0, frictionless as in the paper), one
/// number for every finger or a list with one per finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FingersDoc {
    /// Finger radius r_F (m).
    pub radius: f64,
    /// Fingertip friction mu_c (default 0): a number, or one number per finger.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionDoc>,
    /// A label for the fingertips (for example `bearing` or `normal`, as the paper's Fig. 14 names
    /// them); bench outcomes with the same `fingertip` label are compared with this model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
}

/// Fingertip friction: one coefficient for every finger, or one per finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(untagged)]
pub enum FrictionDoc {
    /// The same mu_c for every finger.
    Uniform(f64),
    /// mu_c of finger j at index j.
    PerFinger(Vec<f64>),
}

/// Longest fingertip label.
pub const MAX_TIP_LABEL: usize = 64;

impl FingersDoc {
    /// Validates the fingertip friction for `fingers` fingers (when known); errors under `at` (the
    /// fingers' pointer).
    pub fn to_friction(&self, at: &str, fingers: Option<usize>, errors: &mut Errors) -> Option<FingerFriction> {
        errors.at_most_chars(&format!("{at}/tip"), self.tip.as_deref(), MAX_TIP_LABEL);
        let check = |errors: &mut Errors, pointer: &str, mu: f64| errors.within(pointer, mu, 0.0, MAX_FINGER_FRICTION);
        match &self.friction {
            None => Some(FingerFriction::default()),
            Some(FrictionDoc::Uniform(mu)) => {
                check(errors, &format!("{at}/friction"), *mu).map(FingerFriction::uniform)
            }
            Some(FrictionDoc::PerFinger(list)) => {
                if let Some(n) = fingers.filter(|&n| n != list.len()) {
                    errors.push(
                        format!("{at}/friction"),
                        format!("needs one coefficient per finger ({n}), or a single number"),
                    );
                    return None;
                }
                let mut ok = true;
                for (i, mu) in list.iter().enumerate() {
                    ok &= check(errors, &format!("{at}/friction/{i}"), *mu).is_some();
                }
                ok.then(|| FingerFriction::per_finger(list))
            }
        }
    }

    /// Whether every fingertip is frictionless.
    pub fn is_frictionless(&self) -> bool {
        match &self.friction {
            None => true,
            Some(FrictionDoc::Uniform(mu)) => *mu == 0.0,
            Some(FrictionDoc::PerFinger(list)) => list.iter().all(|m| *m == 0.0),
        }
    }
}

/// The motion kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum MotionKind {
    /// The chuck: `fingers` (a count), `l0`, `l_dot`, `theta_dot`, optional `theta0` and `l_final`.
    Chuck,
    /// Straight lines: `fingers` (a list of `{start, velocity}`) and `duration`.
    Linear,
}

/// One finger of a linear motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearFingerDoc {
    /// Centre at t = 0 (m).
    pub start: [f64; 2],
    /// Constant velocity (m/s).
    pub velocity: [f64; 2],
}

/// The `fingers` field of a motion: a count for the chuck, a list for linear motions.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(untagged)]
pub enum FingerList {
    /// The number of chuck fingers.
    Count(u64),
    /// Each linear finger.
    List(Vec<LinearFingerDoc>),
}

impl<'de> Deserialize<'de> for FingerList {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = FingerList;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a finger count or a list of {start, velocity} fingers")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<FingerList, E> {
                Ok(FingerList::Count(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<FingerList, E> {
                u64::try_from(v).map(FingerList::Count).map_err(|_| E::custom("the finger count must be >= 1"))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<FingerList, A::Error> {
                let mut out = Vec::new();
                while let Some(f) = seq.next_element::<LinearFingerDoc>()? {
                    out.push(f);
                }
                Ok(FingerList::List(out))
            }
        }
        deserializer.deserialize_any(Visit)
    }
}

/// A grasping strategy (`motion`, docs/formats/scenario.md). For a SearchSpec the searched parameters may be absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MotionDoc {
    /// `chuck` or `linear`.
    pub kind: MotionKind,
    /// Chuck: number of fingers; linear: the fingers.
    pub fingers: FingerList,
    /// Chuck: initial finger distance from the origin (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l0: Option<f64>,
    /// Chuck: closing speed (m/s, negative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_dot: Option<f64>,
    /// Chuck: rotation speed (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_dot: Option<f64>,
    /// Chuck: initial finger angles (rad); default `(2j − 1) pi / n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta0: Option<Vec<f64>>,
    /// Chuck: final finger distance (m); default `r_O + r_F` for a disc, `r_F` for a polygon (close
    /// until the object blocks the fingers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_final: Option<f64>,
    /// Linear: how long the fingers move (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Linear: every finger velocity is multiplied by this (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_scale: Option<f64>,
    /// Linear: the fingers start this long (s, at nominal speed) further back along their lines and
    /// still reach the same final places (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<f64>,
}

impl MotionDoc {
    /// Validates the motion for an object of footprint `shape` and fingers of radius `finger_radius`.
    pub fn to_motion(
        &self,
        at: &str,
        shape: Option<&Shape>,
        finger_radius: Option<f64>,
        errors: &mut Errors,
    ) -> Option<Motion> {
        let given = [
            ("l0", self.l0.is_some()),
            ("l_dot", self.l_dot.is_some()),
            ("theta_dot", self.theta_dot.is_some()),
            ("theta0", self.theta0.is_some()),
            ("l_final", self.l_final.is_some()),
            ("duration", self.duration.is_some()),
            ("speed_scale", self.speed_scale.is_some()),
            ("approach", self.approach.is_some()),
        ];
        let (takes, kind): (&[&str], _) = match self.kind {
            MotionKind::Chuck => (&["l0", "l_dot", "theta_dot", "theta0", "l_final"], "a chuck motion"),
            MotionKind::Linear => (&["duration", "speed_scale", "approach"], "a linear motion"),
        };
        errors.foreign_fields(at, &given, takes, kind);
        match self.kind {
            MotionKind::Chuck => self.to_chuck(at, shape, finger_radius, errors),
            MotionKind::Linear => self.to_linear(at, errors),
        }
    }

    /// Validates a chuck motion: its finger count, opening, closing speed and spin, with `l_final`
    /// defaulting to where the fingers touch an object of footprint `shape`.
    fn to_chuck(
        &self,
        at: &str,
        shape: Option<&Shape>,
        finger_radius: Option<f64>,
        errors: &mut Errors,
    ) -> Option<Motion> {
        let p = |name: &str| format!("{at}/{name}");
        let n = match self.fingers {
            FingerList::Count(n) if (1..=MAX_FINGERS as u64).contains(&n) => Some(n as usize),
            FingerList::Count(_) => {
                errors.push(p("fingers"), format!("must be a whole number in [1, {MAX_FINGERS}]"));
                None
            }
            FingerList::List(_) => {
                errors.push(p("fingers"), "a chuck takes a finger count, not a list");
                None
            }
        };
        let l0 = errors.required(&p("l0"), self.l0, "for a chuck").and_then(|v| size(errors, &p("l0"), v));
        let l_dot = errors.required(&p("l_dot"), self.l_dot, "for a chuck").and_then(|v| {
            if (-MAX_SIZE..0.0).contains(&v) {
                Some(v)
            } else {
                errors.push(p("l_dot"), "must be a finite number < 0 (the chuck closes)");
                None
            }
        });
        let theta_dot = errors
            .required(&p("theta_dot"), self.theta_dot, "for a chuck")
            .and_then(|v| errors.within(&p("theta_dot"), v, -1e3, 1e3));
        let default_final = match (shape, finger_radius) {
            (Some(Shape::Disc { radius }), Some(rf)) => Some(radius + rf),
            (Some(Shape::Polygon(_)), Some(rf)) => Some(rf),
            _ => None,
        };
        let l_final = match self.l_final {
            Some(v) if v.is_finite() && v >= 0.0 => Some(v),
            Some(_) => {
                errors.push(p("l_final"), "must be a finite number >= 0");
                None
            }
            None => default_final,
        };
        let theta0 = match (&self.theta0, n) {
            (Some(t), Some(n)) if t.len() != n => {
                errors.push(p("theta0"), format!("needs one angle per finger ({n})"));
                None
            }
            (Some(t), _) => {
                let mut ok = true;
                for (i, a) in t.iter().enumerate() {
                    ok &= errors.finite(&format!("{at}/theta0/{i}"), *a).is_some();
                }
                ok.then(|| t.clone())
            }
            (None, Some(n)) => Some(Chuck::default_angles(n)),
            (None, None) => None,
        };
        let (l0, l_final) = (l0?, l_final?);
        if l0 <= l_final {
            errors.push(p("l0"), format!("must be greater than l_final ({l_final} m)"));
            return None;
        }
        let l_dot = l_dot?;
        let seconds = (l0 - l_final) / -l_dot;
        if seconds > MAX_MOTION_SECONDS {
            let slowest = (l0 - l_final) / MAX_MOTION_SECONDS;
            errors.push(
                p("l_dot"),
                format!("{} (with this l0 and l_final, l_dot must be <= -{slowest:e} m/s)", too_long(seconds)),
            );
            return None;
        }
        match Chuck::with_angles(theta0?, l0, l_dot, theta_dot?, l_final) {
            Ok(c) => Some(Motion::Chuck(c)),
            Err(e) => {
                errors.push(at, e.to_string());
                None
            }
        }
    }

    /// Validates a linear motion: its fingers' starts and velocities, duration, speed scale and approach.
    fn to_linear(&self, at: &str, errors: &mut Errors) -> Option<Motion> {
        let p = |name: &str| format!("{at}/{name}");
        let scale = self.speed_scale.map_or(Some(1.0), |s| errors.positive(&p("speed_scale"), s));
        let lead = self.approach.map_or(Some(0.0), |a| errors.within(&p("approach"), a, 0.0, MAX_MOTION_SECONDS));
        let fingers = match &self.fingers {
            FingerList::List(list) if (1..=MAX_FINGERS).contains(&list.len()) => {
                let mut ok = true;
                let mut out = Vec::new();
                for (i, f) in list.iter().enumerate() {
                    for (name, v) in [("start", f.start), ("velocity", f.velocity)] {
                        ok &= coordinates(errors, &format!("{at}/fingers/{i}/{name}"), &v, "");
                    }
                    out.push((Vec2::new(f.start[0], f.start[1]), Vec2::new(f.velocity[0], f.velocity[1])));
                }
                ok.then_some(out)
            }
            FingerList::List(_) => {
                errors.push(p("fingers"), format!("needs 1 to {MAX_FINGERS} fingers"));
                None
            }
            FingerList::Count(_) => {
                errors.push(p("fingers"), "a linear motion takes a list of {start, velocity} fingers");
                None
            }
        };
        let duration = errors
            .required(&p("duration"), self.duration, "for a linear motion")
            .and_then(|d| errors.within(&p("duration"), d, 1e-6, MAX_MOTION_SECONDS).filter(|&d| d > 0.0));
        let (scale, lead, fingers, duration) = (scale?, lead?, fingers?, duration?);
        let seconds = (duration + lead) / scale;
        if seconds > MAX_MOTION_SECONDS {
            errors.push(p("duration"), format!("{} (duration plus approach, over speed_scale)", too_long(seconds)));
            return None;
        }
        let fingers = fingers
            .into_iter()
            .map(|(start, v)| LinearFinger { start: start - v * lead, velocity: v * scale })
            .collect();
        match Linear::new(fingers, (duration + lead) / scale) {
            Ok(l) => Some(Motion::Linear(l)),
            Err(MotionError::Duration) => {
                errors.push(p("duration"), "must be a finite number > 0");
                None
            }
            Err(e) => {
                errors.push(at, e.to_string());
                None
            }
        }
    }
}

/// A planar pose `{"x", "y", "theta"}` (m, m, rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseDoc {
    /// X (m).
    pub x: f64,
    /// Y (m).
    pub y: f64,
    /// Orientation (rad, default 0).
    #[serde(default)]
    pub theta: f64,
}

impl PoseDoc {
    /// Validates the pose.
    pub fn to_pose(self, at: &str, errors: &mut Errors) -> Option<Pose> {
        let x = errors.within(&format!("{at}/x"), self.x, -MAX_SIZE, MAX_SIZE);
        let y = errors.within(&format!("{at}/y"), self.y, -MAX_SIZE, MAX_SIZE);
        let t = errors.within(&format!("{at}/theta"), self.theta, -1e3, 1e3);
        Some(Pose::new(x?, y?, t?))
    }
}

impl From<Pose> for PoseDoc {
    fn from(p: Pose) -> Self {
        PoseDoc { x: p.x, y: p.y, theta: p.theta }
    }
}

/// The success tolerance `{"position": m, "angle": rad}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ToleranceDoc {
    /// Position tolerance (default: 1e-4 m).
    #[serde(default = "default_position_tolerance")]
    pub position: f64,
    /// Angle tolerance, ignored for discs (default: 1e-3 rad).
    #[serde(default = "default_angle_tolerance")]
    pub angle: f64,
}

fn default_position_tolerance() -> f64 {
    Tolerance::default().position
}
fn default_angle_tolerance() -> f64 {
    Tolerance::default().angle
}
