//! Counts, over the Table I (a) lattice of Fig. 9 (0.5 mm on ±30 mm) with fingertip friction, the
//! jammed cells, those proved wedged by a certificate, and those where no mode was found but no
//! certificate proved it (jammed, not wedged).
//! `cargo run -p grasplab-sim --example wedge_census -- 0.1 0.2 0.3 0.5`
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{FingerFriction, Object, Outcome, Scenario, simulate_at};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;

fn main() {
    for mu in std::env::args().skip(1).map(|a| a.parse::<f64>().expect("a friction coefficient")) {
        let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
        let mut s = Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY)
            .unwrap();
        s.finger_friction = FingerFriction::uniform(mu);
        let (mut jammed, mut wedged, mut unproved) = (0, 0, 0);
        for i in 0..=120 {
            for j in 0..=120 {
                let pose = Pose::new(-0.03 + 0.0005 * i as f64, -0.03 + 0.0005 * j as f64, 0.0);
                let r = simulate_at(&s, pose);
                jammed += usize::from(r.outcome == Outcome::Jammed);
                wedged += usize::from(r.wedged);
                unproved += usize::from(r.unproved_wedge);
            }
        }
        #[allow(clippy::print_stdout)]
        {
            println!("mu_c {mu}: jammed {jammed}, wedged (proved) {wedged}, unproved {unproved}");
        }
    }
}
