//! Bench verifications.

use super::{Db, DbError, Page};
use sqlx::Row;

/// A stored verification.
#[derive(Debug, Clone, PartialEq)]
pub struct VerificationRow {
    /// Its id.
    pub id: String,
    /// The region job it checks.
    pub region_id: String,
    /// A name for people.
    pub name: String,
    /// The outcomes with their simulated counterparts (JSON).
    pub outcomes: String,
    /// The agreement (JSON).
    pub agreement: String,
    /// When it was uploaded.
    pub created_at: String,
}

fn from_row(r: &sqlx::any::AnyRow) -> VerificationRow {
    VerificationRow {
        id: r.get("id"),
        region_id: r.get("region_id"),
        name: r.get("name"),
        outcomes: r.get("outcomes"),
        agreement: r.get("agreement"),
        created_at: r.get("created_at"),
    }
}

/// Stores a verification.
pub async fn insert(db: &Db, v: &VerificationRow) -> Result<(), DbError> {
    sqlx::query(
        "INSERT INTO verifications (id, region_id, name, outcomes, agreement, created_at) VALUES ($1, $2, $3, $4, $5, $6)",
    )
    .bind(&v.id)
    .bind(&v.region_id)
    .bind(&v.name)
    .bind(&v.outcomes)
    .bind(&v.agreement)
    .bind(&v.created_at)
    .execute(db.pool())
    .await?;
    Ok(())
}

/// Deletes a verification; returns whether it existed. Calibrations fitted to it keep their copy of
/// its outcomes.
pub async fn delete(db: &Db, id: &str) -> Result<bool, DbError> {
    let r = sqlx::query("DELETE FROM verifications WHERE id = $1").bind(id).execute(db.pool()).await?;
    Ok(r.rows_affected() > 0)
}

/// One verification.
pub async fn get(db: &Db, id: &str) -> Result<Option<VerificationRow>, DbError> {
    let row =
        sqlx::query("SELECT id, region_id, name, outcomes, agreement, created_at FROM verifications WHERE id = $1")
            .bind(id)
            .fetch_optional(db.pool())
            .await?;
    Ok(row.as_ref().map(from_row))
}

/// Verifications, of one region if given, newest first, and how many match.
pub async fn list(db: &Db, region_id: Option<&str>, page: Page) -> Result<(Vec<VerificationRow>, i64), DbError> {
    let region = region_id.unwrap_or("%");
    let rows = sqlx::query(
        "SELECT id, region_id, name, outcomes, agreement, created_at FROM verifications WHERE region_id LIKE $1 \
         ORDER BY created_at DESC, id LIMIT $2 OFFSET $3",
    )
    .bind(region)
    .bind(page.limit)
    .bind(page.offset)
    .fetch_all(db.pool())
    .await?;
    let total: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM verifications WHERE region_id LIKE $1")
        .bind(region)
        .fetch_one(db.pool())
        .await?;
    Ok((rows.iter().map(from_row).collect(), total))
}
