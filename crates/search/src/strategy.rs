//! Strategy spaces (section V-C): named motion parameters, each on a discrete lattice `min + k·step`,
//! and the motion template they are substituted into.

use grasplab_sim::grasp::{Outcome, Scenario, simulate_at};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion, MotionError};
use grasplab_sim::shape::Shape;

/// Parameter values are rounded to the decimals of the range's own `min` and `step` (as written), so
/// that `min + k·step` is the double nearest the decimal meant (0.026, not 0.026000000000000002).
fn decimals_of(x: f64) -> usize {
    let text = format!("{x}");
    text.split_once('.').map_or(0, |(_, frac)| frac.len())
}
/// Two strategy times within this relative difference are tied.
pub const TIME_TIE_TOLERANCE: f64 = 1e-9;

/// A motion parameter a search may vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    /// Chuck: initial finger distance l0 (m).
    L0,
    /// Chuck: closing speed l_dot (m/s).
    LDot,
    /// Chuck: rotation speed theta_dot (rad/s).
    ThetaDot,
    /// Chuck: final finger distance l_final (m).
    LFinal,
    /// Linear: factor on every finger velocity (the duration shrinks by it).
    SpeedScale,
    /// Linear: extra time (s) the fingers travel along their lines before the nominal start.
    Approach,
}

impl Param {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Param::L0 => "l0",
            Param::LDot => "l_dot",
            Param::ThetaDot => "theta_dot",
            Param::LFinal => "l_final",
            Param::SpeedScale => "speed_scale",
            Param::Approach => "approach",
        }
    }

    /// The parameter of a JSON name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "l0" => Param::L0,
            "l_dot" => Param::LDot,
            "theta_dot" => Param::ThetaDot,
            "l_final" => Param::LFinal,
            "speed_scale" => Param::SpeedScale,
            "approach" => Param::Approach,
            _ => return None,
        })
    }

    /// Whether the parameter belongs to a chuck (else to a linear motion).
    pub fn is_chuck(self) -> bool {
        matches!(self, Param::L0 | Param::LDot | Param::ThetaDot | Param::LFinal)
    }
}

/// One searched dimension: the values `min + k·step`, k = 0, 1, … while `<= max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimension {
    /// The parameter.
    pub param: Param,
    /// First value.
    pub min: f64,
    /// Spacing.
    pub step: f64,
    /// Number of values.
    pub count: usize,
}

impl Dimension {
    /// The dimension `min..=max` by `step`; `None` unless `min <= max`, `step > 0`, all finite.
    pub fn new(param: Param, min: f64, max: f64, step: f64) -> Option<Self> {
        if !(min.is_finite() && max.is_finite() && step.is_finite() && step > 0.0 && min <= max) {
            return None;
        }
        // A tiny step makes the quotient huge or infinite: the cast saturates, and so does the count,
        // for the caller's limit to refuse.
        let count = (((max - min) / step + 1e-9).floor() as usize).saturating_add(1);
        Some(Dimension { param, min, step, count })
    }

    /// The `k`-th value.
    pub fn value(&self, k: usize) -> f64 {
        let raw = self.min + k as f64 * self.step;
        let decimals = decimals_of(self.min).max(decimals_of(self.step)).min(15);
        format!("{raw:.decimals$}").parse().unwrap_or(raw)
    }
}

/// The lattice of strategies: the product of its dimensions, the first varying fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// The dimensions, in the document's order.
    pub dims: Vec<Dimension>,
}

impl Space {
    /// Number of strategies.
    pub fn len(&self) -> usize {
        self.dims.iter().map(|d| d.count).product()
    }

    /// Whether the space has no strategy.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The per-dimension indices of strategy `index`.
    pub fn coordinates(&self, mut index: usize) -> Vec<usize> {
        self.dims
            .iter()
            .map(|d| {
                let k = index % d.count;
                index /= d.count;
                k
            })
            .collect()
    }

    /// The parameter values of strategy `index`.
    pub fn params(&self, index: usize) -> Vec<(Param, f64)> {
        self.coordinates(index).iter().zip(&self.dims).map(|(&k, d)| (d.param, d.value(k))).collect()
    }

    /// Strategy `index` as a point of the unit cube (for models over the space).
    pub fn unit_point(&self, index: usize) -> Vec<f64> {
        self.coordinates(index)
            .iter()
            .zip(&self.dims)
            .map(|(&k, d)| if d.count > 1 { k as f64 / (d.count - 1) as f64 } else { 0.5 })
            .collect()
    }
}

/// The motion with some parameters left to the search.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionTemplate {
    /// A chuck; `None` values come from the space.
    Chuck {
        /// Initial finger angles (rad).
        theta0: Vec<f64>,
        /// l0 (m), if fixed.
        l0: Option<f64>,
        /// l_dot (m/s), if fixed.
        l_dot: Option<f64>,
        /// theta_dot (rad/s), if fixed.
        theta_dot: Option<f64>,
        /// l_final (m); the default for the object when not given.
        l_final: f64,
    },
    /// A linear hand at nominal speed, scaled and extended by the space's parameters.
    Linear {
        /// The fingers at nominal speed.
        fingers: Vec<LinearFinger>,
        /// Nominal duration (s).
        duration: f64,
        /// Speed scale, if fixed (default 1).
        speed_scale: Option<f64>,
        /// Approach time, if fixed (default 0).
        approach: Option<f64>,
    },
}

/// Why a strategy cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StrategyError {
    /// A parameter that the template needs is neither fixed nor searched.
    #[error("{0} is neither fixed in the motion nor searched")]
    Missing(&'static str),
    /// The parameter values make an invalid motion.
    #[error("invalid motion: {0}")]
    Motion(#[from] MotionError),
}

impl MotionTemplate {
    /// The motion for the given parameter values.
    pub fn instantiate(&self, params: &[(Param, f64)]) -> Result<Motion, StrategyError> {
        let get = |p: Param, fixed: Option<f64>| params.iter().find(|(q, _)| *q == p).map(|(_, v)| *v).or(fixed);
        match self {
            MotionTemplate::Chuck { theta0, l0, l_dot, theta_dot, l_final } => {
                let l0 = get(Param::L0, *l0).ok_or(StrategyError::Missing("l0"))?;
                let l_dot = get(Param::LDot, *l_dot).ok_or(StrategyError::Missing("l_dot"))?;
                let theta_dot = get(Param::ThetaDot, *theta_dot).ok_or(StrategyError::Missing("theta_dot"))?;
                let l_final = get(Param::LFinal, Some(*l_final)).expect("l_final has a default");
                Ok(Motion::Chuck(Chuck::with_angles(theta0.clone(), l0, l_dot, theta_dot, l_final)?))
            }
            MotionTemplate::Linear { fingers, duration, speed_scale, approach } => {
                let scale = get(Param::SpeedScale, *speed_scale).unwrap_or(1.0);
                let lead = get(Param::Approach, *approach).unwrap_or(0.0);
                // Each finger starts `lead` seconds (at nominal speed) back along its line, so that it
                // still reaches the same final place.
                let moved = fingers
                    .iter()
                    .map(|f| LinearFinger { start: f.start - f.velocity * lead, velocity: f.velocity * scale })
                    .collect();
                Ok(Motion::Linear(Linear::new(moved, (duration + lead) / scale)?))
            }
        }
    }
}

/// The time T a strategy takes to reach its planned grasp: analytic where the motion allows it —
/// `(l0 − l_final)/|l_dot|` for a chuck closing on a disc, the duration for a linear hand — and
/// otherwise the time of a simulated grasp from the goal pose (a chuck closing on a polygon until it
/// is blocked). Returns `(T, analytic)`.
pub fn strategy_time(scenario: &Scenario) -> (f64, bool) {
    match (&scenario.motion, scenario.object.shape()) {
        (Motion::Chuck(_), Shape::Disc { .. }) | (Motion::Linear(_), _) => (scenario.motion.end_time(), true),
        (Motion::Chuck(_), Shape::Polygon(_)) => {
            let r = simulate_at(scenario, scenario.goal);
            let t = if r.outcome == Outcome::Grasped { r.time } else { scenario.motion.end_time() };
            (t, false)
        }
    }
}

/// Finger positions at eight evenly spaced fractions of the motion's duration, in whole nanometres:
/// two strategies with the same key move the fingers along the same paths, only at different rates.
/// Under the quasi-static model the object's motion depends on the hand's path alone (the pushing
/// problem is homogeneous in the finger velocities), so such strategies have the same outcome from
/// every initial pose — the structure the active search uses to settle strategies without a trial.
pub fn path_key(motion: &Motion) -> Vec<i64> {
    let end = motion.end_time();
    let mut key = Vec::with_capacity(8 * 2 * motion.finger_count());
    for k in 0..8 {
        let t = end * k as f64 / 7.0;
        for j in 0..motion.finger_count() {
            let p = motion.finger(j, t).0;
            key.push((p.x * 1e9).round() as i64);
            key.push((p.y * 1e9).round() as i64);
        }
    }
    key
}

/// The radius around the origin beyond which the object cannot be touched by the hand: the largest
/// distance of a finger centre over the motion plus the finger and object radii. Regions for ranking
/// strategies by robustness are evaluated inside it.
pub fn reach_radius(scenario: &Scenario) -> f64 {
    let m = &scenario.motion;
    let far = match m {
        Motion::Chuck(c) => c.l0(),
        Motion::Linear(_) => (0..m.finger_count())
            .map(|j| m.finger(j, 0.0).0.norm().max(m.finger(j, m.end_time()).0.norm()))
            .fold(0.0, f64::max),
    };
    far + scenario.finger_radius + scenario.object.shape().radius() + scenario.goal.translation().norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_subnormal_step_counts_as_many_values_as_there_can_be_rather_than_overflowing() {
        let d = Dimension::new(Param::LDot, -0.003, 0.0, 1.26e-309).unwrap();
        assert_eq!(d.count, usize::MAX);
        assert_eq!(Dimension::new(Param::LDot, -0.003, 0.0, 0.001).unwrap().count, 4);
    }
}
