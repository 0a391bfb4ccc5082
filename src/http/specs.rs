//! Stored specifications: objects, hands, error regions R_a, scenarios and strategy spaces. Each is
//! validated like the documents that use it, then stored; documents may reference them by id
//! (`object_id`, `hand_id`, `ra_id`, `space_id`).

use super::AppState;
use super::error::ApiError;
use super::extract::{Id, JsonBody, RawBody, from_value, parse_query};
use super::page::{Page, PageQuery, Paged};
use super::response::{Created, Json};
use crate::db::specs::{self, StoredSpec};
use crate::spec::{
    DrawingFormat, ErrorRegionDoc, Errors, FingerList, FingersDoc, Invalid, MotionDoc, MotionKind, ObjectDoc,
    OutlineReportDoc, PartDoc, ScenarioDoc, SpaceDoc, outline_part,
};
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// A hand: its fingers and their motion (the searched parameters of a motion may be left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HandDoc {
    /// The fingers.
    pub fingers: FingersDoc,
    /// The motion.
    pub motion: MotionDoc,
}

/// `?name=` filter of the specification lists (paged by [`PageQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct SpecFilter {
    /// Only specifications whose name contains this.
    pub name: Option<String>,
}

fn validate_object(doc: &ObjectDoc) -> Result<(), Invalid> {
    let mut errors = Errors::default();
    let shape = doc.to_shape("/spec", &mut errors);
    errors.finish(shape).map(|_| ())
}

/// Largest magnitude of any number in a stored hand's motion (SI units: a kilometre, a thousand
/// seconds or radians per second are already absurd for a gripper).
const MAX_MOTION_MAGNITUDE: f64 = 1e3;

/// Checks a hand as every document that uses it would (POST /api/hands, and hands a calibration
/// stores).
pub(crate) fn validate_hand(doc: &HandDoc) -> Result<(), Invalid> {
    let mut errors = Errors::default();
    // The finger radius as every document that uses the hand checks it.
    let r = crate::spec::finger_size(&mut errors, "/spec/fingers/radius", doc.fingers.radius);
    // A chuck's closing time, as its documents check it: without `l_final` (its default depends on
    // the object) the fingers close to their own radius, the longest any object lets them.
    if let (MotionKind::Chuck, Some(l0), Some(l_dot), Some(r)) = (doc.motion.kind, doc.motion.l0, doc.motion.l_dot, r) {
        let l_final = doc.motion.l_final.unwrap_or(r);
        let seconds = (l0 - l_final) / -l_dot;
        if l_dot < 0.0 && seconds > crate::spec::MAX_MOTION_SECONDS {
            errors.push("/spec/motion/l_dot", crate::spec::too_long(seconds));
        }
    }
    let motion = serde_json::to_value(&doc.motion).unwrap_or_default();
    check_numbers(&motion, "/spec/motion", &mut errors);
    // The motion's own validation, as a Scenario would run it; a hand may leave out the parameters a
    // search fills in, so those get harmless stand-ins (never reported: they are not the user's).
    // Without the object, the checks that need it (l_final's default, the motion's duration) wait
    // until the hand is used.
    let mut filled = doc.motion.clone();
    let l_final = filled.l_final.filter(|v| v.is_finite() && *v >= 0.0);
    if filled.kind == MotionKind::Chuck {
        filled.l0.get_or_insert(l_final.map_or(1.0, |f| f + 1.0));
        filled.l_dot.get_or_insert(-1.0);
        filled.theta_dot.get_or_insert(0.0);
    } else {
        filled.duration.get_or_insert(1.0);
    }
    let built = filled.to_motion("/spec/motion", None, r, &mut errors);
    let fingers = built.as_ref().map(grasplab_sim::motion::Motion::finger_count).or(match &doc.motion.fingers {
        FingerList::Count(n) => usize::try_from(*n).ok(),
        FingerList::List(list) => Some(list.len()),
    });
    let friction = doc.fingers.to_friction("/spec/fingers", fingers, &mut errors);
    errors.finish(r.zip(friction)).map(|_| ())
}

fn check_numbers(value: &serde_json::Value, at: &str, errors: &mut Errors) {
    match value {
        serde_json::Value::Number(n)
            if !n.as_f64().is_some_and(|v| v.is_finite() && v.abs() <= MAX_MOTION_MAGNITUDE) =>
        {
            errors.push(at, format!("must be a finite number of magnitude at most {MAX_MOTION_MAGNITUDE}"));
        }
        serde_json::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                check_numbers(v, &format!("{at}/{i}"), errors);
            }
        }
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                if k != "fingers" || !v.is_number() {
                    check_numbers(v, &format!("{at}/{k}"), errors);
                }
            }
        }
        _ => {}
    }
}

fn validate_region(doc: &ErrorRegionDoc) -> Result<(), Invalid> {
    let mut errors = Errors::default();
    let r = doc.to_region("/spec", &mut errors);
    errors.finish(r).map(|_| ())
}

fn validate_scenario(doc: &ScenarioDoc) -> Result<(), Invalid> {
    doc.validate().map(|_| ()).map_err(|e| {
        Invalid(
            e.0.into_iter()
                .map(|mut f| {
                    f.pointer = format!("/spec{}", f.pointer);
                    f
                })
                .collect(),
        )
    })
}

fn validate_space(doc: &SpaceDoc) -> Result<(), Invalid> {
    let mut errors = Errors::default();
    if doc.0.is_empty() {
        errors.push("/spec", "needs at least one parameter");
    }
    for (name, r) in &doc.0 {
        let at = format!("/spec/{name}");
        if grasplab_search::strategy::Param::from_name(name).is_none() {
            errors.push(at, "is not a searchable parameter (l0, l_dot, theta_dot, l_final, speed_scale, approach)");
        } else if grasplab_search::strategy::Dimension::new(grasplab_search::strategy::Param::L0, r.min, r.max, r.step)
            .is_none()
        {
            errors.push(at, "needs finite min <= max and step > 0");
        }
    }
    errors.finish(Some(()))
}

async fn create_spec<T: Serialize>(
    state: &AppState,
    kind: &str,
    path: &str,
    name: Option<String>,
    spec: &T,
) -> Result<(StoredSpec, String), ApiError> {
    let name = name.unwrap_or_default();
    crate::app::limits::check_name("/name", &name)?;
    let stored = StoredSpec {
        id: uuid::Uuid::new_v4().to_string(),
        kind: kind.to_string(),
        name,
        spec: crate::spec::json::to_string(spec),
        created_at: crate::db::now(),
    };
    specs::insert(&state.db, &stored).await?;
    let location = format!("{path}/{}", stored.id);
    Ok((stored, location))
}

/// Field errors of a specification sent as the body itself: its pointers without the `/spec` of
/// the `{"name", "spec"}` form.
fn unnest(errors: Vec<crate::spec::FieldError>) -> Vec<crate::spec::FieldError> {
    errors
        .into_iter()
        .map(|mut f| {
            if let Some(rest) = f.pointer.strip_prefix("/spec") {
                f.pointer = rest.to_string();
            }
            f
        })
        .collect()
}

/// One module per kind of stored specification, each with its create, list, get and delete routes,
/// and [`router`] merging them: a row of the table names the module, the stored kind, what people
/// call it, the collection's and an item's paths, the document, its validation, and the names of the
/// creation and stored components.
macro_rules! stored_spec_resources {
    ($($module:ident: $kind:literal, $what:literal, $collection:literal, $item:literal, $doc:ty, $validate:path,
        $new:ident, $stored:ident, $post:ident;)+) => {
        $(pub mod $module {
            use super::*;

            #[doc = concat!("A new ", $what, ".")]
            #[derive(Debug, Clone, Deserialize, ToSchema)]
            #[serde(deny_unknown_fields)]
            pub struct $new {
                /// A name for people (default empty).
                pub name: Option<String>,
                /// The specification.
                pub spec: $doc,
            }

            #[doc = concat!("A stored ", $what, ".")]
            #[derive(Debug, Clone, Serialize, ToSchema)]
            pub struct $stored {
                /// Its id.
                pub id: String,
                /// Its name.
                pub name: String,
                /// The specification.
                pub spec: $doc,
                /// When it was stored (RFC 3339).
                pub created_at: String,
            }

            pub(super) fn shape(s: StoredSpec) -> Result<$stored, ApiError> {
                let spec = serde_json::from_str(&s.spec)?;
                Ok($stored { id: s.id, name: s.name, spec, created_at: s.created_at })
            }

            #[doc = concat!("Stores a ", $what, ".")]
            #[utoipa::path(post, path = $collection, tag = "specifications", request_body = $new,
                operation_id = concat!("create_", $kind), summary = concat!("Stores a ", $what, "."),
                responses((status = 201, description = "Stored", body = $stored),
                    crate::http::error::problems::NotJson,
                    (status = 422, description = "Invalid", body = crate::http::error::Problem, content_type = "application/problem+json")))]
            pub async fn create(axum::extract::State(state): axum::extract::State<AppState>, JsonBody(mut body): JsonBody) -> Result<Created<$stored>, ApiError> {
                // The document itself with `name` beside its fields, as jobs are created; or
                // `{"name", "spec"}` (no specification has a field called `spec`).
                let new: $new = if body.get("spec").is_some() {
                    let new: $new = from_value(body)?;
                    $validate(&new.spec)?;
                    new
                } else {
                    let name = super::super::jobs::take_string(&mut body, "name", crate::app::MAX_NAME_CHARS)?;
                    let spec: $doc = from_value(body)?;
                    $validate(&spec).map_err(|e| ApiError::Invalid(unnest(e.0)))?;
                    $new { name, spec }
                };
                let (stored, location) = create_spec(&state, $kind, $collection, new.name, &new.spec).await?;
                Ok(Created { status: StatusCode::CREATED, location, body: shape(stored)? })
            }

            #[doc = concat!("Lists the stored ", $what, "s, newest first.")]
            #[utoipa::path(get, path = $collection, tag = "specifications", params(SpecFilter, PageQuery),
                operation_id = concat!("list_", $kind, "s"), summary = concat!("Lists the stored ", $what, "s, newest first."),
                responses((status = 200, description = "A page", body = Page<$stored>),
                    crate::http::error::problems::InvalidQuery))]
            pub async fn list(axum::extract::State(state): axum::extract::State<AppState>, Paged(page, filter): Paged<SpecFilter>) -> Result<Json<Page<$stored>>, ApiError> {
                let (rows, total) = specs::list(&state.db, $kind, filter.name.as_deref(), page).await?;
                let items = rows.into_iter().map(shape).collect::<Result<Vec<_>, _>>()?;
                Ok(Json(Page::new(items, total, page)))
            }

            #[doc = concat!("One stored ", $what, ".")]
            #[utoipa::path(get, path = $item, tag = "specifications", params(("id" = String, Path, description = "Its id")),
                operation_id = concat!("get_", $kind), summary = concat!("One stored ", $what, "."),
                responses((status = 200, description = "Found", body = $stored),
                    crate::http::error::problems::NoSuchItem))]
            pub async fn get(axum::extract::State(state): axum::extract::State<AppState>, Id(id): Id) -> Result<Json<$stored>, ApiError> {
                let s = specs::get(&state.db, $kind, &id).await?.ok_or_else(|| ApiError::not_found($what, &id))?;
                Ok(Json(shape(s)?))
            }

            #[doc = concat!("Deletes a stored ", $what, " (documents that used it keep their copy).")]
            #[utoipa::path(delete, path = $item, tag = "specifications", params(("id" = String, Path, description = "Its id")),
                operation_id = concat!("delete_", $kind), summary = concat!("Deletes a stored ", $what, " (documents that used it keep their copy)."),
                responses((status = 204, description = "Deleted"),
                    crate::http::error::problems::NoSuchItem))]
            pub async fn delete(axum::extract::State(state): axum::extract::State<AppState>, Id(id): Id) -> Result<StatusCode, ApiError> {
                if specs::delete(&state.db, $kind, &id).await? { Ok(StatusCode::NO_CONTENT) } else { Err(ApiError::not_found($what, &id)) }
            }

            pub fn router() -> OpenApiRouter<AppState> {
                OpenApiRouter::new().routes(routes!($post, list)).routes(routes!(get, delete))
            }
        })+

        /// The routes of every stored specification, and the preview of a drawn object.
        pub fn router() -> OpenApiRouter<AppState> {
            OpenApiRouter::new()$(.merge($module::router()))+.routes(routes!(preview_object))
        }
    };
}

stored_spec_resources! {
    objects: "object", "object", "/api/objects", "/api/objects/{id}", ObjectDoc, validate_object,
        NewObject, StoredObject, create_object;
    hands: "hand", "hand", "/api/hands", "/api/hands/{id}", HandDoc, validate_hand, NewHand, StoredHand, create;
    error_regions: "error_region", "error region", "/api/error-regions", "/api/error-regions/{id}", ErrorRegionDoc,
        validate_region, NewErrorRegion, StoredErrorRegion, create;
    scenarios: "scenario", "scenario", "/api/scenarios", "/api/scenarios/{id}", ScenarioDoc, validate_scenario,
        NewScenario, StoredScenario, create;
    spaces: "space", "strategy space", "/api/spaces", "/api/spaces/{id}", SpaceSchema, validate_space_schema,
        NewSpace, StoredSpace, create;
}

/// A stored object; when it was made from a drawing, the answer to its upload also says how.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct StoredObjectUpload {
    /// The stored object.
    #[serde(flatten)]
    pub stored: objects::StoredObject,
    /// How the outline was made from the drawing (only in the answer to a drawing's upload).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outline: Option<OutlineReportDoc>,
}

/// The part outline of a drawing body: its format from the media type, its options from the query.
async fn outline_body(
    state: &AppState,
    query: Option<&str>,
    body: RawBody,
) -> Result<(crate::spec::OutlineQuery, PartDoc), ApiError> {
    let Some(format) = DrawingFormat::from_media_type(&body.content_type) else {
        return Err(ApiError::UnsupportedMediaType(
            "the body must be application/json, image/svg+xml or application/dxf".into(),
        ));
    };
    let q: crate::spec::OutlineQuery = parse_query(query.unwrap_or(""))?;
    let options = q.options()?;
    if let Some(name) = &q.name {
        crate::app::limits::check_name("/name", name)?;
    }
    let bytes = body.bytes;
    let part = state.jobs.compute(move || outline_part(&bytes, format, &options)).await?;
    let part = part.map_err(|e| ApiError::field("", e.to_string()))?;
    Ok((q, part))
}

/// Stores an object: a JSON object document (as every stored specification), or the outer contour
/// of a part drawn in CAD (an SVG or DXF body, docs/formats/part.md).
#[utoipa::path(post, path = "/api/objects", tag = "specifications", params(crate::spec::OutlineQuery),
    request_body(content(
        (objects::NewObject = "application/json"),
        (String = "image/svg+xml"),
        (String = "application/dxf"),
    ), description = "An object document (with `name` beside its fields, or `{\"name\", \"spec\"}`), or an SVG or DXF drawing of the part; the query applies to drawings"),
    operation_id = "create_object", summary = "Stores an object: a JSON document, or the outline of an SVG or DXF drawing.",
    responses((status = 201, description = "Stored", body = StoredObjectUpload),
        (status = 415, description = "Not JSON, SVG or DXF", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid, or a drawing that gives no outline", body = crate::http::error::Problem, content_type = "application/problem+json")))]
pub async fn create_object(
    axum::extract::State(state): axum::extract::State<AppState>,
    axum::extract::RawQuery(query): axum::extract::RawQuery,
    body: RawBody,
) -> Result<axum::response::Response, ApiError> {
    use axum::response::IntoResponse;
    if body.is_json() {
        let value = crate::spec::parse_json(&body.bytes)?;
        let created = objects::create(axum::extract::State(state), JsonBody(value)).await?;
        return Ok(created.into_response());
    }
    let (q, part) = outline_body(&state, query.as_deref(), body).await?;
    let (stored, location) = create_spec(&state, "object", "/api/objects", q.name, &part.object).await?;
    let body = StoredObjectUpload { stored: objects::shape(stored)?, outline: Some(part.outline) };
    Ok(Created { status: StatusCode::CREATED, location, body }.into_response())
}

/// Outlines a drawing without storing it: the object it would store, how it was made, and the
/// flattened outline it simplifies (for drawing the one over the other).
#[utoipa::path(post, path = "/api/objects/preview", tag = "specifications", params(crate::spec::OutlineQuery),
    request_body(content((String = "image/svg+xml"), (String = "application/dxf")),
        description = "An SVG or DXF drawing of the part"),
    operation_id = "preview_object", summary = "Outlines an SVG or DXF drawing without storing it.",
    responses((status = 200, description = "The outline", body = PartDoc),
        (status = 415, description = "Not SVG or DXF", body = crate::http::error::Problem, content_type = "application/problem+json"),
        (status = 422, description = "A drawing that gives no outline", body = crate::http::error::Problem, content_type = "application/problem+json")))]
pub async fn preview_object(
    axum::extract::State(state): axum::extract::State<AppState>,
    axum::extract::RawQuery(query): axum::extract::RawQuery,
    body: RawBody,
) -> Result<Json<PartDoc>, ApiError> {
    let (_, part) = outline_body(&state, query.as_deref(), body).await?;
    Ok(Json(part))
}

/// A strategy space as a stored document: parameter name to `{min, max, step}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(transparent)]
#[schema(value_type = std::collections::BTreeMap<String, crate::spec::RangeDoc>)]
pub struct SpaceSchema(pub SpaceDoc);

fn validate_space_schema(doc: &SpaceSchema) -> Result<(), Invalid> {
    validate_space(&doc.0)
}
