//! Work that outlives its request, data that must not vanish, lists that stay small: a timed-out
//! request stops its simulation at the next step, an optimum is computed once as part of its job, a
//! verification and the delete of its region serialise, lists carry summaries, and the smaller
//! checks (stored hands, name filters, support scales). Each test keeps the input that broke it.

use super::server::{Database, Server, config, example, small_region};
use serde_json::{Value, json};

/// A single simulation that runs for seconds: a disc turned by sixteen 1 mm fingers with friction 0.3
/// at 1000 rad/s, closing at 0.1 mm/s at a 1 µs step, on eight feet (every step a frictional pushing
/// problem over the feet, up to the 200,000-step cap: about 6 s in the test profile).
pub(crate) fn slow_scenario() -> Value {
    json!({
        "object": {"shape": "disc", "radius": 0.01},
        "fingers": {"radius": 0.001, "friction": 0.3},
        "motion": {"kind": "chuck", "fingers": 16, "l0": 0.03, "l_dot": -0.0001, "theta_dot": 1000.0},
        "support": {"mu": 0.3, "mass": 0.0195, "gravity": 9.81, "pressure": {"kind": "points", "points": [
            [0.007643, 0.002364, 1.0], [0.003732, 0.007076, 2.0], [-0.002364, 0.007643, 3.0],
            [-0.007076, 0.003732, 4.0], [-0.007643, -0.002364, 5.0], [-0.003732, -0.007076, 6.0],
            [0.002364, -0.007643, 7.0], [0.007076, -0.003732, 8.0]]}},
        "initial_pose": {"x": 0.0015, "y": 0.0005, "theta": 0.0},
        "dt": 0.000001
    })
}

/// Table I (a)'s scenario with an initial pose: a Fig. 4 simulation, milliseconds.
fn quick_scenario() -> Value {
    let mut s = example("table1-a.json");
    let m = s.as_object_mut().unwrap();
    m.remove("grid");
    m.remove("ra");
    m.insert("initial_pose".into(), json!({"x": 0.004, "y": 0.003, "theta": 0.0}));
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_timed_out_simulation_stops_at_its_next_step_and_frees_its_permit() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.request_timeout_seconds = 2.0;
    c.request_computations = 1;
    let server = Server::start_with(c).await;
    let (status, body) = server.post_json("/api/simulations", &slow_scenario()).await;
    assert_eq!(status, 408, "{body}");
    // The one request permit was held by the timed-out simulation for tens of seconds more: this
    // Fig. 4 simulation waited for it past its own deadline.
    let (status, body) = server.post_json("/api/simulations", &quick_scenario()).await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["outcome"], "grasped", "{body}");
    server.stop().await;
}

/// A region whose poses are each a costly simulation: sixteen fingers spinning at 1000 rad/s about
/// a disc, on a 5 × 5 lattice (quick to compute as a region), checked by `n` × `n` bench poses
/// between its lattice points, each simulated on its own.
pub(crate) fn costly_verification_region() -> Value {
    json!({
        "object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.001},
        "motion": {"kind": "chuck", "fingers": 16, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 1000.0},
        "grid": {"x": [-0.002, 0.002], "y": [-0.002, 0.002], "step": 0.001}
    })
}

pub(crate) fn off_lattice_poses(n: usize) -> Vec<Value> {
    let step = 0.004 / n as f64;
    (0..n * n)
        .map(|i| {
            let (a, b) = ((i % n) as f64, (i / n) as f64);
            json!({"x": -0.002 + (a + 0.37) * step, "y": -0.002 + (b + 0.61) * step, "success": true})
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_timed_out_verification_stops_between_poses_and_frees_its_permit() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (id, job) = server.completed("regions", &costly_verification_region()).await;
    assert_eq!(job["status"], "completed", "{job}");
    server.stop().await;

    let mut c = config(&db.url());
    c.request_timeout_seconds = 2.0;
    c.request_computations = 1;
    let server = Server::start_with(c).await;
    // 22,500 poses off the lattice kept a core busy for minutes after the 408.
    let body = json!({"region_id": id, "outcomes": off_lattice_poses(150)});
    let (status, answer) = server.post_json("/api/verifications", &body).await;
    assert_eq!(status, 408, "{answer}");
    let (status, answer) = server.post_json("/api/simulations", &quick_scenario()).await;
    assert_eq!(status, 200, "{answer}");
    server.stop().await;
}

/// The Fig. 16 problem with theta_dot fixed: every optimum is unique (no tie-break measures it).
fn untied_search() -> Value {
    let mut spec = example("fig16-search.json");
    spec["motion"]["theta_dot"] = json!(std::f64::consts::FRAC_PI_4);
    spec["space"].as_object_mut().unwrap().remove("theta_dot");
    spec["space"]["l_dot"] = json!({"min": -0.003, "max": -0.002, "step": 0.0005});
    spec["space"]["l0"] = json!({"min": 0.026, "max": 0.03, "step": 0.002});
    spec["method"] = json!("exhaustive");
    spec
}

async fn optimum_grids(db: &Database, job: &str) -> i64 {
    let pool = sqlx::SqlitePool::connect(&db.url()).await.expect("the database opens");
    sqlx::query_scalar("SELECT COUNT(*) FROM grids WHERE job_id = $1 AND strategy >= 0")
        .bind(job)
        .fetch_one(&pool)
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_search_computes_its_optimum_r_g_once_as_its_last_unit() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (id, job) = server.completed("searches", &untied_search()).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert_eq!(job["result"]["ties"].as_array().map(Vec::len), Some(1), "{job}");
    // Stored by the job itself, before anyone asked: every GET reads it (30 s and 650 MB a GET
    // before, for an optimum too large to compute within the request time).
    assert_eq!(optimum_grids(&db, &id).await, 1);
    let mut reads = tokio::task::JoinSet::new();
    for _ in 0..8 {
        let (client, url) = (server.client.clone(), server.url(&format!("/api/searches/{id}/optimum")));
        reads.spawn(async move { client.get(url).send().await.unwrap().json::<Value>().await.unwrap() });
    }
    let optima = reads.join_all().await;
    for o in &optima {
        assert_eq!(o["region"]["permissible"], optima[0]["region"]["permissible"], "{o}");
        assert!(o["region"]["permissible"].as_u64().unwrap() > 0, "{o}");
    }
    assert_eq!(optimum_grids(&db, &id).await, 1);
    // The command line's result is the service's.
    let cli = super::server::command_line_search(&untied_search()).await;
    assert_eq!(cli["optimum"], job["result"]["optimum"]);
    assert_eq!(cli["evaluations"], job["result"]["evaluations"]);
    server.stop().await;
}

async fn race_verification_and_delete(db: Database) {
    let server = Server::start(&db).await;
    let mut outcomes = Vec::new();
    for run in 0..20 {
        let (region, _) = server.completed("regions", &small_region()).await;
        let body = json!({"region_id": region, "outcomes": [{"x": 0.0, "y": 0.0, "success": true}]});
        let post = server.post_json("/api/verifications", &body);
        let delete = server.client.delete(server.url(&format!("/api/regions/{region}"))).send();
        let ((created, v), deleted) = tokio::join!(post, delete);
        let deleted = deleted.unwrap().status().as_u16();
        match (created, deleted) {
            // The verification went first: it is stored, and the region stays.
            (201, 409) => {
                let id = v["id"].as_str().unwrap();
                let got = server.get(&format!("/api/verifications/{id}")).await.status().as_u16();
                assert_eq!(got, 200, "run {run}: a verification answered 201 is gone");
            }
            // The delete went first: nothing is stored.
            (404, 204) => {}
            other => panic!("run {run}: verification {} and delete {}: {v}", other.0, other.1),
        }
        outcomes.push((created, deleted));
    }
    assert!(!outcomes.is_empty());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_region_list_carries_counts_not_failing_points_or_probabilities() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let mut spec = small_region();
    spec["ra"]["radius"] = json!(0.015);
    spec["model_set"] = json!({"finger_friction": [0.0, 0.1]});
    let (id, job) = server.completed("regions", &spec).await;
    assert_eq!(job["status"], "completed", "{job}");
    let failures = job["result"]["ra_failures"].as_array().expect("the job lists its failures").len();
    assert!(failures > 0, "{job}");
    let page = server.get_json("/api/regions").await;
    let item = &page["items"][0];
    assert_eq!(item["id"], id.as_str());
    assert_eq!(item["result"]["ra_failures"], json!(failures), "{item}");
    assert!(item["result"]["model_set"]["success_probability"].is_null(), "{item}");
    assert_eq!(item["result"]["model_set"]["permissible"], job["result"]["model_set"]["permissible"]);
    assert!(item["result"].get("rows").is_none(), "{item}");
    assert_eq!(item["result"]["permissible"], job["result"]["permissible"]);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_hand_is_checked_as_the_documents_that_use_it() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let hand = |radius: f64, l_dot: f64| {
        json!({"name": "h", "spec": {"fingers": {"radius": radius},
            "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": l_dot, "theta_dot": 0.0}}})
    };
    for (radius, l_dot, pointer) in [
        (1e-300, -0.001, "/spec/fingers/radius"),
        (1e-7, -0.001, "/spec/fingers/radius"),
        (0.005, -1e-9, "/spec/motion/l_dot"),
    ] {
        let (status, body) = server.post_json("/api/hands", &hand(radius, l_dot)).await;
        assert_eq!(status, 422, "{radius} {l_dot}: {body}");
        assert!(body["errors"].as_array().unwrap().iter().any(|e| e["pointer"] == pointer), "{body}");
    }
    let (status, body) = server.post_json("/api/hands", &hand(0.005, -0.001875)).await;
    assert_eq!(status, 201, "{body}");
    server.stop().await;
}

async fn name_filters_ignore_the_case_of_letters(db: Database) {
    let server = Server::start(&db).await;
    let (status, _) = server
        .post_json("/api/objects", &json!({"name": "Washer M6", "spec": {"shape": "disc", "radius": 0.01}}))
        .await;
    assert_eq!(status, 201);
    for filter in ["washer", "WASHER", "Washer m6"] {
        let page = server.get_json(&format!("/api/objects?name={}", filter.replace(' ', "%20"))).await;
        assert_eq!(page["total"], 1, "name={filter}: {page}");
    }
    let mut spec = small_region();
    spec["name"] = json!("Table I (a)");
    server.submit("regions", &spec).await;
    let page = server.get_json("/api/regions?name=table%20i").await;
    assert_eq!(page["total"], 1, "{page}");
    server.stop().await;
}

on_both_backends!(race_verification_and_delete, name_filters_ignore_the_case_of_letters);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn support_scales_are_bounded_so_that_every_force_is_a_number() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let mut s = quick_scenario();
    s["support"] = json!({"mu": 1e308, "mass": 1e308});
    let (status, body) = server.post_json("/api/simulations?trajectory=true", &s).await;
    assert_eq!(status, 422, "{body}");
    let pointers: Vec<&str> = body["errors"].as_array().unwrap().iter().filter_map(|e| e["pointer"].as_str()).collect();
    assert!(pointers.contains(&"/support/mu") && pointers.contains(&"/support/mass"), "{body}");
    s["support"] = json!({"mu": 100.0, "mass": 1e4, "gravity": 1e3});
    let (status, body) = server.post_json("/api/simulations?trajectory=true", &s).await;
    assert_eq!(status, 200, "{body}");
    for p in body["trajectory"].as_array().unwrap() {
        for c in p["contacts"].as_array().unwrap() {
            assert!(c["force"].is_number(), "{c}");
        }
    }
    server.stop().await;
}

/// How long a test's jobs may take (the debug build, on a shared machine).
const JOB_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(180);

/// A calibration of the normal fingertips over `n` × `n` bench trials about the goal (each trial a
/// simulation per profile step: a second or so of work).
fn calibration(n: usize) -> Value {
    let mut spec = example("calibrate-normal-tips.json");
    let at = |k: usize| -0.004 + 0.008 * k as f64 / (n - 1) as f64;
    let bench: Vec<Value> = (0..n * n)
        .map(|k| {
            let (x, y) = (at(k % n), at(k / n));
            json!({"x": x, "y": y, "success": x * x + y * y < 9e-6})
        })
        .collect();
    spec["bench"] = json!(bench);
    spec["fit"]["finger_friction"]["steps"] = json!(11);
    spec
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_region_queued_behind_ten_calibrations_runs_beside_them_and_a_simulation_is_answered() {
    let db = Database::new();
    // Everything is queued first, with no worker, so that the order is the queue's alone.
    let mut c = config(&db.url());
    c.units.workers = 0;
    let server = Server::start_with(c).await;
    let mut calibrations = Vec::new();
    for _ in 0..10 {
        let r = server.post("/api/calibrations", &calibration(5)).await;
        assert_eq!(r.status().as_u16(), 202);
        calibrations.push(r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string());
    }
    let region = server.submit("regions", &small_region()).await;
    server.stop().await;

    let server = Server::start(&db).await;
    // An interactive request keeps its capacity while the job units run.
    let mut fig4 = example("fig4-disc.json");
    fig4["dt"] = json!(0.001);
    let (status, body) = server.post_json("/api/simulations", &fig4).await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["outcome"], "grasped", "{body}");
    let region = server.wait_done(&format!("/api/regions/{region}"), JOB_TIMEOUT).await;
    assert_eq!(region["status"], "completed", "{region}");
    let mut finished = Vec::new();
    for id in &calibrations {
        let job = server.wait_done(&format!("/api/calibrations/{id}"), JOB_TIMEOUT).await;
        assert_eq!(job["status"], "completed", "{job}");
        finished.push(job["finished_at"].as_str().unwrap().to_string());
    }
    // Planned oldest first, the region started after nine of the ten calibrations had finished;
    // now a worker plans it beside the first ones (a kind with no job running goes first).
    let started = region["started_at"].as_str().unwrap();
    let before = finished.iter().filter(|f| f.as_str() <= started).count();
    assert!(before < 5, "{before} calibrations finished before the region started at {started}: {finished:?}");
    server.stop().await;
}

/// A search answered at the bench whose first trial is feasible: it runs (waiting for the bench),
/// and its optimum's R_g is computed for the requests that ask.
async fn running_search_with_an_optimum(server: &Server) -> String {
    let mut spec = super::server::small_exhaustive_search();
    spec["oracle"] = json!("bench");
    // A finer lattice, so that the R_g takes the first request long enough for the others to join.
    spec["grid_step"] = json!(0.00025);
    let id = server.submit("searches", &spec).await;
    let proposal = loop {
        let r = server.get(&format!("/api/searches/{id}/proposal")).await;
        if r.status().is_success() {
            break r.json::<Value>().await.unwrap();
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    };
    let outcomes: Vec<Value> =
        proposal["points"].as_array().unwrap().iter().map(|p| json!({"x": p[0], "y": p[1], "success": true})).collect();
    let (status, trial) = server
        .post_json(&format!("/api/searches/{id}/bench-trials"), &json!({"trial_index": 1, "outcomes": outcomes}))
        .await;
    assert_eq!(status, 201, "{trial}");
    assert_eq!(trial["feasible"], true, "{trial}");
    id
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn eight_concurrent_first_reads_of_a_running_searchs_optimum_compute_it_once() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let id = running_search_with_an_optimum(&server).await;
    let job = server.get_json(&format!("/api/searches/{id}")).await;
    assert!(["queued", "running"].contains(&job["status"].as_str().unwrap()), "the search still runs: {job}");
    let computed = || async {
        let text = server.get("/metrics").await.text().await.unwrap();
        let line = text.lines().find(|l| l.starts_with("grasplab_optimum_computations_total ")).map(str::to_string);
        line.and_then(|l| l.rsplit(' ').next()?.parse::<u64>().ok()).expect("the counter is exposed")
    };
    assert_eq!(computed().await, 0);
    let mut reads = tokio::task::JoinSet::new();
    for _ in 0..8 {
        let (client, url) = (server.client.clone(), server.url(&format!("/api/searches/{id}/optimum")));
        reads.spawn(async move {
            let r = client.get(url).send().await.unwrap();
            (r.status().as_u16(), r.json::<Value>().await.unwrap())
        });
    }
    let optima = reads.join_all().await;
    for (status, o) in &optima {
        assert_eq!(*status, 200, "{o}");
        assert_eq!(o["region"]["permissible"], optima[0].1["region"]["permissible"], "{o}");
    }
    // Eight requests ran the R_g three times; they now wait for the first one's computation.
    assert_eq!(computed().await, 1);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn anonymous_replays_of_a_slow_pose_leave_a_permit_to_a_token_holders_simulation() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.request_computations = 2;
    c.request_timeout_seconds = 4.0;
    let server = Server::start_with(c).await;
    // The slow hand's region on a lattice where every finger overlaps the disc at t = 0 (computed
    // at once); replayed from a pose near the goal, each replay runs to the step cap.
    let mut region = slow_scenario();
    region.as_object_mut().unwrap().remove("initial_pose");
    region["grid"] = json!({"x": [0.021, 0.025], "y": [-0.002, 0.002], "step": 0.001});
    let (id, job) = server.completed("regions", &region).await;
    assert_eq!(job["status"], "completed", "{job}");
    let anonymous = reqwest::Client::new();
    let mut replays = tokio::task::JoinSet::new();
    for _ in 0..3 {
        let (c, u) = (anonymous.clone(), server.url(&format!("/api/regions/{id}/replay?x=0.0015&y=0.0005")));
        replays.spawn(async move { c.get(u).send().await.unwrap().status().as_u16() });
    }
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    // Anonymous requests together hold at most one of the two permits: the token's request takes
    // the other at once. When the replays held both, it started only as they timed out, too late
    // to finish its second or so of work within its own time.
    let hexagon: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 6.0;
            [0.01 * a.cos(), 0.01 * a.sin()]
        })
        .collect();
    let spun = json!({
        "object": {"shape": "polygon", "vertices": hexagon}, "fingers": {"radius": 0.001},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.0005, "theta_dot": 300.0},
        "initial_pose": {"x": 0.0015, "y": 0.0005, "theta": 0.0}, "dt": 0.00001
    });
    let (status, body) = server.post_json("/api/simulations", &spun).await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["outcome"], "jammed", "{body}");
    for status in replays.join_all().await {
        assert_eq!(status, 408);
    }
    server.stop().await;
}
