//! Reliability and security at the edge: API tokens, limits on bodies, time and job cost, rate limits,
//! CORS, request ids, concurrent writers on SQLite, idempotent retries and a graceful SIGTERM.

use super::process::run as grasplab;
use super::server::{ChildServer, Database, Server, config, example, small_region, wait_done};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// `grasplab token create`'s token (stdout, one line).
fn create_token(db: &Database, scope: &str) -> String {
    let out = grasplab(&["token", "--database-url", &db.url(), "create", "--name", "test", "--scope", scope], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let token = String::from_utf8(out.stdout).unwrap().trim().to_string();
    assert!(token.starts_with("glt_") && token.len() == 4 + 8 + 43, "{token}");
    token
}

async fn object_count(server: &Server) -> i64 {
    server.get_json("/api/objects").await["total"].as_i64().unwrap()
}

fn problem_status(body: &Value) -> u16 {
    body["status"].as_u64().unwrap_or(0) as u16
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn writes_need_a_write_token_and_a_refusal_changes_nothing() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let anonymous = reqwest::Client::new();
    let object = json!({"name": "disc", "spec": {"shape": "disc", "radius": 0.01}});
    let r = anonymous.post(server.url("/api/objects")).json(&object).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 401);
    assert_eq!(r.headers()["www-authenticate"], "Bearer");
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let garbage = anonymous.post(server.url("/api/objects")).bearer_auth("glt_not-a-token").json(&object);
    assert_eq!(garbage.send().await.unwrap().status().as_u16(), 401);

    let reader = create_token(&db, "read");
    let r = anonymous.post(server.url("/api/objects")).bearer_auth(&reader).json(&object).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 403);
    assert_eq!(object_count(&server).await, 0, "refused writes store nothing");
    // Reads are open by default; a read token reads.
    let r = anonymous.get(server.url("/api/objects")).bearer_auth(&reader).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200);

    let writer = create_token(&db, "write");
    let r = anonymous.post(server.url("/api/objects")).bearer_auth(&writer).json(&object).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 201);
    assert_eq!(object_count(&server).await, 1);

    let list = grasplab(&["token", "--database-url", &db.url(), "list"], "");
    let listed = String::from_utf8(list.stdout).unwrap();
    assert!(!listed.contains(&writer), "a listing never shows a secret");
    let prefix = &writer[..12];
    assert!(listed.contains(prefix), "{listed}");
    let revoke = grasplab(&["token", "--database-url", &db.url(), "revoke", prefix], "");
    assert!(revoke.status.success());
    let r = anonymous.post(server.url("/api/objects")).bearer_auth(&writer).json(&object).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 401, "a revoked token is refused at once");
    assert_eq!(object_count(&server).await, 1);
    let again = grasplab(&["token", "--database-url", &db.url(), "revoke", prefix], "");
    assert_eq!(again.status.code(), Some(1), "revoking twice is an error");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_auth_on_reads_only_health_and_docs_stay_open() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.auth = grasplab::config::AuthMode::All;
    let server = Server::start_with(c).await;
    let anonymous = reqwest::Client::new();
    for (path, expected) in
        [("/api/objects", 401), ("/metrics", 401), ("/livez", 200), ("/readyz", 200), ("/api/openapi.json", 200)]
    {
        let r = anonymous.get(server.url(path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), expected, "{path}");
    }
    assert_eq!(server.get("/api/objects").await.status().as_u16(), 200, "the suite's token reads");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn oversized_bodies_get_413_and_costly_jobs_422_before_anything_is_queued() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.max_body_bytes = 64 * 1024;
    c.max_job_cost = 10_000;
    let server = Server::start_with(c).await;
    let big = json!({"name": "x".repeat(100_000), "spec": {"shape": "disc", "radius": 0.01}});
    let (status, body) = server.post_json("/api/objects", &big).await;
    assert_eq!((status, problem_status(&body)), (413, 413), "{body}");

    let mut region = example("table1-a.json");
    region["grid"] = json!({"x": [-0.03, 0.03], "y": [-0.03, 0.03], "step": 0.0005});
    let (status, body) = server.post_json("/api/regions", &region).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/lattice", "{body}");
    assert!(body["errors"][0]["message"].as_str().unwrap().contains("14641"), "{body}");
    let (status, body) = server.post_json("/api/searches", &example("fig16-search.json")).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/space");
    assert_eq!(server.get_json("/api/regions").await["total"], 0);
    assert_eq!(server.get_json("/api/searches").await["total"], 0);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_past_the_time_limit_gets_408() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (id, _) = server.completed("regions", &small_region()).await;
    server.stop().await;

    // Rendering Fig. 9 as a PNG takes far longer than 2 ms.
    let mut c = config(&db.url());
    c.request_timeout_seconds = 0.002;
    let server = Server::start_with(c).await;
    let r = server.get(&format!("/api/regions/{id}/plot?format=png")).await;
    assert_eq!(r.status().as_u16(), 408);
    let body: Value = r.json().await.unwrap();
    assert_eq!(problem_status(&body), 408, "{body}");
    assert_eq!(server.get("/livez").await.status().as_u16(), 200, "the service still answers");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_over_its_rate_gets_429_with_retry_after() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.rate_limit = 1;
    c.rate_burst = 5;
    let server = Server::start_with(c).await;
    let mut limited = 0;
    for i in 0..12 {
        let r = server.get("/api/objects").await;
        match r.status().as_u16() {
            200 => assert!(i < 7, "request {i} passed a burst of 5 at 1/s"),
            429 => {
                limited += 1;
                let retry: u64 = r.headers()["retry-after"].to_str().unwrap().parse().unwrap();
                assert!((1..=2).contains(&retry), "Retry-After {retry}");
                let body: Value = r.json().await.unwrap();
                assert_eq!(problem_status(&body), 429);
            }
            other => panic!("status {other}"),
        }
    }
    assert!(limited >= 5, "only {limited} of 12 requests were limited");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_answers_exactly_the_configured_origins_and_requests_carry_an_id() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.cors_origins = vec!["https://lab.example".into()];
    let server = Server::start_with(c).await;
    let client = reqwest::Client::new();
    let preflight = client
        .request(reqwest::Method::OPTIONS, server.url("/api/objects"))
        .header("origin", "https://lab.example")
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "authorization,content-type")
        .send()
        .await
        .unwrap();
    assert!(preflight.status().is_success(), "{}", preflight.status());
    assert_eq!(preflight.headers()["access-control-allow-origin"], "https://lab.example");
    let other = client.get(server.url("/api/objects")).header("origin", "https://evil.example").send().await.unwrap();
    assert!(other.headers().get("access-control-allow-origin").is_none());

    let r = client.get(server.url("/api/objects")).send().await.unwrap();
    let id = r.headers()["x-request-id"].to_str().unwrap();
    assert!(uuid::Uuid::parse_str(id).is_ok(), "{id}");
    let r = client.get(server.url("/api/objects")).header("x-request-id", "trace-7").send().await.unwrap();
    assert_eq!(r.headers()["x-request-id"], "trace-7", "a caller's id is kept");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn sixteen_concurrent_writers_on_sqlite_never_see_a_locked_database() {
    let db = Database::new();
    let server = std::sync::Arc::new(Server::start(&db).await);
    // A region job writes its grid meanwhile.
    let (status, _) = server.post_json("/api/regions", &small_region()).await;
    assert_eq!(status, 202);
    let mut tasks = Vec::new();
    for w in 0..16 {
        let server = server.clone();
        tasks.push(tokio::spawn(async move {
            let mut failures = Vec::new();
            for i in 0..20 {
                let object = json!({"name": format!("w{w}-{i}"), "spec": {"shape": "disc", "radius": 0.01}});
                let (status, body) = server.post_json("/api/objects", &object).await;
                if status != 201 {
                    failures.push(format!("{status} {body}"));
                }
            }
            failures
        }));
    }
    let mut failures = Vec::new();
    for t in tasks {
        failures.extend(t.await.unwrap());
    }
    assert!(failures.is_empty(), "{failures:?}");
    assert_eq!(object_count(&server).await, 320);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_same_idempotency_key_sent_ten_times_at_once_makes_one_job() {
    let db = Database::new();
    let server = std::sync::Arc::new(Server::start(&db).await);
    let mut region = example("table1-a.json");
    region["grid"] = json!({"x": [-0.01, 0.01], "y": [-0.01, 0.01], "step": 0.002});
    let mut tasks = Vec::new();
    for _ in 0..10 {
        let (server, region) = (server.clone(), region.clone());
        tasks.push(tokio::spawn(async move {
            let r = server
                .client
                .post(server.url("/api/regions"))
                .header("idempotency-key", "bench-run-9")
                .json(&region)
                .send()
                .await
                .unwrap();
            assert_eq!(r.status().as_u16(), 202);
            r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string()
        }));
    }
    let mut ids = std::collections::BTreeSet::new();
    for t in tasks {
        ids.insert(t.await.unwrap());
    }
    assert_eq!(ids.len(), 1, "{ids:?}");
    assert_eq!(server.get_json("/api/regions").await["total"], 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_stops_within_30_s_and_the_next_start_finishes_the_job() {
    let db = Database::new();
    let client = db.client().await;
    let server = ChildServer::start(&db);
    // The random search tries 590 strategies before its optimum is certified: 150 stop it first.
    let mut spec = example("fig16-search.json");
    spec["method"] = json!("random");
    spec["max_trials"] = json!(150);
    let r = client.post(server.url("/api/searches")).json(&spec).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    let job_url = |s: &ChildServer| s.url(&format!("/api/searches/{id}"));
    // Wait until it runs and has stored a few trials.
    let started = Instant::now();
    loop {
        let job: Value = client.get(job_url(&server)).send().await.unwrap().json().await.unwrap();
        if job["progress"]["done"].as_i64().unwrap_or(0) >= 3 {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "{job}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let stopping = Instant::now();
    let status = server.terminate();
    assert!(stopping.elapsed() < Duration::from_secs(30), "took {:?}", stopping.elapsed());
    assert!(status.success(), "{status:?}");

    let server = ChildServer::start(&db);
    let job = wait_done(&client, &job_url(&server), Duration::from_secs(300)).await;
    assert_eq!(job["status"], "completed", "{job}");
    let trials: Value = client
        .get(server.url(&format!("/api/searches/{id}/trials?limit=500")))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let indexes: Vec<i64> = trials["items"].as_array().unwrap().iter().map(|t| t["index"].as_i64().unwrap()).collect();
    let unique: std::collections::BTreeSet<i64> = indexes.iter().copied().collect();
    assert_eq!(unique.len(), indexes.len(), "no trial stored twice");
    assert_eq!(indexes.len(), 150);
}
