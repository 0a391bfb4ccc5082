//! Region and search jobs: queued on POST (202 and a Location), run by the worker pool, with their
//! progress, results, trials, exports, plots, cancellation, and a search's bench proposals.

use super::AppState;
use super::error::{ApiError, Problem};
use super::extract::{Id, JsonBody, PageQuery, Query, from_value};
use super::response::{Created, Csv, Encoded, Image, Json};
pub use crate::db::jobs::JobStatus;
use crate::db::jobs::{self as jobs_db, Job, JobKind, NewJob, Oracle};
use crate::db::{grids, trials};
use crate::jobs::model::Proposal;
use crate::jobs::region_from_grid;
use crate::json::coordinate;
use crate::plot::{Format, RegionFigure, region_figure, search_figure};
use crate::spec::geometry::GeometryDoc;
use crate::spec::{
    DEFAULT_SAMPLE_INTERVAL, RegionResultDoc, RegionSpecDoc, SearchResultDoc, SearchSpecDoc, SimulationResultDoc,
    TrialDoc, parse_region_spec, parse_search_spec, run_simulation,
};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use grasplab_sim::geometry::Pose;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Longest accepted `Idempotency-Key` header.
const MAX_IDEMPOTENCY_KEY: usize = 200;

/// A job was accepted (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct JobAccepted {
    /// Its id.
    pub id: String,
    /// `queued` (or its current status, for a repeated idempotency key).
    pub status: JobStatus,
}

/// A job's progress (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ProgressDoc {
    /// Units done: trials for a search, lattice points for a region.
    pub done: i64,
    /// Units in all: a region's lattice points; a search's trial budget, capped by its space, while it
    /// runs (an upper bound: it stops once its optimum is certified), and the trials it ran once it has
    /// completed. A completed job's progress always says `done` == `total`.
    pub total: i64,
    /// Grasp simulations run so far.
    pub simulations: i64,
    /// A search's best strategy so far: `{params, time}`.
    #[schema(value_type = Option<Object>)]
    pub best: Option<serde_json::Value>,
}

/// A search's speculative trials: run in parallel, not needed by the search's own order.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct SpeculativeDoc {
    /// Trials.
    pub trials: i64,
    /// Their grasp simulations.
    pub simulations: i64,
}

/// A region job: status, progress and its RegionResult (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RegionJobDoc {
    /// Its id.
    pub id: String,
    /// Its name.
    pub name: String,
    /// `queued`, `running`, `completed`, `failed` or `cancelled`.
    pub status: JobStatus,
    /// Progress.
    pub progress: ProgressDoc,
    /// The RegionResult once completed.
    #[schema(value_type = Option<RegionResultDoc>)]
    pub result: Option<serde_json::Value>,
    /// The RegionSpec.
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
    /// Why it failed.
    pub error: Option<String>,
    /// Times claimed by a worker.
    pub attempts: i64,
    /// Created (RFC 3339).
    pub created_at: String,
    /// Last changed.
    pub updated_at: String,
    /// First started.
    pub started_at: Option<String>,
    /// Ended.
    pub finished_at: Option<String>,
}

/// A search job: status, progress and its SearchResult (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SearchJobDoc {
    /// Its id.
    pub id: String,
    /// Its name.
    pub name: String,
    /// `queued`, `running`, `completed`, `failed` or `cancelled`.
    pub status: JobStatus,
    /// `simulation` or `bench`: who answers its trials.
    pub oracle: Oracle,
    /// Progress.
    pub progress: ProgressDoc,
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
    /// Why it failed.
    pub error: Option<String>,
    /// Times claimed by a worker.
    pub attempts: i64,
    /// Created (RFC 3339).
    pub created_at: String,
    /// Last changed.
    pub updated_at: String,
    /// First started.
    pub started_at: Option<String>,
    /// Ended.
    pub finished_at: Option<String>,
}

/// A page of region jobs.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RegionJobList {
    /// This page, newest first.
    pub items: Vec<RegionJobDoc>,
    /// How many match.
    pub total: i64,
    /// Items skipped.
    pub offset: i64,
    /// Page size.
    pub limit: i64,
}

/// A page of search jobs.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SearchJobList {
    /// This page, newest first.
    pub items: Vec<SearchJobDoc>,
    /// How many match.
    pub total: i64,
    /// Items skipped.
    pub offset: i64,
    /// Page size.
    pub limit: i64,
}

/// A page of trials.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialList {
    /// This page, in trial order.
    pub items: Vec<TrialDoc>,
    /// How many match.
    pub total: i64,
    /// Items skipped.
    pub offset: i64,
    /// Page size.
    pub limit: i64,
}

/// `?status=` filter and page of job lists.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct JobFilter {
    /// Only jobs with this status.
    pub status: Option<JobStatus>,
    /// Only jobs whose name contains this (literally: `%` and `_` are characters).
    pub name: Option<String>,
    /// Items to skip (default 0).
    #[param(minimum = 0)]
    pub offset: Option<i64>,
    /// Most items to return (default 50, at most 500).
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<i64>,
}

/// `?offset=&limit=&feasible=` of a search's trials.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct TrialFilter {
    /// Only feasible (true) or infeasible (false) trials.
    pub feasible: Option<bool>,
    /// Items to skip (default 0).
    #[param(minimum = 0)]
    pub offset: Option<i64>,
    /// Most items to return (default 50, at most 500).
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<i64>,
}

/// `?format=` of plots.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PlotQuery {
    /// `svg` (default) or `png`.
    pub format: Option<PlotFormat>,
}

/// A plot format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PlotFormat {
    /// Scalable vector graphics.
    Svg,
    /// Portable network graphics.
    Png,
}

impl PlotQuery {
    pub(super) fn format(&self) -> Format {
        match self.format {
            Some(PlotFormat::Png) => Format::Png,
            _ => Format::Svg,
        }
    }
}

/// The stored text a job's document is made from.
pub(super) fn stored_bytes(job: &Job) -> usize {
    job.spec.len() + job.result.as_ref().map_or(0, String::len)
}

pub(super) fn parse_json(text: &Option<String>) -> Option<serde_json::Value> {
    text.as_deref().and_then(|t| serde_json::from_str(t).ok())
}

pub(super) fn progress(j: &Job) -> ProgressDoc {
    ProgressDoc {
        done: j.progress_done,
        total: j.progress_total,
        simulations: j.simulations,
        best: parse_json(&j.best),
    }
}

fn region_doc(j: Job) -> RegionJobDoc {
    RegionJobDoc {
        progress: progress(&j),
        result: parse_json(&j.result),
        spec: serde_json::from_str(&j.spec).unwrap_or_default(),
        id: j.id,
        name: j.name,
        status: j.status,
        error: j.error,
        attempts: j.attempts,
        created_at: j.created_at,
        updated_at: j.updated_at,
        started_at: j.started_at,
        finished_at: j.finished_at,
    }
}

fn search_doc(j: Job) -> SearchJobDoc {
    SearchJobDoc {
        progress: progress(&j),
        awaiting_bench: Proposal::stored(j.awaiting.as_deref()).map(ProposalDoc::from),
        speculative: None,
        result: parse_json(&j.result),
        spec: serde_json::from_str(&j.spec).unwrap_or_default(),
        id: j.id,
        name: j.name,
        status: j.status,
        oracle: j.oracle,
        error: j.error,
        attempts: j.attempts,
        created_at: j.created_at,
        updated_at: j.updated_at,
        started_at: j.started_at,
        finished_at: j.finished_at,
    }
}

/// Takes the job-level fields (`name`, and `oracle` for searches) out of a body.
pub(super) fn take_string(body: &mut serde_json::Value, field: &str, max: usize) -> Result<Option<String>, ApiError> {
    let Some(map) = body.as_object_mut() else { return Ok(None) };
    match map.remove(field) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(serde_json::Value::String(s)) if s.len() <= max => Ok(Some(s)),
        Some(_) => Err(ApiError::field(format!("/{field}"), format!("must be a string of at most {max} characters"))),
    }
}

pub(super) fn idempotency_key(headers: &HeaderMap, kind: JobKind) -> Result<Option<String>, ApiError> {
    match headers.get("idempotency-key") {
        None => Ok(None),
        Some(v) => match v.to_str() {
            Ok(s) if !s.is_empty() && s.len() <= MAX_IDEMPOTENCY_KEY => Ok(Some(format!("{}:{s}", kind.as_str()))),
            _ => Err(ApiError::BadRequest(format!(
                "Idempotency-Key must be 1 to {MAX_IDEMPOTENCY_KEY} visible characters"
            ))),
        },
    }
}

/// Refuses a job that would run more simulations than `--max-job-cost`, before anything is stored.
pub(super) fn within_budget(state: &AppState, pointer: &str, cost: u64, what: &str) -> Result<(), ApiError> {
    let budget = state.config.max_job_cost;
    if cost > budget {
        return Err(ApiError::field(
            pointer,
            format!("the job would run up to {cost} simulations ({what}); the budget is {budget} (--max-job-cost)"),
        ));
    }
    Ok(())
}

pub(super) async fn enqueue(
    state: &AppState,
    kind: JobKind,
    name: &str,
    spec: &str,
    oracle: Oracle,
    total: i64,
    key: Option<String>,
) -> Result<Created<JobAccepted>, ApiError> {
    let id = uuid::Uuid::new_v4().to_string();
    let stored = match jobs_db::insert(
        &state.db,
        &NewJob { id: &id, kind, name, spec, oracle, total, idempotency_key: key.as_deref() },
    )
    .await?
    {
        jobs_db::Inserted::New(id) | jobs_db::Inserted::Existing(id) => id,
        jobs_db::Inserted::Conflict(other) => {
            return Err(ApiError::Conflict(format!(
                "the Idempotency-Key was used for job {other} with a different request; send a new key for a new job"
            )));
        }
    };
    state.jobs.notify();
    let status = jobs_db::get(&state.db, kind, &stored).await?.map_or(JobStatus::Queued, |j| j.status);
    let collection = match kind {
        JobKind::Region => "regions",
        JobKind::Search => "searches",
        JobKind::Calibration => "calibrations",
    };
    Ok(Created {
        status: StatusCode::ACCEPTED,
        location: format!("/api/{collection}/{stored}"),
        body: JobAccepted { id: stored, status },
    })
}

/// Queues a region job (a RegionSpec, optionally with `name`, whose object, hand and R_a may be given
/// by id). Send an `Idempotency-Key` header to make retries safe: the same key makes one job.
#[utoipa::path(post, path = "/api/regions", tag = "regions", request_body = RegionSpecDoc,
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        (status = 400, description = "Bad header", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The Idempotency-Key was used with a different request", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid RegionSpec", body = Problem, content_type = "application/problem+json")))]
pub async fn create_region(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Region)?;
    let name = take_string(&mut body, "name", 200)?.unwrap_or_default();
    super::refs::resolve(&state.db, &mut body).await?;
    let doc: RegionSpecDoc = from_value(body)?;
    let spec = doc.validate()?;
    within_budget(&state, "/lattice", spec.lattice.len() as u64, "lattice points")?;
    let text = crate::json::to_string(&doc);
    enqueue(&state, JobKind::Region, &name, &text, Oracle::Simulation, spec.lattice.len() as i64, key).await
}

/// Lists region jobs, newest first.
#[utoipa::path(get, path = "/api/regions", tag = "regions", params(JobFilter),
    responses((status = 200, description = "A page", body = RegionJobList),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn list_regions(
    State(state): State<AppState>,
    Query(f): Query<JobFilter>,
) -> Result<Json<RegionJobList>, ApiError> {
    let page = PageQuery { offset: f.offset, limit: f.limit }.page()?;
    let (rows, total) =
        jobs_db::list(&state.db, JobKind::Region, f.status.map(JobStatus::as_str), f.name.as_deref(), page).await?;
    Ok(Json(RegionJobList {
        items: rows.into_iter().map(region_doc).collect(),
        total,
        offset: page.offset,
        limit: page.limit,
    }))
}

pub(super) async fn load(state: &AppState, kind: JobKind, id: &str) -> Result<Job, ApiError> {
    let what = match kind {
        JobKind::Region => "region job",
        JobKind::Search => "search job",
        JobKind::Calibration => "calibration job",
    };
    jobs_db::get(&state.db, kind, id).await?.ok_or_else(|| ApiError::not_found(what, id))
}

/// One region job: status, progress and, once completed, its RegionResult.
#[utoipa::path(get, path = "/api/regions/{id}", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = RegionJobDoc),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn get_region(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    Encoded::off_runtime(stored_bytes(&job), move || region_doc(job)).await
}

pub(super) async fn cancel(
    state: &AppState,
    kind: JobKind,
    id: &str,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    load(state, kind, id).await?;
    let status = crate::db::units::request_cancel(&state.db, kind, id).await?.unwrap_or(JobStatus::Cancelled);
    state.jobs.cancel_local(id);
    Ok((StatusCode::ACCEPTED, Json(JobAccepted { id: id.to_string(), status })))
}

/// Deletes a finished job with everything it made; what stays and what refuses is in
/// docs/formats/jobs.md.
pub(super) async fn delete(state: &AppState, kind: JobKind, id: &str) -> Result<StatusCode, ApiError> {
    match jobs_db::delete(&state.db, kind, id).await? {
        jobs_db::Deleted::Yes => Ok(StatusCode::NO_CONTENT),
        jobs_db::Deleted::Missing => {
            Err(load(state, kind, id).await.err().unwrap_or_else(|| ApiError::NotFound(id.into())))
        }
        jobs_db::Deleted::Active => Err(ApiError::Conflict(format!(
            "the job is still queued or running: cancel it first (POST /api/{}/{id}/cancel)",
            kind.collection()
        ))),
        jobs_db::Deleted::Verified(ids) => Err(ApiError::Conflict(format!(
            "{} verification(s) compare with this region ({}): delete them first",
            ids.len(),
            ids.iter().take(5).cloned().collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// Deletes a finished region job with its grid and units; its verifications must be deleted first.
#[utoipa::path(delete, path = "/api/regions/{id}", operation_id = "delete_region", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Still queued or running, or verifications compare with it", body = Problem, content_type = "application/problem+json")))]
pub async fn delete_region(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    delete(&state, JobKind::Region, &id).await
}

/// Deletes a finished search job with its trials, grids and units.
#[utoipa::path(delete, path = "/api/searches/{id}", operation_id = "delete_search", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Still queued or running", body = Problem, content_type = "application/problem+json")))]
pub async fn delete_search(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    delete(&state, JobKind::Search, &id).await
}

/// Cancels a region job: a queued one at once, a running one within one batch of simulations.
#[utoipa::path(post, path = "/api/regions/{id}/cancel", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn cancel_region(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Region, &id).await
}

pub(super) async fn region_grid(state: &AppState, id: &str) -> Result<(Job, grasplab_search::Region), ApiError> {
    let job = load(state, JobKind::Region, id).await?;
    let grid = grids::get(&state.db, id, -1)
        .await?
        .ok_or_else(|| ApiError::Conflict(format!("region job {id} has no grid yet (status {})", job.status)))?;
    let region = region_from_grid(&grid)
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("the stored grid of {id} is unreadable")))?;
    Ok((job, region))
}

/// The region's cells as CSV: `x,y,theta,outcome` (one row per lattice point).
#[utoipa::path(get, path = "/api/regions/{id}/cells.csv", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not computed yet", body = Problem, content_type = "application/problem+json")))]
pub async fn region_csv(State(state): State<AppState>, Id(id): Id) -> Result<Csv, ApiError> {
    let (_, region) = region_grid(&state, &id).await?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["x", "y", "theta", "outcome"]).map_err(|e| ApiError::Internal(e.into()))?;
    for (i, c) in region.cells.iter().enumerate() {
        let p = region.lattice.pose(i);
        w.write_record([coordinate(p.x), coordinate(p.y), coordinate(p.theta), c.name().to_string()])
            .map_err(|e| ApiError::Internal(e.into()))?;
    }
    let text = String::from_utf8(w.into_inner().map_err(|e| ApiError::Internal(anyhow::anyhow!("{e}")))?)
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Csv { filename: format!("region-{id}.csv"), text })
}

/// The region drawn as Fig. 9 (2-D) or Fig. 11 (3-D).
#[utoipa::path(get, path = "/api/regions/{id}/plot", tag = "regions", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not computed yet", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn region_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let (job, region) = region_grid(&state, &id).await?;
    let spec = parse_region_spec(job.spec.as_bytes())?;
    let format = q.format();
    let title =
        if job.name.is_empty() { "Permissible initial pose error region".to_string() } else { job.name.clone() };
    let bytes = state
        .jobs
        .compute_cancellable(move |_| {
            let figure =
                RegionFigure { region: &region, scenario: &spec.setup.scenario, ra: spec.ra.as_ref(), title: &title };
            region_figure(&figure, format)
        })
        .await?
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Image { content_type: format.content_type(), bytes })
}

/// Queues a search job (a SearchSpec, optionally with `name` and `oracle`: `simulation`, the default, or
/// `bench` to answer each trial with physical grasps).
#[utoipa::path(post, path = "/api/searches", tag = "searches", request_body = SearchSpecDoc,
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        (status = 400, description = "Bad header", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The Idempotency-Key was used with a different request", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid SearchSpec", body = Problem, content_type = "application/problem+json")))]
pub async fn create_search(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Search)?;
    let name = take_string(&mut body, "name", 200)?.unwrap_or_default();
    let oracle = match take_string(&mut body, "oracle", 20)? {
        None => Oracle::Simulation,
        Some(text) => Oracle::parse(&text)
            .ok_or_else(|| ApiError::field("/oracle", format!("must be `simulation` or `bench`, not `{text}`")))?,
    };
    super::refs::resolve(&state.db, &mut body).await?;
    let doc: SearchSpecDoc = from_value(body)?;
    let spec = doc.validate()?;
    let total = spec.max_trials.min(spec.problem.space.len()) as i64;
    let cost = (total as u64).saturating_mul(spec.problem.ra_points.len().max(1) as u64);
    within_budget(&state, "/space", cost, "trials times R_a points")?;
    let text = crate::json::to_string(&doc);
    enqueue(&state, JobKind::Search, &name, &text, oracle, total, key).await
}

/// Lists search jobs, newest first.
#[utoipa::path(get, path = "/api/searches", tag = "searches", params(JobFilter),
    responses((status = 200, description = "A page", body = SearchJobList),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn list_searches(
    State(state): State<AppState>,
    Query(f): Query<JobFilter>,
) -> Result<Json<SearchJobList>, ApiError> {
    let page = PageQuery { offset: f.offset, limit: f.limit }.page()?;
    let (rows, total) =
        jobs_db::list(&state.db, JobKind::Search, f.status.map(JobStatus::as_str), f.name.as_deref(), page).await?;
    Ok(Json(SearchJobList {
        items: rows.into_iter().map(search_doc).collect(),
        total,
        offset: page.offset,
        limit: page.limit,
    }))
}

/// One search job: status, progress with the best strategy so far, and once completed its SearchResult.
#[utoipa::path(get, path = "/api/searches/{id}", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = SearchJobDoc),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn get_search(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (trials, simulations) = crate::db::units::speculative(&state.db, &id).await?;
    Encoded::off_runtime(stored_bytes(&job), move || {
        let mut doc = search_doc(job);
        doc.speculative = Some(SpeculativeDoc { trials, simulations });
        doc
    })
    .await
}

/// Cancels a search job (its stored trials stay).
#[utoipa::path(post, path = "/api/searches/{id}/cancel", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn cancel_search(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Search, &id).await
}

fn trial_doc(t: &trials::TrialRow, spec: &crate::spec::SearchSpec) -> TrialDoc {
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
#[utoipa::path(get, path = "/api/searches/{id}/trials", tag = "searches", params(("id" = String, Path, description = "The job's id"), TrialFilter),
    responses((status = 200, description = "A page", body = TrialList),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn search_trials(
    State(state): State<AppState>,
    Id(id): Id,
    Query(f): Query<TrialFilter>,
) -> Result<Json<TrialList>, ApiError> {
    let page = PageQuery { offset: f.offset, limit: f.limit }.page()?;
    let job = load(&state, JobKind::Search, &id).await?;
    let spec = parse_search_spec(job.spec.as_bytes())?;
    let (rows, total) = trials::page(&state.db, &id, f.feasible, page).await?;
    Ok(Json(TrialList {
        items: rows.iter().map(|t| trial_doc(t, &spec)).collect(),
        total,
        offset: page.offset,
        limit: page.limit,
    }))
}

/// Every trial of a search as CSV.
#[utoipa::path(get, path = "/api/searches/{id}/trials.csv", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn search_trials_csv(State(state): State<AppState>, Id(id): Id) -> Result<Csv, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let spec = parse_search_spec(job.spec.as_bytes())?;
    let rows = trials::all(&state.db, &id).await?;
    let names: Vec<&str> = spec.problem.space.dims.iter().map(|d| d.param.name()).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["index"];
    header.extend(&names);
    header.extend(["feasible", "time", "failed_points", "simulations", "seconds", "oracle"]);
    w.write_record(&header).map_err(|e| ApiError::Internal(e.into()))?;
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
        w.write_record(&record).map_err(|e| ApiError::Internal(e.into()))?;
    }
    let text = String::from_utf8(w.into_inner().map_err(|e| ApiError::Internal(anyhow::anyhow!("{e}")))?)
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Csv { filename: format!("search-{id}-trials.csv"), text })
}

/// Rebuilds a search from its stored trials and tie-breaking regions (for documents and plots of
/// running searches), on the compute pool.
async fn replay(
    state: &AppState,
    job: &Job,
) -> Result<(grasplab_search::search::Search, crate::spec::SearchSpec), ApiError> {
    let spec = parse_search_spec(job.spec.as_bytes())?;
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
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn search_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (search, _) = replay(&state, &job).await?;
    let format = q.format();
    let title = format!("Search by the {} method", search.method().name());
    let bytes = state
        .jobs
        .compute_cancellable(move |_| {
            let optimum = search.outcome().optimum.and_then(|o| search.strategies()[o].scenario.as_ref());
            search_figure(&SearchResultDoc::new(&search), optimum.map(|s| &s.motion), &title, format)
        })
        .await?
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Image { content_type: format.content_type(), bytes })
}

/// The best strategy's finger paths with R_a and its R_g, as Fig. 17.
#[utoipa::path(get, path = "/api/searches/{id}/strategy-plot", tag = "searches", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "No feasible strategy yet", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid query", body = Problem, content_type = "application/problem+json")))]
pub async fn strategy_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    let (search, spec) = replay(&state, &job).await?;
    let optimum = optimum_region(&state, &job, &search).await?;
    let format = q.format();
    let bytes = state
        .jobs
        .compute_cancellable(move |_| {
            let figure = RegionFigure {
                region: &optimum.region,
                scenario: &optimum.scenario,
                ra: Some(&spec.ra),
                title: "Optimal robust grasping strategy, with R_a and its R_g",
            };
            region_figure(&figure, format)
        })
        .await?
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Image { content_type: format.content_type(), bytes })
}

/// What the dashboard draws around a region: the object's outline, the finger paths and R_a.
#[utoipa::path(get, path = "/api/regions/{id}/geometry", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "The geometry", body = GeometryDoc),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn region_geometry(State(state): State<AppState>, Id(id): Id) -> Result<Json<GeometryDoc>, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    let spec = parse_region_spec(job.spec.as_bytes())?;
    Ok(Json(GeometryDoc::new(&spec.setup.scenario, spec.ra.as_ref())))
}

/// `?x=&y=&theta=&sample_interval=`: the initial pose of a replayed grasp.
#[derive(Debug, Clone, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ReplayQuery {
    /// Initial x (m).
    pub x: f64,
    /// Initial y (m).
    pub y: f64,
    /// Initial theta (rad, default 0).
    pub theta: Option<f64>,
    /// Spacing of trajectory samples (s, default 0.01).
    #[param(minimum = 0.001, maximum = 10.0)]
    pub sample_interval: Option<f64>,
}

/// Replays the grasp of a region's scenario from one initial pose, with its trajectory (not stored).
#[utoipa::path(get, path = "/api/regions/{id}/replay", tag = "regions", params(("id" = String, Path, description = "The job's id"), ReplayQuery),
    responses((status = 200, description = "The SimulationResult with its trajectory", body = SimulationResultDoc),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid pose", body = Problem, content_type = "application/problem+json")))]
pub async fn region_replay(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<ReplayQuery>,
) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    let spec = parse_region_spec(job.spec.as_bytes())?;
    let mut errors = crate::spec::Errors::default();
    // A replay starts near the lattice: a pose farther than a metre from the goal is a typo.
    let x = errors.within("/x", q.x, -1.0, 1.0);
    let y = errors.within("/y", q.y, -1.0, 1.0);
    let theta = errors.within("/theta", q.theta.unwrap_or(0.0), -std::f64::consts::TAU, std::f64::consts::TAU);
    let interval = errors.within("/sample_interval", q.sample_interval.unwrap_or(DEFAULT_SAMPLE_INTERVAL), 0.001, 10.0);
    let valid = match (x, y, theta, interval) {
        (Some(x), Some(y), Some(t), Some(i)) => Some((Pose::new(x, y, t), i)),
        _ => None,
    };
    let (pose, interval) = errors.finish(valid)?;
    let mut setup = spec.setup;
    setup.scenario.initial_pose = pose;
    let sampling = Some(crate::spec::Sampling::capped(interval));
    Ok(state.jobs.compute_cancellable(move |cancel| Encoded::of(&run_simulation(&setup, sampling, cancel))).await?)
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
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "No feasible strategy yet", body = Problem, content_type = "application/problem+json")))]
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

/// The best strategy of `search` (the replay of `job`) and its R_g: a stored grid when there is one
/// (the search's own tie-breaking R_g, or one computed for an earlier request); else computed here,
/// on the request compute pool, and — once the job has ended, so that its optimum cannot change —
/// stored, so that anonymous reads cost one R_g per search, not one per request.
async fn optimum_region(
    state: &AppState,
    job: &Job,
    search: &grasplab_search::search::Search,
) -> Result<OptimumRegion, ApiError> {
    let best =
        search.outcome().optimum.ok_or_else(|| ApiError::Conflict("no feasible strategy has been found yet".into()))?;
    let scenario = search.strategies()[best].scenario.clone().expect("a feasible strategy has a scenario");
    if let Some(mut region) = grids::get(&state.db, &job.id, best as i64).await?.and_then(|g| region_from_grid(&g)) {
        // A robustness lattice is evaluated in full: every point not simulated was settled by the
        // pre-check (a grid stores only how many were simulated).
        region.stats.prechecked = region.stats.total - region.stats.simulated;
        return Ok(OptimumRegion { strategy: best, scenario, region });
    }
    let lattice = grasplab_search::search::robustness_lattice(search.problem(), &scenario);
    let (scenario, region) = state
        .jobs
        .compute_cancellable(move |cancel| {
            let control = grasplab_search::Control { cancel, progress: &|_, _| {} };
            let region = grasplab_search::evaluate(&scenario, &lattice, grasplab_search::Method::Full, &control).ok();
            region.map(|r| (scenario, r))
        })
        .await?
        .ok_or_else(stopped)?;
    if matches!(job.status.as_str(), "completed" | "failed" | "cancelled") {
        grids::insert_optimum(&state.db, &crate::jobs::grid_row(&job.id, best as i64, &region)).await?;
    }
    Ok(OptimumRegion { strategy: best, scenario, region })
}

/// The error of a computation stopped by its cancellation flag: only seen by a request that has
/// gone (its future is dropped), so it is never sent.
fn stopped() -> ApiError {
    ApiError::Internal(anyhow::anyhow!("the computation was cancelled"))
}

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

/// The proposal a bench search waits for.
#[utoipa::path(get, path = "/api/searches/{id}/proposal", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "The proposal", body = ProposalDoc),
        (status = 404, description = "No such job, or it waits for no bench outcomes", body = Problem, content_type = "application/problem+json")))]
pub async fn proposal(State(state): State<AppState>, Id(id): Id) -> Result<Json<ProposalDoc>, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    Ok(Json(awaited(&job)?.into()))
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

/// The proposal a bench search waits for (404 when it waits for none).
fn awaited(job: &Job) -> Result<Proposal, ApiError> {
    Proposal::stored(job.awaiting.as_deref())
        .ok_or_else(|| ApiError::NotFound(format!("search job {} waits for no bench outcomes", job.id)))
}

/// Physical outcomes for the proposed trial.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BenchTrialDoc {
    /// The proposal's trial number (guards against answering a stale proposal).
    pub trial_index: i64,
    /// One outcome per point tried, in any order, each point once.
    pub outcomes: Vec<BenchOutcome>,
}

/// One physical grasp.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BenchOutcome {
    /// X of the initial position (m).
    pub x: f64,
    /// Y of the initial position (m).
    pub y: f64,
    /// Initial orientation (rad), for a 3-D R_a.
    pub theta: Option<f64>,
    /// Whether the planned grasp was reached.
    pub success: bool,
}

/// Records bench outcomes for the proposed trial; the search then continues (it proposes the next).
#[utoipa::path(post, path = "/api/searches/{id}/bench-trials", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    request_body = BenchTrialDoc,
    responses((status = 201, description = "Stored", body = TrialDoc),
        (status = 404, description = "No such job, or no proposal", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not the proposal's trial", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid outcomes", body = Problem, content_type = "application/problem+json")))]
pub async fn bench_trial(
    State(state): State<AppState>,
    Id(id): Id,
    JsonBody(body): JsonBody,
) -> Result<Created<TrialDoc>, ApiError> {
    let doc: BenchTrialDoc = from_value(body)?;
    let job = load(&state, JobKind::Search, &id).await?;
    let p = awaited(&job)?;
    if p.trial_index != doc.trial_index {
        return Err(ApiError::Conflict(format!("the proposal is for trial {}", p.trial_index)));
    }
    let spec = parse_search_spec(job.spec.as_bytes())?;
    let indices = &p.point_indices;
    let tol = 1e-9;
    for (k, o) in doc.outcomes.iter().enumerate() {
        if !(o.x.is_finite() && o.y.is_finite() && o.theta.is_none_or(f64::is_finite)) {
            return Err(ApiError::field(format!("/outcomes/{k}"), "coordinates must be finite numbers"));
        }
    }
    // A pose listed twice (a success, then a failure) would let one outcome hide the other.
    let poses = doc.outcomes.iter().map(|o| grasplab_sim::geometry::Pose::new(o.x, o.y, o.theta.unwrap_or(0.0)));
    let repeats: Vec<_> = crate::spec::repeated_poses(poses)
        .into_iter()
        .map(|(k, j)| crate::spec::repeated_pose_error("/outcomes", k, j))
        .collect();
    if !repeats.is_empty() {
        return Err(ApiError::Invalid(repeats));
    }
    let outcome_at = |pose: grasplab_sim::geometry::Pose| {
        doc.outcomes.iter().find(|o| {
            (o.x - pose.x).abs() <= tol
                && (o.y - pose.y).abs() <= tol
                && (o.theta.unwrap_or(0.0) - pose.theta).abs() <= tol
        })
    };
    let mut failed = Vec::new();
    let mut missing = None;
    for &i in indices {
        let pose = spec.problem.ra_points[i].1;
        match outcome_at(pose) {
            Some(o) if !o.success => failed.push(i),
            Some(_) => {}
            None => {
                missing.get_or_insert(pose);
            }
        }
    }
    if failed.is_empty() {
        if let Some(pose) = missing {
            return Err(ApiError::field(
                "/outcomes",
                format!("every proposed point must be tried unless one fails; ({}, {}) is missing", pose.x, pose.y),
            ));
        }
    }
    let row = trials::TrialRow {
        trial_index: doc.trial_index,
        strategy: p.strategy as i64,
        params: crate::json::to_string(&p.params),
        feasible: failed.is_empty(),
        time: p.time,
        failed_points: crate::json::to_string(&failed),
        simulations: doc.outcomes.len() as i64,
        seconds: 0.0,
        oracle: Oracle::Bench,
    };
    if !trials::insert_bench(&state.db, &id, &row).await? {
        return Err(ApiError::Conflict(format!("trial {} is already stored", doc.trial_index)));
    }
    jobs_db::resume_after_bench(&state.db, &id).await?;
    state.jobs.notify();
    Ok(Created {
        status: StatusCode::CREATED,
        location: format!("/api/searches/{id}/trials"),
        body: trial_doc(&row, &spec),
    })
}

/// Who answers a search's trials.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OracleDoc {
    /// `simulation` or `bench`.
    pub oracle: Oracle,
}

/// Switches a search between simulated and bench trials; it continues from its stored trials.
#[utoipa::path(post, path = "/api/searches/{id}/oracle", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    request_body = OracleDoc,
    responses((status = 202, description = "Switched", body = JobAccepted),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid oracle", body = Problem, content_type = "application/problem+json")))]
pub async fn set_oracle(
    State(state): State<AppState>,
    Id(id): Id,
    JsonBody(body): JsonBody,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    let doc: OracleDoc = from_value(body)?;
    let job = load(&state, JobKind::Search, &id).await?;
    jobs_db::set_oracle(&state.db, &id, doc.oracle).await?;
    if doc.oracle == Oracle::Bench && job.status == JobStatus::Running {
        // The running worker stops after its current batch; the next claim stops at a proposal.
        crate::db::units::request_interrupt(&state.db, &id).await?;
    }
    state.jobs.notify();
    let status = load(&state, JobKind::Search, &id).await?.status;
    Ok((StatusCode::ACCEPTED, Json(JobAccepted { id, status })))
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create_region, list_regions))
        .routes(routes!(get_region, delete_region))
        .routes(routes!(cancel_region))
        .routes(routes!(region_csv))
        .routes(routes!(region_plot))
        .routes(routes!(region_geometry))
        .routes(routes!(region_replay))
        .routes(routes!(create_search, list_searches))
        .routes(routes!(get_search, delete_search))
        .routes(routes!(cancel_search))
        .routes(routes!(search_trials))
        .routes(routes!(search_trials_csv))
        .routes(routes!(search_plot))
        .routes(routes!(strategy_plot))
        .routes(routes!(optimum))
        .routes(routes!(proposal))
        .routes(routes!(bench_trial))
        .routes(routes!(set_oracle))
}
