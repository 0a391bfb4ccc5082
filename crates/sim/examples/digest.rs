//! Prints one line per general-path run of a fixed set of lattices (Table I (a)–(d) frictionless and
//! at mu_c 0.3, Table I (a) on the three feet at mu_c 0 and 0.2, Fig. 7 at three angles, frictionless
//! and at mu_c 0.1), so that two builds can be compared run by run with `diff`.
//! `cargo run -p grasplab-sim --example digest > runs.txt`
use grasplab_sim::friction::Support;
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{FingerFriction, NoObserver, Object, Params, Scenario, SimResult, simulate_observed};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;

#[path = "../benches/common/mod.rs"]
#[allow(dead_code, reason = "the shared scenarios include Fig. 4, which this digest does not run")]
mod common;
use common::fig7;

fn line(label: &str, s: &Scenario, r: &SimResult) -> String {
    let p = r.final_pose;
    let round = |v: f64| (v * 1e12).round() / 1e12;
    format!(
        "{label} ({:.4},{:.4},{:.4}) {:?} t={} pose=({},{},{}) steps={} evaluations={} wedged={}",
        s.initial_pose.x,
        s.initial_pose.y,
        s.initial_pose.theta,
        r.outcome,
        round(r.time),
        round(p.x),
        round(p.y),
        round(p.theta),
        r.steps,
        r.evaluations,
        r.wedged
    )
}

fn run(label: &str, s: &mut Scenario, poses: &[Pose]) {
    let params = Params::general();
    for pose in poses {
        s.initial_pose = *pose;
        let r = simulate_observed(s, &params, &mut NoObserver);
        #[allow(clippy::print_stdout)]
        {
            println!("{}", line(label, s, &r));
        }
    }
}

fn lattice(centre: Pose, half: f64, step: f64) -> Vec<Pose> {
    let n = (2.0 * half / step).round() as i64;
    let mut out = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            out.push(Pose::new(centre.x - half + step * i as f64, centre.y - half + step * j as f64, centre.theta));
        }
    }
    out
}

fn main() {
    let disc = || Shape::disc(0.01).unwrap();
    let table = [
        ("a", 0.03, -1.875e-3, 0.0),
        ("b", 0.02, -1.875e-3, 0.0),
        ("c", 0.03, -5.625e-3, 0.785),
        ("d", 0.03, -1.875e-3, 0.785),
    ];
    let poses = lattice(Pose::IDENTITY, 0.03, 0.002);
    for (name, l0, l_dot, theta_dot) in table {
        for mu in [0.0, 0.3] {
            let chuck = Chuck::new(3, l0, l_dot, theta_dot, 0.015).unwrap();
            let mut s = Scenario::new(Object::new(disc()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
            if mu > 0.0 {
                s.finger_friction = FingerFriction::uniform(mu);
            }
            run(&format!("table1-{name} mu={mu}"), &mut s, &poses);
        }
    }
    let r3 = 3.0_f64.sqrt() / 2.0;
    let feet =
        [(Vec2::new(0.0, 0.008), 0.5), (Vec2::new(-0.008 * r3, -0.004), 0.25), (Vec2::new(0.008 * r3, -0.004), 0.25)];
    for mu in [0.0, 0.2] {
        let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
        let object = Object::with_support(disc(), Support::points(&disc(), &feet).unwrap());
        let mut s = Scenario::new(object, 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
        if mu > 0.0 {
            s.finger_friction = FingerFriction::uniform(mu);
        }
        run(&format!("table1-a-feet mu={mu}"), &mut s, &poses);
    }
    for theta in [-0.1, -std::f64::consts::PI / 18.0, 0.1] {
        for mu in [0.0, 0.1] {
            let mut s = fig7();
            if mu > 0.0 {
                s.finger_friction = FingerFriction::uniform(mu);
            }
            run(&format!("fig7 mu={mu}"), &mut s, &lattice(Pose::new(0.008, -0.002, theta), 0.01, 0.001));
        }
    }
}
