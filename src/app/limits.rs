//! The limits on what people name, each defined once. Text limits count characters (Unicode scalar
//! values), never bytes, so that a name in any script has the same room.

use super::AppError;

/// Most items one page of a list holds (`?limit=`).
pub const MAX_PAGE_LIMIT: i64 = 500;

/// Longest name of a job, a stored specification, a verification or an API token.
pub const MAX_NAME_CHARS: usize = 200;

/// Refuses a name longer than [`MAX_NAME_CHARS`], at `pointer`.
pub fn check_name(pointer: &str, name: &str) -> Result<(), AppError> {
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(AppError::field(pointer, format!("must be at most {MAX_NAME_CHARS} characters")));
    }
    Ok(())
}
