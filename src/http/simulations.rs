//! Single grasp simulations, answered synchronously and kept for comparison.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, Query, document_from_value};
use super::page::{Page, PageQuery, Paged};
use super::response::{Encoded, Json};
use crate::db::simulations::{self as db, SimulationRecord};
use crate::spec::{DEFAULT_SAMPLE_INTERVAL, Sampling, ScenarioDoc, SimulationResultDoc, run_simulation};
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// `?trajectory=&sample_interval=` of a simulation.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct SimulateQuery {
    /// Include the trajectory (default false).
    pub trajectory: Option<bool>,
    /// Spacing of trajectory samples (s, default 0.01).
    #[param(minimum = 0.001, maximum = 10.0)]
    pub sample_interval: Option<f64>,
}

/// A SimulationResult with the id under which it is stored.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct StoredSimulation {
    /// The stored simulation's id.
    pub id: String,
    /// When it ran (RFC 3339).
    pub created_at: String,
    /// The result.
    #[serde(flatten)]
    pub result: SimulationResultDoc,
}

/// A past simulation.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SimulationRecordDoc {
    /// Its id.
    pub id: String,
    /// When it ran.
    pub created_at: String,
    /// The outcome.
    pub outcome: String,
    /// The Scenario document.
    #[schema(value_type = Object)]
    pub scenario: serde_json::Value,
    /// The SimulationResult document.
    #[schema(value_type = Object)]
    pub result: serde_json::Value,
}

/// `?outcome=` filter of past simulations (paged by [`PageQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct SimulationFilter {
    /// Only this outcome (`grasped`, `escaped`, `interference`, `jammed`, `timeout`).
    pub outcome: Option<String>,
}

/// Simulates one grasp (a Scenario, whose object, hand and R_a may be given by id).
#[utoipa::path(post, path = "/api/simulations", tag = "simulations", params(SimulateQuery), request_body = ScenarioDoc,
    responses((status = 200, description = "The SimulationResult", body = StoredSimulation),
        problems::NotJson,
        (status = 422, description = "Invalid scenario, or one whose worst case exceeds --max-simulation-seconds", body = Problem, content_type = "application/problem+json")))]
pub async fn simulate(
    State(state): State<AppState>,
    Query(q): Query<SimulateQuery>,
    JsonBody(mut body): JsonBody,
) -> Result<Encoded, ApiError> {
    let interval = match q.sample_interval {
        Some(s) if !(0.001..=10.0).contains(&s) => {
            return Err(ApiError::field("/sample_interval", "must be in [0.001, 10] s"));
        }
        Some(s) => s,
        None => DEFAULT_SAMPLE_INTERVAL,
    };
    super::refs::resolve(&state.db, &mut body).await?;
    let doc: ScenarioDoc = document_from_value(body)?;
    let setup = doc.validate()?;
    crate::app::SimulationBudget(state.config.max_simulation_seconds).check("", "the simulation", &setup.scenario)?;
    let sampling = q.trajectory.unwrap_or(false).then(|| Sampling::capped(interval));
    let (id, created_at) = (uuid::Uuid::new_v4().to_string(), crate::db::now());
    let spec = crate::spec::json::to_string(&doc);
    // The record and the response (with its trajectory, up to the sample cap) are both encoded in
    // the computation, off the async runtime.
    let (record, response) = state
        .jobs
        .compute_cancellable(move |cancel| {
            let result = run_simulation(&setup, sampling, cancel);
            let record = SimulationRecord {
                id: id.clone(),
                spec,
                result: crate::spec::json::to_string(&SimulationResultDoc {
                    trajectory: None,
                    trajectory_sampling: None,
                    ..result.clone()
                }),
                outcome: result.outcome.to_string(),
                created_at: created_at.clone(),
            };
            (record, Encoded::of(&StoredSimulation { id, created_at, result }))
        })
        .await?;
    db::insert(&state.db, &record).await?;
    Ok(response)
}

fn shape(r: SimulationRecord) -> Result<SimulationRecordDoc, ApiError> {
    Ok(SimulationRecordDoc {
        scenario: serde_json::from_str(&r.spec)?,
        result: serde_json::from_str(&r.result)?,
        id: r.id,
        created_at: r.created_at,
        outcome: r.outcome,
    })
}

/// Lists past simulations, newest first.
#[utoipa::path(get, path = "/api/simulations", operation_id = "list_simulations", tag = "simulations", params(SimulationFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<SimulationRecordDoc>),
        problems::InvalidQuery))]
pub async fn list(
    State(state): State<AppState>,
    Paged(page, f): Paged<SimulationFilter>,
) -> Result<Json<Page<SimulationRecordDoc>>, ApiError> {
    let (rows, total) = db::list(&state.db, f.outcome.as_deref(), page).await?;
    let items = rows.into_iter().map(shape).collect::<Result<Vec<_>, _>>()?;
    Ok(Json(Page::new(items, total, page)))
}

/// One past simulation.
#[utoipa::path(get, path = "/api/simulations/{id}", operation_id = "get_simulation", tag = "simulations", params(("id" = String, Path, description = "Its id")),
    responses((status = 200, description = "Found", body = SimulationRecordDoc),
        (status = 404, description = "No such simulation", body = Problem, content_type = "application/problem+json")))]
pub async fn get(State(state): State<AppState>, Id(id): Id) -> Result<Json<SimulationRecordDoc>, ApiError> {
    let r = db::get(&state.db, &id).await?.ok_or_else(|| ApiError::not_found("simulation", &id))?;
    Ok(Json(shape(r)?))
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(simulate, list)).routes(routes!(get))
}
