//! Finger motions (the grasping strategy): the chuck of Figs. 3 and 8 and the straight-line hands of
//! Figs. 7 and 10. Each finger's centre is an analytic function of time, so contact events can be
//! located exactly; waypoint or sampled trajectories would be one more variant of [`Motion`].

use crate::geometry::{Vec2, perp};

/// Why a motion is not a valid strategy.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// A chuck or linear hand with no fingers.
    #[error("a hand needs at least one finger")]
    NoFingers,
    /// More fingers than [`MAX_FINGERS`].
    #[error("at most {MAX_FINGERS} fingers are supported")]
    TooManyFingers,
    /// A value that must be finite is not.
    #[error("must be a finite number")]
    NotFinite,
    /// The chuck must close: `l_dot < 0` and `l0 > l_final`.
    #[error("the chuck must close: l_dot must be < 0")]
    NotClosing,
    /// `l0` is not beyond `l_final`.
    #[error("l0 must be greater than l_final")]
    StartInsideFinal,
    /// `l_final` is negative.
    #[error("l_final must be a finite number >= 0")]
    NegativeFinal,
    /// The `theta0` list does not have one angle per finger.
    #[error("theta0 needs one angle per finger")]
    Theta0Length,
    /// A linear motion's duration is not a finite number > 0.
    #[error("duration must be a finite number > 0")]
    Duration,
}

/// The largest number of fingers of one hand.
pub const MAX_FINGERS: usize = 16;

/// The chuck: finger j at distance `l(t) = l0 + l_dot t` from the world origin and angle
/// `theta_j(t) = theta0_j + theta_dot t`, closing until `l` reaches `l_final` (Figs. 3 and 8).
#[derive(Debug, Clone, PartialEq)]
pub struct Chuck {
    theta0: Vec<f64>,
    /// `(cos theta0_j, sin theta0_j)`, so that all fingers share one sine and cosine per instant.
    unit0: Vec<Vec2>,
    l0: f64,
    l_dot: f64,
    theta_dot: f64,
    l_final: f64,
}

impl Chuck {
    /// A chuck of `fingers` fingers at the default angles `theta0_j = (2j − 1) pi / n`.
    pub fn new(fingers: usize, l0: f64, l_dot: f64, theta_dot: f64, l_final: f64) -> Result<Self, MotionError> {
        Chuck::with_angles(Chuck::default_angles(fingers), l0, l_dot, theta_dot, l_final)
    }

    /// The paper's initial finger angles `theta0_j = (2j − 1) pi / n`, j = 1..n.
    pub fn default_angles(fingers: usize) -> Vec<f64> {
        (1..=fingers).map(|j| (2 * j - 1) as f64 * std::f64::consts::PI / fingers as f64).collect()
    }

    /// A chuck with explicit initial angles (rad), one per finger.
    pub fn with_angles(
        theta0: Vec<f64>,
        l0: f64,
        l_dot: f64,
        theta_dot: f64,
        l_final: f64,
    ) -> Result<Self, MotionError> {
        if theta0.is_empty() {
            return Err(MotionError::NoFingers);
        }
        if theta0.len() > MAX_FINGERS {
            return Err(MotionError::TooManyFingers);
        }
        if !(theta0.iter().all(|t| t.is_finite()) && l0.is_finite() && l_dot.is_finite() && theta_dot.is_finite()) {
            return Err(MotionError::NotFinite);
        }
        if !(l_final.is_finite() && l_final >= 0.0) {
            return Err(MotionError::NegativeFinal);
        }
        if l_dot >= 0.0 {
            return Err(MotionError::NotClosing);
        }
        if l0 <= l_final {
            return Err(MotionError::StartInsideFinal);
        }
        let unit0 = theta0.iter().map(|t| Vec2::new(t.cos(), t.sin())).collect();
        Ok(Chuck { theta0, unit0, l0, l_dot, theta_dot, l_final })
    }

    /// Initial distance of the finger centres from the origin (m).
    pub fn l0(&self) -> f64 {
        self.l0
    }
    /// Closing speed (m/s, negative).
    pub fn l_dot(&self) -> f64 {
        self.l_dot
    }
    /// Rotation speed (rad/s).
    pub fn theta_dot(&self) -> f64 {
        self.theta_dot
    }
    /// Final distance of the finger centres from the origin (m).
    pub fn l_final(&self) -> f64 {
        self.l_final
    }
    /// Initial finger angles (rad).
    pub fn theta0(&self) -> &[f64] {
        &self.theta0
    }

    /// The largest distance of the finger centres from the origin from time `t` on (the chuck only
    /// closes): `l(t)`, `l0` for `t` before the start, and `l_final` once it has stopped.
    #[inline]
    fn largest_radius_after(&self, t: f64) -> f64 {
        (self.l0 + self.l_dot * t.max(0.0)).max(self.l_final)
    }
}

/// One finger of a [`Linear`] hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFinger {
    /// Centre at t = 0 (world frame, m).
    pub start: Vec2,
    /// Constant velocity (m/s).
    pub velocity: Vec2,
}

/// Fingers moving on straight lines at constant velocities for `duration` seconds (Figs. 7 and 10).
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    fingers: Vec<LinearFinger>,
    duration: f64,
}

impl Linear {
    /// A straight-line hand.
    pub fn new(fingers: Vec<LinearFinger>, duration: f64) -> Result<Self, MotionError> {
        if fingers.is_empty() {
            return Err(MotionError::NoFingers);
        }
        if fingers.len() > MAX_FINGERS {
            return Err(MotionError::TooManyFingers);
        }
        let finite = |v: Vec2| v.x.is_finite() && v.y.is_finite();
        if !fingers.iter().all(|f| finite(f.start) && finite(f.velocity)) {
            return Err(MotionError::NotFinite);
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(MotionError::Duration);
        }
        Ok(Linear { fingers, duration })
    }

    /// The fingers.
    pub fn fingers(&self) -> &[LinearFinger] {
        &self.fingers
    }

    /// How long the fingers move (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }
}

/// A hand's motion: every finger centre as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// The chuck-type hand.
    Chuck(Chuck),
    /// Straight-line finger motions.
    Linear(Linear),
}

impl Motion {
    /// Number of fingers.
    pub fn finger_count(&self) -> usize {
        match self {
            Motion::Chuck(c) => c.theta0.len(),
            Motion::Linear(l) => l.fingers.len(),
        }
    }

    /// When the hand reaches its final configuration (s): `(l0 − l_final)/|l_dot|` for the chuck, the
    /// duration for a linear hand.
    pub fn end_time(&self) -> f64 {
        match self {
            Motion::Chuck(c) => (c.l0 - c.l_final) / -c.l_dot,
            Motion::Linear(l) => l.duration,
        }
    }

    /// Centre and velocity of finger `j` at time `t` in `[0, end_time]` (world frame).
    #[inline]
    pub fn finger(&self, j: usize, t: f64) -> (Vec2, Vec2) {
        self.finger_at_phase(j, t, self.phase(t))
    }

    /// The chuck's rotation speed (rad/s; 0 for a linear hand).
    pub fn angular_rate(&self) -> f64 {
        match self {
            Motion::Chuck(c) => c.theta_dot,
            Motion::Linear(_) => 0.0,
        }
    }

    /// The hand's phase at time `t`: `(sin, cos)` of the chuck's rotation `theta_dot t` (shared by every
    /// finger; `(0, 1)` for a linear hand).
    #[inline]
    pub fn phase(&self, t: f64) -> (f64, f64) {
        match self {
            Motion::Chuck(c) => (c.theta_dot * t).sin_cos(),
            Motion::Linear(_) => (0.0, 1.0),
        }
    }

    /// [`Motion::finger`] with the phase at `t` already computed by [`Motion::phase`].
    #[inline]
    pub fn finger_at_phase(&self, j: usize, t: f64, (s, co): (f64, f64)) -> (Vec2, Vec2) {
        match self {
            Motion::Chuck(c) => {
                let l = c.l0 + c.l_dot * t;
                let u0 = c.unit0[j];
                let u = Vec2::new(co * u0.x - s * u0.y, s * u0.x + co * u0.y);
                (u * l, u * c.l_dot + perp(u) * (l * c.theta_dot))
            }
            Motion::Linear(lin) => {
                let f = &lin.fingers[j];
                (f.start + f.velocity * t, f.velocity)
            }
        }
    }

    /// An upper bound on every finger's acceleration over the whole motion (m/s²).
    pub fn acceleration_bound(&self) -> f64 {
        self.acceleration_bound_after(0.0)
    }

    /// An upper bound on every finger's acceleration from time `t` to the end of the motion (m/s²).
    pub fn acceleration_bound_after(&self, t: f64) -> f64 {
        match self {
            // p'' = 2 l' theta' u_perp − l theta'² u, with l shrinking.
            Motion::Chuck(c) => {
                let l = c.largest_radius_after(t);
                2.0 * (c.l_dot * c.theta_dot).abs() + l * c.theta_dot * c.theta_dot
            }
            Motion::Linear(_) => 0.0,
        }
    }

    /// An upper bound on every finger's speed over the whole motion (m/s).
    pub fn speed_bound(&self) -> f64 {
        self.speed_bound_after(0.0)
    }

    /// An upper bound on every finger's speed from time `t` to the end of the motion (m/s).
    pub fn speed_bound_after(&self, t: f64) -> f64 {
        match self {
            Motion::Chuck(c) => c.l_dot.hypot(c.largest_radius_after(t) * c.theta_dot.abs()),
            Motion::Linear(l) => l.fingers.iter().map(|f| f.velocity.norm()).fold(0.0, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_chuck_places_finger_j_at_angle_2j_minus_1_pi_over_n() {
        let m = Motion::Chuck(Chuck::new(3, 0.03, -0.001875, 0.0, 0.015).unwrap());
        let (p, v) = m.finger(0, 0.0);
        assert_relative_eq!(p, Vec2::new(0.015, 0.03 * (std::f64::consts::PI / 3.0).sin()), epsilon = 1e-15);
        assert_relative_eq!(v, p / 0.03 * -0.001875, epsilon = 1e-15);
        assert_relative_eq!(m.end_time(), 8.0, epsilon = 1e-12);
    }

    #[test]
    fn finger_velocity_is_the_time_derivative_of_its_position() {
        let m = Motion::Chuck(Chuck::new(4, 0.03, -0.002, 0.7, 0.0).unwrap());
        let (t, h) = (1.3, 1e-6);
        for j in 0..4 {
            let fd = (m.finger(j, t + h).0 - m.finger(j, t - h).0) / (2.0 * h);
            assert_relative_eq!(m.finger(j, t).1, fd, epsilon = 1e-9);
        }
    }

    #[test]
    fn an_opening_chuck_is_rejected() {
        assert_eq!(Chuck::new(3, 0.03, 0.001, 0.0, 0.015).unwrap_err(), MotionError::NotClosing);
        assert_eq!(Chuck::new(3, 0.01, -0.001, 0.0, 0.015).unwrap_err(), MotionError::StartInsideFinal);
    }
}
