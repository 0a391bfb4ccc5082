//! Bench verifications (Fig. 14): physical outcomes uploaded as JSON or CSV for a completed region job,
//! checked against its simulated R_g and stored with their agreement; exports and the Fig. 14 plot.

use super::AppState;
use super::error::{ApiError, Problem, problems};
use super::extract::{Id, Query, RawBody, from_value};
use super::jobs::PlotQuery;
use super::page::{Page, PageQuery, Paged};
use super::regions::region_grid;
use super::response::{Created, Csv, Image, Json, csv_text};
use crate::db::verifications::{self as db, VerificationRow};
use crate::plot::{BenchPoint, VerificationFigure, verification_figure};
use crate::spec::verification::{AgreementDoc, CheckedOutcome, agreement, check, lattice_point};
use crate::spec::{
    BenchOutcomeDoc, Errors, FingersDoc, FrictionDoc, RegionSpec, Setup, Window, check_window, parse_outcomes_csv,
    validate_outcomes,
};
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// A JSON upload of bench outcomes, with fingertip models by label (docs/formats/bench.md).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct VerificationUpload {
    /// The completed region job whose R_g the bench checks.
    pub region_id: String,
    /// A name for people.
    #[serde(default)]
    pub name: Option<String>,
    /// The physical grasps.
    pub outcomes: Vec<BenchOutcomeDoc>,
    /// Fingertip models by label: outcomes whose `fingertip` names one are simulated with the region's
    /// setup and these fingertips (e.g. `{"normal": {"friction": 0.3}}` beside frictionless bearings).
    #[serde(default)]
    pub fingertips: BTreeMap<String, FingertipModel>,
}

/// The fingertips of one label: their Coulomb friction (one number, or one per finger).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FingertipModel {
    /// mu_c between fingertip and object.
    pub friction: FrictionDoc,
}

/// Most fingertip models one upload may name.
const MAX_FINGERTIP_MODELS: usize = 16;

/// `?region_id=&name=` of a CSV upload.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct UploadQuery {
    /// The region job (required for CSV uploads).
    #[param(value_type = Option<uuid::Uuid>)]
    pub region_id: Option<String>,
    /// A name for people.
    pub name: Option<String>,
}

/// A stored verification.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct VerificationDoc {
    /// Its id.
    pub id: String,
    /// The region job it checks.
    pub region_id: String,
    /// Its name.
    pub name: String,
    /// When it was uploaded (RFC 3339).
    pub created_at: String,
    /// How bench and simulation agree.
    pub agreement: AgreementDoc,
    /// Every outcome with its simulated counterpart (only in the single-verification answer).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outcomes: Option<Vec<CheckedOutcome>>,
}

/// `?region_id=` filter of verifications (paged by [`PageQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct VerificationFilter {
    /// Only verifications of this region job.
    #[param(value_type = Option<uuid::Uuid>)]
    pub region_id: Option<String>,
}

fn doc(row: VerificationRow, with_outcomes: bool) -> Result<VerificationDoc, ApiError> {
    let agreement: AgreementDoc = serde_json::from_str(&row.agreement)?;
    let outcomes = if with_outcomes { Some(serde_json::from_str::<Vec<CheckedOutcome>>(&row.outcomes)?) } else { None };
    Ok(VerificationDoc {
        id: row.id,
        region_id: row.region_id,
        name: row.name,
        created_at: row.created_at,
        agreement,
        outcomes,
    })
}

fn region_uuid(raw: &str, pointer: &str) -> Result<String, ApiError> {
    uuid::Uuid::parse_str(raw)
        .map(|u| u.hyphenated().to_string())
        .map_err(|_| ApiError::field(pointer, "must be the id (a UUID) of a region job"))
}

/// Uploads physical grasp outcomes for a completed region job and answers with their agreement.
///
/// JSON: `{"region_id", "name"?, "outcomes": [{"x", "y", "theta"?, "success", "fingertip"?, "notes"?}]}`.
/// CSV (`text/csv`, with `?region_id=`): a header naming `x`, `y`, `success` and optionally `theta`,
/// `fingertip`, `notes`, each at most once. Each pose at most once, inside the region's lattice window
/// (half a step of slack); poses off the region's lattice are simulated on their own.
#[utoipa::path(post, path = "/api/verifications", operation_id = "create_verification", tag = "verifications", params(UploadQuery),
    request_body(description = "The physical outcomes",
        content((VerificationUpload = "application/json"), (String = "text/csv"))),
    responses((status = 201, description = "Stored; Location names it", body = VerificationDoc),
        (status = 404, description = "No such region job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The region is not computed yet", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Neither JSON nor CSV", body = Problem, content_type = "application/problem+json"),
        problems::InvalidOutcomes))]
pub async fn create(
    State(state): State<AppState>,
    Query(q): Query<UploadQuery>,
    body: RawBody,
) -> Result<Created<VerificationDoc>, ApiError> {
    let (region_id, name, docs, fingertips) = if body.is_json() {
        if q.region_id.is_some() || q.name.is_some() {
            return Err(ApiError::field("/region_id", "a JSON upload names its region and name in the body"));
        }
        let value = crate::spec::parse_json(&body.bytes)?;
        let upload: VerificationUpload = from_value(value)?;
        (region_uuid(&upload.region_id, "/region_id")?, upload.name, upload.outcomes, upload.fingertips)
    } else if body.content_type == "text/csv" {
        let raw = q.region_id.ok_or_else(|| ApiError::field("/region_id", "a CSV upload needs ?region_id="))?;
        (region_uuid(&raw, "/region_id")?, q.name, parse_outcomes_csv(&body.bytes)?, BTreeMap::new())
    } else {
        return Err(ApiError::UnsupportedMediaType("the body must be application/json or text/csv".into()));
    };
    let name = name.unwrap_or_default();
    crate::app::limits::check_name("/name", &name)?;
    let outcomes = validate_outcomes(&docs, "/outcomes")?;
    let (job, region) = region_grid(&state, &region_id).await?;
    let spec = state.jobs.spec::<RegionSpec>(&job).await?;
    // A pose far off the region (1e300, 100 km, millimetres by mistake) says nothing about it.
    check_window(&outcomes, &Window::of(&region.lattice), "/outcomes")?;
    let with_theta = region.lattice.theta.is_some();
    if !with_theta {
        if let Some(k) = outcomes.iter().position(|o| o.pose.theta != 0.0) {
            return Err(ApiError::field(format!("/outcomes/{k}/theta"), "the region is 2-D: orientations must be 0"));
        }
    }
    let models = fingertip_models(&spec.setup, &fingertips)?;
    // Each pose off the lattice, and each pose of a fingertip model, is a simulation of its own.
    let budget = crate::app::SimulationBudget(state.config.max_simulation_seconds);
    let own = |o: &crate::spec::BenchOutcome| !models.contains_key(&o.fingertip);
    if outcomes.iter().any(|o| own(o) && lattice_point(&region.lattice, &o.pose).is_none()) {
        budget.check("/outcomes", "a pose off the region's lattice", &spec.setup.scenario)?;
    }
    for (label, scenario) in &models {
        if outcomes.iter().any(|o| &o.fingertip == label) {
            budget.check("/fingertips", &format!("a pose of fingertip model {label:?}"), scenario)?;
        }
    }
    let (checked, agreement) = state
        .jobs
        .compute_cancellable(move |cancel| {
            let checked = check(&region, &spec.setup.scenario, &models, &outcomes, cancel);
            let agreement = agreement(&checked, with_theta);
            (checked, agreement)
        })
        .await?;
    let row = VerificationRow {
        id: uuid::Uuid::new_v4().to_string(),
        region_id,
        name,
        outcomes: crate::spec::json::to_string(&checked),
        agreement: crate::spec::json::to_string(&agreement),
        created_at: crate::db::now(),
    };
    // The region may have been deleted while the outcomes were checked: then nothing is stored.
    if !db::insert(&state.db, &row).await? {
        return Err(ApiError::not_found("region job", &row.region_id));
    }
    let id = row.id.clone();
    Ok(Created { status: StatusCode::CREATED, location: format!("/api/verifications/{id}"), body: doc(row, false)? })
}

/// The scenario of each fingertip label: the region's with that label's friction. A label equal to
/// the region's own `fingers.tip` is the region's model and needs none.
fn fingertip_models(
    setup: &Setup,
    models: &BTreeMap<String, FingertipModel>,
) -> Result<BTreeMap<String, grasplab_sim::grasp::Scenario>, ApiError> {
    let scenario = &setup.scenario;
    if models.len() > MAX_FINGERTIP_MODELS {
        return Err(ApiError::field("/fingertips", format!("at most {MAX_FINGERTIP_MODELS} fingertip models")));
    }
    let mut errors = Errors::default();
    let mut out = BTreeMap::new();
    for (label, model) in models {
        let label = label.trim();
        let at = format!("/fingertips/{}", label.replace('~', "~0").replace('/', "~1"));
        if setup.fingertip.as_deref().is_some_and(|t| t.trim() == label) {
            errors.push(at, "is the region's own fingertip label: its model is the region's");
            continue;
        }
        let doc = FingersDoc { radius: scenario.finger_radius, friction: Some(model.friction.clone()), tip: None };
        // `to_friction` reports under `{at}/friction`, the pointer of this model's friction.
        let friction = doc.to_friction(&at, Some(scenario.motion.finger_count()), &mut errors);
        if let Some(friction) = friction {
            out.insert(
                label.to_string(),
                grasplab_sim::grasp::Scenario { finger_friction: friction, ..scenario.clone() },
            );
        }
    }
    errors.finish(Some(out)).map_err(ApiError::from)
}

/// Lists verifications, newest first.
#[utoipa::path(get, path = "/api/verifications", operation_id = "list_verifications", tag = "verifications", params(VerificationFilter, PageQuery),
    responses((status = 200, description = "A page", body = Page<VerificationDoc>),
        problems::InvalidQuery))]
pub async fn list(
    State(state): State<AppState>,
    Paged(page, f): Paged<VerificationFilter>,
) -> Result<Json<Page<VerificationDoc>>, ApiError> {
    let region = f.region_id.as_deref().map(|r| region_uuid(r, "/region_id")).transpose()?;
    let (rows, total) = db::list(&state.db, region.as_deref(), page).await?;
    let items = rows.into_iter().map(|r| doc(r, false)).collect::<Result<_, _>>()?;
    Ok(Json(Page::new(items, total, page)))
}

async fn load(state: &AppState, id: &str) -> Result<VerificationRow, ApiError> {
    db::get(&state.db, id).await?.ok_or_else(|| ApiError::not_found("verification", id))
}

/// One verification with every outcome and its simulated counterpart.
#[utoipa::path(get, path = "/api/verifications/{id}", operation_id = "get_verification", tag = "verifications", params(("id" = String, Path, description = "The verification's id")),
    responses((status = 200, description = "Found", body = VerificationDoc),
        problems::NoSuchVerification))]
pub async fn get(State(state): State<AppState>, Id(id): Id) -> Result<Json<VerificationDoc>, ApiError> {
    Ok(Json(doc(load(&state, &id).await?, true)?))
}

/// Deletes a verification. Calibrations fitted to it keep their copy of its outcomes; its region may
/// then be deleted.
#[utoipa::path(delete, path = "/api/verifications/{id}", operation_id = "delete_verification", tag = "verifications", params(("id" = String, Path, description = "The verification's id")),
    responses((status = 204, description = "Deleted"),
        problems::NoSuchVerification))]
pub async fn delete(State(state): State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
    if db::delete(&state.db, &id).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(ApiError::not_found("verification", &id))
    }
}

/// Every outcome as CSV: `x,y,theta,success,fingertip,notes,simulated,on_lattice,agrees`.
#[utoipa::path(get, path = "/api/verifications/{id}/outcomes.csv", tag = "verifications", params(("id" = String, Path, description = "The verification's id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
        problems::NoSuchVerification))]
pub async fn outcomes_csv(State(state): State<AppState>, Id(id): Id) -> Result<Csv, ApiError> {
    let d = doc(load(&state, &id).await?, true)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["x", "y", "theta", "success", "fingertip", "notes", "simulated", "on_lattice", "agrees"])?;
    for o in d.outcomes.unwrap_or_default() {
        w.write_record([
            crate::spec::json::coordinate(o.x),
            crate::spec::json::coordinate(o.y),
            crate::spec::json::coordinate(o.theta),
            o.success.to_string(),
            csv_text(&o.fingertip),
            csv_text(&o.notes),
            o.simulated,
            o.on_lattice.to_string(),
            o.agrees.map_or(String::new(), |a| a.to_string()),
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| ApiError::Internal(anyhow::anyhow!("{e}")))?;
    Ok(Csv { filename: format!("verification-{id}.csv"), text: String::from_utf8(bytes)? })
}

/// The verification drawn as Fig. 14: successes and failures over the simulated region's boundary,
/// one panel per fingertip.
#[utoipa::path(get, path = "/api/verifications/{id}/plot", operation_id = "verification_plot", tag = "verifications", params(("id" = String, Path, description = "The verification's id"), PlotQuery),
    responses((status = 200, description = "The figure", content_type = "image/svg+xml", body = String),
        problems::NoSuchVerification, problems::InvalidQuery))]
pub async fn plot(State(state): State<AppState>, Id(id): Id, Query(q): Query<PlotQuery>) -> Result<Image, ApiError> {
    let d = doc(load(&state, &id).await?, true)?;
    let (job, region) = region_grid(&state, &d.region_id).await?;
    let spec = state.jobs.spec::<RegionSpec>(&job).await.ok();
    let title = if d.name.is_empty() { "Bench verification".to_string() } else { d.name.clone() };
    let outcomes = d.outcomes.unwrap_or_default();
    q.draw(&state, move |format| {
        let layer_of = |o: &CheckedOutcome| {
            let pose = grasplab_sim::geometry::Pose::new(o.x, o.y, o.theta);
            let m = region.lattice.theta.map_or(0, |t| {
                let a = (o.theta / t.step).round() as i64 - t.first;
                a.clamp(0, t.count as i64 - 1) as usize
            });
            lattice_point(&region.lattice, &pose).map_or(m, |i| region.lattice.coordinates(i).2)
        };
        let points: Vec<BenchPoint<'_>> = outcomes
            .iter()
            .map(|o| BenchPoint {
                x: o.x,
                y: o.y,
                layer: layer_of(o),
                success: o.success,
                excluded: o.agrees.is_none(),
                agrees: o.agrees == Some(true),
                fingertip: &o.fingertip,
            })
            .collect();
        verification_figure(
            &VerificationFigure {
                region: &region,
                points: &points,
                ra: spec.as_ref().and_then(|s| s.ra.as_ref()),
                title: &title,
            },
            format,
        )
    })
    .await
}

/// The routes.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create, list))
        .routes(routes!(get, delete))
        .routes(routes!(outcomes_csv))
        .routes(routes!(plot))
}
