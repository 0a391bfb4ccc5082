//! R_g grids: outcome letters, deflate-compressed when large.

use super::{Db, DbError, Tx, now};
use flate2::Compression;
use flate2::read::DeflateDecoder;
use flate2::write::DeflateEncoder;
use sqlx::Row;
use std::io::{Read, Write};

/// Grids with more cells than this are stored compressed.
pub const COMPRESS_ABOVE: usize = 4096;

/// A stored grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRow {
    /// Its id.
    pub id: String,
    /// The job it belongs to.
    pub job_id: String,
    /// The strategy of a search's tie-breaking region, or −1 for a region job's grid.
    pub strategy: i64,
    /// The lattice (JSON).
    pub lattice: String,
    /// One outcome letter per lattice point (decoded).
    pub cells: String,
    /// Permissible points.
    pub permissible: i64,
    /// Their area or volume.
    pub measure: f64,
    /// Simulations it took.
    pub simulations: i64,
}

fn encode(cells: &str) -> (&'static str, Vec<u8>) {
    if cells.len() <= COMPRESS_ABOVE {
        return ("letters", cells.as_bytes().to_vec());
    }
    let mut e = DeflateEncoder::new(Vec::new(), Compression::default());
    e.write_all(cells.as_bytes()).expect("writing to memory cannot fail");
    ("deflate", e.finish().expect("writing to memory cannot fail"))
}

fn decode(encoding: &str, bytes: &[u8]) -> String {
    match encoding {
        "deflate" => {
            let mut s = String::new();
            // Grids are written by `encode` only; a corrupt one reads as empty rather than panicking.
            let _ = DeflateDecoder::new(bytes).read_to_string(&mut s);
            s
        }
        _ => String::from_utf8_lossy(bytes).into_owned(),
    }
}

/// Stores a grid once per (job, strategy), inside the transaction that stores its unit's result.
pub async fn insert(tx: &mut Tx, g: &GridRow) -> Result<bool, DbError> {
    insert_with_role(tx, g, "robustness").await
}

/// Stores the R_g of a finished search's optimum, computed for a request, so that later requests
/// read it (role `optimum`: never replayed into the search as a tie-breaking measure). A grid
/// already stored for that strategy stays.
pub async fn insert_optimum(db: &Db, g: &GridRow) -> Result<bool, DbError> {
    let mut conn = db.pool().acquire().await?;
    insert_with_role(&mut conn, g, "optimum").await
}

/// Stores a search's optimum R_g computed by its job's last unit, inside the unit's transaction.
pub async fn insert_optimum_in(tx: &mut Tx, g: &GridRow) -> Result<bool, DbError> {
    insert_with_role(tx, g, "optimum").await
}

/// The strategies of a job that have a grid (a tie-break's or the optimum's).
pub async fn strategies(tx: &mut Tx, job_id: &str) -> Result<Vec<i64>, DbError> {
    sqlx::query_scalar("SELECT strategy FROM grids WHERE job_id = $1 AND strategy >= 0")
        .bind(job_id)
        .fetch_all(&mut **tx)
        .await
}

async fn insert_with_role(conn: &mut sqlx::AnyConnection, g: &GridRow, role: &str) -> Result<bool, DbError> {
    let (encoding, bytes) = encode(&g.cells);
    let r = sqlx::query(
        "INSERT INTO grids (id, job_id, strategy, lattice, encoding, cells, permissible, measure, simulations, created_at, role) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) ON CONFLICT DO NOTHING",
    )
    .bind(&g.id)
    .bind(&g.job_id)
    .bind(g.strategy)
    .bind(&g.lattice)
    .bind(encoding)
    .bind(bytes)
    .bind(g.permissible)
    .bind(g.measure)
    .bind(g.simulations)
    .bind(now())
    .bind(role)
    .execute(conn)
    .await?;
    Ok(r.rows_affected() > 0)
}

const COLUMNS: &str = "id, job_id, strategy, lattice, encoding, cells, permissible, measure, simulations";

/// The robustness measures of a search's tied strategies: `(strategy, measure, simulations)`.
pub async fn measures(tx: &mut Tx, job_id: &str) -> Result<Vec<(i64, f64, i64)>, DbError> {
    sqlx::query_as(
        "SELECT strategy, measure, simulations FROM grids WHERE job_id = $1 AND strategy >= 0 AND role = 'robustness' \
         ORDER BY strategy",
    )
    .bind(job_id)
    .fetch_all(&mut **tx)
    .await
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for GridRow {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        let encoding: String = r.try_get("encoding")?;
        let bytes: Vec<u8> = r.try_get("cells")?;
        Ok(GridRow {
            id: r.try_get("id")?,
            job_id: r.try_get("job_id")?,
            strategy: r.try_get("strategy")?,
            lattice: r.try_get("lattice")?,
            cells: decode(&encoding, &bytes),
            permissible: r.try_get("permissible")?,
            measure: r.try_get("measure")?,
            simulations: r.try_get("simulations")?,
        })
    }
}

/// The grid of a job and strategy (−1 for a region job's own).
pub async fn get(db: &Db, job_id: &str, strategy: i64) -> Result<Option<GridRow>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!("SELECT {COLUMNS} FROM grids WHERE job_id = $1 AND strategy = $2")))
        .bind(job_id)
        .bind(strategy)
        .fetch_optional(db.pool())
        .await
}

/// Every grid a job made itself (a region's own, a search's tie-breaking R_g), without the stored
/// answers of requests.
pub async fn for_job(db: &Db, job_id: &str) -> Result<Vec<GridRow>, DbError> {
    sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {COLUMNS} FROM grids WHERE job_id = $1 AND role = 'robustness' ORDER BY strategy"
    )))
    .bind(job_id)
    .fetch_all(db.pool())
    .await
}

#[cfg(test)]
mod tests {
    #[test]
    fn large_grids_round_trip_through_deflate_and_shrink() {
        let cells: String = (0..20_000).map(|i| if i % 97 < 40 { 'G' } else { 'E' }).collect();
        let (encoding, bytes) = super::encode(&cells);
        assert_eq!(encoding, "deflate");
        assert!(bytes.len() * 10 < cells.len());
        assert_eq!(super::decode(encoding, &bytes), cells);
    }
}
