//! `grasplab token create | list | revoke`: the service's API tokens, managed on its database.

use super::Failure;
use crate::db::tokens::{self, Scope};
use anyhow::Context;
use std::io::Write;

/// Arguments of `token`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The service's database URL (`sqlite://PATH` or `postgres://…`).
    #[arg(long, env = "GRASPLAB_DATABASE_URL", default_value = "sqlite://grasplab.db", global = true)]
    pub database_url: String,
    /// What to do.
    #[command(subcommand)]
    pub action: Action,
}

/// Token actions.
#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Create a token and print it on stdout (the only time it is shown).
    Create {
        /// A name saying who or what uses it.
        #[arg(long)]
        name: String,
        /// What it may do.
        #[arg(long, value_enum, default_value_t = Scope::Write)]
        scope: Scope,
    },
    /// List tokens (never their secrets) as JSON lines.
    List,
    /// Revoke a token by its id or its public prefix (`glt_` and 8 characters).
    Revoke {
        /// Its id or prefix.
        key: String,
    },
}

/// Runs `token`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().context("starting the runtime")?;
    runtime.block_on(async {
        let database = crate::config::DatabaseConfig { database_url: args.database_url.clone() };
        let db = database.connect(1).await?;
        let mut out = std::io::stdout().lock();
        match &args.action {
            Action::Create { name, scope } => {
                let name = name.trim();
                if name.is_empty() || name.chars().count() > crate::app::MAX_NAME_CHARS {
                    let max = crate::app::MAX_NAME_CHARS;
                    return Err(anyhow::anyhow!("--name must be 1 to {max} characters").into());
                }
                let t = tokens::create(&db, name, *scope).await.context("creating the token")?;
                writeln!(out, "{}", t.secret).context("writing")?;
                super::log(&format!(
                    "created token {} ({}, {}); it is not shown again",
                    t.info.prefix,
                    name,
                    scope.as_str()
                ));
            }
            Action::List => {
                for t in tokens::list(&db).await.context("listing tokens")? {
                    writeln!(out, "{}", crate::spec::json::to_string(&t)).context("writing")?;
                }
            }
            Action::Revoke { key } => {
                if !tokens::revoke(&db, key).await.context("revoking the token")? {
                    return Err(anyhow::anyhow!("no active token has the id or prefix {key}").into());
                }
                super::log(&format!("revoked {key}"));
            }
        }
        Ok(())
    })
}
