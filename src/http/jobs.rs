//! What region, search, calibration and design jobs share: queued on POST (202 and a Location, with an
//! optional `Idempotency-Key`), run by the worker pool, loaded, cancelled and deleted alike; their
//! progress, the `?status=&name=` filter of their lists and the `?format=` of their plots.

use super::AppState;
use super::error::ApiError;
use super::response::{Created, Image, Json};
use crate::app::{Budget, Submission};
pub use crate::db::jobs::JobStatus;
use crate::db::jobs::{self as jobs_db, Job, JobKind};
use crate::plot::Format;
use axum::http::{HeaderMap, StatusCode};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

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

/// What every job's document says of it, whatever its kind: region, search and calibration documents
/// flatten it beside their own `result` and `spec` (docs/formats/jobs.md).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct JobFields {
    /// Its id.
    pub id: String,
    /// Its name.
    pub name: String,
    /// `queued`, `running`, `completed`, `failed` or `cancelled`.
    pub status: JobStatus,
    /// Progress: lattice points for a region, trials for a search, profile steps for a calibration.
    pub progress: ProgressDoc,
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

impl JobFields {
    /// The shared fields of a stored job.
    pub(super) fn of(j: &Job) -> Self {
        JobFields {
            id: j.id.clone(),
            name: j.name.clone(),
            status: j.status,
            progress: progress(j),
            error: j.error.clone(),
            attempts: j.attempts,
            created_at: j.created_at.clone(),
            updated_at: j.updated_at.clone(),
            started_at: j.started_at.clone(),
            finished_at: j.finished_at.clone(),
        }
    }
}

/// `?status=&name=` filter of job lists (paged by [`PageQuery`](super::page::PageQuery)).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct JobFilter {
    /// Only jobs with this status.
    pub status: Option<JobStatus>,
    /// Only jobs whose name contains this (literally: `%` and `_` are characters).
    pub name: Option<String>,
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
    fn format(&self) -> Format {
        match self.format {
            Some(PlotFormat::Png) => Format::Png,
            _ => Format::Svg,
        }
    }

    /// Draws `figure` in the asked format on the compute pool, within the request's permits.
    pub(super) async fn draw(
        &self,
        state: &AppState,
        figure: impl FnOnce(Format) -> Result<Vec<u8>, crate::plot::PlotError> + Send + 'static,
    ) -> Result<Image, ApiError> {
        let format = self.format();
        let bytes = state.jobs.compute_cancellable(move |_| figure(format)).await??;
        Ok(Image { content_type: format.content_type(), bytes })
    }
}

/// A page of the jobs of `kind` that `filter` matches, each shown by `doc`.
pub(super) async fn list<T>(
    state: &AppState,
    kind: JobKind,
    page: crate::db::Page,
    filter: &JobFilter,
    doc: impl Fn(Job) -> T,
) -> Result<Json<super::page::Page<T>>, ApiError> {
    let status = filter.status.map(JobStatus::as_str);
    let (rows, total) = jobs_db::list(&state.db, kind, status, filter.name.as_deref(), page).await?;
    Ok(Json(super::page::Page::new(rows.into_iter().map(doc).collect(), total, page)))
}

fn progress(j: &Job) -> ProgressDoc {
    ProgressDoc { done: j.progress_done, total: j.progress_total, simulations: j.simulations, best: j.best.clone() }
}

/// Takes the job-level fields (`name`, and `oracle` for searches) out of a body.
pub(super) fn take_string(body: &mut serde_json::Value, field: &str, max: usize) -> Result<Option<String>, ApiError> {
    let Some(map) = body.as_object_mut() else { return Ok(None) };
    match map.remove(field) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(serde_json::Value::String(s)) if s.chars().count() <= max => Ok(Some(s)),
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
/// The job budget of this server (`--max-job-cost`).
/// Takes the request's `name` (a job's), at most [`crate::app::MAX_NAME_CHARS`] characters.
pub(super) fn take_name(body: &mut serde_json::Value) -> Result<String, ApiError> {
    Ok(take_string(body, "name", crate::app::MAX_NAME_CHARS)?.unwrap_or_default())
}

pub(super) fn budget(state: &AppState) -> Budget {
    Budget(state.config.max_job_cost)
}

/// Queues a validated job, named `name`, under the request's idempotency key: 202 with its
/// Location.
pub(super) async fn enqueue(
    state: &AppState,
    mut submission: Submission,
    name: String,
    key: Option<String>,
) -> Result<Created<JobAccepted>, ApiError> {
    submission.name = name;
    submission.idempotency_key = key;
    let accepted = crate::app::submit::submit(&state.db, &state.jobs, &submission).await?;
    Ok(Created {
        status: StatusCode::ACCEPTED,
        location: format!("/api/{}/{}", accepted.kind.collection(), accepted.id),
        body: JobAccepted { id: accepted.id, status: accepted.status },
    })
}

pub(super) async fn load(state: &AppState, kind: JobKind, id: &str) -> Result<Job, ApiError> {
    let what = match kind {
        JobKind::Region => "region job",
        JobKind::Search => "search job",
        JobKind::Calibration => "calibration job",
        JobKind::Design => "design job",
    };
    jobs_db::get(&state.db, kind, id).await?.ok_or_else(|| ApiError::not_found(what, id))
}

pub(super) async fn cancel(
    state: &AppState,
    kind: JobKind,
    id: &str,
) -> Result<(StatusCode, Json<JobAccepted>), ApiError> {
    load(state, kind, id).await?;
    let status = crate::app::jobs::cancel(&state.db, &state.jobs, kind, id).await?;
    Ok((StatusCode::ACCEPTED, Json(JobAccepted { id: id.to_string(), status })))
}

/// Deletes a finished job with everything it made; what stays and what refuses is in
/// docs/formats/jobs.md.
pub(super) async fn delete(state: &AppState, kind: JobKind, id: &str) -> Result<StatusCode, ApiError> {
    if crate::app::jobs::delete(&state.db, kind, id).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(load(state, kind, id).await.err().unwrap_or_else(|| ApiError::NotFound(id.into())))
    }
}
