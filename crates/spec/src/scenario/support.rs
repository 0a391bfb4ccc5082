//! How the floor carries the part: its pressure distribution (uniform or on feet) and the floor
//! friction and load.

use super::*;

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
