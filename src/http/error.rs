//! The one error shape of the API: `application/problem+json` (RFC 9457) with `status`, `title`,
//! `detail` and, for invalid input, `errors` — one `{pointer, message}` per offending field.

use crate::spec::{FieldError, Invalid};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// A problem document (docs/formats/errors.md).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Problem {
    /// A URI naming the problem type (`about:blank`: the title says it all).
    #[serde(rename = "type")]
    pub kind: String,
    /// A short summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong in this request.
    pub detail: String,
    /// The invalid fields, each named by its JSON pointer.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldErrorDoc>,
}

/// One invalid field.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FieldErrorDoc {
    /// RFC 6901 JSON pointer to the field (`""` for the whole document).
    pub pointer: String,
    /// What is wrong with it.
    pub message: String,
}

/// Why a request failed.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// The body or query is invalid (422), with every problem found.
    #[error("the request is invalid")]
    Invalid(Vec<FieldError>),
    /// The body is not JSON of the expected media type (415).
    #[error("{0}")]
    UnsupportedMediaType(String),
    /// Nothing exists at this path (404).
    #[error("{0}")]
    NotFound(String),
    /// The request conflicts with the resource's state (409).
    #[error("{0}")]
    Conflict(String),
    /// The request cannot be served as asked (400).
    #[error("{0}")]
    BadRequest(String),
    /// The service cannot take the request now (503).
    #[error("{0}")]
    Unavailable(String),
    /// No valid API token was sent (401).
    #[error("{0}")]
    Unauthorized(String),
    /// The token may not do this (403).
    #[error("{0}")]
    Forbidden(String),
    /// The body is larger than the configured limit (413).
    #[error("{0}")]
    PayloadTooLarge(String),
    /// The client sent too many requests; it may retry after this many seconds (429).
    #[error("too many requests: retry after {0} s")]
    TooManyRequests(u64),
    /// The request took longer than the configured limit (408).
    #[error("{0}")]
    Timeout(String),

    /// A failure inside the service (500): logged, and reported without detail.
    #[error(transparent)]
    Internal(#[from] anyhow::Error),
}

impl From<sqlx::Error> for ApiError {
    fn from(e: sqlx::Error) -> Self {
        ApiError::Internal(anyhow::Error::new(e).context("database"))
    }
}

// The service's own data that does not read back (a stored document, an export being written) is
// an internal error: input from a request never takes these paths (it goes through `spec`, whose
// errors are `Invalid`).
impl From<serde_json::Error> for ApiError {
    fn from(e: serde_json::Error) -> Self {
        ApiError::Internal(anyhow::Error::new(e).context("a stored document"))
    }
}

impl From<csv::Error> for ApiError {
    fn from(e: csv::Error) -> Self {
        ApiError::Internal(anyhow::Error::new(e).context("writing CSV"))
    }
}

impl From<std::string::FromUtf8Error> for ApiError {
    fn from(e: std::string::FromUtf8Error) -> Self {
        ApiError::Internal(anyhow::Error::new(e).context("text that is not UTF-8"))
    }
}

impl From<crate::plot::PlotError> for ApiError {
    fn from(e: crate::plot::PlotError) -> Self {
        ApiError::Internal(anyhow::Error::new(e).context("drawing a figure"))
    }
}

impl From<crate::spec::JsonError> for ApiError {
    fn from(e: crate::spec::JsonError) -> Self {
        match e {
            crate::spec::JsonError::Syntax(f) => {
                let at = if f.pointer.is_empty() { String::new() } else { format!(" at {}", f.pointer) };
                ApiError::BadRequest(format!("the body is not valid JSON{at}: {}", f.message))
            }
            duplicate => ApiError::Invalid(Invalid::from(duplicate).0),
        }
    }
}

impl From<crate::app::AppError> for ApiError {
    fn from(e: crate::app::AppError) -> Self {
        use crate::app::AppError;
        match e {
            AppError::Invalid(errors) => ApiError::Invalid(errors),
            AppError::Conflict(message) => ApiError::Conflict(message),
            AppError::NotFound(message) => ApiError::NotFound(message),
            AppError::Internal(e) => ApiError::Internal(e),
        }
    }
}

impl From<Invalid> for ApiError {
    fn from(e: Invalid) -> Self {
        ApiError::Invalid(e.0)
    }
}

impl ApiError {
    /// A 404 for a missing resource of a kind.
    pub fn not_found(what: &str, id: &str) -> Self {
        ApiError::NotFound(format!("no {what} with id {}", echo(id)))
    }

    /// A 422 for one field.
    pub fn field(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError::Invalid(vec![FieldError { pointer: pointer.into(), message: message.into() }])
    }

    /// The status code.
    pub fn status_code(&self) -> StatusCode {
        match self {
            ApiError::Invalid(_) => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::Conflict(_) => StatusCode::CONFLICT,
            ApiError::BadRequest(_) => StatusCode::BAD_REQUEST,
            ApiError::Unavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::PayloadTooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::TooManyRequests(_) => StatusCode::TOO_MANY_REQUESTS,
            ApiError::Timeout(_) => StatusCode::REQUEST_TIMEOUT,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The problem document.
    pub fn problem(&self) -> Problem {
        let status = self.status_code();
        let (detail, errors) = match self {
            ApiError::Invalid(errors) => (
                errors
                    .iter()
                    .map(|e| format!("{}: {}", if e.pointer.is_empty() { "document" } else { &e.pointer }, e.message))
                    .collect::<Vec<_>>()
                    .join("; "),
                errors
                    .iter()
                    .map(|e| FieldErrorDoc { pointer: e.pointer.clone(), message: e.message.clone() })
                    .collect(),
            ),
            ApiError::Internal(_) => ("an internal error occurred; it has been logged".to_string(), Vec::new()),
            other => (other.to_string(), Vec::new()),
        };
        Problem {
            kind: "about:blank".into(),
            title: status.canonical_reason().unwrap_or("Error").to_string(),
            status: status.as_u16(),
            detail,
            errors,
        }
    }
}

/// Longest piece of a client's text echoed in an error (an id, a path): enough to recognise it.
const MAX_ECHO: usize = 64;

/// `text` as an error may quote it: cut to `MAX_ECHO` (64) characters, with `…` when it was longer.
pub fn echo(text: &str) -> String {
    match text.char_indices().nth(MAX_ECHO) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

/// Gives a bare error response (a status without a body: axum's 405, a layer's rejection) the
/// problem+json body every other error has, keeping its headers (`Allow`, `Retry-After`).
pub async fn bare_errors_as_problems(request: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) || response.headers().contains_key(header::CONTENT_TYPE)
    {
        return response;
    }
    let (mut parts, _) = response.into_parts();
    let detail = match status {
        StatusCode::METHOD_NOT_ALLOWED => match parts.headers.get(header::ALLOW).and_then(|v| v.to_str().ok()) {
            Some(allow) => format!("this path answers {allow}"),
            None => "this path does not answer this method".to_string(),
        },
        other => other.canonical_reason().unwrap_or("error").to_lowercase(),
    };
    let problem = problem_response(status, &detail);
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/problem+json"));
    Response::from_parts(parts, problem.into_body())
}

/// Longest request target (path and query) answered with more than a 414, in bytes. Longer ones
/// (up to the 64 KiB hyper itself reads) get a problem+json 414 here.
pub const MAX_URI_BYTES: usize = 8 * 1024;

/// Answers a request target longer than [`MAX_URI_BYTES`] with a problem+json 414.
pub async fn uri_length(request: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let length = request.uri().path_and_query().map_or(0, |p| p.as_str().len());
    if length > MAX_URI_BYTES {
        return problem_response(
            StatusCode::URI_TOO_LONG,
            &format!("the request target is {length} bytes long; at most {MAX_URI_BYTES} are accepted"),
        );
    }
    next.run(request).await
}

/// A problem document response with an arbitrary status (for layers outside the handlers).
pub fn problem_response(status: StatusCode, detail: &str) -> Response {
    let p = Problem {
        kind: "about:blank".into(),
        title: status.canonical_reason().unwrap_or("Error").to_string(),
        status: status.as_u16(),
        detail: detail.to_string(),
        errors: Vec::new(),
    };
    (
        status,
        [(header::CONTENT_TYPE, HeaderValue::from_static("application/problem+json"))],
        crate::spec::json::to_vec(&p),
    )
        .into_response()
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal(e) = &self {
            tracing::error!(error = %format!("{e:#}"), "internal error");
        }
        let status = self.status_code();
        let body = crate::spec::json::to_vec(&self.problem());
        let mut response =
            (status, [(header::CONTENT_TYPE, HeaderValue::from_static("application/problem+json"))], body)
                .into_response();
        match &self {
            ApiError::TooManyRequests(seconds) => {
                response.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from(*seconds));
            }
            ApiError::Unauthorized(_) => {
                response.headers_mut().insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            }
            _ => {}
        }
        response
    }
}

/// The problem responses many operations share, each with the status and description it documents,
/// named for their `responses(...)`: `problems::NoSuchJob` there stands for `(status = 404,
/// description = "No such job", body = Problem, content_type = "application/problem+json")`, and
/// the OpenAPI document is the same.
pub mod problems {
    use super::Problem;
    use utoipa::IntoResponses;

    macro_rules! problem_responses {
        ($($name:ident: $status:tt, $description:tt;)+) => {
            $(
                #[doc = $description]
                #[derive(Debug, IntoResponses)]
                #[response(status = $status, description = $description, content_type = "application/problem+json")]
                pub struct $name(#[allow(dead_code)] Problem);
            )+
        };
    }

    problem_responses! {
        BadHeader: 400, "Bad header";
        NoSuchJob: 404, "No such job";
        NoSuchVerification: 404, "No such verification";
        NoSuchItem: 404, "No such item";
        IdempotencyConflict: 409, "The Idempotency-Key was used with a different request";
        NotComputedYet: 409, "Not computed yet";
        NoFeasibleYet: 409, "No feasible strategy yet";
        StillActive: 409, "Still queued or running";
        NotJson: 415, "Not JSON";
        InvalidQuery: 422, "Invalid query";
        InvalidOutcomes: 422, "Invalid outcomes";
    }
}
