//! Search jobs (`/api/searches`): the fastest strategy whose R_g contains R_a, with its trials (as
//! JSON and CSV), its plots and its optimum with the optimum's R_g.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, Query, document_from_value};
use super::jobs::{
    JobAccepted, JobFields, JobFilter, PlotQuery, budget, cancel, delete, enqueue, idempotency_key, load, take_name,
    take_string,
};
use super::page::{Page, PageQuery, Paged};
use super::response::{Created, Csv, Encoded, Image, Json};
use crate::app::Submission;
use crate::db::jobs::{Job, JobKind, Oracle};
use crate::db::{grids, trials};
use crate::jobs::model::Proposal;
use crate::jobs::region_from_grid;
use crate::plot::{RegionFigure, region_figure, search_figure};
use crate::spec::geometry::GeometryDoc;
use crate::spec::{RegionResultDoc, SearchResultDoc, SearchSpec, SearchSpecDoc, TrialDoc};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::{LazyLock, Mutex};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The trial a bench search waits for: the strategy and the R_a points to try, in order.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ProposalDoc {
    /// The trial's number.
    pub trial_index: i64,
    /// The strategy's index in the space.
    pub strategy: i64,
    /// Its parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: crate::spec::ParamsDoc,
    /// Its time T (s).
    pub time: f64,
    /// The R_a points to try, in order: `[x, y]` or `[x, y, theta]`. Stop at the first failure.
    pub points: Vec<Vec<f64>>,
}

impl From<Proposal> for ProposalDoc {
    fn from(p: Proposal) -> Self {
        ProposalDoc {
            trial_index: p.trial_index,
            strategy: p.strategy as i64,
            params: p.params,
            time: p.time,
            points: p.points,
        }
    }
}

/// A search's speculative trials: run in parallel, not needed by the search's own order.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct SpeculativeDoc {
    /// Trials.
    pub trials: i64,
    /// Their grasp simulations.
    pub simulations: i64,
}

/// A search job: status, progress and its SearchResult (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SearchJobDoc {
    /// What every job says.
    #[serde(flatten)]
    pub job: JobFields,
    /// `simulation` or `bench`: who answers its trials.
    pub oracle: Oracle,
    /// The proposal waiting for bench outcomes, if any.
    pub awaiting_bench: Option<ProposalDoc>,
    /// Trials run speculatively by idle workers that the search's own order did not take (in a job's
    /// detail, not in lists): never in `trials`, `progress` or the result's counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speculative: Option<SpeculativeDoc>,
    /// The SearchResult once completed.
    #[schema(value_type = Option<SearchResultDoc>)]
    pub result: Option<serde_json::Value>,
    /// The SearchSpec.
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
}

/// `?feasible=` filter of a search's trials (paged by [`PageQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct TrialFilter {
    /// Only feasible (true) or infeasible (false) trials.
    pub feasible: Option<bool>,
}

fn search_doc(j: Job) -> SearchJobDoc {
    SearchJobDoc {
        job: JobFields::of(&j),
        oracle: j.oracle,
        awaiting_bench: Proposal::stored(j.awaiting.as_deref()).map(ProposalDoc::from),
        speculative: None,
        result: j.result,
        spec: serde_json::from_str(&j.spec).unwrap_or_default(),
    }
}

/// A search job as a list shows it: its result without its `trials`, which
/// `GET /api/searches/{id}/trials` pages (a list of exhaustive searches would otherwise carry every
/// strategy of their spaces).
fn search_summary(j: Job) -> SearchJobDoc {
    let mut doc = search_doc(j);
    doc.result = doc.result.map(|r| crate::jobs::summary::summarise(JobKind::Search, r));
    doc
}

/// Queues a search job (a SearchSpec, optionally with `name` and `oracle`: `simulation`, the default, or
/// `bench` to answer each trial with physical grasps).
#[utoipa::path(post, path = "/api/searches", tag = "searches", request_body = SearchSpecDoc,
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        problems::BadHeader, problems::IdempotencyConflict, problems::NotJson,
        (status = 422, description = "Invalid SearchSpec", body = Problem, content_type = "application/problem+json")))]
pub async fn create_search(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Search)?;
    let name = take_name(&mut body)?;
    let oracle = match take_string(&mut body, "oracle", 20)? {
        None => Oracle::Simulation,
        Some(text) => Oracle::parse(&text)
            .ok_or_else(|| ApiError::field("/oracle", format!("must be `simulation` or `bench`, not `{text}`")))?,
    };
    super::refs::resolve(&state.db, &mut body).await?;
    let doc: SearchSpecDoc = document_from_value(body)?;
    enqueue(&state, Submission::search(&doc, oracle, budget(&state))?, name, key).await
}

/// Lists search jobs, newest first, each result without its `trials` (page them with
/// `GET /api/searches/{id}/trials`).
#[utoipa::path(get, path = "/api/searches", tag = "searches", params(JobFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<SearchJobDoc>),
        problems::InvalidQuery))]
pub async fn list_searches(
    State(state): State<AppState>,
    Paged(page, f): Paged<JobFilter>,
) -> Result<Json<Page<SearchJobDoc>>, ApiError> {
    super::jobs::list(&state, JobKind::Search, page, &f, search_summary).await
}

/// One search job: status, progress with the best strategy so far, and once completed its SearchResult.
#[utoipa::path(get, path = "/api/searches/{id}", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = SearchJobDoc),
        problems::NoSuchJob))]
pub async fn get_search(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (trials, simulations) = (job.speculative_trials, job.speculative_simulations);
    Encoded::off_runtime(job.stored_bytes, move || {
        let mut doc = search_doc(job);
        doc.speculative = Some(SpeculativeDoc { trials, simulations });
        doc
    })
    .await
}

/// Deletes a finished search job with its trials, grids and units.
#[utoipa::path(delete, path = "/api/searches/{id}", operation_id = "delete_search", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        problems::NoSuchJob, problems::StillActive))]
pub async fn delete_search(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    delete(&state, JobKind::Search, &id).await
}

/// Cancels a search job (its stored trials stay).
#[utoipa::path(post, path = "/api/searches/{id}/cancel", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        problems::NoSuchJob))]
pub async fn cancel_search(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Search, &id).await
}

pub(super) fn trial_doc(t: &trials::TrialRow, spec: &crate::spec::SearchSpec) -> TrialDoc {
    let failed: Vec<usize> = serde_json::from_str(&t.failed_points).unwrap_or_default();
    let with_theta = spec.problem.theta_step.is_some();
    let stored: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&t.params).unwrap_or_default();
    // In the space's order, as the command line prints them.
    let params: Vec<(String, f64)> = spec
        .problem
        .space
        .dims
        .iter()
        .filter_map(|d| {
            stored.get(d.param.name()).map(|v| (d.param.name().to_string(), v.as_f64().unwrap_or(f64::NAN)))
        })
        .collect();
    TrialDoc {
        index: t.trial_index as usize,
        params: crate::spec::ParamsDoc(
            params
                .into_iter()
                .filter_map(|(k, v)| grasplab_search::strategy::Param::from_name(&k).map(|p| (p.name(), v)))
                .collect(),
        ),
        feasible: t.feasible,
        time: t.time,
        failed_points: failed.len(),
        failures: failed
            .iter()
            .filter_map(|&p| spec.problem.ra_points.get(p))
            .map(|(_, pose)| if with_theta { vec![pose.x, pose.y, pose.theta] } else { vec![pose.x, pose.y] })
            .collect(),
        simulations: t.simulations as u64,
        seconds: t.seconds,
        oracle: t.oracle.as_str(),
    }
}

/// A page of a search's trials, in order.
#[utoipa::path(get, path = "/api/searches/{id}/trials", tag = "searches", params(("id" = String, Path, description = "The job's id"), TrialFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<TrialDoc>),
        problems::NoSuchJob, problems::InvalidQuery))]
pub async fn search_trials(
    State(state): State<AppState>,
    Id(id): Id,
    Paged(page, f): Paged<TrialFilter>,
) -> Result<Json<Page<TrialDoc>>, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let spec = state.jobs.spec::<SearchSpec>(&job).await?;
    let (rows, total) = trials::page(&state.db, &id, f.feasible, page).await?;
    Ok(Json(Page::new(rows.iter().map(|t| trial_doc(t, &spec)).collect(), total, page)))
}

/// Every trial of a search as CSV.
#[utoipa::path(get, path = "/api/searches/{id}/trials.csv", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
        problems::NoSuchJob))]
pub async fn search_trials_csv(State(state): State<AppState>, Id(id): Id) -> Result<Csv, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let spec = state.jobs.spec::<SearchSpec>(&job).await?;
    let rows = trials::all(&state.db, &id).await?;
    let names: Vec<&str> = spec.problem.space.dims.iter().map(|d| d.param.name()).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["index"];
    header.extend(&names);
    header.extend(["feasible", "time", "failed_points", "simulations", "seconds", "oracle"]);
    w.write_record(&header)?;
    for t in &rows {
        let d = trial_doc(t, &spec);
        let mut record = vec![d.index.to_string()];
        for n in &names {
            record.push(d.params.0.iter().find(|(k, _)| k == n).map_or(String::new(), |(_, v)| v.to_string()));
        }
        record.extend([
            d.feasible.to_string(),
            d.time.to_string(),
            d.failed_points.to_string(),
            d.simulations.to_string(),
            d.seconds.to_string(),
            d.oracle.to_string(),
        ]);
        w.write_record(&record)?;
    }
    let text = String::from_utf8(w.into_inner().map_err(|e| ApiError::Internal(anyhow::anyhow!("{e}")))?)?;
    Ok(Csv { filename: format!("search-{id}-trials.csv"), text })
}

/// Rebuilds a search from its stored trials and tie-breaking regions (for documents and plots of
/// running searches), on the compute pool.
async fn replay(state: &AppState, job: &Job) -> Result<(grasplab_search::search::Search, Arc<SearchSpec>), ApiError> {
    let spec = state.jobs.spec::<SearchSpec>(job).await?;
    let stored = trials::all(&state.db, &job.id).await?;
    let ties = grids::for_job(&state.db, &job.id).await?;
    state
        .jobs
        .compute_cancellable(move |_| {
            let mut search = spec.search();
            for t in &stored {
                search.tell_trial(t.strategy as usize, crate::jobs::outcome_of(t));
            }
            for g in ties.iter().filter(|g| g.strategy >= 0) {
                search.tell_robustness(g.strategy as usize, g.measure, g.simulations as u64);
            }
            (search, spec)
        })
        .await
        .map_err(ApiError::Internal)
}

/// The search's progress drawn as Fig. 16 (objective of the best strategy and simulations per trial).
#[utoipa::path(get, path = "/api/searches/{id}/plot", tag = "searches", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchJob, problems::InvalidQuery))]
pub async fn search_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (search, _) = replay(&state, &job).await?;
    let title = format!("Search by the {} method", search.method().name());
    q.draw(&state, move |format| {
        let optimum = search.outcome().optimum.and_then(|o| search.strategies()[o].scenario.as_ref());
        search_figure(&SearchResultDoc::new(&search), optimum.map(|s| &s.motion), &title, format)
    })
    .await
}

/// The best strategy's finger paths with R_a and its R_g, as Fig. 17.
#[utoipa::path(get, path = "/api/searches/{id}/strategy-plot", tag = "searches", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchJob, problems::NoFeasibleYet, problems::InvalidQuery))]
pub async fn strategy_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (search, spec) = replay(&state, &job).await?;
    let optimum = optimum_region(&state, &job, &search).await?;
    q.draw(&state, move |format| {
        let figure = RegionFigure {
            region: &optimum.region,
            scenario: &optimum.scenario,
            ra: Some(&spec.ra),
            title: "Optimal robust grasping strategy, with R_a and its R_g",
        };
        region_figure(&figure, format)
    })
    .await
}

/// A search's best strategy: its parameters, time, R_g and geometry (for Fig. 17).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OptimumDoc {
    /// The strategy's index in the space.
    pub strategy: i64,
    /// Its parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: serde_json::Value,
    /// Its time T (s).
    pub time: f64,
    /// Whether no untried strategy can beat it.
    pub certified: bool,
    /// Its R_g over the robustness lattice.
    pub region: RegionResultDoc,
    /// The object's outline, the finger paths and R_a.
    pub geometry: GeometryDoc,
}

/// The best strategy found so far, with its R_g (from the stored grid, or computed once).
#[utoipa::path(get, path = "/api/searches/{id}/optimum", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "The best strategy", body = OptimumDoc),
        problems::NoSuchJob, problems::NoFeasibleYet))]
pub async fn optimum(State(state): State<AppState>, Id(id): Id) -> Result<Json<OptimumDoc>, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (search, spec) = replay(&state, &job).await?;
    let optimum = optimum_region(&state, &job, &search).await?;
    let best = optimum.strategy;
    let params = serde_json::to_value(crate::spec::ParamsDoc::of(&search, best)).unwrap_or_default();
    Ok(Json(OptimumDoc {
        strategy: best as i64,
        params,
        time: search.strategies()[best].time,
        certified: search.outcome().certified,
        region: RegionResultDoc::of(&optimum.region, grasplab_search::Method::Full, Some(&spec.ra), None),
        geometry: GeometryDoc::new(&optimum.scenario, Some(&spec.ra)),
    }))
}

/// A search's best strategy with its R_g over the robustness lattice.
struct OptimumRegion {
    strategy: usize,
    scenario: grasplab_sim::grasp::Scenario,
    region: grasplab_search::Region,
}

/// The R_g computations under way for requests, by job and strategy: concurrent first reads of an
/// optimum wait for the one computation (the first request's) instead of each running their own.
type Flight = Arc<tokio::sync::Mutex<Option<Arc<grasplab_search::Region>>>>;
static FLIGHTS: LazyLock<Mutex<HashMap<(String, usize), Flight>>> = LazyLock::new(Default::default);

/// The best strategy of `search` (the replay of `job`) and its R_g: a stored grid when there is one
/// (the search's own tie-breaking R_g, or its optimum's, computed as the job's last unit or for an
/// earlier request); else computed here, once for all the requests asking at the same time, on the
/// request compute pool, and — once the job has ended, so that its optimum cannot change — stored.
async fn optimum_region(
    state: &AppState,
    job: &Job,
    search: &grasplab_search::search::Search,
) -> Result<OptimumRegion, ApiError> {
    let best =
        search.outcome().optimum.ok_or_else(|| ApiError::Conflict("no feasible strategy has been found yet".into()))?;
    let scenario = search.strategies()[best].scenario.clone().expect("a feasible strategy has a scenario");
    let key = (job.id.clone(), best);
    let flight = FLIGHTS.lock().expect("flights").entry(key.clone()).or_default().clone();
    let mut computed = flight.lock().await;
    if let Some(region) = computed.as_ref() {
        return Ok(OptimumRegion { strategy: best, scenario, region: (**region).clone() });
    }
    if let Some(mut region) = grids::get(&state.db, &job.id, best as i64).await?.and_then(|g| region_from_grid(&g)) {
        // A robustness lattice is evaluated in full: every point not simulated was settled by the
        // pre-check (a grid stores only how many were simulated).
        region.stats.prechecked = region.stats.total - region.stats.simulated;
        forget_flight(&key, &flight);
        return Ok(OptimumRegion { strategy: best, scenario, region });
    }
    let lattice = grasplab_search::search::robustness_lattice(search.problem(), &scenario);
    state.metrics.optimum_computed();
    let (scenario, region) = state
        .jobs
        .compute_cancellable(move |cancel| {
            let control = grasplab_search::Control { cancel, progress: &|_, _| {} };
            let region = grasplab_search::evaluate(&scenario, &lattice, grasplab_search::Method::Full, &control).ok();
            region.map(|r| (scenario, r))
        })
        .await?
        .ok_or_else(stopped)?;
    if !job.status.is_active() {
        grids::insert_optimum(&state.db, &crate::jobs::grid_row(&job.id, best as i64, &region)).await?;
    }
    // The requests waiting on this flight take the region; later ones read the stored grid (or,
    // for a running job, compute anew: its optimum may change).
    *computed = Some(Arc::new(region.clone()));
    drop(computed);
    forget_flight(&key, &flight);
    Ok(OptimumRegion { strategy: best, scenario, region })
}

/// Removes a finished flight from [`FLIGHTS`] (unless a newer one replaced it).
fn forget_flight(key: &(String, usize), flight: &Flight) {
    let mut flights = FLIGHTS.lock().expect("flights");
    if flights.get(key).is_some_and(|f| Arc::ptr_eq(f, flight)) {
        flights.remove(key);
    }
}

/// The error of a computation stopped by its cancellation flag: only seen by a request that has
/// gone (its future is dropped), so it is never sent.
fn stopped() -> ApiError {
    ApiError::Internal(anyhow::anyhow!("the computation was cancelled"))
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create_search, list_searches))
        .routes(routes!(get_search, delete_search))
        .routes(routes!(cancel_search))
        .routes(routes!(search_trials))
        .routes(routes!(search_trials_csv))
        .routes(routes!(search_plot))
        .routes(routes!(strategy_plot))
        .routes(routes!(optimum))
}
