//! The pushing operation problem (eqs. (1)–(9)): physical invariants of the solution and agreement with
//! an independent general-purpose conic solver.

use approx::assert_relative_eq;
use grasplab_sim::contact::{Reach, finger_contacts};
use grasplab_sim::friction::Support;
use grasplab_sim::geometry::{Pose, Twist, Vec2, cross};
use grasplab_sim::pushing::{Constraint, Solver, Squeezed};
use grasplab_sim::shape::{Polygon, Shape};
use proptest::prelude::*;

fn rect() -> Shape {
    Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap())
}

/// The constraint of a finger touching `shape` (at `pose`) at boundary `point` along inward `normal`,
/// moving at `velocity`; the moment is about the centre of friction `cof`.
fn constraint(point: Vec2, normal: Vec2, velocity: Vec2, cof: Vec2) -> Constraint {
    Constraint { a: Twist::new(normal.x, normal.y, cross(point - cof, normal)), b: normal.dot(&velocity) }
}

/// A finger of radius 5 mm touching the rectangle at parameter `s` in [0, 4) along its boundary,
/// moving at `velocity`.
fn touching_finger(s: f64, velocity: Vec2, pose: &Pose) -> Constraint {
    let shape = rect();
    let (a, b) = (0.03, 0.01);
    let edge = s.floor() as usize % 4;
    let f = s.fract();
    let (p, n) = match edge {
        0 => (Vec2::new(-a + 2.0 * a * f, -b), Vec2::new(0.0, -1.0)),
        1 => (Vec2::new(a, -b + 2.0 * b * f), Vec2::new(1.0, 0.0)),
        2 => (Vec2::new(a - 2.0 * a * f, b), Vec2::new(0.0, 1.0)),
        _ => (Vec2::new(-a, b - 2.0 * b * f), Vec2::new(-1.0, 0.0)),
    };
    let finger = pose.transform_point(p + n * 0.005);
    let mut out = Vec::new();
    finger_contacts(&shape, pose, 0, finger, 0.005, Reach::Within(1e-9), &mut out);
    let c = out[0];
    constraint(c.point, c.normal, velocity, pose.translation())
}

fn solve(constraints: &[Constraint], shape: &Shape, theta: f64) -> Result<grasplab_sim::pushing::Solution, Squeezed> {
    Solver::new().solve(constraints, &Support::uniform(shape), theta)
}

#[test]
fn a_disc_pushed_by_frictionless_fingers_never_rotates() {
    // Every frictionless contact normal on a disc passes through its centre, the centre of friction:
    // the object only translates (section III-C, [18]).
    let disc = Shape::disc(0.01).unwrap();
    for (angle, speed) in [(0.3_f64, 1e-3), (2.0, 5e-3)] {
        let n = -Vec2::new(angle.cos(), angle.sin());
        let point = -n * 0.01;
        let c = constraint(point, n, n * speed + Vec2::new(-n.y, n.x) * (0.5 * speed), Vec2::zeros());
        let s = solve(&[c], &disc, 0.0).unwrap();
        assert!(s.twist.z == 0.0, "omega {}", s.twist.z);
        // A single push on a disc moves it along the normal at the finger's normal speed.
        assert_relative_eq!(s.twist.xy(), n * c.b, epsilon = 1e-17);
    }
}

#[test]
fn a_rectangle_pushed_through_its_centre_only_translates() {
    let c = touching_finger(0.5, Vec2::new(0.0, 2e-3), &Pose::IDENTITY);
    let s = solve(&[c], &rect(), 0.0).unwrap();
    assert!(s.twist.z == 0.0, "omega {}", s.twist.z);
    assert_relative_eq!(s.twist.xy(), Vec2::new(0.0, 2e-3), epsilon = 1e-18);
    assert_relative_eq!(s.forces[0], 1.0, epsilon = 1e-12); // it slides: |f| = mu N
}

#[test]
fn the_sense_of_rotation_follows_masons_voting_rule() {
    // With a frictionless pusher both friction-cone edges are the normal; its line of action votes
    // for the rotation sense: counter-clockwise when it passes to the right of the centre of friction
    // (positive moment), clockwise when to the left.
    for s in [0.1, 0.3, 0.7, 0.9, 1.2, 1.8, 2.1, 2.6, 3.3, 3.9] {
        // Push along the inward normal at 1 mm/s.
        let c = Constraint { b: 1e-3, ..touching_finger(s, Vec2::zeros(), &Pose::IDENTITY) };
        let sol = solve(&[c], &rect(), 0.0).unwrap();
        let moment = c.a.z;
        if moment.abs() > 1e-6 {
            assert!(sol.twist.z * moment > 0.0, "s = {s}: moment {moment}, omega {}", sol.twist.z);
        }
    }
}

#[test]
fn three_fingers_closing_on_a_centred_disc_squeeze_it() {
    let disc = Shape::disc(0.01).unwrap();
    let cs: Vec<Constraint> = (0..3)
        .map(|j| {
            let angle = (2 * j + 1) as f64 * std::f64::consts::PI / 3.0;
            let u = Vec2::new(angle.cos(), angle.sin());
            constraint(u * 0.01, -u, -u * 1.875e-3, Vec2::zeros())
        })
        .collect();
    assert_eq!(solve(&cs, &disc, 0.0), Err(Squeezed));
    // Opening the hand instead frees the object: it stays still.
    let open: Vec<Constraint> = cs.iter().map(|c| Constraint { b: -c.b, ..*c }).collect();
    assert_eq!(solve(&open, &disc, 0.0).unwrap().twist, Twist::zeros());
}

#[test]
fn three_independent_pushing_contacts_fully_determine_the_twist() {
    let pose = Pose::new(0.001, -0.002, 0.2);
    let cs = [
        touching_finger(0.2, Vec2::new(0.2e-3, 1.0e-3), &pose),
        touching_finger(1.5, Vec2::new(-1.0e-3, 0.1e-3), &pose),
        touching_finger(2.9, Vec2::new(0.0, -0.2e-3), &pose),
    ];
    let s = solve(&cs, &rect(), pose.theta).unwrap();
    for c in &cs {
        assert_relative_eq!(c.a.dot(&s.twist), c.b, epsilon = 1e-15);
    }
}

#[test]
fn a_moment_arm_vanishing_towards_zero_turns_the_rotation_off_continuously() {
    // omega -> 0 without cancellation: as the line of pushing approaches the centre of friction, the
    // twist must approach the pure translation smoothly (omega proportional to the arm).
    let mut previous = None;
    for k in 2..14 {
        let arm = 10f64.powi(-k);
        let c = Constraint { a: Twist::new(0.0, 1.0, arm), b: 1e-3 };
        let s = solve(&[c], &rect(), 0.0).unwrap();
        assert!(s.twist.z > 0.0);
        if let Some((prev_arm, prev_omega)) = previous {
            if k > 6 {
                assert_relative_eq!(s.twist.z / arm, prev_omega / prev_arm, max_relative = 1e-3);
            }
        }
        // Eq. (1): v_y + arm omega = b, and the translation takes over as the arm vanishes.
        assert_relative_eq!(s.twist.y + arm * s.twist.z, 1e-3, max_relative = 1e-12);
        assert!((s.twist.y - 1e-3).abs() <= 1e-3 * (arm / 0.03) * 100.0);
        previous = Some((arm, s.twist.z));
    }
}

/// The same problem for clarabel: minimise Σ_k w_k t_k subject to (t_k, v_Pk) in the second-order cone
/// at sample points P_k of the footprint and −a_i·q <= −b_i: the dissipation of eq. (5) discretised by
/// the midpoint rule on an `nx` × `ny` grid of the rectangle.
fn clarabel_twist(cs: &[Constraint], pose: &Pose, nx: usize, ny: usize) -> Option<Twist> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus,
    };
    let n = 3 + nx * ny;
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new(); // per constraint row: (column, value)
    let mut b = Vec::new();
    for c in cs {
        rows.push(vec![(0, -c.a.x), (1, -c.a.y), (2, -c.a.z)]);
        b.push(-c.b);
    }
    let (a, h) = (0.03, 0.01);
    let r = nalgebra::Rotation2::new(pose.theta);
    for i in 0..nx {
        for k in 0..ny {
            let body =
                Vec2::new(-a + (i as f64 + 0.5) * 2.0 * a / nx as f64, -h + (k as f64 + 0.5) * 2.0 * h / ny as f64);
            let d = r * body; // relative to the centre of friction, world frame
            let t = 3 + i * ny + k;
            rows.push(vec![(t, -1.0)]);
            rows.push(vec![(0, -1.0), (2, d.y)]);
            rows.push(vec![(1, -1.0), (2, -d.x)]);
            b.extend([0.0, 0.0, 0.0]);
        }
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
    for v in q.iter_mut().skip(3) {
        *v = 1.0 / (nx * ny) as f64;
    }
    let mut cones = vec![NonnegativeConeT(cs.len())];
    cones.extend((0..nx * ny).map(|_| SecondOrderConeT(3)));
    let settings =
        DefaultSettingsBuilder::default().verbose(false).tol_gap_abs(1e-12).tol_gap_rel(1e-10).build().unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a_mat, &b, &cones, settings).unwrap();
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(Twist::new(solver.solution.x[0], solver.solution.x[1], solver.solution.x[2]))
        }
        _ => None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Property test against an independent solver: the discretised problem's optimum matches ours
    /// within its discretisation error (midpoint rule, 60 × 20 points: below 1% of |q| for these pushes).
    #[test]
    fn the_solution_agrees_with_a_general_conic_solver_on_a_discretised_footprint(
        params in proptest::collection::vec((0.0..4.0f64, -2e-3..2e-3f64, -2e-3..2e-3f64), 1..4),
        theta in -1.0..1.0f64,
    ) {
        let pose = Pose::new(0.002, -0.001, theta);
        let cs: Vec<Constraint> = params.iter().map(|&(s, vx, vy)| touching_finger(s, Vec2::new(vx, vy), &pose)).collect();
        let ours = solve(&cs, &rect(), theta);
        let reference = clarabel_twist(&cs, &pose, 60, 20);
        match (ours, reference) {
            (Ok(s), Some(q)) => {
                let scale = Twist::new(1.0, 1.0, 0.03);
                let (a, b) = (s.twist.component_mul(&scale), q.component_mul(&scale));
                prop_assert!((a - b).norm() <= 1e-2 * a.norm().max(1e-7), "ours {:?} clarabel {:?}", s.twist, q);
            }
            (Err(Squeezed), None) => {}
            (ours, reference) => prop_assert!(false, "feasibility differs: ours {:?}, clarabel {:?}", ours, reference),
        }
    }

    /// KKT of the pushing problem on random polygons and contacts: f >= 0, contacts satisfied, forces
    /// only where the contact holds (complementarity), equilibrium eq. (9), and the power balance
    /// D(q*) = Σ f_i b_i.
    #[test]
    fn solutions_satisfy_eq_9_complementarity_and_the_power_balance(
        radii in proptest::collection::vec(0.5..1.0f64, 5..9),
        params in proptest::collection::vec((0.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), 1..5),
        theta in -3.0..3.0f64,
    ) {
        // A star-shaped (possibly non-convex) polygon of radius ~ 1 cm.
        let n = radii.len();
        let verts: Vec<Vec2> = radii.iter().enumerate().map(|(k, r)| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * (0.01 * r)
        }).collect();
        let polygon = Polygon::new(verts).unwrap();
        let shape = Shape::Polygon(polygon.clone());
        let pose = Pose::new(0.003, -0.004, theta);
        let cof = pose.transform_point(polygon.centroid());
        let cs: Vec<Constraint> = params.iter().map(|&(s, vx, vy)| {
            let e = ((s * n as f64) as usize).min(n - 1);
            let edge = polygon.edges()[e];
            let frac = (s * n as f64).fract() * 0.8 + 0.1;
            let p = pose.transform_point(edge.start + edge.tangent * (frac * edge.length));
            let normal = -(nalgebra::Rotation2::new(theta) * edge.normal);
            constraint(p, normal, Vec2::new(vx, vy) * 1e-3, cof)
        }).collect();
        let support = Support::uniform(&shape);
        let Ok(s) = Solver::new().solve(&cs, &support, theta) else { return Ok(()) };
        let scale = cs.iter().map(|c| c.b.abs()).fold(0.0, f64::max);
        let mut wrench = Twist::zeros();
        let (mut power, mut slack_power) = (0.0, 0.0);
        for (i, c) in cs.iter().enumerate() {
            let f = s.forces[i];
            prop_assert!(f >= 0.0);
            let slack = c.a.dot(&s.twist) - c.b;
            prop_assert!(slack >= -1e-9 * scale, "constraint {i} violated by {slack}");
            prop_assert!(f * slack.abs() <= 1e-8 * scale * f.max(1.0), "complementarity {i}: f {f} slack {slack}");
            wrench += c.a * f;
            power += f * c.b;
            slack_power += f * slack;
        }
        if s.twist != Twist::zeros() {
            let d = support.evaluate_world(theta, s.twist).unwrap();
            // Eq. (9) and the power balance hold to the accuracy of the forces, which the solver
            // recovers from its active contacts: typically 1e-12 of |∇D|, but up to 1.7e-6 (eq. (9))
            // and 1.6e-6 (power) of it in 200,000 random cases, where contacts nearly parallel make
            // that recovery ill-conditioned; 1e-5 leaves a margin.
            prop_assert!((wrench - d.gradient).norm() <= 1e-5 * d.gradient.norm(), "eq. (9): {:?} vs {:?}", wrench, d.gradient);
            prop_assert!((power - d.value).abs() <= 1e-5 * d.value, "power {power} vs D {}", d.value);
            // What is left of the power balance once those residuals are taken out is exact: D is
            // homogeneous of degree one, so D(q) = ∇D(q)·q (Euler), and Σ f_i a_i·q = Σ f_i (b_i +
            // slack_i) gives D − Σ f_i b_i = (∇D − Σ f_i a_i)·q + Σ f_i slack_i, to rounding (at most
            // 5.5e-12 of D in those 200,000 cases).
            let residuals = (d.gradient - wrench).dot(&s.twist) + slack_power;
            prop_assert!(
                (d.value - power - residuals).abs() <= 1e-10 * d.value,
                "power {power} + residuals {residuals} vs D {}", d.value
            );
        }
    }
}
