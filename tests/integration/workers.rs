//! Scale-out: `grasplab worker` processes sharing the jobs of one database with a server
//! that runs none itself (`workers = 0`); one search spread over three workers on PostgreSQL with
//! one of them killed with SIGKILL mid-run, and a worker stopped with SIGTERM giving its unit back.

use super::process::{Running, grasplab};
use super::server::{Database, Server, command_line_search, config, example, small_exhaustive_search, wait_done};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

on_both_backends!(
    a_worker_stopped_with_sigterm_gives_its_unit_back_and_exits_promptly,
    a_running_search_switched_to_the_bench_drops_its_simulated_trials_and_proposes_the_next,
);

/// A `grasplab worker` child process.
struct Worker {
    process: Running,
}

impl Worker {
    /// Starts a worker on `db` with one unit at a time on one thread, and waits until it is ready.
    fn start(db: &Database, lease_seconds: u64) -> Worker {
        let mut command = grasplab();
        command
            .args(["worker", "--database-url", &db.url(), "--workers", "1", "--threads", "1", "--poll-ms", "200"])
            .args(["--lease-seconds", &lease_seconds.to_string()])
            .env("RUST_LOG", "info,sqlx=warn");
        let ready = |line: &str| line.contains("worker ready").then_some(());
        let (process, ()) = Running::start(command, ready, "the worker says it is ready");
        Worker { process }
    }

    fn pid(&self) -> u32 {
        self.process.id()
    }

    /// SIGSTOP: the process holds what it holds and commits nothing more, so what the database says
    /// it holds is what a SIGKILL will take from it.
    fn freeze(&self) {
        self.signal("-STOP");
    }

    /// SIGCONT, after [`Worker::freeze`].
    fn thaw(&self) {
        self.signal("-CONT");
    }

    fn signal(&self, signal: &str) {
        let status = std::process::Command::new("kill").args([signal, &self.pid().to_string()]).status();
        assert!(status.expect("kill runs").success(), "the worker takes {signal}");
    }

    /// SIGKILL: no chance to give anything back.
    fn kill(self) {
        self.process.kill();
    }

    /// SIGTERM; returns the exit status and how long the exit took.
    fn terminate(self) -> (std::process::ExitStatus, Duration) {
        let started = Instant::now();
        let status = self.process.terminate();
        (status, started.elapsed())
    }
}

/// The database itself, for what the API does not show (units, leases).
async fn store(db: &Database) -> grasplab::db::Db {
    grasplab::db::Db::connect(&db.url(), 2).await.expect("the database opens")
}

async fn scalar(store: &grasplab::db::Db, sql: &'static str, id: &str) -> i64 {
    sqlx::query_scalar(sql).bind(id).fetch_one(store.pool()).await.expect("the query runs")
}

/// A unit's status and attempt.
async fn unit_state(store: &grasplab::db::Db, unit: &str) -> (String, i64) {
    let query = sqlx::query_as("SELECT status, attempt FROM job_units WHERE id = $1");
    query.bind(unit).fetch_one(store.pool()).await.expect("the query runs")
}

/// The units a worker process holds (their owner names start with its pid).
async fn held_by(store: &grasplab::db::Db, pid: u32) -> Vec<(String, i64)> {
    let rows: Vec<(String, i64)> =
        sqlx::query_as("SELECT id, attempt FROM job_units WHERE status = 'running' AND lease_owner LIKE $1")
            .bind(format!("{pid}-%"))
            .fetch_all(store.pool())
            .await
            .expect("the query runs");
    rows
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(postgres_tests), ignore = "set GRASPLAB_TEST_POSTGRES_URL to run against PostgreSQL")]
async fn three_workers_share_one_search_and_a_sigkilled_one_loses_and_duplicates_no_trial() {
    let db = Database::postgres().await;
    let started = Instant::now();
    let mut c = config(&db.url());
    c.units.workers = 0;
    let server = Server::start_with(c).await;
    let spec = small_exhaustive_search();
    let reference = command_line_search(&spec).await;
    let n = reference["trials"].as_array().unwrap().len() as i64;
    let id = server.submit("searches", &spec).await;
    let store = store(&db).await;
    let mut workers: Vec<Worker> = (0..3).map(|_| Worker::start(&db, 2)).collect();

    // Kill one worker while it holds a trial, once the search is well under way. It is frozen first:
    // a unit it finishes between the look and the kill would otherwise be counted as lost. A frozen
    // process sends nothing more, but a commit it sent just before may still be on its way to the
    // server: the look waits for that to land.
    let victim = workers.remove(1);
    let held = loop {
        let trials = scalar(&store, "SELECT COUNT(*) FROM trials WHERE job_id = $1", &id).await;
        assert!(trials < n, "the search ended before a worker could be killed");
        if trials >= 10 && !held_by(&store, victim.pid()).await.is_empty() {
            victim.freeze();
            tokio::time::sleep(Duration::from_millis(50)).await;
            let held = held_by(&store, victim.pid()).await;
            if !held.is_empty() {
                break held;
            }
            victim.thaw();
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    victim.kill();

    let job = wait_done(&server.client, &server.url(&format!("/api/searches/{id}")), Duration::from_secs(180)).await;
    assert_eq!(job["status"], "completed", "{job}");
    // 0 lost, 0 duplicated: every trial of the command line's once, numbered 1..=n without gaps.
    let count = |sql| scalar(&store, sql, &id);
    assert_eq!(count("SELECT COUNT(*) FROM trials WHERE job_id = $1").await, n);
    assert_eq!(count("SELECT COUNT(DISTINCT strategy) FROM trials WHERE job_id = $1").await, n);
    assert_eq!(count("SELECT MIN(trial_index) FROM trials WHERE job_id = $1").await, 1);
    assert_eq!(count("SELECT MAX(trial_index) FROM trials WHERE job_id = $1").await, n);
    assert!(
        count("SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND kind = 'trial' AND status = 'done'").await >= n
    );
    // The killed worker's unit went back to the queue when its lease expired, and another worker
    // redid just that unit.
    for (unit, attempt) in &held {
        let (status, again) = unit_state(&store, unit).await;
        assert_eq!((status.as_str(), again), ("done", attempt + 1), "unit {unit}");
    }
    assert!(job["attempts"].as_i64().unwrap() >= 2, "the killed worker's unit counts another attempt: {job}");
    // The others finish with the exhaustive optimum, as the command line finds it.
    let result = &job["result"];
    assert_eq!(result["optimum"], reference["optimum"]);
    assert_eq!(result["evaluations"], reference["evaluations"]);
    for w in workers {
        let (status, took) = w.terminate();
        assert!(status.success() && took < Duration::from_secs(5), "{status} after {took:?}");
    }
    eprintln_took("three workers, one killed", started.elapsed());
}

#[allow(clippy::print_stderr)] // how long the scale-out tests take, in the test's output
fn eprintln_took(what: &str, took: Duration) {
    eprintln!("{what}: {:.1} s", took.as_secs_f64());
}

/// A worker stopped with SIGTERM mid-unit stops claiming, gives its unit back and exits at once; on
/// SQLite (a worker beside the server on the same file) and on PostgreSQL.
async fn a_worker_stopped_with_sigterm_gives_its_unit_back_and_exits_promptly(db: Database) {
    let mut c = config(&db.url());
    c.units.workers = 0;
    let server = Server::start_with(c).await;
    // Fig. 11's 65,025 points: 32 units of about a second each on one thread.
    let id = server.submit("regions", &example("fig11-rectangle.json")).await;
    let store = store(&db).await;
    let worker = Worker::start(&db, 30);
    let held = loop {
        let held = held_by(&store, worker.pid()).await;
        if !held.is_empty() {
            break held;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    tokio::time::sleep(Duration::from_millis(200)).await;
    let (status, took) = worker.terminate();
    assert!(status.success(), "{status}");
    assert!(took < Duration::from_secs(5), "the worker took {took:?} to stop");
    for (unit, attempt) in &held {
        let (status, now) = unit_state(&store, unit).await;
        // Queued again with its attempt unchanged (the next claim counts the next), unless it
        // finished just before the signal.
        assert!(status == "queued" || status == "done", "unit {unit} is {status}");
        assert_eq!(now, *attempt);
    }
    assert_eq!(scalar(&store, "SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND status = 'running'", &id).await, 0);
    let job = server.get_json(&format!("/api/regions/{id}")).await;
    assert_eq!(job["status"], "running", "{job}");
    let r = server.client.post(server.url(&format!("/api/regions/{id}/cancel"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(postgres_tests), ignore = "set GRASPLAB_TEST_POSTGRES_URL to run against PostgreSQL")]
async fn two_workers_spread_one_region_and_find_the_command_lines_cells() {
    let db = Database::postgres().await;
    let mut c = config(&db.url());
    c.units.workers = 0;
    let server = Server::start_with(c).await;
    let id = server.submit("regions", &example("table1-a.json")).await;
    let _workers: Vec<Worker> = (0..2).map(|_| Worker::start(&db, 5)).collect();
    let job = wait_done(&server.client, &server.url(&format!("/api/regions/{id}")), Duration::from_secs(120)).await;
    assert_eq!(job["status"], "completed", "{job}");
    // Table I (a): the command line's 1736 permissible points of 14,641, from 8 units.
    assert_eq!((job["result"]["permissible"].as_u64(), job["result"]["total"].as_u64()), (Some(1736), Some(14641)));
    let store = store(&db).await;
    assert_eq!(scalar(&store, "SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND kind = 'points'", &id).await, 8);
}

/// A search switched to bench trials while its simulated trials run drops them (their units are
/// interrupted and cancelled, nothing more is stored) and proposes its next trial to the bench.
async fn a_running_search_switched_to_the_bench_drops_its_simulated_trials_and_proposes_the_next(db: Database) {
    let server = Server::start(&db).await;
    let mut spec = example("fig16-search.json");
    spec["method"] = json!("exhaustive");
    let id = server.submit("searches", &spec).await;
    let trials =
        || async { server.get_json(&format!("/api/searches/{id}/trials?limit=1")).await["total"].as_i64().unwrap() };
    let started = Instant::now();
    while trials().await < 2 {
        assert!(started.elapsed() < Duration::from_secs(60), "no trials");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let (status, _) = server.post_json(&format!("/api/searches/{id}/oracle"), &json!({"oracle": "bench"})).await;
    assert_eq!(status, 202);
    let proposal = loop {
        let r = server.get(&format!("/api/searches/{id}/proposal")).await;
        if r.status().is_success() {
            break r.json::<Value>().await.unwrap();
        }
        assert!(started.elapsed() < Duration::from_secs(60), "no proposal");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let kept = trials().await;
    assert_eq!(proposal["trial_index"].as_i64(), Some(kept + 1));
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(trials().await, kept, "no simulated trial is stored once the bench has the search");
    let store = store(&db).await;
    assert_eq!(scalar(&store, "SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND status = 'running'", &id).await, 0);
    let r = server.client.post(server.url(&format!("/api/searches/{id}/cancel"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
}
