//! The experiment service: a REST/JSON API over the simulator, region and search jobs, and bench
//! verifications, with its OpenAPI document generated from these handlers.
//!
//! Layers: `extract` (validated input), resource modules (one `router()` each, merged by
//! [`api_router`]), `error` (the one problem+json shape), `response` (JSON with plain decimals). The
//! handlers are thin: they validate, call `db` and `jobs`, and shape the answer.

pub mod error;
pub mod extract;
pub mod metrics;
pub mod response;

pub mod compare;
pub mod docs;
pub mod health;
pub mod jobs;
pub mod refs;
pub mod simulations;
pub mod specs;
pub mod verifications;

use crate::config::ServeConfig;
use crate::db::Db;
use crate::jobs::{JobConfig, Jobs};
use axum::Router;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::watch;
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
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "grasplab",
        description = "Design robust robotic grasping strategies under initial object pose errors: simulate grasps, \
            map permissible initial pose error regions R_g, search the fastest strategy whose R_g contains an error \
            region R_a, and compare simulation with bench trials. All quantities are SI (m, s, rad)."
    ),
    tags(
        (name = "specifications", description = "Stored objects, hands, error regions, scenarios and strategy spaces"),
        (name = "simulations", description = "Single grasp simulations"),
        (name = "regions", description = "Permissible initial pose error region jobs"),
        (name = "searches", description = "Optimal robust strategy search jobs, their trials and bench proposals"),
        (name = "verifications", description = "Bench verifications and comparisons"),
        (name = "health", description = "Liveness, readiness and metrics")
    )
)]
struct ApiDoc;

/// The API router and its OpenAPI document.
pub fn api_router() -> (Router<AppState>, utoipa::openapi::OpenApi) {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(specs::router())
        .merge(simulations::router())
        .merge(jobs::router())
        .merge(verifications::router())
        .merge(compare::router())
        .merge(health::router())
        .split_for_parts()
}

/// The OpenAPI document of the API (what `api/openapi.json` holds).
pub fn openapi() -> utoipa::openapi::OpenApi {
    api_router().1
}

async fn not_found(uri: axum::http::Uri) -> error::ApiError {
    error::ApiError::NotFound(format!("no route {}", uri.path()))
}

/// A built service: bound to its port, with its workers not yet started.
#[derive(Debug)]
pub struct Application {
    listener: TcpListener,
    state: AppState,
    router: Router,
}

impl Application {
    /// Connects to the database (applying migrations), binds the listener and builds the router.
    pub async fn build(config: ServeConfig) -> anyhow::Result<Application> {
        use anyhow::Context;
        let db = Db::connect(&config.database_url, config.db_connections)
            .await
            .with_context(|| format!("opening the database {}", config.database_url))?;
        if db.backend() == crate::db::Backend::Sqlite {
            let n = crate::db::jobs::requeue_orphans(&db).await?;
            if n > 0 {
                tracing::info!(jobs = n, "queued again the jobs a previous run left running");
            }
        }
        let jobs = Jobs::new(config.threads)?;
        let listener = TcpListener::bind(config.listen).await.with_context(|| format!("binding {}", config.listen))?;
        let metrics = metrics::Metrics::new(jobs.simulation_counter());
        let state = AppState { db, jobs, config: Arc::new(config), metrics: metrics.clone() };
        let (api, openapi) = api_router();
        let router = api
            .merge(docs::router(openapi))
            .route("/", axum::routing::get(docs::home))
            .fallback(not_found)
            .layer(axum::extract::DefaultBodyLimit::max(state.config.max_body_bytes))
            .layer(axum::middleware::from_fn_with_state(metrics, metrics::track))
            .layer(tower_http::trace::TraceLayer::new_for_http())
            .with_state(state.clone());
        Ok(Application { listener, state, router })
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
        let job_config = JobConfig { workers: config.workers, lease: config.lease(), poll: Duration::from_millis(500) };
        let workers = self.state.jobs.start(self.state.db.clone(), job_config, stop_rx.clone());
        let mut server_stop = stop_rx.clone();
        let server = axum::serve(self.listener, self.router).with_graceful_shutdown(async move {
            let _ = server_stop.wait_for(|s| *s).await;
        });
        tokio::spawn(async move {
            shutdown.await;
            let _ = stop_tx.send(true);
        });
        server.await?;
        for w in workers {
            let _ = w.await;
        }
        Ok(())
    }
}
