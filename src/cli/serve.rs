//! `grasplab serve`: the experiment service, and `grasplab openapi`: its OpenAPI document.

use super::{Failure, log};
use crate::config::ServeConfig;
use crate::http::Application;
use anyhow::Context;
use std::io::Write;
use std::time::Duration;

/// Arguments of `serve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The service's configuration.
    #[command(flatten)]
    pub config: ServeConfig,
    /// Log lines as `text` or `json` (filter with `RUST_LOG`, default `info`).
    #[arg(long, env = "GRASPLAB_LOG_FORMAT", default_value = "text", value_parser = ["text", "json"])]
    pub log_format: String,
}

/// Starts the tracing subscriber on stderr.
pub fn init_logging(format: &str) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn,tower_http=warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false);
    // A second initialisation (tests calling in twice) keeps the first subscriber.
    let _ = if format == "json" { builder.json().try_init() } else { builder.try_init() };
}

/// Completes on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = terminate => {}
    }
    tracing::info!("shutting down: no new requests; running jobs go back to the queue");
}

/// How long past its grace period a stopping process may take before a watchdog thread, which
/// needs no runtime thread, ends it: the grace holds even when every runtime thread is busy.
const WATCHDOG_MARGIN: Duration = Duration::from_secs(2);

/// Completes on SIGINT or SIGTERM, like [`shutdown_signal`], and starts a watchdog thread that exits
/// the process `grace` plus [`WATCHDOG_MARGIN`] later if it has not exited by itself.
async fn shutdown_with_watchdog(grace: Duration) {
    shutdown_signal().await;
    std::thread::spawn(move || {
        std::thread::sleep(grace + WATCHDOG_MARGIN);
        tracing::warn!(seconds = grace.as_secs(), "the grace period is over: exiting now");
        std::process::exit(0);
    });
}

/// Runs `serve` until SIGINT or SIGTERM.
pub fn run(args: Args) -> Result<(), Failure> {
    init_logging(&args.log_format);
    let grace = Duration::from_secs(args.config.shutdown_grace_seconds);
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build().context("starting the runtime")?;
    let served = runtime.block_on(async move {
        let app = Application::build(args.config).await?;
        if let Some(token) = app.first_token() {
            log(&format!(
                "the database had no API token, so one was created; it is shown only now:\n\n    {token}\n\n\
                 send it as `Authorization: Bearer <token>` (the dashboard asks for it once); manage tokens \
                 with `grasplab token create | list | revoke`"
            ));
        }
        log(&format!("listening on http://{}", app.local_addr()));
        app.run_until_stopped(shutdown_with_watchdog(grace)).await
    });
    // Dropping a runtime waits for its blocking tasks (a response being encoded): do not.
    runtime.shutdown_timeout(Duration::from_millis(500));
    served?;
    Ok(())
}

/// Arguments of `openapi`.
#[derive(Debug, clap::Args)]
pub struct OpenApiArgs {}

/// Prints the OpenAPI document (what `api/openapi.json` holds).
pub fn openapi(_args: &OpenApiArgs) -> Result<(), Failure> {
    let text = crate::http::docs::openapi_text(&crate::http::openapi());
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).context("writing the document")?;
    out.flush().context("writing the document")?;
    Ok(())
}
