//! Every field error of a document, not only serde's first: the required fields a document leaves
//! out, and values of the wrong JSON type, are found by walking the document beside its OpenAPI
//! schema (the one `utoipa` derives from the same types), so that a document missing `motion` and
//! `initial_pose` hears of both at once. The ranges and relations of values are checked after
//! deserialisation by each document's own validation, which also reports every field it finds.

use super::{FieldError, Invalid, pointer_of};
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::HashMap;
use utoipa::ToSchema;

/// Deserialises `value` as `T`; on failure, reports every required field left out and every value
/// of the wrong JSON type anywhere in the document (each at its pointer), and serde's first error
/// when it names something else (an unknown field, a field inside an alternative).
pub fn from_value<T: DeserializeOwned + ToSchema>(value: Value) -> Result<T, Invalid> {
    from_ref(&value)
}

/// As [`from_value`], borrowing the value.
pub(crate) fn from_ref<T: DeserializeOwned + ToSchema>(value: &Value) -> Result<T, Invalid> {
    match serde_path_to_error::deserialize::<_, T>(value) {
        Ok(v) => Ok(v),
        Err(e) => {
            let mut errors = schema_errors::<T>(value);
            let message = e.inner().to_string();
            let pointer = pointer_of(e.path());
            let missing = message.starts_with("missing field") && errors.iter().any(|f| f.message == "is required");
            // An error at or under a field already reported (the wrong type of a whole object) adds
            // nothing.
            let under = |f: &FieldError| pointer == f.pointer || pointer.starts_with(&format!("{}/", f.pointer));
            if !missing && !errors.iter().any(under) {
                errors.push(FieldError { pointer, message });
            }
            Err(Invalid(errors))
        }
    }
}

/// The required fields `value` leaves out and its values of the wrong type, by the schema of `T`.
fn schema_errors<T: ToSchema>(value: &Value) -> Vec<FieldError> {
    let mut components = Vec::new();
    T::schemas(&mut components);
    let mut named: HashMap<String, Value> =
        components.into_iter().filter_map(|(name, schema)| Some((name, serde_json::to_value(schema).ok()?))).collect();
    let Ok(root) = serde_json::to_value(T::schema()) else { return Vec::new() };
    named.insert(T::name().into_owned(), root.clone());
    let mut out = Vec::new();
    walk(value, &root, &named, String::new(), 0, &mut out);
    out
}

/// Schemas nest a few levels; a recursive schema must not recurse forever.
const MAX_DEPTH: usize = 32;

fn walk(
    value: &Value,
    schema: &Value,
    named: &HashMap<String, Value>,
    at: String,
    depth: usize,
    out: &mut Vec<FieldError>,
) {
    if depth > MAX_DEPTH {
        return;
    }
    if let Some(reference) = schema.get("$ref").and_then(Value::as_str) {
        if let Some(target) = reference.rsplit('/').next().and_then(|name| named.get(name)) {
            walk(value, target, named, at, depth + 1, out);
        }
        return;
    }
    for part in schema.get("allOf").and_then(Value::as_array).into_iter().flatten() {
        walk(value, part, named, at.clone(), depth + 1, out);
    }
    // `Option<T>` is "one of null and T": walk T when the value is there.
    if let Some(alternatives) = schema.get("oneOf").and_then(Value::as_array) {
        let real: Vec<&Value> = alternatives.iter().filter(|a| a.get("type") != Some(&Value::from("null"))).collect();
        if let [only] = real[..] {
            if !value.is_null() {
                walk(value, only, named, at.clone(), depth + 1, out);
            }
        }
    }
    if let Some(expected) = schema.get("type").and_then(Value::as_str) {
        let fits = match expected {
            "number" => value.is_number(),
            "integer" => value.is_i64() || value.is_u64(),
            "string" => value.is_string(),
            "boolean" => value.is_boolean(),
            "array" => value.is_array(),
            "object" => value.is_object(),
            _ => true,
        };
        if !fits {
            let article = if expected.starts_with(['a', 'i', 'o']) { "an" } else { "a" };
            out.push(FieldError { pointer: at, message: format!("must be {article} {expected}, not {}", kind(value)) });
            return;
        }
        if let (Some(choices), Some(text)) = (schema.get("enum").and_then(Value::as_array), value.as_str()) {
            if !choices.iter().any(|c| c.as_str() == Some(text)) {
                let names: Vec<String> = choices.iter().filter_map(Value::as_str).map(|c| format!("`{c}`")).collect();
                out.push(FieldError {
                    pointer: at,
                    message: format!("must be one of {}, not `{text}`", names.join(", ")),
                });
                return;
            }
        }
    }
    match value {
        Value::Object(map) => {
            for name in schema.get("required").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_str)
            {
                if !map.contains_key(name) {
                    out.push(FieldError { pointer: format!("{at}/{}", escape(name)), message: "is required".into() });
                }
            }
            if let Some(properties) = schema.get("properties").and_then(Value::as_object) {
                for (key, child) in map {
                    if let Some(property) = properties.get(key) {
                        walk(child, property, named, format!("{at}/{}", escape(key)), depth + 1, out);
                    }
                }
            }
        }
        Value::Array(items) => {
            if let Some(item) = schema.get("items").filter(|i| i.is_object()) {
                for (i, child) in items.iter().enumerate() {
                    walk(child, item, named, format!("{at}/{i}"), depth + 1, out);
                }
            }
        }
        _ => {}
    }
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ScenarioDoc;
    use serde_json::json;

    #[test]
    fn a_scenario_missing_two_top_level_fields_hears_of_both() {
        // Regression: "document: missing field `initial_pose`" was all a user heard.
        let doc = json!({"object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005}});
        let e = from_value::<ScenarioDoc>(doc).unwrap_err();
        let pointers: Vec<&str> = e.0.iter().map(|f| f.pointer.as_str()).collect();
        assert_eq!(pointers, ["/motion", "/initial_pose"], "{e}");
        assert!(e.0.iter().all(|f| f.message == "is required"));
    }

    #[test]
    fn nested_missing_fields_are_found_beside_a_type_error() {
        let doc = json!({
            "object": {"radius": 0.01},
            "fingers": {"radius": "five"},
            "motion": {"kind": "chuck"},
            "initial_pose": {"y": 0.0}
        });
        let e = from_value::<ScenarioDoc>(doc).unwrap_err();
        let pointers: Vec<&str> = e.0.iter().map(|f| f.pointer.as_str()).collect();
        for p in ["/object/shape", "/motion/fingers", "/initial_pose/x", "/fingers/radius"] {
            assert!(pointers.contains(&p), "{p} in {pointers:?}");
        }
    }

    #[test]
    fn a_complete_document_parses() {
        let doc = json!({
            "object": {"shape": "disc", "radius": 0.01},
            "fingers": {"radius": 0.005},
            "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.785},
            "initial_pose": {"x": 0.0, "y": 0.0, "theta": 0.0}
        });
        assert!(from_value::<ScenarioDoc>(doc).is_ok());
    }
}
