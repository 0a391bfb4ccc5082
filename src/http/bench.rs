//! The bench protocol of a search: a search whose oracle is `bench` stops at a proposal (a strategy
//! and the R_a points to try), the bench answers it with physical grasps (`bench-trials`), and the
//! search goes on; `oracle` switches a search between simulated and bench trials.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, from_value};
use super::jobs::{JobAccepted, load};
use super::response::{Created, Json};
use super::searches::{ProposalDoc, trial_doc};
use crate::app::bench::{self, BenchGrasp};
use crate::db::jobs::{JobKind, Oracle};
use crate::spec::TrialDoc;
use axum::extract::State;
use axum::http::StatusCode;
use grasplab_sim::geometry::Pose;
use serde::Deserialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The proposal a bench search waits for.
#[utoipa::path(get, path = "/api/searches/{id}/proposal", tag = "searches", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "The proposal", body = ProposalDoc),
        (status = 404, description = "No such job, or it waits for no bench outcomes", body = Problem, content_type = "application/problem+json")))]
pub async fn proposal(State(state): State<AppState>, Id(id): Id) -> Result<Json<ProposalDoc>, ApiError> {
    let job = load(&state, JobKind::Search, &id).await?;
    Ok(Json(bench::awaited(&job)?.into()))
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
        problems::NotJson, problems::InvalidOutcomes))]
pub async fn bench_trial(
    State(state): State<AppState>,
    Id(id): Id,
    JsonBody(body): JsonBody,
) -> Result<Created<TrialDoc>, ApiError> {
    let doc: BenchTrialDoc = from_value(body)?;
    let job = load(&state, JobKind::Search, &id).await?;
    let grasps: Vec<BenchGrasp> = doc
        .outcomes
        .iter()
        .map(|o| BenchGrasp { pose: Pose::new(o.x, o.y, o.theta.unwrap_or(0.0)), success: o.success })
        .collect();
    let (row, spec) = bench::answer_proposal(&state.db, &state.jobs, &job, doc.trial_index, &grasps).await?;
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
        problems::NoSuchJob, problems::NotJson,
        (status = 422, description = "Invalid oracle", body = Problem, content_type = "application/problem+json")))]
pub async fn set_oracle(
    State(state): State<AppState>,
    Id(id): Id,
    JsonBody(body): JsonBody,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    let doc: OracleDoc = from_value(body)?;
    let job = load(&state, JobKind::Search, &id).await?;
    crate::app::jobs::set_oracle(&state.db, &state.jobs, &job, doc.oracle).await?;
    let status = load(&state, JobKind::Search, &id).await?.status;
    Ok((StatusCode::ACCEPTED, Json(JobAccepted { id, status })))
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(proposal)).routes(routes!(bench_trial)).routes(routes!(set_oracle))
}
