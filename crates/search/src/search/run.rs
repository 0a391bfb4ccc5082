//! A search run to its end with the simulator as oracle, its fixed-order trials run ahead in parallel.

use super::*;

/// Runs a search to its end with the simulator as oracle. `clock()` returns seconds (the pure crate has
/// no clock of its own); `observe` sees the search after every trial.
///
/// The exhaustive and random searches ask their strategies in an order fixed in advance, each with the
/// same R_a point order, and a trial's outcome depends on its strategy alone; so their trials are run
/// ahead of the asks, [`SPECULATION_PER_THREAD`] per thread at once (and each over its R_a points in
/// parallel batches), and told in the order asked. The search, its trials and their numbers are those
/// of one trial at a time whatever the scheduling: a trial run ahead that the search does not ask
/// (it was certified first) is dropped.
pub fn run(
    search: &mut Search,
    control: &Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<(), Cancelled> {
    if matches!(search.method, MethodKind::Exhaustive | MethodKind::Random) {
        return run_ahead(search, control, clock, observe);
    }
    loop {
        match search.ask() {
            Ask::Trial { strategy, points } => {
                let started = clock();
                let mut outcome = simulate_trial(&search.problem, &search.strategies[strategy], &points, control)?;
                outcome.seconds = clock() - started;
                search.tell_trial(strategy, outcome);
            }
            Ask::Robustness { strategy } => {
                let (measure, simulations) =
                    simulate_robustness(&search.problem, &search.strategies[strategy], control)?;
                search.tell_robustness(strategy, measure, simulations);
            }
            Ask::Done => return Ok(()),
        }
        observe(search);
    }
}

/// Trials run at once per thread by [`run`] ahead of the asks of a search with a fixed order: enough
/// that a thread finishing a short trial (one that fails in its first batch) finds another while a
/// long one (a feasible strategy, every R_a point) runs, few enough that little is run past the
/// certified optimum.
pub const SPECULATION_PER_THREAD: usize = 2;

/// [`run`] for the searches whose order is fixed ([`MethodKind::Exhaustive`], [`MethodKind::Random`]).
fn run_ahead(
    search: &mut Search,
    control: &Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<(), Cancelled> {
    let width = SPECULATION_PER_THREAD * rayon::current_num_threads().max(1);
    let mut ahead: BTreeMap<usize, TrialOutcome> = BTreeMap::new();
    loop {
        match search.ask() {
            Ask::Trial { strategy, points } => {
                if let Some(outcome) = ahead.remove(&strategy) {
                    search.tell_trial(strategy, outcome);
                    observe(search);
                    continue;
                }
                // The strategies the search asks next unless it is certified first: the one asked and
                // the untried ones after it, in its order. Their R_a points come in the same order.
                let start =
                    search.order.iter().position(|&i| i == strategy).expect("an asked strategy is in the order");
                let batch: Vec<usize> = search.order[start..]
                    .iter()
                    .copied()
                    .filter(|&i| search.status[i] == Status::Untested && !ahead.contains_key(&i))
                    .take(width.min(search.max_trials.saturating_sub(search.trials.len())).max(1))
                    .collect();
                let (problem, strategies) = (&search.problem, &search.strategies);
                let outcomes = batch
                    .par_iter()
                    .map(|&i| {
                        let started = clock();
                        let mut outcome = simulate_trial(problem, &strategies[i], &points, control)?;
                        outcome.seconds = clock() - started;
                        Ok((i, outcome))
                    })
                    .collect::<Result<Vec<_>, Cancelled>>()?;
                ahead.extend(outcomes);
            }
            Ask::Robustness { strategy } => {
                let (measure, simulations) =
                    simulate_robustness(&search.problem, &search.strategies[strategy], control)?;
                search.tell_robustness(strategy, measure, simulations);
                observe(search);
            }
            Ask::Done => return Ok(()),
        }
    }
}
