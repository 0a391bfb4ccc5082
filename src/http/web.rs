//! The browser dashboard (`web-ui/`), built by `build.rs` into `web-ui/dist` and embedded in the binary
//! (rust-embed with `debug-embed`, so debug and release builds both serve it without the source tree).
//!
//! Every path outside `/api` that no route takes lands here: a file of the build is served with its
//! content type (hashed files under `assets/` cached for a year), any other path gets `index.html` (the
//! dashboard routes in the browser), and unknown `/api/...` paths keep the API's problem+json 404. When
//! the assets were not built, `/` answers with a page that says how to build them.

use super::AppState;
use axum::Router;
use axum::body::Body;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, Uri, header};
use axum::response::{Html, IntoResponse, Response};
use rust_embed::Embed;

/// The built dashboard (`npm run build` in `web-ui/`); empty when it was not built.
#[derive(Embed)]
#[folder = "web-ui/dist/"]
#[allow_missing = true]
struct Assets;

/// Vite's content-hashed output: a changed file gets a new name, so it may be cached for good.
const HASHED_PREFIX: &str = "assets/";
const CACHE_HASHED: &str = "public, max-age=31536000, immutable";
/// `index.html` names the hashed files of the current build: browsers revalidate it every time.
const CACHE_INDEX: &str = "no-cache";
const CACHE_OTHER: &str = "public, max-age=3600";

const NOT_BUILT: &str = r#"<!doctype html>
<html lang="en">
<head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1"><title>grasplab</title></head>
<body>
  <h1>grasplab</h1>
  <p>The experiment service is running, but this binary was built without the dashboard.</p>
  <p>Build it with Node.js 20.19 or later: <code>cd web-ui &amp;&amp; npm ci &amp;&amp; npm run build</code>, then rebuild
     the binary (<code>cargo build</code> does both when <code>npm</code> is on the PATH and
     <code>GRASPLAB_SKIP_WEB_BUILD</code> is not set).</p>
  <p>The API is described at <a href="/api/docs">/api/docs</a> (<a href="/api/openapi.json">OpenAPI document</a>).</p>
</body>
</html>
"#;

/// The dashboard's routes: everything the API does not route.
pub fn router() -> Router<AppState> {
    Router::new().fallback(fallback).layer(tower_http::compression::CompressionLayer::new())
}

/// Whether `path` belongs to the API (whose unknown paths stay problem+json 404s).
fn is_api(path: &str) -> bool {
    path == "/api" || path.starts_with("/api/")
}

async fn fallback(method: Method, uri: Uri, headers: HeaderMap) -> Response {
    if is_api(uri.path()) {
        return super::not_found(uri).await.into_response();
    }
    if method != Method::GET && method != Method::HEAD {
        return super::error::problem_response(StatusCode::METHOD_NOT_ALLOWED, "the dashboard only answers GET");
    }
    let path = uri.path().trim_start_matches('/');
    if !path.is_empty() && path != "index.html" {
        if let Some(file) = Assets::get(path) {
            let cache = if path.starts_with(HASHED_PREFIX) { CACHE_HASHED } else { CACHE_OTHER };
            return serve(file, cache, &headers);
        }
        // A missing file (the last segment has an extension) is a 404; anything else is a dashboard route.
        if path.rsplit('/').next().is_some_and(|last| last.contains('.')) {
            return super::error::problem_response(StatusCode::NOT_FOUND, "no such file in the dashboard");
        }
    }
    match Assets::get("index.html") {
        Some(file) => serve(file, CACHE_INDEX, &headers),
        None => ([(header::CACHE_CONTROL, HeaderValue::from_static(CACHE_INDEX))], Html(NOT_BUILT)).into_response(),
    }
}

/// One embedded file with its content type, cache policy and ETag (answering `If-None-Match` with 304).
fn serve(file: rust_embed::EmbeddedFile, cache: &'static str, headers: &HeaderMap) -> Response {
    let etag = format!("\"{}\"", hex_prefix(&file.metadata.sha256_hash()));
    let cache = HeaderValue::from_static(cache);
    let etag_value = HeaderValue::from_str(&etag).expect("a hex ETag is a valid header value");
    let fresh = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == etag || t.trim() == "*"));
    if fresh {
        return (StatusCode::NOT_MODIFIED, [(header::ETAG, etag_value), (header::CACHE_CONTROL, cache)])
            .into_response();
    }
    let mime =
        HeaderValue::from_str(file.metadata.mimetype()).unwrap_or(HeaderValue::from_static("application/octet-stream"));
    Response::builder()
        .header(header::CONTENT_TYPE, mime)
        .header(header::CACHE_CONTROL, cache)
        .header(header::ETAG, etag_value)
        .body(Body::from(file.data))
        .expect("a response of valid headers")
}

/// The first 16 bytes of a digest in hex (enough to tell builds apart).
fn hex_prefix(digest: &[u8; 32]) -> String {
    digest[..16].iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn api_paths_are_told_from_dashboard_paths() {
        assert!(is_api("/api"));
        assert!(is_api("/api/nothing"));
        assert!(!is_api("/apis"));
        assert!(!is_api("/regions/1"));
    }
}
