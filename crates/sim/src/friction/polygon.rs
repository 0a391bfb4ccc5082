//! The floor friction of a polygon under uniform pressure: the fan-triangle integrals of the
//! instantaneous centre's regime and the area-moment series of the near-translation one (the module
//! docs of [`crate::friction`] give both).

use super::{Dissipation, EDGE_LINE_TOLERANCE, KAPPA_SERIES, series_dissipation};
use crate::geometry::{Twist, Vec2, perp};
use crate::shape::{Polygon, moment};
use nalgebra::{Matrix2, Matrix3x2};

/// Uniform support of a simple polygon, stored about its centroid.
#[derive(Debug, Clone)]
pub struct PolygonSupport {
    /// Vertices relative to the centroid, counter-clockwise.
    vertices: Vec<Vec2>,
    /// Edge k, from vertex k to vertex k + 1, with what the fan integrals take of it.
    edges: Vec<FanEdge>,
    /// The centroid in the object frame (the centre of friction).
    pub(super) centroid: Vec2,
    area: f64,
    pub(super) radius: f64,
    /// `∫ x^p y^q dA` about the centroid for p + q = 2, 3, 4, indexed by `p` within each order.
    moments: [[f64; 5]; 3],
}

/// What the fan integrals use of an edge that depends on the polygon alone, kept with it so that a
/// velocity solve's many evaluations do not form them again: its start, length, unit tangent `e`,
/// outward normal `n` and the products `n nᵀ`, `n eᵀ + e nᵀ`, `e eᵀ`.
#[derive(Debug, Clone)]
struct FanEdge {
    start: Vec2,
    length: f64,
    e: Vec2,
    n: Vec2,
    nn: Matrix2<f64>,
    ne_sym: Matrix2<f64>,
    ee: Matrix2<f64>,
}

impl FanEdge {
    fn new(a: Vec2, b: Vec2) -> Self {
        let d = b - a;
        let length = d.norm();
        let e = d / length;
        let n = Vec2::new(e.y, -e.x);
        let ne = n * e.transpose();
        FanEdge { start: a, length, e, n, nn: n * n.transpose(), ne_sym: ne + ne.transpose(), ee: e * e.transpose() }
    }
}

impl PolygonSupport {
    /// The vertices relative to the centroid (the centre of friction), object frame, counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// The uniform support of `polygon`.
    pub fn new(polygon: &Polygon) -> Self {
        let c = polygon.centroid();
        let vertices: Vec<Vec2> = polygon.vertices().iter().map(|v| v - c).collect();
        let mut moments = [[0.0; 5]; 3];
        for (order_index, row) in moments.iter_mut().enumerate() {
            let order = order_index as u32 + 2;
            for p in 0..=order {
                row[p as usize] = moment(&vertices, p, order - p);
            }
        }
        let edges =
            (0..vertices.len()).map(|k| FanEdge::new(vertices[k], vertices[(k + 1) % vertices.len()])).collect();
        PolygonSupport { vertices, edges, centroid: c, area: polygon.area(), radius: polygon.radius(), moments }
    }

    pub(super) fn evaluate(&self, q: Twist) -> Dissipation {
        self.evaluate_with::<true>(q)
    }

    /// `D` and `∇D` by the same operations as [`PolygonSupport::evaluate`], with the Hessian left
    /// zero in the instantaneous centre's regime (where forming it is a third of the work).
    pub(super) fn evaluate_gradient(&self, q: Twist) -> Dissipation {
        self.evaluate_with::<false>(q)
    }

    fn evaluate_with<const HESSIAN: bool>(&self, q: Twist) -> Dissipation {
        let v = Vec2::new(q.x, q.y);
        let speed = v.norm();
        let omega = q.z;
        if omega.abs() * self.radius < KAPPA_SERIES * speed {
            let (c, dc) = self.series_coefficients(v / speed);
            return series_dissipation(v, omega, c, dc);
        }
        let c = perp(v) / omega;
        let (i0, i1, i2) = self.fan_integrals::<HESSIAN>(c);
        let sign = omega.signum();
        let inv_area = 1.0 / self.area;
        let grad_v = perp(i1) * (sign * inv_area);
        let grad_w = sign * (i0 + i1.dot(&c)) * inv_area;
        if !HESSIAN {
            return Dissipation {
                value: omega.abs() * i0 * inv_area,
                gradient: Twist::new(grad_v.x, grad_v.y, grad_w),
                hessian: nalgebra::Matrix3::zeros(),
            };
        }
        // H = (1 / (|omega| A)) M I2 Mᵀ with M = [I; (J c)ᵀ] (3 × 2): see the module docs.
        let jc = perp(c);
        let m = Matrix3x2::new(1.0, 0.0, 0.0, 1.0, jc.x, jc.y);
        let hessian = m * i2 * m.transpose() * (inv_area / omega.abs());
        Dissipation { value: omega.abs() * i0 * inv_area, gradient: Twist::new(grad_v.x, grad_v.y, grad_w), hessian }
    }

    /// `I0 = ∫|r| dA`, `I1 = ∫ r/|r| dA` and `I2 = ∫ r rᵀ/|r|³ dA` with `r = P − c`, as sums over the
    /// fan triangles (c, V_k, V_k+1). On edge k (outward normal n, tangent e, signed distance
    /// h = (V_k − c)·n, coordinate s along e, rho = sqrt(h² + s²)) the contributions are
    /// `I0: (h/6)[s rho + h² asinh(s/|h|)]`, `I1: (h/2)[h asinh(s/|h|) n + rho e]` and
    /// `I2: h[(s/rho) n nᵀ − (h/rho)(n eᵀ + e nᵀ) + (asinh(s/|h|) − s/rho) e eᵀ]`, each evaluated
    /// between the edge's end points in a form free of cancellation. `I2` is left zero unless `WITH_I2`.
    fn fan_integrals<const WITH_I2: bool>(&self, c: Vec2) -> (f64, Vec2, Matrix2<f64>) {
        let tiny = EDGE_LINE_TOLERANCE * self.radius;
        let mut i0 = 0.0;
        let mut i1 = Vec2::zeros();
        let mut i2 = Matrix2::zeros();
        for edge in &self.edges {
            let FanEdge { start: a, length, e, n, .. } = *edge;
            let h = (a - c).dot(&n);
            if h.abs() <= tiny {
                continue;
            }
            let h2 = h * h;
            let sa = (a - c).dot(&e);
            let sb = sa + length;
            let ra = (h2 + sa * sa).sqrt();
            let rb = (h2 + sb * sb).sqrt();
            // N = sb ra − sa rb, written without cancellation when sa and sb share a sign.
            let numerator =
                if sa * sb > 0.0 { h2 * (sb - sa) * (sb + sa) / (sb * ra + sa * rb) } else { sb * ra - sa * rb };
            let d_asinh = asinh(numerator / h2); // asinh(sb/|h|) − asinh(sa/|h|)
            let d_s_over_rho = numerator / (ra * rb); // sb/rb − sa/ra
            let d_rho = (sb - sa) * (sb + sa) / (ra + rb); // rb − ra
            let d_inv_rho = -d_rho / (ra * rb); // 1/rb − 1/ra
            let d_s_rho = (sb - sa) * rb + sa * d_rho; // sb rb − sa ra
            i0 += h / 6.0 * (d_s_rho + h2 * d_asinh);
            i1 += (n * (h * d_asinh) + e * d_rho) * (0.5 * h);
            if WITH_I2 {
                i2 += (edge.nn * d_s_over_rho - edge.ne_sym * (h * d_inv_rho) + edge.ee * (d_asinh - d_s_over_rho)) * h;
            }
        }
        (i0, i1, i2)
    }

    /// The series coefficients `[c2, c3, c4]` (divided by the area) and their derivatives with respect
    /// to the direction angle of `v_hat`, from the area moments in the frame (v̂, J v̂):
    /// `c2 = ∫u²/2`, `c3 = ∫u²w/2`, `c4 = (4∫u²w² − ∫u⁴)/8` with u = xi·v̂, w = xi·Jv̂.
    fn series_coefficients(&self, v_hat: Vec2) -> ([f64; 3], [f64; 3]) {
        let (cs, sn) = (v_hat.x, v_hat.y);
        // u = x cs + y sn, w = −x sn + y cs; ∫ u^i w^j dA from the monomial moments.
        let mom = |i: usize, j: usize| -> f64 {
            // Coefficients of x^(d−k) y^k, degree d = i + j <= 4.
            let mut poly = [0.0; 5];
            poly[0] = 1.0;
            let mut len = 1;
            for _ in 0..i {
                len = multiply_linear(&mut poly, len, cs, sn);
            }
            for _ in 0..j {
                len = multiply_linear(&mut poly, len, -sn, cs);
            }
            let order = i + j;
            poly[..len].iter().enumerate().map(|(k, coef)| coef * self.moments[order - 2][order - k]).sum()
        };
        let inv_area = 1.0 / self.area;
        let (u2, uw) = (mom(2, 0), mom(1, 1));
        let (u2w, uw2, u3) = (mom(2, 1), mom(1, 2), mom(3, 0));
        let (u2w2, u4, uw3, u3w) = (mom(2, 2), mom(4, 0), mom(1, 3), mom(3, 1));
        let c = [0.5 * u2, 0.5 * u2w, 0.125 * (4.0 * u2w2 - u4)].map(|x| x * inv_area);
        // d/dphi with du/dphi = w, dw/dphi = −u.
        let dc = [uw, 0.5 * (2.0 * uw2 - u3), uw3 - 1.5 * u3w].map(|x| x * inv_area);
        (c, dc)
    }
}

/// `asinh(x)` within a few ulps, by a square root where the standard library's takes `hypot`:
/// `ln(|x| + sqrt(x² + 1))` for `|x| > 1/2`, where the logarithm's argument is at least 1.6 and
/// nothing cancels, and `ln_1p(|x| + x² / (1 + sqrt(1 + x²)))` below, the same quantity written
/// so that its small argument keeps every digit; `ln|x| + ln 2` where `x²` would overflow. The fan
/// integrals take one for each edge at every evaluation of the floor's friction.
fn asinh(x: f64) -> f64 {
    let ax = x.abs();
    let y = if ax > 1e150 {
        ax.ln() + std::f64::consts::LN_2
    } else if ax > 0.5 {
        (ax + (ax * ax + 1.0).sqrt()).ln()
    } else {
        let x2 = ax * ax;
        (ax + x2 / (1.0 + (1.0 + x2).sqrt())).ln_1p()
    };
    y.copysign(x)
}

/// Multiplies the homogeneous polynomial held in `poly[..len]` (coefficient k of x^(d−k) y^k) by
/// `a x + b y` in place; returns the new length.
fn multiply_linear(poly: &mut [f64; 5], len: usize, a: f64, b: f64) -> usize {
    let mut out = [0.0; 5];
    for (k, p) in poly[..len].iter().enumerate() {
        out[k] += a * p;
        out[k + 1] += b * p;
    }
    *poly = out;
    len + 1
}

#[cfg(test)]
mod tests {
    use super::asinh;

    #[test]
    fn asinh_agrees_with_the_standard_librarys_within_four_ulps_from_tiny_to_huge_arguments() {
        let mut worst = 0.0f64;
        for k in -3000..=3000 {
            let x = 10f64.powf(k as f64 / 100.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
            let (ours, std) = (asinh(x), x.asinh());
            let ulps = (ours - std).abs() / (std.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
            worst = worst.max(ulps);
        }
        assert!(worst <= 4.0, "{worst} ulps");
        assert_eq!(asinh(0.0).to_bits(), 0.0f64.to_bits());
        assert!(asinh(-0.0).is_sign_negative());
        assert!(asinh(f64::NAN).is_nan());
        assert!(asinh(f64::INFINITY).is_infinite() && asinh(f64::INFINITY) > 0.0);
    }
}
