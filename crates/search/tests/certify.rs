//! dt convergence as a test: after certification, every cell on the boundary of R_g (and every R_a
//! point) has the same outcome at the two successive time steps the certificate agreed at, checked
//! here by simulating them again independently of the certifier. Table I (a)–(d) on the Fig. 9
//! window at 1 mm (coarsened from 0.5 mm), and small lattices around the starting poses of Fig. 4 and
//! Fig. 7.

use grasplab_search::certify::{Certified, Params, certify, on_boundary};
use grasplab_search::{Axis, ErrorRegion, Lattice, Method, evaluate, no_control};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Outcome, Scenario, simulate_at};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::{Polygon, Shape};
use std::f64::consts::FRAC_PI_4;

/// Table I: (l0, l_dot, theta_dot) of strategies (a)–(d); r_O = 0.01 m, r_F = 0.005 m, dt = 1e-3 s.
fn table1(case: char) -> Scenario {
    let (l0, l_dot, theta_dot) = match case {
        'a' => (0.03, -1.875e-3, 0.0),
        'b' => (0.02, -1.875e-3, 0.0),
        'c' => (0.03, -5.625e-3, FRAC_PI_4),
        'd' => (0.03, -1.875e-3, FRAC_PI_4),
        _ => unreachable!(),
    };
    let chuck = Chuck::new(3, l0, l_dot, theta_dot, 0.015).unwrap();
    Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap()
}

/// Fig. 7 (examples/fig7-rectangle.json): a 60 × 20 mm rectangle pushed by four linear fingers, dt = 2 ms.
fn fig7() -> Scenario {
    let f = |sx, sy, vx, vy| LinearFinger { start: Vec2::new(sx, sy), velocity: Vec2::new(vx, vy) };
    let linear = Linear::new(
        vec![
            f(0.03, -0.0225, -0.004, 0.003),
            f(0.0525, -0.0075, -0.007, 0.001),
            f(-0.03, 0.0225, 0.004, -0.003),
            f(-0.0525, 0.0075, 0.007, -0.001),
        ],
        2.5,
    )
    .unwrap();
    let mut s = Scenario::new(
        Object::new(Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap())),
        0.005,
        Motion::Linear(linear),
        Pose::IDENTITY,
    )
    .unwrap();
    s.dt = 0.002;
    s
}

/// The lattice of a window `[x0, x1] × [y0, y1]` (m) at `step`.
fn window(x: [f64; 2], y: [f64; 2], step: f64) -> Lattice {
    Lattice::planar(Axis::new(x[0], x[1], step).unwrap(), Axis::new(y[0], y[1], step).unwrap())
}

/// Evaluates and certifies, then checks the certificate's claim by simulating again: every boundary
/// cell of the certified region was checked, and its outcome is the same at the two successive steps
/// it agreed at (dt and dt/2 when unchanged; the certificate's pair when changed). Returns the
/// certified region for further checks.
fn assert_boundary_converged(s: &Scenario, lattice: &Lattice, ra_points: &[([i64; 3], Pose)]) -> Certified {
    let region = evaluate(s, lattice, Method::Full, &no_control()).unwrap();
    let c = certify(s, &region, ra_points, &Params::default(), &no_control()).unwrap();
    let cert = &c.certificate;
    assert!(cert.settled, "boundary cells left unchecked: {}", cert.unchecked);
    assert_eq!(cert.unconverged(), 0, "points that never agreed: {:?}", cert.changes);
    let changed = |i: usize| cert.changes.iter().find(|ch| ch.index == Some(i));
    let mut boundary = 0;
    for i in 0..lattice.len() {
        let outcome = c.region.cells[i];
        if outcome == Outcome::Interference || !on_boundary(&c.region, &c.region.cells, i) {
            continue;
        }
        boundary += 1;
        let pose = lattice.pose(i);
        let (coarse, fine) = match changed(i) {
            Some(ch) => (2.0 * ch.dt, ch.dt),
            None => (s.dt, 0.5 * s.dt),
        };
        let at = |dt: f64| simulate_at(&Scenario { dt, ..s.clone() }, pose).outcome;
        // At the nominal step the region's own letter stands for the coarse simulation.
        let at_coarse = if changed(i).is_none() { region.cells[i] } else { at(coarse) };
        assert_eq!(at_coarse, outcome, "{pose:?} at dt = {coarse:e}");
        assert_eq!(at(fine), outcome, "{pose:?} at dt = {fine:e}");
    }
    assert!(boundary > 0 || lattice.len() <= 49, "a lattice that crosses R_g's boundary");
    c
}

#[test]
fn table1_a_boundary_cells_agree_at_dt_and_dt_over_2_after_certification() {
    assert_boundary_converged(&table1('a'), &window([-0.03, 0.03], [-0.03, 0.03], 0.001), &[]);
}

#[test]
fn table1_b_boundary_cells_agree_at_dt_and_dt_over_2_after_certification() {
    assert_boundary_converged(&table1('b'), &window([-0.03, 0.03], [-0.03, 0.03], 0.001), &[]);
}

#[test]
fn table1_c_boundary_cells_agree_at_dt_and_dt_over_2_after_certification() {
    assert_boundary_converged(&table1('c'), &window([-0.03, 0.03], [-0.03, 0.03], 0.001), &[]);
}

#[test]
fn table1_d_boundary_cells_agree_at_dt_and_dt_over_2_after_certification() {
    assert_boundary_converged(&table1('d'), &window([-0.03, 0.03], [-0.03, 0.03], 0.001), &[]);
}

#[test]
fn fig4_cells_around_its_starting_pose_agree_at_dt_and_dt_over_2_after_certification() {
    // Fig. 4 is Table I (d)'s chuck from (9, 10) mm: a 9 × 9 lattice at 1 mm around it, every point
    // an R_a point too, so every one is certified whether on the boundary or not.
    let s = table1('d');
    let lattice = window([0.005, 0.013], [0.006, 0.014], 0.001);
    let ra = ErrorRegion::Box { x: [0.005, 0.013], y: [0.006, 0.014], theta: None };
    let points = ra.lattice_points(0.001, None);
    assert_eq!(points.len(), lattice.len());
    let c = assert_boundary_converged(&s, &lattice, &points);
    assert_eq!(c.certificate.checked as usize, c.region.cells.iter().filter(|&&o| o != Outcome::Interference).count());
}

#[test]
fn fig7_cells_around_its_starting_pose_agree_at_dt_and_dt_over_2_after_certification() {
    // Fig. 7 starts the rectangle at (8, -2) mm, -10°: a 9 × 9 lattice at 1 mm around it over three
    // orientations 5° apart (-15°, -10°, -5°).
    let s = fig7();
    let t = 5f64.to_radians();
    let lattice = Lattice {
        x: Axis::new(0.004, 0.012, 0.001).unwrap(),
        y: Axis::new(-0.006, 0.002, 0.001).unwrap(),
        theta: Some(Axis::new(-3.0 * t, -t, t).unwrap()),
    };
    assert_eq!(lattice.layers(), 3);
    assert_boundary_converged(&s, &lattice, &[]);
}

#[test]
fn table1_c_from_minus_1_9_mm_the_squeeze_escapes_after_certification() {
    // From (-1, 9) mm Table I (c)'s fingers pin the disc between two antipodal fingers at dt = 1e-3
    // and carry it to the centre, while at every finer step (and every other step tried) it squeezes
    // out and escapes, to about (-7.5, 13.0) mm. The point lies in Table I's R_a (the 10 mm disc
    // about the origin), so certification re-simulates it, and the certified result is escaped.
    let s = table1('c');
    let lattice = window([-0.003, 0.001], [0.007, 0.011], 0.001);
    let ra = ErrorRegion::Disc { center: Vec2::new(0.0, 0.0), radius: 0.01 };
    let points: Vec<_> =
        ra.lattice_points(0.001, None).into_iter().filter(|(_, p)| lattice_holds(&lattice, *p)).collect();
    let region = evaluate(&s, &lattice, Method::Full, &no_control()).unwrap();
    let c = certify(&s, &region, &points, &Params::default(), &no_control()).unwrap();
    let cell = lattice.index_of(-1, 9, 0).unwrap();
    assert_eq!(c.region.cells[cell], Outcome::Escaped);
    if region.cells[cell] != Outcome::Escaped {
        // At dt = 1e-3 the squeeze held: the certificate lists the cell as changed.
        let ch = c.certificate.changes.iter().find(|ch| ch.index == Some(cell)).expect("listed");
        assert_eq!((ch.before, ch.after), (region.cells[cell], Outcome::Escaped));
        assert!(ch.agreed && ch.dt < s.dt);
    }
    let finer = simulate_at(&Scenario { dt: 0.5e-3, ..s.clone() }, Pose::new(-0.001, 0.009, 0.0));
    assert_eq!(finer.outcome, Outcome::Escaped);
    assert!(
        (finer.final_pose.x + 0.0075).abs() < 1e-3 && (finer.final_pose.y - 0.013).abs() < 1e-3,
        "{:?}",
        finer.final_pose
    );
}

/// Whether `pose` is within the lattice's window.
fn lattice_holds(l: &Lattice, p: Pose) -> bool {
    let within = |a: &Axis, v: f64| v >= a.start() - 1e-12 && v <= a.value(a.count - 1) + 1e-12;
    within(&l.x, p.x) && within(&l.y, p.y)
}
