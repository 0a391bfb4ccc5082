//! The JSON documents of `../shared/CONTRACT.md` and their validation into the simulator's types.
//!
//! Every document is parsed strictly (unknown fields are errors) and then validated field by field;
//! each problem is reported with the RFC 6901 JSON pointer of the offending field, so that the command
//! line and the HTTP API can name it (`/object/radius: must be a finite number > 0`).

mod bench;
pub mod geometry;
mod region;
mod scenario;
mod search;
mod simulation;

pub use bench::*;
pub use region::*;
pub use scenario::*;
pub use search::*;
pub use simulation::*;

use serde::de::DeserializeOwned;
use std::fmt;

/// One invalid field: where it is and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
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

/// Collects field errors under a pointer prefix while a document is validated.
#[derive(Debug, Default)]
pub struct Errors(Vec<FieldError>);

impl Errors {
    /// Records that the field at `pointer` is invalid.
    pub fn push(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.0.push(FieldError { pointer: pointer.into(), message: message.into() });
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

    /// `Ok(value)` when no error was recorded (the value must then be present).
    pub fn finish<T>(self, value: Option<T>) -> Result<T, Invalid> {
        match value {
            Some(v) if self.0.is_empty() => Ok(v),
            _ if self.0.is_empty() => {
                Err(Invalid(vec![FieldError { pointer: String::new(), message: "invalid document".into() }]))
            }
            _ => Err(Invalid(self.0)),
        }
    }

    /// Moves every error into `other`.
    pub fn into_vec(self) -> Vec<FieldError> {
        self.0
    }
}

/// Parses a JSON document strictly, reporting a syntax, type or unknown-field error at its pointer.
pub fn parse<T: DeserializeOwned>(text: &[u8]) -> Result<T, Invalid> {
    let mut de = serde_json::Deserializer::from_slice(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let pointer = pointer_of(e.path());
        Invalid(vec![FieldError { pointer, message: describe(e.inner()) }])
    })?;
    // Trailing characters after the document are an error too.
    de.end().map_err(|e| Invalid(vec![FieldError { pointer: String::new(), message: describe(&e) }]))?;
    Ok(value)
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
