//! The crash test: a search of 100 trials while the server is killed with SIGKILL twenty times at
//! random moments; after the last restart every trial is stored exactly once and equals the trial of
//! an uninterrupted run (the command line's, on the same deterministic specification).

use super::server::{ChildServer, Database, example, wait_done};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

const KILLS: usize = 20;
const TRIALS: usize = 100;

/// A seeded random search of the Fig. 16 problem cut to its first 100 trials, on a finer R_a lattice
/// so that a trial takes long enough to be interrupted. Not the exhaustive search: it now stops once
/// its optimum is certified, after 67 trials, and the random order certifies far later than 100.
fn spec() -> Value {
    let mut spec = example("fig16-search.json");
    spec["method"] = json!("random");
    spec["max_trials"] = json!(TRIALS);
    spec["grid_step"] = json!(0.00025);
    spec
}

/// What must not change between runs: everything but the wall time.
fn essence(t: &Value) -> Value {
    json!([t["index"], t["params"], t["feasible"], t["time"], t["failed_points"], t["failures"], t["simulations"]])
}

/// A small deterministic generator for the kill moments (xorshift64*).
struct Moments(u64);

impl Moments {
    fn next_ms(&mut self, max: u64) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) % max
    }
}

async fn done(client: &reqwest::Client, url: &str) -> (String, i64) {
    let job: Value = client.get(url).send().await.expect("answers").json().await.expect("JSON");
    (job["status"].as_str().unwrap_or("").to_string(), job["progress"]["done"].as_i64().unwrap_or(0))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twenty_sigkills_during_a_100_trial_search_lose_and_duplicate_nothing() {
    let spec = spec();
    let reference = {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("spec.json");
        std::fs::write(&path, spec.to_string()).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_grasplab"))
            .args(["search", path.to_str().unwrap()])
            .output()
            .expect("grasplab search runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let result: Value = serde_json::from_slice(&out.stdout).unwrap();
        result["trials"].as_array().unwrap().iter().map(essence).collect::<Vec<_>>()
    };
    assert_eq!(reference.len(), TRIALS);

    let db = Database::new();
    let client = db.client().await;
    let mut server = ChildServer::start(&db);
    let r = client.post(server.url("/api/searches")).json(&spec).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    let job_path = format!("/api/searches/{id}");

    let mut moments = Moments(0x9e37_79b9_7f4a_7c15);
    let mut kills_while_running = 0;
    for kill in 0..KILLS {
        // Kill only while trials run: after this life has stored a trial of its own, at a random
        // moment within the next 400 ms (mid-trial or mid-write).
        let (_, before) = done(&client, &server.url(&job_path)).await;
        let started = Instant::now();
        loop {
            let (status, now) = done(&client, &server.url(&job_path)).await;
            if status == "completed" || now > before {
                break;
            }
            assert!(started.elapsed() < Duration::from_secs(120), "kill {kill}: no progress from {before}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        tokio::time::sleep(Duration::from_millis(moments.next_ms(400))).await;
        let (status, _) = done(&client, &server.url(&job_path)).await;
        if status == "running" {
            kills_while_running += 1;
        }
        server.kill();
        server = ChildServer::start(&db);
    }
    let job = wait_done(&client, &server.url(&job_path), Duration::from_secs(300)).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert!(kills_while_running >= KILLS - 2, "only {kills_while_running} kills hit a running search");

    let page: Value =
        client.get(server.url(&format!("{job_path}/trials?limit=500"))).send().await.unwrap().json().await.unwrap();
    let mut stored: BTreeMap<i64, Vec<Value>> = BTreeMap::new();
    for t in page["items"].as_array().unwrap() {
        stored.entry(t["index"].as_i64().unwrap()).or_default().push(essence(t));
    }
    let duplicated: Vec<i64> = stored.iter().filter(|(_, v)| v.len() > 1).map(|(k, _)| *k).collect();
    let lost: Vec<usize> = (1..=TRIALS).filter(|i| !stored.contains_key(&(*i as i64))).collect();
    assert!(duplicated.is_empty(), "duplicated trials {duplicated:?}");
    assert!(lost.is_empty(), "lost trials {lost:?}");
    for (i, expected) in reference.iter().enumerate() {
        assert_eq!(&stored[&(i as i64 + 1)][0], expected, "trial {} differs from an uninterrupted run", i + 1);
    }
    assert_eq!(job["result"]["trials"].as_array().map(Vec::len), Some(TRIALS));
}
