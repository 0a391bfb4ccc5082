//! The HTTP service against a real server on an ephemeral port with a fresh database file per test:
//! specifications, region and search jobs to completion, trials and their pages, bench verification,
//! restarts, SIGKILL mid-job, the bench oracle, errors, OpenAPI and metrics.

use super::server::{
    ChildServer, Database, Server, command_line_search, example, small_exhaustive_search, small_region, wait_done,
};
use serde_json::{Value, json};
use std::collections::{BTreeSet, HashMap};
use std::time::Duration;

pub(super) const JOB_TIMEOUT: Duration = Duration::from_secs(120);

on_both_backends!(
    stored_specifications_are_listed_paged_filtered_and_referenced_by_id,
    invalid_input_gets_problem_json_with_a_pointer_per_field_and_never_a_500,
    a_region_job_reproduces_table_one_a_and_exports_its_cells_and_plot,
    a_search_job_finds_the_papers_optimum_and_pages_its_trials,
    a_search_through_the_api_reports_the_command_lines_trials_whatever_runs_in_parallel,
    the_same_idempotency_key_makes_one_job,
    a_cancelled_search_stops_within_a_trial_and_keeps_its_trials,
    two_regions_compare_cell_by_cell_and_table_one_b_is_table_one_a_less_its_interference,
    everything_stored_is_found_again_after_a_restart,
    a_search_killed_with_sigkill_resumes_on_restart_with_no_trial_lost_or_stored_twice,
    the_openapi_document_served_and_generated_matches_the_committed_file,
    health_and_metrics_report_the_database_the_jobs_and_the_requests,
    finished_jobs_and_verifications_are_deleted_unless_something_depends_on_them,
    specifications_are_created_in_the_shape_jobs_are,
);

pub(super) fn close(a: &Value, b: f64) -> bool {
    a.as_f64().is_some_and(|a| (a - b).abs() <= 1e-9 * b.abs().max(1.0))
}

pub(super) fn assert_paper_optimum(result: &Value) {
    let p = &result["optimum"]["params"];
    // theta_dot = pi/2 as the space writes it: its largest value.
    let theta_dot_max = example("fig16-search.json")["space"]["theta_dot"]["max"].as_f64().unwrap();
    assert!(close(&p["l_dot"], -0.003) && close(&p["theta_dot"], theta_dot_max) && close(&p["l0"], 0.026), "{result}");
    assert!((result["optimum"]["time"].as_f64().unwrap() - 11.0 / 3.0).abs() < 1e-9);
}

/// The job `id` as the list of `collection` shows it.
async fn listed(server: &Server, collection: &str, id: &str) -> Value {
    let page = server.get_json(&format!("/api/{collection}?limit=500")).await;
    let found = page["items"].as_array().unwrap().iter().find(|j| j["id"] == id);
    found.unwrap_or_else(|| panic!("{id} is not listed: {page}")).clone()
}

async fn stored_specifications_are_listed_paged_filtered_and_referenced_by_id(db: Database) {
    let server = Server::start(&db).await;
    let object = json!({"name": "disc 10 mm", "spec": {"shape": "disc", "radius": 0.01}});
    let (status, stored) = server.post_json("/api/objects", &object).await;
    assert_eq!(status, 201, "{stored}");
    for i in 0..3 {
        let (s, _) = server
            .post_json(
                "/api/objects",
                &json!({"name": format!("rectangle {i}"),
            "spec": {"shape": "rectangle", "width": 0.02, "height": 0.01}}),
            )
            .await;
        assert_eq!(s, 201);
    }
    let page = server.get_json("/api/objects?limit=2&offset=1").await;
    assert_eq!((page["total"].as_i64(), page["items"].as_array().unwrap().len()), (Some(4), 2));
    let filtered = server.get_json("/api/objects?name=rectangle").await;
    assert_eq!(filtered["total"], 3);
    let one = server.get_json(&format!("/api/objects/{}", stored["id"].as_str().unwrap())).await;
    assert_eq!(one["spec"]["radius"], 0.01);

    let (_, hand) = server
        .post_json(
            "/api/hands",
            &json!({"name": "chuck, 3 fingers",
        "spec": {"fingers": {"radius": 0.005}, "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03,
        "l_dot": -0.001875, "theta_dot": 0.0}}}),
        )
        .await;
    let (_, ra) = server
        .post_json(
            "/api/error-regions",
            &json!({"name": "R_a",
        "spec": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.01}}),
        )
        .await;
    // Table I (a) by reference gives the same region as Table I (a) written out.
    let by_reference = json!({"object_id": stored["id"], "hand_id": hand["id"], "ra_id": ra["id"],
        "grid": {"x": [-0.02, 0.02], "y": [-0.02, 0.02], "step": 0.001}});
    let a = server.submit("regions", &by_reference).await;
    let b = server.submit("regions", &small_region()).await;
    let ja = server.wait_done(&format!("/api/regions/{a}"), JOB_TIMEOUT).await;
    let jb = server.wait_done(&format!("/api/regions/{b}"), JOB_TIMEOUT).await;
    assert_eq!(ja["status"], "completed", "{ja}");
    assert_eq!(ja["result"]["rows"], jb["result"]["rows"]);
    assert_eq!(ja["result"]["ra_failures"], jb["result"]["ra_failures"]);

    let missing = uuid::Uuid::new_v4();
    let (status, problem) = server.post_json("/api/regions", &json!({"object_id": missing.to_string()})).await;
    assert_eq!(status, 422);
    assert_eq!(problem["errors"][0]["pointer"], "/object_id");
    let r = server
        .client
        .delete(server.url(&format!("/api/objects/{}", stored["id"].as_str().unwrap())))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 204);
    assert_eq!(server.get(&format!("/api/objects/{}", stored["id"].as_str().unwrap())).await.status().as_u16(), 404);
}

async fn invalid_input_gets_problem_json_with_a_pointer_per_field_and_never_a_500(db: Database) {
    let server = Server::start(&db).await;
    let mut scenario = example("fig4-disc.json");
    scenario["object"]["radius"] = json!(-0.01);
    let r = server.post("/api/simulations", &scenario).await;
    assert_eq!(r.status().as_u16(), 422);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let p: Value = r.json().await.unwrap();
    assert_eq!((p["status"].as_u64(), p["title"].as_str()), (Some(422), Some("Unprocessable Entity")));
    assert_eq!(p["errors"][0]["pointer"], "/object/radius");

    let mut unknown = example("table1-a.json");
    unknown["grid"]["stpe"] = json!(0.001);
    let (status, p) = server.post_json("/api/regions", &unknown).await;
    assert_eq!(status, 422);
    assert!(p["errors"][0]["pointer"].as_str().unwrap().starts_with("/grid"), "{p}");

    let r = server.post_text("/api/regions", "text/plain", "{}").await;
    assert_eq!(r.status().as_u16(), 415);
    let r = server.post_text("/api/simulations", "application/json", "{\"object\":").await;
    assert_eq!(r.status().as_u16(), 400, "a body that is not JSON is a bad request");
    assert_eq!(server.get("/api/regions/not-a-uuid").await.status().as_u16(), 404);
    assert_eq!(server.get(&format!("/api/searches/{}", uuid::Uuid::new_v4())).await.status().as_u16(), 404);
    let r = server.get("/api/regions?limit=0&offset=-1").await;
    assert_eq!(r.status().as_u16(), 422);
    let p: Value = r.json().await.unwrap();
    let pointers: BTreeSet<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert_eq!(pointers, BTreeSet::from(["/limit", "/offset"]));
    let r = server.get("/api/no-such-route").await;
    assert_eq!((r.status().as_u16(), r.headers()["content-type"].to_str().unwrap()), (404, "application/problem+json"));
}

async fn a_region_job_reproduces_table_one_a_and_exports_its_cells_and_plot(db: Database) {
    let server = Server::start(&db).await;
    let (id, job) = server.completed("regions", &example("table1-a.json")).await;
    let result = &job["result"];
    // Table I (a): the same 1736 permissible points as the command line finds.
    assert_eq!((result["permissible"].as_u64(), result["total"].as_u64()), (Some(1736), Some(14641)));
    assert!(close(&result["area"], 1736.0 * 0.0005 * 0.0005));
    // Table I: (a) does not absorb the 10 mm R_a; only (d) does.
    assert_eq!(result["ra_covered"], false);
    assert!(!result["ra_failures"].as_array().unwrap().is_empty());
    assert_eq!((job["progress"]["done"].as_i64(), job["progress"]["total"].as_i64()), (Some(14641), Some(14641)));
    let item = listed(&server, "regions", &id).await;
    assert_eq!(item["progress"], job["progress"]);
    // Regression: a list carries summaries: the result's numbers, not its 14,641 cells.
    assert!(result["rows"].is_array() && result["boundary"].is_array());
    assert!(item["result"].get("rows").is_none() && item["result"].get("boundary").is_none(), "{}", item["result"]);
    for field in ["grid", "permissible", "total", "area", "ra_covered", "ra_points", "stats"] {
        assert_eq!(item["result"][field], result[field], "{field}");
    }

    let csv = server.get(&format!("/api/regions/{id}/cells.csv")).await.text().await.unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "x,y,theta,outcome");
    assert_eq!(lines.len(), 14642);
    assert_eq!(lines.iter().filter(|l| l.ends_with(",grasped")).count(), 1736);
    assert_eq!(lines[1], "-0.03,-0.03,0,escaped");

    let r = server.get(&format!("/api/regions/{id}/plot")).await;
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    assert!(r.text().await.unwrap().contains("<svg"));
    let png = server.get(&format!("/api/regions/{id}/plot?format=png")).await.bytes().await.unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    assert_eq!(server.get(&format!("/api/regions/{id}/plot?format=gif")).await.status().as_u16(), 422);
}

async fn a_search_job_finds_the_papers_optimum_and_pages_its_trials(db: Database) {
    let server = Server::start(&db).await;
    let (id, job) = server.completed("searches", &example("fig16-search.json")).await;
    let result = &job["result"];
    assert_paper_optimum(result);
    let n = result["trials"].as_array().unwrap().len();
    assert!(n <= 10, "active search in at most 10 trials, took {n}");
    assert_eq!(job["progress"]["done"].as_u64(), Some(n as u64));
    assert_eq!(job["progress"]["simulations"], result["evaluations"]);
    assert_eq!(job["progress"]["best"]["params"], result["optimum"]["params"]);
    // A completed search's progress adds up (it said done 9 of total 847, the trial budget),
    // and the list says what the detail says.
    assert_eq!(job["progress"]["total"].as_u64(), Some(n as u64), "{}", job["progress"]);
    let item = listed(&server, "searches", &id).await;
    assert_eq!(item["progress"], job["progress"]);
    // Regression: the list leaves the trials out (they are paged below) and keeps the rest.
    assert!(item["result"].get("trials").is_none(), "{}", item["result"]);
    for field in ["method", "optimum", "ties", "evaluations", "certified", "space_size", "ra_points"] {
        assert_eq!(item["result"][field], result[field], "{field}");
    }

    // Pages of stored trials add up to the result's trials, in order.
    let mut paged = Vec::new();
    for offset in (0..n).step_by(3) {
        let page = server.get_json(&format!("/api/searches/{id}/trials?offset={offset}&limit=3")).await;
        assert_eq!(page["total"].as_u64(), Some(n as u64));
        paged.extend(page["items"].as_array().unwrap().iter().cloned());
    }
    assert_eq!(paged.len(), n);
    for (stored, reported) in paged.iter().zip(result["trials"].as_array().unwrap()) {
        assert_eq!(stored["index"], reported["index"]);
        assert_eq!(stored["params"], reported["params"]);
        assert_eq!(stored["feasible"], reported["feasible"]);
        assert_eq!(stored["oracle"], "simulation");
    }
    let feasible = server.get_json(&format!("/api/searches/{id}/trials?feasible=true")).await;
    assert!(feasible["items"].as_array().unwrap().iter().all(|t| t["feasible"] == true));
    let csv = server.get(&format!("/api/searches/{id}/trials.csv")).await.text().await.unwrap();
    assert_eq!(csv.lines().count(), n + 1);
    assert!(csv.starts_with("index,l_dot,theta_dot,l0,feasible,time"));
    for plot in ["plot", "strategy-plot"] {
        let r = server.get(&format!("/api/searches/{id}/{plot}")).await;
        assert_eq!(r.status().as_u16(), 200);
        assert!(r.text().await.unwrap().contains("<svg"));
    }
}

/// Through the API (two workers, as `serve` runs by default) a search reports the method's
/// own trials, in its order, with its `trials_to_optimum` and `evaluations`, as the command line does
/// (Fig. 16: 7 trials for the active search; before, 9 and 8 through the API; noda 23 of 129, before
/// 49 of 125); speculative trials run by the idle worker are reported apart.
async fn a_search_through_the_api_reports_the_command_lines_trials_whatever_runs_in_parallel(db: Database) {
    let server = Server::start(&db).await;
    let mut random = small_exhaustive_search();
    random["method"] = json!("random");
    let mut noda = example("fig16-search.json");
    noda["method"] = json!("noda");
    for spec in [example("fig16-search.json"), noda, random, small_exhaustive_search()] {
        let method = spec["method"].clone();
        let id = server.submit("searches", &spec).await;
        let cli = command_line_search(&spec).await;
        let job = server.wait_done(&format!("/api/searches/{id}"), JOB_TIMEOUT).await;
        assert_eq!(job["status"], "completed", "{method}: {job}");
        let api = &job["result"];
        let sequence = |r: &Value| -> Vec<Value> {
            let trials = r["trials"].as_array().unwrap().iter();
            trials.map(|t| json!([t["index"], t["params"], t["feasible"], t["failures"], t["simulations"]])).collect()
        };
        assert_eq!(sequence(api), sequence(&cli), "{method}: the trials, in order");
        for field in ["trials_to_optimum", "evaluations", "optimum", "ties", "certified", "inferred"] {
            assert_eq!(api[field], cli[field], "{method}: {field}");
        }
        let stored = server.get_json(&format!("/api/searches/{id}/trials?limit=500")).await;
        assert_eq!(stored["total"].as_u64(), Some(sequence(&cli).len() as u64), "{method}");
        assert_eq!(job["progress"]["simulations"], cli["evaluations"], "{method}");
        assert!(job["speculative"]["trials"].as_i64().is_some(), "{method}: {job}");
    }
    if let Value::Array(trials) = &command_line_search(&example("fig16-search.json")).await["trials"] {
        assert_eq!(trials.len(), 7, "the paper's comparison: 7 trials for the active search");
    }
}

async fn the_same_idempotency_key_makes_one_job(db: Database) {
    let server = Server::start(&db).await;
    let post = || {
        server.client.post(server.url("/api/regions")).header("idempotency-key", "run-42").json(&small_region()).send()
    };
    let a: Value = post().await.unwrap().json().await.unwrap();
    let b: Value = post().await.unwrap().json().await.unwrap();
    assert_eq!(a["id"], b["id"]);
    assert_eq!(server.get_json("/api/regions").await["total"], 1);
}

async fn a_cancelled_search_stops_within_a_trial_and_keeps_its_trials(db: Database) {
    let server = Server::start(&db).await;
    let mut spec = example("fig16-search.json");
    spec["method"] = json!("exhaustive");
    let id = server.submit("searches", &spec).await;
    loop {
        let job = server.get_json(&format!("/api/searches/{id}")).await;
        if job["progress"]["done"].as_i64().unwrap_or(0) >= 2 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let r = server.client.post(server.url(&format!("/api/searches/{id}/cancel"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let job = server.wait_done(&format!("/api/searches/{id}"), Duration::from_secs(20)).await;
    assert_eq!(job["status"], "cancelled");
    let kept = server.get_json(&format!("/api/searches/{id}/trials")).await["total"].as_i64().unwrap();
    assert!((2..847).contains(&kept), "{kept} trials kept");
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(server.get_json(&format!("/api/searches/{id}/trials")).await["total"].as_i64(), Some(kept));
}

async fn two_regions_compare_cell_by_cell_and_table_one_b_is_table_one_a_less_its_interference(db: Database) {
    let server = Server::start(&db).await;
    let a = server.submit("regions", &example("table1-a.json")).await;
    let b = server.submit("regions", &example("table1-b.json")).await;
    let ja = server.wait_done(&format!("/api/regions/{a}"), JOB_TIMEOUT).await;
    let jb = server.wait_done(&format!("/api/regions/{b}"), JOB_TIMEOUT).await;
    let cmp = server.get_json(&format!("/api/compare?a={a}&b={b}")).await;
    let c = &cmp["comparison"];
    assert_eq!(c["shared"], 14641);
    let g = &c["agreement"];
    let (tp, fp, fn_) = (
        g["true_positive"].as_u64().unwrap(),
        g["false_positive"].as_u64().unwrap(),
        g["false_negative"].as_u64().unwrap(),
    );
    assert_eq!(cmp["a"]["permissible"], ja["result"]["permissible"]);
    assert_eq!(cmp["b"]["permissible"], jb["result"]["permissible"]);
    // (b) is smaller than (a) (Table I), yet with theta_dot = 0 its fingers run along the same radial
    // lines as (a)'s, only starting closer: wherever neither interferes at the start the outcome is the
    // same, and the permissible poses (b) loses are all poses where its fingers overlap the object.
    assert!(cmp["b"]["permissible"].as_u64() < cmp["a"]["permissible"].as_u64());
    assert_eq!((fp, fn_), (0, 0), "{cmp}");
    assert_eq!(tp, cmp["b"]["permissible"].as_u64().unwrap());
    assert!(c["only_a"].as_array().unwrap().is_empty() && c["only_b"].as_array().unwrap().is_empty());
    let (status, _) = server.post_json("/api/regions", &json!({})).await;
    assert_eq!(status, 422);
    assert_eq!(server.get(&format!("/api/compare?a={a}&b={}", uuid::Uuid::new_v4())).await.status().as_u16(), 422);
}

async fn everything_stored_is_found_again_after_a_restart(db: Database) {
    let server = Server::start(&db).await;
    let (_, object) =
        server.post_json("/api/objects", &json!({"name": "disc", "spec": {"shape": "disc", "radius": 0.01}})).await;
    let (_, simulation) = server.post_json("/api/simulations", &example("fig4-disc.json")).await;
    let region = server.submit("regions", &small_region()).await;
    let search = server.submit("searches", &example("fig16-search.json")).await;
    let region_job = server.wait_done(&format!("/api/regions/{region}"), JOB_TIMEOUT).await;
    let search_job = server.wait_done(&format!("/api/searches/{search}"), JOB_TIMEOUT).await;
    let (_, verification) = server
        .post_json(
            "/api/verifications",
            &json!({"region_id": region,
        "outcomes": [{"x": 0.0, "y": 0.0, "success": true}, {"x": 0.015, "y": 0.0, "success": false}]}),
        )
        .await;
    let trials = server.get_json(&format!("/api/searches/{search}/trials")).await;
    server.stop().await;

    let server = Server::start(&db).await;
    let paths = [
        format!("/api/objects/{}", object["id"].as_str().unwrap()),
        format!("/api/simulations/{}", simulation["id"].as_str().unwrap()),
        format!("/api/verifications/{}", verification["id"].as_str().unwrap()),
    ];
    for path in &paths {
        server.get_json(path).await;
    }
    assert_eq!(server.get_json(&format!("/api/regions/{region}")).await, region_job);
    assert_eq!(server.get_json(&format!("/api/searches/{search}")).await, search_job);
    assert_eq!(server.get_json(&format!("/api/searches/{search}/trials")).await, trials);
    let v = server.get_json(&format!("/api/verifications/{}", verification["id"].as_str().unwrap())).await;
    assert_eq!(v["agreement"], verification["agreement"]);
    assert_eq!(v["agreement"]["true_positive"], 1);
    assert_eq!(v["agreement"]["true_negative"], 1);
}

async fn a_search_killed_with_sigkill_resumes_on_restart_with_no_trial_lost_or_stored_twice(db: Database) {
    let client = db.client().await;
    // A short lease: on PostgreSQL the killed server's unit is taken over when its lease expires.
    let lease = ["--lease-seconds", "3"];
    let server = ChildServer::start_with(&db, &lease);
    let spec = small_exhaustive_search();
    // The command line's answer, which the resumed search must end with; its trials, each one once.
    let cli = command_line_search(&spec).await;
    let n = cli["trials"].as_array().unwrap().len();
    let r = client.post(server.url("/api/searches")).json(&spec).send().await.unwrap();
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    let trials_url = |s: &ChildServer| s.url(&format!("/api/searches/{id}/trials?limit=500"));
    let before = loop {
        let page: Value = client.get(trials_url(&server)).send().await.unwrap().json().await.unwrap();
        let total = page["total"].as_i64().unwrap();
        assert!(total < n as i64, "the search ended before it could be killed");
        if total >= 10 {
            break page;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    server.kill();
    // Whether the kill caught a trial running (it almost always does: planning and storing take
    // milliseconds); that unit is then redone, and the job counts another attempt.
    let caught_running = {
        let store = grasplab::db::Db::connect(&db.url(), 1).await.unwrap();
        let running: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND status = 'running'")
                .bind(&id)
                .fetch_one(store.pool())
                .await
                .unwrap();
        running > 0
    };

    let server = ChildServer::start_with(&db, &lease);
    let job = wait_done(&client, &server.url(&format!("/api/searches/{id}")), JOB_TIMEOUT).await;
    assert_eq!(job["status"], "completed", "{job}");
    if caught_running || !db.is_postgres() {
        assert!(job["attempts"].as_i64().unwrap() >= 2, "the job was taken over: {job}");
    }
    let after: Value = client.get(trials_url(&server)).send().await.unwrap().json().await.unwrap();
    let items = after["items"].as_array().unwrap();
    // Every trial once, numbered 1..=n without gaps, and the trials stored before the kill unchanged.
    assert_eq!(after["total"].as_u64(), Some(n as u64));
    let indices: Vec<u64> = items.iter().map(|t| t["index"].as_u64().unwrap()).collect();
    assert_eq!(indices, (1..=n as u64).collect::<Vec<u64>>());
    let distinct: BTreeSet<String> = items.iter().map(|t| t["params"].to_string()).collect();
    assert_eq!(distinct.len(), n);
    for old in before["items"].as_array().unwrap() {
        assert_eq!(&items[old["index"].as_u64().unwrap() as usize - 1], old);
    }
    // The resumed search ends as an uninterrupted one does: the command line's answer.
    let result = &job["result"];
    assert_eq!(result["optimum"], cli["optimum"]);
    assert_eq!(result["evaluations"], cli["evaluations"]);
    let feasible = |r: &Value| {
        r["trials"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| (t["params"].to_string(), t["feasible"].clone()))
            .collect::<Vec<_>>()
    };
    // Also on a shared database, where the restarted server cannot tell that the killed one is dead
    // and runs other trials speculatively until the killed one's lease expires: the trials are the
    // command line's, in its order.
    assert_eq!(result["trials_to_optimum"], cli["trials_to_optimum"]);
    assert_eq!(feasible(result), feasible(&cli));
    assert!(server.terminate().success(), "SIGTERM stops the server cleanly");
}

async fn the_openapi_document_served_and_generated_matches_the_committed_file(db: Database) {
    let committed = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/openapi.json")).unwrap();
    let generated = grasplab::http::docs::openapi_text(&grasplab::http::openapi());
    assert!(
        generated == committed,
        "api/openapi.json is stale: run `cargo run -- openapi > api/openapi.json` and commit it"
    );
    let server = Server::start(&db).await;
    assert_eq!(server.get("/api/openapi.json").await.text().await.unwrap(), committed);
    let page = server.get("/api/docs").await.text().await.unwrap();
    assert!(page.contains("rapi-doc") && page.contains("/api/openapi.json"));
    let script = server.get("/api/docs/rapidoc-min.js").await;
    assert_eq!(script.status().as_u16(), 200);
    let doc: Value = serde_json::from_str(&committed).unwrap();
    // Regression: client generators and /api/docs need a unique operationId and a summary on
    // every operation (30 shared five names, 20 had no summary).
    let mut ids = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let id = op["operationId"].as_str().unwrap_or_else(|| panic!("{method} {path} has no operationId"));
            assert!(ids.insert(id.to_string()), "{method} {path}: operationId {id} is used twice");
            assert!(op["summary"].as_str().is_some_and(|s| !s.is_empty()), "{method} {path} has no summary");
        }
    }
    for path in [
        "/api/simulations",
        "/api/regions",
        "/api/regions/{id}",
        "/api/searches",
        "/api/searches/{id}",
        "/api/searches/{id}/trials",
        "/api/searches/{id}/cancel",
        "/api/verifications",
        "/livez",
        "/readyz",
        "/metrics",
    ] {
        assert!(doc["paths"].get(path).is_some(), "{path} is documented");
    }
}

async fn health_and_metrics_report_the_database_the_jobs_and_the_requests(db: Database) {
    let server = Server::start(&db).await;
    assert_eq!(server.get_json("/livez").await["status"], "ok");
    assert_eq!(server.get_json("/readyz").await["status"], "ok");
    server.completed("regions", &small_region()).await;
    let text = server.get("/metrics").await.text().await.unwrap();
    let lines: HashMap<&str, &str> = text.lines().filter_map(|l| l.rsplit_once(' ')).collect();
    assert_eq!(lines.get("grasplab_jobs{kind=\"region\",status=\"completed\"}"), Some(&"1"));
    assert_eq!(lines.get("grasplab_jobs{kind=\"search\",status=\"queued\"}"), Some(&"0"));
    assert_eq!(
        lines.get("grasplab_http_requests_total{method=\"POST\",route=\"/api/regions\",status=\"202\"}"),
        Some(&"1")
    );
    let simulations: u64 = lines["grasplab_simulations_total"].parse().unwrap();
    assert!(simulations > 0);
    // The region's lattice ranges and its finishing unit were timed.
    let ranges: u64 = lines["grasplab_unit_duration_seconds_count{kind=\"points\"}"].parse().unwrap();
    assert!(ranges >= 1, "{text}");
    assert_eq!(lines.get("grasplab_unit_duration_seconds_count{kind=\"finish\"}"), Some(&"1"));
}

/// Regression: jobs and verifications could not be deleted; job lists took no `name`.
async fn finished_jobs_and_verifications_are_deleted_unless_something_depends_on_them(db: Database) {
    let server = Server::start(&db).await;
    let mut spec = small_region();
    spec["name"] = json!("table_1 (a)");
    let (status, body) = server.post_json("/api/regions", &spec).await;
    assert_eq!(status, 202, "{body}");
    let region = body["id"].as_str().unwrap().to_string();
    // While it is queued or running it cannot be deleted (unless it finished very fast).
    let r = server.client.delete(server.url(&format!("/api/regions/{region}"))).send().await.unwrap();
    let early = r.status().as_u16();
    assert!(early == 409 || early == 204, "{early}");
    if early == 409 {
        let body: Value = r.json().await.unwrap();
        assert!(body["detail"].as_str().unwrap().contains("cancel it first"), "{body}");
        server.wait_done(&format!("/api/regions/{region}"), JOB_TIMEOUT).await;
        // The same filters on every list: `name` literally.
        for (filter, expected) in [("table_1", 1), ("table_2", 0), ("e_1 (", 1), ("%", 0)] {
            let page = server.get_json(&format!("/api/regions?name={}", filter.replace('%', "%25"))).await;
            assert_eq!(page["total"], expected, "name={filter}: {page}");
        }
        let (status, v) = server
            .post_json(
                "/api/verifications",
                &json!({"region_id": region, "outcomes": [{"x": 0.0, "y": 0.0, "success": true}]}),
            )
            .await;
        assert_eq!(status, 201, "{v}");
        let verification = v["id"].as_str().unwrap().to_string();
        // A verification depends on its region: the region stays.
        let r = server.client.delete(server.url(&format!("/api/regions/{region}"))).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 409);
        let body: Value = r.json().await.unwrap();
        assert!(body["detail"].as_str().unwrap().contains(&verification), "{body}");
        assert_eq!(server.get(&format!("/api/verifications/{verification}")).await.status().as_u16(), 200);
        let r = server.client.delete(server.url(&format!("/api/verifications/{verification}"))).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 204);
        assert_eq!(server.get(&format!("/api/verifications/{verification}")).await.status().as_u16(), 404);
        let r = server.client.delete(server.url(&format!("/api/regions/{region}"))).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 204);
    }
    // Gone with everything it made.
    assert_eq!(server.get(&format!("/api/regions/{region}")).await.status().as_u16(), 404);
    assert_eq!(server.get(&format!("/api/regions/{region}/cells.csv")).await.status().as_u16(), 404);
    let r = server.client.delete(server.url(&format!("/api/regions/{region}"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 404);

    // A finished search goes with its trials.
    let (status, body) = server.post_json("/api/searches", &small_exhaustive_search()).await;
    assert_eq!(status, 202, "{body}");
    let search = body["id"].as_str().unwrap().to_string();
    server.wait_done(&format!("/api/searches/{search}"), JOB_TIMEOUT).await;
    assert_eq!(server.get(&format!("/api/searches/{search}/trials")).await.status().as_u16(), 200);
    let r = server.client.delete(server.url(&format!("/api/searches/{search}"))).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 204);
    assert_eq!(server.get(&format!("/api/searches/{search}/trials")).await.status().as_u16(), 404);
    assert_eq!(server.get_json("/api/searches").await["total"], 0);
    server.stop().await;
}

/// Regression: objects needed `{"name", "spec"}` while regions take `name` beside the spec's own
/// fields. Both create a stored specification now; the older shape stays.
async fn specifications_are_created_in_the_shape_jobs_are(db: Database) {
    let server = Server::start(&db).await;
    let (status, flat) =
        server.post_json("/api/objects", &json!({"name": "disc", "shape": "disc", "radius": 0.01})).await;
    assert_eq!(status, 201, "{flat}");
    let (status, nested) =
        server.post_json("/api/objects", &json!({"name": "disc", "spec": {"shape": "disc", "radius": 0.01}})).await;
    assert_eq!(status, 201, "{nested}");
    assert_eq!((&flat["name"], &flat["spec"]), (&nested["name"], &nested["spec"]));
    // Errors point into the document as sent.
    let (status, body) = server.post_json("/api/objects", &json!({"shape": "disc", "radius": -1})).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/radius", "{body}");
    let (status, body) = server
        .post_json("/api/hands", &json!({"fingers": {"radius": 0.005}, "motion": {"kind": "chuck", "fingers": 0}}))
        .await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/motion/fingers", "{body}");
    let (status, body) = server.post_json("/api/objects", &json!({"name": 7, "shape": "disc", "radius": 0.01})).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/name", "{body}");
    // A stored space, flat: its parameters beside its name.
    let (status, body) = server
        .post_json("/api/spaces", &json!({"name": "fig16", "l0": {"min": 0.02, "max": 0.04, "step": 0.002}}))
        .await;
    assert_eq!(status, 201, "{body}");
    assert_eq!(body["spec"]["l0"]["step"], 0.002);
    server.stop().await;
}
