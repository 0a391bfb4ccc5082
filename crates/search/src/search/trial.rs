//! Answering a search's questions without the search: one strategy built, one trial simulated (or
//! replayed in another R_a point order), one strategy's R_g measured.

use super::*;

/// Strategy `index` of the problem's space, with its time and pre-check: what [`Search::new`] builds
/// for every strategy, for a worker that runs one trial without the whole search.
pub fn build_strategy(problem: &Problem, index: usize) -> Strategy {
    let params = problem.space.params(index);
    let motion = match problem.template.instantiate(&params) {
        Ok(m) => m,
        Err(e) => {
            return Strategy {
                params,
                scenario: None,
                time: f64::INFINITY,
                path: Vec::new(),
                analytic_time: true,
                precheck: Precheck::Invalid(e.to_string()),
            };
        }
    };
    let path = path_key(&motion);
    let scenario = Scenario { motion, ..problem.scenario.clone() };
    let (time, analytic_time) = strategy_time(&scenario);
    let precheck = match problem.ra_points.iter().position(|(_, pose)| interferes_at(&scenario, *pose)) {
        Some(p) => Precheck::Interference(p),
        None => Precheck::Passed,
    };
    Strategy { params, scenario: Some(scenario), time, path, analytic_time, precheck }
}

/// The lattice on which a strategy's robustness (the measure of its whole R_g) is counted: R_a's step
/// over the square of half-size [`reach_radius`] about the goal (the object cannot be touched from
/// farther), and for a 3-D R_a its orientation step over R_a's orientation range widened by its own
/// width on each side (at least five steps).
pub fn robustness_lattice(problem: &Problem, scenario: &Scenario) -> Lattice {
    let r = reach_radius(scenario);
    let g = scenario.goal;
    let axis = |c: f64| Axis::new(c - r, c + r, problem.step).expect("a finite range");
    let theta = match (problem.ra_theta, problem.theta_step) {
        (Some([a, b]), Some(ts)) => {
            let widen = (b - a).max(5.0 * ts);
            Some(Axis::new(a - widen, b + widen, ts).expect("a finite range"))
        }
        _ => None,
    };
    Lattice { x: axis(g.x), y: axis(g.y), theta }
}

/// Answers a trial by simulation: R_a's points in the asked order, stopping at the first failure.
pub fn simulate_trial(
    problem: &Problem,
    strategy: &Strategy,
    points: &[usize],
    control: &Control<'_>,
) -> Result<TrialOutcome, Cancelled> {
    let scenario = strategy.scenario.as_ref().expect("only valid strategies are tried");
    let ordered: Vec<([i64; 3], Pose)> = points.iter().map(|&p| problem.ra_points[p]).collect();
    if !problem.models.is_empty() {
        // Feasible only when every model covers R_a; each model stops at its first failure.
        let mut outcome = TrialOutcome {
            feasible: true,
            failed_points: Vec::new(),
            simulations: 0,
            seconds: 0.0,
            oracle: Oracle::Simulation,
        };
        for &mu in &problem.models {
            let model = crate::calibration::with_friction(scenario, mu);
            let c = coverage::check(&model, &ordered, None, Mode::Verdict, TRIAL_BATCH, control)?;
            outcome.feasible &= c.covered;
            outcome.simulations += c.simulated;
            for (position, _, _) in &c.failures {
                if !outcome.failed_points.contains(&points[*position]) {
                    outcome.failed_points.push(points[*position]);
                }
            }
        }
        return Ok(outcome);
    }
    let c = coverage::check(scenario, &ordered, None, Mode::Verdict, TRIAL_BATCH, control)?;
    Ok(TrialOutcome {
        feasible: c.covered,
        failed_points: c.failures.iter().map(|(position, _, _)| points[*position]).collect(),
        simulations: c.simulated,
        seconds: 0.0,
        oracle: Oracle::Simulation,
    })
}

/// The outcome that a simulated trial asked with its R_a points in the order `asked` would have had
/// with them in the order `points`, when `outcome` (the trial's outcome in the order `asked`) decides
/// it; `None` when the new order needs a point that trial did not simulate.
///
/// A trial simulates its points in batches of [`TRIAL_BATCH`] and stops after the batch holding the
/// first failure, which alone it reports ([`simulate_trial`]): every point before that failure is
/// known grasped, the points after it in its batch are unknown. Replayed batch by batch in the new
/// order, a batch of known grasps passes, a batch whose first failure is known before any unknown
/// point ends the trial there, and one with an unknown point first needs the simulator. A parallel
/// search uses it to take over a speculative trial (asked before earlier trials moved their failing
/// points to the front) as the trial the sequential search asks, with exactly its outcome.
pub fn replay_trial(asked: &[usize], outcome: &TrialOutcome, points: &[usize]) -> Option<TrialOutcome> {
    if outcome.oracle != Oracle::Simulation || asked.len() != points.len() {
        return None;
    }
    // Some(true): grasped, Some(false): the first failure, None: not simulated.
    let mut known: BTreeMap<usize, bool> = BTreeMap::new();
    match outcome.failed_points.first() {
        None if outcome.feasible => known.extend(asked.iter().map(|&p| (p, true))),
        Some(&first) if !outcome.feasible => {
            let position = asked.iter().position(|&p| p == first)?;
            known.extend(asked[..position].iter().map(|&p| (p, true)));
            known.insert(first, false);
        }
        _ => return None,
    }
    let replay = |order: &[usize]| -> Option<(bool, Vec<usize>, u64)> {
        let mut simulated = 0u64;
        for batch in order.chunks(TRIAL_BATCH) {
            simulated += batch.len() as u64;
            for &p in batch {
                match known.get(&p) {
                    Some(true) => {}
                    Some(false) => return Some((false, vec![p], simulated)),
                    None => return None,
                }
            }
        }
        Some((true, Vec::new(), simulated))
    };
    // The outcome must be the one its own order gives (every point simulated, none looked up).
    if replay(asked) != Some((outcome.feasible, outcome.failed_points.clone(), outcome.simulations)) {
        return None;
    }
    let (feasible, failed_points, simulations) = replay(points)?;
    Some(TrialOutcome { feasible, failed_points, simulations, ..outcome.clone() })
}

/// Answers a robustness question by simulation: `(measure, simulations)`.
pub fn simulate_robustness(
    problem: &Problem,
    strategy: &Strategy,
    control: &Control<'_>,
) -> Result<(f64, u64), Cancelled> {
    let scenario = strategy.scenario.as_ref().expect("only feasible strategies are measured");
    let lattice = robustness_lattice(problem, scenario);
    let region = crate::region::evaluate(scenario, &lattice, Method::Full, control)?;
    Ok((region.measure(), region.stats.simulated))
}
