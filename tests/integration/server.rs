//! A real grasplab server for tests: in this process on an ephemeral port, or as a child process that
//! can be killed with SIGKILL; each with a fresh database file that outlives restarts.

use super::process::{self, Running, grasplab};
use grasplab::config::ServeConfig;
use grasplab::http::Application;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tokio::sync::oneshot;

/// A fresh database, kept until the test ends: a SQLite file in a temporary directory, or a
/// PostgreSQL database of its own, created on the server of `GRASPLAB_TEST_POSTGRES_URL` and dropped
/// at the end.
pub(crate) struct Database {
    dir: tempfile::TempDir,
    postgres: Option<Postgres>,
}

/// A test's own PostgreSQL database.
struct Postgres {
    /// The server's URL as given (its database is where `CREATE DATABASE` runs).
    admin: String,
    name: String,
    url: String,
}

/// The PostgreSQL server the tests may use.
pub(crate) const POSTGRES_URL_VAR: &str = "GRASPLAB_TEST_POSTGRES_URL";

impl Database {
    pub(crate) fn new() -> Self {
        Database { dir: tempfile::tempdir().expect("a temporary directory"), postgres: None }
    }

    /// A fresh PostgreSQL database `grasplab_t_<uuid>` on the server of `GRASPLAB_TEST_POSTGRES_URL`
    /// (e.g. `postgres://127.0.0.1:5432/test`). The tests that call it are `#[ignore]`d (`cfg(postgres_tests)`,
    /// set by `build.rs`) unless the variable was set when they were built; run without it (after a build with
    /// it), the test fails: a test that did not reach PostgreSQL must not pass.
    pub(crate) async fn postgres() -> Self {
        let admin = std::env::var(POSTGRES_URL_VAR).ok().filter(|u| !u.is_empty()).unwrap_or_else(|| {
            panic!("{POSTGRES_URL_VAR} is not set: it names the PostgreSQL server this test runs against")
        });
        let name = format!("grasplab_t_{}", uuid::Uuid::new_v4().simple());
        let mut conn = <sqlx::PgConnection as sqlx::Connection>::connect(&admin)
            .await
            .unwrap_or_else(|e| panic!("{POSTGRES_URL_VAR}={admin} does not answer: {e}"));
        sqlx::raw_sql(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&mut conn)
            .await
            .expect("a test database is created");
        let _ = sqlx::Connection::close(conn).await;
        let url = with_database(&admin, &name);
        let dir = tempfile::tempdir().expect("a temporary directory");
        Database { dir, postgres: Some(Postgres { admin, name, url }) }
    }

    pub(crate) fn path(&self) -> PathBuf {
        self.dir.path().join("grasplab.db")
    }

    pub(crate) fn url(&self) -> String {
        match &self.postgres {
            Some(p) => p.url.clone(),
            None => format!("sqlite://{}", self.path().display()),
        }
    }

    /// Whether this is a PostgreSQL database.
    pub(crate) fn is_postgres(&self) -> bool {
        self.postgres.is_some()
    }

    /// A client with a new write token of this database.
    pub(crate) async fn client(&self) -> reqwest::Client {
        authorized_client(&self.url()).await
    }
}

impl Drop for Database {
    #[allow(clippy::print_stderr)] // a leftover database is worth a line in the test's output
    fn drop(&mut self) {
        let Some(p) = self.postgres.take() else { return };
        // Drop may run on the test's runtime: drop the database from a thread of its own.
        let dropped = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().expect("a runtime");
            runtime.block_on(async {
                let mut conn = <sqlx::PgConnection as sqlx::Connection>::connect(&p.admin).await?;
                sqlx::raw_sql(sqlx::AssertSqlSafe(format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", p.name)))
                    .execute(&mut conn)
                    .await?;
                sqlx::Connection::close(conn).await
            })
        })
        .join();
        if !matches!(dropped, Ok(Ok(()))) {
            eprintln!("the test database could not be dropped: {dropped:?}");
        }
    }
}

/// `url` with its database (the path) replaced by `name`, keeping its query.
fn with_database(url: &str, name: &str) -> String {
    let (base, query) = match url.split_once('?') {
        Some((b, q)) => (b, Some(q)),
        None => (url, None),
    };
    let authority_start = base.find("://").map_or(0, |i| i + 3);
    let host_end = base[authority_start..].find('/').map_or(base.len(), |i| authority_start + i);
    let mut out = format!("{}/{name}", &base[..host_end]);
    if let Some(q) = query {
        out.push('?');
        out.push_str(q);
    }
    out
}

/// A server running in this process.
pub(crate) struct Server {
    pub(crate) base: String,
    pub(crate) client: reqwest::Client,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<anyhow::Result<()>>>,
}

pub(crate) fn config(url: &str) -> ServeConfig {
    let mut c = ServeConfig::local(url);
    c.units.workers = 2;
    c.units.threads = 2;
    c.db_connections = 4;
    // The suite sends requests faster than any person would.
    c.rate_limit = 0;
    c
}

/// A client that sends a new write token of the database at `url` with every request.
pub(crate) async fn authorized_client(url: &str) -> reqwest::Client {
    let db = grasplab::db::Db::connect(url, 1).await.expect("the database opens");
    let token = grasplab::db::tokens::create(&db, "tests", grasplab::db::tokens::Scope::Write)
        .await
        .expect("a token is created");
    let mut headers = reqwest::header::HeaderMap::new();
    let value = format!("Bearer {}", token.secret);
    headers.insert(reqwest::header::AUTHORIZATION, value.parse().expect("a valid header"));
    reqwest::Client::builder().default_headers(headers).build().expect("a client")
}

impl Server {
    /// Starts a server on `db`.
    pub(crate) async fn start(db: &Database) -> Server {
        Server::start_with(config(&db.url())).await
    }

    pub(crate) async fn start_with(config: ServeConfig) -> Server {
        let client = authorized_client(&config.database.database_url).await;
        let app = Application::build(config).await.expect("the server starts");
        let base = format!("http://{}", app.local_addr());
        let (tx, rx) = oneshot::channel::<()>();
        let task = tokio::spawn(app.run_until_stopped(async move {
            let _ = rx.await;
        }));
        Server { base, client, stop: Some(tx), task: Some(task) }
    }

    /// Stops the server as SIGTERM would, and waits until it has.
    pub(crate) async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(task) = self.task.take() {
            task.await.expect("the server task").expect("the server stops cleanly");
        }
    }

    pub(crate) fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub(crate) async fn get(&self, path: &str) -> reqwest::Response {
        self.client.get(self.url(path)).send().await.expect("the server answers")
    }

    pub(crate) async fn get_json(&self, path: &str) -> Value {
        let r = self.get(path).await;
        let status = r.status();
        let body: Value = r.json().await.expect("a JSON body");
        assert!(status.is_success(), "GET {path}: {status} {body}");
        body
    }

    pub(crate) async fn post(&self, path: &str, body: &Value) -> reqwest::Response {
        self.client.post(self.url(path)).json(body).send().await.expect("the server answers")
    }

    /// POSTs and returns (status, JSON body).
    pub(crate) async fn post_json(&self, path: &str, body: &Value) -> (u16, Value) {
        let r = self.post(path, body).await;
        let status = r.status().as_u16();
        (status, r.json().await.expect("a JSON body"))
    }

    /// POSTs `body` as it is, declared as `content_type` (CSV uploads, and bodies that are not what
    /// they claim to be).
    pub(crate) async fn post_text(
        &self,
        path: &str,
        content_type: &str,
        body: impl Into<reqwest::Body>,
    ) -> reqwest::Response {
        let request = self.client.post(self.url(path)).header("content-type", content_type).body(body);
        request.send().await.expect("the server answers")
    }

    /// Creates a job in `collection` (`regions`, `searches`, ...) from `spec`, checks the answer (202, the
    /// job's location, a status the job can have then) and returns the job's id.
    pub(crate) async fn submit(&self, collection: &str, spec: &Value) -> String {
        let r = self.post(&format!("/api/{collection}"), spec).await;
        let status = r.status().as_u16();
        let location = r.headers().get("location").and_then(|l| l.to_str().ok()).map(str::to_string);
        let body: Value = r.json().await.expect("a JSON body");
        assert_eq!(status, 202, "{body}");
        let id = body["id"].as_str().expect("a job id").to_string();
        assert_eq!(location, Some(format!("/api/{collection}/{id}")));
        // The answer reads the stored job again (a retry with the same idempotency key gets the job's
        // status now), so a small job a worker takes at once may have completed by then.
        assert!(["queued", "running", "completed"].contains(&body["status"].as_str().unwrap_or("")), "{body}");
        id
    }

    /// Creates a job in `collection` from `spec` and waits until it has completed: its id and the job.
    pub(crate) async fn completed(&self, collection: &str, spec: &Value) -> (String, Value) {
        let id = self.submit(collection, spec).await;
        let job = self.wait_done(&format!("/api/{collection}/{id}"), Duration::from_secs(120)).await;
        assert_eq!(job["status"], "completed", "{job}");
        (id, job)
    }

    /// Waits until the job at `path` has ended, and returns it.
    pub(crate) async fn wait_done(&self, path: &str, timeout: Duration) -> Value {
        wait_done(&self.client, &self.url(path), timeout).await
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

/// Polls a job until its status is terminal.
pub(crate) async fn wait_done(client: &reqwest::Client, url: &str, timeout: Duration) -> Value {
    let started = Instant::now();
    loop {
        let job: Value = client.get(url).send().await.expect("the server answers").json().await.expect("JSON");
        let status = job["status"].as_str().unwrap_or("").to_string();
        if ["completed", "failed", "cancelled"].contains(&status.as_str()) {
            return job;
        }
        assert!(started.elapsed() < timeout, "{url} still {status} after {timeout:?}: {job}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// A server running as a child process of the `grasplab` binary.
pub(crate) struct ChildServer {
    pub(crate) base: String,
    process: Running,
}

impl ChildServer {
    /// Starts `grasplab serve` on `db` and waits for its `listening on` line.
    pub(crate) fn start(db: &Database) -> ChildServer {
        ChildServer::start_with(db, &[])
    }

    /// Starts `grasplab serve` on `db` with more arguments (they override the defaults given here).
    pub(crate) fn start_with(db: &Database, args: &[&str]) -> ChildServer {
        let mut command = grasplab();
        command
            .args(["serve", "--listen", "127.0.0.1:0", "--database-url", &db.url(), "--workers", "1", "--threads", "2"])
            .args(args)
            .env("RUST_LOG", "warn");
        let listening = |line: &str| line.strip_prefix("listening on ").map(str::to_string);
        let (process, base) = Running::start(command, listening, "the server prints its address");
        ChildServer { base, process }
    }

    pub(crate) fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// SIGKILL: no chance to clean up.
    pub(crate) fn kill(self) {
        self.process.kill();
    }

    /// SIGTERM, then waits for the exit status.
    pub(crate) fn terminate(self) -> std::process::ExitStatus {
        self.process.terminate()
    }
}

/// An example document from `examples/`.
pub(crate) fn example(name: &str) -> Value {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("the example exists")).expect("the example is JSON")
}

/// Table I (a) on a coarser lattice ([-0.02, 0.02]² at 1 mm), for tests that need a region but not its
/// detail.
pub(crate) fn small_region() -> Value {
    let mut spec = example("table1-a.json");
    spec["grid"] = json!({"x": [-0.02, 0.02], "y": [-0.02, 0.02], "step": 0.001});
    spec
}

/// The Fig. 16 problem cut to l_dot in [-0.003, -0.002] and l0 in [0.026, 0.032]: 168 strategies, none
/// failing the geometric pre-check, an exhaustive search of 37 trials (the strategies up to the last one
/// as fast as the certified optimum, in lattice order).
pub(crate) fn small_exhaustive_search() -> Value {
    let mut spec = example("fig16-search.json");
    spec["space"]["l_dot"] = json!({"min": -0.003, "max": -0.002, "step": 0.0002});
    spec["space"]["l0"] = json!({"min": 0.026, "max": 0.032, "step": 0.002});
    spec["method"] = json!("exhaustive");
    spec
}

/// What `grasplab search -` prints for `spec`: the command line's SearchResult.
pub(crate) async fn command_line_search(spec: &Value) -> Value {
    let spec = spec.clone();
    tokio::task::spawn_blocking(move || {
        let (code, result, stderr) = process::reference(&["search", "-"], &spec);
        assert_eq!(code, 0, "grasplab search: {stderr}");
        assert!(result.is_object(), "a SearchResult: {result}");
        result
    })
    .await
    .expect("the search runs")
}
