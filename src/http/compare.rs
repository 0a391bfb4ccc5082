//! Side-by-side comparison of any two regions or verifications on the poses they share.

use super::AppState;
use super::error::{ApiError, Problem};
use super::extract::Query;
use super::regions::region_grid;
use super::response::Json;
use crate::db::jobs::{self as jobs_db, JobKind};
use crate::db::verifications;
use crate::spec::verification::{CheckedOutcome, ComparisonCounts, Side, compare};
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// `?a=&b=`: two ids, each of a region job or a verification.
#[derive(Debug, Clone, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct CompareQuery {
    /// The first side (read as the prediction).
    #[param(value_type = uuid::Uuid)]
    pub a: String,
    /// The second side (read as the observation).
    #[param(value_type = uuid::Uuid)]
    pub b: String,
}

/// What one side is.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SideDoc {
    /// `region` or `verification`.
    pub kind: &'static str,
    /// Its id.
    pub id: String,
    /// Its name.
    pub name: String,
    /// Poses it holds.
    pub points: u64,
    /// Of them, permissible (simulated grasped, or bench success).
    pub permissible: u64,
    /// The region job behind it (itself for a region).
    pub region_id: String,
}

/// A comparison.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ComparisonDoc {
    /// The first side.
    pub a: SideDoc,
    /// The second side.
    pub b: SideDoc,
    /// Their agreement on the shared poses.
    pub comparison: ComparisonCounts,
}

async fn side(state: &AppState, raw: &str, pointer: &str) -> Result<(SideDoc, Side), ApiError> {
    let id = uuid::Uuid::parse_str(raw)
        .map(|u| u.hyphenated().to_string())
        .map_err(|_| ApiError::field(pointer, "must be the id (a UUID) of a region job or a verification"))?;
    if jobs_db::get(&state.db, JobKind::Region, &id).await?.is_some() {
        let (job, region) = region_grid(state, &id).await?;
        let side = Side::of_region(&region);
        let doc = SideDoc {
            kind: "region",
            id: id.clone(),
            name: job.name,
            points: region.lattice.len() as u64,
            permissible: region.permissible() as u64,
            region_id: id,
        };
        return Ok((doc, side));
    }
    let Some(v) = verifications::get(&state.db, &id).await? else {
        return Err(ApiError::field(pointer, format!("no region job or verification with id {id}")));
    };
    let outcomes: Vec<CheckedOutcome> = serde_json::from_str(&v.outcomes)?;
    let with_theta = outcomes.iter().any(|o| o.theta != 0.0);
    let side = Side::of_bench(&outcomes, with_theta);
    let doc = SideDoc {
        kind: "verification",
        id: v.id,
        name: v.name,
        points: outcomes.len() as u64,
        permissible: outcomes.iter().filter(|o| o.success).count() as u64,
        region_id: v.region_id,
    };
    Ok((doc, side))
}

/// Compares two regions, two verifications, or a region and a verification, on the poses both hold.
#[utoipa::path(get, path = "/api/compare", tag = "verifications", params(CompareQuery),
    responses((status = 200, description = "The comparison", body = ComparisonDoc),
        (status = 409, description = "A region is not computed yet", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid or unknown ids", body = Problem, content_type = "application/problem+json")))]
pub async fn compare_sides(
    State(state): State<AppState>,
    Query(q): Query<CompareQuery>,
) -> Result<Json<ComparisonDoc>, ApiError> {
    let (a, side_a) = side(&state, &q.a, "/a").await?;
    let (b, side_b) = side(&state, &q.b, "/b").await?;
    let comparison = state.jobs.compute_cancellable(move |_| compare(&side_a, &side_b)).await?;
    Ok(Json(ComparisonDoc { a, b, comparison }))
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(compare_sides))
}
