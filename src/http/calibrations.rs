//! Calibration jobs: fit the fingertip friction to bench trials on the worker pool (POST answers 202
//! and a Location), follow their progress, cancel them, and apply a result as a calibrated hand.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, JsonBody, Query, from_value};
use super::jobs::{JobAccepted, JobFields, JobFilter, budget, cancel, enqueue, idempotency_key, take_name};
use super::page::{Page, PageQuery, Paged};
use super::response::{Created, Encoded, Image, Json};
use crate::app::Submission;
use crate::db::jobs::{self as jobs_db, Job, JobKind};
use crate::db::specs::{self as specs_db, StoredSpec};
use crate::db::verifications as verifications_db;
use crate::plot::calibration_figure;
use crate::spec::verification::CheckedOutcome;
use crate::spec::{
    BenchOutcomeDoc, CalibrationJobDoc, CalibrationResultDoc, CalibrationSpecDoc, FitDoc, FrictionDoc, RegionSpecDoc,
};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Most verifications one calibration fits jointly.
const MAX_VERIFICATIONS: usize = 16;

/// A calibration from stored verifications: `{"verification_id" | "verification_ids", "fit", ...}`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromVerifications {
    /// One verification.
    #[serde(default)]
    pub verification_id: Option<String>,
    /// Several verifications of the same fingertips (at different strategies), fitted jointly.
    #[serde(default)]
    pub verification_ids: Option<Vec<String>>,
    /// Only the outcomes with this fingertip label (default: all).
    #[serde(default)]
    pub fingertip: Option<String>,
    /// What to fit.
    pub fit: FitDoc,
    /// Confidence level (default 0.95).
    #[serde(default)]
    pub level: Option<f64>,
    /// Cross-validation folds (default 5).
    #[serde(default)]
    pub folds: Option<usize>,
    /// Seed of the folds (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// A calibration job (docs/formats/jobs.md); its progress counts profile steps done of the grid's
/// points plus two.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct CalibrationJob {
    /// What every job says.
    #[serde(flatten)]
    pub job: JobFields,
    /// The CalibrationResult once completed.
    #[schema(value_type = Option<CalibrationResultDoc>)]
    pub result: Option<serde_json::Value>,
    /// The stored job: its groups of trials with their setups.
    #[schema(value_type = Object)]
    pub spec: serde_json::Value,
}

fn job_doc(j: Job, full: bool) -> CalibrationJob {
    let result = j.result.clone();
    let result = if full {
        result
    } else {
        result.map(|r| serde_json::json!({"parameters": r["parameters"], "confidence": r["confidence"]}))
    };
    CalibrationJob {
        job: JobFields::of(&j),
        result,
        spec: if full { serde_json::from_str(&j.spec).unwrap_or_default() } else { serde_json::Value::Null },
    }
}

/// One verification's trials as a group: its region's setup and its outcomes.
async fn verification_group(
    state: &AppState,
    id: &str,
    at: &str,
    q: &FromVerifications,
) -> Result<CalibrationSpecDoc, ApiError> {
    let id = uuid::Uuid::parse_str(id)
        .map(|u| u.hyphenated().to_string())
        .map_err(|_| ApiError::field(at, "must be the id (a UUID) of a verification"))?;
    let v = verifications_db::get(&state.db, &id).await?.ok_or_else(|| ApiError::not_found("verification", &id))?;
    let region = jobs_db::get(&state.db, JobKind::Region, &v.region_id)
        .await?
        .ok_or_else(|| ApiError::not_found("region job", &v.region_id))?;
    let r: RegionSpecDoc = serde_json::from_str(&region.spec)?;
    let outcomes: Vec<CheckedOutcome> = serde_json::from_str(&v.outcomes)?;
    let bench: Vec<BenchOutcomeDoc> = outcomes
        .iter()
        .filter(|o| q.fingertip.as_deref().is_none_or(|t| o.fingertip == t.trim()))
        .map(|o| BenchOutcomeDoc {
            x: o.x,
            y: o.y,
            theta: Some(o.theta),
            success: o.success,
            fingertip: None,
            notes: None,
        })
        .collect();
    if bench.is_empty() {
        return Err(ApiError::field(at, "has no outcome with that fingertip label"));
    }
    Ok(CalibrationSpecDoc {
        object: r.object,
        support: r.support,
        fingers: r.fingers,
        motion: r.motion,
        goal_pose: r.goal_pose,
        tolerance: r.tolerance,
        dt: r.dt,
        bench: Some(bench),
        fit: q.fit,
        level: q.level,
        folds: q.folds,
        seed: q.seed,
    })
}

/// Queues a calibration: a CalibrationSpec (with its `bench` trials, and optionally `name`), or
/// `{"verification_id" | "verification_ids", "fit", "fingertip"?, "level"?, "folds"?, "seed"?}` to fit
/// the trials of stored verifications with their regions' setups. Formats: docs/formats/calibration.md.
#[utoipa::path(post, path = "/api/calibrations", operation_id = "create_calibration", tag = "calibrations",
    request_body(description = "A CalibrationSpec, or verifications to fit", content(
        (CalibrationSpecDoc = "application/json"), (FromVerifications = "application/json"))),
    params(("Idempotency-Key" = Option<String>, Header, description = "The same key makes one job; reused with a different request, 409")),
    responses((status = 202, description = "Queued; Location names the job", body = JobAccepted),
        problems::BadHeader, problems::NoSuchVerification, problems::IdempotencyConflict, problems::NotJson,
        (status = 422, description = "Invalid document", body = Problem, content_type = "application/problem+json")))]
pub async fn create(
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonBody(mut body): JsonBody,
) -> Result<Created<JobAccepted>, ApiError> {
    let key = idempotency_key(&headers, JobKind::Calibration)?;
    let name = take_name(&mut body)?;
    let from_verifications =
        body.as_object().is_some_and(|m| m.contains_key("verification_id") || m.contains_key("verification_ids"));
    let job = if from_verifications {
        let q: FromVerifications = from_value(body)?;
        let ids: Vec<(String, String)> = match (&q.verification_id, &q.verification_ids) {
            (Some(_), Some(_)) => {
                return Err(ApiError::field("/verification_ids", "give verification_id or verification_ids, not both"));
            }
            (Some(id), None) => vec![(id.clone(), "/verification_id".into())],
            (None, Some(list)) if (1..=MAX_VERIFICATIONS).contains(&list.len()) => {
                list.iter().enumerate().map(|(k, id)| (id.clone(), format!("/verification_ids/{k}"))).collect()
            }
            (None, _) => {
                return Err(ApiError::field(
                    "/verification_ids",
                    format!("must name 1 to {MAX_VERIFICATIONS} verifications"),
                ));
            }
        };
        let mut groups = Vec::new();
        for (id, at) in &ids {
            groups.push(verification_group(&state, id, at, &q).await?);
        }
        CalibrationJobDoc { groups, verification_ids: ids.into_iter().map(|(id, _)| id).collect() }
    } else {
        let doc: CalibrationSpecDoc = from_value(body)?;
        CalibrationJobDoc { groups: vec![doc], verification_ids: Vec::new() }
    };
    enqueue(&state, Submission::calibration(&job, budget(&state))?, name, key).await
}

/// Lists calibration jobs, newest first (each with its estimate and confidence set only).
#[utoipa::path(get, path = "/api/calibrations", operation_id = "list_calibrations", tag = "calibrations", params(JobFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<CalibrationJob>),
        problems::InvalidQuery))]
pub async fn list(
    State(state): State<AppState>,
    Paged(page, f): Paged<JobFilter>,
) -> Result<Json<Page<CalibrationJob>>, ApiError> {
    super::jobs::list(&state, JobKind::Calibration, page, &f, |j| job_doc(j, false)).await
}

/// One calibration job: status, progress and, once completed, its CalibrationResult.
#[utoipa::path(get, path = "/api/calibrations/{id}", operation_id = "get_calibration", tag = "calibrations", params(("id" = String, Path, description = "The job's id")),
    responses((status = 200, description = "Found", body = CalibrationJob),
        problems::NoSuchJob))]
pub async fn get(State(state): State<AppState>, Id(id): Id) -> Result<Encoded, ApiError> {
    let job = super::jobs::load(&state, JobKind::Calibration, &id).await?;
    Encoded::off_runtime(job.stored_bytes, move || job_doc(job, true)).await
}

/// Deletes a finished calibration job (hands it applied stay).
#[utoipa::path(delete, path = "/api/calibrations/{id}", operation_id = "delete_calibration", tag = "calibrations", params(("id" = String, Path, description = "The job's id")),
    responses((status = 204, description = "Deleted"),
        problems::NoSuchJob, problems::StillActive))]
pub async fn delete_calibration(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    super::jobs::delete(&state, JobKind::Calibration, &id).await
}

/// Cancels a calibration job: a queued one at once, a running one after its current profile step.
#[utoipa::path(post, path = "/api/calibrations/{id}/cancel", tag = "calibrations", params(("id" = String, Path, description = "The job's id")),
    responses((status = 202, description = "Cancellation requested", body = JobAccepted),
        problems::NoSuchJob))]
pub async fn cancel_calibration(
    State(state): State<AppState>,
    Id(id): Id,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    cancel(&state, JobKind::Calibration, &id).await
}

async fn completed(state: &AppState, id: &str) -> Result<(Job, CalibrationResultDoc), ApiError> {
    let job = super::jobs::load(state, JobKind::Calibration, id).await?;
    let stored = job
        .result
        .clone()
        .ok_or_else(|| ApiError::Conflict(format!("calibration job {id} has no result yet (status {})", job.status)))?;
    let result = serde_json::from_value(stored)?;
    Ok((job, result))
}

/// The profile likelihood as a figure.
#[utoipa::path(get, path = "/api/calibrations/{id}/plot", operation_id = "calibration_plot", tag = "calibrations",
    params(("id" = String, Path, description = "The job's id"), super::jobs::PlotQuery),
    responses((status = 200, description = "SVG or PNG", content_type = "image/svg+xml"),
        problems::NoSuchJob, problems::NotComputedYet))]
pub async fn plot(
    State(state): State<AppState>,
    Id(id): Id,
    Query(q): Query<super::jobs::PlotQuery>,
) -> Result<Image, ApiError> {
    let (_, result) = completed(&state, &id).await?;
    q.draw(&state, move |format| calibration_figure(&result, format)).await
}

/// `{"name"?}` of an apply.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ApplyRequest {
    /// The new hand's name (default: "calibrated " and the first group's fingertip label).
    #[serde(default)]
    pub name: Option<String>,
}

/// A calibrated hand was stored.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Applied {
    /// The new hand's id (`/api/hands/{id}`).
    pub hand_id: String,
    /// Its name.
    pub name: String,
    /// The hand: the calibrated job's fingers with the fitted friction, and its motion.
    #[schema(value_type = Object)]
    pub hand: serde_json::Value,
}

/// Applies a completed calibration: stores a hand with the first group's fingers and motion and the
/// fitted fingertip friction, for regions and searches that should use the calibrated model.
#[utoipa::path(post, path = "/api/calibrations/{id}/apply", tag = "calibrations",
    params(("id" = String, Path, description = "The job's id")), request_body = ApplyRequest,
    responses((status = 201, description = "Stored; Location names the hand", body = Applied),
        problems::NoSuchJob, problems::NotComputedYet))]
pub async fn apply(
    State(state): State<AppState>,
    Id(id): Id,
    JsonBody(body): JsonBody,
) -> Result<Created<Applied>, ApiError> {
    let request: ApplyRequest = if body.is_null() { ApplyRequest::default() } else { from_value(body)? };
    let (job, result) = completed(&state, &id).await?;
    let doc: CalibrationJobDoc = serde_json::from_str(&job.spec)?;
    let group =
        doc.groups.first().ok_or_else(|| ApiError::Internal(anyhow::anyhow!("a calibration without groups")))?;
    let Some(mu) = result.parameters.finger_friction else {
        return Err(ApiError::Conflict(format!(
            "calibration job {id} fitted the centre of pressure, not the fingertips: there is no hand to apply it to"
        )));
    };
    let mut fingers = group.fingers.clone();
    fingers.friction = Some(FrictionDoc::Uniform(mu));
    let hand = crate::http::specs::HandDoc { fingers, motion: group.motion.clone() };
    // Stored as every hand is: the same checks as POST /api/hands (a fitted friction within its
    // fit range cannot fail them, but a hand that no document could then use must never be stored).
    crate::http::specs::validate_hand(&hand)?;
    let name = request
        .name
        .unwrap_or_else(|| format!("calibrated {}", group.fingers.tip.clone().unwrap_or_else(|| "fingertips".into())));
    crate::app::limits::check_name("/name", &name)?;
    let stored = StoredSpec {
        id: uuid::Uuid::new_v4().to_string(),
        kind: "hand".into(),
        name: name.clone(),
        spec: crate::spec::json::to_string(&hand),
        created_at: crate::db::now(),
    };
    specs_db::insert(&state.db, &stored).await?;
    Ok(Created {
        status: StatusCode::CREATED,
        location: format!("/api/hands/{}", stored.id),
        body: Applied { hand_id: stored.id, name, hand: serde_json::to_value(&hand).unwrap_or_default() },
    })
}

/// The calibration routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create, list))
        .routes(routes!(get, delete_calibration))
        .routes(routes!(cancel_calibration))
        .routes(routes!(plot))
        .routes(routes!(apply))
}
