//! Criterion benchmarks of the paper's two grasp simulations and of one pushing solve. Each asserts
//! its result first, so a fast wrong answer cannot pass for a speed-up.

use criterion::{Criterion, criterion_group, criterion_main};
use grasplab_sim::geometry::{Pose, Twist, Vec2, cross};
use grasplab_sim::grasp::{FingerFriction, NoObserver, Outcome, Params, simulate, simulate_observed};
use grasplab_sim::pushing::{Constraint, Solver};
use grasplab_sim::shape::{Polygon, Shape};
use std::hint::black_box;

mod common;
use common::{fig4, fig7};

/// Four contacts on the rectangle at the Fig. 5 grasp points, two pushing and two receding, with the
/// object turned by 0.1 rad: a feasible problem whose optimum needs the full Newton path.
fn four_contacts() -> (Vec<Constraint>, Shape, f64) {
    let theta = 0.1;
    let pose = Pose::new(0.001, -0.001, theta);
    let points = [
        (Vec2::new(0.02, -0.01), Vec2::new(0.0, 1.0)),
        (Vec2::new(0.03, -0.005), Vec2::new(-1.0, 0.0)),
        (Vec2::new(-0.02, 0.01), Vec2::new(0.0, -1.0)),
        (Vec2::new(-0.03, 0.005), Vec2::new(1.0, 0.0)),
    ];
    let speeds = [1.0e-3, -1.0e-3, -1.5e-3, 0.3e-3];
    let r = nalgebra::Rotation2::new(theta);
    let cs = points
        .iter()
        .zip(speeds)
        .map(|((p, n), s)| {
            let (p, n) = (pose.transform_point(*p), r * n);
            Constraint { a: Twist::new(n.x, n.y, cross(p - pose.translation(), n)), b: s }
        })
        .collect();
    (cs, Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap()), theta)
}

fn benches(c: &mut Criterion) {
    let (s4, s7) = (fig4(), fig7());
    assert_eq!(simulate(&s4).outcome, Outcome::Grasped);
    assert_eq!(simulate(&s7).outcome, Outcome::Grasped);
    c.bench_function("fig4_disc_grasp_dt_1e-3", |b| b.iter(|| simulate(black_box(&s4))));
    // The same grasp on the general integrator, which the disc path replaces (the same result).
    let general = Params::general();
    assert_eq!(simulate_observed(&s4, &general, &mut NoObserver), simulate(&s4));
    c.bench_function("fig4_disc_grasp_dt_1e-3_general_path", |b| {
        b.iter(|| simulate_observed(black_box(&s4), &general, &mut NoObserver))
    });
    c.bench_function("fig7_rectangle_grasp_dt_2e-3", |b| b.iter(|| simulate(black_box(&s7))));

    // Fingertip friction: mu_c = 0.1 still grasps (the disc turns); at 0.3 two fingers wedge it.
    for (mu, outcome) in [(0.1, Outcome::Grasped), (0.3, Outcome::Jammed)] {
        let mut s = fig4();
        s.finger_friction = FingerFriction::uniform(mu);
        let r = simulate(&s);
        assert_eq!(r.outcome, outcome, "mu {mu}");
        assert_eq!(r.wedged, outcome == Outcome::Jammed);
        c.bench_function(&format!("fig4_disc_grasp_dt_1e-3_mu_{mu}"), |b| b.iter(|| simulate(black_box(&s))));
    }
    let mut s7f = fig7();
    s7f.finger_friction = FingerFriction::uniform(0.1);
    let r7 = simulate(&s7f);
    assert!(matches!(r7.outcome, Outcome::Grasped | Outcome::Jammed), "{:?}", r7.outcome);
    c.bench_function("fig7_rectangle_grasp_dt_2e-3_mu_0.1", |b| b.iter(|| simulate(black_box(&s7f))));

    let (cs, shape, theta) = four_contacts();
    let support = grasplab_sim::friction::Support::uniform(&shape);
    let solution = Solver::new().solve(&cs, &support, theta).expect("feasible");
    assert!(solution.twist.z.abs() > 0.0 && solution.active.count_ones() >= 1);
    c.bench_function("pushing_solve_polygon_4_contacts_cold", |b| {
        b.iter(|| Solver::new().solve(black_box(&cs), &support, theta))
    });
    let mut warm = Solver::new();
    warm.solve(&cs, &support, theta).unwrap();
    c.bench_function("pushing_solve_polygon_4_contacts_warm", |b| {
        b.iter(|| warm.solve(black_box(&cs), &support, theta))
    });
}

criterion_group!(sim, benches);
criterion_main!(sim);
