//! Request extractors that report every failure in the API's one error shape.

use super::error::ApiError;
use crate::app::limits::MAX_PAGE_LIMIT as MAX_LIMIT;
use crate::spec::FieldError;
use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::header::CONTENT_TYPE;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

/// A JSON request body as a `serde_json::Value`, with syntax errors reported at their JSON pointer.
#[derive(Debug)]
pub struct JsonBody(pub serde_json::Value);

fn is_json(content_type: &str) -> bool {
    let essence = content_type.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    essence == "application/json" || (essence.starts_with("application/") && essence.ends_with("+json"))
}

impl<S: Send + Sync> FromRequest<S> for JsonBody {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let content_type = req.headers().get(CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("").to_string();
        if !is_json(&content_type) {
            return Err(ApiError::UnsupportedMediaType("the body must be application/json".into()));
        }
        let bytes = Bytes::from_request(req, state).await.map_err(body_error)?;
        let value = crate::spec::parse_json(&bytes)?;
        Ok(JsonBody(value))
    }
}

/// The raw body with its media type (for endpoints that take JSON or CSV).
#[derive(Debug)]
pub struct RawBody {
    /// The media type's essence (`application/json`, `text/csv`, …), lowercase.
    pub content_type: String,
    /// The bytes.
    pub bytes: Bytes,
}

impl<S: Send + Sync> FromRequest<S> for RawBody {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let content_type = req
            .headers()
            .get(CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        let bytes = Bytes::from_request(req, state).await.map_err(body_error)?;
        Ok(RawBody { content_type, bytes })
    }
}

impl RawBody {
    /// Whether the body is JSON.
    pub fn is_json(&self) -> bool {
        is_json(&self.content_type)
    }
}

fn body_error(e: axum::extract::rejection::BytesRejection) -> ApiError {
    let text = e.body_text();
    if e.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge(format!("the body is larger than the limit: {text}"))
    } else {
        ApiError::BadRequest(text)
    }
}

/// Deserialises a JSON value strictly, naming a failing field by its pointer.
pub fn from_value<T: DeserializeOwned + utoipa::ToSchema>(value: serde_json::Value) -> Result<T, ApiError> {
    Ok(crate::spec::from_value(value)?)
}

/// Deserialises a grasp document strictly with every field error at once: the structural ones and
/// the value errors of the parts that deserialise ([`crate::spec::document_from_value`]).
pub fn document_from_value<T: crate::spec::Document>(value: serde_json::Value) -> Result<T, ApiError> {
    Ok(crate::spec::document_from_value(value)?)
}

/// Query parameters, with each invalid parameter reported at `/name`.
#[derive(Debug)]
pub struct Query<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Query<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        parse_query(parts.uri.query().unwrap_or("")).map(Query)
    }
}

/// Parses a query string into `T`, reporting an invalid parameter at `/name`.
pub fn parse_query<T: DeserializeOwned>(query: &str) -> Result<T, ApiError> {
    let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(query.as_bytes()));
    serde_path_to_error::deserialize::<_, T>(de).map_err(|e| {
        let pointer = crate::spec::pointer_of(e.path());
        // "invalid digit found in string" says nothing about what the field takes.
        let message = match pointer.as_str() {
            "/limit" => format!("must be a whole number in [1, {MAX_LIMIT}]"),
            "/offset" => "must be a whole number >= 0".to_string(),
            _ => e.inner().to_string(),
        };
        ApiError::Invalid(vec![FieldError { pointer, message }])
    })
}

/// A resource id from the path; an id that is not a UUID names no resource (404).
#[derive(Debug, Clone)]
pub struct Id(pub String);

impl<S: Send + Sync> FromRequestParts<S> for Id {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Self::Rejection> {
        let axum::extract::Path(raw) = axum::extract::Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|e| ApiError::BadRequest(e.body_text()))?;
        resource_id(&raw).map(Id)
    }
}

/// A resource id from a path segment, in its canonical form; one that is not a UUID names no resource
/// (404).
pub fn resource_id(raw: &str) -> Result<String, ApiError> {
    match uuid::Uuid::parse_str(raw) {
        Ok(u) => Ok(u.hyphenated().to_string()),
        Err(_) => Err(ApiError::NotFound(format!("no resource with id {}", super::error::echo(raw)))),
    }
}
