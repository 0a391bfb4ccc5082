//! Criterion benchmarks of region evaluation: Table I (a) over the Fig. 9 lattice (14 641 points),
//! full and adaptive. Each asserts its result before timing it.

use criterion::{Criterion, criterion_group, criterion_main};
use grasplab_search::{Axis, Lattice, Method, evaluate, no_control};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{FingerFriction, Object, Scenario};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
    let s =
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
    let a = Axis::new(-0.03, 0.03, 0.0005).unwrap();
    let l = Lattice::planar(a, a);
    let full = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
    assert_eq!(full.permissible(), 1736);
    let adaptive = evaluate(&s, &l, Method::ADAPTIVE, &no_control()).unwrap();
    assert_eq!(adaptive.cells, full.cells);
    let mut group = c.benchmark_group("table1_a_14641_points");
    group.sample_size(10);
    group.bench_function("full", |b| b.iter(|| evaluate(black_box(&s), &l, Method::Full, &no_control())));
    group.bench_function("adaptive", |b| b.iter(|| evaluate(black_box(&s), &l, Method::ADAPTIVE, &no_control())));
    // Fingertip friction mu_c = 0.3 (every grasp through the frictional mode enumeration): R_g shrinks.
    let mut sf = s.clone();
    sf.finger_friction = FingerFriction::uniform(0.3);
    let frictional = evaluate(&sf, &l, Method::Full, &no_control()).unwrap();
    assert!(frictional.permissible() > 0 && frictional.permissible() < full.permissible());
    group.bench_function("full_mu_0.3", |b| b.iter(|| evaluate(black_box(&sf), &l, Method::Full, &no_control())));
    group.finish();
}

criterion_group!(region, benches);
criterion_main!(region);
