//! The Scenario document (one grasp simulation) and its parts, shared by RegionSpec and SearchSpec.

use super::{Errors, FieldError, Invalid};
use grasplab_sim::friction::{MAX_SUPPORT_POINTS, Support};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{FingerFriction, Object, Scenario, Tolerance};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, MAX_FINGERS, Motion, MotionError};
use grasplab_sim::shape::{MAX_VERTICES, Polygon, Shape, ShapeError};
use serde::{Deserialize, Serialize};

/// Smallest accepted nominal time step (s).
pub const MIN_DT: f64 = 1e-7;
/// Largest accepted nominal time step (s).
pub const MAX_DT: f64 = 1.0;
/// Largest accepted size (m): the tool is for hand-sized parts.
pub const MAX_SIZE: f64 = 10.0;
/// Largest accepted fingertip friction coefficient (rubber on rubber is about 1 to 2).
pub const MAX_FINGER_FRICTION: f64 = 5.0;
/// A support point may lie this far (m) outside the footprint (rounding of a point on its boundary).
const FOOTPRINT_SLACK: f64 = 1e-9;
/// Smallest accepted size (m) of a radius, width, height or distance: a micrometre. Below it a size
/// is a slip (1e-320 is "finite and > 0" but no part), and the solver's tolerances, which are
/// fractions of the part's size, would underflow.
pub const MIN_SIZE: f64 = 1e-6;
/// Longest accepted motion of a hand (s). The paper's grasps last seconds; a hand that closes for
/// hours (a slip such as `l_dot = -1e-9`) would make one simulation, and its trajectory, cost hours.
pub const MAX_MOTION_SECONDS: f64 = 600.0;

/// The error of a motion lasting `seconds`, longer than [`MAX_MOTION_SECONDS`].
pub fn too_long(seconds: f64) -> String {
    format!("makes the hand move for {seconds:.6} s; at most {MAX_MOTION_SECONDS} s is allowed")
}

/// Checks a finger radius at `pointer` as every grasp document does (a stored hand too).
pub fn finger_size(errors: &mut Errors, pointer: &str, value: f64) -> Option<f64> {
    size(errors, pointer, value)
}

/// The object's footprint kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// `radius`.
    Disc,
    /// `width` (along X_O) and `height`, centred on the object frame.
    Rectangle,
    /// `vertices`, counter-clockwise in the object frame.
    Polygon,
}

/// `{"shape": "disc", "radius": r}`, `{"shape": "rectangle", "width": w, "height": h}` or
/// `{"shape": "polygon", "vertices": [[x, y], ...]}` (metres, object frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectDoc {
    /// The footprint kind.
    pub shape: ShapeKind,
    /// Disc radius r_O (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Rectangle width along X_O (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Rectangle height along Y_O (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Polygon vertices, counter-clockwise (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<[f64; 2]>>,
}

impl ObjectDoc {
    /// Validates the footprint; errors are reported under `at` (the object's pointer).
    pub fn to_shape(&self, at: &str, errors: &mut Errors) -> Option<Shape> {
        self.to_shape_capped(at, MAX_VERTICES, errors)
    }

    /// As [`ObjectDoc::to_shape`], with at most `max_vertices` vertices for a polygon.
    pub fn to_shape_capped(&self, at: &str, max_vertices: usize, errors: &mut Errors) -> Option<Shape> {
        let given = [
            ("radius", self.radius.is_some()),
            ("width", self.width.is_some()),
            ("height", self.height.is_some()),
            ("vertices", self.vertices.is_some()),
        ];
        let (takes, kind): (&[&str], _) = match self.shape {
            ShapeKind::Disc => (&["radius"], "a disc"),
            ShapeKind::Rectangle => (&["width", "height"], "a rectangle"),
            ShapeKind::Polygon => (&["vertices"], "a polygon"),
        };
        errors.foreign_fields(at, &given, takes, kind);
        match self.shape {
            ShapeKind::Disc => {
                let pointer = format!("{at}/radius");
                let r = errors.required(&pointer, self.radius, "for a disc")?;
                Shape::disc(size(errors, &pointer, r)?).ok()
            }
            ShapeKind::Rectangle => {
                let w = errors.required(&format!("{at}/width"), self.width, "for a rectangle");
                let h = errors.required(&format!("{at}/height"), self.height, "for a rectangle");
                let w = w.and_then(|w| size(errors, &format!("{at}/width"), w));
                let h = h.and_then(|h| size(errors, &format!("{at}/height"), h));
                Some(Shape::Polygon(Polygon::rectangle(w?, h?).ok()?))
            }
            ShapeKind::Polygon => {
                let Some(vertices) = &self.vertices else {
                    errors.push(format!("{at}/vertices"), "is required for a polygon");
                    return None;
                };
                if vertices.len() > max_vertices {
                    errors.push(format!("{at}/vertices"), format!("at most {max_vertices} vertices are supported"));
                    return None;
                }
                let mut ok = true;
                for (i, v) in vertices.iter().enumerate() {
                    ok &= coordinates(errors, &format!("{at}/vertices/{i}"), v, "");
                }
                if !ok {
                    return None;
                }
                let reach = vertices.iter().flatten().fold(0.0_f64, |m, c| m.max(c.abs()));
                if reach > PLAUSIBLE_SIZE {
                    errors.hint(format!("{at}/vertices"), format!("has a coordinate of {}", implausible(reach)));
                }
                let points = vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect();
                match Polygon::with_vertex_cap(points, max_vertices) {
                    Ok(p) => Some(Shape::Polygon(p)),
                    Err(e) => {
                        let pointer = match e {
                            ShapeError::DegenerateEdge(_, j) => format!("{at}/vertices/{j}"),
                            ShapeError::NonFiniteVertex(i) => format!("{at}/vertices/{i}"),
                            _ => format!("{at}/vertices"),
                        };
                        errors.push(pointer, e.to_string());
                        None
                    }
                }
            }
        }
    }
}

/// The likely slip behind a length too large to be metres: `": the API takes metres; 30 looks like
/// millimetres (0.03 m)"` when the value read as millimetres would be a valid size, else nothing.
pub fn millimetre_hint(value: f64) -> String {
    let metres = value / 1000.0;
    if (MIN_SIZE..=MAX_SIZE).contains(&metres.abs()) {
        format!(": the API takes metres; {value} looks like millimetres ({metres} m)")
    } else {
        String::new()
    }
}

/// Angular rates above this (rad/s, one turn a second) are valid but unlike any gripper's: likely
/// degrees per second.
pub const PLAUSIBLE_RATE: f64 = std::f64::consts::TAU;

/// Angles beyond this (rad, one turn) are valid but likely degrees.
pub const PLAUSIBLE_ANGLE: f64 = std::f64::consts::TAU;

/// Warnings for valid but implausible angles and angular rates of a motion: a chuck turning at 45
/// "rad/s" was most likely meant as 45 degrees per second.
fn angle_warnings(motion: &MotionDoc, at: &str) -> Vec<FieldError> {
    let mut out = Vec::new();
    if let Some(rate) = motion.theta_dot.filter(|r| r.abs() > PLAUSIBLE_RATE) {
        out.push(FieldError {
            pointer: format!("{at}/theta_dot"),
            message: format!(
                "{rate} rad/s is {:.1} turns a second: the API takes rad/s ({rate} deg/s would be {:.4} rad/s)",
                rate.abs() / std::f64::consts::TAU,
                rate.to_radians()
            ),
        });
    }
    for (i, a) in motion.theta0.iter().flatten().enumerate().filter(|(_, a)| a.abs() > PLAUSIBLE_ANGLE) {
        out.push(angle_warning(&format!("{at}/theta0/{i}"), *a));
    }
    out
}

/// The warning of an angle beyond a turn.
pub fn angle_warning(pointer: &str, angle: f64) -> FieldError {
    FieldError {
        pointer: pointer.to_string(),
        message: format!(
            "{angle} rad is more than a turn: the API takes radians ({angle} deg would be {:.4} rad)",
            angle.to_radians()
        ),
    }
}

/// Whether every coordinate of `point` is a finite number within [`MAX_SIZE`] of the origin;
/// each that is not is refused at `{at}/{k}`, its index, with `unit` (`" (m)"` or nothing) ending the message.
fn coordinates(errors: &mut Errors, at: &str, point: &[f64], unit: &str) -> bool {
    let mut ok = true;
    for (k, c) in point.iter().enumerate() {
        if !(c.is_finite() && c.abs() <= MAX_SIZE) {
            errors.push(format!("{at}/{k}"), format!("must be a finite number in [-{MAX_SIZE}, {MAX_SIZE}]{unit}"));
            ok = false;
        }
    }
    ok
}

fn size(errors: &mut Errors, pointer: &str, value: f64) -> Option<f64> {
    if !(value.is_finite() && value > 0.0) {
        errors.push(pointer, "must be a finite number > 0");
        return None;
    }
    if value > MAX_SIZE {
        errors.push(pointer, format!("must be at most {MAX_SIZE} m{}", millimetre_hint(value)));
        return None;
    }
    if value < MIN_SIZE {
        errors.push(pointer, format!("must be at least {MIN_SIZE} m (a micrometre)"));
        return None;
    }
    if value > PLAUSIBLE_SIZE {
        errors.hint(pointer, implausible(value));
    }
    Some(value)
}

/// Sizes above this (m) are valid but larger than any part or finger of a grasping cell: most
/// likely millimetres. A hint, not an error: a fixture may be that large, and the limit of what is
/// accepted stays [`MAX_SIZE`].
pub const PLAUSIBLE_SIZE: f64 = 1.0;

/// The hint of a length beyond [`PLAUSIBLE_SIZE`].
fn implausible(value: f64) -> String {
    let hint = millimetre_hint(value);
    let hint = if hint.is_empty() { String::from(": the API takes metres") } else { hint };
    format!("{value} m is larger than any part a grasping cell holds (over {PLAUSIBLE_SIZE} m){hint}")
}

/// How the floor's normal force is spread under the part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PressureKind {
    /// Uniform over the footprint (the paper's assumption).
    Uniform,
    /// Concentrated on support points (feet).
    Points,
}

/// `{"kind": "uniform"}` or `{"kind": "points", "points": [[x, y, w], ...]}` (object frame, m; weights
/// w > 0, normalised): where the part's weight rests on the floor. The centre of friction is the
/// weighted mean of the points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PressureDoc {
    /// `uniform` or `points`.
    pub kind: PressureKind,
    /// For `points`: `[x, y, w]` per support point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
}

impl PressureDoc {
    /// The floor support of `shape`; errors under `at` (the pressure's pointer).
    pub fn to_support(&self, at: &str, shape: &Shape, errors: &mut Errors) -> Option<Support> {
        match self.kind {
            PressureKind::Uniform => {
                if self.points.is_some() {
                    errors.push(format!("{at}/points"), "is not a field of a uniform pressure");
                    return None;
                }
                Some(Support::uniform(shape))
            }
            PressureKind::Points => {
                let Some(points) = &self.points else {
                    errors.push(format!("{at}/points"), "is required for a points pressure");
                    return None;
                };
                if points.is_empty() || points.len() > MAX_SUPPORT_POINTS {
                    errors.push(format!("{at}/points"), format!("needs 1 to {MAX_SUPPORT_POINTS} points"));
                    return None;
                }
                let mut ok = true;
                for (i, [x, y, w]) in points.iter().copied().enumerate() {
                    ok &= coordinates(errors, &format!("{at}/points/{i}"), &[x, y], " (m)");
                    if !(w.is_finite() && w > 0.0 && w <= 1e9) {
                        errors.push(format!("{at}/points/{i}/2"), "the weight must be a finite number in (0, 1e9]");
                        ok = false;
                    } else if x.is_finite() && y.is_finite() && !on_footprint(shape, Vec2::new(x, y)) {
                        errors.push(format!("{at}/points/{i}"), "must lie on the object's footprint (object frame, m)");
                        ok = false;
                    }
                }
                if !ok {
                    return None;
                }
                let feet: Vec<(Vec2, f64)> = points.iter().map(|p| (Vec2::new(p[0], p[1]), p[2])).collect();
                match Support::points(shape, &feet) {
                    Ok(s) => Some(s),
                    Err(e) => {
                        errors.push(format!("{at}/points"), e.to_string());
                        None
                    }
                }
            }
        }
    }
}

fn on_footprint(shape: &Shape, p: Vec2) -> bool {
    match shape {
        Shape::Disc { radius } => p.norm() <= radius + FOOTPRINT_SLACK,
        Shape::Polygon(polygon) => {
            polygon.contains(p) || grasplab_sim::contact::finger_gap(shape, &Pose::IDENTITY, p, 0.0) <= FOOTPRINT_SLACK
        }
    }
}

/// `{"mu": .., "mass": .., "gravity": .., "pressure": ..}`: floor friction and load. The first three
/// scale the contact forces (reported in newtons), not the motion; `pressure` moves the centre of
/// friction and so changes the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SupportDoc {
    /// Coefficient of floor friction (default: 0.3).
    #[serde(default = "default_mu")]
    pub mu: f64,
    /// Object mass (default: 0.0195 kg, the paper's POM cylinder).
    #[serde(default = "default_mass")]
    pub mass: f64,
    /// Gravitational acceleration (default: 9.81 m/s²).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// How the normal force is spread (default: uniform).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureDoc>,
}

impl Default for SupportDoc {
    fn default() -> Self {
        SupportDoc { mu: default_mu(), mass: default_mass(), gravity: default_gravity(), pressure: None }
    }
}

/// Largest floor friction coefficient. The support's three factors only scale the reported forces
/// (`mu m g` N per unit of the quasi-static model's forces); bounded so that every force a result
/// reports stays a finite number (1e308 of each made them infinite, `null` in JSON).
pub const MAX_SUPPORT_MU: f64 = 100.0;
/// Largest object mass (kg).
pub const MAX_SUPPORT_MASS: f64 = 1e4;
/// Largest gravitational acceleration (m/s²).
pub const MAX_SUPPORT_GRAVITY: f64 = 1e3;

fn default_mu() -> f64 {
    0.3
}
fn default_mass() -> f64 {
    0.0195
}
fn default_gravity() -> f64 {
    9.81
}

impl SupportDoc {
    /// `mu m g` (N): the force unit of the pushing solution.
    pub fn friction_force(&self, at: &str, errors: &mut Errors) -> Option<f64> {
        let bounded = |errors: &mut Errors, name: &str, value: f64, max: f64| {
            let pointer = format!("{at}/{name}");
            let v = errors.positive(&pointer, value)?;
            if v > max {
                errors.push(pointer, format!("must be at most {max}"));
                return None;
            }
            Some(v)
        };
        let mu = bounded(errors, "mu", self.mu, MAX_SUPPORT_MU);
        let m = bounded(errors, "mass", self.mass, MAX_SUPPORT_MASS);
        let g = bounded(errors, "gravity", self.gravity, MAX_SUPPORT_GRAVITY);
        Some(mu? * m? * g?)
    }
}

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

/// The fields every document that describes a grasp shares, borrowed from it for validation.
#[derive(Debug, Clone, Copy)]
pub struct SetupRef<'a> {
    /// The object.
    pub object: &'a ObjectDoc,
    /// Floor friction and load.
    pub support: Option<&'a SupportDoc>,
    /// The fingers.
    pub fingers: &'a FingersDoc,
    /// The grasping strategy.
    pub motion: &'a MotionDoc,
    /// The planned grasp pose.
    pub goal_pose: Option<&'a PoseDoc>,
    /// The success tolerance.
    pub tolerance: Option<&'a ToleranceDoc>,
    /// Nominal time step.
    pub dt: Option<f64>,
}

/// A validated setup: a scenario whose initial pose is still to be chosen.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario, with the initial pose at the origin.
    pub scenario: Scenario,
    /// `mu m g` (N), the unit of the reported contact forces.
    pub force_unit: f64,
    /// The fingertips' label (`fingers.tip`), if any.
    pub fingertip: Option<String>,
    /// Valid but implausible values (an angular rate that looks like degrees per second), reported
    /// in the results.
    pub warnings: Vec<FieldError>,
}

impl SetupRef<'_> {
    /// Validates the shared fields, with `motion` standing in for the document's own motion (a search
    /// fills in its parameters); pointers are relative to the document root.
    pub fn validate_with(&self, motion: &MotionDoc, errors: &mut Errors) -> Option<Setup> {
        self.assemble(|shape, rf, errors| motion.to_motion("/motion", shape, rf, errors), errors)
    }

    /// Validates the shared fields with the document's own motion.
    pub fn validate(&self, errors: &mut Errors) -> Option<Setup> {
        self.validate_with(self.motion, errors)
    }

    /// Validates the shared fields around an already built `motion` (a search's stand-in strategy).
    pub fn validate_motion(&self, motion: grasplab_sim::motion::Motion, errors: &mut Errors) -> Option<Setup> {
        self.assemble(|_, _, _| Some(motion), errors)
    }

    /// Validates every shared field, the motion by `motion` (given the footprint and finger radius).
    fn assemble(
        &self,
        motion: impl FnOnce(Option<&Shape>, Option<f64>, &mut Errors) -> Option<Motion>,
        errors: &mut Errors,
    ) -> Option<Setup> {
        let parts = SetupParts {
            object: Some(self.object),
            support: self.support,
            fingers: Some(self.fingers),
            motion: Some(self.motion),
            goal_pose: self.goal_pose,
            tolerance: self.tolerance,
            dt: self.dt,
        };
        parts.assemble(motion, errors)
    }
}

/// The shared fields of a document that did not deserialise as a whole: those that did, each on
/// its own. Validating them finds the value errors beside the structural ones (a document missing
/// `initial_pose` with a negative finger radius hears of both).
#[derive(Debug, Clone, Copy)]
struct SetupParts<'a> {
    object: Option<&'a ObjectDoc>,
    support: Option<&'a SupportDoc>,
    fingers: Option<&'a FingersDoc>,
    motion: Option<&'a MotionDoc>,
    goal_pose: Option<&'a PoseDoc>,
    tolerance: Option<&'a ToleranceDoc>,
    dt: Option<f64>,
}

impl SetupParts<'_> {
    /// Validates every field that is there; a field left out stays unchecked (its absence is the
    /// structural error), and so do the checks that need it.
    fn assemble(
        &self,
        motion: impl FnOnce(Option<&Shape>, Option<f64>, &mut Errors) -> Option<Motion>,
        errors: &mut Errors,
    ) -> Option<Setup> {
        let shape = self.object.and_then(|o| o.to_shape("/object", errors));
        let support_doc = self.support.cloned().unwrap_or_default();
        let force_unit = support_doc.friction_force("/support", errors);
        let support = match (&support_doc.pressure, &shape) {
            (Some(p), Some(shape)) => p.to_support("/support/pressure", shape, errors),
            (None, Some(shape)) => Some(Support::uniform(shape)),
            (_, None) => None,
        };
        let rf = self.fingers.and_then(|f| size(errors, "/fingers/radius", f.radius));
        let motion = motion(shape.as_ref(), rf, errors);
        let fingers = motion.as_ref().map(Motion::finger_count);
        let friction = self.fingers.and_then(|f| f.to_friction("/fingers", fingers, errors));
        let goal = self.goal_pose.map_or(Some(Pose::IDENTITY), |g| g.to_pose("/goal_pose", errors));
        let tolerance = self.tolerance.map_or(Some(Tolerance::default()), |t| {
            let position = errors.positive("/tolerance/position", t.position);
            let angle = errors.positive("/tolerance/angle", t.angle);
            Some(Tolerance { position: position?, angle: angle? })
        });
        let dt = errors.within("/dt", self.dt.unwrap_or(1e-3), MIN_DT, MAX_DT);
        let scenario = Scenario {
            object: Object::with_support(shape?, support?),
            finger_radius: rf?,
            finger_friction: friction?,
            motion: motion?,
            initial_pose: Pose::IDENTITY,
            goal: goal?,
            tolerance: tolerance?,
            dt: dt?,
        };
        scenario.validate().ok()?;
        let mut warnings = errors.hints().to_vec();
        warnings.extend(angle_warnings(self.motion?, "/motion"));
        if let Some(g) = self.goal_pose.filter(|g| g.theta.abs() > PLAUSIBLE_ANGLE) {
            warnings.push(angle_warning("/goal_pose/theta", g.theta));
        }
        Some(Setup { scenario, force_unit: force_unit?, fingertip: self.fingers?.tip.clone(), warnings })
    }
}

/// How a salvaged document's motion is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SalvagedMotion {
    /// The motion is complete (a Scenario's, a RegionSpec's): validate it.
    Complete,
    /// The motion leaves out the searched parameters (a SearchSpec's): leave it to the full validation.
    Template,
}

/// Records the value errors of the shared fields of a grasp document `value` that did not
/// deserialise as a whole: each field that deserialises on its own is validated as the document's
/// validation would (the structural errors themselves come from the schema walk).
pub(crate) fn salvage_setup(value: &serde_json::Value, motion_kind: SalvagedMotion, errors: &mut Errors) {
    fn field<T: serde::de::DeserializeOwned>(value: &serde_json::Value, name: &str) -> Option<T> {
        value.get(name).and_then(|v| T::deserialize(v).ok())
    }
    let (object, support, fingers, motion, goal_pose, tolerance) = (
        field::<ObjectDoc>(value, "object"),
        field::<SupportDoc>(value, "support"),
        field::<FingersDoc>(value, "fingers"),
        field::<MotionDoc>(value, "motion"),
        field::<PoseDoc>(value, "goal_pose"),
        field::<ToleranceDoc>(value, "tolerance"),
    );
    let parts = SetupParts {
        object: object.as_ref(),
        support: support.as_ref(),
        fingers: fingers.as_ref(),
        motion: motion.as_ref(),
        goal_pose: goal_pose.as_ref(),
        tolerance: tolerance.as_ref(),
        dt: field::<f64>(value, "dt"),
    };
    let _ = parts.assemble(
        |shape, rf, errors| match (motion_kind, &motion) {
            (SalvagedMotion::Complete, Some(m)) => m.to_motion("/motion", shape, rf, errors),
            _ => None,
        },
        errors,
    );
}

/// Declares a document that describes a grasp: the struct with the fields every such document
/// shares, their types, serde attributes and docs written once here, and its `setup()`. A call gives
/// the docs of `fingers` and `motion` (each document says what they mean to it) and the document's
/// own fields, which follow the shared ones; fields in `before goal_pose { .. }` stand between
/// `motion` and `goal_pose` instead. The order matters: serde lists the fields in it when it refuses
/// an unknown one, and the schema lists the required ones in it.
///
/// The shared fields are declared, not flattened from a struct of their own: serde refuses
/// `deny_unknown_fields` beside `flatten`, and the schema would change.
macro_rules! grasp_document {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(#[$fingers:meta])+
            fingers,
            $(#[$motion:meta])+
            motion,
            $(before goal_pose { $($(#[$before_meta:meta])* pub $before:ident: $before_ty:ty,)* })?
            $($(#[$own_meta:meta])* pub $own:ident: $own_ty:ty,)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// The object.
            pub object: $crate::ObjectDoc,
            /// Floor friction and load (optional).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub support: Option<$crate::SupportDoc>,
            $(#[$fingers])+
            pub fingers: $crate::FingersDoc,
            $(#[$motion])+
            pub motion: $crate::MotionDoc,
            $($($(#[$before_meta])* pub $before: $before_ty,)*)?
            /// The planned grasp pose (default: the world origin, theta 0).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub goal_pose: Option<$crate::PoseDoc>,
            /// The success tolerance.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub tolerance: Option<$crate::ToleranceDoc>,
            /// Nominal time step (default: 1e-3 s).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub dt: Option<f64>,
            $($(#[$own_meta])* pub $own: $own_ty,)*
        }

        impl $name {
            /// The fields shared with every document that describes a grasp.
            pub fn setup(&self) -> $crate::SetupRef<'_> {
                $crate::SetupRef {
                    object: &self.object,
                    support: self.support.as_ref(),
                    fingers: &self.fingers,
                    motion: &self.motion,
                    goal_pose: self.goal_pose.as_ref(),
                    tolerance: self.tolerance.as_ref(),
                    dt: self.dt,
                }
            }
        }
    };
}
pub(crate) use grasp_document;

grasp_document! {
    /// A Scenario document: one grasp simulation (docs/formats/scenario.md).
    pub struct ScenarioDoc {
        /// The fingers.
        fingers,
        /// The grasping strategy.
        motion,
        before goal_pose {
            /// The object frame's pose at t = 0.
            pub initial_pose: PoseDoc,
        }
    }
}

impl ScenarioDoc {
    /// Validates the document into a simulator scenario and the force unit (N).
    pub fn validate(&self) -> Result<Setup, Invalid> {
        let mut errors = Errors::default();
        let setup = self.setup().validate(&mut errors);
        let pose = self.initial_pose.to_pose("/initial_pose", &mut errors);
        let setup = setup.zip(pose).map(|(mut s, p)| {
            s.scenario.initial_pose = p;
            if p.theta.abs() > PLAUSIBLE_ANGLE {
                s.warnings.push(angle_warning("/initial_pose/theta", p.theta));
            }
            s
        });
        errors.finish(setup)
    }
}

impl super::Document for ScenarioDoc {
    fn salvage(value: &serde_json::Value, errors: &mut Errors) {
        salvage_setup(value, SalvagedMotion::Complete, errors);
        if let Some(pose) = value.get("initial_pose").and_then(|v| PoseDoc::deserialize(v).ok()) {
            pose.to_pose("/initial_pose", errors);
        }
    }
}

/// Parses and validates a Scenario document.
pub fn parse_scenario(text: &[u8]) -> Result<Setup, Invalid> {
    let doc: ScenarioDoc = super::parse_document(text)?;
    doc.validate()
}

impl From<FieldError> for Invalid {
    fn from(e: FieldError) -> Self {
        Invalid(vec![e])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_subnormal_size_is_refused_with_the_lower_bound() {
        // Regression: 1e-320 passed as "a finite number > 0".
        for v in [1e-320, 1e-9] {
            let mut errors = Errors::default();
            assert_eq!(size(&mut errors, "/object/radius", v), None);
            let e = errors.into_vec();
            assert_eq!(e[0].pointer, "/object/radius");
            assert!(e[0].message.contains("at least 0.000001 m") || e[0].message.contains("1e-6"), "{e:?}");
        }
        let mut errors = Errors::default();
        assert_eq!(size(&mut errors, "/object/radius", 1e-6), Some(1e-6));
    }
}
