//! Builds the browser dashboard (`web-ui/`, Vite + TypeScript) into `web-ui/dist`, which
//! `src/http/web.rs` embeds in the binary.
//!
//! npm runs only when the dashboard's sources change (`rerun-if-changed` names them, never `dist` or
//! `node_modules`), `npm ci` only when `node_modules` is missing. `GRASPLAB_SKIP_WEB_BUILD=1` skips npm
//! altogether (the Dockerfile builds `web-ui` in a stage of its own and copies `dist` in). Without npm,
//! or when it fails, the build fails with a message, unless a `dist` from an earlier build exists: then
//! that one is embedded and cargo prints a warning.
//!
//! It also sets `cfg(postgres_tests)` when `GRASPLAB_TEST_POSTGRES_URL` is set at build time: the
//! integration tests against PostgreSQL are `#[ignore]`d without it, so that libtest lists them as
//! ignored instead of counting tests that did not run as passed.

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, SystemTime};

/// The inputs of the dashboard build.
const INPUTS: [&str; 7] = [
    "web-ui/src",
    "web-ui/index.html",
    "web-ui/package.json",
    "web-ui/package-lock.json",
    "web-ui/vite.config.ts",
    "web-ui/tsconfig.json",
    // The paper's example documents the dashboard embeds (web-ui/src/examples.ts).
    "examples",
];

/// Several cargo target directories may build at once (each runs this script): one npm build at a time.
const LOCK_DIR: &str = "web-ui/.build-lock";
/// A lock older than this was left by a killed build.
const STALE_LOCK: Duration = Duration::from_secs(600);

/// The PostgreSQL server of the integration tests (`tests/integration/server.rs` reads it at run time).
const POSTGRES_URL_VAR: &str = "GRASPLAB_TEST_POSTGRES_URL";

fn main() {
    println!("cargo:rustc-check-cfg=cfg(postgres_tests)");
    println!("cargo:rerun-if-env-changed={POSTGRES_URL_VAR}");
    if std::env::var_os(POSTGRES_URL_VAR).is_some_and(|v| !v.is_empty()) {
        println!("cargo:rustc-cfg=postgres_tests");
    }
    println!("cargo:rerun-if-env-changed=GRASPLAB_SKIP_WEB_BUILD");
    for input in INPUTS {
        println!("cargo:rerun-if-changed={input}");
    }
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let web = root.join("web-ui");
    let built = web.join("dist/index.html").exists();
    if std::env::var("GRASPLAB_SKIP_WEB_BUILD").is_ok_and(|v| v == "1") {
        if !built {
            println!(
                "cargo:warning=GRASPLAB_SKIP_WEB_BUILD=1 and web-ui/dist is missing: `/` will say how to build the dashboard"
            );
        }
        return;
    }
    if !web.join("package.json").exists() {
        println!("cargo:warning=web-ui/package.json is missing: the binary serves no dashboard");
        return;
    }
    let result = with_lock(&root.join(LOCK_DIR), || build(&web));
    if let Err(problem) = result {
        if built {
            println!("cargo:warning=the dashboard was not rebuilt ({problem}); embedding the existing web-ui/dist");
        } else {
            eprintln!(
                "\nerror: the browser dashboard could not be built: {problem}\n\n\
                 It needs Node.js 20.19 or later with npm (`cd web-ui && npm ci && npm run build`).\n\
                 To build the binary without it, set GRASPLAB_SKIP_WEB_BUILD=1: `/` then says how to build it.\n"
            );
            std::process::exit(1);
        }
    }
}

fn build(web: &Path) -> Result<(), String> {
    if !web.join("node_modules").exists() {
        npm(web, &["ci", "--no-audit", "--no-fund"])?;
    }
    npm(web, &["run", "build"])
}

fn npm(dir: &Path, args: &[&str]) -> Result<(), String> {
    let what = format!("npm {}", args.join(" "));
    let output = Command::new("npm")
        .args(args)
        .current_dir(dir)
        .output()
        .map_err(|e| format!("`{what}` could not start ({e}); is npm installed?"))?;
    if output.status.success() {
        return Ok(());
    }
    // Cargo shows a failed script's output: keep npm's for the reader.
    eprintln!("{}", String::from_utf8_lossy(&output.stdout));
    eprintln!("{}", String::from_utf8_lossy(&output.stderr));
    Err(format!("`{what}` in web-ui failed with {}", output.status))
}

/// Runs `f` holding a lock directory (mkdir is atomic), waiting for another build to finish first.
fn with_lock<T>(lock: &Path, f: impl FnOnce() -> T) -> T {
    loop {
        match std::fs::create_dir(lock) {
            Ok(()) => break,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let stale = std::fs::metadata(lock)
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| SystemTime::now().duration_since(t).unwrap_or_default() > STALE_LOCK);
                if stale {
                    let _ = std::fs::remove_dir(lock);
                } else {
                    std::thread::sleep(Duration::from_millis(500));
                }
            }
            // Cannot lock (read-only tree?): build anyway.
            Err(_) => return f(),
        }
    }
    let out = f();
    let _ = std::fs::remove_dir(lock);
    out
}
