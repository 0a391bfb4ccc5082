//! The specialised path of a frictionless, uniformly loaded disc against the general integrator: the
//! same outcome, time and final pose (to [`SAME_RESULT`]) and the same steps, on random scenarios and
//! on every cell of the paper's Table I lattices.

use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{NoObserver, Object, Outcome, Params, Scenario, SimResult, simulate_observed};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::Shape;
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_4;

/// The largest difference (s, m) allowed between the two paths' times and final positions. They take
/// the same steps by the same operations, so on every case tried they agree to the last bit; this is
/// the bound the disc path promises.
const SAME_RESULT: f64 = 1e-12;

fn both(s: &Scenario) -> (SimResult, SimResult) {
    let fast = simulate_observed(s, &Params::default(), &mut NoObserver);
    let general = simulate_observed(s, &Params::general(), &mut NoObserver);
    (fast, general)
}

/// Whether the two results agree as the disc path promises: outcome, time, final pose within
/// [`SAME_RESULT`], and the same steps and evaluations.
fn agree(fast: &SimResult, general: &SimResult) -> bool {
    fast.outcome == general.outcome
        && (fast.time - general.time).abs() <= SAME_RESULT
        && (fast.final_pose.translation() - general.final_pose.translation()).norm() <= SAME_RESULT
        && (fast.final_pose.theta - general.final_pose.theta).abs() <= SAME_RESULT
        && (fast.steps, fast.evaluations, fast.wedged) == (general.steps, general.evaluations, general.wedged)
}

fn disc_scenario(radius: f64, finger_radius: f64, motion: Motion, pose: Pose, dt: f64) -> Scenario {
    let mut s = Scenario::new(Object::new(Shape::disc(radius).unwrap()), finger_radius, motion, pose).unwrap();
    s.dt = dt;
    s
}

/// Table I: r_O = 10 mm, r_F = 5 mm, three fingers from l0 at l_dot and theta_dot, closing to r_O + r_F.
fn table1(l0: f64, l_dot: f64, theta_dot: f64) -> Scenario {
    let chuck = Chuck::new(3, l0, l_dot, theta_dot, 0.015).unwrap();
    disc_scenario(0.01, 0.005, Motion::Chuck(chuck), Pose::IDENTITY, 1e-3)
}

#[test]
fn fig4_takes_the_disc_path_to_the_general_paths_result_bit_for_bit() {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, FRAC_PI_4, 0.015).unwrap();
    let s = disc_scenario(0.01, 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0), 1e-3);
    let (fast, general) = both(&s);
    assert_eq!(fast, general);
    assert_eq!(fast.outcome, Outcome::Grasped);
    // The README's SimulationResult of examples/fig4-disc.json.
    assert_eq!((fast.steps, fast.evaluations), (35, 220));
}

#[test]
fn every_cell_of_the_table1_lattices_has_the_general_paths_outcome_on_the_disc_path() {
    // Table I (a)-(d), examples/table1-{a,b,c,d}.json: the 121 × 121 lattice of [-30, 30]² mm at 0.5 mm.
    let tables = [
        ("a", table1(0.03, -0.001875, 0.0)),
        ("b", table1(0.02, -0.001875, 0.0)),
        ("c", table1(0.03, -0.005625, FRAC_PI_4)),
        ("d", table1(0.03, -0.001875, FRAC_PI_4)),
    ];
    for (name, s) in &tables {
        let mut grasped = 0;
        for k in -60..=60 {
            for i in -60..=60 {
                let pose = Pose::new(i as f64 * 0.0005, k as f64 * 0.0005, 0.0);
                let (fast, general) = both(&s.with_initial_pose(pose));
                assert!(agree(&fast, &general), "table {name}, cell ({i}, {k}): {fast:?} vs {general:?}");
                grasped += usize::from(fast.outcome == Outcome::Grasped);
            }
        }
        assert!(grasped > 100, "table {name}: {grasped} cells grasped");
    }
}

#[test]
fn table1_c_cell_minus_1_9_mm_is_grasped_at_dt_1e_3_and_escapes_at_2e_3_on_both_paths() {
    // The unstable squeeze between two antipodal fingers: at dt = 1e-3 s the disc stays pinned and is
    // carried to the centre, at other steps it squeezes out. The disc path reproduces the general
    // path's answer at each step, whichever it is; it does not settle which is right.
    let mut s = table1(0.03, -0.005625, FRAC_PI_4).with_initial_pose(Pose::new(-0.001, 0.009, 0.0));
    for (dt, outcome) in [(1e-3, Outcome::Grasped), (2e-3, Outcome::Escaped)] {
        s.dt = dt;
        let (fast, general) = both(&s);
        assert!(agree(&fast, &general), "dt {dt}: {fast:?} vs {general:?}");
        assert_eq!(fast.outcome, outcome, "dt {dt}");
    }
}

#[test]
fn an_observed_run_or_a_frictional_one_keeps_the_general_path() {
    // A disc with fingertip friction turns, which the disc path cannot do: the default parameters must
    // give exactly the general integrator's result.
    let chuck = Chuck::new(3, 0.03, -1.875e-3, FRAC_PI_4, 0.015).unwrap();
    let mut s = disc_scenario(0.01, 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0), 1e-3);
    s.finger_friction = grasplab_sim::grasp::FingerFriction::uniform(0.1);
    let (fast, general) = both(&s);
    assert_eq!(fast, general);
    assert!(fast.final_pose.theta != 0.0);
}

fn chuck_motion() -> impl Strategy<Value = (f64, f64, Motion)> {
    (0.003..0.03f64, 0.002..0.01f64, 2..=5usize, 1.1..3.0f64, -0.006..-0.0005f64, -1.6..1.6f64, 0.9..1.0f64).prop_map(
        |(r_o, r_f, n, spread, l_dot, theta_dot, close)| {
            let l_final = (r_o + r_f) * close.max(0.0);
            let chuck = Chuck::new(n, (r_o + r_f) * spread, l_dot, theta_dot, l_final).unwrap();
            (r_o, r_f, Motion::Chuck(chuck))
        },
    )
}

fn linear_motion() -> impl Strategy<Value = (f64, f64, Motion)> {
    let finger = (0.0..std::f64::consts::TAU, 0.02..0.05f64, -0.01..0.01f64, -0.01..0.01f64, 0.002..0.02f64);
    (0.003..0.02f64, 0.002..0.008f64, prop::collection::vec(finger, 2..=4), 0.5..4.0f64).prop_map(
        |(r_o, r_f, fingers, duration)| {
            // Each finger starts on a circle and heads for a random point near the centre.
            let fingers = fingers
                .into_iter()
                .map(|(angle, distance, tx, ty, speed)| {
                    let start = Vec2::new(angle.cos(), angle.sin()) * distance;
                    let heading = (Vec2::new(tx, ty) - start).normalize();
                    LinearFinger { start, velocity: heading * speed }
                })
                .collect();
            (r_o, r_f, Motion::Linear(Linear::new(fingers, duration).unwrap()))
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn the_disc_path_agrees_with_the_general_integrator_on_random_scenarios(
        (r_o, r_f, motion) in prop_oneof![chuck_motion(), linear_motion()],
        (x, y, theta) in (-0.03..0.03f64, -0.03..0.03f64, -3.2..3.2f64),
        dt in prop_oneof![Just(1e-3), Just(2e-3), Just(5e-4)],
    ) {
        let s = disc_scenario(r_o, r_f, motion, Pose::new(x, y, theta), dt);
        let (fast, general) = both(&s);
        prop_assert!(agree(&fast, &general), "{:?} vs {:?}", fast, general);
    }
}
