//! Search jobs as units: one unit per question the search asks (a trial, or a tied strategy's
//! robustness R_g), handed out one at a time so that any number of workers can share one search.
//!
//! A worker plans the next question under the job's row lock. Its [`Planner`] (kept between plans in
//! this process) holds the search as the command line runs it, the *canonical* search: it is told
//! only the questions that search itself asks, in its order, so that the job's trials, their
//! numbers, `trials_to_optimum` and `evaluations` are the command line's whatever runs in parallel.
//! A trial unit stores its answer on the unit; the planner takes answers over as trials
//! (stored in `trials`, numbered in the canonical order) when the canonical search asks for them —
//! replayed in the canonical R_a point order by [`replay_trial`] when they were asked in another —
//! and hands out the canonical question first. Workers left idle get *speculative* questions: what
//! the canonical search would ask next with the questions out (and the answers not taken over yet)
//! excluded ([`Search::ask_excluding`]); a speculative answer the search never asks for stays on its
//! unit, never a trial, counted apart (`speculative` in the job's progress). With one worker this is
//! exactly the command line. With a bench oracle the question becomes a proposal (once no simulated
//! question is out) and the job waits for its outcomes.

use super::lifecycle::{self, Held};
use super::model::{Proposal, UnitPayload};
use super::planners::{self, Decision, Progress};
use super::region::grid_row;
use super::{Failure, Jobs, Output, Plan, UnitRun};
use crate::db::jobs::{Job, Locked};
use crate::db::trials::TrialRow;
use crate::db::units::{self, NewUnit, UnitKind};
use crate::db::{Db, grids, trials};
use crate::spec::{SearchCertificateDoc, SearchResultDoc, SearchSpec, certify_strategy};
use grasplab_search::search::{
    Ask, Oracle, Pending, Search, TrialOutcome, build_strategy, replay_trial, robustness_lattice, simulate_trial,
};
use grasplab_search::{Control, Method, evaluate};
use std::collections::HashMap;
use std::time::Instant;

/// The search planners of a process.
pub(super) type Planners = super::planners::Planners<Planner>;

/// A search kept up to date with the database.
pub(super) struct Planner {
    /// The canonical search: told the trials stored, which are the ones it asked, in its order.
    search: Search,
    /// The last trial number told.
    applied: i64,
    /// The trial budget, for progress.
    total: i64,
    /// The progress last written.
    reported: Option<Progress>,
    /// The spec's warnings, for the result.
    warnings: Vec<crate::spec::FieldError>,
    /// Whether the result waits for its optimum's certificate (a certify unit).
    certify: bool,
}

/// Where a search's optimum's certificate stands when the search itself is over.
enum Certification {
    /// Not asked for, or no unit for it is out and none is stored: ask for it.
    Missing,
    /// Its unit is out.
    Running,
    /// Stored: the certified strategy and its certificate.
    Stored(usize, SearchCertificateDoc),
}

/// What a trial unit found, stored on the unit until the canonical search asks for it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Answer {
    /// R_a ⊆ R_g.
    pub feasible: bool,
    /// The first failing R_a point (index into the problem's points), if any.
    pub failed_points: Vec<usize>,
    /// Simulations run.
    pub simulations: u64,
    /// Wall time (s).
    pub seconds: f64,
}

/// A trial unit's answer not taken over as a trial yet: the R_a point order it was asked with, and
/// what it found.
struct Answered {
    points: Vec<usize>,
    outcome: TrialOutcome,
}

/// What a plan knows of a search's optimum R_g.
struct OptimumState {
    /// Strategies with a stored R_g (tie-breaks, and the optimum once computed).
    measured: Vec<i64>,
    /// Whether the unit computing it is out.
    open: bool,
}

impl Planner {
    fn new(spec: &SearchSpec) -> Planner {
        let search = spec.search();
        let total = spec.max_trials.min(search.strategies().len()) as i64;
        Planner { search, applied: 0, total, reported: None, warnings: spec.warnings.clone(), certify: spec.certify }
    }

    fn tell(&mut self, new: &[TrialRow], measures: &[(i64, f64, i64)]) {
        for t in new {
            self.search.tell_trial(t.strategy as usize, outcome_of(t));
            self.applied = t.trial_index;
        }
        for &(strategy, measure, simulations) in measures {
            self.search.tell_robustness(strategy as usize, measure, simulations as u64);
        }
    }

    /// Takes over every answer the canonical search asks for next (in its order), then decides its
    /// next question: the canonical one if it is not out yet, else a speculative one. Returns the
    /// trials taken over, to store in this order, and the decision.
    fn decide(
        &mut self,
        answers: &mut HashMap<usize, Answered>,
        pending: &Pending,
        bench: bool,
        optimum: &OptimumState,
        certification: Certification,
    ) -> (Vec<TrialRow>, Decision) {
        let mut adopted = Vec::new();
        loop {
            let s = &self.search;
            let best = s.outcome().optimum;
            let decision = match s.ask() {
                // The optimum's R_g is computed once, as the last unit, unless a tie-break measured it.
                Ask::Done if best.is_some_and(|b| !optimum.measured.contains(&(b as i64))) => {
                    if optimum.open {
                        Decision::Wait
                    } else {
                        let b = best.expect("checked above");
                        Decision::Unit(UnitPayload::Robustness { strategy: b }.unit(UnitKind::Optimum, b as i64))
                    }
                }
                Ask::Done => {
                    let doc = SearchResultDoc::new(s).with_warnings(&self.warnings);
                    let done = |doc: SearchResultDoc| {
                        let summary = super::summary::summarise(
                            crate::db::jobs::JobKind::Search,
                            serde_json::to_value(&doc).unwrap_or_default(),
                        );
                        Decision::Done(crate::spec::json::to_string(&doc), crate::spec::json::to_string(&summary))
                    };
                    // A certified search completes once its optimum's certificate is stored.
                    match (self.certify, s.outcome().optimum, certification) {
                        (true, Some(optimum), Certification::Stored(certified, c)) if certified == optimum => {
                            done(doc.with_certificate(Some(c)))
                        }
                        (true, Some(_), Certification::Running) => Decision::Wait,
                        (true, Some(optimum), _) => Decision::Unit(certify_unit(optimum)),
                        _ => done(doc),
                    }
                }
                // Only the certified search asks these, and its ties are final: any order will do.
                Ask::Robustness { .. } => match s.ask_excluding(pending) {
                    Some(Ask::Robustness { strategy }) => Decision::Unit(robustness_unit(strategy)),
                    _ => Decision::Wait,
                },
                Ask::Trial { strategy, points } if bench => {
                    if pending.trials.is_empty() && pending.robustness.is_empty() {
                        Decision::Propose(crate::spec::json::to_string(&Proposal::new(s, strategy, &points)))
                    } else {
                        Decision::Wait
                    }
                }
                Ask::Trial { strategy, points } => {
                    // Under a model set a trial's outcome mixes every model's stop: it replays only
                    // in its own order.
                    let multi = !s.problem().models.is_empty();
                    let replayed = answers.remove(&strategy).and_then(|a| {
                        if multi {
                            (a.points == points).then_some(a.outcome)
                        } else {
                            replay_trial(&a.points, &a.outcome, &points)
                        }
                    });
                    if let Some(outcome) = replayed {
                        adopted.push(trial_row(s, strategy, &outcome));
                        self.search.tell_trial(strategy, outcome);
                        continue;
                    }
                    if !pending.trials.contains(&strategy) {
                        // Not out, or answered in an order that does not decide it: ask it (again).
                        Decision::Unit(trial_unit(s, strategy, &points))
                    } else {
                        let mut busy = pending.clone();
                        busy.trials.extend(answers.keys().copied());
                        match s.ask_excluding(&busy) {
                            Some(Ask::Trial { strategy, points }) => Decision::Unit(trial_unit(s, strategy, &points)),
                            _ => Decision::Wait,
                        }
                    }
                }
            };
            self.applied = self.search.trials().len() as i64;
            return (adopted, decision);
        }
    }

    /// Trials done of the trial budget (capped by the space) while the search runs; once it is over
    /// (`done`), of the trials it ran: a search stops once its optimum is certified, so the budget is
    /// only an upper bound, and a completed job's progress says done == total.
    fn progress(&self, done: bool) -> Progress {
        let s = &self.search;
        let o = s.outcome();
        let best = o.optimum.map(|i| {
            crate::spec::json::to_string(
                &serde_json::json!({"params": crate::spec::ParamsDoc::of(s, i), "time": s.strategies()[i].time}),
            )
        });
        let trials = s.trials().len() as i64;
        (trials, if done { trials } else { self.total }, o.evaluations as i64, best)
    }
}

fn trial_unit(s: &Search, strategy: usize, points: &[usize]) -> NewUnit {
    UnitPayload::Trial { strategy, params: crate::spec::ParamsDoc::of(s, strategy), points: points.to_vec() }
        .unit(UnitKind::Trial, strategy as i64)
}

fn certify_unit(strategy: usize) -> NewUnit {
    UnitPayload::Certify { strategy }.unit(UnitKind::Certify, strategy as i64)
}

fn robustness_unit(strategy: usize) -> NewUnit {
    UnitPayload::Robustness { strategy }.unit(UnitKind::Robustness, strategy as i64)
}

/// A trial taken over, as stored (numbered when stored).
fn trial_row(s: &Search, strategy: usize, outcome: &TrialOutcome) -> TrialRow {
    TrialRow {
        trial_index: 0,
        strategy: strategy as i64,
        params: crate::spec::json::to_string(&crate::spec::ParamsDoc::of(s, strategy)),
        feasible: outcome.feasible,
        time: s.strategies()[strategy].time,
        failed_points: crate::spec::json::to_string(&outcome.failed_points),
        simulations: outcome.simulations as i64,
        seconds: outcome.seconds,
        oracle: crate::db::jobs::Oracle::Simulation,
    }
}

/// The answers stored on a job's done trial units and not taken over yet, by strategy.
fn answers_of(rows: Vec<(i64, String, String)>) -> HashMap<usize, Answered> {
    rows.into_iter()
        .filter_map(|(strategy, payload, result)| {
            let asked: TrialAsked = serde_json::from_str(&payload).ok()?;
            let a: Answer = serde_json::from_str(&result).ok()?;
            let outcome = TrialOutcome {
                feasible: a.feasible,
                failed_points: a.failed_points,
                simulations: a.simulations,
                seconds: a.seconds,
                oracle: Oracle::Simulation,
            };
            Some((strategy as usize, Answered { points: asked.points, outcome }))
        })
        .collect()
}

/// Plans a search's next question; claims it for `owner` if it is a unit.
pub(super) async fn plan(jobs: &Jobs, db: &Db, job: &Job, owner: &str, lease_ms: i64) -> anyhow::Result<Plan> {
    let planners = &jobs.inner.planners;
    let slot = planners.slot(&job.id);
    let mut kept = slot.lock().await;
    let planner = match kept.take() {
        Some(p) => p,
        None => match jobs.spec::<SearchSpec>(job).await {
            Ok(spec) => jobs.compute(move || Planner::new(&spec)).await?,
            Err(e) => {
                lifecycle::fail_unplannable(db, &job.id, &format!("the stored spec is invalid: {e}")).await?;
                planners.forget(&job.id);
                return Ok(Plan::Nothing);
            }
        },
    };
    // Read before the job's lock: a certificate stored meanwhile is found by the next plan (asking
    // for it again then conflicts with its done unit and plans nothing).
    let stored_certificate = match planner.certify {
        true => units::results(db, &job.id, UnitKind::Certify).await?.into_iter().next(),
        false => None,
    };
    let stored_certificate = match stored_certificate {
        Some((seq, text)) => Some((
            seq as usize,
            serde_json::from_str::<SearchCertificateDoc>(&text)
                .map_err(|e| anyhow::anyhow!("a corrupt certificate of job {}: {e}", job.id))?,
        )),
        None => None,
    };
    let Some(mut held) = Held::lock_if(db, &job.id, Locked::plannable).await? else {
        planners.forget(&job.id);
        return Ok(Plan::Nothing);
    };
    let tx = held.tx();
    let new = trials::after(tx, &job.id, planner.applied).await?;
    let measures = grids::measures(tx, &job.id).await?;
    let mut pending = Pending::default();
    let mut certifying = false;
    let mut optimum = OptimumState { measured: grids::strategies(tx, &job.id).await?, open: false };
    for (kind, seq) in units::open(tx, &job.id).await? {
        match kind {
            UnitKind::Trial => pending.trials.insert(seq as usize),
            UnitKind::Robustness => pending.robustness.insert(seq as usize),
            UnitKind::Certify => {
                certifying = true;
                true
            }
            UnitKind::Optimum => {
                optimum.open = true;
                false
            }
            _ => false,
        };
    }
    let certification = match stored_certificate {
        Some((strategy, c)) => Certification::Stored(strategy, c),
        None if certifying => Certification::Running,
        None => Certification::Missing,
    };
    let answered = units::trial_answers(tx, &job.id).await?;
    let bench = held.job().oracle == crate::db::jobs::Oracle::Bench;
    let (mut planner, adopted, decision, progress) = jobs
        .compute(move || {
            let mut p = planner;
            p.tell(&new, &measures);
            let (adopted, decision) = p.decide(&mut answers_of(answered), &pending, bench, &optimum, certification);
            let progress = p.progress(matches!(decision, Decision::Done(..)));
            (p, adopted, decision, progress)
        })
        .await?;
    for t in &adopted {
        // The planner is dropped on an error: the next plan rebuilds it from the database.
        anyhow::ensure!(trials::insert_next(held.tx(), &job.id, t).await?, "strategy {} was stored twice", t.strategy);
    }
    let changed = planner.reported.as_ref() != Some(&progress);
    let written = changed.then_some(&progress);
    let (plan, ended) = planners::write(&mut held, written, decision, owner, lease_ms).await?;
    held.commit(false).await?;
    if changed {
        planner.reported = Some(progress);
    }
    if ended {
        tracing::info!(job = %job.id, trials = planner.search.trials().len(), "search completed");
        planners.forget(&job.id);
    } else {
        *kept = Some(planner);
    }
    Ok(plan)
}

/// The R_a points a done trial unit asked (its payload, read beside its stored answer).
#[derive(Debug, serde::Deserialize)]
struct TrialAsked {
    points: Vec<usize>,
}

/// Runs a trial by simulation.
pub(super) async fn trial(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<SearchSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::Trial { strategy, points, .. } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a trial unit without a trial".into()));
    };
    let n = spec.problem.ra_points.len();
    if strategy >= spec.problem.space.len() || points.iter().any(|&i| i >= n) {
        return Err(Failure::Job("a corrupt unit: no such strategy or R_a point".into()));
    }
    let answer = jobs
        .compute(move || {
            let st = build_strategy(&spec.problem, strategy);
            if st.scenario.is_none() {
                return Err(Failure::Job("an invalid strategy was proposed".into()));
            }
            let control = Control { cancel: &cancel, progress: &|_, _| {} };
            let started = Instant::now();
            let outcome = simulate_trial(&spec.problem, &st, &points, &control).map_err(|_| Failure::Stopped)?;
            Ok(Answer {
                feasible: outcome.feasible,
                failed_points: outcome.failed_points,
                simulations: outcome.simulations,
                seconds: started.elapsed().as_secs_f64(),
            })
        })
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    let ran = answer.simulations;
    Ok((Output::Trial { answer: crate::spec::json::to_string(&answer), simulations: ran as i64 }, ran))
}

/// Measures a tied strategy's whole R_g.
pub(super) async fn robustness(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let (grid, ran) = whole_region(run).await?;
    Ok((Output::Robustness(grid), ran))
}

/// Computes a finished search's optimum R_g (its job's last unit).
pub(super) async fn optimum(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let (grid, ran) = whole_region(run).await?;
    Ok((Output::Optimum(grid), ran))
}

/// The whole R_g of the unit's strategy, on its robustness lattice.
async fn whole_region(run: UnitRun<'_>) -> Result<(crate::db::grids::GridRow, u64), Failure> {
    let spec = run.spec::<SearchSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let strategy = unit.seq as usize;
    let job_id = unit.job_id.clone();
    let grid = jobs
        .compute(move || strategy_grid(&spec.problem, strategy, &job_id, strategy as i64, &cancel))
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    let ran = grid.simulations as u64;
    Ok((grid, ran))
}

/// The whole R_g of strategy `strategy` of `problem` on its robustness lattice, as the grid numbered
/// `seq` of job `job_id`: a search's tie-break or optimum, or a design part's figure.
pub(super) fn strategy_grid(
    problem: &grasplab_search::search::Problem,
    strategy: usize,
    job_id: &str,
    seq: i64,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<crate::db::grids::GridRow, Failure> {
    let st = measurable_strategy(problem, strategy)?;
    let scenario = st.scenario.as_ref().expect("a measurable strategy has a scenario");
    let lattice = robustness_lattice(problem, scenario);
    let control = Control { cancel, progress: &|_, _| {} };
    let region = evaluate(scenario, &lattice, Method::Full, &control).map_err(|_| Failure::Stopped)?;
    Ok(grid_row(job_id, seq, &region))
}

/// Strategy `strategy` of `problem`, which has a scenario whose R_g can be measured, or why a unit
/// naming it is corrupt.
pub(super) fn measurable_strategy(
    problem: &grasplab_search::search::Problem,
    strategy: usize,
) -> Result<grasplab_search::search::Strategy, Failure> {
    if strategy >= problem.space.len() {
        return Err(Failure::Job("a corrupt unit: no such strategy".into()));
    }
    let st = build_strategy(problem, strategy);
    match st.scenario {
        Some(_) => Ok(st),
        None => Err(Failure::Job("an invalid strategy was measured".into())),
    }
}

/// Certifies the time step of a search's optimum: its R_g and R_a coverage at converged outcomes.
/// The unit stores the certificate only when done (a crash redoes it), and its simulations count
/// in the job's like any unit's.
pub(super) async fn certify(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<SearchSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::Certify { strategy } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a certify unit without a strategy".into()));
    };
    if strategy >= spec.problem.space.len() {
        return Err(Failure::Job("a corrupt unit: no such strategy".into()));
    }
    let certificate = jobs
        .compute(move || {
            if build_strategy(&spec.problem, strategy).scenario.is_none() {
                return Err(Failure::Job("an invalid strategy was certified".into()));
            }
            let control = Control { cancel: &cancel, progress: &|_, _| {} };
            certify_strategy(&spec, strategy, &control).map_err(|_| Failure::Stopped)
        })
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    let ran = certificate.simulations;
    Ok((Output::Answer { result: crate::spec::json::to_string(&certificate), simulations: ran as i64 }, ran))
}

/// A stored trial as the search's outcome type.
pub(crate) fn outcome_of(t: &TrialRow) -> TrialOutcome {
    TrialOutcome {
        feasible: t.feasible,
        failed_points: serde_json::from_str(&t.failed_points).unwrap_or_default(),
        simulations: t.simulations as u64,
        seconds: t.seconds,
        oracle: t.oracle.into(),
    }
}
