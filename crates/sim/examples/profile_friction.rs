//! Runs one benchmark scenario N times (for instruction counts under callgrind).
//! `cargo run --release -p grasplab-sim --example profile_friction -- <fig4|fig7|fig11|table1a> <mu> <n>`
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{FingerFriction, Object, Scenario, simulate};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;

#[path = "../benches/common/mod.rs"]
mod common;
use common::{fig4, fig7};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mu: f64 = args[2].parse().unwrap();
    let n: usize = args[3].parse().unwrap();
    if args[1] == "table1a" {
        // A coarse sample of the Table I(a) lattice (every 3rd point of the Fig. 9 one).
        let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
        let mut s = Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY)
            .unwrap();
        if mu > 0.0 {
            s.finger_friction = FingerFriction::uniform(mu);
        }
        let mut counts = std::collections::BTreeMap::new();
        let mut digest = 0.0;
        for _ in 0..n {
            counts.clear();
            digest = 0.0;
            for i in 0..41 {
                for j in 0..41 {
                    let pose = Pose::new(-0.03 + 0.0015 * i as f64, -0.03 + 0.0015 * j as f64, 0.0);
                    let r = grasplab_sim::grasp::simulate_at(std::hint::black_box(&s), pose);
                    *counts.entry(format!("{:?}", r.outcome)).or_insert(0) += 1;
                    digest += r.final_pose.x + 2.0 * r.final_pose.y + 3.0 * r.final_pose.theta + r.time;
                }
            }
        }
        #[allow(clippy::print_stdout)]
        {
            println!("{counts:?} digest={digest:?}");
        }
        return;
    }
    if args[1] == "fig11" {
        // A coarse sample of the Fig. 11 lattice (every 5th x and y, every 5th angle), as the region
        // runs it: the outcome only.
        let mut s = fig7();
        if mu > 0.0 {
            s.finger_friction = FingerFriction::uniform(mu);
        }
        let params = grasplab_sim::grasp::Params::outcome_only();
        let mut counts = std::collections::BTreeMap::new();
        for _ in 0..n {
            counts.clear();
            for i in 0..11 {
                for j in 0..6 {
                    for k in 0..11 {
                        let pose = Pose::new(
                            -0.025 + 0.005 * i as f64,
                            -0.012 + 0.005 * j as f64,
                            (-25.0 + 5.0 * k as f64).to_radians(),
                        );
                        let r = grasplab_sim::grasp::simulate_at_with(std::hint::black_box(&s), &params, pose);
                        *counts.entry(format!("{:?}", r.outcome)).or_insert(0) += 1;
                    }
                }
            }
        }
        #[allow(clippy::print_stdout)]
        {
            println!("{counts:?}");
        }
        return;
    }
    let mut s = if args[1] == "fig7" { fig7() } else { fig4() };
    if mu > 0.0 {
        s.finger_friction = FingerFriction::uniform(mu);
    }
    // n simulations in 10 batches; the fastest batch's mean time per simulation is reported (the least
    // disturbed by other load on the machine).
    let mut last = None;
    let mut best = f64::INFINITY;
    let batch = n.div_ceil(10);
    let mut done = 0;
    while done < n {
        let start = std::time::Instant::now();
        let k = batch.min(n - done);
        for _ in 0..k {
            last = Some(simulate(std::hint::black_box(&s)));
        }
        best = best.min(start.elapsed().as_secs_f64() / k as f64);
        done += k;
    }
    let r = last.unwrap();
    #[allow(clippy::print_stderr)]
    {
        eprintln!("{:.2} us per simulation (fastest of 10 batches)", best * 1e6);
    }
    #[allow(clippy::print_stdout)]
    {
        println!(
            "{:?} t={:?} pose=({:?},{:?},{:?}) steps={} evals={} ambiguous={} wedged={}",
            r.outcome,
            r.time,
            r.final_pose.x,
            r.final_pose.y,
            r.final_pose.theta,
            r.steps,
            r.evaluations,
            r.ambiguous,
            r.wedged
        );
    }
}
