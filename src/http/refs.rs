//! References to stored specifications inside documents: `object_id`, `hand_id` (fingers and motion),
//! `ra_id` and `space_id` stand for the stored document, which is inserted in their place before the
//! document is validated. A document (or a design's part) may also name a completed calibration job:
//! `calibration_id` stands for the part a centre-of-pressure calibration fitted, and an entry
//! `{"calibration_id"}` of a design's `/hands/friction` for a fitted fingertip friction.

use super::error::ApiError;
use crate::db::jobs::{self as jobs_db, JobKind, JobStatus};
use crate::db::{Db, specs};
use crate::spec::{CalibrationJobDoc, CalibrationResultDoc};

/// The references a document may hold: (field, stored kind, the fields it stands for).
const REFERENCES: [(&str, &str, &[&str]); 4] = [
    ("object_id", "object", &["object"]),
    ("hand_id", "hand", &["fingers", "motion"]),
    ("ra_id", "error_region", &["ra"]),
    ("space_id", "space", &["space"]),
];

/// Replaces every reference in `doc` by the stored document it names; a field given both inline and
/// by reference, or an unknown id, is an error at the reference's pointer.
pub async fn resolve(db: &Db, doc: &mut serde_json::Value) -> Result<(), ApiError> {
    resolve_at(db, doc, "").await
}

/// [`resolve`] for a DesignSpec: its shared space, each of its parts and the calibrated frictions of
/// its hands.
pub async fn resolve_design(db: &Db, doc: &mut serde_json::Value) -> Result<(), ApiError> {
    resolve(db, doc).await?;
    resolve_parts(db, doc).await?;
    resolve_calibrations(db, doc).await
}

/// [`resolve`] for each of a design's parts (`/parts/N`), which may name a stored object, error
/// region or space each, or a calibration.
async fn resolve_parts(db: &Db, doc: &mut serde_json::Value) -> Result<(), ApiError> {
    let Some(parts) = doc.get_mut("parts").and_then(serde_json::Value::as_array_mut) else { return Ok(()) };
    for (k, part) in parts.iter_mut().enumerate() {
        resolve_at(db, part, &format!("/parts/{k}")).await?;
    }
    Ok(())
}

/// Replaces each `{"calibration_id": id}` entry of a design's `/hands/friction` by the fitted mu_c
/// of that completed fingertip calibration. The stored design then holds the values it was computed
/// with, whatever later happens to the calibration.
async fn resolve_calibrations(db: &Db, doc: &mut serde_json::Value) -> Result<(), ApiError> {
    let frictions = doc.pointer_mut("/hands/friction").and_then(serde_json::Value::as_array_mut);
    for (i, entry) in frictions.into_iter().flatten().enumerate() {
        let Some(reference) = entry.as_object_mut().and_then(|m| m.remove("calibration_id")) else { continue };
        let pointer = format!("/hands/friction/{i}/calibration_id");
        if !entry.as_object().is_some_and(serde_json::Map::is_empty) {
            return Err(ApiError::field(format!("/hands/friction/{i}"), "holds a calibration_id and nothing else"));
        }
        let (_, result) = calibration(db, &reference, &pointer).await?;
        let mu = result.fitted_friction().map_err(|m| ApiError::field(&pointer, m))?;
        *entry = serde_json::json!(mu);
    }
    Ok(())
}

/// The stored spec and result of the completed calibration job `reference` names (at `pointer`).
async fn calibration(
    db: &Db,
    reference: &serde_json::Value,
    pointer: &str,
) -> Result<(CalibrationJobDoc, CalibrationResultDoc), ApiError> {
    let id = reference_id(reference, pointer, "a calibration job")?;
    let Some(job) = jobs_db::get(db, JobKind::Calibration, &id).await? else {
        return Err(ApiError::field(pointer, "no calibration job with this id"));
    };
    let result = match (&job.status, &job.result) {
        (JobStatus::Completed, Some(result)) => serde_json::from_value(result.clone())?,
        (status, _) => {
            return Err(ApiError::field(
                pointer,
                format!(
                    "names calibration job {id}, which is {status}: only a completed calibration has fitted values"
                ),
            ));
        }
    };
    Ok((serde_json::from_str(&job.spec)?, result))
}

/// [`resolve`] on the document at `at` inside the request's body (for the errors' pointers). A
/// `calibration_id` there names a completed centre-of-pressure calibration and stands for its `object`
/// and `support`: the part as it was calibrated, its feet loaded at the fitted centre of pressure.
async fn resolve_at(db: &Db, doc: &mut serde_json::Value, at: &str) -> Result<(), ApiError> {
    let Some(map) = doc.as_object_mut() else { return Ok(()) };
    if let Some(reference) = map.remove("calibration_id") {
        let pointer = format!("{at}/calibration_id");
        let (spec, result) = calibration(db, &reference, &pointer).await?;
        let (object, support) = spec.calibrated_part(&result).map_err(|m| ApiError::field(&pointer, m))?;
        insert_once(map, at, &pointer, "object", serde_json::to_value(object)?)?;
        insert_once(map, at, &pointer, "support", serde_json::to_value(support)?)?;
    }
    for (field, kind, fields) in REFERENCES {
        let Some(reference) = map.remove(field) else { continue };
        let pointer = format!("{at}/{field}");
        let id = reference_id(&reference, &pointer, "a stored specification")?;
        let Some(stored) = specs::get(db, kind, &id).await? else {
            return Err(ApiError::field(pointer, format!("no stored {} with this id", kind.replace('_', " "))));
        };
        let value: serde_json::Value = serde_json::from_str(&stored.spec)?;
        for f in fields {
            let part = if fields.len() == 1 { value.clone() } else { value.get(*f).cloned().unwrap_or_default() };
            insert_once(map, at, &pointer, f, part)?;
        }
    }
    Ok(())
}

/// The id (a UUID, hyphenated) that `reference`, at `pointer`, gives of `what`.
fn reference_id(reference: &serde_json::Value, pointer: &str, what: &str) -> Result<String, ApiError> {
    match reference.as_str().and_then(|s| uuid::Uuid::parse_str(s).ok()) {
        Some(id) => Ok(id.hyphenated().to_string()),
        None => Err(ApiError::field(pointer, format!("must be the id (a UUID) of {what}"))),
    }
}

/// Puts the referenced `value` in `field` of the document at `at`: a field given both inline and by
/// the reference at `pointer` is an error at the field.
fn insert_once(
    map: &mut serde_json::Map<String, serde_json::Value>,
    at: &str,
    pointer: &str,
    field: &str,
    value: serde_json::Value,
) -> Result<(), ApiError> {
    if map.contains_key(field) {
        return Err(ApiError::field(format!("{at}/{field}"), format!("is given both here and by {pointer}")));
    }
    map.insert(field.to_string(), value);
    Ok(())
}
