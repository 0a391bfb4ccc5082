//! Permissible initial pose error regions (section IV-A): the paper's claims about Table I and Fig. 9,
//! the hand's symmetry, adaptive evaluation, determinism and R_a coverage.

use grasplab_search::coverage::{self, Mode};
use grasplab_search::region::Control;
use grasplab_search::{Axis, ErrorRegion, Lattice, Method, Region, evaluate, no_control};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Outcome, Scenario, simulate_at};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::{Polygon, Shape};
use std::f64::consts::FRAC_PI_4;
use std::sync::atomic::AtomicBool;

/// Table I: (l0, l_dot, theta_dot) of strategies (a)–(d); r_O = 0.01 m, r_F = 0.005 m.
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

/// The lattice of Fig. 9: x, y in [−0.03, 0.03] at 0.5 mm.
fn fig9_lattice() -> Lattice {
    let a = Axis::new(-0.03, 0.03, 0.0005).unwrap();
    Lattice::planar(a, a)
}

fn region(case: char) -> Region {
    evaluate(&table1(case), &fig9_lattice(), Method::Full, &no_control()).unwrap()
}

#[test]
fn table1_a_longer_stroke_beats_b_and_the_rotating_chuck_d_beats_both() {
    // Fig. 9: the region grows with the finger stroke ((a) over (b)) and drastically with a slow spiral
    // ((d) over (a)).
    let (a, b, d) = (region('a'), region('b'), region('d'));
    assert!(b.measure() < 0.5 * a.measure(), "(b) {} vs (a) {}", b.measure(), a.measure());
    assert!(d.measure() > 2.0 * a.measure(), "(d) {} vs (a) {}", d.measure(), a.measure());
}

#[test]
fn table1_c_a_steep_spiral_does_not_cover_the_region_of_a() {
    // Fig. 9 (c): with |l_dot| three times larger the spiral's pitch is too coarse; some initial
    // positions that (a) absorbs, (c) loses.
    let (a, c) = (region('a'), region('c'));
    let lost = a.cells.iter().zip(&c.cells).filter(|(x, y)| **x == Outcome::Grasped && **y != Outcome::Grasped).count();
    assert!(lost > 0);
}

#[test]
fn a_three_finger_chuck_without_rotation_has_the_hands_three_fold_and_mirror_symmetry() {
    // Fingers at 60°, 180° and 300° closing radially: rotating the initial position by 120° or
    // mirroring it across the X axis permutes the fingers, so the outcome is the same.
    let s = table1('a');
    let (sin, cos) = (2.0 * std::f64::consts::FRAC_PI_3).sin_cos();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 0.04 - 0.02
    };
    let mut grasped = 0;
    for _ in 0..300 {
        let p = Vec2::new(next(), next());
        let o = simulate_at(&s, Pose::new(p.x, p.y, 0.0)).outcome;
        let rotated = Vec2::new(cos * p.x - sin * p.y, sin * p.x + cos * p.y);
        assert_eq!(simulate_at(&s, Pose::new(rotated.x, rotated.y, 0.0)).outcome, o, "rotation of {p:?}");
        assert_eq!(simulate_at(&s, Pose::new(p.x, -p.y, 0.0)).outcome, o, "mirror of {p:?}");
        grasped += usize::from(o == Outcome::Grasped);
    }
    assert!(grasped > 20, "the sample reaches the region");
    // On the lattice itself the mirror maps points onto points: the rows read the same upside down.
    let r = region('a');
    let rows = r.rows(0);
    assert!(rows.iter().eq(rows.iter().rev()));
}

#[test]
fn adaptive_evaluation_gives_the_full_lattices_cells_for_every_table1_strategy() {
    for case in ['a', 'b', 'c', 'd'] {
        let full = region(case);
        let adaptive = evaluate(&table1(case), &fig9_lattice(), Method::ADAPTIVE, &no_control()).unwrap();
        assert_eq!(adaptive.cells, full.cells, "({case})");
        assert!(adaptive.stats.simulated * 2 < full.stats.simulated, "({case}) saves half: {:?}", adaptive.stats);
        assert_eq!(
            adaptive.stats.prechecked + adaptive.stats.simulated + adaptive.stats.inferred,
            adaptive.stats.total
        );
    }
}

fn fig11_scenario() -> Scenario {
    let f1 = LinearFinger { start: Vec2::new(0.03, -0.0225), velocity: Vec2::new(-0.004, 0.003) };
    let f2 = LinearFinger { start: Vec2::new(0.0525, -0.0075), velocity: Vec2::new(-0.007, 0.001) };
    let f3 = LinearFinger { start: -f1.start, velocity: -f1.velocity };
    let f4 = LinearFinger { start: -f2.start, velocity: -f2.velocity };
    let hand = Motion::Linear(Linear::new(vec![f1, f2, f3, f4], 2.5).unwrap());
    let rect = Object::new(Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap()));
    let mut s = Scenario::new(rect, 0.005, hand, Pose::IDENTITY).unwrap();
    s.dt = 2e-3;
    s
}

#[test]
fn the_fig11_region_is_three_dimensional_bounded_and_adaptive_with_a_margin_matches_it() {
    // A coarser Fig. 11 lattice (2 mm, 3°) over x ±24 mm, y ±12 mm, theta ±24°: the region must sit
    // strictly inside (no permissible point on the lattice's faces) and span several orientations.
    let deg = 1f64.to_radians();
    let l = Lattice {
        x: Axis::new(-0.024, 0.024, 0.002).unwrap(),
        y: Axis::new(-0.012, 0.012, 0.002).unwrap(),
        theta: Some(Axis::new(-24.0 * deg, 24.0 * deg, 3.0 * deg).unwrap()),
    };
    let s = fig11_scenario();
    let full = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
    let layers_with_grasps = (0..l.layers()).filter(|&m| full.rows(m).iter().any(|r| r.contains('G'))).count();
    assert!(layers_with_grasps >= 6, "{layers_with_grasps} layers");
    for index in 0..l.len() {
        let (i, k, m) = l.coordinates(index);
        let face = i == 0 || k == 0 || m == 0 || i == l.x.count - 1 || k == l.y.count - 1 || m == l.layers() - 1;
        assert!(
            !(face && full.cells[index] == Outcome::Grasped),
            "permissible point on the lattice face: {:?}",
            l.pose(index)
        );
    }
    // The goal itself (origin, theta 0) is permissible.
    assert_eq!(full.cells[l.index_of(0, 0, 0).unwrap()], Outcome::Grasped);
    // With a margin of one block, adaptive evaluation reproduces every cell; without it, the permissible
    // ones, for fewer simulations (its scattered jams may swap with escapes: see `region` docs).
    let margin = evaluate(&s, &l, Method::Adaptive { block: 4, margin: 1 }, &no_control()).unwrap();
    assert_eq!(margin.cells, full.cells);
    let plain = evaluate(&s, &l, Method::ADAPTIVE, &no_control()).unwrap();
    let grasped = |r: &Region| r.cells.iter().map(|c| *c == Outcome::Grasped).collect::<Vec<_>>();
    assert_eq!(grasped(&plain), grasped(&full));
    assert!(plain.stats.simulated < full.stats.simulated, "{:?} vs {:?}", plain.stats, full.stats);
}

#[test]
fn results_are_the_same_for_any_number_of_threads() {
    let s = table1('d');
    let l = Lattice::planar(Axis::new(-0.02, 0.02, 0.001).unwrap(), Axis::new(-0.02, 0.02, 0.001).unwrap());
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            (
                evaluate(&s, &l, Method::Full, &no_control()).unwrap(),
                evaluate(&s, &l, Method::ADAPTIVE, &no_control()).unwrap(),
            )
        })
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(1), run(3));
}

#[test]
fn a_verdict_stops_at_the_first_failure_and_all_failures_match_the_region() {
    let s = table1('a');
    let ra = ErrorRegion::Disc { center: Vec2::zeros(), radius: 0.01 };
    let points = ra.lattice_points(0.0005, None);
    let full = region('a');
    let all = coverage::check(&s, &points, None, Mode::AllFailures, 64, &no_control()).unwrap();
    let from_region = coverage::check(&s, &points, Some(&full), Mode::AllFailures, 64, &no_control()).unwrap();
    assert!(!all.covered);
    assert_eq!(all.failures, from_region.failures);
    assert_eq!((from_region.simulated, from_region.looked_up), (0, points.len() as u64));
    let verdict = coverage::check(&s, &points, None, Mode::Verdict, 64, &no_control()).unwrap();
    assert!(!verdict.covered);
    assert_eq!(verdict.failures[0], all.failures[0]);
    assert!(verdict.simulated <= 64, "stopped within the first batch: {}", verdict.simulated);
    // Strategy (d) absorbs the whole R_a.
    assert!(coverage::check(&table1('d'), &points, None, Mode::Verdict, 64, &no_control()).unwrap().covered);
}

#[test]
fn a_cancelled_evaluation_stops_and_says_so() {
    let cancel = AtomicBool::new(true);
    let control = Control { cancel: &cancel, progress: &|_, _| {} };
    assert!(evaluate(&table1('a'), &fig9_lattice(), Method::Full, &control).is_err());
}

#[test]
fn a_region_evaluated_in_ranges_has_exactly_the_full_evaluations_cells_and_stats() {
    // A region job's lattice is spread over workers in ranges of points; put back together
    // they must be the full evaluation, point for point.
    let a = Axis::new(-0.02, 0.02, 0.001).unwrap();
    let lattice = Lattice::planar(a, a);
    let s = table1('a');
    let full = evaluate(&s, &lattice, Method::Full, &no_control()).unwrap();
    let (mut cells, mut simulated, mut prechecked) = (Vec::new(), 0, 0);
    for start in (0..lattice.len()).step_by(500) {
        let (part, stats) = grasplab_search::evaluate_range(&s, &lattice, start..start + 500, &no_control()).unwrap();
        assert_eq!(stats.total as usize, part.len());
        cells.extend(part);
        simulated += stats.simulated;
        prechecked += stats.prechecked;
    }
    assert_eq!(cells, full.cells);
    assert_eq!((simulated, prechecked), (full.stats.simulated, full.stats.prechecked));
}
