//! Records of synchronous simulations.

use super::{Db, DbError, Page};
use sqlx::Row;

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

fn from_row(r: &sqlx::any::AnyRow) -> SimulationRecord {
    SimulationRecord {
        id: r.get("id"),
        spec: r.get("spec"),
        result: r.get("result"),
        outcome: r.get("outcome"),
        created_at: r.get("created_at"),
    }
}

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
    let row = sqlx::query("SELECT id, spec, result, outcome, created_at FROM simulations WHERE id = $1")
        .bind(id)
        .fetch_optional(db.pool())
        .await?;
    Ok(row.as_ref().map(from_row))
}

/// Simulations with the given outcome (if any), newest first, and how many match.
pub async fn list(db: &Db, outcome: Option<&str>, page: Page) -> Result<(Vec<SimulationRecord>, i64), DbError> {
    let outcome = outcome.unwrap_or("%");
    let rows = sqlx::query(
        "SELECT id, spec, result, outcome, created_at FROM simulations WHERE outcome LIKE $1 \
         ORDER BY created_at DESC, id LIMIT $2 OFFSET $3",
    )
    .bind(outcome)
    .bind(page.limit)
    .bind(page.offset)
    .fetch_all(db.pool())
    .await?;
    let total: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM simulations WHERE outcome LIKE $1")
        .bind(outcome)
        .fetch_one(db.pool())
        .await?;
    Ok((rows.iter().map(from_row).collect(), total))
}
