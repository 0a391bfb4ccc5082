//! The experiment service: a REST/JSON API over the simulator, region and search jobs, and bench
//! verifications, with its OpenAPI document generated from these handlers.
//!
//! Layers: `extract` (validated input), resource modules (one `router()` each, merged by
//! [`api_router`]), `error` (the one problem+json shape), `response` (JSON with plain decimals). The
//! handlers are thin: they validate, call `db` and `jobs`, and shape the answer.

pub mod error;
pub mod extract;
pub mod guard;
pub mod metrics;
pub mod page;
pub mod response;

pub mod bench;
pub mod calibrations;
pub mod compare;
pub mod conn;
pub mod designs;
pub mod docs;
pub mod health;
pub mod jobs;
pub mod refs;
pub mod regions;
pub mod searches;
pub mod simulations;
pub mod specs;
pub mod verifications;
pub mod web;

use crate::config::{AuthMode, ServeConfig};
use crate::db::Db;
use crate::db::tokens::Scope;
use crate::jobs::{JobConfig, Jobs};
use axum::Router;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tower_http::cors::CorsLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, RequestId, SetRequestIdLayer};
use tower_http::trace::TraceLayer;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;

/// What every handler shares.
#[derive(Debug, Clone)]
pub struct AppState {
    /// The database.
    pub db: Db,
    /// The compute pool and job registry.
    pub jobs: Jobs,
    /// The configuration.
    pub config: Arc<ServeConfig>,
    /// The metrics registry.
    pub metrics: Arc<metrics::Metrics>,
    /// The rate limiters.
    pub guard: Arc<guard::Guard>,
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "grasplab",
        description = "Design robust robotic grasping strategies under initial object pose errors: simulate grasps, \
            map permissible initial pose error regions R_g, search the fastest strategy whose R_g contains an error \
            region R_a, and compare simulation with bench trials. All quantities are SI (m, s, rad). Every document \
            (fields, units, defaults, limits) is described in the repository's docs/formats/ pages."
    ),
    components(schemas(jobs::JobStatus, jobs::PlotFormat)),
    tags(
        (name = "specifications", description = "Stored objects, hands, error regions, scenarios and strategy spaces"),
        (name = "simulations", description = "Single grasp simulations"),
        (name = "regions", description = "Permissible initial pose error region jobs"),
        (name = "searches", description = "Optimal robust strategy search jobs, their trials and bench proposals"),
        (name = "verifications", description = "Bench verifications and comparisons"),
        (name = "calibrations", description = "Model calibration from bench trials"),
        (name = "designs", description = "One hand for a family of parts: candidate hands, each part's optimal robust strategy, the shortest weighted cycle"),
        (name = "health", description = "Liveness, readiness and metrics")
    )
)]
struct ApiDoc;

/// The API router and its OpenAPI document.
pub fn api_router() -> (Router<AppState>, utoipa::openapi::OpenApi) {
    let (router, api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(specs::router())
        .merge(simulations::router())
        .merge(regions::router())
        .merge(searches::router())
        .merge(bench::router())
        .merge(verifications::router())
        .merge(calibrations::router())
        .merge(designs::router())
        .merge(compare::router())
        .merge(health::router())
        .split_for_parts();
    (router, finish_document(api))
}

/// What the handlers' annotations cannot say: [`document_guards`] and [`reference_page_items`].
fn finish_document(api: utoipa::openapi::OpenApi) -> utoipa::openapi::OpenApi {
    let mut doc = serde_json::to_value(&api).expect("an OpenAPI document is JSON");
    document_guards(&mut doc);
    reference_page_items(&mut doc);
    serde_json::from_value(doc).expect("the document stays an OpenAPI document")
}

/// Makes the items of every `Page_X` component a reference to the component `X`: utoipa inlines the
/// schema of a generic type's parameter (`Vec<T>`), which would copy each item schema into its page.
fn reference_page_items(doc: &mut serde_json::Value) {
    let Some(schemas) = doc["components"]["schemas"].as_object_mut() else { return };
    let pages: Vec<(String, String)> =
        schemas.keys().filter_map(|name| Some((name.clone(), name.strip_prefix("Page_")?.to_string()))).collect();
    for (page, item) in pages {
        let Some(component) = schemas.get(&item).cloned() else { continue };
        let items = &mut schemas[&page]["properties"]["items"]["items"];
        if *items == component {
            *items = serde_json::json!({"$ref": format!("#/components/schemas/{item}")});
        }
    }
}

/// Adds what the guards of every request can answer to the document: the bearer token scheme (on
/// every write; optional on reads, which need it only with `--auth all`), 401, 403, 408, 413 and 429.
fn document_guards(doc: &mut serde_json::Value) {
    use serde_json::json;
    doc["components"]["securitySchemes"]["token"] = json!({
        "type": "http",
        "scheme": "bearer",
        "description": "An API token from `grasplab token create`: needed for every write, and for reads when \
            the server runs with `--auth all`."
    });
    let problem = |description: &str| {
        json!({"description": description, "content": {"application/problem+json": {
            "schema": {"$ref": "#/components/schemas/Problem"}}}})
    };
    let public = ["/livez", "/readyz", "/api/openapi.json", "/api/docs"];
    if let Some(paths) = doc["paths"].as_object_mut() {
        for (path, item) in paths.iter_mut() {
            let Some(item) = item.as_object_mut() else { continue };
            for (method, op) in item.iter_mut() {
                if !["get", "post", "put", "patch", "delete"].contains(&method.as_str()) {
                    continue;
                }
                let write = method != "get";
                let has_body = op.get("requestBody").is_some();
                let guarded = !public.contains(&path.as_str());
                if guarded {
                    op["security"] = if write { json!([{"token": []}]) } else { json!([{}, {"token": []}]) };
                }
                let Some(responses) = op["responses"].as_object_mut() else { continue };
                let mut add = |code: &str, description: &str| {
                    responses.entry(code.to_string()).or_insert_with(|| problem(description));
                };
                add("408", "The request took longer than the time limit");
                add("429", "Too many requests from this client or token; see Retry-After");
                if guarded {
                    add("401", "No valid API token was sent");
                }
                if write {
                    add("403", "The token may only read");
                }
                add("414", "The request target is longer than 8 KiB");
                if has_body {
                    add("400", "The body is not valid JSON");
                    add("413", "The body is larger than the limit");
                }
            }
        }
    }
}

/// The OpenAPI document of the API (what `api/openapi.json` holds).
pub fn openapi() -> utoipa::openapi::OpenApi {
    api_router().1
}

async fn not_found(uri: axum::http::Uri) -> error::ApiError {
    error::ApiError::NotFound(format!("no route {}", error::echo(uri.path())))
}

/// The log span of a request, with its id (`x-request-id`, sent back in the response).
fn request_span(request: &axum::http::Request<axum::body::Body>) -> tracing::Span {
    let id = request.extensions().get::<RequestId>().and_then(|r| r.header_value().to_str().ok()).unwrap_or("-");
    tracing::info_span!("request", method = %request.method(), path = %request.uri().path(), request_id = %id)
}

/// Cross-origin access for exactly the configured origins (none: same-origin only).
fn cors_layer(origins: &[String]) -> anyhow::Result<CorsLayer> {
    use axum::http::{HeaderName, HeaderValue, Method, header};
    let origins = origins
        .iter()
        .filter(|o| !o.trim().is_empty())
        .map(|o| HeaderValue::from_str(o.trim()).map_err(|_| anyhow::anyhow!("--cors-origins: {o:?} is not an origin")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(CorsLayer::new()
        .allow_origin(origins)
        .allow_methods([Method::GET, Method::POST, Method::DELETE])
        .allow_headers([header::AUTHORIZATION, header::CONTENT_TYPE, HeaderName::from_static("idempotency-key")])
        .expose_headers([header::LOCATION, header::RETRY_AFTER, HeaderName::from_static("x-request-id")])
        .max_age(Duration::from_secs(3600)))
}

/// A built service: bound to its port, with its workers not yet started.
#[derive(Debug)]
pub struct Application {
    listener: TcpListener,
    state: AppState,
    router: Router,
    first_token: Option<String>,
}

impl Application {
    /// Connects to the database (applying migrations), binds the listener and builds the router.
    pub async fn build(config: ServeConfig) -> anyhow::Result<Application> {
        use anyhow::Context;
        let db = config.database.connect(config.db_connections).await?;
        if db.backend() == crate::db::Backend::Sqlite {
            let n = crate::jobs::lifecycle::requeue_orphans(&db).await?;
            if n > 0 {
                tracing::info!(jobs = n, "queued again the jobs a previous run left running");
            }
        }
        let summarised = crate::db::jobs::backfill_summaries(&db, crate::jobs::summary::summary_text).await?;
        if summarised > 0 {
            tracing::info!(jobs = summarised, "summarised the results stored before summaries were kept");
        }
        let jobs = Jobs::new(config.units.threads)?.with_request_computations(config.request_computations)?;
        let listener = TcpListener::bind(config.listen).await.with_context(|| format!("binding {}", config.listen))?;
        let first_token = match config.auth {
            AuthMode::Off => None,
            _ if crate::db::tokens::active_count(&db).await? > 0 => None,
            _ => Some(crate::db::tokens::create(&db, "first token", Scope::Write).await?.secret),
        };
        let metrics = metrics::Metrics::new(jobs.simulation_counter(), jobs.unit_durations(), jobs.cancelled_counter());
        let guard = Arc::new(guard::Guard::new(config.rate_limit, config.rate_burst));
        let cors = cors_layer(&config.cors_origins)?;
        let state = AppState { db, jobs, config: Arc::new(config), metrics: metrics.clone(), guard };
        let (api, openapi) = api_router();
        let router = api
            .merge(docs::router(openapi))
            // The dashboard at `/` and every other non-API path; unknown `/api/...` paths stay `not_found`.
            .merge(web::router())
            .layer(axum::extract::DefaultBodyLimit::max(state.config.max_body_bytes))
            .layer(axum::middleware::from_fn(error::bare_errors_as_problems))
            .layer(axum::middleware::from_fn_with_state(state.clone(), guard::guard))
            .layer(axum::middleware::from_fn(error::uri_length))
            .layer(axum::middleware::from_fn_with_state(metrics, metrics::track))
            .layer(TraceLayer::new_for_http().make_span_with(request_span))
            .layer(PropagateRequestIdLayer::x_request_id())
            .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
            .layer(cors)
            .with_state(state.clone());
        Ok(Application { listener, state, router, first_token })
    }

    /// The write token created because the database had none (shown once, to the operator).
    pub fn first_token(&self) -> Option<&str> {
        self.first_token.as_deref()
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.listener.local_addr().expect("a bound listener has an address")
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.local_addr().port()
    }

    /// Serves requests and runs the workers until `shutdown` completes; then stops taking requests,
    /// gives running jobs back to the queue (they resume from their stored trials) and returns.
    pub async fn run_until_stopped(self, shutdown: impl Future<Output = ()> + Send + 'static) -> anyhow::Result<()> {
        let (stop_tx, stop_rx) = watch::channel(false);
        let config = &self.state.config;
        let job_config =
            JobConfig { workers: config.units.workers, lease: config.units.lease(), poll: Duration::from_millis(500) };
        let workers = self.state.jobs.start(self.state.db.clone(), job_config, stop_rx.clone());
        let mut server_stop = stop_rx.clone();
        let grace = Duration::from_secs(config.shutdown_grace_seconds);
        let guard = self.state.guard.clone();
        let forget = tokio::spawn(async move {
            loop {
                tokio::time::sleep(Duration::from_secs(60)).await;
                guard.forget_idle();
            }
        });
        let server = conn::serve(self.listener, self.router, conn::ConnectionLimits::of(config), async move {
            let _ = server_stop.wait_for(|s| *s).await;
        });
        tokio::spawn(async move {
            shutdown.await;
            let _ = stop_tx.send(true);
        });
        let mut deadline_stop = stop_rx.clone();
        let finish = async move {
            server.await?;
            for w in workers {
                let _ = w.await;
            }
            anyhow::Ok(())
        };
        // A request or a job that will not finish must not hold the process past its grace period:
        // whatever is unfinished then is taken over at the next start, from its stored trials.
        let deadline = async move {
            let _ = deadline_stop.wait_for(|s| *s).await;
            tokio::time::sleep(grace).await;
        };
        let result = tokio::select! {
            r = finish => r,
            () = deadline => {
                tracing::warn!(seconds = grace.as_secs(), "stopping without waiting longer for running work");
                Ok(())
            }
        };
        forget.abort();
        result
    }
}
