//! The object document (a disc or a polygon, its pose) and the checks every length and angle of a grasp
//! document shares: sizes in metres, plausibility warnings, millimetre hints.

use super::*;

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
pub(super) fn angle_warnings(motion: &MotionDoc, at: &str) -> Vec<FieldError> {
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
pub(super) fn coordinates(errors: &mut Errors, at: &str, point: &[f64], unit: &str) -> bool {
    let mut ok = true;
    for (k, c) in point.iter().enumerate() {
        if !(c.is_finite() && c.abs() <= MAX_SIZE) {
            errors.push(format!("{at}/{k}"), format!("must be a finite number in [-{MAX_SIZE}, {MAX_SIZE}]{unit}"));
            ok = false;
        }
    }
    ok
}

pub(super) fn size(errors: &mut Errors, pointer: &str, value: f64) -> Option<f64> {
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
