//! Budgets a document cannot talk its way past: every lattice a job implies is bounded when it is
//! submitted (the optimum's R_g, the tie-breaking regions, R_a), counts are checked before anything
//! is allocated, every simulation a job runs is charged to its budget, and a unit that kills its
//! process is failed after a few crashes instead of being retried forever. Each test keeps the input
//! that broke the server.

use super::process::Running;
use super::server::{ChildServer, Database, Server, config, example};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

fn pointers(body: &Value) -> Vec<String> {
    body["errors"]
        .as_array()
        .map_or(Vec::new(), |e| e.iter().map(|e| e["pointer"].as_str().unwrap_or("").to_string()).collect())
}

fn message_at<'a>(body: &'a Value, pointer: &str) -> &'a str {
    body["errors"]
        .as_array()
        .and_then(|e| e.iter().find(|e| e["pointer"] == pointer))
        .and_then(|e| e["message"].as_str())
        .unwrap_or_else(|| panic!("no error at {pointer}: {body}"))
}

/// A search whose one strategy's reach is 10 m at a 10 µm step: its optimum's R_g (drawn by
/// `/optimum` and `/strategy-plot`) was a lattice of 4e12 points, and one anonymous GET aborted the
/// server asking for 4 TB.
pub(crate) fn far_reaching_search() -> Value {
    json!({
        "object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 10.0, "theta_dot": 0.0},
        "ra": {"shape": "disc", "center": [0, 0], "radius": 0.0002}, "grid_step": 1e-5,
        "space": {"l_dot": {"min": -10, "max": -10, "step": 1}}, "method": "exhaustive"
    })
}

/// The same search with `theta_dot` searched instead: every strategy ties, and the first tie-breaking
/// unit aborted the worker after each restart.
pub(crate) fn far_reaching_tied_search() -> Value {
    json!({
        "object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 10.0, "l_dot": -10.0},
        "ra": {"shape": "disc", "center": [0, 0], "radius": 0.0002}, "grid_step": 1e-5,
        "space": {"theta_dot": {"min": 0.0, "max": 0.1, "step": 0.05}}, "method": "exhaustive"
    })
}

/// Table I (a) with an R_a disc of `radius` (m).
pub(crate) fn table1_with_ra(radius: f64) -> Value {
    let mut spec = example("table1-a.json");
    spec["ra"]["radius"] = json!(radius);
    spec
}

/// A small region under a model set of `samples` fingertip frictions.
pub(crate) fn region_with_samples(samples: u64) -> Value {
    let mut spec = super::server::small_region();
    spec["model_set"] = json!({"finger_friction": {"min": 0.1, "max": 0.3, "samples": samples}});
    spec
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_search_whose_optimum_r_g_would_span_metres_at_a_micrometre_step_is_refused_at_submission() {
    let db = Database::new();
    let server = Server::start(&db).await;
    for spec in [far_reaching_search(), far_reaching_tied_search()] {
        let (status, body) = server.post_json("/api/searches", &spec).await;
        assert_eq!(status, 422, "{body}");
        let message = message_at(&body, "/grid_step");
        assert!(message.contains("at most 4000000"), "{message}");
        assert!(message.contains("half-size 10.01"), "the message names the reach: {message}");
    }
    // The command line refuses it the same way, before computing anything.
    let (code, _, stderr) = super::process::run_on(&["search", "-"], &far_reaching_search());
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("/grid_step"), "{stderr}");
    // The paper's search is far inside the bound.
    let (status, body) = server.post_json("/api/searches", &example("fig16-search.json")).await;
    assert_eq!(status, 202, "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn model_set_sample_counts_are_refused_before_any_sample_is_made() {
    let db = Database::new();
    let server = Server::start(&db).await;
    // 10^13 samples asked for 80 TB and aborted the server; 5e8 took 6.9 s and 3.9 GB to refuse.
    for samples in [10_000_000_000_000u64, 500_000_000, 22, 0] {
        let (status, body) = server.post_json("/api/regions", &region_with_samples(samples)).await;
        assert_eq!(status, 422, "{samples}: {body}");
        let message = message_at(&body, "/model_set/finger_friction/samples");
        assert!(message.contains("[1, 21]"), "{message}");
        let mut search = example("fig16-search.json");
        search["model_set"] = region_with_samples(samples)["model_set"].clone();
        let (status, body) = server.post_json("/api/searches", &search).await;
        assert_eq!(status, 422, "{samples}: {body}");
        assert!(pointers(&body).contains(&"/model_set/finger_friction/samples".to_string()), "{body}");
    }
    let (status, body) = server.post_json("/api/regions", &region_with_samples(3)).await;
    assert_eq!(status, 202, "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_r_a_of_metres_is_refused_by_counting_its_points_not_by_listing_them() {
    let db = Database::new();
    let server = Server::start(&db).await;
    // Radius 2 m took 18.3 s and 4.1 GB to refuse; 10 m needed about 60 GB and aborted.
    for radius in [2.0, 10.0] {
        let (status, body) = server.post_json("/api/regions", &table1_with_ra(radius)).await;
        assert_eq!(status, 422, "{radius}: {body}");
        assert!(message_at(&body, "/grid/step").contains("bounding box"), "{body}");
        let mut search = example("fig16-search.json");
        search["ra"]["radius"] = json!(radius);
        let (status, body) = server.post_json("/api/searches", &search).await;
        assert_eq!(status, 422, "{radius}: {body}");
        assert!(message_at(&body, "/grid_step").contains("bounding box"), "{body}");
    }
    // Beyond the largest size of anything, with its own message (it was "invalid document").
    let (status, body) = server.post_json("/api/regions", &table1_with_ra(1000.0)).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/ra/radius").contains("at most 10 m"), "{body}");
    // A box small enough to search but holding too many points is refused by its count.
    let mut spec = table1_with_ra(0.1);
    spec["ra"] = json!({"shape": "box", "x": [-0.12, 0.12], "y": [-0.12, 0.12]});
    let (status, body) = server.post_json("/api/regions", &spec).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/grid/step").contains("more than 200000 lattice points"), "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn r_a_points_off_the_lattice_and_every_model_are_charged_to_the_job_budget() {
    let db = Database::new();
    let mut c = config(&db.url());
    c.max_job_cost = 20_000;
    let server = Server::start_with(c).await;
    // 14,641 lattice points: inside the budget alone, but R_a's 0.1 m disc adds 111,000 points off
    // the lattice, each simulated (117,184 simulations ran on a budget of 20,000).
    let (status, body) = server.post_json("/api/regions", &table1_with_ra(0.1)).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "/lattice");
    assert!(message.contains("budget is 20000"), "{message}");
    // Under two models the lattice alone is 29,282 simulations.
    let mut two = example("table1-a.json");
    two["model_set"] = json!({"finger_friction": [0.0, 0.1]});
    let (status, body) = server.post_json("/api/regions", &two).await;
    assert_eq!(status, 422, "{body}");
    // Within the budget: Table I (a) as it is.
    let (status, body) = server.post_json("/api/regions", &example("table1-a.json")).await;
    assert_eq!(status, 202, "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_search_is_charged_its_tie_breaking_regions_and_its_optimum_r_g() {
    let db = Database::new();
    let mut c = config(&db.url());
    // Fig. 16's trials alone are 847 × 1257 = 1,064,679 simulations; its seven theta_dot values can
    // tie, and with the optimum's R_g that is eight regions of 48,841 points more.
    c.max_job_cost = 1_200_000;
    let server = Server::start_with(c).await;
    let (status, body) = server.post_json("/api/searches", &example("fig16-search.json")).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/space").contains("tie-breaking"), "{body}");
    server.stop().await;
}

/// Starts `grasplab serve` on `db` with `args`, under a ceiling of `bytes` of address space
/// (`prlimit --as`): an allocation beyond it fails, and Rust aborts the process.
pub(crate) fn limited_server(db: &Database, bytes: u64, args: &[&str]) -> (Running, String) {
    let mut command = std::process::Command::new("prlimit");
    command
        .arg(format!("--as={bytes}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_grasplab"))
        .args(["serve", "--listen", "127.0.0.1:0", "--database-url", &db.url(), "--threads", "2"])
        .args(args)
        .env("RUST_LOG", "warn");
    let listening = |line: &str| line.strip_prefix("listening on ").map(str::to_string);
    Running::start(command, listening, "the limited server prints its address")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_unit_that_kills_its_process_fails_its_job_after_a_few_crashes() {
    let db = Database::new();
    let client = db.client().await;
    // One long unit (adaptive evaluation is one unit per region), killed each time it runs.
    let mut spec = example("table1-a.json");
    spec["grid"]["step"] = json!(0.0001);
    spec["evaluation"] = json!({"method": "adaptive", "block": 1});
    let mut server = ChildServer::start(&db);
    let r = client.post(server.url("/api/regions")).json(&spec).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    let path = format!("/api/regions/{id}");
    let crashes = grasplab::db::units::MAX_UNIT_CRASHES;
    let units = sqlx::SqlitePool::connect(&db.url()).await.expect("the database opens");
    for crash in 0..crashes {
        let started = Instant::now();
        loop {
            let job: Value = client.get(server.url(&path)).send().await.unwrap().json().await.unwrap();
            assert_ne!(job["status"], "failed", "failed after {crash} crashes: {job}");
            let running: i64 =
                sqlx::query_scalar("SELECT COUNT(*) FROM job_units WHERE job_id = $1 AND status = 'running'")
                    .bind(&id)
                    .fetch_one(&units)
                    .await
                    .unwrap();
            if running > 0 {
                break;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "the unit never ran again: {job}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
        server.kill();
        server = ChildServer::start(&db);
    }
    let job: Value = client.get(server.url(&path)).send().await.unwrap().json().await.unwrap();
    assert_eq!(job["status"], "failed", "{job}");
    let error = job["error"].as_str().unwrap_or_default();
    assert!(error.contains(&format!("{crashes} times a worker process died")), "{error}");
}

/// The address space the memory-ceiling test gives a server (`prlimit --as`): the limits table of
/// docs/operations.md says a server with the default limits needs this much. Address space, not
/// resident memory: threads reserve stacks and the allocator reserves arenas that are never touched.
pub(crate) const SERVER_ADDRESS_SPACE: u64 = 4 << 30;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_under_a_memory_ceiling_survives_every_amplifier() {
    let db = Database::new();
    let client = db.client().await;
    // A short request time cuts the slow simulations, replays and verifications off quickly.
    let (server, base) =
        limited_server(&db, SERVER_ADDRESS_SPACE, &["--workers", "2", "--request-timeout-seconds", "3"]);
    let url = |path: &str| format!("{base}{path}");
    let post = |path: &str, body: Value| {
        let (client, url) = (client.clone(), url(path));
        async move {
            let r = client.post(url).json(&body).send().await.expect("the server answers");
            let status = r.status().as_u16();
            (status, r.json::<Value>().await.unwrap_or(Value::Null))
        }
    };
    // Every document that asked for terabytes, or for gigabytes before being refused.
    let mut search_samples = example("fig16-search.json");
    search_samples["model_set"] =
        json!({"finger_friction": {"min": 0.1, "max": 0.3, "samples": 10_000_000_000_000u64}});
    let mut huge_ra_search = example("fig16-search.json");
    huge_ra_search["ra"]["radius"] = json!(10.0);
    let amplifiers = [
        ("/api/searches", far_reaching_search()),
        ("/api/searches", far_reaching_tied_search()),
        ("/api/regions", region_with_samples(10_000_000_000_000)),
        ("/api/regions", region_with_samples(500_000_000)),
        ("/api/searches", search_samples),
        ("/api/regions", table1_with_ra(2.0)),
        ("/api/regions", table1_with_ra(10.0)),
        ("/api/searches", huge_ra_search),
    ];
    for (path, doc) in amplifiers {
        let (status, body) = post(path, doc).await;
        assert_eq!(status, 422, "{path}: {body}");
    }
    // Simulations refused by their estimate, or cut off at the request time, three at once.
    let (status, body) = post("/api/simulations", heavy_polygon_scenario()).await;
    assert_eq!(status, 422, "{body}");
    let mut slow = tokio::task::JoinSet::new();
    for _ in 0..3 {
        slow.spawn(post("/api/simulations", super::outlived::slow_scenario()));
    }
    for (status, body) in slow.join_all().await {
        assert_eq!(status, 408, "{body}");
    }
    // A region of costly poses, replayed at a slow pose and checked by 22,500 poses off its lattice.
    let (status, body) = post("/api/regions", super::outlived::costly_verification_region()).await;
    assert_eq!(status, 202, "{body}");
    let costly = body["id"].as_str().unwrap().to_string();
    let job =
        super::server::wait_done(&client, &url(&format!("/api/regions/{costly}")), Duration::from_secs(240)).await;
    assert_eq!(job["status"], "completed", "{job}");
    let outcomes = super::outlived::off_lattice_poses(150);
    let (status, body) = post("/api/verifications", json!({"region_id": costly, "outcomes": outcomes})).await;
    assert_eq!(status, 408, "{body}");
    let mut replays = tokio::task::JoinSet::new();
    for _ in 0..3 {
        let (c, u) = (client.clone(), url(&format!("/api/regions/{costly}/replay?x=0.0015&y=0.0005")));
        replays.spawn(async move { c.get(u).send().await.map(|r| r.status().as_u16()) });
    }
    for status in replays.join_all().await {
        assert!(matches!(status.expect("the server answers"), 200 | 408));
    }
    // Regions under every model a model set allows, listed below.
    let mut models = region_with_samples(21);
    models["grid"] = json!({"x": [-0.002, 0.002], "y": [-0.002, 0.002], "step": 0.001});
    for _ in 0..3 {
        let (status, body) = post("/api/regions", models.clone()).await;
        assert_eq!(status, 202, "{body}");
        let path = format!("/api/regions/{}", body["id"].as_str().unwrap());
        let job = super::server::wait_done(&client, &url(&path), Duration::from_secs(240)).await;
        assert_eq!(job["status"], "completed", "{job}");
    }
    // A legitimate search with a stored optimum, read anonymously many times at once.
    let (status, body) = post("/api/searches", super::server::small_exhaustive_search()).await;
    assert_eq!(status, 202, "{body}");
    let id = body["id"].as_str().unwrap().to_string();
    let job = super::server::wait_done(&client, &url(&format!("/api/searches/{id}")), Duration::from_secs(240)).await;
    assert_eq!(job["status"], "completed", "{job}");
    let anonymous = reqwest::Client::new();
    let mut reads = tokio::task::JoinSet::new();
    for path in ["optimum", "strategy-plot", "optimum", "strategy-plot"] {
        let (c, u) = (anonymous.clone(), url(&format!("/api/searches/{id}/{path}")));
        reads.spawn(async move { c.get(u).send().await.map(|r| r.status().as_u16()) });
    }
    for status in reads.join_all().await {
        assert_eq!(status.expect("the server answers"), 200);
    }
    // Lists of everything stored, and the server still answers.
    for path in ["/api/regions?limit=500", "/api/searches?limit=500"] {
        let r = anonymous.get(url(path)).send().await.expect("the server answers");
        assert_eq!(r.status().as_u16(), 200, "{path}");
    }
    let live = anonymous.get(url("/livez")).send().await.expect("the server is alive");
    assert_eq!(live.status().as_u16(), 200);
    let (status, body) = post("/api/simulations", example("fig4-disc.json")).await;
    assert_eq!((status, body["outcome"].as_str()), (200, Some("grasped")), "{body}");
    drop(server);
}

/// A 256-gon turned at 1000 rad/s by eight frictional 1 mm fingers closing at 0.1 mm/s, on 64 feet,
/// at a 1 µs step: about 1.1 ms a step up to the 200,000-step cap. It computed about 108 s after its
/// request had answered 408.
pub(crate) fn heavy_polygon_scenario() -> Value {
    let vertices: Vec<[f64; 2]> = (0..256)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 256.0;
            [0.01 * a.cos(), 0.01 * a.sin()]
        })
        .collect();
    let feet: Vec<[f64; 3]> = (0..64)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 64.0 + 0.01;
            [0.008 * a.cos(), 0.008 * a.sin(), 1.0 + (k % 3) as f64]
        })
        .collect();
    json!({
        "object": {"shape": "polygon", "vertices": vertices},
        "fingers": {"radius": 0.001, "friction": 0.3},
        "motion": {"kind": "chuck", "fingers": 8, "l0": 0.03, "l_dot": -0.0001, "theta_dot": 1000.0},
        "support": {"mu": 0.3, "mass": 0.0195, "gravity": 9.81, "pressure": {"kind": "points", "points": feet}},
        "initial_pose": {"x": 0.0015, "y": 0.0005, "theta": 0.0},
        "dt": 0.000001
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_simulation_whose_worst_case_exceeds_the_budget_is_refused_with_its_estimate() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, body) = server.post_json("/api/simulations", &heavy_polygon_scenario()).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "");
    for part in ["could take up to", "200000 steps", "8 fingers against 256 vertices, 64 feet, fingertip friction"] {
        assert!(message.contains(part), "{part:?} in {message}");
    }
    assert!(message.contains("up to 247 s (200000 steps at up to 1.232 ms each"), "{message}");
    assert!(message.contains("at most 30 s is allowed (--max-simulation-seconds)"), "{message}");
    let listed = server.get_json("/api/simulations").await;
    assert_eq!(listed["total"], 0, "nothing ran, nothing is stored: {listed}");
    server.stop().await;

    // A replay and a verification's poses off the lattice are simulations of their own, under the
    // same budget: Table I (a)'s hand (about 5 s at worst) over a budget of one second. A database
    // of its own: nothing of the first server's start-up or shutdown can touch this server's jobs.
    let db = Database::new();
    let mut c = config(&db.url());
    c.max_simulation_seconds = 1.0;
    let server = Server::start_with(c).await;
    let mut region = example("table1-a.json");
    region["grid"] = json!({"x": [-0.002, 0.002], "y": [-0.002, 0.002], "step": 0.001});
    region.as_object_mut().unwrap().remove("ra");
    let (id, _) = server.completed("regions", &region).await;
    let r = server.get(&format!("/api/regions/{id}/replay?x=0.001&y=0.001")).await;
    assert_eq!(r.status().as_u16(), 422);
    let body: Value = r.json().await.unwrap();
    assert!(message_at(&body, "").starts_with("the replay could take up to"), "{body}");
    let off = json!({"region_id": id, "outcomes": [{"x": 0.0005, "y": 0.0005, "success": true}]});
    let (status, body) = server.post_json("/api/verifications", &off).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/outcomes").contains("a pose off the region's lattice could take"), "{body}");
    // Poses on the lattice run no simulation: the same upload on lattice points is stored.
    let on = json!({"region_id": id, "outcomes": [{"x": 0.001, "y": 0.001, "success": true}]});
    let (status, body) = server.post_json("/api/verifications", &on).await;
    assert_eq!(status, 201, "{body}");
    server.stop().await;
}

/// The scenarios a document implies: itself (with a pose when it has none), each extreme of a
/// searched space's parameters, and a design family's every hand on every part.
fn scenarios_of(doc: &Value) -> Vec<Value> {
    const KEPT: [&str; 8] = ["object", "support", "fingers", "motion", "goal_pose", "tolerance", "dt", "initial_pose"];
    let mut base = json!({});
    for key in KEPT {
        if let Some(v) = doc.get(key) {
            base[key] = v.clone();
        }
    }
    if base.get("initial_pose").is_none() {
        base["initial_pose"] = json!({"x": 0.001, "y": 0.001, "theta": 0.0});
    }
    let mut out = vec![base];
    if let Some(space) = doc["space"].as_object() {
        for (key, range) in space {
            out = out
                .into_iter()
                .flat_map(|s| {
                    ["min", "max"].map(|end| {
                        let mut s = s.clone();
                        s["motion"][key] = range[end].clone();
                        s
                    })
                })
                .collect();
        }
    }
    if let (Some(parts), Some(hands)) = (doc["parts"].as_array(), doc.get("hands")) {
        let mut family = Vec::new();
        for s in &out {
            for part in parts {
                for fingers in hands["fingers"].as_array().unwrap() {
                    for radius in hands["finger_radius"].as_array().unwrap() {
                        for friction in hands["friction"].as_array().unwrap() {
                            let mut s = s.clone();
                            s["object"] = part["object"].clone();
                            s["fingers"] = json!({"radius": radius, "friction": friction});
                            s["motion"]["kind"] = json!("chuck");
                            s["motion"]["fingers"] = fingers.clone();
                            family.push(s);
                        }
                    }
                }
            }
        }
        out = family;
    }
    out
}

#[test]
fn every_example_and_figure_fits_the_default_simulation_budget() {
    let budget = grasplab::config::ServeConfig::local("sqlite::memory:").max_simulation_seconds;
    let dir = format!("{}/examples", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.extend(std::fs::read_dir(format!("{dir}/search-benchmark")).unwrap().map(|e| e.unwrap().path()));
    let mut checked = 0;
    for path in files.iter().filter(|p| p.extension().is_some_and(|e| e == "json")) {
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        for scenario in scenarios_of(&doc) {
            let setup = grasplab::spec::parse_scenario(scenario.to_string().as_bytes())
                .unwrap_or_else(|e| panic!("{}: {e}: {scenario}", path.display()));
            let cost = grasplab::spec::cost::SimulationCost::of(&setup.scenario);
            assert!(cost.seconds() <= budget, "{}: {cost}", path.display());
            checked += 1;
        }
    }
    // The examples, the benchmark's searches at the corners of their spaces, and the design
    // family's 54 hands on its three parts at the corners of theirs (the slowest: five frictional
    // fingers on the hexagonal nut, about 29 s at worst).
    assert!(checked >= 500, "{checked} scenarios");
}
