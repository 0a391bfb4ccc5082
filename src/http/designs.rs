//! Design jobs (`/api/designs`): the hand, among candidates, whose optimal robust strategies give a
//! family of parts the shortest weighted cycle time, with the strategy per part and the figure of
//! every candidate against its total.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, Query, from_value};
use super::jobs::{
    JobAccepted, JobFields, JobFilter, PlotQuery, budget, cancel, delete, enqueue, idempotency_key, load, take_name,
};
use super::page::{Page, PageQuery, Paged};
use super::response::{Created, Encoded, Image, Json};
use crate::app::Submission;
use crate::db::jobs::{Job, JobKind};
use crate::spec::{DesignResultDoc, DesignSpecDoc};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// A design job: status, progress ((hand, part) pairs settled of all, the best hand so far) and its
/// DesignResult (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct DesignJobDoc {
    /// What every job says.
    #[serde(flatten)]
    pub job: JobFields,
    /// The DesignResult once completed (in lists, without the candidates' per-part results).
    #[schema(value_type = Option<DesignResultDoc>)]
    pub result: Option<serde_json::Value>,
    /// The DesignSpec (in a job's detail, not in lists).
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
}

fn design_doc(j: Job) -> DesignJobDoc {
    DesignJobDoc { job: JobFields::of(&j), result: j.result, spec: serde_json::from_str(&j.spec).unwrap_or_default() }
}

/// A design as a list shows it: its summary, without the spec.
fn design_summary(j: Job) -> DesignJobDoc {
    let mut doc = design_doc(j);
    doc.result = doc.result.map(|r| crate::jobs::summary::summarise(JobKind::Design, r));
    doc.spec = serde_json::Value::Null;
    doc
}

/// Queues a design job (a DesignSpec, optionally with `name`); the shared space may be named by
/// `space_id`, each part's object, error region or space by `object_id`, `ra_id`, `space_id`, a part
/// on its calibrated feet by the `calibration_id` of a centre-of-pressure calibration, and an entry of
/// `hands.friction` by `{"calibration_id"}` of a fingertip-friction calibration.
#[utoipa::path(post, path = "/api/designs", tag = "designs", request_body = DesignSpecDoc,
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        problems::BadHeader, problems::IdempotencyConflict, problems::NotJson,
        (status = 422, description = "Invalid DesignSpec", body = Problem, content_type = "application/problem+json")))]
pub async fn create_design(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Design)?;
    let name = take_name(&mut body)?;
    super::refs::resolve_design(&state.db, &mut body).await?;
    let doc: DesignSpecDoc = from_value(body)?;
    enqueue(&state, Submission::design(&doc, budget(&state))?, name, key).await
}

/// Lists design jobs, newest first, each result without its candidates' per-part results.
#[utoipa::path(get, path = "/api/designs", tag = "designs", params(JobFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<DesignJobDoc>),
        problems::InvalidQuery))]
pub async fn list_designs(
    State(state): State<AppState>,
    Paged(page, f): Paged<JobFilter>,
) -> Result<Json<Page<DesignJobDoc>>, ApiError> {
    super::jobs::list(&state, JobKind::Design, page, &f, design_summary).await
}

/// One design job: status, progress with the best hand so far, and once completed its DesignResult.
#[utoipa::path(get, path = "/api/designs/{id}", tag = "designs", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = DesignJobDoc),
        problems::NoSuchJob))]
pub async fn get_design(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = load(&state, JobKind::Design, &id).await?;
    Encoded::off_runtime(job.stored_bytes, move || design_doc(job)).await
}

/// Deletes a finished design job with its units.
#[utoipa::path(delete, path = "/api/designs/{id}", operation_id = "delete_design", tag = "designs", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        problems::NoSuchJob, problems::StillActive))]
pub async fn delete_design(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    delete(&state, JobKind::Design, &id).await
}

/// Cancels a design job.
#[utoipa::path(post, path = "/api/designs/{id}/cancel", tag = "designs", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        problems::NoSuchJob))]
pub async fn cancel_design(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Design, &id).await
}

/// The completed design's candidates against their total cycle time, the best circled.
#[utoipa::path(get, path = "/api/designs/{id}/plot", tag = "designs", params(("id" = String, Path, description = "The job's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchJob, problems::NotComputedYet, problems::InvalidQuery))]
pub async fn design_plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let job = load(&state, JobKind::Design, &id).await?;
    let Some(result) = job.result else {
        return Err(ApiError::Conflict(format!("design job {id} has no result yet (it is {})", job.status)));
    };
    q.draw(&state, move |format| crate::plot::design_figure_of(&result, format)).await
}

/// The best hand's optimal robust strategy for one part (`part`: its index in the family): the
/// finger paths with the part's R_a and the strategy's R_g, as Fig. 17.
#[utoipa::path(get, path = "/api/designs/{id}/parts/{part}/strategy-plot", tag = "designs",
    params(("id" = String, Path, description = "The job's id"),
        ("part" = usize, Path, description = "The part's index in the family (0 for the first)"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchJob, problems::NotComputedYet, problems::InvalidQuery))]
pub async fn part_strategy_plot(
    State(state): State<AppState>,
    path: Result<axum::extract::Path<(String, String)>, axum::extract::rejection::PathRejection>,
    Query(q): Query<PlotQuery>,
) -> Result<Image, ApiError> {
    let axum::extract::Path((raw, part)) = path.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let id = super::extract::resource_id(&raw)?;
    let job = load(&state, JobKind::Design, &id).await?;
    let result = job
        .result
        .clone()
        .ok_or_else(|| ApiError::Conflict(format!("design job {id} has no result yet (it is {})", job.status)))?;
    let spec = state.jobs.spec::<crate::spec::DesignSpec>(&job).await?;
    let no_part = || ApiError::NotFound(format!("design job {id} has no part {}", super::error::echo(&part)));
    let part: usize = part.parse().map_err(|_| no_part())?;
    if part >= spec.parts.len() {
        return Err(no_part());
    }
    let corrupt = |e: serde_json::Error| ApiError::Internal(anyhow::anyhow!("design job {id}: its stored result: {e}"));
    let stored: StoredDesign = serde_json::from_value(result).map_err(corrupt)?;
    let best = stored
        .best
        .ok_or_else(|| ApiError::Conflict(format!("design job {id} found no hand that serves every part")))?;
    let hand =
        spec.hands.iter().position(|h| serde_json::to_value(h).ok().as_ref() == Some(&best.hand)).ok_or_else(|| {
            ApiError::Internal(anyhow::anyhow!("design job {id}: its best hand is not one of its hands"))
        })?;
    let pair = spec.specs[hand][part].clone();
    let params = &best
        .parts
        .get(part)
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("design job {id}: its best hand has no part {part}")))?
        .optimum
        .params;
    let strategy = (0..pair.problem.space.len())
        .find(|&i| pair.problem.space.params(i).iter().all(|(p, v)| params.get(p.name()) == Some(v)))
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("design {id}: part {part}'s optimum is not in its space")))?;
    let grid = crate::db::grids::get(&state.db, &id, part as i64).await?;
    let region = grid.and_then(|g| crate::jobs::region_from_grid(&g)).ok_or_else(|| {
        ApiError::Conflict(format!(
            "the R_g of part {part}'s optimum is not computed yet (design job {id} is {})",
            job.status
        ))
    })?;
    let scenario = grasplab_search::search::build_strategy(&pair.problem, strategy)
        .scenario
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("design {id}: part {part}'s optimum has no scenario")))?;
    let name = spec.parts[part].name.clone();
    q.draw(&state, move |format| {
        let title = format!("{name}: the best hand's optimal robust strategy, with R_a and its R_g");
        let figure =
            crate::plot::RegionFigure { region: &region, scenario: &scenario, ra: Some(&pair.ra), title: &title };
        crate::plot::region_figure(&figure, format)
    })
    .await
}

/// What the strategy plot reads of a stored design result: the best hand (as its spec wrote it) and
/// each part's optimal parameters, by name.
#[derive(Deserialize)]
struct StoredDesign {
    best: Option<StoredBest>,
}

#[derive(Deserialize)]
struct StoredBest {
    hand: serde_json::Value,
    parts: Vec<StoredPart>,
}

#[derive(Deserialize)]
struct StoredPart {
    optimum: StoredOptimum,
}

#[derive(Deserialize)]
struct StoredOptimum {
    params: std::collections::BTreeMap<String, f64>,
}

/// The design routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create_design, list_designs))
        .routes(routes!(get_design, delete_design))
        .routes(routes!(cancel_design))
        .routes(routes!(design_plot))
        .routes(routes!(part_strategy_plot))
}
