//! Region jobs (`/api/regions`): the permissible initial pose error region R_g of a scenario, with
//! its cells as CSV, its plot, the geometry around it and replays of single grasps.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, Query, document_from_value};
use super::jobs::{
    JobAccepted, JobFields, JobFilter, PlotQuery, budget, cancel, delete, enqueue, idempotency_key, load, take_name,
};
use super::page::{Page, PageQuery, Paged};
use super::response::{Created, Csv, Encoded, Image, Json};
use crate::app::Submission;
use crate::db::grids;
use crate::db::jobs::{Job, JobKind};
use crate::jobs::region_from_grid;
use crate::plot::{RegionFigure, region_figure};
use crate::spec::geometry::GeometryDoc;
use crate::spec::json::coordinate;
use crate::spec::{
    DEFAULT_SAMPLE_INTERVAL, RegionResultDoc, RegionSpec, RegionSpecDoc, SimulationResultDoc, run_simulation,
};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use grasplab_sim::geometry::Pose;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// A region job: status, progress and its RegionResult (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RegionJobDoc {
    /// What every job says.
    #[serde(flatten)]
    pub job: JobFields,
    /// The RegionResult once completed.
    #[schema(value_type = Option<RegionResultDoc>)]
    pub result: Option<serde_json::Value>,
    /// The RegionSpec.
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
}

fn region_doc(j: Job) -> RegionJobDoc {
    RegionJobDoc { job: JobFields::of(&j), result: j.result, spec: serde_json::from_str(&j.spec).unwrap_or_default() }
}

/// A region job as a list shows it (docs/formats/jobs.md): what every job says, its spec, and its
/// result's summary.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RegionListItemDoc {
    /// What every job says.
    #[serde(flatten)]
    pub job: JobFields,
    /// The RegionResult's summary once completed.
    #[schema(value_type = Option<crate::spec::RegionSummaryDoc>)]
    pub result: Option<serde_json::Value>,
    /// The RegionSpec.
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
}

/// A region job as a list shows it: its result summarised ([`crate::jobs::summary`]; a listed job's
/// stored result is its summary already, and a summary summarised again is the same).
fn region_summary(j: Job) -> RegionListItemDoc {
    let doc = region_doc(j);
    RegionListItemDoc {
        job: doc.job,
        result: doc.result.map(|r| crate::jobs::summary::summarise(JobKind::Region, r)),
        spec: doc.spec,
    }
}

/// Queues a region job (a RegionSpec, optionally with `name`, whose object, hand and R_a may be given
/// by id). Send an `Idempotency-Key` header to make retries safe: the same key makes one job.
#[utoipa::path(post, path = "/api/regions", tag = "regions", request_body = RegionSpecDoc,
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        problems::BadHeader, problems::IdempotencyConflict, problems::NotJson,
        (status = 422, description = "Invalid RegionSpec", body = Problem, content_type = "application/problem+json")))]
pub async fn create_region(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Region)?;
    let name = take_name(&mut body)?;
    super::refs::resolve(&state.db, &mut body).await?;
    let doc: RegionSpecDoc = document_from_value(body)?;
    enqueue(&state, Submission::region(&doc, budget(&state))?, name, key).await
}

/// Lists region jobs, newest first, each result a summary: no cells or boundaries (`rows`, `layers`,
/// `boundary`, `boundaries`), `ra_failures` the number of failing R_a points and `model_set` without
/// `success_probability` (GET the job for them).
#[utoipa::path(get, path = "/api/regions", tag = "regions", params(JobFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<RegionListItemDoc>),
        problems::InvalidQuery))]
pub async fn list_regions(
    State(state): State<AppState>,
    Paged(page, f): Paged<JobFilter>,
) -> Result<Json<Page<RegionListItemDoc>>, ApiError> {
    super::jobs::list(&state, JobKind::Region, page, &f, region_summary).await
}

/// One region job: status, progress and, once completed, its RegionResult.
#[utoipa::path(get, path = "/api/regions/{id}", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = RegionJobDoc),
        problems::NoSuchJob))]
pub async fn get_region(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    Encoded::off_runtime(job.stored_bytes, move || region_doc(job)).await
}

/// Deletes a finished region job with its grid and units; its verifications must be deleted first.
#[utoipa::path(delete, path = "/api/regions/{id}", operation_id = "delete_region", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        problems::NoSuchJob,
        (status = 409, description = "Still queued or running, or verifications compare with it", body = Problem, content_type = "application/problem+json")))]
pub async fn delete_region(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    delete(&state, JobKind::Region, &id).await
}

/// Cancels a region job: a queued one at once, a running one within one batch of simulations.
#[utoipa::path(post, path = "/api/regions/{id}/cancel", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        problems::NoSuchJob))]
pub async fn cancel_region(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Region, &id).await
}

pub(super) async fn region_grid(state: &AppState, id: &str) -> Result<(Job, grasplab_search::Region), ApiError> {
    let job = load(state, JobKind::Region, id).await?;
    let Some(grid) = grids::get(&state.db, id, -1).await? else {
        // Deleted since it was loaded (its grid went with it): no such job, not "not computed yet".
        load(state, JobKind::Region, id).await?;
        return Err(ApiError::Conflict(format!("region job {id} has no grid yet (status {})", job.status)));
    };
    let region = region_from_grid(&grid)
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("the stored grid of {id} is unreadable")))?;
    Ok((job, region))
}

/// The region's cells as CSV: `x,y,theta,outcome` (one row per lattice point).
#[utoipa::path(get, path = "/api/regions/{id}/cells.csv", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
        problems::NoSuchJob, problems::NotComputedYet))]
pub async fn region_csv(State(state): State<AppState>, Id(id): Id) -> Result<Csv, ApiError> {
    let (_, region) = region_grid(&state, &id).await?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["x", "y", "theta", "outcome"])?;
    for (i, c) in region.cells.iter().enumerate() {
        let p = region.lattice.pose(i);
        w.write_record([coordinate(p.x), coordinate(p.y), coordinate(p.theta), c.name().to_string()])?;
    }
    let text = String::from_utf8(w.into_inner().map_err(|e| ApiError::Internal(anyhow::anyhow!("{e}")))?)?;
    Ok(Csv { filename: format!("region-{id}.csv"), text })
}

/// The region drawn as Fig. 9 (2-D) or Fig. 11 (3-D).
#[utoipa::path(get, path = "/api/regions/{id}/plot", tag = "regions", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchJob, problems::NotComputedYet, problems::InvalidQuery))]
pub async fn region_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let (job, region) = region_grid(&state, &id).await?;
    let spec = state.jobs.spec::<RegionSpec>(&job).await?;
    let title =
        if job.name.is_empty() { "Permissible initial pose error region".to_string() } else { job.name.clone() };
    q.draw(&state, move |format| {
        let figure =
            RegionFigure { region: &region, scenario: &spec.setup.scenario, ra: spec.ra.as_ref(), title: &title };
        region_figure(&figure, format)
    })
    .await
}

/// What the dashboard draws around a region: the object's outline, the finger paths and R_a.
#[utoipa::path(get, path = "/api/regions/{id}/geometry", tag = "regions", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "The geometry", body = GeometryDoc), problems::NoSuchJob))]
pub async fn region_geometry(State(state): State<AppState>, Id(id): Id) -> Result<Json<GeometryDoc>, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    let spec = state.jobs.spec::<RegionSpec>(&job).await?;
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
        problems::NoSuchJob,
        (status = 422, description = "Invalid pose, or a scenario whose worst case exceeds --max-simulation-seconds", body = Problem, content_type = "application/problem+json")))]
pub async fn region_replay(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<ReplayQuery>,
) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Region, &id).await?;
    let spec = state.jobs.spec::<RegionSpec>(&job).await?;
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
    let mut setup = spec.setup.clone();
    setup.scenario.initial_pose = pose;
    crate::app::SimulationBudget(state.config.max_simulation_seconds).check("", "the replay", &setup.scenario)?;
    let sampling = Some(crate::spec::Sampling::capped(interval));
    Ok(state.jobs.compute_cancellable(move |cancel| Encoded::of(&run_simulation(&setup, sampling, cancel))).await?)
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
}
