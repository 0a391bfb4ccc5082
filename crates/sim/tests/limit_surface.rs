//! The uniform-pressure limit surface (eqs. (5) and (8)) against known closed forms, an independent
//! quadrature, and its own invariants. Everything is normalised to mu N = 1.

use approx::assert_relative_eq;
use grasplab_sim::friction::{KAPPA_SERIES, Support};
use grasplab_sim::geometry::{Twist, Vec2, perp, rotation};
use grasplab_sim::shape::{Polygon, Shape};
use proptest::prelude::*;
use std::f64::consts::PI;

fn disc(r: f64) -> Support {
    Support::uniform(&Shape::disc(r).unwrap())
}

fn rectangle(a: f64, b: f64) -> Support {
    Support::uniform(&Shape::Polygon(Polygon::rectangle(a, b).unwrap()))
}

fn l_shape() -> (Polygon, Support) {
    let p = Polygon::new(
        [(0.0, 0.0), (0.02, 0.0), (0.02, 0.01), (0.01, 0.01), (0.01, 0.02), (0.0, 0.02)]
            .map(|(x, y)| Vec2::new(x, y))
            .to_vec(),
    )
    .unwrap();
    let s = Support::uniform(&Shape::Polygon(p.clone()));
    (p, s)
}

/// How far two evaluations of a polygon's closed form may differ at `kappa` (module docs of
/// `friction`): relative in D, and relative to `|∇D|` in the force and in the moment.
#[derive(Default)]
struct ClosedFormSpread {
    value: f64,
    force: f64,
    moment: f64,
}

fn closed_form_spread(kappa: f64) -> ClosedFormSpread {
    ClosedFormSpread {
        value: 2e-17 / kappa.powi(2) + 2e-15 / kappa + 5e-15,
        force: 2.5e-17 / kappa.powi(2) + 3e-15 / kappa + 5e-15,
        moment: 4e-19 / kappa.powi(3) + 1.5e-15 / kappa + 5e-15,
    }
}

/// The twist (at the centroid) of a unit-rate rotation about `centre` (relative to the centroid).
fn rotation_about(centre: Vec2, omega: f64) -> Twist {
    // v = −omega J c, so that the velocity vanishes at c (eq. (6)).
    let v = -perp(centre) * omega;
    Twist::new(v.x, v.y, omega)
}

#[test]
fn a_disc_spinning_about_its_centre_resists_with_moment_two_thirds_of_its_radius() {
    // Eq. (8) with uniform pressure: m = (1/(pi R²)) ∫ |P| dA = 2R/3.
    let r = 0.01;
    let d = disc(r).evaluate(Twist::new(0.0, 0.0, 1.0)).unwrap();
    assert_relative_eq!(d.gradient.z, 2.0 * r / 3.0, max_relative = 1e-14);
    assert!(d.gradient.xy().norm() < 1e-16);
}

#[test]
fn a_disc_rotating_about_a_point_on_its_rim_resists_with_force_eight_over_three_pi() {
    // Eq. (5): |f| = 8/(3 pi) for rotation about a rim point (the classical value, mu N = 1).
    let r = 0.01;
    for angle in [0.0_f64, 1.0, 2.5] {
        let rim = Vec2::new(angle.cos(), angle.sin()) * r;
        let d = disc(r).evaluate(rotation_about(rim, 0.7)).unwrap();
        assert_relative_eq!(d.gradient.xy().norm(), 8.0 / (3.0 * PI), max_relative = 1e-13);
    }
}

#[test]
fn the_disc_gradient_matches_fifty_digit_values_of_its_elliptic_integral_form() {
    // ∇D of a unit disc at q = (0.6, 0.8, kappa), from K(m) and E(m) evaluated to 50 digits (mpmath)
    // in the closed form of `friction::disc_integrals`: what the double-precision AGM should reproduce
    // to rounding: within 2e-14 of |∇D| near the rim (kappa = 1, where E = K − m (K − E)/m cancels
    // by ln(4 / sqrt(1 − m))), and towards the series switch the closed form's cancellation grows
    // like 5e-16 / kappa² (a sweep of 948 kappas found 3e-14 at 0.11 and 1.2e-10 just above 1e-3).
    let reference = [
        (0.1, [0.5992490595574275, 0.79899874607657, 0.025020892172477348]),
        (0.5, [0.580612506756151, 0.7741500090082013, 0.12780919828415108]),
        (0.9, [0.5305062059332993, 0.7073416079110658, 0.24579548460812028]),
        (0.999999, [0.5092960725394158, 0.6790614300525544, 0.28294169664312835]),
        (1.000001, [0.5092955632435979, 0.6790607509914638, 0.2829425454694915]),
        (1.5, [0.37632775019955966, 0.5017703335994129, 0.4643170242386349]),
        (3.0, [0.19718223319793773, 0.262909644263917, 0.6122870655667075]),
        (30.0, [0.019997221836285727, 0.026662962448380973, 0.6661112268697196]),
        (1000.0, [0.0005999999249999906, 0.0007999998999999875, 0.6666661666667604]),
        (-2.0, [0.2903062533780755, 0.38707500450410065, -0.5477483547722014]),
    ];
    for (kappa, g) in reference {
        let expected = Twist::new(g[0], g[1], g[2]);
        let q = Twist::new(0.6, 0.8, kappa);
        for got in [disc(1.0).evaluate(q).unwrap().gradient, disc(1.0).gradient_without(q, None).unwrap().gradient] {
            let error = (got - expected).norm() / expected.norm();
            assert!(error < 2e-14 + 5e-16 / (kappa * kappa), "kappa {kappa}: {got:?} vs {expected:?} ({error:e})");
        }
    }
}

#[test]
fn a_rectangle_spinning_about_its_centre_matches_the_closed_form_moment() {
    // m = [2d + (a²/b) ln((b + d)/a) + (b²/a) ln((a + d)/b)] / 12, d = sqrt(a² + b²).
    for (a, b) in [(0.06, 0.02), (1.0, 1.0), (0.01, 0.3)] {
        let d = f64::hypot(a, b);
        let expected = (2.0 * d + (a * a / b) * ((b + d) / a).ln() + (b * b / a) * ((a + d) / b).ln()) / 12.0;
        let got = rectangle(a, b).evaluate(Twist::new(0.0, 0.0, -2.0)).unwrap();
        assert_relative_eq!(got.gradient.z, -expected, max_relative = 1e-13);
        assert!(got.gradient.xy().norm() < 1e-15);
    }
}

#[test]
fn pure_translation_gives_unit_force_and_no_moment_about_the_centroid() {
    let (_, l) = l_shape();
    for support in [disc(0.01), rectangle(0.06, 0.02), l] {
        for angle in [0.0_f64, 0.4, 2.0, -2.9] {
            let v = Vec2::new(angle.cos(), angle.sin()) * 3e-3;
            let d = support.evaluate(Twist::new(v.x, v.y, 0.0)).unwrap();
            assert_relative_eq!(d.value, v.norm(), max_relative = 1e-15);
            assert_relative_eq!(d.gradient.xy(), v.normalize(), epsilon = 1e-15);
            assert!(d.gradient.z.abs() < 1e-18, "moment {}", d.gradient.z);
        }
    }
}

/// `(D, ∇D)` of a rectangular-cell decomposition of `polygon` by tensor Gauss–Legendre quadrature:
/// an independent evaluation of eqs. (5), (6) and (8) straight from their integrands.
fn quadrature(polygon: &Polygon, q: Twist, cells: usize) -> (f64, Twist) {
    const X: [f64; 4] =
        [-0.861_136_311_594_052_6, -0.339_981_043_584_856_3, 0.339_981_043_584_856_3, 0.861_136_311_594_052_6];
    const W: [f64; 4] =
        [0.347_854_845_137_453_9, 0.652_145_154_862_546_1, 0.652_145_154_862_546_1, 0.347_854_845_137_453_9];
    let c = polygon.centroid();
    let (lo, hi) =
        polygon.vertices().iter().fold((Vec2::repeat(1e9), Vec2::repeat(-1e9)), |(a, b), v| (a.inf(v), b.sup(v)));
    let (dx, dy) = ((hi.x - lo.x) / cells as f64, (hi.y - lo.y) / cells as f64);
    let (mut d, mut g) = (0.0, Twist::zeros());
    for i in 0..cells {
        for k in 0..cells {
            let centre = Vec2::new(lo.x + (i as f64 + 0.5) * dx, lo.y + (k as f64 + 0.5) * dy);
            if !polygon.contains(centre) {
                continue; // the test polygons are unions of whole cells
            }
            for (xi, wi) in X.iter().zip(W) {
                for (yk, wk) in X.iter().zip(W) {
                    let p = centre + Vec2::new(xi * dx / 2.0, yk * dy / 2.0) - c;
                    let vp = Vec2::new(q.x, q.y) + perp(p) * q.z;
                    let w = wi * wk * dx * dy / 4.0 / polygon.area();
                    let speed = vp.norm();
                    d += w * speed;
                    let u = vp / speed;
                    g += Twist::new(u.x, u.y, perp(p).dot(&u)) * w;
                }
            }
        }
    }
    (d, g)
}

#[test]
fn the_closed_form_friction_wrench_agrees_with_direct_quadrature_of_eqs_5_and_8() {
    // The quadrature's own error, measured by halving its cells, is below 2e-7 for these twists (the
    // centres of rotation sit on cell boundaries, where the integrand's kink costs no accuracy).
    let rect = Polygon::rectangle(0.06, 0.02).unwrap();
    let (l, l_support) = l_shape();
    let cases = [
        (&rect, rectangle(0.06, 0.02), rotation_about(Vec2::new(0.01, 0.005), 1.3)),
        (&rect, rectangle(0.06, 0.02), rotation_about(Vec2::new(0.05, -0.02), -0.4)),
        (&rect, rectangle(0.06, 0.02), rotation_about(Vec2::new(-0.03, 0.0), 2.0)),
        (&l, l_support, rotation_about(Vec2::new(0.0025, -0.0025) - Vec2::new(0.0, 0.0), 0.9)),
    ];
    for (polygon, support, q) in cases {
        let (dq, gq) = quadrature(polygon, q, 240);
        let (dq2, gq2) = quadrature(polygon, q, 480);
        let quad_error = ((dq - dq2).abs() / dq2).max((gq - gq2).norm() / gq2.norm());
        assert!(quad_error < 2e-7, "quadrature error {quad_error:e}");
        let exact = support.evaluate(q).unwrap();
        assert_relative_eq!(exact.value, dq2, max_relative = 1e-6);
        assert!((exact.gradient - gq2).norm() <= 1e-6 * gq2.norm(), "{:?} vs {:?}", exact.gradient, gq2);
    }
}

#[test]
fn the_disc_closed_form_agrees_with_a_fine_regular_polygon() {
    // A regular 256-gon's limit surface differs from the disc's by O(1/n²) ≈ 1e-4 (its area deficit).
    let r = 0.01;
    let n = 256;
    let gon = Polygon::new(
        (0..n)
            .map(|k| Vec2::new(r * (2.0 * PI * k as f64 / n as f64).cos(), r * (2.0 * PI * k as f64 / n as f64).sin()))
            .collect(),
    )
    .unwrap();
    let gon = Support::uniform(&Shape::Polygon(gon));
    for centre in
        [Vec2::new(0.0, 0.0), Vec2::new(0.004, 0.0), Vec2::new(0.0, 0.01), Vec2::new(-0.02, 0.013), Vec2::new(0.5, 0.0)]
    {
        let q = rotation_about(centre, 1.0);
        let (a, b) = (disc(r).evaluate(q).unwrap(), gon.evaluate(q).unwrap());
        assert_relative_eq!(a.value, b.value, max_relative = 2e-4);
        assert!((a.gradient - b.gradient).norm() <= 2e-4 * a.gradient.norm());
    }
}

#[test]
fn the_near_translation_series_and_the_closed_form_agree_at_their_switch() {
    // Below kappa = |omega| r / |v| = KAPPA_SERIES the series is used; on both sides of the switch the
    // two regimes must describe the same smooth function (truncation ~ kappa^5, the closed form's
    // rounding ~ 1e-17 / kappa² in D: both near 1e-12 there, module docs of `friction`).
    let (_, l) = l_shape();
    for support in [rectangle(0.06, 0.02), disc(0.01), l] {
        let r = support.radius();
        for angle in [0.3_f64, 1.7, -2.2] {
            let v = Vec2::new(angle.cos(), angle.sin()) * 2e-3;
            let omega = KAPPA_SERIES * v.norm() / r;
            let below = support.evaluate(Twist::new(v.x, v.y, omega * (1.0 - 1e-9))).unwrap();
            let above = support.evaluate(Twist::new(v.x, v.y, omega * (1.0 + 1e-9))).unwrap();
            // The L parts by 8e-13 in D and 1.7e-12 in the gradient, the rectangle and the disc by 2e-13.
            assert_relative_eq!(below.value, above.value, max_relative = 5e-12);
            assert!((below.gradient - above.gradient).norm() < 5e-12, "{:?} vs {:?}", below.gradient, above.gradient);
        }
    }
}

#[test]
fn the_gradient_and_hessian_match_finite_differences() {
    let (_, l) = l_shape();
    for support in [rectangle(0.06, 0.02), l, disc(0.01)] {
        for q in [Twist::new(1e-3, 5e-4, 0.02), Twist::new(-2e-3, 1e-3, -0.3), Twist::new(0.0, 1e-4, 0.5)] {
            let d = support.evaluate(q).unwrap();
            let h = 1e-6 * q.norm();
            for j in 0..3 {
                let mut dq = Twist::zeros();
                dq[j] = h;
                let fd = (support.dissipation(q + dq) - support.dissipation(q - dq)) / (2.0 * h);
                assert!(
                    (d.gradient[j] - fd).abs() < 1e-8 * d.gradient.norm().max(1.0) * 10.0,
                    "grad {j}: {} vs {fd}",
                    d.gradient[j]
                );
                let fdg = (support.evaluate(q + dq).unwrap().gradient - support.evaluate(q - dq).unwrap().gradient)
                    / (2.0 * h);
                assert!((d.hessian.column(j) - fdg).norm() < 1e-6 * d.hessian.norm(), "hessian {j}");
            }
        }
    }
}

#[test]
fn the_polygon_closed_form_rounds_within_its_stated_bound_as_the_centre_of_rotation_recedes() {
    // A twist and the same twist scaled, and seen from a turned frame, are the same function: how far
    // their evaluations part is the closed form's rounding. Its stated bound grows as 1 / kappa²; just
    // above the switch the worst case comes within 2.5 of it in D and the force and within 4 in the
    // moment, so the bound is neither broken nor loose.
    let (_, l) = l_shape();
    let supports = [rectangle(0.06, 0.02), l];
    for kappa in [KAPPA_SERIES * 1.0001, 7e-3, 1e-2, 2e-2, 3e-2, 0.1, 0.5] {
        let bound = closed_form_spread(kappa);
        let mut worst = ClosedFormSpread::default();
        for support in &supports {
            let r = support.radius();
            for direction in 0..3600 {
                let a = (direction as f64 * 0.1).to_radians();
                for sense in [1.0, -1.0] {
                    let v = Vec2::new(a.cos(), a.sin()) * 6e-3;
                    let q = Twist::new(v.x, v.y, sense * kappa * v.norm() / r);
                    let d = support.evaluate(q).unwrap();
                    let scale = |g: Twist| g / d.gradient.norm();
                    for (i, s) in [0.0137, 3.71].into_iter().enumerate() {
                        let ds = support.evaluate(q * s).unwrap();
                        let yaw = [-2.5, 1.2][i];
                        let v_world = rotation(yaw) * v;
                        let dw = support.evaluate_world(yaw, Twist::new(v_world.x, v_world.y, q.z)).unwrap();
                        let g_world = rotation(yaw) * d.gradient.xy();
                        let turned = Twist::new(g_world.x, g_world.y, d.gradient.z);
                        for (value, gradient) in
                            [(ds.value / s, ds.gradient - d.gradient), (dw.value, dw.gradient - turned)]
                        {
                            let gradient = scale(gradient);
                            worst.value = worst.value.max((value - d.value).abs() / d.value);
                            worst.force = worst.force.max(gradient.xy().norm());
                            worst.moment = worst.moment.max(gradient.z.abs());
                        }
                    }
                }
            }
        }
        assert!(worst.value <= bound.value, "D at kappa {kappa}: {} > {}", worst.value, bound.value);
        assert!(worst.force <= bound.force, "force at kappa {kappa}: {} > {}", worst.force, bound.force);
        assert!(worst.moment <= bound.moment, "moment at kappa {kappa}: {} > {}", worst.moment, bound.moment);
        if kappa < 1.001 * KAPPA_SERIES {
            assert!(worst.value > bound.value / 2.5, "D at kappa {kappa}: {} << {}", worst.value, bound.value);
            assert!(worst.force > bound.force / 2.5, "force at kappa {kappa}: {} << {}", worst.force, bound.force);
            assert!(worst.moment > bound.moment / 4.0, "moment at kappa {kappa}: {} << {}", worst.moment, bound.moment);
        }
    }
}

proptest! {
    #[test]
    fn dissipation_is_positively_homogeneous_and_yaw_invariant(
        vx in -1e-2..1e-2f64, vy in -1e-2..1e-2f64, w in -1.0..1.0f64, scale in 0.01..100.0f64, yaw in -PI..PI,
    ) {
        prop_assume!(vx.abs() + vy.abs() + w.abs() > 1e-6);
        let (_, l) = l_shape();
        for support in [rectangle(0.06, 0.02), disc(0.01), l] {
            let q = Twist::new(vx, vy, w);
            let d = support.evaluate(q).unwrap();
            let ds = support.evaluate(q * scale).unwrap();
            let kappa = w.abs() * support.radius() / vx.hypot(vy);
            // A polygon's closed form parts from itself by its stated rounding, which grows as the
            // centre of rotation recedes (module docs of `friction`); elsewhere by a few ulps.
            let closed_form = matches!(support, Support::Polygon(_)) && kappa >= KAPPA_SERIES;
            let spread = if closed_form {
                closed_form_spread(kappa)
            } else {
                ClosedFormSpread::default()
            };
            // D(s q) = s D(q); ∇D(s q) = ∇D(q); ∇²D(q) q = 0.
            prop_assert!((ds.value - scale * d.value).abs() <= 1e-12f64.max(spread.value) * scale * d.value);
            let homogeneity = 1e-10f64.max(spread.force + spread.moment);
            prop_assert!((ds.gradient - d.gradient).norm() <= homogeneity * d.gradient.norm());
            // The polygon Hessian is closed-form outside the near-translation series (where it is only
            // steered to O(kappa)); the disc's is by differences of its exact gradient.
            if closed_form {
                prop_assert!((d.hessian * q).norm() <= 1e-9 * d.hessian.norm() * q.norm());
            }
            // Euler: q · ∇D(q) = D(q) (power of the friction wrench).
            prop_assert!((q.dot(&d.gradient) - d.value).abs() <= 1e-12 * d.value.max(1e-12));
            // Yaw invariance: rotating the body rotates the world twist and wrench with it.
            let v_world = rotation(yaw) * Vec2::new(vx, vy);
            let dw = support.evaluate_world(yaw, Twist::new(v_world.x, v_world.y, w)).unwrap();
            prop_assert!((dw.value - d.value).abs() <= 1e-12f64.max(spread.value) * d.value, "{} vs {}", dw.value, d.value);
            let g_world = rotation(yaw) * d.gradient.xy();
            prop_assert!((dw.gradient.xy() - g_world).norm() <= 1e-12f64.max(spread.force) * d.gradient.norm());
            // The moment cancels once more than the force (`I0 + I1 · c`), hence its wider tolerance.
            prop_assert!((dw.gradient.z - d.gradient.z).abs() <= 1e-11f64.max(spread.moment) * d.gradient.norm());
        }
    }
}
