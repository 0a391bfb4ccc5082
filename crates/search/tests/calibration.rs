//! Calibration from bench trials: trials made by the simulator at a friction the test
//! hides are recovered, with and without flipped labels; the confidence set covers the truth about as
//! often as its level says; uninformative and contradictory trials are reported honestly.

use grasplab_search::calibration::{
    Group, Observation, Settings, calibrate, chi_squared_1_quantile, profile_log_likelihood, with_friction,
};
use grasplab_search::no_control;
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Object, Outcome, Params, Scenario, simulate_at_with};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;
use rand::{RngExt, SeedableRng};

/// Table I (a): a chuck of three fingers closing radially on a disc of radius 10 mm.
fn table1_a() -> Scenario {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
    Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap()
}

/// Bench poses on a `step` grid over [-half, half]² (as the paper's 2 mm bench grid).
fn bench_poses(half: f64, step: f64) -> Vec<Pose> {
    let n = (half / step).round() as i64;
    (-n..=n).flat_map(|i| (-n..=n).map(move |k| Pose::new(i as f64 * step, k as f64 * step, 0.0))).collect()
}

/// Trials made by the simulator at `mu`, each label flipped with probability `flip`.
fn trials(scenario: &Scenario, mu: f64, poses: &[Pose], flip: f64, seed: u64) -> Vec<Observation> {
    let truth = with_friction(scenario, mu);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    poses
        .iter()
        .filter_map(|&pose| {
            let outcome = simulate_at_with(&truth, &Params::outcome_only(), pose).outcome;
            (outcome != Outcome::Interference).then(|| {
                let success = outcome == Outcome::Grasped;
                Observation { pose, success: success != (rng.random::<f64>() < flip) }
            })
        })
        .collect()
}

#[test]
fn the_chi_squared_quantile_and_the_profile_likelihood_match_their_closed_forms() {
    // chi²_1(0.95) = 1.959964² = 3.841459; chi²_1(0.99) = 6.634897.
    assert!((chi_squared_1_quantile(0.95) - 3.841_458_820_694).abs() < 1e-9);
    assert!((chi_squared_1_quantile(0.99) - 6.634_896_601_021).abs() < 1e-9);
    // No mismatch: L = 0; half mismatched: n ln(1/2).
    assert!(profile_log_likelihood(0, 100) == 0.0);
    assert!((profile_log_likelihood(50, 100) - 100.0 * 0.5f64.ln()).abs() < 1e-12);
    let p: f64 = 0.05;
    assert!((profile_log_likelihood(5, 100) - 100.0 * (p * p.ln() + (1.0 - p) * (1.0 - p).ln())).abs() < 1e-12);
}

#[test]
fn a_hidden_fingertip_friction_is_recovered_from_clean_and_from_noisy_bench_trials() {
    let scenario = table1_a();
    let poses = bench_poses(0.016, 0.002);
    let settings = Settings { grid: 21, ..Settings::default() };
    for (truth, flip, within) in [(0.3, 0.0, 0.02), (0.3, 0.05, 0.08), (0.12, 0.05, 0.08)] {
        let observations = trials(&scenario, truth, &poses, flip, 7);
        let groups = [Group { scenario: scenario.clone(), observations }];
        let c = calibrate(&groups, &settings, &no_control()).unwrap();
        assert!((c.estimate - truth).abs() <= within, "truth {truth}, flip {flip}: estimate {}", c.estimate);
        assert!(c.confidence.0 <= truth && truth <= c.confidence.1, "truth {truth}: {:?}", c.confidence);
        assert!(c.identified);
        // The label noise found is about the one put in; the fitted model beats frictionless tips.
        assert!((c.label_noise - flip).abs() <= 0.03, "flip {flip}: noise {}", c.label_noise);
        let errors = |m: &grasplab_search::agreement::Confusion| m.false_positive + m.false_negative;
        assert!(errors(&c.after) < errors(&c.before), "{:?} vs {:?}", c.after, c.before);
        assert!(c.cross_validated_accuracy.unwrap() >= 0.9 - flip, "{:?}", c.cross_validated_accuracy);
    }
}

#[test]
fn the_confidence_set_covers_the_truth_about_as_often_as_its_level() {
    // 20 benches of 5 % flipped labels at mu_c = 0.3: the 95 % set should miss it about once; fewer
    // than 15 covering would mean the set is far too narrow.
    let scenario = table1_a();
    let poses = bench_poses(0.014, 0.002);
    let settings = Settings { grid: 11, tolerance: 5e-3, folds: 0, ..Settings::default() };
    let covered = (0..20)
        .filter(|&seed| {
            let groups =
                [Group { scenario: scenario.clone(), observations: trials(&scenario, 0.3, &poses, 0.05, seed) }];
            let c = calibrate(&groups, &settings, &no_control()).unwrap();
            c.confidence_set.iter().any(|&(a, b)| a - settings.tolerance <= 0.3 && 0.3 <= b + settings.tolerance)
        })
        .count();
    assert!(covered >= 15, "covered {covered} of 20");
}

#[test]
fn trials_that_do_not_depend_on_the_friction_give_the_whole_range_not_a_false_precision() {
    // Parts placed within 1 mm of the centre are grasped whatever the fingertips up to mu_c = 0.4 (from
    // about 0.49 even they wedge between two fingers): every mu_c of [0, 0.4] explains them, and the
    // calibration says it cannot tell.
    let scenario = table1_a();
    let poses = bench_poses(0.001, 0.0005);
    let observations = trials(&scenario, 0.3, &poses, 0.0, 1);
    assert!(observations.iter().all(|o| o.success));
    let settings = Settings { grid: 11, max: 0.4, ..Settings::default() };
    let c = calibrate(&[Group { scenario, observations }], &settings, &no_control()).unwrap();
    assert!(!c.identified, "{:?}", c.profile.iter().map(|p| (p.value, p.mismatches, p.compared)).collect::<Vec<_>>());
    assert_eq!(c.confidence, (0.0, 0.4));
    assert!(c.label_noise == 0.0, "{}", c.label_noise);
}

#[test]
fn the_same_pose_reported_both_ways_is_counted_as_contradictory_and_as_label_noise() {
    let scenario = table1_a();
    let poses = bench_poses(0.012, 0.003);
    let mut observations = trials(&scenario, 0.3, &poses, 0.0, 1);
    let twin = Observation { success: !observations[0].success, ..observations[0] };
    observations.push(twin);
    let c =
        calibrate(&[Group { scenario, observations }], &Settings { grid: 11, ..Settings::default() }, &no_control())
            .unwrap();
    assert_eq!(c.contradictory, 1);
    assert!(c.label_noise > 0.0);
    assert!(c.confidence.0 <= 0.3 && 0.3 <= c.confidence.1, "{:?}", c.confidence);
}

#[test]
fn the_centre_of_pressure_of_a_part_on_three_feet_is_recovered_from_its_bench_trials() {
    // A disc on three feet whose loads the bench does not know: its weight rests 2 mm right of where
    // equal loads would put it. Fitting the centre of pressure's X finds it, and the loads follow.
    use grasplab_search::calibration::{Parameter, three_feet_loads};
    use grasplab_sim::friction::Support;
    use grasplab_sim::geometry::Vec2;
    let feet = [Vec2::new(-0.006, -0.004), Vec2::new(0.006, -0.004), Vec2::new(0.0, 0.006)];
    let disc = Shape::disc(0.01).unwrap();
    let support = Support::points(&disc, &feet.map(|p| (p, 1.0))).unwrap();
    let mut scenario = table1_a();
    scenario.object = Object::with_support(disc, support);
    let parameter = Parameter::PressureCentre { axis: 0 };
    // Equal loads: the centroid of the feet, (0, -2/3 mm); along y = -2/3 mm the triangle spans ±4 mm.
    let (lo, hi) = parameter.admissible(&scenario).unwrap();
    assert!((lo + 0.004).abs() < 1e-12 && (hi - 0.004).abs() < 1e-12, "{lo} {hi}");
    let loads = three_feet_loads(&feet, Vec2::new(0.002, -0.002 / 3.0)).unwrap();
    assert!((loads.iter().sum::<f64>() - 1.0).abs() < 1e-12 && loads[1] > loads[0]);
    let truth = parameter.apply(&scenario, 0.002).unwrap();
    assert!((truth.object.support().centre_of_friction() - Vec2::new(0.002, -0.002 / 3.0)).norm() < 1e-12);
    let observations: Vec<Observation> = bench_poses(0.016, 0.002)
        .into_iter()
        .filter_map(|pose| {
            let outcome = simulate_at_with(&truth, &Params::outcome_only(), pose).outcome;
            (outcome != Outcome::Interference).then_some(Observation { pose, success: outcome == Outcome::Grasped })
        })
        .collect();
    let settings = Settings { parameter, min: -0.0035, max: 0.0035, grid: 15, tolerance: 7e-6, ..Settings::default() };
    let c = calibrate(&[Group { scenario, observations }], &settings, &no_control()).unwrap();
    assert!((c.estimate - 0.002).abs() < 5e-4, "estimate {}", c.estimate);
    assert!(c.confidence.0 <= 0.002 && 0.002 <= c.confidence.1, "{:?}", c.confidence);
    // Outside the triangle there is no model: such a range is refused.
    let wide = Settings { min: -0.005, ..settings };
    let groups = [Group { scenario: table1_a(), observations: Vec::new() }];
    assert!(calibrate(&groups, &wide, &no_control()).is_err());
}
