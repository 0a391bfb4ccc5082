//! The optimal robust grasping strategy (section V): the paper's optimum, agreement of every method,
//! the structure the active search relies on, and ask/tell replay.

// The space is written as in section V-C, with pi/2 and pi/12 to ten decimals.
#![allow(clippy::approx_constant)]

use grasplab_search::ErrorRegion;
use grasplab_search::no_control;
use grasplab_search::search::{
    Ask, MethodKind, Oracle, Pending, Problem, Search, Status, TrialOutcome, replay_trial, run, simulate_robustness,
    simulate_trial,
};
use grasplab_search::strategy::{Dimension, MotionTemplate, Param, Space};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{Object, Scenario, simulate_at};
use grasplab_sim::motion::{Chuck, Motion};
use grasplab_sim::shape::Shape;
use std::f64::consts::{FRAC_PI_2, PI};

/// Section V-C: r_O = 0.01 m, r_F = 0.005 m, R_a the disc of radius `ra` about the origin, the space of
/// `dims`.
fn problem(ra: f64, dims: Vec<Dimension>) -> Problem {
    let chuck = Chuck::new(3, 0.03, -0.002, 0.0, 0.015).unwrap();
    let scenario =
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap();
    let template = MotionTemplate::Chuck {
        theta0: Chuck::default_angles(3),
        l0: None,
        l_dot: None,
        theta_dot: None,
        l_final: 0.015,
    };
    let region = ErrorRegion::Disc { center: Vec2::zeros(), radius: ra };
    Problem {
        scenario,
        template,
        space: Space { dims },
        ra_points: region.lattice_points(0.0005, None),
        step: 0.0005,
        theta_step: None,
        ra_theta: None,
        models: Vec::new(),
    }
}

fn paper_space() -> Vec<Dimension> {
    vec![
        Dimension::new(Param::LDot, -0.003, -0.001, 0.0002).unwrap(),
        Dimension::new(Param::ThetaDot, 0.0, 1.5707963268, 0.2617993878).unwrap(),
        Dimension::new(Param::L0, 0.02, 0.04, 0.002).unwrap(),
    ]
}

fn solve(p: &Problem, method: MethodKind, seed: u64) -> Search {
    let mut s = Search::new(p.clone(), method, seed, p.space.len());
    run(&mut s, &no_control(), &|| 0.0, &mut |_| {}).unwrap();
    s
}

fn params(s: &Search, i: usize) -> Vec<(Param, f64)> {
    s.strategies()[i].params.clone()
}

#[test]
fn the_active_search_finds_the_papers_optimum_within_ten_trials_and_certifies_it() {
    // Section V-C: l_dot = −0.003 m/s, theta_dot = pi/2 rad/s, l0 = 0.026 m, T = 3.67 s (the paper's
    // search needed 21 trials). Every faster strategy overlaps R_a at t = 0 and is pre-checked.
    let p = problem(0.01, paper_space());
    let s = solve(&p, MethodKind::Active, 1);
    let o = s.outcome();
    let best = o.optimum.expect("a feasible strategy");
    assert_eq!(params(&s, best), vec![(Param::LDot, -0.003), (Param::ThetaDot, 1.5707963268), (Param::L0, 0.026)]);
    assert!((s.strategies()[best].time - 11.0 / 3.0).abs() < 1e-12);
    assert!(o.certified);
    assert!(s.trials().len() <= 10, "{} trials", s.trials().len());
    assert_eq!(o.trials_to_optimum, Some(s.trials().iter().find(|t| t.strategy == best).unwrap().index));
    // The tie over theta_dot at T = 3.67 s goes to the most robust strategy: the largest whole R_g.
    assert!(o.ties.len() > 1 && o.ties.contains(&best));
    let measure = |i: usize| s.robustness()[&i].0;
    assert!(o.ties.iter().all(|&t| measure(t) <= measure(best)));
    assert!(
        s.strategies()
            .iter()
            .filter(|st| st.params[2].1 < 0.025)
            .all(|st| st.precheck != grasplab_search::search::Precheck::Passed)
    );
}

#[test]
fn every_method_returns_the_exhaustive_optimum() {
    let dims = vec![
        Dimension::new(Param::LDot, -0.003, -0.001, 0.001).unwrap(),
        Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 8.0).unwrap(),
        Dimension::new(Param::L0, 0.024, 0.03, 0.002).unwrap(),
    ];
    let p = problem(0.006, dims);
    let reference = solve(&p, MethodKind::Exhaustive, 1).outcome();
    assert!(reference.optimum.is_some());
    for (method, seed) in [(MethodKind::Random, 7), (MethodKind::Noda, 1), (MethodKind::Active, 1)] {
        let s = solve(&p, method, seed);
        let o = s.outcome();
        assert_eq!(o.optimum, reference.optimum, "{method:?}");
        assert_eq!(o.ties, reference.ties, "{method:?}");
        assert!(o.certified);
    }
}

#[test]
fn strategies_along_the_same_hand_path_have_the_same_outcome_from_every_pose() {
    // Rate independence, which the active search relies on: doubling l_dot and theta_dot traces the same
    // spiral twice as fast, so every initial pose ends the same way (and in the same place).
    let s = |l_dot: f64, theta_dot: f64| {
        let chuck = Chuck::new(3, 0.03, l_dot, theta_dot, 0.015).unwrap();
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap()
    };
    let (slow, fast) = (s(-0.0015, PI / 8.0), s(-0.003, PI / 4.0));
    assert_eq!(grasplab_search::strategy::path_key(&slow.motion), grasplab_search::strategy::path_key(&fast.motion));
    let mut agree = 0;
    for i in -12..=12 {
        for k in -12..=12 {
            let pose = Pose::new(i as f64 * 0.001, k as f64 * 0.001, 0.0);
            let (a, b) = (simulate_at(&slow, pose), simulate_at(&fast, pose));
            assert_eq!(a.outcome, b.outcome, "from {pose:?}");
            assert!((a.final_pose.translation() - b.final_pose.translation()).norm() < 1e-6);
            agree += 1;
        }
    }
    assert_eq!(agree, 625);
}

#[test]
fn replaying_a_searchs_trials_asks_the_same_questions() {
    // Ask/tell: a search resumed from its stored trials continues exactly where it stopped, and the
    // trials may come from different oracles.
    let p = problem(0.01, paper_space());
    let mut original = Search::new(p.clone(), MethodKind::Noda, 1, 40);
    let mut asks = Vec::new();
    for _ in 0..12 {
        let ask = original.ask();
        let Ask::Trial { strategy, points } = ask.clone() else { panic!("unexpected {ask:?}") };
        let mut outcome = simulate_trial(&p, &original.strategies()[strategy], &points, &no_control()).unwrap();
        outcome.oracle = if strategy % 2 == 0 { Oracle::Bench } else { Oracle::Simulation };
        original.tell_trial(strategy, outcome);
        asks.push(ask);
    }
    let mut resumed = Search::new(p, MethodKind::Noda, 1, 40);
    for (t, ask) in original.trials().iter().zip(&asks) {
        assert_eq!(resumed.ask(), *ask);
        resumed.tell_trial(t.strategy, t.outcome.clone());
    }
    assert_eq!(resumed.ask(), original.ask());
}

#[test]
fn a_seeded_random_search_is_deterministic() {
    let dims = vec![
        Dimension::new(Param::LDot, -0.003, -0.001, 0.001).unwrap(),
        Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 4.0).unwrap(),
        Dimension::new(Param::L0, 0.026, 0.03, 0.002).unwrap(),
    ];
    let p = problem(0.006, dims);
    let order = |seed| solve(&p, MethodKind::Random, seed).trials().iter().map(|t| t.strategy).collect::<Vec<_>>();
    assert_eq!(order(3), order(3));
    assert_ne!(order(3), order(4));
}

#[test]
fn a_bench_trial_can_settle_a_strategy_the_simulator_would_not_have_tried_yet() {
    // Telling an outcome the search did not ask for (a bench result) is recorded and respected.
    let p = problem(0.01, paper_space());
    let mut s = Search::new(p, MethodKind::Active, 1, 847);
    let Ask::Trial { strategy, .. } = s.ask() else { panic!("a trial first") };
    s.tell_trial(
        strategy,
        TrialOutcome { feasible: false, failed_points: vec![0], simulations: 1, seconds: 0.0, oracle: Oracle::Bench },
    );
    assert_eq!(s.status()[strategy], Status::Infeasible);
    assert!(!matches!(s.ask(), Ask::Trial { strategy: again, .. } if again == strategy));
}

/// Robustness measures already simulated, by strategy (they depend on nothing else).
type Measured = std::collections::HashMap<usize, (f64, u64)>;

/// Runs a search as `workers` parallel workers would: each asks with the questions still out
/// as pending; the oldest question out is answered first, or the newest with `newest_first`. Asserts
/// that no question is ever asked twice.
fn solve_in_parallel(
    p: &Problem,
    (method, seed): (MethodKind, u64),
    workers: usize,
    newest_first: bool,
    measured: &mut Measured,
) -> Search {
    let mut s = Search::new(p.clone(), method, seed, p.space.len());
    let mut out: std::collections::VecDeque<Ask> = std::collections::VecDeque::new();
    let mut asked = std::collections::BTreeSet::new();
    loop {
        if out.len() < workers {
            let mut pending = Pending::default();
            for ask in &out {
                match ask {
                    Ask::Trial { strategy, .. } => pending.trials.insert(*strategy),
                    Ask::Robustness { strategy } => pending.robustness.insert(*strategy),
                    Ask::Done => unreachable!(),
                };
            }
            match s.ask_excluding(&pending) {
                // The job ends; questions still out are cancelled.
                Some(Ask::Done) => return s,
                Some(ask) => {
                    assert!(asked.insert(format!("{ask:?}")), "{ask:?} asked twice");
                    out.push_back(ask);
                    continue;
                }
                None => assert!(!out.is_empty(), "nothing out, yet nothing to ask"),
            }
        }
        let ask = if newest_first { out.pop_back() } else { out.pop_front() };
        match ask.expect("a question out") {
            Ask::Trial { strategy, points } => {
                let outcome = simulate_trial(p, &s.strategies()[strategy], &points, &no_control()).unwrap();
                s.tell_trial(strategy, outcome);
            }
            Ask::Robustness { strategy } => {
                let (measure, simulations) = *measured
                    .entry(strategy)
                    .or_insert_with(|| simulate_robustness(p, &s.strategies()[strategy], &no_control()).unwrap());
                s.tell_robustness(strategy, measure, simulations);
            }
            Ask::Done => unreachable!(),
        }
    }
}

#[test]
fn parallel_workers_asking_with_pending_questions_never_repeat_one_and_certify_the_sequential_optimum() {
    let dims = vec![
        Dimension::new(Param::LDot, -0.003, -0.001, 0.001).unwrap(),
        Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 8.0).unwrap(),
        Dimension::new(Param::L0, 0.024, 0.03, 0.002).unwrap(),
    ];
    let p = problem(0.006, dims);
    let mut measured = Measured::new();
    for (method, seed) in
        [(MethodKind::Exhaustive, 1), (MethodKind::Random, 7), (MethodKind::Noda, 1), (MethodKind::Active, 1)]
    {
        let sequential = solve(&p, method, seed);
        // One worker asks exactly the sequential questions.
        let one = solve_in_parallel(&p, (method, seed), 1, false, &mut measured);
        assert_eq!(one.trials(), sequential.trials(), "{method:?}");
        for (workers, newest_first) in [(2, false), (3, false), (3, true)] {
            let s = solve_in_parallel(&p, (method, seed), workers, newest_first, &mut measured);
            let (o, reference) = (s.outcome(), sequential.outcome());
            assert_eq!((o.optimum, &o.ties, o.certified), (reference.optimum, &reference.ties, true), "{method:?}");
            let tried: std::collections::BTreeSet<usize> = s.trials().iter().map(|t| t.strategy).collect();
            assert_eq!(tried.len(), s.trials().len(), "{method:?}: a strategy tried twice");
        }
    }
}

#[test]
fn the_paper_search_on_three_workers_needs_only_a_few_speculative_trials_more() {
    let p = problem(0.01, paper_space());
    let sequential = solve(&p, MethodKind::Active, 1);
    let parallel = solve_in_parallel(&p, (MethodKind::Active, 1), 3, false, &mut Measured::new());
    assert_eq!(parallel.outcome().optimum, sequential.outcome().optimum);
    assert!(
        parallel.trials().len() <= sequential.trials().len() + 3,
        "{} trials on three workers, {} on one",
        parallel.trials().len(),
        sequential.trials().len()
    );
}

/// A speculative trial taken over in another point order has exactly the outcome that
/// simulating it in that order gives, or is simulated again.
#[test]
fn a_trial_replayed_in_another_point_order_has_the_outcome_of_simulating_it_in_that_order() {
    let p = problem(0.01, paper_space());
    let search = Search::new(p.clone(), MethodKind::Active, 1, p.space.len());
    let n = p.ra_points.len();
    let forward: Vec<usize> = (0..n).collect();
    let orders: Vec<Vec<usize>> =
        vec![forward.iter().rev().copied().collect(), (n / 2..n).chain(0..n / 2).collect(), forward.clone()];
    let (mut replayed, mut feasible, mut infeasible) = (0, 0, 0);
    for strategy in (0..search.strategies().len()).step_by(7) {
        let st = &search.strategies()[strategy];
        if st.scenario.is_none() || search.status()[strategy] == Status::Prechecked {
            continue;
        }
        let asked = simulate_trial(&p, st, &forward, &no_control()).unwrap();
        if asked.feasible {
            feasible += 1
        } else {
            infeasible += 1
        }
        assert_eq!(replay_trial(&forward, &asked, &forward).as_ref(), Some(&asked), "the same order replays as it is");
        for order in &orders {
            if let Some(outcome) = replay_trial(&forward, &asked, order) {
                assert_eq!(outcome, simulate_trial(&p, st, order, &no_control()).unwrap(), "strategy {strategy}");
                replayed += 1;
            }
        }
    }
    assert!(feasible > 0 && infeasible > 0 && replayed > feasible * orders.len(), "{feasible} {infeasible} {replayed}");
    // A bench outcome is never replayed: its grasps were not simulated.
    let bench = TrialOutcome {
        feasible: true,
        failed_points: vec![],
        simulations: n as u64,
        seconds: 0.0,
        oracle: Oracle::Bench,
    };
    assert_eq!(replay_trial(&forward, &bench, &orders[0]), None);
}

/// What the exhaustive search computed before it stopped at certification: every strategy that passes
/// the pre-check tried in lattice order on every R_a point (each trial still stopping at its first
/// failure), the optimum the most robust of the feasible strategies tied at the best time.
struct TryEverything {
    /// `(strategy, outcome)` of every trial, in lattice order.
    trials: Vec<(usize, TrialOutcome)>,
    ties: Vec<usize>,
    optimum: Option<usize>,
}

fn try_everything(p: &Problem) -> TryEverything {
    let search = Search::new(p.clone(), MethodKind::Exhaustive, 1, p.space.len());
    let points: Vec<usize> = (0..p.ra_points.len()).collect();
    let trials: Vec<(usize, TrialOutcome)> = (0..search.strategies().len())
        .filter(|&i| search.status()[i] == Status::Untested)
        .map(|i| (i, simulate_trial(p, &search.strategies()[i], &points, &no_control()).unwrap()))
        .collect();
    let time = |i: usize| search.strategies()[i].time;
    let best = trials.iter().filter(|(_, o)| o.feasible).map(|(i, _)| time(*i)).min_by(f64::total_cmp);
    let tied = |a: f64, b: f64| (a - b).abs() <= grasplab_search::strategy::TIME_TIE_TOLERANCE * a.abs().max(b.abs());
    let ties: Vec<usize> = match best {
        Some(b) => trials.iter().filter(|(i, o)| o.feasible && tied(time(*i), b)).map(|(i, _)| *i).collect(),
        None => Vec::new(),
    };
    let measure = |i: usize| simulate_robustness(p, &search.strategies()[i], &no_control()).unwrap().0;
    let optimum = if ties.len() > 1 {
        // The largest R_g; among equal ones the lowest index.
        let measures: Vec<(usize, f64)> = ties.iter().map(|&i| (i, measure(i))).collect();
        measures.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0))).map(|(i, _)| i)
    } else {
        ties.first().copied()
    };
    TryEverything { trials, ties, optimum }
}

/// Checks the exhaustive search on `p` against trying every strategy: the same optimum and ties, its
/// trials the first ones of trying everything, and every strategy it skipped strictly slower than the
/// optimum.
fn assert_exhaustive_is_trying_everything_stopped_at_certification(p: &Problem) {
    let reference = try_everything(p);
    let s = solve(p, MethodKind::Exhaustive, 1);
    let o = s.outcome();
    assert_eq!((o.optimum, &o.ties), (reference.optimum, &reference.ties));
    assert!(o.certified);
    let n = s.trials().len();
    assert!(n <= reference.trials.len());
    for (trial, (strategy, outcome)) in s.trials().iter().zip(&reference.trials) {
        assert_eq!((trial.strategy, &trial.outcome), (*strategy, outcome), "trial {}", trial.index);
    }
    let time = |i: usize| s.strategies()[i].time;
    match o.optimum {
        Some(best) => {
            for (skipped, _) in &reference.trials[n..] {
                assert!(time(*skipped) > time(best) * (1.0 + 1e-9), "strategy {skipped} skipped");
            }
        }
        None => assert_eq!(n, reference.trials.len(), "without a feasible strategy every one is tried"),
    }
}

#[test]
fn the_exhaustive_search_finds_the_optimum_and_ties_of_trying_every_strategy_and_skips_only_slower_ones() {
    let cases = [
        // Feasible strategies at several times, ties over theta_dot.
        (
            0.006,
            vec![
                Dimension::new(Param::LDot, -0.003, -0.001, 0.001).unwrap(),
                Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 8.0).unwrap(),
                Dimension::new(Param::L0, 0.024, 0.03, 0.002).unwrap(),
            ],
        ),
        // l0 varying fastest: the optimum comes late in lattice order.
        (
            0.004,
            vec![
                Dimension::new(Param::L0, 0.022, 0.03, 0.004).unwrap(),
                Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 4.0).unwrap(),
                Dimension::new(Param::LDot, -0.003, -0.0015, 0.0005).unwrap(),
            ],
        ),
        // No feasible strategy: the whole space is tried.
        (
            0.012,
            vec![
                Dimension::new(Param::LDot, -0.003, -0.002, 0.001).unwrap(),
                Dimension::new(Param::L0, 0.028, 0.03, 0.002).unwrap(),
            ],
        ),
    ];
    for (ra, dims) in cases {
        assert_exhaustive_is_trying_everything_stopped_at_certification(&problem(ra, dims));
    }
}

#[test]
fn a_search_run_ahead_on_any_number_of_threads_tells_the_trials_of_one_asked_at_a_time() {
    let p = problem(
        0.006,
        vec![
            Dimension::new(Param::LDot, -0.003, -0.001, 0.0005).unwrap(),
            Dimension::new(Param::ThetaDot, 0.0, FRAC_PI_2, PI / 8.0).unwrap(),
            Dimension::new(Param::L0, 0.024, 0.03, 0.002).unwrap(),
        ],
    );
    for (method, seed) in [(MethodKind::Exhaustive, 1), (MethodKind::Random, 3)] {
        // One question at a time, as the service's canonical search asks them.
        let one = solve_in_parallel(&p, (method, seed), 1, false, &mut Measured::new());
        for threads in [1, 2, 5] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let s = pool.install(|| solve(&p, method, seed));
            assert_eq!(s.trials(), one.trials(), "{method:?} on {threads} threads");
            assert_eq!(s.outcome(), one.outcome(), "{method:?} on {threads} threads");
        }
    }
}
