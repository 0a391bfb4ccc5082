//! Planar rigid-body geometry: poses, twists and the 2-D cross products of the paper.

use nalgebra::{Matrix2, Vector2, Vector3};

/// A 2-D vector (metres, or metres per second).
pub type Vec2 = Vector2<f64>;

/// A planar twist `[v_x, v_y, omega]`: the velocity of a reference point (m/s) and the angular
/// velocity (rad/s, counter-clockwise), both relative to the supporting surface.
pub type Twist = Vector3<f64>;

/// The scalar cross product `a × b = a_x b_y − a_y b_x` of eq. (2).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The counter-clockwise perpendicular `J a = [−a_y, a_x]`, so that `omega ⊗ a = omega · J a` (eq. (6)).
#[inline]
pub fn perp(a: Vec2) -> Vec2 {
    Vec2::new(-a.y, a.x)
}

/// The rotation matrix of angle `theta`.
#[inline]
pub fn rotation(theta: f64) -> Matrix2<f64> {
    let (s, c) = sin_cos(theta);
    Matrix2::new(c, -s, s, c)
}

/// `theta.sin_cos()`, the last angle's kept per thread. Rotations come in runs of one angle: every
/// finger of one pose, every floor evaluation of one velocity solve; a polygon's Fig. 7 grasp asks
/// for about 1,450 sines and cosines, most of them of the angle asked just before, and each costs
/// about a hundred instructions against a few for the comparison. The same angle gives the same bits
/// either way.
#[inline]
fn sin_cos(theta: f64) -> (f64, f64) {
    use std::cell::Cell;
    thread_local! {
        static LAST: Cell<(u64, f64, f64)> = const { Cell::new((0, 0.0, 1.0)) };
    }
    LAST.with(|last| {
        let (bits, s, c) = last.get();
        if bits == theta.to_bits() {
            return (s, c);
        }
        let (s, c) = theta.sin_cos();
        last.set((theta.to_bits(), s, c));
        (s, c)
    })
}

/// The pose of a body frame in a parent frame: `x`, `y` in metres and `theta` in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position of the body origin along the parent X axis (m).
    pub x: f64,
    /// Position of the body origin along the parent Y axis (m).
    pub y: f64,
    /// Orientation of the body X axis from the parent X axis (rad, counter-clockwise).
    pub theta: f64,
}

impl Pose {
    /// The identity pose (world origin, theta 0).
    pub const IDENTITY: Pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };

    /// A pose from its components.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }

    /// The body origin in the parent frame.
    #[inline]
    pub fn translation(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// Maps a point given in the body frame into the parent frame.
    #[inline]
    pub fn transform_point(&self, point_body: Vec2) -> Vec2 {
        rotation(self.theta) * point_body + self.translation()
    }

    /// Maps a point given in the parent frame into the body frame.
    #[inline]
    pub fn inverse_transform_point(&self, point_parent: Vec2) -> Vec2 {
        rotation(self.theta).transpose() * (point_parent - self.translation())
    }

    /// The pose reached by moving with the constant twist `twist` (velocity of this pose's origin in
    /// the parent frame, and angular velocity) for `dt` seconds: the exact exponential map of SE(2),
    /// so that a constant twist carries every body point along its true circular arc.
    pub fn integrate_twist(&self, twist: Twist, dt: f64) -> Pose {
        let v = Vec2::new(twist.x, twist.y);
        let phi = twist.z * dt;
        // Rotation about the instantaneous centre: p(t) = c + R(omega t)(p0 − c), written so that
        // phi -> 0 has no cancellation: p(dt) = p0 + (sin(phi)/omega) v + ((1 − cos(phi))/omega) J v.
        let (a, b) = if phi.abs() < SMALL_ROTATION {
            // Taylor series of sin(phi)/phi and (1 − cos(phi))/phi, error below 1e-18 for |phi| < 1e-4.
            let phi2 = phi * phi;
            (dt * (1.0 - phi2 / 6.0), dt * phi * (0.5 - phi2 / 24.0))
        } else {
            // 1 − cos(phi) = 2 sin²(phi/2) avoids cancellation for small phi.
            let half = (0.5 * phi).sin();
            (dt * phi.sin() / phi, dt * 2.0 * half * half / phi)
        };
        let displacement = v * a + perp(v) * b;
        Pose::new(self.x + displacement.x, self.y + displacement.y, self.theta + phi)
    }
}

/// Below this rotation angle per step (rad) [`Pose::integrate_twist`] uses its Taylor series.
const SMALL_ROTATION: f64 = 1e-4;

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_constant_twist_carries_points_along_their_circular_arcs() {
        // Rotation about the point (1, 0) at 1 rad/s for pi/2 s takes the origin to (1, -1).
        let c = Vec2::new(1.0, 0.0);
        let omega = 1.0;
        let v = -perp(c) * omega; // velocity of the origin: omega ⊗ (0 − c)
        let end = Pose::IDENTITY.integrate_twist(Twist::new(v.x, v.y, omega), std::f64::consts::FRAC_PI_2);
        assert_relative_eq!(end.x, 1.0, epsilon = 1e-12);
        assert_relative_eq!(end.y, -1.0, epsilon = 1e-12);
        assert_relative_eq!(end.theta, std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
    }

    #[test]
    fn the_exponential_map_is_continuous_across_its_small_rotation_series() {
        let v = Twist::new(0.3, -0.2, 0.0);
        for omega in [0.99e-4, 1.01e-4] {
            let a = Pose::new(0.1, 0.2, 0.3).integrate_twist(Twist::new(v.x, v.y, omega), 1.0);
            let exact_b = 2.0 * (0.5 * omega).sin().powi(2) / omega;
            let exact_a = omega.sin() / omega;
            assert_relative_eq!(a.x, 0.1 + 0.3 * exact_a + 0.2 * exact_b, epsilon = 1e-15);
            assert_relative_eq!(a.y, 0.2 - 0.2 * exact_a + 0.3 * exact_b, epsilon = 1e-15);
        }
    }

    #[test]
    fn transform_and_inverse_transform_are_inverse() {
        let pose = Pose::new(0.01, -0.02, 0.7);
        let p = Vec2::new(0.3, 0.4);
        let q = pose.inverse_transform_point(pose.transform_point(p));
        assert_relative_eq!(p, q, epsilon = 1e-15);
    }
}
