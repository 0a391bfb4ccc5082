//! Design jobs as units: one unit per (hand, part) search and per tied strategy's R_g that the
//! design asks for, so that any number of workers, on any machine, share one design.
//!
//! A worker plans the next unit under the job's row lock. Its [`Planner`] (kept between plans in
//! this process, rebuilt from the database when missing) holds the design's ask/tell state: it is
//! told every answered unit not told yet, in the order the units were asked, and then asked for the
//! next unit with the units still out excluded ([`Design::ask_excluding`]). With one worker this is
//! exactly the command line's run; with several, the answers arrive in another order, which gives
//! the same certified best hand and total (the design's pruning is sound in any order) but may spend
//! different simulations on the losers.
//!
//! Once the design is over, its best hand's chosen strategy of each part has its whole R_g computed
//! by one `part_optimum` unit per part, stored as a grid (for the part's Fig. 17), before the job
//! completes: a request never computes one.
//!
//! A part stopped at a time limit and asked again with a wider one is searched again from its start
//! by the unit (a unit keeps no search state between claims, so that any worker can take it): the
//! search is deterministic, so the first part of the new run repeats the old one, and only the
//! simulations beyond it count in the design's result, as on the command line. The job's own
//! simulation count (its progress and budget) includes the repeat.

use super::lifecycle::{self, Held};
use super::model::UnitPayload;
use super::planners::{self, Decision, Planners, Progress};
use super::{Failure, Jobs, Output, Plan, UnitRun};
use crate::db::jobs::{Job, JobKind, Locked};
use crate::db::units::{self, UnitKind};
use crate::db::{Db, grids};
use crate::spec::{DesignResultDoc, DesignSpec};
use grasplab_search::Control;
use grasplab_search::design::{
    Design, DesignAsk, DesignMethod, PartSolution, Task, Unit as Asked, Verdict, solve_part, time_simulations,
};
use grasplab_search::search::{Search, simulate_robustness};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Instant;

/// The design planners of a process.
pub(super) type DesignPlanners = Planners<Planner>;

/// What a `part_search` unit found, stored on the unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SearchAnswer {
    /// What the search proved.
    verdict: VerdictRecord,
    /// Grasp simulations of this run (from the search's start).
    evaluations: u64,
    /// Trials of this run.
    trials: usize,
    /// Whether the verdict is proved.
    certified: bool,
}

/// A [`Verdict`] as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum VerdictRecord {
    Solved { time: f64, ties: Vec<usize>, measured: Vec<(usize, f64)> },
    Infeasible,
    AboveLimit { lower_bound: f64 },
}

impl From<&Verdict> for VerdictRecord {
    fn from(v: &Verdict) -> Self {
        match v {
            Verdict::Solved { time, ties, measured } => {
                VerdictRecord::Solved { time: *time, ties: ties.clone(), measured: measured.clone() }
            }
            Verdict::Infeasible => VerdictRecord::Infeasible,
            Verdict::AboveLimit { lower_bound } => VerdictRecord::AboveLimit { lower_bound: *lower_bound },
        }
    }
}

impl From<VerdictRecord> for Verdict {
    fn from(v: VerdictRecord) -> Self {
        match v {
            VerdictRecord::Solved { time, ties, measured } => Verdict::Solved { time, ties, measured },
            VerdictRecord::Infeasible => Verdict::Infeasible,
            VerdictRecord::AboveLimit { lower_bound } => Verdict::AboveLimit { lower_bound },
        }
    }
}

/// What a `part_robustness` unit found, stored on the unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobustnessAnswer {
    /// The R_g measure of the strategy.
    measure: f64,
    /// Its simulations.
    simulations: u64,
}

/// A design kept up to date with the database.
pub(super) struct Planner {
    spec: Arc<DesignSpec>,
    /// Every (hand, part) search, prepared and never run: the strategies, their times and the
    /// bounds the design started from, for the result's parameters.
    searches: Vec<Vec<Search>>,
    design: Design,
    /// The units told, by number.
    told: BTreeSet<i64>,
    /// The progress last written.
    reported: Option<Progress>,
}

/// Where the best hand's R_g figures stand: the parts with a stored grid, and those whose unit is out.
#[derive(Debug, Default)]
struct Figures {
    stored: BTreeSet<usize>,
    open: BTreeSet<usize>,
}

impl Planner {
    fn new(spec: Arc<DesignSpec>) -> Planner {
        let searches = spec.searches();
        let design = spec.design(&searches);
        Planner { spec, searches, design, told: BTreeSet::new(), reported: None }
    }

    /// Tells the design an answered unit (asked as `kind` with `payload`).
    fn tell(&mut self, kind: UnitKind, payload: &str, answer: &str) -> anyhow::Result<()> {
        match UnitPayload::parse(kind, payload).map_err(anyhow::Error::msg)? {
            UnitPayload::PartSearch { hand, part, limit } => {
                self.check(hand, part)?;
                let a: SearchAnswer = serde_json::from_str(answer)?;
                // A part searched again from its start repeats its earlier run first.
                let (before_evaluations, before_trials) =
                    self.design.solution(hand, part).map_or((0, 0), |s| (s.evaluations, s.trials));
                let solution = PartSolution {
                    verdict: a.verdict.into(),
                    evaluations: a.evaluations.saturating_sub(before_evaluations),
                    trials: a.trials.saturating_sub(before_trials),
                    certified: a.certified,
                };
                self.design.tell_search(&Task { hand, part, limit }, solution);
            }
            UnitPayload::PartRobustness { hand, part, strategy } => {
                self.check(hand, part)?;
                let a: RobustnessAnswer = serde_json::from_str(answer)?;
                self.design.tell_robustness(hand, part, strategy, a.measure, a.simulations);
            }
            other => anyhow::bail!("a design cannot take a {other:?} unit"),
        }
        Ok(())
    }

    fn check(&self, hand: usize, part: usize) -> anyhow::Result<()> {
        anyhow::ensure!(hand < self.design.hands() && part < self.design.parts(), "a corrupt unit: no such pair");
        Ok(())
    }

    /// The next unit, numbered `seq`, while `pending` is out.
    fn decide(&self, pending: &BTreeSet<Asked>, figures: &Figures, seq: i64) -> Decision {
        match self.design.ask_excluding(pending) {
            None => Decision::Wait,
            Some(DesignAsk::Search(task)) => {
                let payload = UnitPayload::PartSearch { hand: task.hand, part: task.part, limit: task.limit };
                Decision::Unit(payload.unit(UnitKind::PartSearch, seq))
            }
            Some(DesignAsk::Robustness { hand, part, strategy }) => {
                Decision::Unit(UnitPayload::PartRobustness { hand, part, strategy }.unit(UnitKind::PartRobustness, seq))
            }
            Some(DesignAsk::Done) => {
                let outcome = self.design.outcome();
                if let Some(hand) = outcome.best {
                    let missing = |p: &usize| !figures.stored.contains(p);
                    let chosen = |p: usize| outcome.candidates[hand].parts[p].optimum;
                    let next = (0..self.design.parts()).filter(missing).find(|p| !figures.open.contains(p));
                    if let Some((part, strategy)) = next.and_then(|p| Some((p, chosen(p)?))) {
                        let payload = UnitPayload::PartRobustness { hand, part, strategy };
                        return Decision::Unit(payload.unit(UnitKind::PartOptimum, seq));
                    }
                    if (0..self.design.parts()).any(|p| missing(&p) && figures.open.contains(&p)) {
                        return Decision::Wait;
                    }
                }
                let doc = DesignResultDoc::new(&self.spec, &self.design, &self.searches);
                let value = serde_json::to_value(&doc).unwrap_or_default();
                let summary = super::summary::summarise(JobKind::Design, value);
                Decision::Done(crate::spec::json::to_string(&doc), crate::spec::json::to_string(&summary))
            }
        }
    }

    /// Pairs settled of all, simulations, and the best complete hand so far.
    fn progress(&self) -> Progress {
        let outcome = self.design.outcome();
        let pairs = (self.design.hands() * self.design.parts()) as i64;
        let best = outcome.best.and_then(|h| {
            let total = outcome.candidates[h].total?;
            Some(crate::spec::json::to_string(&serde_json::json!({"hand": self.spec.hands[h], "total_time": total})))
        });
        (self.design.settled() as i64, pairs, outcome.evaluations as i64, best)
    }
}

/// The unit a design asked for, as the design names it (a figure's unit is none of the design's).
fn asked(kind: UnitKind, payload: &str) -> Option<Asked> {
    match (kind, UnitPayload::parse(kind, payload).ok()?) {
        (UnitKind::PartSearch, UnitPayload::PartSearch { hand, part, .. }) => Some(Asked::Search { hand, part }),
        (UnitKind::PartRobustness, UnitPayload::PartRobustness { hand, part, strategy }) => {
            Some(Asked::Robustness { hand, part, strategy })
        }
        _ => None,
    }
}

/// The part of a figure's unit.
fn figure_part(payload: &str) -> Option<usize> {
    match UnitPayload::parse(UnitKind::PartOptimum, payload).ok()? {
        UnitPayload::PartRobustness { part, .. } => Some(part),
        _ => None,
    }
}

/// Plans a design's next unit; claims it for `owner` if there is one.
pub(super) async fn plan(jobs: &Jobs, db: &Db, job: &Job, owner: &str, lease_ms: i64) -> anyhow::Result<Plan> {
    let planners = &jobs.inner.design_planners;
    let slot = planners.slot(&job.id);
    let mut kept = slot.lock().await;
    let planner = match kept.take() {
        Some(p) => p,
        None => match jobs.spec::<DesignSpec>(job).await {
            Ok(spec) => jobs.compute(move || Planner::new(spec)).await?,
            Err(e) => {
                lifecycle::fail_unplannable(db, &job.id, &format!("the stored spec is invalid: {e}")).await?;
                planners.forget(&job.id);
                return Ok(Plan::Nothing);
            }
        },
    };
    let Some(mut held) = Held::lock_if(db, &job.id, Locked::plannable).await? else {
        planners.forget(&job.id);
        return Ok(Plan::Nothing);
    };
    let tx = held.tx();
    // A figure's unit stores a grid, not an answer: it is never told to the design.
    let answered: Vec<_> =
        units::answered(tx, &job.id).await?.into_iter().filter(|a| a.0 != UnitKind::PartOptimum).collect();
    let open = units::open_payloads(tx, &job.id).await?;
    let pending: BTreeSet<Asked> = open.iter().filter_map(|(kind, _, p)| asked(*kind, p)).collect();
    let figures = Figures {
        stored: grids::strategies(tx, &job.id).await?.into_iter().map(|p| p as usize).collect(),
        open: open.iter().filter(|u| u.0 == UnitKind::PartOptimum).filter_map(|(_, _, p)| figure_part(p)).collect(),
    };
    // Units are never removed while their job lives, so their count numbers the next one.
    let seq = units::count(tx, &job.id).await?;
    let id = job.id.clone();
    let computed = jobs
        .compute(move || {
            let mut p = planner;
            for (kind, seq, payload, answer) in &answered {
                if p.told.insert(*seq) {
                    p.tell(*kind, payload, answer).map_err(|e| e.context(format!("unit {seq} of design {id}")))?;
                }
            }
            let decision = p.decide(&pending, &figures, seq);
            let progress = p.progress();
            Ok::<_, anyhow::Error>((p, decision, progress))
        })
        .await?;
    let (mut planner, decision, progress) = match computed {
        Ok(c) => c,
        Err(e) => {
            held.rollback().await?;
            lifecycle::fail_unplannable(db, &job.id, &format!("{e:#}")).await?;
            planners.forget(&job.id);
            return Ok(Plan::Nothing);
        }
    };
    let changed = planner.reported.as_ref() != Some(&progress);
    let written = changed.then_some(&progress);
    let (plan, ended) = planners::write(&mut held, written, decision, owner, lease_ms).await?;
    held.commit(false).await?;
    if changed {
        planner.reported = Some(progress);
    }
    if ended {
        tracing::info!(job = %job.id, "design completed");
        planners.forget(&job.id);
    } else {
        *kept = Some(planner);
    }
    Ok(plan)
}

/// Runs a (hand, part) search up to the unit's limit, from the search's start.
pub(super) async fn part_search(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<DesignSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::PartSearch { hand, part, limit } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a part_search unit without a pair".into()));
    };
    let search_spec = pair(&spec, hand, part)?.clone();
    let measure_ties = spec.method == DesignMethod::Exhaustive;
    let (answer, ran) = jobs
        .compute(move || {
            let mut search = search_spec.search();
            let prepared = time_simulations(&search);
            let control = Control { cancel: &cancel, progress: &|_, _| {} };
            let started = Instant::now();
            let clock = || started.elapsed().as_secs_f64();
            let s = solve_part(&mut search, limit, measure_ties, &control, &clock).map_err(|_| Failure::Stopped)?;
            let answer = SearchAnswer {
                verdict: (&s.verdict).into(),
                evaluations: s.evaluations,
                trials: s.trials,
                certified: s.certified,
            };
            Ok::<_, Failure>((answer, s.evaluations + prepared))
        })
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    Ok((Output::Answer { result: crate::spec::json::to_string(&answer), simulations: ran as i64 }, ran))
}

/// Measures a tied strategy's whole R_g for one (hand, part).
pub(super) async fn part_robustness(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<DesignSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::PartRobustness { hand, part, strategy } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a part_robustness unit without a strategy".into()));
    };
    let search_spec = pair(&spec, hand, part)?.clone();
    let answer = jobs
        .compute(move || {
            // The one strategy, not the whole search: preparing every strategy of a polygon part
            // costs a simulation each.
            let problem = &search_spec.problem;
            let st = super::search::measurable_strategy(problem, strategy)?;
            let control = Control { cancel: &cancel, progress: &|_, _| {} };
            let (measure, simulations) = simulate_robustness(problem, &st, &control).map_err(|_| Failure::Stopped)?;
            Ok::<_, Failure>(RobustnessAnswer { measure, simulations })
        })
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    let ran = answer.simulations;
    Ok((Output::Answer { result: crate::spec::json::to_string(&answer), simulations: ran as i64 }, ran))
}

/// Computes the whole R_g of the best hand's chosen strategy of a part, as a grid whose strategy
/// column is the part.
pub(super) async fn part_optimum(run: UnitRun<'_>) -> Result<(Output, u64), Failure> {
    let spec = run.spec::<DesignSpec>().await?;
    let UnitRun { jobs, unit, cancel, .. } = run;
    let UnitPayload::PartRobustness { hand, part, strategy } = UnitPayload::of(unit).map_err(Failure::Job)? else {
        return Err(Failure::Job("a part_optimum unit without a strategy".into()));
    };
    let search_spec = pair(&spec, hand, part)?.clone();
    let job_id = unit.job_id.clone();
    let grid = jobs
        .compute(move || super::search::strategy_grid(&search_spec.problem, strategy, &job_id, part as i64, &cancel))
        .await
        .map_err(|e| Failure::Job(format!("{e:#}")))??;
    let ran = grid.simulations as u64;
    Ok((Output::Optimum(grid), ran))
}

/// The search spec of (hand, part), or why the unit is corrupt.
fn pair(spec: &DesignSpec, hand: usize, part: usize) -> Result<&crate::spec::SearchSpec, Failure> {
    spec.specs.get(hand).and_then(|row| row.get(part)).ok_or(Failure::Job("a corrupt unit: no such pair".into()))
}
