//! Frictionless fingertips on point supports (feet): the pushing problem is still the convex programme
//! `min D(q) = Σ_k w_k |v_k(q)| s.t. a_i · q >= b_i`, whose optimum may stand a foot still (a pivot).
//! Its solution is checked against an independent conic solver, and grasp simulations on feet never
//! report a wedge.

use grasplab_sim::friction::Support;
use grasplab_sim::frictional::{FingerContact, FrictionalSolver};
use grasplab_sim::geometry::{Pose, Twist, Vec2, cross, perp, rotation};
use grasplab_sim::grasp::{Object, Outcome, Scenario, simulate, simulate_at};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::pushing::{Constraint, Solver, Squeezed};
use grasplab_sim::shape::Shape;
use proptest::prelude::*;

/// The same programme for clarabel: minimise Σ_k w_k t_k subject to (t_k, v + omega J d_k) in the
/// second-order cone and −a_i · q <= −b_i; `feet` relative to the centre of friction, world frame.
/// Returns the twist and `D` there.
fn clarabel_feet(cs: &[Constraint], feet: &[(Vec2, f64)]) -> Option<(Twist, f64)> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
    };
    let n = 3 + feet.len();
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut b = Vec::new();
    for c in cs {
        rows.push(vec![(0, -c.a.x), (1, -c.a.y), (2, -c.a.z)]);
        b.push(-c.b);
    }
    for (k, (d, _)) in feet.iter().enumerate() {
        rows.push(vec![(3 + k, -1.0)]);
        rows.push(vec![(0, -1.0), (2, d.y)]);
        rows.push(vec![(1, -1.0), (2, -d.x)]);
        b.extend([0.0, 0.0, 0.0]);
    }
    let m = rows.len();
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for col in 0..n {
        for (ri, row) in rows.iter().enumerate() {
            for &(cj, v) in row {
                if cj == col {
                    rowval.push(ri);
                    nzval.push(v);
                }
            }
        }
        colptr.push(rowval.len());
    }
    let a_mat = CscMatrix::new(m, n, colptr, rowval, nzval);
    let p = CscMatrix::<f64>::zeros((n, n));
    let mut q = vec![0.0; n];
    for (k, (_, w)) in feet.iter().enumerate() {
        q[3 + k] = *w;
    }
    let mut cones = vec![NonnegativeConeT(cs.len())];
    cones.extend(feet.iter().map(|_| SecondOrderConeT(3)));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a_mat, &b, &cones, settings).unwrap();
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            let twist = Twist::new(x[0], x[1], x[2]);
            Some((twist, dissipation(twist, feet)))
        }
        _ => None,
    }
}

/// `D(q) = Σ_k w_k |v + omega J d_k|`.
fn dissipation(q: Twist, feet: &[(Vec2, f64)]) -> f64 {
    feet.iter().map(|(d, w)| w * (q.xy() + perp(*d) * q.z).norm()).sum()
}

/// The feet relative to their centre of friction, rotated by `theta` into the world.
fn world_feet(support: &Support, theta: f64) -> Vec<(Vec2, f64)> {
    support.feet().iter().map(|(d, w)| (rotation(theta) * d, *w)).collect()
}

/// Random feet on a 10 mm disc, foot k at radius 2 to 9 mm near angle 2πk/n (so that no two feet
/// coincide and they are not all on one line); with `boundary`, foot 0 carries exactly the others'
/// weight.
fn feet_strategy() -> impl Strategy<Value = Vec<(Vec2, f64)>> {
    (proptest::collection::vec((0.002..0.009f64, -0.4..0.4f64, 0.05..1.0f64), 3..7), any::<bool>()).prop_map(
        |(raw, boundary)| {
            let n = raw.len() as f64;
            let mut feet: Vec<(Vec2, f64)> = raw
                .into_iter()
                .enumerate()
                .map(|(k, (r, jitter, w))| {
                    let angle = std::f64::consts::TAU * (k as f64 + jitter) / n;
                    (Vec2::new(angle.cos(), angle.sin()) * r, w)
                })
                .collect();
            if boundary {
                feet[0].1 = feet[1..].iter().map(|f| f.1).sum();
            }
            feet
        },
    )
}

/// A frictionless finger touching the disc of radius 10 mm at `angle`, moving at `velocity`; the
/// moment is about the centre of friction `cof` (world frame, the disc centred at the origin).
fn disc_contact(angle: f64, velocity: Vec2, cof: Vec2) -> Constraint {
    let point = Vec2::new(angle.cos(), angle.sin()) * 0.01;
    let normal = -point.normalize();
    Constraint { a: Twist::new(normal.x, normal.y, cross(point - cof, normal)), b: normal.dot(&velocity) }
}

/// The agreement asked of two optima: `D` to this fraction, the twists (rotation scaled by the
/// footprint radius) to [`TWIST_AGREEMENT`] of their size. clarabel stops at its own gap tolerance.
const VALUE_AGREEMENT: f64 = 1e-7;
/// How many times faster than its fastest finger an optimum may be before the problem counts as
/// ill-posed (see the property below).
const ILL_POSED: f64 = 100.0;
/// Speeds (m/s) below which clarabel's answer is zero (its interior point stops short of q = 0 when
/// no finger pushes).
const ABSOLUTE_AGREEMENT: f64 = 1e-10;
/// See [`VALUE_AGREEMENT`]: a twist is fixed less sharply than `D` (which grows only quadratically
/// away from a smooth optimum, and next to a kink along a direction of small curvature), so the
/// twists agree to the square root of the value's accuracy, with room for clarabel's stopping point.
const TWIST_AGREEMENT: f64 = 1e-3;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The exact solver and clarabel find the same optimum on random feet (3 to 6, one sometimes
    /// carrying exactly the others' weight, where a pivot sits on the boundary between sticking and
    /// sliding), random pushes and orientations, and agree on whether the constraints are feasible.
    #[test]
    fn the_twist_on_feet_agrees_with_a_general_conic_solver(
        feet in feet_strategy(),
        pushes in proptest::collection::vec((0.0..std::f64::consts::TAU, -2e-3..2e-3f64, -2e-3..2e-3f64), 1..4),
        theta in -3.0..3.0f64,
    ) {
        let shape = Shape::disc(0.01).unwrap();
        let support = Support::points(&shape, &feet).unwrap();
        let cof = rotation(theta) * support.centre_of_friction();
        let cs: Vec<Constraint> = pushes.iter().map(|&(a, vx, vy)| disc_contact(a, Vec2::new(vx, vy), cof)).collect();
        let ours = Solver::new().solve(&cs, &support, theta);
        let world = world_feet(&support, theta);
        // clarabel's tolerances are absolute: at pushing speeds of 1e-7 m/s its optimum broke a
        // constraint by 5e-7 of its speed and so undercut the exact one. D and the optimum are
        // positively homogeneous in the speeds, so it solves the problem at unit speed, scaled back.
        let push = cs.iter().map(|c| c.b.abs()).fold(0.0, f64::max);
        let unit: Vec<Constraint> = cs.iter().map(|c| Constraint { a: c.a, b: c.b / push.max(f64::MIN_POSITIVE) }).collect();
        let reference = clarabel_feet(&unit, &world).map(|(q, d)| (q * push, d * push));
        // Two nearly opposite pushes leave a sliver of feasible twists far from the origin: past
        // ILL_POSED times the pushing speed, neither solver's verdict on feasibility is sharp.
        let fast = |q: Twist| q.xy().norm() + q.z.abs() * support.radius() > ILL_POSED * push;
        prop_assume!(!ours.as_ref().is_ok_and(|s| fast(s.twist)) && !reference.is_some_and(|(q, _)| fast(q)));
        match (ours, reference) {
            (Ok(s), Some((q, d_ref))) => {
                let d_ours = dissipation(s.twist, &world);
                let scale = Twist::new(1.0, 1.0, support.radius());
                let (a, b) = (s.twist.component_mul(&scale), q.component_mul(&scale));
                for c in &cs {
                    prop_assert!(c.a.dot(&s.twist) - c.b >= -1e-9 * c.b.abs().max(1e-3), "constraint violated");
                }
                prop_assert!(
                    (d_ours - d_ref).abs() <= VALUE_AGREEMENT * d_ref + ABSOLUTE_AGREEMENT,
                    "D ours {d_ours} clarabel {d_ref}"
                );
                prop_assert!((a - b).norm() <= TWIST_AGREEMENT * a.norm() + ABSOLUTE_AGREEMENT, "ours {:?} clarabel {:?}", s.twist, q);
            }
            (Err(Squeezed), None) => {}
            (ours, reference) => prop_assert!(false, "feasibility differs: ours {:?}, clarabel {:?}", ours, reference),
        }
    }

    /// The frictional solver with every fingertip frictionless solves the same programme: it never
    /// reports a wedge, and its twist is the convex optimum's.
    #[test]
    fn frictionless_fingertips_on_feet_are_never_wedged(
        feet in feet_strategy(),
        pushes in proptest::collection::vec((0.0..std::f64::consts::TAU, -2e-3..2e-3f64, -2e-3..2e-3f64), 1..4),
        theta in -3.0..3.0f64,
    ) {
        let shape = Shape::disc(0.01).unwrap();
        let support = Support::points(&shape, &feet).unwrap();
        let cof = rotation(theta) * support.centre_of_friction();
        let contacts: Vec<FingerContact> = pushes.iter().enumerate().map(|(i, &(a, vx, vy))| {
            let c = disc_contact(a, Vec2::new(vx, vy), cof);
            let n = c.a.xy();
            let t = perp(n);
            let point = Vec2::new(a.cos(), a.sin()) * 0.01;
            FingerContact {
                id: i,
                normal: c.a,
                tangent: Twist::new(t.x, t.y, cross(point - cof, t)),
                normal_speed: c.b,
                tangent_speed: t.dot(&Vec2::new(vx, vy)),
                mu: 0.0,
            }
        }).collect();
        let constraints: Vec<Constraint> = contacts.iter().map(FingerContact::constraint).collect();
        let frictional = FrictionalSolver::new().solve(&contacts, &support, theta);
        match Solver::new().solve(&constraints, &support, theta) {
            Ok(s) => {
                let f = frictional.expect("feasible frictionless constraints must have a solution");
                prop_assert!(f.twist == s.twist);
            }
            Err(Squeezed) => prop_assert!(frictional.is_err()),
        }
    }
}

/// The feet of the Table I measurements: radius 8 mm at 90°, 210° and 330° in the object frame, weights
/// 0.5 / 0.25 / 0.25 (the heavy foot carries exactly the other two's weight).
fn table1_feet() -> Support {
    let shape = Shape::disc(0.01).unwrap();
    // As in examples/table1-a-feet.json: 8 mm × (cos, sin) of each angle, to the digits written there.
    let feet = [
        (Vec2::new(0.0, 0.008), 0.5),
        (Vec2::new(-0.00692820323027551, -0.004), 0.25),
        (Vec2::new(0.00692820323027551, -0.004), 0.25),
    ];
    Support::points(&shape, &feet).unwrap()
}

/// Table I (a) (theta_dot = 0) or (d) (theta_dot = pi/4), as in examples/table1-a.json and
/// examples/table1-d.json, on the feet.
fn table1_on_feet(theta_dot: f64) -> Scenario {
    let object = Object::with_support(Shape::disc(0.01).unwrap(), table1_feet());
    let chuck = Chuck::new(3, 0.03, -1.875e-3, theta_dot, 0.015).unwrap();
    Scenario::new(object, 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap()
}

#[test]
fn the_disc_on_table1_feet_from_where_it_once_jammed_is_pushed_on_not_wedged() {
    // From (−15, −4) mm, Table I (a) on these feet once reported a jam at t = 0.337 s: the frictional
    // enumeration of modes found none consistent where the convex programme has its optimum.
    let r = simulate(&table1_on_feet(0.0).with_initial_pose(Pose::new(-0.015, -0.004, 0.0)));
    assert!(!r.wedged, "{r:?}");
    assert_ne!(r.outcome, Outcome::Jammed, "{r:?}");
    assert!(r.time > 0.337, "{r:?}");
}

#[test]
fn no_cell_of_the_table1_feet_lattices_is_wedged() {
    // Table I (a) and (d) on the feet, on a 3 mm lattice over ±30 mm (the release run of
    // examples/table1-a-feet.json covers the 1 mm lattice).
    for theta_dot in [0.0, std::f64::consts::FRAC_PI_4] {
        let s = table1_on_feet(theta_dot);
        let mut wedged = Vec::new();
        for i in -10..=10 {
            for k in -10..=10 {
                let pose = Pose::new(i as f64 * 0.003, k as f64 * 0.003, 0.0);
                let r = simulate_at(&s, pose);
                if r.wedged || r.outcome == Outcome::Jammed {
                    wedged.push((i * 3, k * 3, r.outcome, r.time));
                }
            }
        }
        assert!(wedged.is_empty(), "theta_dot {theta_dot}: jammed at (mm) {wedged:?}");
    }
}
