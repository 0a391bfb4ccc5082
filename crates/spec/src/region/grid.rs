//! The lattice of initial poses (GridDoc) and its limits.

use super::*;

/// Most lattice points one region may have.
pub const MAX_LATTICE_POINTS: usize = 4_000_000;
/// Smallest accepted lattice step (m).
pub const MIN_STEP: f64 = 1e-6;
/// Smallest accepted orientation step (rad).
pub const MIN_THETA_STEP: f64 = 1e-5;
/// Fewest lattice points along X and along Y: a coarser lattice cannot resolve a region (a step of
/// 0.5 m, a millimetre-for-metre slip, made one cell larger than the window and "covered" R_a).
pub const MIN_AXIS_POINTS: usize = 5;
/// The lattice of initial poses: `{"x": [min, max], "y": [min, max], "step": s}`, optionally with
/// `"theta": [min, max]` and `"theta_step"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GridDoc {
    /// X range (m).
    pub x: [f64; 2],
    /// Y range (m).
    pub y: [f64; 2],
    /// Lattice step (m).
    pub step: f64,
    /// Orientation range (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<[f64; 2]>,
    /// Orientation step (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
}

impl GridDoc {
    /// Validates the grid into a lattice; `object` says whether orientation means anything.
    pub fn to_lattice(&self, at: &str, object: Option<&Shape>, errors: &mut Errors) -> Option<Lattice> {
        let step = errors.within(&format!("{at}/step"), self.step, MIN_STEP, 1.0);
        let axis = |errors: &mut Errors, name: &str, r: [f64; 2], s: f64| -> Option<Axis> {
            match Axis::new(r[0], r[1], s) {
                Ok(a) if r[0].abs() <= MAX_SIZE && r[1].abs() <= MAX_SIZE => Some(a),
                Ok(_) => {
                    errors.push(format!("{at}/{name}"), format!("must lie within [-{MAX_SIZE}, {MAX_SIZE}]"));
                    None
                }
                Err(e) => {
                    errors.push(format!("{at}/{name}"), e.to_string());
                    None
                }
            }
        };
        let x = step.and_then(|s| axis(errors, "x", self.x, s));
        let y = step.and_then(|s| axis(errors, "y", self.y, s));
        let theta = match (self.theta, self.theta_step) {
            (None, None) => Some(None),
            (Some(_), None) => {
                errors.push(format!("{at}/theta_step"), "is required with an orientation range");
                None
            }
            (None, Some(_)) => {
                errors.push(format!("{at}/theta"), "is required with an orientation step");
                None
            }
            (Some(_), Some(_)) if matches!(object, Some(Shape::Disc { .. })) => {
                errors.push(format!("{at}/theta"), "a disc's orientation has no effect: omit the orientation axis");
                None
            }
            (Some(r), Some(ts)) => {
                let ts = errors.within(&format!("{at}/theta_step"), ts, MIN_THETA_STEP, std::f64::consts::TAU);
                let bounded = r.iter().all(|t| t.abs() <= 100.0);
                if !bounded {
                    errors.push(format!("{at}/theta"), "must lie within [-100, 100] rad");
                }
                match ts.filter(|_| bounded) {
                    Some(ts) => axis(errors, "theta", r, ts).map(Some),
                    None => None,
                }
            }
        };
        let lattice = Lattice { x: x?, y: y?, theta: theta? };
        let mut coarse = false;
        for (name, axis, [lo, hi]) in [("x", &lattice.x, self.x), ("y", &lattice.y, self.y)] {
            if axis.count < MIN_AXIS_POINTS {
                let finest = (hi - lo) / (MIN_AXIS_POINTS - 1) as f64;
                let hint = if finest > 0.0 {
                    format!("a step of at most {finest} m")
                } else {
                    "a range wider than one value".to_string()
                };
                errors.push(
                    format!("{at}/step"),
                    format!(
                        "gives {} lattice points along {name} over [{lo}, {hi}] m; at least {MIN_AXIS_POINTS} per \
                         axis are needed to resolve a region ({hint})",
                        axis.count
                    ),
                );
                coarse = true;
            }
        }
        if coarse {
            return None;
        }
        if lattice.len() > MAX_LATTICE_POINTS {
            errors.push(at, format!("has {} lattice points; at most {MAX_LATTICE_POINTS} are allowed", lattice.len()));
            return None;
        }
        Some(lattice)
    }
}
