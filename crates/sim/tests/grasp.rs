//! Grasp simulations (section III-C): the paper's Figs. 4 and 7, convergence as dt -> 0, penetration,
//! and every outcome a SimulationResult names.

use approx::assert_relative_eq;
use grasplab_sim::contact::finger_gap;
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{ContactForce, Object, Observer, Outcome, Params, Scenario, simulate, simulate_observed};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::{Polygon, Shape};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_4, PI};

/// Fig. 4: r_O = 0.01 m, r_F = 0.005 m, l_dot = −1.875e-3 m/s, theta_dot = pi/4 rad/s, l0 = 0.03 m,
/// object at (0.009, 0.01).
fn fig4() -> Scenario {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, FRAC_PI_4, 0.015).unwrap();
    Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0))
        .unwrap()
}

/// Fig. 7: a 0.06 × 0.02 m rectangle from (0.008, −0.002, −pi/18), four fingers on straight lines,
/// v_F1 = −v_F3 = (−0.004, 0.003), v_F2 = −v_F4 = (−0.007, 0.001) m/s from x_F1 = −x_F3 =
/// (0.03, −0.0225), x_F2 = −x_F4 = (0.0525, −0.0075) m, for 2.5 s, dt = 2e-3 s.
fn fig7_hand(duration: f64) -> Motion {
    let f1 = LinearFinger { start: Vec2::new(0.03, -0.0225), velocity: Vec2::new(-0.004, 0.003) };
    let f2 = LinearFinger { start: Vec2::new(0.0525, -0.0075), velocity: Vec2::new(-0.007, 0.001) };
    let f3 = LinearFinger { start: -f1.start, velocity: -f1.velocity };
    let f4 = LinearFinger { start: -f2.start, velocity: -f2.velocity };
    Motion::Linear(Linear::new(vec![f1, f2, f3, f4], duration).unwrap())
}

fn rectangle() -> Object {
    Object::new(Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap()))
}

fn fig7() -> Scenario {
    let mut s = Scenario::new(rectangle(), 0.005, fig7_hand(2.5), Pose::new(0.008, -0.002, -PI / 18.0)).unwrap();
    s.dt = 2e-3;
    s
}

#[test]
fn fig4_the_disc_is_pushed_into_the_three_finger_grasp_at_the_origin() {
    let r = simulate(&fig4());
    assert_eq!(r.outcome, Outcome::Grasped);
    // T = (l0 − (r_O + r_F)) / |l_dot| = 8 s.
    assert_relative_eq!(r.time, 8.0, epsilon = 1e-9);
    assert!(r.final_pose.translation().norm() < 1e-8, "{:?}", r.final_pose);
    // Frictionless fingers on a disc never turn it (section III-C): not even by rounding.
    assert!(r.final_pose.theta == 0.0, "theta {}", r.final_pose.theta);
}

#[test]
fn fig7_the_rectangle_ends_in_the_form_closure_grasp_of_fig5_when_the_fingers_stop_at_2_5_s() {
    let r = simulate(&fig7());
    assert_eq!(r.outcome, Outcome::Grasped);
    assert_relative_eq!(r.time, 2.5, epsilon = 1e-12);
    assert!(r.final_pose.translation().norm() < 1e-8, "{:?}", r.final_pose);
    assert!(r.final_pose.theta.abs() < 1e-7, "{:?}", r.final_pose);
}

/// The pose at the end of a shortened run (the object still being pushed) for a range of dt.
fn convergence(base: &Scenario, dts: &[f64]) -> Vec<f64> {
    let mut reference = base.clone();
    reference.dt = 1e-6;
    let exact = simulate(&reference).final_pose;
    dts.iter()
        .map(|&dt| {
            let mut s = base.clone();
            s.dt = dt;
            let p = simulate(&s).final_pose;
            (p.translation() - exact.translation()).norm() + (p.theta - exact.theta).abs() * 0.03
        })
        .collect()
}

#[test]
fn results_converge_as_the_time_step_goes_to_zero() {
    // Fig. 4 stopped at l = 0.02 m and Fig. 7 stopped at t = 2.0 s, both mid-push, so that the final pose
    // depends on the whole trajectory; the error against dt = 1e-6 must shrink with dt and stay within
    // 1% of the grasp tolerance at the paper's dt.
    let dts = [8e-3, 2e-3, 5e-4, 1.25e-4];
    let mut disc = fig4();
    disc.motion = Motion::Chuck(Chuck::new(3, 0.03, -1.875e-3, FRAC_PI_4, 0.02).unwrap());
    let mut rect = fig7();
    rect.motion = fig7_hand(2.0);
    for (name, scenario) in [("disc", disc), ("rectangle", rect)] {
        let errors = convergence(&scenario, &dts);
        // Errors fall with dt until they reach the nanometre floor of the event and contact tolerances.
        for pair in errors.windows(2) {
            assert!(pair[1] < pair[0] || pair[1] < 1e-8, "{name}: errors {errors:?} do not decrease");
        }
        assert!(errors[errors.len() - 1] < errors[0] / 10.0, "{name}: errors {errors:?}");
        assert!(errors[1] < 1e-6, "{name}: error {:e} at dt = 2e-3", errors[1]);
    }
}

#[test]
fn a_finger_overlapping_the_object_at_the_start_is_interference() {
    let r = simulate(&fig4().with_initial_pose(Pose::new(0.012, 0.018, 0.0)));
    assert_eq!(r.outcome, Outcome::Interference);
    assert_eq!((r.time, r.evaluations), (0.0, 0));
}

#[test]
fn a_disc_out_of_reach_escapes_without_a_single_pushing_solve() {
    let r = simulate(&fig4().with_initial_pose(Pose::new(0.2, 0.1, 0.0)));
    assert_eq!(r.outcome, Outcome::Escaped);
    assert_eq!(r.evaluations, 0);
    assert_eq!(r.final_pose, Pose::new(0.2, 0.1, 0.0));
}

#[test]
fn a_rectangle_squeezed_between_antipodal_fingers_off_the_goal_is_jammed() {
    let fingers = vec![
        LinearFinger { start: Vec2::new(0.05, 0.0), velocity: Vec2::new(-0.004, 0.0) },
        LinearFinger { start: Vec2::new(-0.05, 0.0), velocity: Vec2::new(0.004, 0.0) },
    ];
    let hand = Motion::Linear(Linear::new(fingers, 5.0).unwrap());
    let s = Scenario::new(rectangle(), 0.005, hand, Pose::new(0.0, 0.004, 0.0)).unwrap();
    let r = simulate(&s);
    assert_eq!(r.outcome, Outcome::Jammed);
    // The fingers meet the short edges after (0.05 − 0.03 − 0.005) / 0.004 = 3.75 s and stop there.
    assert_relative_eq!(r.time, 3.75, epsilon = 1e-6);
    assert_relative_eq!(r.final_pose.y, 0.004, epsilon = 1e-12);
}

#[test]
fn a_run_beyond_its_step_budget_is_a_timeout() {
    let r =
        simulate_observed(&fig4(), &Params { max_steps: 3, ..Params::default() }, &mut grasplab_sim::grasp::NoObserver);
    assert_eq!(r.outcome, Outcome::Timeout);
}

/// Records the smallest finger–object gap seen at every report.
struct GapObserver {
    shape: Shape,
    radius: f64,
    min_gap: f64,
    samples: usize,
    negative_force: bool,
    /// Dense samples between steps, or only the steps and events.
    dense: bool,
}

impl GapObserver {
    fn new(s: &Scenario, dense: bool) -> Self {
        GapObserver {
            shape: s.object.shape().clone(),
            radius: s.finger_radius,
            min_gap: f64::INFINITY,
            samples: 0,
            negative_force: false,
            dense,
        }
    }
}

impl Observer for GapObserver {
    fn sample_interval(&self) -> Option<f64> {
        self.dense.then_some(0.01)
    }
    fn record(&mut self, _t: f64, pose: Pose, fingers: &[Vec2], contacts: &[ContactForce]) {
        self.samples += 1;
        for f in fingers {
            self.min_gap = self.min_gap.min(finger_gap(&self.shape, &pose, *f, self.radius));
        }
        self.negative_force |= contacts.iter().any(|c| c.force < 0.0);
    }
}

#[test]
fn observing_a_run_does_not_change_its_result() {
    for s in [fig4(), fig7()] {
        let mut obs = GapObserver::new(&s, true);
        assert_eq!(simulate_observed(&s, &Params::default(), &mut obs), simulate(&s));
        assert!(obs.samples > 100);
    }
}

/// Initial poses from which a finger of the Fig. 7 hand once ended up inside the rectangle, by up to
/// 1.9 mm at an accepted step (the property test below drew such a pose in about 0.05 % of its cases).
/// In the worst pose one accepted step from t = 1.437 s to 1.478 s turned the rectangle by 0.39 rad
/// and moved it 9 mm with fingers 3 and 4 in contact, and finger 3 ended 1.9 mm inside: the step's
/// travel bound counted only the fingers out of contact, so nothing stopped a finger on an edge from
/// sliding past that edge's corner in one step. Now every finger in contact travels at most its
/// distance to the nearest corner plus a quarter of the smaller radius per step, and the object turns
/// at most `MAX_TURN`.
#[test]
fn fingers_never_tunnel_into_the_fig7_rectangle_from_the_poses_where_they_once_did() {
    for (x, y, theta) in [
        (-0.008746821244150622, -0.003842750930618152, -0.37043523902138487),
        (0.005554894464208835, 0.008055480980183284, -0.05518101539078228),
        (-0.005910214166187416, -0.0014155206809424307, -0.060778995131801204),
        (-0.008204715877768316, 0.00033208692195416643, -0.2609044982529847),
        // Jammed between two fingers from opposite sides, where one step's end overlapped by 2.4e-7 m.
        (-0.011323634118046618, -0.006640049307239109, -0.10286845457353472),
    ] {
        let s = fig7().with_initial_pose(Pose::new(x, y, theta));
        let mut steps = GapObserver::new(&s, false);
        let r = simulate_observed(&s, &Params::default(), &mut steps);
        assert!(
            steps.min_gap >= -1e-8 * s.dt / 1e-3 * 2.0,
            "from ({x}, {y}, {theta}): min gap {:e} ({r:?})",
            steps.min_gap
        );
    }
}

/// A 20 × 10 mm rectangle at (1, 1) mm and 0.1 rad under three 1 mm chuck fingers closing at
/// 1.875 mm/s from 30 mm to `l_final`, turning at `rate`.
fn fast_hand(rate: f64, l_final: f64) -> Scenario {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, rate, l_final).unwrap();
    let rect = Object::new(Shape::Polygon(Polygon::rectangle(0.02, 0.01).unwrap()));
    Scenario::new(rect, 0.001, Motion::Chuck(chuck), Pose::new(0.001, 0.001, 0.1)).unwrap()
}

/// A hand turning at 1000 rad/s takes short safe steps in free flight (its fingers move at 20-30 m/s),
/// so the free phase outlasts one batch of advancement steps. The finger nearest the object when the
/// batch ran out was taken for a contact though it was centimetres away, and the hand was
/// reported jammed after one to three steps with the pose unchanged.
#[test]
fn a_hand_turning_at_1000_rad_s_that_never_reaches_the_rectangle_never_pushes_it() {
    // The farthest corner is 11.2 mm + 1.4 mm from the origin: fingers stopping at 20 mm never touch.
    for rate in [1000.0, -1000.0] {
        let s = fast_hand(rate, 0.02);
        let r = simulate(&s);
        assert_eq!(r.evaluations, 0, "rate {rate}: {r:?}");
        assert_eq!(r.final_pose, s.initial_pose, "rate {rate}");
        assert_eq!(r.outcome, Outcome::Escaped, "rate {rate}");
    }
}

#[test]
fn a_rectangle_under_a_hand_turning_at_1000_rad_s_is_swept_out_as_at_moderate_rates() {
    for rate in [100.0, 1000.0] {
        let r = simulate(&fast_hand(rate, 0.005));
        assert_eq!(r.outcome, Outcome::Escaped, "rate {rate}: {r:?}");
        assert!(r.final_pose.translation().norm() > 0.01, "rate {rate}: {r:?}");
    }
}

/// A non-convex T-shaped part (60 mm wide, a 20 × 12 mm stem) under the Fig. 7 hand: fingers meet
/// its notches and corners.
fn t_part() -> Scenario {
    let t = Polygon::new(
        [
            (-0.03, 0.0),
            (-0.01, 0.0),
            (-0.01, -0.012),
            (0.01, -0.012),
            (0.01, 0.0),
            (0.03, 0.0),
            (0.03, 0.01),
            (-0.03, 0.01),
        ]
        .map(|(x, y)| Vec2::new(x, y))
        .to_vec(),
    )
    .unwrap();
    Scenario { object: Object::new(Shape::Polygon(t)), ..fig7() }
}

/// A pose from which the projection onto the contacts pushed a clear finger into the T: finger 3 at
/// a corner of the T's notch with two contacts, finger 2 pushing, and closing their drift of 1.4e-8 m
/// (an ill-conditioned Gauss–Newton step) moved the pose by 6e-6 m and left finger 0, 5.5e-6 m clear
/// before, 3.9e-7 m inside. An accepted step's projection must leave no finger inside.
#[test]
fn the_projection_onto_the_contacts_never_pushes_a_clear_finger_into_the_t_part() {
    let s = t_part().with_initial_pose(Pose::new(-0.00848787973490054, -0.003850702671523774, -0.3881988464444862));
    let mut steps = GapObserver::new(&s, false);
    let r = simulate_observed(&s, &Params::default(), &mut steps);
    assert!(steps.min_gap >= -1e-8 * s.dt / 1e-3 * 2.0, "min gap {:e} ({r:?})", steps.min_gap);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// No penetration accumulates: from random initial poses the fingers never overlap the object by
    /// more than the contact tolerance (10 local tolerances, 1e-8 m at dt = 1e-3 s) at any step or
    /// event. Trajectory samples inside a step are single re-integrated steps without error control of
    /// their own; where a contact switches on or off inside the step (a finger meeting a notch of the
    /// T) they may overlap by more, bounded here by 1e-5 m (a tenth of the grasp tolerance).
    #[test]
    fn fingers_never_penetrate_the_object_beyond_the_contact_tolerance(
        x in -0.012..0.012f64, y in -0.012..0.012f64, theta in -0.4..0.4f64, kind in 0..3u8,
    ) {
        let base = match kind {
            0 => fig4(),
            1 => fig7(),
            _ => t_part(),
        };
        let s = base.with_initial_pose(Pose::new(x, y, theta));
        let (mut steps, mut dense) = (GapObserver::new(&s, false), GapObserver::new(&s, true));
        let r = simulate_observed(&s, &Params::default(), &mut steps);
        simulate_observed(&s, &Params::default(), &mut dense);
        if r.outcome != Outcome::Interference {
            prop_assert!(steps.min_gap >= -1e-8 * s.dt / 1e-3 * 2.0, "min gap {:e} at steps ({:?})", steps.min_gap, r);
            prop_assert!(dense.min_gap >= -1e-5, "min gap {:e} between steps ({:?})", dense.min_gap, r);
            prop_assert!(dense.samples > 10);
            prop_assert!(!steps.negative_force && !dense.negative_force);
        }
    }
}
