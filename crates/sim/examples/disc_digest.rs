//! Prints one line per disc-path run, every f64 in full (`{:?}`) precision: the Table I (a)–(d)
//! lattices, Fig. 4, and seeded random disc scenarios (chucks of 2–5 fingers, turning or not, and
//! straight-line hands), so that two builds of the disc path can be compared bit for bit with `diff`.
//! `cargo run --release -p grasplab-sim --example disc_digest > runs.txt`
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{NoObserver, Object, Params, Scenario, simulate_observed};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, Motion};
use grasplab_sim::shape::Shape;
use std::f64::consts::FRAC_PI_4;

/// SplitMix64: a small seeded generator, so that the random scenarios are the same on every build.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in `[lo, hi)`.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn scenario(radius: f64, finger_radius: f64, motion: Motion, pose: Pose, dt: f64) -> Scenario {
    let mut s = Scenario::new(Object::new(Shape::disc(radius).unwrap()), finger_radius, motion, pose).unwrap();
    s.dt = dt;
    s
}

fn print(label: &str, s: &Scenario) {
    let r = simulate_observed(s, &Params::default(), &mut NoObserver);
    let (p, q) = (s.initial_pose, r.final_pose);
    #[allow(clippy::print_stdout)]
    {
        println!(
            "{label} ({:?},{:?},{:?}) {:?} t={:?} pose=({:?},{:?},{:?}) steps={} evaluations={}",
            p.x, p.y, p.theta, r.outcome, r.time, q.x, q.y, q.theta, r.steps, r.evaluations
        );
    }
}

fn main() {
    // Table I: r_O = 10 mm, r_F = 5 mm, three fingers closing to r_O + r_F; the 121 × 121 lattice of
    // [-30, 30]² mm at 0.5 mm.
    let tables = [
        ("a", 0.03, -0.001875, 0.0),
        ("b", 0.02, -0.001875, 0.0),
        ("c", 0.03, -0.005625, FRAC_PI_4),
        ("d", 0.03, -0.001875, FRAC_PI_4),
    ];
    for (name, l0, l_dot, theta_dot) in tables {
        let chuck = Chuck::new(3, l0, l_dot, theta_dot, 0.015).unwrap();
        let s = scenario(0.01, 0.005, Motion::Chuck(chuck), Pose::IDENTITY, 1e-3);
        for k in -60..=60 {
            for i in -60..=60 {
                let pose = Pose::new(i as f64 * 0.0005, k as f64 * 0.0005, 0.0);
                print(&format!("table1-{name}"), &s.with_initial_pose(pose));
            }
        }
    }
    let chuck = Chuck::new(3, 0.03, -1.875e-3, FRAC_PI_4, 0.015).unwrap();
    print("fig4", &scenario(0.01, 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0), 1e-3));

    let mut rng = Rng(0x5eed_d15c);
    for n in 0..2000 {
        let dt = [1e-3, 2e-3, 5e-4][(rng.next() % 3) as usize];
        let pose = Pose::new(rng.range(-0.03, 0.03), rng.range(-0.03, 0.03), rng.range(-3.2, 3.2));
        let (r_o, r_f, motion) = if n % 4 == 3 {
            // A straight-line hand: each finger starts on a circle and heads for a point near the centre.
            let (r_o, r_f) = (rng.range(0.003, 0.02), rng.range(0.002, 0.008));
            let fingers = (0..2 + rng.next() % 3)
                .map(|_| {
                    let angle = rng.range(0.0, std::f64::consts::TAU);
                    let start = Vec2::new(angle.cos(), angle.sin()) * rng.range(0.02, 0.05);
                    let target = Vec2::new(rng.range(-0.01, 0.01), rng.range(-0.01, 0.01));
                    LinearFinger { start, velocity: (target - start).normalize() * rng.range(0.002, 0.02) }
                })
                .collect();
            (r_o, r_f, Motion::Linear(Linear::new(fingers, rng.range(0.5, 4.0)).unwrap()))
        } else {
            // A chuck; one in three does not turn.
            let (r_o, r_f) = (rng.range(0.003, 0.03), rng.range(0.002, 0.01));
            let fingers = 2 + (rng.next() % 4) as usize;
            let spread = rng.range(1.1, 3.0);
            let l_dot = rng.range(-0.006, -0.0005);
            let theta_dot = if n % 3 == 0 { 0.0 } else { rng.range(-1.6, 1.6) };
            let l_final = (r_o + r_f) * rng.range(0.9, 1.0);
            let chuck = Chuck::new(fingers, (r_o + r_f) * spread, l_dot, theta_dot, l_final).unwrap();
            (r_o, r_f, Motion::Chuck(chuck))
        };
        print(&format!("random-{n} r_o={r_o:?} r_f={r_f:?} dt={dt:?}"), &scenario(r_o, r_f, motion, pose, dt));
    }
}
