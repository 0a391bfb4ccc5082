//! Why a use case refused or failed, in the service's terms; the HTTP layer maps each to a status.

use crate::spec::{FieldError, Invalid};

/// Why a use case did not do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// The input is invalid, with every problem found (each at its JSON pointer).
    #[error("the input is invalid")]
    Invalid(Vec<FieldError>),
    /// The command conflicts with what is stored (an idempotency key reused for another request).
    #[error("{0}")]
    Conflict(String),
    /// Nothing is stored under the name given.
    #[error("{0}")]
    NotFound(String),
    /// A failure of the database or of a computation: not the caller's fault.
    #[error(transparent)]
    Internal(#[from] anyhow::Error),
}

impl AppError {
    /// One invalid field.
    pub fn field(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        AppError::Invalid(vec![FieldError { pointer: pointer.into(), message: message.into() }])
    }
}

impl From<Invalid> for AppError {
    fn from(e: Invalid) -> Self {
        AppError::Invalid(e.0)
    }
}

impl From<crate::db::DbError> for AppError {
    fn from(e: crate::db::DbError) -> Self {
        AppError::Internal(anyhow::Error::new(e).context("database"))
    }
}
