//! Responses: JSON with plain decimals (docs/formats/README.md), CSV and images.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// A JSON response whose numbers are plain decimals.
#[derive(Debug)]
pub struct Json<T>(pub T);

impl<T: Serialize> IntoResponse for Json<T> {
    fn into_response(self) -> Response {
        ([(header::CONTENT_TYPE, HeaderValue::from_static("application/json"))], crate::spec::json::to_vec(&self.0))
            .into_response()
    }
}

/// Stored text above this many bytes is parsed and encoded again off the async runtime (about a
/// millisecond of work).
pub const LARGE_BODY: usize = 256 * 1024;

/// A JSON response encoded beforehand, where encoding cannot hold up the async runtime: large
/// documents (a trajectory of 10,000 samples, a region of millions of cells) are encoded on the
/// compute pool with the result they carry, or on a blocking thread ([`Encoded::off_runtime`]).
#[derive(Debug)]
pub struct Encoded(Vec<u8>);

impl Encoded {
    /// Encodes `value` here (call it off the runtime: in a computation).
    pub fn of<T: Serialize>(value: &T) -> Self {
        Encoded(crate::spec::json::to_vec(value))
    }

    /// Builds the document with `make` and encodes it: on a blocking thread when the stored text it
    /// is made from is `stored_bytes` long or more than [`LARGE_BODY`] (parsing stored JSON and writing
    /// it again then stays off the threads that serve requests), here otherwise (a handoff to a
    /// blocking thread costs more than encoding a few kilobytes).
    pub async fn off_runtime<T: Serialize>(
        stored_bytes: usize,
        make: impl FnOnce() -> T + Send + 'static,
    ) -> Result<Self, super::error::ApiError> {
        if stored_bytes <= LARGE_BODY {
            return Ok(Encoded::of(&make()));
        }
        tokio::task::spawn_blocking(move || Encoded::of(&make()))
            .await
            .map_err(|e| super::error::ApiError::Internal(anyhow::anyhow!("encoding a response failed: {e}")))
    }
}

impl IntoResponse for Encoded {
    fn into_response(self) -> Response {
        ([(header::CONTENT_TYPE, HeaderValue::from_static("application/json"))], self.0).into_response()
    }
}

/// A JSON response with a status and a `Location` header (created or accepted resources).
#[derive(Debug)]
pub struct Created<T> {
    /// 201 or 202.
    pub status: StatusCode,
    /// The new resource's URL path.
    pub location: String,
    /// The body.
    pub body: T,
}

impl<T: Serialize> IntoResponse for Created<T> {
    fn into_response(self) -> Response {
        let location = HeaderValue::from_str(&self.location).unwrap_or_else(|_| HeaderValue::from_static("/"));
        (
            self.status,
            [(header::CONTENT_TYPE, HeaderValue::from_static("application/json")), (header::LOCATION, location)],
            crate::spec::json::to_vec(&self.body),
        )
            .into_response()
    }
}

/// A CSV download.
#[derive(Debug)]
pub struct Csv {
    /// The suggested file name.
    pub filename: String,
    /// The text.
    pub text: String,
}

impl IntoResponse for Csv {
    fn into_response(self) -> Response {
        let disposition = HeaderValue::from_str(&format!("attachment; filename=\"{}\"", self.filename))
            .unwrap_or_else(|_| HeaderValue::from_static("attachment"));
        (
            [
                (header::CONTENT_TYPE, HeaderValue::from_static("text/csv; charset=utf-8")),
                (header::CONTENT_DISPOSITION, disposition),
            ],
            self.text,
        )
            .into_response()
    }
}

/// A text cell of a CSV download that a spreadsheet will not run: text that starts with `=`, `+`,
/// `-`, `@`, a tab or a carriage return (a formula, to Excel or LibreOffice) is prefixed with `'`,
/// unless it is a plain number (`-0.5` stays a number). Apply it to text a client wrote (labels,
/// notes), never to the numbers the service formats itself.
pub fn csv_text(text: &str) -> String {
    let formula = text.starts_with(['=', '+', '-', '@', '\t', '\r']);
    if formula && text.parse::<f64>().is_err() { format!("'{text}") } else { text.to_string() }
}

/// An image (SVG or PNG).
#[derive(Debug)]
pub struct Image {
    /// Its media type.
    pub content_type: &'static str,
    /// Its bytes.
    pub bytes: Vec<u8>,
}

impl IntoResponse for Image {
    fn into_response(self) -> Response {
        ([(header::CONTENT_TYPE, HeaderValue::from_static(self.content_type))], self.bytes).into_response()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_text_cells_that_a_spreadsheet_would_run_are_neutralised() {
        // A fingertip label `=HYPERLINK(..)` reached the spreadsheet as a formula.
        for formula in ["=1+2", "+cmd", "-2+3", "@SUM(A1)", "\t=1", "\r=1", "=HYPERLINK(\"http://x\")"] {
            assert_eq!(csv_text(formula), format!("'{formula}"));
        }
        for plain in ["normal", "-0.5", "+3", "", "a=b", "slipped -- twice"] {
            assert_eq!(csv_text(plain), plain);
        }
    }
}
