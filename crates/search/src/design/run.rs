//! Running a design with the simulator: a part's lower bound and the simulations its times cost,
//! the answer to one (hand, part) search task, and the loop that drives a design to its end on one
//! machine.

use super::{Design, DesignAsk, DesignMethod, PartSolution, Verdict};
use crate::region::{Cancelled, Control};
use crate::search::{Ask, Search, Status, simulate_robustness, simulate_trial};

/// The smallest time T among a fresh search's strategies that pass the pre-check: no strategy of the
/// part can be faster (infinite when none passes).
pub fn lower_bound(search: &Search) -> f64 {
    search
        .strategies()
        .iter()
        .zip(search.status())
        .filter(|(_, s)| **s == Status::Untested)
        .map(|(s, _)| s.time)
        .fold(f64::INFINITY, f64::min)
}

/// Simulations that preparing a search took: one from the goal for each valid strategy whose time is
/// not analytic (a chuck closing on a polygon until it is blocked).
pub fn time_simulations(search: &Search) -> u64 {
    search.strategies().iter().filter(|s| s.scenario.is_some() && !s.analytic_time).count() as u64
}

/// Answers a task with the simulator: runs `search` until its optimal time is certified, or, with a
/// `limit`, until every strategy at most that slow is decided infeasible. With `measure_ties` the
/// search also measures its tied strategies' R_g (as a lone search does); without, it leaves them to
/// the design. A search stopped at a limit may be continued by a later call with a wider one.
pub fn solve_part(
    search: &mut Search,
    limit: Option<f64>,
    measure_ties: bool,
    control: &Control<'_>,
    clock: &dyn Fn() -> f64,
) -> Result<PartSolution, Cancelled> {
    let before = (search.outcome().evaluations, search.trials().len());
    let within = |search: &Search, limit: f64| {
        search.strategies().iter().zip(search.status()).any(|(s, st)| *st == Status::Untested && s.time <= limit)
    };
    let mut at_limit = false;
    loop {
        match search.ask() {
            Ask::Trial { strategy, points } => {
                if let Some(limit) = limit
                    && search.best_time().is_none()
                    && search.strategies()[strategy].time > limit
                    && !within(search, limit)
                {
                    at_limit = true;
                    break;
                }
                let started = clock();
                let mut outcome = simulate_trial(search.problem(), &search.strategies()[strategy], &points, control)?;
                outcome.seconds = clock() - started;
                search.tell_trial(strategy, outcome);
            }
            Ask::Robustness { strategy } if measure_ties => {
                let (measure, simulations) =
                    simulate_robustness(search.problem(), &search.strategies()[strategy], control)?;
                search.tell_robustness(strategy, measure, simulations);
            }
            Ask::Robustness { .. } | Ask::Done => break,
        }
    }
    let evaluations = search.outcome().evaluations - before.0;
    let trials = search.trials().len() - before.1;
    let certified = search.certified();
    let verdict = match search.best_time() {
        Some(time) => {
            let ties = search.ties();
            let measured = ties.iter().filter_map(|s| search.robustness().get(s).map(|r| (*s, r.0))).collect();
            Verdict::Solved { time, ties, measured }
        }
        None if certified => Verdict::Infeasible,
        None => Verdict::AboveLimit { lower_bound: lower_bound(search) },
    };
    // Stopped at the limit, every strategy within it is decided: the bound is proved.
    Ok(PartSolution { verdict, evaluations, trials, certified: certified || at_limit })
}

/// Runs a design to its end with the simulator; `searches[hand][part]` is the prepared search of each
/// pair (whose [`lower_bound`]s made the design). `observe` sees the design after every unit.
pub fn run(
    design: &mut Design,
    searches: &mut [Vec<Search>],
    control: &Control<'_>,
    clock: &dyn Fn() -> f64,
    observe: &mut dyn FnMut(&Design),
) -> Result<(), Cancelled> {
    let measure_ties = design.method() == DesignMethod::Exhaustive;
    loop {
        match design.ask() {
            DesignAsk::Search(task) => {
                let search = &mut searches[task.hand][task.part];
                let solution = solve_part(search, task.limit, measure_ties, control, clock)?;
                design.tell_search(&task, solution);
            }
            DesignAsk::Robustness { hand, part, strategy } => {
                let search = &searches[hand][part];
                let (measure, simulations) =
                    simulate_robustness(search.problem(), &search.strategies()[strategy], control)?;
                design.tell_robustness(hand, part, strategy, measure, simulations);
            }
            DesignAsk::Done => return Ok(()),
        }
        observe(design);
    }
}
