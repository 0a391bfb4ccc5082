//! One hand for a family of parts: the pruned, certified design agrees with brute force (every hand,
//! every part, an exhaustive search each, combined by the documented rule), and says which part no
//! hand can serve.

use grasplab_search::ErrorRegion;
use grasplab_search::design::{self, CandidateStatus, Design, DesignMethod, PartInfo, PartState};
use grasplab_search::no_control;
use grasplab_search::search::{MethodKind, Problem, Search, run, simulate_robustness};
use grasplab_search::strategy::{Dimension, MotionTemplate, Param, Space, TIME_TIE_TOLERANCE};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Scenario};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::{Polygon, Shape};
use proptest::prelude::*;

/// The lattice step of R_a's points and of the robustness regions (m): coarse, to keep tests quick.
const STEP: f64 = 0.0015;
/// Totals compared across the design and brute force agree to this relative difference.
const TOTAL_TOLERANCE: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Hand {
    fingers: usize,
    radius: f64,
    friction: f64,
}

#[derive(Debug, Clone)]
struct Part {
    shape: Shape,
    ra_radius: f64,
    weight: f64,
}

fn disc(radius: f64, ra_radius: f64, weight: f64) -> Part {
    Part { shape: Shape::disc(radius).unwrap(), ra_radius, weight }
}

/// A regular polygon of `n` vertices at `radius` from its centre, counter-clockwise.
fn regular(n: usize, radius: f64, ra_radius: f64, weight: f64) -> Part {
    let vertices = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new(radius * a.cos(), radius * a.sin())
        })
        .collect();
    Part { shape: Shape::Polygon(Polygon::new(vertices).unwrap()), ra_radius, weight }
}

fn space(l0_max: f64) -> Space {
    Space {
        dims: vec![
            Dimension::new(Param::LDot, -0.004, -0.002, 0.002).unwrap(),
            Dimension::new(Param::ThetaDot, 0.0, 0.4, 0.4).unwrap(),
            Dimension::new(Param::L0, 0.022, l0_max, 0.004).unwrap(),
        ],
    }
}

/// The search problem of a part for a hand, as a SearchSpec for it would give.
fn problem(part: &Part, hand: Hand, space: &Space) -> Problem {
    let l_final = match &part.shape {
        Shape::Disc { radius } => radius + hand.radius,
        Shape::Polygon(_) => hand.radius,
    };
    let chuck = Chuck::new(hand.fingers, 0.03, -0.002, 0.0, l_final).unwrap();
    let mut scenario =
        Scenario::new(Object::new(part.shape.clone()), hand.radius, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
    scenario = grasplab_search::calibration::with_friction(&scenario, hand.friction);
    let template = MotionTemplate::Chuck {
        theta0: Chuck::default_angles(hand.fingers),
        l0: None,
        l_dot: None,
        theta_dot: None,
        l_final,
    };
    let region = ErrorRegion::Disc { center: Vec2::zeros(), radius: part.ra_radius };
    Problem {
        scenario,
        template,
        space: space.clone(),
        ra_points: region.lattice_points(STEP, None),
        step: STEP,
        theta_step: None,
        ra_theta: None,
        models: Vec::new(),
    }
}

fn hands(fingers: &[usize], radii: &[f64]) -> Vec<Hand> {
    let mut out = Vec::new();
    for &f in fingers {
        for &r in radii {
            out.push(Hand { fingers: f, radius: r, friction: 0.0 });
        }
    }
    out
}

/// Runs a design of the family over the hands.
fn design(parts: &[Part], hands: &[Hand], space: &Space, method: DesignMethod) -> (Design, Vec<Vec<Search>>) {
    let kind = match method {
        DesignMethod::Active => MethodKind::Active,
        DesignMethod::Exhaustive => MethodKind::Exhaustive,
    };
    let mut searches: Vec<Vec<Search>> = hands
        .iter()
        .map(|&h| {
            parts
                .iter()
                .map(|p| {
                    let problem = problem(p, h, space);
                    let n = problem.space.len();
                    Search::new(problem, kind, 1, n)
                })
                .collect()
        })
        .collect();
    let bounds = searches.iter().map(|row| row.iter().map(design::lower_bound).collect()).collect();
    let info = parts
        .iter()
        .zip(&searches[0])
        .map(|(p, s)| PartInfo { weight: p.weight, ra_measure: s.problem().ra_points.len() as f64 * STEP * STEP })
        .collect();
    let mut d = Design::new(method, info, bounds);
    design::run(&mut d, &mut searches, &no_control(), &|| 0.0, &mut |_| {}).unwrap();
    (d, searches)
}

/// Brute force, written out: every (hand, part) searched exhaustively on its own; the smallest
/// weighted total wins; totals tied within the tie tolerance go to the largest smallest ratio of a
/// part's R_g (of its optimum) to its R_a, then to the first hand.
struct BruteForce {
    /// Per hand: its total, if every part is feasible.
    totals: Vec<Option<f64>>,
    /// Per hand, per part: the search.
    searches: Vec<Vec<Search>>,
    best: Option<usize>,
    evaluations: u64,
}

fn brute_force(parts: &[Part], hands: &[Hand], space: &Space) -> BruteForce {
    let mut evaluations = 0;
    let searches: Vec<Vec<Search>> = hands
        .iter()
        .map(|&h| {
            parts
                .iter()
                .map(|p| {
                    let problem = problem(p, h, space);
                    let n = problem.space.len();
                    let mut s = Search::new(problem, MethodKind::Exhaustive, 1, n);
                    run(&mut s, &no_control(), &|| 0.0, &mut |_| {}).unwrap();
                    evaluations += s.outcome().evaluations;
                    s
                })
                .collect()
        })
        .collect();
    let totals: Vec<Option<f64>> = searches
        .iter()
        .map(|row| {
            row.iter().zip(parts).try_fold(0.0, |sum, (s, p)| {
                let o = s.outcome().optimum?;
                Some(sum + p.weight * s.strategies()[o].time)
            })
        })
        .collect();
    let best_total = totals.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let tied: Vec<usize> = (0..hands.len())
        .filter(|&h| totals[h].is_some_and(|t| (t - best_total).abs() <= TIME_TIE_TOLERANCE * t))
        .collect();
    let best = if tied.len() <= 1 {
        tied.first().copied()
    } else {
        let robustness = |h: usize, evaluations: &mut u64| {
            let mut ratio = f64::INFINITY;
            for s in &searches[h] {
                let o = s.outcome().optimum.unwrap();
                let measure = match s.robustness().get(&o) {
                    Some(r) => r.0,
                    None => {
                        let (m, n) = simulate_robustness(s.problem(), &s.strategies()[o], &no_control()).unwrap();
                        *evaluations += n;
                        m
                    }
                };
                ratio = ratio.min(measure / (s.problem().ra_points.len() as f64 * STEP * STEP));
            }
            ratio
        };
        let mut best = tied[0];
        let mut best_ratio = robustness(best, &mut evaluations);
        for &h in &tied[1..] {
            let r = robustness(h, &mut evaluations);
            if r > best_ratio {
                (best, best_ratio) = (h, r);
            }
        }
        Some(best)
    };
    BruteForce { totals, searches, best, evaluations }
}

/// The design's answer agrees with brute force: the same best hand, total and per-part optimum
/// parameters and ties; every complete total equal; every pruned bound above the best; every hand it
/// calls infeasible infeasible by brute force too, naming a part that brute force finds infeasible.
fn assert_agrees(d: &Design, searches: &[Vec<Search>], reference: &BruteForce) {
    let outcome = d.outcome();
    assert!(outcome.certified);
    assert_eq!(outcome.best, reference.best, "the best hand");
    let best_total = reference.best.map(|b| reference.totals[b].unwrap());
    for (h, c) in outcome.candidates.iter().enumerate() {
        match c.status {
            CandidateStatus::Optimal | CandidateStatus::Feasible => {
                let (a, b) = (c.total.unwrap(), reference.totals[h].unwrap());
                assert!((a - b).abs() <= TOTAL_TOLERANCE * b, "hand {h}: total {a} against {b}");
            }
            CandidateStatus::Pruned => {
                let best = best_total.unwrap();
                assert!(c.bound > best, "hand {h}: pruned at {} though the best is {best}", c.bound);
                if let Some(t) = reference.totals[h] {
                    assert!(t >= c.bound * (1.0 - TOTAL_TOLERANCE), "hand {h}: bound {} above its total {t}", c.bound);
                }
            }
            CandidateStatus::Infeasible => {
                assert!(reference.totals[h].is_none(), "hand {h} is feasible by brute force");
                for &p in &c.infeasible_parts {
                    assert!(reference.searches[h][p].outcome().optimum.is_none(), "hand {h}, part {p}");
                }
            }
            CandidateStatus::Open => panic!("hand {h} left open"),
        }
    }
    if let Some(b) = reference.best {
        let c = &outcome.candidates[b];
        for (p, part) in c.parts.iter().enumerate() {
            let lone = &reference.searches[b][p];
            let expected = lone.outcome();
            let params = |s: &Search, i: usize| s.strategies()[i].params.clone();
            assert_eq!(part.state, PartState::Solved);
            assert_eq!(
                params(&searches[b][p], part.optimum.unwrap()),
                params(lone, expected.optimum.unwrap()),
                "part {p}'s optimum"
            );
            let ties: Vec<_> = part.ties.iter().map(|&i| params(&searches[b][p], i)).collect();
            let lone_ties: Vec<_> = expected.ties.iter().map(|&i| params(lone, i)).collect();
            assert_eq!(ties, lone_ties, "part {p}'s ties");
        }
    }
}

#[test]
fn a_small_family_gets_the_hand_and_optima_of_exhaustive_searches_one_by_one() {
    // Two discs of different radii and a regular hexagon; three and four fingers of two radii.
    let parts = [disc(0.010, 0.003, 1.0), disc(0.006, 0.002, 2.0), regular(6, 0.008, 0.002, 1.0)];
    let hands = hands(&[3, 4], &[0.004, 0.006]);
    let space = space(0.030);
    let reference = brute_force(&parts, &hands, &space);
    assert!(reference.best.is_some(), "the family has a feasible hand");
    let (active, searches) = design(&parts, &hands, &space, DesignMethod::Active);
    assert_agrees(&active, &searches, &reference);
    let (exhaustive, searches) = design(&parts, &hands, &space, DesignMethod::Exhaustive);
    assert_agrees(&exhaustive, &searches, &reference);
    assert!(exhaustive.outcome().candidates.iter().all(|c| c.status != CandidateStatus::Pruned));
    // The certified design spends fewer simulations than brute force.
    let spent = active.outcome().evaluations;
    assert!(spent < reference.evaluations, "{spent} simulations against brute force's {}", reference.evaluations);
}

#[test]
fn a_part_that_no_hand_serves_makes_every_candidate_infeasible_and_is_named() {
    // R_a far wider than any hand can centre: every strategy fails for the large disc (part 1).
    let parts = [disc(0.006, 0.002, 1.0), disc(0.010, 0.03, 1.0)];
    let hands = hands(&[3, 4], &[0.004]);
    let (d, _) = design(&parts, &hands, &space(0.026), DesignMethod::Active);
    let outcome = d.outcome();
    assert_eq!(outcome.best, None);
    assert!(outcome.certified);
    for c in &outcome.candidates {
        assert_eq!(c.status, CandidateStatus::Infeasible);
        assert_eq!(c.infeasible_parts, vec![1]);
        assert_eq!(c.total, None);
    }
}

#[test]
fn a_hand_whose_bound_exceeds_the_best_total_is_pruned_without_searching_its_parts() {
    // Slow closing only for thin fingers: with l0 fixed, T = (l0 - r_O - r_F)/|l_dot| is smallest for
    // the widest fingers; the space offers no strategy fast enough for thin fingers to compete.
    let parts = [disc(0.006, 0.001, 1.0)];
    let hands =
        vec![Hand { fingers: 3, radius: 0.006, friction: 0.0 }, Hand { fingers: 3, radius: 0.002, friction: 0.0 }];
    let space = Space {
        dims: vec![
            Dimension::new(Param::LDot, -0.004, -0.004, 0.001).unwrap(),
            Dimension::new(Param::ThetaDot, 0.0, 0.0, 0.1).unwrap(),
            Dimension::new(Param::L0, 0.02, 0.02, 0.002).unwrap(),
        ],
    };
    let (d, _) = design(&parts, &hands, &space, DesignMethod::Active);
    let outcome = d.outcome();
    assert_eq!(outcome.best, Some(0));
    assert_eq!(outcome.candidates[1].status, CandidateStatus::Pruned);
    assert_eq!(outcome.candidates[1].parts[0].state, PartState::NotSearched);
    assert_eq!(outcome.candidates[1].evaluations, 0);
    // (0.02 - 0.006 - 0.002) / 0.004 = 3 s against the best (0.02 - 0.006 - 0.006) / 0.004 = 2 s.
    approx::assert_relative_eq!(outcome.candidates[1].bound, 3.0, epsilon = 1e-9);
    approx::assert_relative_eq!(outcome.candidates[0].total.unwrap(), 2.0, epsilon = 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, failure_persistence: None, ..ProptestConfig::default() })]

    /// Pruning is sound: over random small families (disc sizes, R_a sizes, weights, finger radii),
    /// the design's best hand and its total equal brute force's.
    #[test]
    fn the_pruned_design_finds_the_brute_force_best_of_random_small_families(
        radii in proptest::collection::vec(0.004..0.011f64, 1..=2),
        ra in proptest::collection::vec(0.0..0.004f64, 2),
        weights in proptest::collection::vec(0.5..3.0f64, 2),
        finger_radii in proptest::collection::vec(0.003..0.007f64, 2),
        polygon in any::<bool>(),
    ) {
        let mut parts: Vec<Part> =
            radii.iter().enumerate().map(|(i, &r)| disc(r, ra[i], weights[i])).collect();
        if polygon {
            parts.push(regular(5, 0.007, ra[0].min(0.002), weights[1]));
        }
        let hands = hands(&[3, 4], &finger_radii);
        let space = space(0.026);
        let reference = brute_force(&parts, &hands, &space);
        let (active, searches) = design(&parts, &hands, &space, DesignMethod::Active);
        assert_agrees(&active, &searches, &reference);
    }
}

#[test]
fn hands_tied_on_the_total_are_measured_only_until_the_most_robust_is_known() {
    // Three hands with the same times; part 1 has two tied strategies for each. R_g measures (per
    // hand, part, strategy) are told from a table; R_a measures 1, so a ratio is the measure.
    use grasplab_search::design::{DesignAsk, PartSolution, Task, Verdict};
    let info = vec![PartInfo { weight: 1.0, ra_measure: 1.0 }; 2];
    let mut d = Design::new(DesignMethod::Active, info, vec![vec![1.0, 1.0]; 3]);
    let solved = |ties: Vec<usize>| PartSolution {
        verdict: Verdict::Solved { time: 1.0, ties, measured: Vec::new() },
        evaluations: 10,
        trials: 1,
        certified: true,
    };
    let measure = |hand: usize, part: usize, strategy: usize| match (hand, part, strategy) {
        (0, 0, 0) => 0.5,
        (1, 0, 0) => 0.9,
        (1, 1, 0) => 0.8,
        (1, 1, 1) => 0.7,
        (2, 0, 0) => 0.3,
        _ => 0.95,
    };
    let mut measured = Vec::new();
    loop {
        match d.ask() {
            DesignAsk::Search(Task { hand, part, .. }) => {
                d.tell_search(&Task { hand, part, limit: None }, solved(if part == 1 { vec![0, 1] } else { vec![0] }))
            }
            DesignAsk::Robustness { hand, part, strategy } => {
                measured.push((hand, part, strategy));
                d.tell_robustness(hand, part, strategy, measure(hand, part, strategy), 100);
            }
            DesignAsk::Done => break,
        }
    }
    let outcome = d.outcome();
    assert_eq!(outcome.best, Some(1));
    assert!(outcome.certified);
    approx::assert_relative_eq!(outcome.candidates[1].robustness.unwrap(), 0.8);
    // Hands 0 and 2 lose on their part 0 alone (0.5 and 0.3 < 0.8): their part 1 is never measured.
    measured.sort();
    assert_eq!(measured, vec![(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1), (2, 0, 0)]);
    assert_eq!(outcome.candidates[1].parts[1].optimum, Some(0));
    assert_eq!(outcome.candidates[0].status, CandidateStatus::Feasible);
    assert_eq!(outcome.evaluations, 6 * 10 + 5 * 100);
}
