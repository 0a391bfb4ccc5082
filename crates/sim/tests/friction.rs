//! Frictional fingertips and point supports (the paper's future work, section VI; Fig. 14(b)): the
//! motion cone, wedging, the centre of friction of a part on feet, pivots, the power balance, rate
//! independence, an independent check of every solution by quadrature, and convergence as dt -> 0.

use approx::assert_relative_eq;
use grasplab_sim::friction::Support;
use grasplab_sim::frictional::{
    Blocked, ContactMode, FingerContact, FrictionalSolution, FrictionalSolver, WedgeCertificate,
};
use grasplab_sim::geometry::{Pose, Twist, Vec2, cross, perp};
use grasplab_sim::grasp::{FingerFriction, Object, Outcome, Scenario, simulate};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::pushing::{Constraint, Solver};
use grasplab_sim::shape::{Polygon, Shape};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_4;

/// A contact at boundary `point` with inward normal `normal` (world frame), the fingertip surface
/// moving at `surface`; moments about the centre of friction `cof`.
fn contact(id: usize, point: Vec2, normal: Vec2, surface: Vec2, cof: Vec2, mu: f64) -> FingerContact {
    let t = perp(normal);
    let arm = point - cof;
    FingerContact {
        id,
        normal: Twist::new(normal.x, normal.y, cross(arm, normal)),
        tangent: Twist::new(t.x, t.y, cross(arm, t)),
        normal_speed: normal.dot(&surface),
        tangent_speed: t.dot(&surface),
        mu,
    }
}

fn square() -> Shape {
    Shape::Polygon(Polygon::rectangle(0.02, 0.02).unwrap())
}

/// The velocity of the body point at `arm` (from the reference point) under twist `q`.
fn point_velocity(q: Twist, arm: Vec2) -> Vec2 {
    q.xy() + perp(arm) * q.z
}

/// `argmin D(q) s.t. w · q = 1` by a shrinking grid search on the plane (no derivatives, no Newton):
/// the twist whose friction wrench is parallel to `w` (the limit surface's normal at `w`).
fn normal_at_wrench_by_grid_search(support: &Support, w: Twist, length: f64) -> Twist {
    // Scaled coordinates [v, omega L] keep the plane's directions comparable.
    let ws = Twist::new(w.x, w.y, w.z / length);
    let q0 = ws / ws.norm_squared();
    let pick = if ws.x.abs() < 0.6 * ws.norm() { Twist::x() } else { Twist::y() };
    let z1 = ws.cross(&pick).normalize();
    let z2 = ws.normalize().cross(&z1);
    let d = |a: f64, b: f64| {
        let q = q0 + z1 * a + z2 * b;
        support.dissipation(Twist::new(q.x, q.y, q.z / length))
    };
    let (mut a, mut b, mut span) = (0.0, 0.0, 4.0 * q0.norm());
    for _ in 0..60 {
        let mut best = (d(a, b), a, b);
        for i in -4..=4 {
            for j in -4..=4 {
                let (x, y) = (a + span * i as f64 / 4.0, b + span * j as f64 / 4.0);
                let v = d(x, y);
                if v < best.0 {
                    best = (v, x, y);
                }
            }
        }
        (a, b) = (best.1, best.2);
        span *= 0.5;
    }
    let q = q0 + z1 * a + z2 * b;
    Twist::new(q.x, q.y, q.z / length)
}

#[test]
fn one_finger_pushing_a_square_sticks_inside_the_motion_cone_and_slides_outside_it() {
    // Mason (1986), Lynch and Mason (1996): a pushing contact sticks exactly when the pusher's velocity
    // lies in the motion cone, the contact-point velocities of the twists whose friction wrenches are
    // the friction cone's edges. The edges are found here by derivative-free search, independently of
    // the solver.
    let shape = square();
    let support = Support::uniform(&shape);
    let mu = 0.4;
    let point = Vec2::new(0.004, -0.01);
    let n = Vec2::new(0.0, 1.0);
    let t = perp(n);
    for edge in [1.0, -1.0] {
        let f = n + t * (edge * mu);
        let w = Twist::new(f.x, f.y, cross(point, f));
        let q = normal_at_wrench_by_grid_search(&support, w, 0.01 * 2f64.sqrt());
        let v = point_velocity(q, point);
        let edge_angle = cross(n, v).atan2(n.dot(&v));
        for (delta, inside) in [(-0.03, true), (0.03, false)] {
            let angle = edge_angle + edge * delta;
            let pusher = (n * angle.cos() + t * angle.sin()) * 1e-3;
            let c = contact(0, point, n, pusher, Vec2::zeros(), mu);
            let s = FrictionalSolver::new().solve(&[c], &support, 0.0).unwrap();
            let expected = if inside {
                ContactMode::Sticking
            } else if edge > 0.0 {
                // Past the +t edge the pusher outruns the object along +t: the object slips along −t.
                ContactMode::SlidingNegative
            } else {
                ContactMode::SlidingPositive
            };
            assert_eq!(s.modes[0], expected, "edge {edge}, angle {angle} (cone edge {edge_angle})");
            if inside {
                // Sticking: the contact point moves with the pusher.
                assert_relative_eq!(point_velocity(s.twist, point), pusher, epsilon = 1e-12);
            }
        }
    }
}

/// Two fingers approaching each other horizontally, touching a disc of radius 10 mm above its centre
/// with normals at `beta` below the horizontal.
fn disc_squeeze(beta: f64, mu: f64) -> Result<FrictionalSolution, Blocked> {
    let r = 0.01;
    let disc = Shape::disc(r).unwrap();
    let na = Vec2::new(beta.cos(), -beta.sin());
    let nb = Vec2::new(-beta.cos(), -beta.sin());
    let speed = 1e-3;
    let a = contact(0, -na * r, na, Vec2::new(speed, 0.0), Vec2::zeros(), mu);
    let b = contact(1, -nb * r, nb, Vec2::new(-speed, 0.0), Vec2::zeros(), mu);
    FrictionalSolver::new().solve(&[a, b], &Support::uniform(&disc), 0.0)
}

#[test]
fn two_fingers_squeezing_a_disc_wedge_it_within_the_self_locking_angle_and_squeeze_it_out_beyond() {
    // The segment between the contacts lies inside both friction cones exactly when the normals are
    // within atan(mu_c) of it: then no sliding mode can balance and the disc is wedged; beyond that
    // angle it is squeezed out, both contacts sliding.
    for mu in [0.2, 0.5] {
        let locking = f64::atan(mu);
        // Proved by a certificate. Closer to the self-locking angle, and at larger mu_c, the
        // certificate's sufficient conditions can fail where the margin of every mode shrinks: at
        // mu_c = 0.5, 0.05 rad inside it the wedge is not proved, and the solve says so.
        let inside = if mu < 0.3 { 0.05 } else { 0.2 };
        assert_eq!(disc_squeeze(locking - inside, mu).unwrap_err(), Blocked::Wedged, "mu {mu}");
        if mu > 0.3 {
            assert_eq!(disc_squeeze(locking - 0.05, mu).unwrap_err(), Blocked::Unproved, "mu {mu}");
        }
        let out = disc_squeeze(locking + 0.05, mu).unwrap();
        assert!(out.twist.y < 0.0, "squeezed downwards: {:?}", out.twist);
        assert!(
            out.modes[..2].iter().all(|m| matches!(m, ContactMode::SlidingPositive | ContactMode::SlidingNegative))
        );
    }
    // Frictionless fingers squeeze the disc out at any angle.
    assert!(disc_squeeze(0.05, 0.0).unwrap().twist.y < 0.0);
}

#[test]
fn a_true_wedge_survives_the_confirming_enumeration_and_is_certified_and_a_squeeze_is_not_a_wedge() {
    // Normals 0.05 rad inside the self-locking angle of mu_c = 0.3: every mode fails by a margin, so
    // the confirming enumeration with its looser tolerances finds none either, and a certificate
    // proves it.
    let r = 0.01;
    let disc = Shape::disc(r).unwrap();
    let (mu, beta) = (0.3, f64::atan(0.3) - 0.05);
    let na = Vec2::new(beta.cos(), -beta.sin());
    let nb = Vec2::new(-beta.cos(), -beta.sin());
    let a = contact(0, -na * r, na, Vec2::new(1e-3, 0.0), Vec2::zeros(), mu);
    let b = contact(1, -nb * r, nb, Vec2::new(-1e-3, 0.0), Vec2::zeros(), mu);
    let mut solver = FrictionalSolver::new();
    assert_eq!(solver.solve(&[a, b], &Support::uniform(&disc), 0.0).unwrap_err(), Blocked::Wedged);
    assert_eq!((solver.confirmations, solver.unconfirmed, solver.certified, solver.unproved), (1, 0, 1, 0));
    // Antipodal fingers closing: no motion even without friction, so no wedge is claimed or checked.
    let c = contact(0, Vec2::new(-r, 0.0), Vec2::x(), Vec2::new(1e-3, 0.0), Vec2::zeros(), mu);
    let d = contact(1, Vec2::new(r, 0.0), -Vec2::x(), Vec2::new(-1e-3, 0.0), Vec2::zeros(), mu);
    let mut solver = FrictionalSolver::new();
    assert_eq!(solver.solve(&[c, d], &Support::uniform(&disc), 0.0).unwrap_err(), Blocked::Squeezed);
    assert_eq!(solver.confirmations, 0);
}

#[test]
fn a_disc_on_off_centre_feet_turns_under_a_push_through_its_centre_as_the_centre_of_friction_predicts() {
    // With the centre of friction off the centroid, a normal through the disc's centre has a moment
    // about it: the disc turns counter-clockwise when the push passes below the centre of friction
    // (Mason's voting rule, with the feet's weighted mean as the centre of friction).
    let r = 0.01;
    let disc = Shape::disc(r).unwrap();
    for (offset, sense) in [(0.004, 1.0), (-0.004, -1.0)] {
        let feet = [(Vec2::new(-0.006, offset), 1.0), (Vec2::new(0.006, offset), 1.0), (Vec2::new(0.0, offset), 2.0)];
        let support = Support::points(&disc, &feet).unwrap();
        assert_relative_eq!(support.centre_of_friction(), Vec2::new(0.0, offset), epsilon = 1e-15);
        let cof = support.centre_of_friction();
        let n = Vec2::new(1.0, 0.0);
        let c = contact(0, Vec2::new(-r, 0.0), n, Vec2::new(1e-3, 0.0), cof, 0.0);
        let s = FrictionalSolver::new().solve(&[c], &support, 0.0).unwrap();
        assert!(s.twist.z * sense > 0.0, "offset {offset}: omega {}", s.twist.z);
    }
    // A uniform disc pushed the same way only translates.
    let c = contact(0, Vec2::new(-r, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1e-3, 0.0), Vec2::zeros(), 0.3);
    let s = FrictionalSolver::new().solve(&[c], &Support::uniform(&disc), 0.0).unwrap();
    assert!(s.twist.z.abs() < 1e-12, "{:?}", s.twist);
}

#[test]
fn a_part_pushed_beyond_its_light_foot_pivots_about_its_heavy_one() {
    // Feet of weights 0.9 and 0.1 (mu N) at x = ∓10 mm; a push along y at x = 15 mm. Turning about the
    // heavy foot needs the light foot's friction moment about it: F × 25 mm = 0.1 × 20 mm, F = 0.08,
    // and the heavy foot then holds 0.02 of its 0.9: it stands still (a pivot, the kink of D).
    let shape = Shape::Polygon(Polygon::rectangle(0.04, 0.01).unwrap());
    let support = Support::points(&shape, &[(Vec2::new(-0.01, 0.0), 0.9), (Vec2::new(0.01, 0.0), 0.1)]).unwrap();
    let cof = support.centre_of_friction();
    let c = contact(0, Vec2::new(0.015, -0.005), Vec2::new(0.0, 1.0), Vec2::new(0.0, 1e-3), cof, 0.0);
    let s = FrictionalSolver::new().solve(&[c], &support, 0.0).unwrap();
    assert_eq!(s.pivot, Some(0));
    assert_relative_eq!(point_velocity(s.twist, Vec2::new(-0.01, 0.0) - cof), Vec2::zeros(), epsilon = 1e-15);
    assert_relative_eq!(s.normal_forces[0], 0.08, max_relative = 1e-9);
    assert!(s.twist.z > 0.0);
}

#[test]
fn frictionless_contacts_give_the_frictionless_solvers_answer() {
    // mu_c = 0: the mode enumeration and the convex programme of `pushing` are different algorithms
    // for the same problem; on the rectangle they agree.
    let shape = Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap());
    let support = Support::uniform(&shape);
    let configs = [
        vec![(Vec2::new(0.01, -0.01), Vec2::new(0.0, 1.0), Vec2::new(0.0005, 0.001))],
        vec![
            (Vec2::new(-0.02, -0.01), Vec2::new(0.0, 1.0), Vec2::new(0.0, 0.001)),
            (Vec2::new(0.03, 0.005), Vec2::new(-1.0, 0.0), Vec2::new(-0.001, 0.0)),
        ],
    ];
    for cfg in configs {
        let contacts: Vec<FingerContact> =
            cfg.iter().enumerate().map(|(i, &(p, n, v))| contact(i, p, n, v, Vec2::zeros(), 0.0)).collect();
        let constraints: Vec<Constraint> = contacts.iter().map(FingerContact::constraint).collect();
        let reference = Solver::new().solve(&constraints, &support, 0.0).unwrap();
        let s = FrictionalSolver::new().solve(&contacts, &support, 0.0).unwrap();
        assert_relative_eq!(s.twist, reference.twist, epsilon = 1e-12, max_relative = 1e-9);
        for i in 0..contacts.len() {
            assert_relative_eq!(s.normal_forces[i], reference.forces[i], epsilon = 1e-9);
        }
    }
}

/// The floor's friction wrench `−[f_S; m_S]` of eqs. (5) and (8) by midpoint quadrature on an
/// `cells × cells` grid over the rectangle `2a × 2b` (uniform pressure, `mu N = 1`), about its centre.
fn floor_wrench_by_quadrature(a: f64, b: f64, q: Twist, cells: usize) -> Twist {
    let mut w = Twist::zeros();
    let da = 1.0 / (cells * cells) as f64;
    for i in 0..cells {
        for j in 0..cells {
            let p = Vec2::new(
                -a + 2.0 * a * (i as f64 + 0.5) / cells as f64,
                -b + 2.0 * b * (j as f64 + 0.5) / cells as f64,
            );
            let v = point_velocity(q, p);
            let n = v.norm();
            if n > 0.0 {
                let u = v / n;
                w += Twist::new(u.x, u.y, cross(p, u)) * da;
            }
        }
    }
    w
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn frictional_solutions_balance_by_quadrature_keep_coulombs_law_and_the_power_balance(
        s1 in 0.0..4.0f64, s2 in 0.0..4.0f64, a1 in -0.6..0.6f64, a2 in -0.6..0.6f64,
        mu1 in 0.0..0.8f64, mu2 in 0.0..0.8f64, two in proptest::bool::ANY, scale in 0.1..10.0f64,
    ) {
        // One or two fingers touching the 60 × 20 mm rectangle at boundary parameters s1, s2 (in
        // [0, 4), one unit per edge), pushing at angles a1, a2 from their normals.
        let (ha, hb) = (0.03, 0.01);
        let on_boundary = |s: f64| -> (Vec2, Vec2) {
            let f = s.fract();
            match s.floor() as usize % 4 {
                0 => (Vec2::new(-ha + 2.0 * ha * f, -hb), Vec2::new(0.0, 1.0)),
                1 => (Vec2::new(ha, -hb + 2.0 * hb * f), Vec2::new(-1.0, 0.0)),
                2 => (Vec2::new(ha - 2.0 * ha * f, hb), Vec2::new(0.0, -1.0)),
                _ => (Vec2::new(-ha, hb - 2.0 * hb * f), Vec2::new(1.0, 0.0)),
            }
        };
        let mut contacts = Vec::new();
        for (i, (s, angle, mu)) in [(s1, a1, mu1), (s2, a2, mu2)].into_iter().enumerate().take(if two { 2 } else { 1 }) {
            let (p, n) = on_boundary(s);
            let v = (n * angle.cos() + perp(n) * angle.sin()) * (1e-3 * scale);
            contacts.push(contact(i, p, n, v, Vec2::zeros(), mu));
        }
        let shape = Shape::Polygon(Polygon::rectangle(2.0 * ha, 2.0 * hb).unwrap());
        let support = Support::uniform(&shape);
        // A pair of fingers may wedge the rectangle: nothing to check then.
        let Ok(sol) = FrictionalSolver::new().solve(&contacts, &support, 0.0) else { return Ok(()) };
        // Equilibrium, eq. (3), with the floor's wrench integrated independently of the closed form.
        let floor = floor_wrench_by_quadrature(ha, hb, sol.twist, 400);
        let mut applied = Twist::zeros();
        let mut hand_power = 0.0;
        for (i, c) in contacts.iter().enumerate() {
            let (fnorm, ft) = (sol.normal_forces[i], sol.tangent_forces[i]);
            applied += c.normal * fnorm + c.tangent * ft;
            hand_power += fnorm * c.normal_speed + ft * c.tangent_speed;
            // Coulomb: inside the cone; on its edge, opposing the slip, when sliding.
            prop_assert!(fnorm >= 0.0 && ft.abs() <= c.mu * fnorm + 1e-9);
            let slip = c.tangent.dot(&sol.twist) - c.tangent_speed;
            let gap_rate = c.normal.dot(&sol.twist) - c.normal_speed;
            match sol.modes[i] {
                ContactMode::Sticking => prop_assert!(slip.abs() <= 1e-9 * 1e-3 * scale && gap_rate.abs() <= 1e-9 * 1e-3 * scale),
                ContactMode::Separating => prop_assert!(fnorm == 0.0 && gap_rate >= -1e-12 * scale),
                _ => {
                    prop_assert!(gap_rate.abs() <= 1e-9 * 1e-3 * scale);
                    prop_assert!(ft * slip <= 1e-15 * scale);
                }
            }
        }
        let l = 0.0316;
        let residual = applied - floor;
        prop_assert!(residual.xy().norm() < 2e-3 && residual.z.abs() < 2e-3 * l, "{residual:?}");
        // The hand's power goes into the floor and into sliding at the fingertips.
        prop_assert!((hand_power - sol.floor_dissipation - sol.contact_dissipation).abs() <= 1e-9 * hand_power.abs().max(1e-6 * scale));
        // Rate independence: every speed scaled by 3 scales the twist by 3 and keeps the forces.
        let faster: Vec<FingerContact> = contacts
            .iter()
            .map(|c| FingerContact { normal_speed: 3.0 * c.normal_speed, tangent_speed: 3.0 * c.tangent_speed, ..*c })
            .collect();
        let fast = FrictionalSolver::new().solve(&faster, &support, 0.0).unwrap();
        // Compared in the solver's scaled norm |v| + |omega| L: a near-translation's small omega is only
        // determined to the gradient's rounding (~1e-13) over D's weak curvature in it.
        let scaled = |q: Twist| q.xy().norm() + q.z.abs() * l;
        prop_assert!(scaled(fast.twist - sol.twist * 3.0) <= 1e-9 * scaled(sol.twist) * 3.0, "{:?} vs {:?}", fast.twist, sol.twist * 3.0);
        prop_assert!((fast.normal_forces[0] - sol.normal_forces[0]).abs() <= 1e-9 * sol.normal_forces[0].max(1.0));
    }
}

/// Fig. 4's grasp (r_O = 10 mm, r_F = 5 mm, a chuck of three fingers) with fingertip friction `mu`.
fn fig4(mu: f64, l_dot: f64, theta_dot: f64) -> Scenario {
    let chuck = Chuck::new(3, 0.03, l_dot, theta_dot, 0.015).unwrap();
    let mut s = Scenario::new(
        Object::new(Shape::disc(0.01).unwrap()),
        0.005,
        Motion::Chuck(chuck),
        Pose::new(0.009, 0.01, 0.0),
    )
    .unwrap();
    s.finger_friction = FingerFriction::uniform(mu);
    s
}

#[test]
fn a_frictional_grasp_is_rate_independent() {
    // Quasi-static motion: doubling every hand speed (l_dot and theta_dot, hence the fingertip
    // surfaces' spin too) traces the same path in half the time.
    for mu in [0.1, 0.3] {
        let slow = simulate(&fig4(mu, -1.875e-3, FRAC_PI_4));
        let fast = simulate(&fig4(mu, -3.75e-3, 2.0 * FRAC_PI_4));
        assert_eq!(slow.outcome, fast.outcome, "mu {mu}");
        assert_relative_eq!(fast.time, slow.time / 2.0, max_relative = 1e-6);
        assert_relative_eq!(fast.final_pose.translation(), slow.final_pose.translation(), epsilon = 1e-7);
    }
}

#[test]
fn fingertip_friction_turns_the_disc_and_wedges_it_between_two_fingers_on_fig4() {
    // Frictionless fingertips never turn a uniform disc (section III-C); friction at the rim does.
    // At mu_c = 0.3 the chuck pinches the disc between two fingers whose normals lie within
    // atan(0.3) = 16.7° of the segment joining the contacts, before the planned grasp: a jam, proved
    // a wedge by a certificate.
    let grasp = simulate(&fig4(0.1, -1.875e-3, FRAC_PI_4));
    assert_eq!(grasp.outcome, Outcome::Grasped);
    assert!(grasp.final_pose.theta.abs() > 0.1, "{:?}", grasp.final_pose);
    let jam = simulate(&fig4(0.3, -1.875e-3, FRAC_PI_4));
    assert_eq!(jam.outcome, Outcome::Jammed);
    assert!(jam.wedged && !jam.unproved_wedge);
    assert!(jam.time < 8.0 && jam.final_pose.translation().norm() > 1e-3);
}

/// Table I (a) with fingertip friction: cells where a state on the boundary between modes failed the
/// strict enumeration and was taken for a wedge (at mu_c = 0.2 from (4, ±12.5) mm the outcome
/// even flipped with dt: jammed at 1e-3, 5e-4 and 1.25e-4 s, grasped at 2.5e-4 s). The confirming
/// enumeration solves those states, and every dt grasps.
#[test]
fn table1_a_cells_that_reach_a_boundary_between_modes_are_grasped_at_every_time_step() {
    for (mu, x, y) in [(0.2, 0.004, 0.0125), (0.2, 0.004, -0.0125), (0.5, -0.0115, 0.0005), (0.5, -0.0115, -0.0005)] {
        for dt in [1e-3, 5e-4, 2.5e-4] {
            let mut s = fig4(mu, -1.875e-3, 0.0).with_initial_pose(Pose::new(x, y, 0.0));
            s.dt = dt;
            let r = simulate(&s);
            assert_eq!(r.outcome, Outcome::Grasped, "mu {mu} from ({x}, {y}) at dt {dt}: {r:?}");
            assert!(!r.wedged);
        }
    }
}

#[test]
fn frictional_results_converge_as_the_time_step_goes_to_zero() {
    // The jam's time and pose settle as dt shrinks: successive differences fall with dt.
    let runs: Vec<_> = [4e-3, 1e-3, 2.5e-4]
        .iter()
        .map(|&dt| {
            let mut s = fig4(0.3, -1.875e-3, FRAC_PI_4);
            s.dt = dt;
            simulate(&s)
        })
        .collect();
    assert!(runs.iter().all(|r| r.outcome == Outcome::Jammed));
    let d1 = (runs[0].final_pose.translation() - runs[1].final_pose.translation()).norm();
    let d2 = (runs[1].final_pose.translation() - runs[2].final_pose.translation()).norm();
    assert!(d2 <= d1.max(1e-9) && d2 < 1e-6, "differences {d1:e}, {d2:e}");
    assert!((runs[1].time - runs[2].time).abs() < 1e-4, "{} vs {}", runs[1].time, runs[2].time);
}

/// A support for the planted-solution property: a uniform disc of radius 10 mm, a uniform 60 × 20 mm
/// rectangle, or a disc on the three Table I feet whose heavy foot carries exactly the other two's
/// weight (0.5 = 0.25 + 0.25), the boundary between sticking and sliding of a pivot on it.
fn planted_support(kind: u8) -> Support {
    match kind {
        0 => Support::uniform(&Shape::disc(0.01).unwrap()),
        1 => Support::uniform(&Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap())),
        _ => {
            let feet: Vec<(Vec2, f64)> = [(90.0f64, 0.5), (210.0, 0.25), (330.0, 0.25)]
                .map(|(a, w)| (Vec2::new(a.to_radians().cos(), a.to_radians().sin()) * 0.008, w))
                .to_vec();
            Support::points(&Shape::disc(0.01).unwrap(), &feet).unwrap()
        }
    }
}

proptest! {
    // Most random force systems have a negative normal force: they are drawn again.
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 100_000, ..ProptestConfig::default() })]

    /// A wedge is a claim that no frictional mode is consistent: so a problem built around a known
    /// solution is never wedged. The solution is planted: a twist q, contacts at random points with
    /// random normals and friction, forces chosen in their cones (sliding ones on the edge that
    /// opposes a slip of random size, zero included: the boundary between sliding and sticking, where
    /// the force is also a sticking force on its cone's edge; a sticking one anywhere in its cone) and
    /// summing to the floor's friction
    /// wrench at q, and the fingers' speeds set so that q moves with every contact as its mode says.
    #[test]
    fn a_problem_with_a_planted_frictional_solution_is_never_called_wedged(
        kind in 0..3u8, theta in -3.0..3.0f64,
        qx in -1.0..1.0f64, qy in -1.0..1.0f64, qw in -50.0..50.0f64,
        angles in proptest::collection::vec(0.0..std::f64::consts::TAU, 3),
        arms in proptest::collection::vec(-0.01..0.01f64, 6),
        mus in proptest::collection::vec(0.0..1.0f64, 3),
        slips in proptest::collection::vec(prop_oneof![Just(0.0), 0.0..1e-3f64], 3),
        signs in proptest::collection::vec(proptest::bool::ANY, 3),
        sticking in proptest::bool::ANY,
        separating in 0..2usize,
    ) {
        let support = planted_support(kind);
        let q = Twist::new(qx, qy, qw) * 1e-3;
        let Some(floor) = support.evaluate_world(theta, q) else { return Ok(()) };
        let points: Vec<Vec2> = (0..3).map(|i| Vec2::new(arms[2 * i], arms[2 * i + 1])).collect();
        let normals: Vec<Vec2> = angles.iter().map(|a| Vec2::new(a.cos(), a.sin())).collect();
        let rows = |i: usize| {
            let c = contact(i, points[i], normals[i], Vec2::zeros(), Vec2::zeros(), mus[i]);
            (c.normal, c.tangent)
        };
        let sign = |i: usize| if signs[i] { 1.0 } else { -1.0 };
        // Generators: contact 0 sticks (two rows) or slides, then the others slide, three rows in all.
        let mut w: Vec<Twist> = Vec::new();
        let sliders: Vec<usize> = if sticking { vec![1] } else { vec![0, 1, 2] };
        if sticking {
            let (n, t) = rows(0);
            w.push(n);
            w.push(t);
        }
        for &i in &sliders {
            let (n, t) = rows(i);
            w.push(n - t * (sign(i) * mus[i]));
        }
        let m = nalgebra::Matrix3::from_columns(&[w[0], w[1], w[2]]);
        let Some(lambda) = m.try_inverse().map(|inv| inv * floor.gradient) else { return Ok(()) };
        let normal_forces: Vec<f64> = if sticking { vec![lambda[0], lambda[2]] } else { lambda.iter().copied().collect() };
        prop_assume!(normal_forces.iter().all(|&f| f > 1e-6 * floor.gradient.norm()));
        prop_assume!(!sticking || lambda[1].abs() <= mus[0] * lambda[0] * (1.0 + 1e-12));
        let mut contacts = Vec::new();
        let used: Vec<usize> = if sticking { vec![0, 1] } else { vec![0, 1, 2] };
        for &i in &used {
            let (n, t) = rows(i);
            let mut c = contact(i, points[i], normals[i], Vec2::zeros(), Vec2::zeros(), mus[i]);
            c.normal_speed = n.dot(&q);
            c.tangent_speed = if sticking && i == 0 { t.dot(&q) } else { t.dot(&q) - sign(i) * slips[i] * q.norm() };
            contacts.push(c);
        }
        // Contacts that recede: their finger moves away faster than the object's point.
        for i in 0..separating.min(3 - used.len()) {
            let k = used.len() + i;
            let (n, _) = rows(k);
            let mut c = contact(k, points[k], normals[k], Vec2::zeros(), Vec2::zeros(), mus[k]);
            c.normal_speed = n.dot(&q) - 0.5 * q.norm();
            contacts.push(c);
        }
        let solved = FrictionalSolver::new().solve(&contacts, &support, theta);
        prop_assert!(solved.is_ok(), "{solved:?} for a planted solution q = {q:?}, contacts {contacts:?}");
        // Nor does a certificate claim that it has none.
        prop_assert!(WedgeCertificate::prove(&contacts, &support, theta).is_none(), "certified: q = {q:?}, {contacts:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The same with the object pivoting about a foot of the Table I feet (a foot at rest: the floor's
    /// force there is anywhere in the disc of its weight, its edge included, where sticking meets
    /// sliding) and one frictional finger sliding: the finger's contact is built so that its force
    /// closes the balance with the floor's wrench of the other feet.
    #[test]
    fn a_problem_with_a_planted_pivot_solution_is_never_called_wedged(
        foot in 0..3usize, theta in -3.0..3.0f64, omega in prop_oneof![-1.0..-0.01f64, 0.01..1.0f64],
        force_angle in 0.0..std::f64::consts::TAU, force_share in prop_oneof![Just(1.0), 0.0..1.0f64],
        mu in 0.0..1.0f64, positive in proptest::bool::ANY, along in -0.01..0.01f64,
        slip in prop_oneof![Just(0.0), 0.0..1e-3f64],
    ) {
        let support = planted_support(2);
        let (offset, weight) = support.feet()[foot];
        let d = nalgebra::Rotation2::new(theta) * offset;
        // A rotation about the foot: its velocity v + omega perp(d) is zero.
        let q = Twist::new(d.y, -d.x, 1.0) * omega;
        let Some(rest) = support.evaluate_world_without(theta, q, Some(foot)) else { return Ok(()) };
        let f = Vec2::new(force_angle.cos(), force_angle.sin()) * (weight * force_share);
        let pivot = Twist::new(f.x, f.y, d.x * f.y - d.y * f.x);
        // The finger's force must supply the rest: a force along `w` applied at `arm`.
        let w = rest.gradient - pivot;
        let force = w.xy();
        prop_assume!(force.norm() > 1e-6 * rest.gradient.norm());
        let arm = perp(force) * (-w.z / force.norm_squared()) + force.normalize() * along;
        let sigma = if positive { 1.0 } else { -1.0 };
        let n = nalgebra::Rotation2::new(sigma * mu.atan()) * force.normalize();
        let mut c = contact(0, arm, n, Vec2::zeros(), Vec2::zeros(), mu);
        c.normal_speed = c.normal.dot(&q);
        c.tangent_speed = c.tangent.dot(&q) - sigma * slip * q.norm();
        let solved = FrictionalSolver::new().solve(&[c], &support, theta);
        prop_assert!(solved.is_ok(), "{solved:?} for a planted pivot q = {q:?} on foot {foot}, contact {c:?}");
        prop_assert!(WedgeCertificate::prove(&[c], &support, theta).is_none(), "certified: q = {q:?}, {c:?}");
    }
}
