use grasplab_search::{Axis, Lattice, Method, evaluate, no_control};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{FingerFriction, Object, Scenario};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;
fn main() {
    let td: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let mu: f64 = std::env::args().nth(2).unwrap().parse().unwrap();
    let step: f64 = std::env::args().nth(3).unwrap().parse().unwrap();
    let chuck = Chuck::new(3, 0.03, -1.875e-3, td, 0.015).unwrap();
    let mut s =
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
    s.finger_friction = FingerFriction::uniform(mu);
    let a = Axis::new(-0.03, 0.03, step).unwrap();
    let t0 = std::time::Instant::now();
    let r = evaluate(&s, &Lattice::planar(a, a), Method::Full, &no_control()).unwrap();
    println!("{} in {:?}", r.permissible(), t0.elapsed());
}
