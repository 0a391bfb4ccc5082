//! The supporting surface's friction under uniform pressure and Coulomb's law: the exact integrals of
//! eqs. (5) and (8) over the footprint, in closed form (no ellipsoid approximation).
//!
//! Everything here is in the body frame with the reference point at the centre of friction (the
//! centroid) and normalised to `mu N = 1`; multiply by `mu m g` for newtons.
//!
//! The key object is the dissipation rate `D(q) = ∫ mu p ||v_P|| dA` of a twist `q = [v, omega]`
//! (Peshkin and Sanderson). It is convex and positively homogeneous of degree 1, and the floor's
//! friction wrench of eqs. (5) and (8) is exactly `−∇D(q)`: the pushing problem is the convex
//! programme "minimise D subject to the contact constraints" (see [`crate::pushing`]).
//!
//! Two regimes keep the cancellation in every formula bounded:
//! - rotation about an instantaneous centre `c = J v / omega` (`kappa = |omega| r / |v| >= KAPPA_SERIES`):
//!   polygon integrals as sums over edges of closed-form fan-triangle integrals; disc integrals through
//!   complete elliptic integrals (by the arithmetic-geometric mean);
//! - near-translation (`kappa < KAPPA_SERIES`, including `omega = 0`): the Taylor series of
//!   `||v + omega J xi||` in `s = omega / |v|` through fourth order, whose terms are area moments.
//!
//! Where the two regimes meet is a trade between two errors, both measured against 25-digit
//! quadrature of eqs. (5) and (8) (mpmath, 16 directions of `v` for the 0.06 × 0.02 m rectangle, a
//! 0.1 × 0.01 m one and a 0.02 m L):
//! - The series' truncation grows as kappa^5 and with the footprint's asymmetry. At kappa = 5e-3 it is
//!   below 1e-14 relative in D and 1.3e-13 of `|∇D|` in the moment for the L (the rectangles under a
//!   tenth of that); at 1e-2 it is 3e-13 and 2.2e-12.
//! - The polygon's closed form rounds worse as the centre recedes (`|c| = r / kappa`): the fan terms of
//!   the edges facing `c` and facing away grow faster than `|c|` and cancel down to a result of order
//!   `|c|`, and the moment cancels once more (`I0 + I1 · c`). The rounding left over grows as
//!   1 / kappa² below kappa = 0.01 (1 / kappa³ for the moment), and as the 1 / kappa of a single
//!   cancellation above it. From kappa = 1e-3 to 1, two evaluations of the same function (a twist
//!   and the same twist scaled, or seen from a turned frame) differ by up to about
//!   `2e-17 / kappa² + 2e-15 / kappa` relative in D, `2.5e-17 / kappa² + 3e-15 / kappa` of `|∇D|` in
//!   the force `∇_v D`, and `4e-19 / kappa³ + 1.5e-15 / kappa` of `|∇D|` in the moment `∂D/∂omega`,
//!   each plus 5e-15: the worst seen over 36,000 directions of `v` (4,000,000 for D at kappa = 1e-3),
//!   both senses of `omega` and several scales and frames, for the rectangle and the L.
//!   `tests/limit_surface.rs` holds the closed form to them.
//!
//! [`KAPPA_SERIES`] = 5e-3 keeps both below about 4e-12 of `|∇D|` for these footprints: just above it
//! the closed form's spread is 6.5e-13 in D, 9.5e-13 in the force and 2.3e-12 in the moment for the
//! rectangle, and its moment is off the quadrature by up to 4.2e-12 for the elongated one. A more
//! asymmetric outline truncates worse: the bracket drawn in `examples/parts/bracket.svg` (51 vertices)
//! parts across the switch by 4.3e-12 in D and 1.3e-11 in the gradient, its closed form's spread being
//! 7.3e-13 and 2.1e-12 there (720 directions, both senses). At the earlier switch, 1e-3,
//! the closed form's moment was off by up to 2.2e-10, which left the pushing solver's Newton runs short
//! of their 1e-12 stationarity; moving the switch changed no outcome of the simulator's 12,256-run
//! digest. The disc's closed form cancels differently: its gradient is within about
//! 2e-14 + 5e-16 / kappa² of 50-digit values (2e-11 at the switch), and its series and closed form
//! agree to 3e-14 at kappa = 3e-3 to 5e-3.

use crate::elliptic;
use crate::geometry::{Twist, Vec2, cross, perp, rotation};
use crate::shape::Shape;
use nalgebra::{Matrix2, Matrix3, Matrix3x2};

mod polygon;
pub use polygon::PolygonSupport;

/// Below this ratio `|omega| r / |v|` (r the footprint radius) the near-translation series is used:
/// where its truncation and the closed form's rounding are both a few 1e-12 (module docs).
pub const KAPPA_SERIES: f64 = 5e-3;

/// An edge whose line passes within this fraction of the footprint radius of the centre of rotation
/// contributes nothing (its integrals carry a factor of that distance, times at most a logarithm).
const EDGE_LINE_TOLERANCE: f64 = 1e-14;

/// The dissipation rate of a twist with its gradient and Hessian (body frame, at the centroid,
/// `mu N = 1`).
#[derive(Debug, Clone, Copy)]
pub struct Dissipation {
    /// `D(q)` (W per newton of `mu N`, i.e. m/s).
    pub value: f64,
    /// `∇D(q)`: minus the friction force (x, y) and moment (z) of eqs. (5) and (8).
    pub gradient: Twist,
    /// `∇²D(q)`, positive semi-definite with `q` in its null space (homogeneity).
    pub hessian: Matrix3<f64>,
}

/// The footprint's friction model: uniform Coulomb friction under uniform or point-concentrated
/// pressure.
///
/// Uniform pressure puts the centre of friction at the footprint's centroid; a part standing on feet
/// ([`Support::Points`], the non-uniform support the paper names as future work) has it at the
/// weighted mean of its feet, so the normals through the centroid of a disc no longer pass through
/// it and the disc can turn.
#[derive(Debug, Clone)]
pub enum Support {
    /// A uniformly loaded disc.
    Disc(DiscSupport),
    /// A uniformly loaded simple polygon.
    Polygon(PolygonSupport),
    /// The normal force concentrated on support points (feet).
    Points(PointSupport),
}

/// Why a support is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SupportError {
    /// No support point was given.
    #[error("at least one support point is needed")]
    NoPoints,
    /// A point's coordinates are not finite.
    #[error("must be finite numbers")]
    NotFinite,
    /// A weight is not a finite number > 0.
    #[error("weights must be finite numbers > 0")]
    Weight,
    /// More points than [`MAX_SUPPORT_POINTS`].
    #[error("at most {MAX_SUPPORT_POINTS} support points are supported")]
    TooMany,
}

/// The most support points a [`PointSupport`] takes (each adds one norm to every evaluation).
pub const MAX_SUPPORT_POINTS: usize = 64;

/// A foot whose velocity is below this fraction of the twist's scale is at the kink of its norm (its
/// friction force is then set by the pivot mode of the frictional solver, not by its velocity).
pub const PIVOT_TOLERANCE: f64 = 1e-12;

impl Support {
    /// The uniform-pressure support of a footprint.
    pub fn uniform(shape: &Shape) -> Self {
        match shape {
            Shape::Disc { radius } => Support::Disc(DiscSupport { radius: *radius }),
            Shape::Polygon(p) => Support::Polygon(PolygonSupport::new(p)),
        }
    }

    /// Support points `(x, y, w)` in the object frame with weights `w > 0` (normalised here).
    pub fn points(shape: &Shape, points: &[(Vec2, f64)]) -> Result<Self, SupportError> {
        PointSupport::new(shape, points).map(Support::Points)
    }

    /// The centre of friction in the object frame: the reference point of every twist and wrench here.
    pub fn centre_of_friction(&self) -> Vec2 {
        match self {
            Support::Disc(_) => Vec2::zeros(),
            Support::Polygon(p) => p.centroid,
            Support::Points(p) => p.centre,
        }
    }

    /// Whether the dissipation is smooth away from `q = 0` (uniform pressure); point supports have
    /// kinks where a foot stands still.
    pub fn is_smooth(&self) -> bool {
        !matches!(self, Support::Points(_))
    }

    /// The feet of a point support relative to the centre of friction (object frame) with their
    /// normalised weights; empty for uniform pressure.
    pub fn feet(&self) -> &[(Vec2, f64)] {
        match self {
            Support::Points(p) => &p.points,
            _ => &[],
        }
    }

    /// `D`, `∇D` and `∇²D` at the body twist `q` (at the centre of friction). `None` for `q = 0`, where
    /// `D` is not differentiable (its subdifferential is the whole limit surface).
    pub fn evaluate(&self, q: Twist) -> Option<Dissipation> {
        self.evaluate_without(q, None)
    }

    /// [`Support::evaluate`] leaving out foot `skip` of a point support (the pivot whose force the
    /// frictional solver treats as a free multiplier).
    pub fn evaluate_without(&self, q: Twist, skip: Option<usize>) -> Option<Dissipation> {
        self.evaluate_inner(q, skip, true)
    }

    /// `D` and `∇D` leaving out foot `skip`; the Hessian is left zero where it costs extra (discs,
    /// polygons).
    pub fn gradient_without(&self, q: Twist, skip: Option<usize>) -> Option<Dissipation> {
        self.evaluate_inner(q, skip, false)
    }

    fn evaluate_inner(&self, q: Twist, skip: Option<usize>, hessian: bool) -> Option<Dissipation> {
        if q.x == 0.0 && q.y == 0.0 && q.z == 0.0 {
            return None;
        }
        Some(match self {
            Support::Disc(d) if !hessian => d.evaluate_gradient(q),
            Support::Disc(d) => d.evaluate(q),
            Support::Polygon(p) if !hessian => p.evaluate_gradient(q),
            Support::Polygon(p) => p.evaluate(q),
            Support::Points(p) => p.evaluate(q, skip),
        })
    }

    /// `D(q)` alone (body frame, at the centroid).
    pub fn dissipation(&self, q: Twist) -> f64 {
        self.evaluate(q).map_or(0.0, |d| d.value)
    }

    /// [`Support::evaluate`] for a twist `q_world` given in the world frame (at the centroid) of a
    /// body rotated by `theta`; the gradient and Hessian are returned in the world frame too.
    pub fn evaluate_world(&self, theta: f64, q_world: Twist) -> Option<Dissipation> {
        self.evaluate_world_without(theta, q_world, None)
    }

    /// [`Support::evaluate_world`] leaving out foot `skip` (see [`Support::evaluate_without`]).
    pub fn evaluate_world_without(&self, theta: f64, q_world: Twist, skip: Option<usize>) -> Option<Dissipation> {
        self.world_inner(theta, q_world, skip, true)
    }

    /// [`Support::gradient_without`] for a twist in the world frame.
    pub fn gradient_world_without(&self, theta: f64, q_world: Twist, skip: Option<usize>) -> Option<Dissipation> {
        self.world_inner(theta, q_world, skip, false)
    }

    /// `(D, ∇D)` for a twist in the world frame, leaving out foot `skip`: the same numbers as
    /// [`Support::gradient_world_without`] without carrying a Hessian (a uniform disc forms none).
    pub fn value_gradient_world_without(
        &self,
        theta: f64,
        q_world: Twist,
        skip: Option<usize>,
    ) -> Option<(f64, Twist)> {
        if let Support::Disc(d) = self {
            if q_world.x == 0.0 && q_world.y == 0.0 && q_world.z == 0.0 {
                return None;
            }
            let g = d.gradient_only(q_world);
            // As in DiscSupport::evaluate_gradient: D = q · ∇D (Euler).
            return Some((q_world.dot(&g), g));
        }
        self.gradient_world_without(theta, q_world, skip).map(|d| (d.value, d.gradient))
    }

    fn world_inner(&self, theta: f64, q_world: Twist, skip: Option<usize>, hessian: bool) -> Option<Dissipation> {
        if let Support::Disc(_) = self {
            // A uniform disc is the same in every orientation: no rotation into the body frame.
            return self.evaluate_inner(q_world, skip, hessian);
        }
        let r = rotation(theta);
        let v_body = r.transpose() * Vec2::new(q_world.x, q_world.y);
        let d = self.evaluate_inner(Twist::new(v_body.x, v_body.y, q_world.z), skip, hessian)?;
        let g = r * Vec2::new(d.gradient.x, d.gradient.y);
        if !hessian {
            return Some(Dissipation {
                value: d.value,
                gradient: Twist::new(g.x, g.y, d.gradient.z),
                hessian: d.hessian,
            });
        }
        // H_world = T H Tᵀ with T = diag(R, 1), by blocks: R H_vv Rᵀ, R H_vw, H_wv Rᵀ and H_ww. The
        // full 3 × 3 products would also multiply by T's zeros and ones, adding only exact zeros.
        let h = &d.hessian;
        let vv = r * h.fixed_view::<2, 2>(0, 0) * r.transpose();
        let vw = r * h.fixed_view::<2, 1>(0, 2);
        let wv = h.fixed_view::<1, 2>(2, 0) * r.transpose();
        #[rustfmt::skip]
        let hessian = Matrix3::new(
            vv[(0, 0)], vv[(0, 1)], vw.x,
            vv[(1, 0)], vv[(1, 1)], vw.y,
            wv[(0, 0)], wv[(0, 1)], h[(2, 2)],
        );
        Some(Dissipation { value: d.value, gradient: Twist::new(g.x, g.y, d.gradient.z), hessian })
    }

    /// The footprint radius about the centre of friction (m): the length that scales rotations.
    pub fn radius(&self) -> f64 {
        match self {
            Support::Disc(d) => d.radius,
            Support::Polygon(p) => p.radius,
            Support::Points(p) => p.radius,
        }
    }
}

/// Pressure concentrated on support points: `D(q) = Σ w_k |v + omega J d_k|` with `d_k` the feet
/// relative to the centre of friction `Σ w_k p_k` (weights normalised to 1). Exact, and smooth except
/// where a foot stands still.
#[derive(Debug, Clone)]
pub struct PointSupport {
    /// The feet relative to the centre of friction (object frame) and their weights, summing to 1.
    points: Vec<(Vec2, f64)>,
    /// The centre of friction in the object frame.
    centre: Vec2,
    /// The footprint radius about the centre of friction (m).
    radius: f64,
}

impl PointSupport {
    fn new(shape: &Shape, points: &[(Vec2, f64)]) -> Result<Self, SupportError> {
        if points.is_empty() {
            return Err(SupportError::NoPoints);
        }
        if points.len() > MAX_SUPPORT_POINTS {
            return Err(SupportError::TooMany);
        }
        if points.iter().any(|(p, _)| !(p.x.is_finite() && p.y.is_finite())) {
            return Err(SupportError::NotFinite);
        }
        if points.iter().any(|&(_, w)| !(w.is_finite() && w > 0.0)) {
            return Err(SupportError::Weight);
        }
        let total: f64 = points.iter().map(|(_, w)| w).sum();
        let centre = points.iter().fold(Vec2::zeros(), |acc, (p, w)| acc + p * (w / total));
        let relative: Vec<(Vec2, f64)> = points.iter().map(|(p, w)| (p - centre, w / total)).collect();
        // Rotations are scaled by the farthest point of the footprint or of the feet from the centre.
        let reach = relative.iter().map(|(d, _)| d.norm()).fold(0.0, f64::max);
        let radius = (shape.radius() + (centre - shape.centroid()).norm()).max(reach);
        Ok(PointSupport { points: relative, centre, radius })
    }

    fn evaluate(&self, q: Twist, skip: Option<usize>) -> Dissipation {
        let scale = q.xy().norm() + q.z.abs() * self.radius;
        let mut value = 0.0;
        let mut gradient = Twist::zeros();
        let mut hessian = Matrix3::zeros();
        for (k, &(d, w)) in self.points.iter().enumerate() {
            if skip == Some(k) {
                continue;
            }
            let jd = perp(d);
            let u = Vec2::new(q.x, q.y) + jd * q.z;
            let speed = u.norm();
            value += w * speed;
            if speed <= PIVOT_TOLERANCE * scale {
                // The kink: the foot's force is anywhere in its disc of radius w; take its centre.
                continue;
            }
            let u_hat = u / speed;
            gradient += Twist::new(u_hat.x, u_hat.y, u_hat.dot(&jd)) * w;
            // w Bᵀ (I − û ûᵀ) B / |u| with B = [I | J d].
            let p = (Matrix2::identity() - u_hat * u_hat.transpose()) * (w / speed);
            let b = Matrix3x2::new(1.0, 0.0, 0.0, 1.0, jd.x, jd.y);
            hessian += b * p * b.transpose();
        }
        Dissipation { value, gradient, hessian }
    }
}

/// Uniform support of a disc of radius `radius` centred on its centroid.
#[derive(Debug, Clone, Copy)]
pub struct DiscSupport {
    /// Disc radius (m).
    pub radius: f64,
}

impl DiscSupport {
    fn evaluate(&self, q: Twist) -> Dissipation {
        let r = self.radius;
        let v = Vec2::new(q.x, q.y);
        let speed = v.norm();
        let omega = q.z;
        if omega.abs() * r < KAPPA_SERIES * speed {
            // Series coefficients of a disc: c2 = (1/2)∫u² = pi r^4 / 8, c3 = 0, c4 = pi r^6 / 192,
            // all independent of the direction of v; divided by the area pi r².
            let (c2, c4) = (r * r / 8.0, r.powi(4) / 192.0);
            return series_dissipation(v, omega, [c2, 0.0, c4], [0.0; 3]);
        }
        // Rotation about c = J v / omega at distance a from the centre.
        let c = perp(v) / omega;
        let a = c.norm();
        let (i0, j1) = disc_integrals(r, a);
        let area = std::f64::consts::PI * r * r;
        let c_hat = if a > 0.0 { c / a } else { Vec2::zeros() };
        // I1 = ∫ (P − c)/|P − c| dA = r J1 ĉ.
        let i1 = c_hat * (r * j1);
        let sign = omega.signum();
        let grad_v = perp(i1) * (sign / area);
        let grad_w = sign * (i0 + i1.dot(&c)) / area;
        let value = omega.abs() * i0 / area;
        let gradient = Twist::new(grad_v.x, grad_v.y, grad_w);
        Dissipation { value, gradient, hessian: self.hessian_by_differences(q) }
    }

    /// `D` and `∇D` with a zero Hessian (for callers that do not need it).
    fn evaluate_gradient(&self, q: Twist) -> Dissipation {
        let g = self.gradient_only(q);
        // D is homogeneous of degree 1: D(q) = q · ∇D(q) (Euler).
        Dissipation { value: q.dot(&g), gradient: g, hessian: Matrix3::zeros() }
    }

    /// The Hessian from the disc's symmetry: `D(v, omega) = |v| F(s)` with `s = omega/|v|` (rotation
    /// invariance and homogeneity), so that with `v̂ = v/|v|` and `P = I − v̂ v̂ᵀ`
    /// `∇²D = [P (F − s F') + s² F'' v̂ v̂ᵀ, −s F'' v̂; −s F'' v̂ᵀ, F''] / |v|`, where `F' = ∂D/∂omega` is
    /// closed-form and `F''` a central difference of it (two gradient evaluations instead of six).
    /// Its ~1e-9 relative error only affects the convergence rate of the frictional solver's Newton
    /// iterations (the frictionless solver never needs a disc Hessian: its contact normals pass
    /// through the centre).
    fn hessian_by_differences(&self, q: Twist) -> Matrix3<f64> {
        let v = Vec2::new(q.x, q.y);
        let speed = v.norm();
        if speed > 0.0 {
            let s = q.z / speed;
            let h = 1e-5 * (s.abs() + 1.0 / self.radius);
            let f1 = |s: f64| self.gradient_only(Twist::new(1.0, 0.0, s)).z;
            let f2 = (f1(s + h) - f1(s - h)) / (2.0 * h);
            let g = self.gradient_only(Twist::new(1.0, 0.0, s));
            let along = g.x; // F − s F'
            let e = v / speed;
            let p = Matrix2::identity() - e * e.transpose();
            let mut m = Matrix3::zeros();
            m.fixed_view_mut::<2, 2>(0, 0).copy_from(&((p * along + e * e.transpose() * (s * s * f2)) / speed));
            let cross_term = e * (-s * f2 / speed);
            m[(0, 2)] = cross_term.x;
            m[(1, 2)] = cross_term.y;
            m[(2, 0)] = cross_term.x;
            m[(2, 1)] = cross_term.y;
            m[(2, 2)] = f2 / speed;
            return m;
        }
        self.hessian_by_full_differences(q)
    }

    /// Central differences of the closed-form gradient in all three directions (a pure spin).
    fn hessian_by_full_differences(&self, q: Twist) -> Matrix3<f64> {
        let scale = q.norm() * 1e-6;
        let mut h = Matrix3::zeros();
        for j in 0..3 {
            let mut dq = Twist::zeros();
            dq[j] = scale;
            let gp = self.gradient_only(q + dq);
            let gm = self.gradient_only(q - dq);
            h.set_column(j, &((gp - gm) / (2.0 * scale)));
        }
        0.5 * (h + h.transpose())
    }

    /// `∇D` in closed form. About the instantaneous centre, at distance `a = |v| / |omega|` from the
    /// centre, `∇_v D = −v̂ r J1 / A` and `∂D/∂omega = sign(omega) (I0 + r J1 a) / A` (see
    /// [`disc_integrals`]). Written for a short chain of dependent divisions and square roots (the
    /// frictional solver's root finding waits on each evaluation): the reciprocals of `|v|` and of the
    /// area are formed beside the elliptic integrals, not after them.
    fn gradient_only(&self, q: Twist) -> Twist {
        let r = self.radius;
        let v = Vec2::new(q.x, q.y);
        let omega = q.z;
        let speed = v.norm();
        if omega.abs() * r < KAPPA_SERIES * speed {
            return series_dissipation(v, omega, [r * r / 8.0, 0.0, r.powi(4) / 192.0], [0.0; 3]).gradient;
        }
        let inv_area = 1.0 / (std::f64::consts::PI * r * r);
        let inv_speed = if speed > 0.0 { 1.0 / speed } else { 0.0 };
        let a = speed / omega.abs();
        let (i0, j1) = disc_integrals(r, a);
        let along = r * j1 * inv_area;
        let g = v * (-along * inv_speed);
        Twist::new(g.x, g.y, omega.signum() * (i0 * inv_area + along * a))
    }
}

/// `(I0, J1)` of a disc of radius `r` about a point at distance `a` from its centre:
/// `I0 = ∫ |P − c| dA` and `J1 = ∫_0^{2pi} |P(phi) − c| cos(phi) dphi` along the rim (c on the X axis),
/// so that `∫ (P − c)/|P − c| dA = r J1 ĉ` (divergence theorem).
fn disc_integrals(r: f64, a: f64) -> (f64, f64) {
    // With rho(phi)² = r² + a² − 2 a r cos(phi) and m = 4 a r / (r + a)²:
    //   J0 = ∫ rho dphi = 4 (r + a) E(m),  J1 = 4 (r + a) (2 S − E),
    //   S = ∫_0^{pi/2} sin²(psi) sqrt(1 − m sin²(psi)) dpsi,  I0 = (r/3)(r J0 − a J1).
    // The complementary modulus sqrt(1 − m) = |r − a| / (r + a) is taken exactly (no square root, and
    // no cancellation in 1 − m near the rim); 1 / (3 m) is formed while the AGM runs.
    let sum = r + a;
    let inv_sum = 1.0 / sum;
    let m = (4.0 * a * r * inv_sum * inv_sum).min(1.0);
    let complement = (r - a).abs() * inv_sum;
    let (e, s) = if 1.0 - m <= f64::EPSILON {
        // The rim: K diverges but (1 − m) K -> 0.
        (1.0, 1.0 / 3.0)
    } else {
        let inv_3m = sum * sum / (12.0 * a * r);
        let (k, e, k_minus_e_over_m) = elliptic::complete(m, complement);
        let s = if m <= 0.5 {
            (k_minus_e_over_m - (k - 2.0 * e)) * (1.0 / 3.0)
        } else {
            (complement * complement * k + (2.0 * m - 1.0) * e) * inv_3m
        };
        (e, s)
    };
    let j0 = 4.0 * sum * e;
    let j1 = 4.0 * sum * (2.0 * s - e);
    ((r / 3.0) * (r * j0 - a * j1), j1)
}

/// The near-translation series `D = |v| (1 + c2 s² + c3 s³ + c4 s⁴)` with `s = omega/|v|` and
/// coefficients already divided by the area, with its gradient (exact for the truncated series) and a
/// Hessian accurate to O(s) (it only steers Newton iterations).
fn series_dissipation(v: Vec2, omega: f64, c: [f64; 3], dc: [f64; 3]) -> Dissipation {
    let speed = v.norm();
    let e = v / speed;
    let e_perp = perp(e);
    let s = omega / speed;
    let (s2, s3) = (s * s, s * s * s);
    let phi = 1.0 + c[0] * s2 + c[1] * s3 + c[2] * s2 * s2;
    let phi_s = 2.0 * c[0] * s + 3.0 * c[1] * s2 + 4.0 * c[2] * s3;
    let phi_angle = dc[0] * s2 + dc[1] * s3 + dc[2] * s2 * s2;
    let grad_v = e * (phi - s * phi_s) + e_perp * phi_angle;
    let mut hessian = Matrix3::zeros();
    let transverse = (Matrix2::identity() - e * e.transpose()) / speed;
    hessian.fixed_view_mut::<2, 2>(0, 0).copy_from(&transverse);
    hessian[(2, 2)] = 2.0 * c[0] / speed;
    Dissipation { value: speed * phi, gradient: Twist::new(grad_v.x, grad_v.y, phi_s), hessian }
}

/// The instantaneous centre of rotation `c = J v / omega` of a twist about its reference point, or
/// `None` for a pure translation.
pub fn centre_of_rotation(q: Twist) -> Option<Vec2> {
    (q.z != 0.0).then(|| perp(Vec2::new(q.x, q.y)) / q.z)
}

/// The moment about the reference point of a force `f` applied at `point` (relative to it), eq. (7).
pub fn moment_of(point: Vec2, f: Vec2) -> f64 {
    cross(point, f)
}
