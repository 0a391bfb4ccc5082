//! References to stored specifications inside documents: `object_id`, `hand_id` (fingers and motion),
//! `ra_id` and `space_id` stand for the stored document, which is inserted in their place before the
//! document is validated.

use super::error::ApiError;
use crate::db::{Db, specs};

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

/// [`resolve`] for each of a design's parts (`/parts/N`), which may name a stored object, error
/// region or space each.
pub async fn resolve_parts(db: &Db, doc: &mut serde_json::Value) -> Result<(), ApiError> {
    let Some(parts) = doc.get_mut("parts").and_then(serde_json::Value::as_array_mut) else { return Ok(()) };
    for (k, part) in parts.iter_mut().enumerate() {
        resolve_at(db, part, &format!("/parts/{k}")).await?;
    }
    Ok(())
}

/// [`resolve`] on the document at `at` inside the request's body (for the errors' pointers).
async fn resolve_at(db: &Db, doc: &mut serde_json::Value, at: &str) -> Result<(), ApiError> {
    let Some(map) = doc.as_object_mut() else { return Ok(()) };
    for (field, kind, fields) in REFERENCES {
        let Some(reference) = map.remove(field) else { continue };
        let pointer = format!("{at}/{field}");
        let Some(id) = reference.as_str().and_then(|s| uuid::Uuid::parse_str(s).ok()) else {
            return Err(ApiError::field(pointer, "must be the id (a UUID) of a stored specification"));
        };
        let Some(stored) = specs::get(db, kind, &id.hyphenated().to_string()).await? else {
            return Err(ApiError::field(pointer, format!("no stored {} with this id", kind.replace('_', " "))));
        };
        let value: serde_json::Value = serde_json::from_str(&stored.spec)?;
        for f in fields {
            if map.contains_key(*f) {
                return Err(ApiError::field(format!("{at}/{f}"), format!("is given both here and by {pointer}")));
            }
            let part = if fields.len() == 1 { value.clone() } else { value.get(*f).cloned().unwrap_or_default() };
            map.insert((*f).to_string(), part);
        }
    }
    Ok(())
}
