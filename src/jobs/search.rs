//! Running a search job: replay the stored trials and tie-breaking regions, then ask and tell until
//! the search ends, storing each trial as it comes; with a bench oracle, stop at the next proposal.

use super::region::grid_row;
use super::{Event, Jobs};
use crate::db::jobs::Job;
use crate::db::trials::TrialRow;
use crate::db::{Db, grids, trials};
use crate::spec::{SearchResultDoc, parse_search_spec};
use grasplab_search::search::{Ask, Oracle, Search, TrialOutcome, robustness_lattice, simulate_trial};
use grasplab_search::{Control, Method, evaluate};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use tokio::sync::mpsc;

/// Loads the job's history and starts its computation on the compute pool.
pub(super) async fn spawn(
    jobs: &Jobs,
    db: &Db,
    job: Job,
    cancel: Arc<AtomicBool>,
    tx: mpsc::Sender<Event>,
) -> anyhow::Result<()> {
    let spec =
        parse_search_spec(job.spec.as_bytes()).map_err(|e| anyhow::anyhow!("the stored spec is invalid: {e}"))?;
    let stored = trials::all(db, &job.id).await?;
    let ties = grids::for_job(db, &job.id).await?;
    let bench = job.oracle == "bench";
    jobs.spawn_compute(move || {
        let mut search = spec.search();
        for t in &stored {
            search.tell_trial(t.strategy as usize, outcome_of(t));
        }
        for g in ties.iter().filter(|g| g.strategy >= 0) {
            search.tell_robustness(g.strategy as usize, g.measure, g.simulations as u64);
        }
        let total = spec.max_trials.min(search.strategies().len()) as i64;
        let report = |s: &Search| {
            let o = s.outcome();
            let best = o.optimum.map(|i| {
                let st = &s.strategies()[i];
                let params: serde_json::Map<String, serde_json::Value> =
                    st.params.iter().map(|(p, v)| (p.name().to_string(), serde_json::json!(v))).collect();
                crate::json::to_string(&serde_json::json!({"params": params, "time": st.time}))
            });
            Event::Progress { done: s.trials().len() as i64, total, simulations: o.evaluations as i64, best }
        };
        let _ = tx.blocking_send(report(&search));
        let no_progress = |_: u64, _: u64| {};
        let control = Control { cancel: &cancel, progress: &no_progress };
        let end = loop {
            match search.ask() {
                Ask::Trial { strategy, points } => {
                    if bench {
                        break Event::Awaiting(proposal(&search, strategy, &points));
                    }
                    let started = Instant::now();
                    let Ok(mut outcome) =
                        simulate_trial(search.problem(), &search.strategies()[strategy], &points, &control)
                    else {
                        break Event::Stopped;
                    };
                    outcome.seconds = started.elapsed().as_secs_f64();
                    search.tell_trial(strategy, outcome);
                    let t = search.trials().last().expect("the trial just told");
                    let _ = tx.blocking_send(Event::Trial(row_of(&search, t)));
                }
                Ask::Robustness { strategy } => {
                    let st = &search.strategies()[strategy];
                    let scenario = st.scenario.as_ref().expect("a feasible strategy has a scenario");
                    let lattice = robustness_lattice(search.problem(), scenario);
                    let Ok(region) = evaluate(scenario, &lattice, Method::Full, &control) else { break Event::Stopped };
                    let _ = tx.blocking_send(Event::Grid(grid_row(&job.id, strategy as i64, &region)));
                    search.tell_robustness(strategy, region.measure(), region.stats.simulated);
                }
                Ask::Done => break Event::Done(Ok(crate::json::to_string(&SearchResultDoc::new(&search)))),
            }
            let _ = tx.blocking_send(report(&search));
        };
        let _ = tx.blocking_send(end);
    });
    Ok(())
}

/// A stored trial as the search's outcome type.
pub(crate) fn outcome_of(t: &TrialRow) -> TrialOutcome {
    TrialOutcome {
        feasible: t.feasible,
        failed_points: serde_json::from_str(&t.failed_points).unwrap_or_default(),
        simulations: t.simulations as u64,
        seconds: t.seconds,
        oracle: if t.oracle == "bench" { Oracle::Bench } else { Oracle::Simulation },
    }
}

/// The stored form of a search's trial.
pub(crate) fn row_of(search: &Search, t: &grasplab_search::search::Trial) -> TrialRow {
    let st = &search.strategies()[t.strategy];
    let params: serde_json::Map<String, serde_json::Value> =
        st.params.iter().map(|(p, v)| (p.name().to_string(), serde_json::json!(v))).collect();
    TrialRow {
        trial_index: t.index as i64,
        strategy: t.strategy as i64,
        params: crate::json::to_string(&params),
        feasible: t.outcome.feasible,
        time: st.time,
        failed_points: crate::json::to_string(&t.outcome.failed_points),
        simulations: t.outcome.simulations as i64,
        seconds: t.outcome.seconds,
        oracle: match t.outcome.oracle {
            Oracle::Simulation => "simulation",
            Oracle::Bench => "bench",
        }
        .into(),
    }
}

/// The bench proposal: the strategy to try and the R_a points, in order (JSON).
fn proposal(search: &Search, strategy: usize, points: &[usize]) -> String {
    let st = &search.strategies()[strategy];
    let params: serde_json::Map<String, serde_json::Value> =
        st.params.iter().map(|(p, v)| (p.name().to_string(), serde_json::json!(v))).collect();
    let with_theta = search.problem().theta_step.is_some();
    let pts: Vec<serde_json::Value> = points
        .iter()
        .map(|&p| {
            let pose = search.problem().ra_points[p].1;
            if with_theta {
                serde_json::json!([pose.x, pose.y, pose.theta])
            } else {
                serde_json::json!([pose.x, pose.y])
            }
        })
        .collect();
    crate::json::to_string(&serde_json::json!({
        "trial_index": search.trials().len() + 1,
        "strategy": strategy,
        "params": params,
        "time": st.time,
        "point_indices": points,
        "points": pts,
    }))
}
