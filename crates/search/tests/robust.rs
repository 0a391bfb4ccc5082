//! R_g under a set of models: the success-probability map counts the models that grasp
//! each point, the robust region is the points every model grasps, and R_a ⊆ R_g is required of each.

use grasplab_search::calibration::with_friction;
use grasplab_search::robust::{coverage_all, evaluate_models, sample};
use grasplab_search::{Axis, ErrorRegion, Lattice, Method, evaluate, no_control};
use grasplab_sim::Outcome;
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Scenario};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;

/// Table I (a) on a 1 mm lattice over ±20 mm.
fn table1_a() -> (Scenario, Lattice) {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
    let s =
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
    let a = Axis::new(-0.02, 0.02, 0.001).unwrap();
    (s, Lattice::planar(a, a))
}

#[test]
fn the_success_probability_counts_the_models_that_grasp_and_the_robust_region_is_their_intersection() {
    let (s, lattice) = table1_a();
    let models = sample(0.0, 0.3, 4);
    assert_eq!((models.len(), models[0], models[3]), (4, 0.0, 0.3));
    let r = evaluate_models(&s, &models, &lattice, Method::Full, &no_control()).unwrap();
    for (k, &mu) in models.iter().enumerate() {
        // Each model's region is that model's own R_g.
        let own = evaluate(&with_friction(&s, mu), &lattice, Method::Full, &no_control()).unwrap();
        assert_eq!(r.regions[k].cells, own.cells);
    }
    for i in 0..lattice.len() {
        let grasping = r.regions.iter().filter(|g| g.cells[i] == Outcome::Grasped).count() as u32;
        assert_eq!(r.successes[i], grasping);
        assert_eq!(r.robust.cells[i] == Outcome::Grasped, grasping == models.len() as u32);
    }
    // The robust region lies in every model's region, and friction shrinks Table I (a): here the
    // robust region is the mu_c = 0.3 one.
    let smallest = r.regions.iter().map(|g| g.permissible()).min().unwrap();
    assert!(r.robust.permissible() <= smallest);
    assert!(r.robust.permissible() > 0 && r.robust.permissible() < r.regions[0].permissible());
}

#[test]
fn r_a_is_covered_under_a_model_set_only_when_every_model_covers_it() {
    let (s, lattice) = table1_a();
    // A 2 mm R_a about the origin: every model grasps it.
    let small = ErrorRegion::Disc { center: Vec2::zeros(), radius: 0.002 }.lattice_points(0.001, None);
    // A 5 mm R_a: frictionless fingertips cover it, mu_c = 0.3 does not.
    let large = ErrorRegion::Disc { center: Vec2::zeros(), radius: 0.005 }.lattice_points(0.001, None);
    let r = evaluate_models(&s, &[0.0, 0.3], &lattice, Method::Full, &no_control()).unwrap();
    assert!(coverage_all(&s, &r, &small, 256, &no_control()).unwrap().covered);
    let frictionless = evaluate_models(&s, &[0.0], &lattice, Method::Full, &no_control()).unwrap();
    assert!(coverage_all(&s, &frictionless, &large, 256, &no_control()).unwrap().covered);
    let c = coverage_all(&s, &r, &large, 256, &no_control()).unwrap();
    assert!(!c.covered && !c.failures.is_empty());
    let mut positions: Vec<usize> = c.failures.iter().map(|f| f.0).collect();
    positions.dedup();
    assert_eq!(positions.len(), c.failures.len(), "each failing point once");
}
