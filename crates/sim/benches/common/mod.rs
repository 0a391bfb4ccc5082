//! The paper's two grasps as scenarios, shared by the benchmarks and the `profile_friction` example
//! (which names this file by path), so that both measure the same simulations.

use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Scenario};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::{Polygon, Shape};

/// Fig. 4: a disc of radius 10 mm from (9, 10) mm, three fingers on a chuck closing at 1.875 mm/s
/// while turning at pi/4 rad/s.
pub(crate) fn fig4() -> Scenario {
    let chuck = Chuck::new(3, 0.03, -1.875e-3, std::f64::consts::FRAC_PI_4, 0.015).unwrap();
    Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0))
        .unwrap()
}

/// Fig. 7: a 60 × 20 mm rectangle from (8, −2) mm and −10°, four fingers on straight lines.
pub(crate) fn fig7() -> Scenario {
    let f1 = LinearFinger { start: Vec2::new(0.03, -0.0225), velocity: Vec2::new(-0.004, 0.003) };
    let f2 = LinearFinger { start: Vec2::new(0.0525, -0.0075), velocity: Vec2::new(-0.007, 0.001) };
    let f3 = LinearFinger { start: -f1.start, velocity: -f1.velocity };
    let f4 = LinearFinger { start: -f2.start, velocity: -f2.velocity };
    let hand = Motion::Linear(Linear::new(vec![f1, f2, f3, f4], 2.5).unwrap());
    let rect = Object::new(Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap()));
    let mut s = Scenario::new(rect, 0.005, hand, Pose::new(0.008, -0.002, -std::f64::consts::PI / 18.0)).unwrap();
    s.dt = 2e-3;
    s
}
