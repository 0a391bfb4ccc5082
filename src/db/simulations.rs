//! Records of synchronous simulations.

use super::{Arg, Db, DbError, List, Page};

/// A stored simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationRecord {
    /// Its id.
    pub id: String,
    /// The Scenario document.
    pub spec: String,
    /// The SimulationResult document.
    pub result: String,
    /// The outcome name.
    pub outcome: String,
    /// When it ran.
    pub created_at: String,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for SimulationRecord {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(SimulationRecord {
            id: r.try_get("id")?,
            spec: r.try_get("spec")?,
            result: r.try_get("result")?,
            outcome: r.try_get("outcome")?,
            created_at: r.try_get("created_at")?,
        })
    }
}

const COLUMNS: &str = "id, spec, result, outcome, created_at";

/// Stores a simulation.
pub async fn insert(db: &Db, s: &SimulationRecord) -> Result<(), DbError> {
    sqlx::query("INSERT INTO simulations (id, spec, result, outcome, created_at) VALUES ($1, $2, $3, $4, $5)")
        .bind(&s.id)
        .bind(&s.spec)
        .bind(&s.result)
        .bind(&s.outcome)
        .bind(&s.created_at)
        .execute(db.pool())
        .await?;
    Ok(())
}

/// One simulation.
pub async fn get(db: &Db, id: &str) -> Result<Option<SimulationRecord>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM simulations WHERE id = $1")))
        .bind(id)
        .fetch_optional(db.pool())
        .await
}

/// Simulations with the given outcome (if any), newest first, and how many match.
pub async fn list(db: &Db, outcome: Option<&str>, page: Page) -> Result<(Vec<SimulationRecord>, i64), DbError> {
    let list =
        List { columns: COLUMNS, table: "simulations", filter: "outcome LIKE $1".into(), order: "created_at DESC, id" };
    list.page(db, &[Arg::Text(outcome.unwrap_or("%"))], page).await
}
