//! What every request passes before its handler: the per-address and per-token rate limits, the API
//! token check, and the time limit. Each refusal is the API's one problem+json shape.
//!
//! Order matters: the address limit comes first, so that a flood of bad tokens costs no database
//! lookups; the token limit after authentication, so that one token shared by many machines is held
//! to one budget.

use super::AppState;
use super::error::ApiError;
use crate::config::AuthMode;
use crate::db::tokens::{self, Scope, TokenInfo};
use axum::extract::{ConnectInfo, Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use governor::clock::{Clock, DefaultClock};
use governor::{DefaultKeyedRateLimiter, Quota, RateLimiter};
use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::num::NonZeroU32;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a token's `last_used_at` is written at most.
const TOUCH_INTERVAL: Duration = Duration::from_secs(60);

/// The rate limiters and the record of when tokens were last marked used.
pub struct Guard {
    by_address: Option<DefaultKeyedRateLimiter<IpAddr>>,
    by_token: Option<DefaultKeyedRateLimiter<String>>,
    touched: Mutex<HashMap<String, Instant>>,
}

impl std::fmt::Debug for Guard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Guard").field("rate_limited", &self.by_address.is_some()).finish_non_exhaustive()
    }
}

/// The token a request was authenticated with, for handlers that want to know.
#[derive(Debug, Clone)]
pub struct Caller(pub TokenInfo);

impl Guard {
    /// Limiters allowing `rate` requests per second with bursts of `burst` (none when `rate` is 0).
    pub fn new(rate: u32, burst: u32) -> Guard {
        let quota = NonZeroU32::new(rate)
            .map(|r| Quota::per_second(r).allow_burst(NonZeroU32::new(burst.max(rate)).unwrap_or(r)));
        Guard {
            by_address: quota.map(RateLimiter::keyed),
            by_token: quota.map(RateLimiter::keyed),
            touched: Mutex::new(HashMap::new()),
        }
    }

    /// Forgets clients that have been quiet long enough to be back at a full burst.
    pub fn forget_idle(&self) {
        if let Some(l) = &self.by_address {
            l.retain_recent();
        }
        if let Some(l) = &self.by_token {
            l.retain_recent();
        }
    }

    fn check<K: std::hash::Hash + Eq + Clone>(
        limiter: Option<&DefaultKeyedRateLimiter<K>>,
        key: &K,
    ) -> Result<(), ApiError> {
        match limiter.map(|l| l.check_key(key)) {
            Some(Err(not_until)) => {
                let wait = not_until.wait_time_from(DefaultClock::default().now());
                Err(ApiError::TooManyRequests(wait.as_secs_f64().ceil().max(1.0) as u64))
            }
            _ => Ok(()),
        }
    }

    /// Whether `id`'s last use should be written now.
    fn due_touch(&self, id: &str) -> bool {
        let mut touched = self.touched.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        match touched.get(id) {
            Some(t) if now.duration_since(*t) < TOUCH_INTERVAL => false,
            _ => {
                touched.insert(id.to_string(), now);
                true
            }
        }
    }
}

/// Whether a request changes something.
fn is_write(method: &Method) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// Reads that never need a token: health checks, the API's description and the dashboard's files.
fn is_public_read(path: &str) -> bool {
    matches!(path, "/livez" | "/readyz" | "/api/openapi.json" | "/api/docs")
        || !(path.starts_with("/api/") || path == "/metrics")
}

fn bearer(request: &Request) -> Result<Option<&str>, ApiError> {
    let Some(value) = request.headers().get(header::AUTHORIZATION) else { return Ok(None) };
    let text = value.to_str().map_err(|_| ApiError::Unauthorized("the Authorization header is not text".into()))?;
    match text.split_once(' ') {
        Some((scheme, token)) if scheme.eq_ignore_ascii_case("bearer") && !token.trim().is_empty() => {
            Ok(Some(token.trim()))
        }
        _ => Err(ApiError::Unauthorized("the Authorization header must be `Bearer <token>`".into())),
    }
}

/// The guard middleware.
pub async fn guard(State(state): State<AppState>, mut request: Request, next: Next) -> Response {
    match admit(&state, &mut request).await {
        Ok(()) => {}
        Err(e) => return e.into_response(),
    }
    // Whose share of the request computations this request uses: its address when it carries a
    // valid token (or when there are no tokens), every anonymous request's together otherwise.
    let known = request.extensions().get::<Caller>().is_some() || state.config.auth == AuthMode::Off;
    let requester: std::sync::Arc<str> = match request.extensions().get::<ConnectInfo<SocketAddr>>() {
        Some(ConnectInfo(addr)) if known => format!("address:{}", addr.ip()).into(),
        None if known => "address:unknown".into(),
        _ => "anonymous".into(),
    };
    let limit = state.config.request_timeout();
    let run = tokio::time::timeout(limit, next.run(request));
    match crate::jobs::REQUESTER.scope(requester, run).await {
        Ok(response) => response,
        Err(_) => ApiError::Timeout(format!("the request took longer than {} s", limit.as_secs_f64())).into_response(),
    }
}

async fn admit(state: &AppState, request: &mut Request) -> Result<(), ApiError> {
    let guard = &state.guard;
    if let Some(ConnectInfo(addr)) = request.extensions().get::<ConnectInfo<SocketAddr>>() {
        Guard::check(guard.by_address.as_ref(), &addr.ip())?;
    }
    let mode = state.config.auth;
    let write = is_write(request.method());
    let needs_token = match mode {
        AuthMode::Off => false,
        AuthMode::Writes => write,
        AuthMode::All => write || !is_public_read(request.uri().path()),
    };
    // A request that needs no token is not refused for a bad one: a malformed, unknown or revoked
    // token makes it anonymous (it still counts against its address's rate), so a stale token in a
    // browser cannot lock anyone out of public reads.
    let presented = match mode {
        AuthMode::Off => None,
        _ if needs_token => bearer(request)?,
        _ => bearer(request).ok().flatten(),
    };
    let caller = match presented {
        Some(secret) => match tokens::verify(&state.db, secret).await? {
            Some(info) => Some(info),
            None if needs_token => {
                return Err(ApiError::Unauthorized("the API token is unknown or revoked".into()));
            }
            None => None,
        },
        None if needs_token => {
            return Err(ApiError::Unauthorized(
                "this request needs an API token: send `Authorization: Bearer <token>` (create one with \
                 `grasplab token create`)"
                    .into(),
            ));
        }
        None => None,
    };
    if let Some(info) = caller {
        Guard::check(guard.by_token.as_ref(), &info.id)?;
        if write && info.scope != Scope::Write {
            return Err(ApiError::Forbidden(format!("the token {} may only read", info.prefix)));
        }
        if guard.due_touch(&info.id) {
            let (db, id) = (state.db.clone(), info.id.clone());
            tokio::spawn(async move {
                if let Err(e) = tokens::touch(&db, &id).await {
                    tracing::debug!(error = %e, "recording a token's use failed");
                }
            });
        }
        request.extensions_mut().insert(Caller(info));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn health_docs_and_dashboard_reads_are_public_but_data_is_not() {
        for p in ["/livez", "/readyz", "/api/openapi.json", "/api/docs", "/", "/assets/app.js", "/regions/x"] {
            assert!(is_public_read(p), "{p}");
        }
        for p in ["/api/objects", "/api/regions/1/plot", "/metrics"] {
            assert!(!is_public_read(p), "{p}");
        }
    }

    #[test]
    fn a_limiter_refuses_past_its_burst_and_says_when_to_retry() {
        let g = Guard::new(1, 3);
        let key: IpAddr = [127, 0, 0, 1].into();
        for _ in 0..3 {
            assert!(Guard::check(g.by_address.as_ref(), &key).is_ok());
        }
        match Guard::check(g.by_address.as_ref(), &key) {
            Err(ApiError::TooManyRequests(s)) => assert!((1..=2).contains(&s), "retry after {s}"),
            other => panic!("expected 429, got {other:?}"),
        }
        let other: IpAddr = [10, 0, 0, 1].into();
        assert!(Guard::check(g.by_address.as_ref(), &other).is_ok(), "limits are per address");
    }

    #[test]
    fn no_rate_means_no_limit() {
        let g = Guard::new(0, 0);
        let key: IpAddr = [127, 0, 0, 1].into();
        assert!((0..10_000).all(|_| Guard::check(g.by_address.as_ref(), &key).is_ok()));
    }
}
