//! Bench verifications.

use super::{Arg, Db, DbError, List, Page, Tx};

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

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for VerificationRow {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(VerificationRow {
            id: r.try_get("id")?,
            region_id: r.try_get("region_id")?,
            name: r.try_get("name")?,
            outcomes: r.try_get("outcomes")?,
            agreement: r.try_get("agreement")?,
            created_at: r.try_get("created_at")?,
        })
    }
}

const COLUMNS: &str = "id, region_id, name, outcomes, agreement, created_at";

/// Stores a verification, under the lock of its region's job row: a delete of the region takes the
/// same lock (`crate::jobs::lifecycle::delete`), so one of the two goes first and the other sees it (the
/// delete refuses, or this stores nothing). Returns whether it was stored (`false`: the region job
/// is gone).
pub async fn insert(db: &Db, v: &VerificationRow) -> Result<bool, DbError> {
    let mut tx = db.begin().await?;
    if super::jobs::lock(&mut tx, db.backend(), &v.region_id).await?.is_none() {
        tx.rollback().await?;
        return Ok(false);
    }
    sqlx::query(
        "INSERT INTO verifications (id, region_id, name, outcomes, agreement, created_at) VALUES ($1, $2, $3, $4, $5, $6)",
    )
    .bind(&v.id)
    .bind(&v.region_id)
    .bind(&v.name)
    .bind(&v.outcomes)
    .bind(&v.agreement)
    .bind(&v.created_at)
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok(true)
}

/// The ids of the verifications that compare with region job `region_id`, oldest first (inside
/// the transaction that holds the job's lock).
pub async fn of_region(tx: &mut Tx, region_id: &str) -> Result<Vec<String>, DbError> {
    sqlx::query_scalar("SELECT id FROM verifications WHERE region_id = $1 ORDER BY created_at, id")
        .bind(region_id)
        .fetch_all(&mut **tx)
        .await
}

/// Deletes a verification; returns whether it existed. Calibrations fitted to it keep their copy of
/// its outcomes.
pub async fn delete(db: &Db, id: &str) -> Result<bool, DbError> {
    let r = sqlx::query("DELETE FROM verifications WHERE id = $1").bind(id).execute(db.pool()).await?;
    Ok(r.rows_affected() > 0)
}

/// One verification.
pub async fn get(db: &Db, id: &str) -> Result<Option<VerificationRow>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM verifications WHERE id = $1")))
        .bind(id)
        .fetch_optional(db.pool())
        .await
}

/// Verifications, of one region if given, newest first, and how many match.
pub async fn list(db: &Db, region_id: Option<&str>, page: Page) -> Result<(Vec<VerificationRow>, i64), DbError> {
    let list = List {
        columns: COLUMNS,
        table: "verifications",
        filter: "region_id LIKE $1".into(),
        order: "created_at DESC, id",
    };
    list.page(db, &[Arg::Text(region_id.unwrap_or("%"))], page).await
}
