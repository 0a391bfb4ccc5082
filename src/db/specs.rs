//! Stored specifications (objects, hands, error regions, scenarios, strategy spaces).

use super::{Arg, Db, DbError, List, Page};

/// A stored specification.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredSpec {
    /// Its id.
    pub id: String,
    /// Its kind (`object`, `hand`, `error_region`, `scenario`, `space`).
    pub kind: String,
    /// Its name.
    pub name: String,
    /// The validated JSON document.
    pub spec: String,
    /// When it was stored (RFC 3339).
    pub created_at: String,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for StoredSpec {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(StoredSpec {
            id: r.try_get("id")?,
            kind: r.try_get("kind")?,
            name: r.try_get("name")?,
            spec: r.try_get("spec")?,
            created_at: r.try_get("created_at")?,
        })
    }
}

const COLUMNS: &str = "id, kind, name, spec, created_at";

/// Stores a specification.
pub async fn insert(db: &Db, s: &StoredSpec) -> Result<(), DbError> {
    sqlx::query("INSERT INTO specs (id, kind, name, spec, created_at) VALUES ($1, $2, $3, $4, $5)")
        .bind(&s.id)
        .bind(&s.kind)
        .bind(&s.name)
        .bind(&s.spec)
        .bind(&s.created_at)
        .execute(db.pool())
        .await?;
    Ok(())
}

/// The specification of `kind` with `id`.
pub async fn get(db: &Db, kind: &str, id: &str) -> Result<Option<StoredSpec>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM specs WHERE id = $1 AND kind = $2")))
        .bind(id)
        .bind(kind)
        .fetch_optional(db.pool())
        .await
}

/// Specifications of `kind` whose name contains `name` (if given), newest first, and how many match.
pub async fn list(db: &Db, kind: &str, name: Option<&str>, page: Page) -> Result<(Vec<StoredSpec>, i64), DbError> {
    let pattern = super::contains_pattern(name.unwrap_or(""));
    let list = List {
        columns: COLUMNS,
        table: "specs",
        filter: format!("kind = $1 AND {}", db.backend().name_contains(2)),
        order: "created_at DESC, id",
    };
    list.page(db, &[Arg::Text(kind), Arg::Text(&pattern)], page).await
}

/// Deletes a specification; returns whether it existed.
pub async fn delete(db: &Db, kind: &str, id: &str) -> Result<bool, DbError> {
    let r = sqlx::query("DELETE FROM specs WHERE id = $1 AND kind = $2").bind(id).bind(kind).execute(db.pool()).await?;
    Ok(r.rows_affected() > 0)
}
