//! The OpenAPI document at `/api/openapi.json` and an interactive page for it at `/api/docs`
//! (RapiDoc, served from the binary so that it works without internet: `assets/docs`).

use super::AppState;
use axum::Router;
use axum::http::{HeaderValue, header};
use axum::response::{Html, IntoResponse};
use axum::routing::get;

/// RapiDoc 9, MIT licence (`assets/docs/LICENSE-rapidoc.txt`).
static RAPIDOC: &[u8] = include_bytes!("../../assets/docs/rapidoc-min.js");

const PAGE: &str = r##"<!doctype html>
<html lang="en">
<head>
  <meta charset="utf-8">
  <meta name="viewport" content="width=device-width, initial-scale=1">
  <title>grasplab API</title>
  <script type="module" src="/api/docs/rapidoc-min.js"></script>
</head>
<body>
  <rapi-doc spec-url="/api/openapi.json" render-style="read" show-header="false" allow-try="true"
            schema-style="table" primary-color="#2e7d32"></rapi-doc>
</body>
</html>
"##;

/// The document text, as committed at `api/openapi.json` (pretty-printed, with a final newline).
pub fn openapi_text(openapi: &utoipa::openapi::OpenApi) -> String {
    let mut text = openapi.to_pretty_json().expect("an OpenAPI document serialises");
    text.push('\n');
    text
}

/// The routes: the document, the page and its script.
pub fn router(openapi: utoipa::openapi::OpenApi) -> Router<AppState> {
    let text = openapi_text(&openapi);
    Router::new()
        .route(
            "/api/openapi.json",
            get(move || {
                let text = text.clone();
                async move { ([(header::CONTENT_TYPE, HeaderValue::from_static("application/json"))], text) }
            }),
        )
        .route("/api/docs", get(|| async { Html(PAGE) }))
        .route(
            "/api/docs/rapidoc-min.js",
            get(|| async {
                (
                    [
                        (header::CONTENT_TYPE, HeaderValue::from_static("text/javascript")),
                        (header::CACHE_CONTROL, HeaderValue::from_static("public, max-age=86400")),
                    ],
                    RAPIDOC,
                )
                    .into_response()
            }),
        )
}
