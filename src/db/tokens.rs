//! API tokens: created, listed and revoked by `grasplab token`, checked by the service on every
//! request that needs one. Only a token's SHA-256 is stored.

use super::{Db, DbError, now};
use base64::Engine;
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

/// What every token starts with, so that leaked tokens are easy to find in logs and code.
pub const TOKEN_PREFIX: &str = "glt_";
/// Characters of the public lookup prefix that follows `glt_`.
const LOOKUP_LEN: usize = 8;
/// Random bytes of the secret part (256 bits).
const SECRET_BYTES: usize = 32;

/// What a token may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scope {
    /// Read only.
    Read,
    /// Read and write.
    Write,
}

super::stored_names!(Scope { Read => "read", Write => "write" });

/// A stored token (never its secret).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct TokenInfo {
    /// Its id.
    pub id: String,
    /// A name for people.
    pub name: String,
    /// The public lookup prefix (`glt_` and 8 characters).
    pub prefix: String,
    /// What it may do.
    pub scope: Scope,
    /// Created (RFC 3339).
    pub created_at: String,
    /// Last used, to within a minute.
    pub last_used_at: Option<String>,
    /// Revoked, if it was.
    pub revoked_at: Option<String>,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for TokenInfo {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(TokenInfo {
            id: r.try_get("id")?,
            name: r.try_get("name")?,
            prefix: r.try_get("prefix")?,
            scope: super::jobs::decode(r, "scope")?,
            created_at: r.try_get("created_at")?,
            last_used_at: r.try_get("last_used_at")?,
            revoked_at: r.try_get("revoked_at")?,
        })
    }
}

/// A newly created token: its secret is shown once and never stored.
#[derive(Debug, Clone)]
pub struct NewToken {
    /// The stored part.
    pub info: TokenInfo,
    /// The whole token, to send as `Authorization: Bearer …`.
    pub secret: String,
}

fn random(bytes: usize) -> Result<Vec<u8>, DbError> {
    let mut buf = vec![0u8; bytes];
    getrandom::fill(&mut buf).map_err(|e| DbError::Protocol(format!("no system randomness: {e}")))?;
    Ok(buf)
}

fn digest(token: &str) -> String {
    hex::encode(Sha256::digest(token.as_bytes()))
}

/// The public lookup prefix of a well-formed token (`glt_` and 8 characters), else none.
fn lookup_of(token: &str) -> Option<&str> {
    let rest = token.strip_prefix(TOKEN_PREFIX)?;
    let expected = LOOKUP_LEN + base64::encoded_len(SECRET_BYTES, false).unwrap_or(0);
    let ok = rest.len() == expected && rest.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    ok.then(|| &token[..TOKEN_PREFIX.len() + LOOKUP_LEN])
}

/// A stored token with its hash, which only [`verify`] reads.
struct Hashed {
    hash: String,
    info: TokenInfo,
}

impl sqlx::FromRow<'_, sqlx::any::AnyRow> for Hashed {
    fn from_row(r: &sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(Hashed { hash: r.try_get("hash")?, info: TokenInfo::from_row(r)? })
    }
}

const COLUMNS: &str = "id, name, prefix, scope, created_at, last_used_at, revoked_at";

/// Creates a token named `name`.
pub async fn create(db: &Db, name: &str, scope: Scope) -> Result<NewToken, DbError> {
    let engine = base64::engine::general_purpose::URL_SAFE_NO_PAD;
    let lookup: String = engine.encode(random(6)?);
    let secret = format!("{TOKEN_PREFIX}{lookup}{}", engine.encode(random(SECRET_BYTES)?));
    let info = TokenInfo {
        id: uuid::Uuid::new_v4().to_string(),
        name: name.to_string(),
        prefix: format!("{TOKEN_PREFIX}{lookup}"),
        scope,
        created_at: now(),
        last_used_at: None,
        revoked_at: None,
    };
    sqlx::query("INSERT INTO api_tokens (id, name, prefix, hash, scope, created_at) VALUES ($1, $2, $3, $4, $5, $6)")
        .bind(&info.id)
        .bind(&info.name)
        .bind(&info.prefix)
        .bind(digest(&secret))
        .bind(scope.as_str())
        .bind(&info.created_at)
        .execute(db.pool())
        .await?;
    Ok(NewToken { info, secret })
}

/// Every token, newest first, revoked ones too.
pub async fn list(db: &Db) -> Result<Vec<TokenInfo>, DbError> {
    let sql = format!("SELECT {COLUMNS} FROM api_tokens ORDER BY created_at DESC, id");
    sqlx::query_as(sqlx::AssertSqlSafe(sql)).fetch_all(db.pool()).await
}

/// How many tokens can still be used.
pub async fn active_count(db: &Db) -> Result<i64, DbError> {
    sqlx::query_scalar("SELECT COUNT(*) FROM api_tokens WHERE revoked_at IS NULL").fetch_one(db.pool()).await
}

/// Revokes the token whose id or lookup prefix is `key`; false if there is none or it was revoked.
pub async fn revoke(db: &Db, key: &str) -> Result<bool, DbError> {
    let done =
        sqlx::query("UPDATE api_tokens SET revoked_at = $1 WHERE (id = $2 OR prefix = $2) AND revoked_at IS NULL")
            .bind(now())
            .bind(key)
            .execute(db.pool())
            .await?;
    Ok(done.rows_affected() > 0)
}

/// The active token `presented` is, if any. The hash comparison runs in constant time; the lookup
/// by public prefix reveals nothing about the secret.
pub async fn verify(db: &Db, presented: &str) -> Result<Option<TokenInfo>, DbError> {
    let Some(lookup) = lookup_of(presented) else { return Ok(None) };
    let sql = format!("SELECT {COLUMNS}, hash FROM api_tokens WHERE prefix = $1 AND revoked_at IS NULL");
    let row: Option<Hashed> = sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(lookup).fetch_optional(db.pool()).await?;
    let Some(Hashed { hash, info }) = row else { return Ok(None) };
    let matches: bool = digest(presented).as_bytes().ct_eq(hash.as_bytes()).into();
    Ok(matches.then_some(info))
}

/// Records that a token was used (callers limit how often).
pub async fn touch(db: &Db, id: &str) -> Result<(), DbError> {
    sqlx::query("UPDATE api_tokens SET last_used_at = $1 WHERE id = $2")
        .bind(now())
        .bind(id)
        .execute(db.pool())
        .await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_of_the_wrong_shape_has_no_lookup_prefix() {
        assert_eq!(lookup_of("glt_short"), None);
        assert_eq!(lookup_of(&format!("xyz_{}", "a".repeat(51))), None);
        assert_eq!(lookup_of(&format!("glt_{}!", "a".repeat(50))), None);
        let good = format!("glt_abcdefgh{}", "A".repeat(43));
        assert_eq!(lookup_of(&good), Some("glt_abcdefgh"));
    }

    #[test]
    fn the_stored_digest_is_sha256_in_hex() {
        // SHA-256("abc"), FIPS 180-2 appendix B.1.
        assert_eq!(digest("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }
}
