//! The JSON documents the CLI and the API read (described in `docs/formats/`) and their validation
//! into the simulator's types.
//!
//! Every document is parsed strictly (unknown fields are errors) and then validated field by field;
//! each problem is reported with the RFC 6901 JSON pointer of the offending field, so that the command
//! line and the HTTP API can name it (`/object/radius: must be a finite number > 0`).

mod bench;
mod calibration;
mod complete;
pub mod cost;
mod design;
pub mod geometry;
pub mod json;
mod part;
mod region;
mod scenario;
mod search;
mod simulation;
pub mod verification;

pub use bench::*;
pub use calibration::*;
pub use design::*;
pub use part::*;
pub use region::*;
pub use scenario::*;
pub use search::*;
pub use simulation::*;

use serde::de::DeserializeOwned;
use std::fmt;

/// One invalid field: where it is and what is wrong with it (or, in a result's `warnings`, a value
/// that is valid but implausible).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
pub struct FieldError {
    /// RFC 6901 JSON pointer to the field (`""` for the whole document).
    pub pointer: String,
    /// What is wrong, lowercase, without a trailing period.
    pub message: String,
}

/// A document that failed parsing or validation, with every problem found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Invalid(pub Vec<FieldError>);

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            let pointer = if e.pointer.is_empty() { "document" } else { &e.pointer };
            write!(f, "{pointer}: {}", e.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for Invalid {}

/// Collects field errors under a pointer prefix while a document is validated, and hints: values
/// that are valid but implausible (a radius of 10 m, most likely meant in millimetres). A valid
/// document reports its hints as warnings in its result; an invalid one lists them after its errors,
/// since they are the likely cause of some of them (a 10 m disc leaves no room for a 30 mm `l0`).
#[derive(Debug, Default)]
pub struct Errors(Vec<FieldError>, Vec<FieldError>);

impl Errors {
    /// Records that the field at `pointer` is invalid.
    pub fn push(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.0.push(FieldError { pointer: pointer.into(), message: message.into() });
    }

    /// Records that the valid value at `pointer` is implausible (once per pointer).
    pub fn hint(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        let pointer = pointer.into();
        if !self.1.iter().any(|h| h.pointer == pointer) {
            self.1.push(FieldError { pointer, message: message.into() });
        }
    }

    /// The hints recorded so far.
    pub fn hints(&self) -> &[FieldError] {
        &self.1
    }

    /// `value` if it is a finite number > 0, else records an error.
    pub fn positive(&mut self, pointer: &str, value: f64) -> Option<f64> {
        if value.is_finite() && value > 0.0 {
            Some(value)
        } else {
            self.push(pointer, "must be a finite number > 0");
            None
        }
    }

    /// `value` if it is finite, else records an error.
    pub fn finite(&mut self, pointer: &str, value: f64) -> Option<f64> {
        if value.is_finite() {
            Some(value)
        } else {
            self.push(pointer, "must be a finite number");
            None
        }
    }

    /// `value` if it lies in `[min, max]`, else records an error.
    pub fn within(&mut self, pointer: &str, value: f64, min: f64, max: f64) -> Option<f64> {
        if value.is_finite() && value >= min && value <= max {
            Some(value)
        } else {
            self.push(pointer, format!("must be a finite number in [{min}, {max}]"));
            None
        }
    }

    /// Refuses, as "not a field of `kind`", each field of a tagged object that is given (`given`
    /// holds every kind-specific field's name and whether it is present) but that `kind` does not
    /// take; errors under `at`, in the order of `given`.
    pub fn foreign_fields(&mut self, at: &str, given: &[(&str, bool)], takes: &[&str], kind: &str) {
        for (name, present) in given {
            if *present && !takes.contains(name) {
                self.push(format!("{at}/{name}"), format!("is not a field of {kind}"));
            }
        }
    }

    /// Refuses a text of more than `max` characters (an absent one is fine).
    pub fn at_most_chars(&mut self, pointer: &str, text: Option<&str>, max: usize) {
        if text.is_some_and(|t| t.chars().count() > max) {
            self.push(pointer, format!("must be at most {max} characters"));
        }
    }

    /// The value of a part validated on its own, or `None` with its errors (and hints) recorded here.
    pub fn absorb<T>(&mut self, result: Result<T, Invalid>) -> Option<T> {
        result.map_err(|Invalid(list)| self.0.extend(list)).ok()
    }

    /// A required field, or an error naming it.
    pub fn required<T: Copy>(&mut self, pointer: &str, value: Option<T>, what: &str) -> Option<T> {
        if value.is_none() {
            self.push(pointer, format!("is required {what}"));
        }
        value
    }

    /// How many errors were recorded.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether no error was recorded.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `Ok(value)` when no error was recorded (the value must then be present); else every error,
    /// then every hint.
    pub fn finish<T>(self, value: Option<T>) -> Result<T, Invalid> {
        match value {
            Some(v) if self.0.is_empty() => Ok(v),
            _ if self.0.is_empty() => {
                Err(Invalid(vec![FieldError { pointer: String::new(), message: "invalid document".into() }]))
            }
            _ => Err(Invalid(self.into_vec())),
        }
    }

    /// Every error recorded, then every hint.
    pub fn into_vec(self) -> Vec<FieldError> {
        let Errors(mut errors, hints) = self;
        errors.extend(hints);
        errors
    }
}

pub use complete::from_value;

/// A document whose validation can run on the parts of it that deserialise when the whole does not.
pub trait Document: DeserializeOwned + utoipa::ToSchema {
    /// Records the value errors of the fields of `value` that deserialise on their own.
    fn salvage(value: &serde_json::Value, errors: &mut Errors);
}

/// Deserialises a document as [`from_value`] does and, when that fails, adds the value errors of
/// the fields that do deserialise ([`Document::salvage`]): every field error at once, a structural
/// error first. A value error at or under a field already reported adds nothing.
pub fn document_from_value<T: Document>(value: serde_json::Value) -> Result<T, Invalid> {
    let salvaged = |value: &serde_json::Value| {
        let mut errors = Errors::default();
        T::salvage(value, &mut errors);
        errors.into_vec()
    };
    match complete::from_ref::<T>(&value) {
        Ok(doc) => Ok(doc),
        Err(Invalid(mut list)) => {
            for e in salvaged(&value) {
                let covered =
                    list.iter().any(|f| e.pointer == f.pointer || e.pointer.starts_with(&format!("{}/", f.pointer)));
                if !covered {
                    list.push(e);
                }
            }
            Err(Invalid(list))
        }
    }
}

/// Parses a JSON document strictly as [`parse`] does, with every value error of the parts that
/// deserialise ([`document_from_value`]).
pub fn parse_document<T: Document>(text: &[u8]) -> Result<T, Invalid> {
    document_from_value(parse_value(text)?)
}

/// Parses a JSON document strictly: a syntax error or a key named twice at its pointer, else every
/// required field left out and the first type or unknown-field error ([`from_value`]).
pub fn parse<T: DeserializeOwned + utoipa::ToSchema>(text: &[u8]) -> Result<T, Invalid> {
    from_value(parse_value(text)?)
}

/// Why a text is not a JSON document.
#[derive(Debug, Clone, PartialEq)]
pub enum JsonError {
    /// It is not JSON (a syntax error, trailing characters): the API answers 400.
    Syntax(FieldError),
    /// It is JSON that names a key twice in one object: an invalid field (422).
    Duplicate(FieldError),
}

impl From<JsonError> for Invalid {
    fn from(e: JsonError) -> Self {
        match e {
            JsonError::Syntax(f) | JsonError::Duplicate(f) => Invalid(vec![f]),
        }
    }
}

/// Parses a JSON document into a value strictly: a syntax error or an object that names a key
/// twice is reported at its pointer. (`serde_json::Value` keeps the last of two equal keys, so a
/// document could say `"radius": 0.01, "radius": -1` and mean the second silently.)
pub fn parse_value(text: &[u8]) -> Result<serde_json::Value, Invalid> {
    parse_json(text).map_err(Invalid::from)
}

/// As [`parse_value`], telling a text that is not JSON from JSON that names a key twice.
pub fn parse_json(text: &[u8]) -> Result<serde_json::Value, JsonError> {
    let duplicate = std::cell::RefCell::new(None);
    let mut track = serde_path_to_error::Track::new();
    let mut de = serde_json::Deserializer::from_slice(text);
    let seed = Strict { at: String::new(), duplicate: &duplicate };
    let value =
        serde::de::DeserializeSeed::deserialize(seed, serde_path_to_error::Deserializer::new(&mut de, &mut track))
            .map_err(|e| match duplicate.borrow_mut().take() {
                // A duplicate key is where it is; a syntax error where the tracker stopped.
                Some(pointer) => JsonError::Duplicate(FieldError { pointer, message: describe(&e) }),
                None => JsonError::Syntax(FieldError { pointer: pointer_of(&track.path()), message: describe(&e) }),
            })?;
    de.end().map_err(|e| JsonError::Syntax(FieldError { pointer: String::new(), message: describe(&e) }))?;
    Ok(value)
}

/// A JSON value that refuses duplicate keys, recording the pointer of the first one in `duplicate`.
struct Strict<'a> {
    at: String,
    duplicate: &'a std::cell::RefCell<Option<String>>,
}

impl<'de> serde::de::DeserializeSeed<'de> for Strict<'_> {
    type Value = serde_json::Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Strict<'_> {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(v.into())
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let at = format!("{}/{}", self.at, items.len());
            match seq.next_element_seed(Strict { at, duplicate: self.duplicate })? {
                Some(v) => items.push(v),
                None => return Ok(serde_json::Value::Array(items)),
            }
        }
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let at = format!("{}/{}", self.at, key.replace('~', "~0").replace('/', "~1"));
            if out.contains_key(&key) {
                *self.duplicate.borrow_mut() = Some(at);
                return Err(serde::de::Error::custom(format!("the key {key:?} appears more than once")));
            }
            let value = map.next_value_seed(Strict { at, duplicate: self.duplicate })?;
            out.insert(key, value);
        }
        Ok(serde_json::Value::Object(out))
    }
}

/// serde's messages without the position suffix, which refers to the raw text rather than the field.
fn describe(e: &serde_json::Error) -> String {
    let text = e.to_string();
    match text.rfind(" at line ") {
        Some(i) if e.line() > 0 => format!("{} (line {}, column {})", &text[..i], e.line(), e.column()),
        _ => text,
    }
}

/// The RFC 6901 pointer of a serde path (`object.vertices[3]` -> `/object/vertices/3`).
pub fn pointer_of(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                out.push('/');
                out.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}

#[cfg(test)]
mod fuzz;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_named_twice_is_refused_at_its_pointer() {
        // Regression: `{"radius": 0.01, "radius": -1}` meant the last one silently.
        let e = parse_value(br#"{"object": {"shape": "disc", "radius": 0.01, "radius": -1}}"#).unwrap_err();
        assert_eq!(e.0[0].pointer, "/object/radius");
        assert!(e.0[0].message.contains("more than once"), "{e}");
        let e = parse_value(br#"{"a": [{"b": 1}, {"b": 2, "b": 3}]}"#).unwrap_err();
        assert_eq!(e.0[0].pointer, "/a/1/b");
        let v = parse_value(br#"{"a": [1, -2, 0.5, "x", null, true], "b": {"c": {}}}"#).unwrap();
        assert_eq!(v, serde_json::json!({"a": [1, -2, 0.5, "x", null, true], "b": {"c": {}}}));
        assert_eq!(parse_value(br#"{"a": [1, tru]}"#).unwrap_err().0[0].pointer, "/a/1");
        assert!(parse_value(b"{} x").is_err(), "trailing characters");
    }
}
