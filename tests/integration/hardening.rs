//! Hardening: bounded work per request, bounded metrics, honest bench data
//! and meaningful lattices. Each test shows one finding: it failed before its fix.

use super::server::{Server, config, example};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// Table I (a)'s scenario with an initial pose (a Scenario document).
fn table1_scenario() -> Value {
    let mut s = example("table1-a.json");
    let m = s.as_object_mut().unwrap();
    m.remove("grid");
    m.remove("ra");
    m.insert("initial_pose".into(), json!({"x": 0.004, "y": 0.003, "theta": 0.0}));
    s
}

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

/// A metric's value in the text exposition (the sum over its series).
async fn metric(server: &Server, name: &str) -> f64 {
    let text = server.get("/metrics").await.text().await.unwrap();
    text.lines()
        .filter(|l| l.starts_with(name) && (l[name.len()..].starts_with(' ') || l[name.len()..].starts_with('{')))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_hand_moving_for_hours_is_refused_naming_its_field_and_the_limit() {
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    // Table I (a) closing at 1e-9 m/s: 15,000,000 s of motion.
    let mut slow = table1_scenario();
    slow["motion"]["l_dot"] = json!(-1e-9);
    let (status, body) = server.post_json("/api/simulations?trajectory=true", &slow).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "/motion/l_dot");
    assert!(message.contains("600 s"), "{message}");

    let mut region = example("table1-a.json");
    region["motion"]["l_dot"] = json!(-1e-9);
    let (status, body) = server.post_json("/api/regions", &region).await;
    assert_eq!(status, 422, "{body}");
    assert!(pointers(&body).contains(&"/motion/l_dot".to_string()), "{body}");

    let mut linear = example("fig7-rectangle.json");
    linear["motion"]["duration"] = json!(7200.0);
    let (status, body) = server.post_json("/api/simulations", &linear).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/motion/duration").contains("600"), "{body}");

    let mut search = example("fig16-search.json");
    search["space"]["l_dot"] = json!({"min": -0.003, "max": -0.00001, "step": 0.00001});
    let (status, body) = server.post_json("/api/searches", &search).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/space/l_dot/max").contains("600 s"), "{body}");

    // The paper's motions are far below the limit.
    let (status, body) = server.post_json("/api/simulations", &table1_scenario()).await;
    assert_eq!(status, 200, "{body}");
    server.stop().await;
}

/// Table I (a) closing ten times slower: an 80 s motion, 80,000 samples at 1 ms.
fn slow_scenario() -> Value {
    let mut s = table1_scenario();
    s["motion"]["l_dot"] = json!(-0.0001875);
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_trajectory_is_thinned_to_the_cap_and_says_how_many_samples_were_dropped() {
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let (status, body) =
        server.post_json("/api/simulations?trajectory=true&sample_interval=0.001", &slow_scenario()).await;
    assert_eq!(status, 200, "{body}");
    let points = body["trajectory"].as_array().unwrap();
    assert!(points.len() <= grasplab::spec::MAX_TRAJECTORY_SAMPLES, "{} samples", points.len());
    let sampling = &body["trajectory_sampling"];
    assert_eq!(sampling["max_samples"], grasplab::spec::MAX_TRAJECTORY_SAMPLES);
    assert_eq!(sampling["requested_interval"], 0.001);
    assert!(sampling["sample_interval"].as_f64().unwrap() > 0.001, "{sampling}");
    let last = points.last().unwrap()["t"].as_f64().unwrap();
    assert!((last - body["time"].as_f64().unwrap()).abs() < 1e-9, "the trajectory still reaches the end");

    // A region's replay is capped the same way: a small region of the same slow hand.
    let mut region = example("table1-a.json");
    region["motion"]["l_dot"] = json!(-0.0001875);
    region["grid"] = json!({"x": [-0.002, 0.002], "y": [-0.002, 0.002], "step": 0.001});
    region.as_object_mut().unwrap().remove("ra");
    let (id, _) = server.completed("regions", &region).await;
    let replay = server.get_json(&format!("/api/regions/{id}/replay?x=0.004&y=0.003&sample_interval=0.001")).await;
    let n = replay["trajectory"].as_array().unwrap().len();
    assert!(n <= grasplab::spec::MAX_TRAJECTORY_SAMPLES, "{n} samples");
    assert!(replay["trajectory_sampling"]["dropped"].as_u64().is_some(), "{}", replay["trajectory_sampling"]);

    // A short trajectory is untouched.
    let (_, body) = server.post_json("/api/simulations?trajectory=true", &table1_scenario()).await;
    assert_eq!(body["trajectory_sampling"]["dropped"], 0, "{}", body["trajectory_sampling"]);
    assert_eq!(body["trajectory_sampling"]["sample_interval"], 0.01);
    server.stop().await;
}

/// A grasp that takes about a second to simulate: sixteen fingers closing slowly on a 200-vertex
/// star-shaped part until they jam it (about 300 s of motion).
fn heavy_scenario() -> Value {
    let n = 200;
    let vertices: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let r = 0.01 * (1.0 + 0.3 * (5.0 * a).cos());
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    json!({
        "object": {"shape": "polygon", "vertices": vertices},
        "fingers": {"radius": 0.002},
        "motion": {"kind": "chuck", "fingers": 16, "l0": 0.03, "l_dot": -0.00005, "theta_dot": 0.5},
        "initial_pose": {"x": 0.003, "y": 0.002, "theta": 0.1},
        "dt": 0.001
    })
}

/// Waits until `grasplab_computations_cancelled_total` reaches `n`.
async fn wait_cancelled(server: &Server, n: f64) {
    let started = Instant::now();
    loop {
        let cancelled = metric(server, "grasplab_computations_cancelled_total").await;
        if cancelled >= n {
            return;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "cancelled computations: {cancelled}, expected {n}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_timed_out_or_abandoned_request_stops_its_computation() {
    let db = super::server::Database::new();
    let mut c = config(&db.url());
    c.units.threads = 1;
    c.request_timeout_seconds = 0.2;
    // The heavy trajectory's worst case is refused up front by default; the stop is what is tested.
    c.max_simulation_seconds = 86_400.0;
    let server = Server::start_with(c).await;
    // Three heavy trajectories at once on one compute thread: all three requests time out; the
    // running computation stops recording and the two queued ones never start.
    let mut tasks = Vec::new();
    for _ in 0..3 {
        let (client, url) = (server.client.clone(), server.url("/api/simulations?trajectory=true"));
        tasks.push(tokio::spawn(async move {
            client.post(url).json(&heavy_scenario()).send().await.unwrap().status().as_u16()
        }));
    }
    for t in tasks {
        assert_eq!(t.await.unwrap(), 408);
    }
    wait_cancelled(&server, 3.0).await;
    server.stop().await;

    // A client that sends its request and goes away: the server notices and stops too.
    let mut c = config(&db.url());
    c.units.threads = 1;
    c.auth = grasplab::config::AuthMode::Off;
    c.max_simulation_seconds = 86_400.0;
    let server = Server::start_with(c).await;
    let body = heavy_scenario().to_string();
    let request = format!(
        "POST /api/simulations?trajectory=true HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n\
         content-length: {}\r\n\r\n{body}",
        body.len()
    );
    let addr = server.base.trim_start_matches("http://").to_string();
    let mut stream = tokio::net::TcpStream::connect(&addr).await.unwrap();
    tokio::io::AsyncWriteExt::write_all(&mut stream, request.as_bytes()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    drop(stream);
    wait_cancelled(&server, 1.0).await;
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_labels_come_from_a_closed_set_whatever_the_methods_and_paths_sent() {
    // Regression: every random method made new series; /metrics grew without bound.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let anonymous = reqwest::Client::new();
    let mut seed = 12_u64;
    let mut random = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        seed >> 33
    };
    for i in 0..200 {
        let method: String = (0..8).map(|_| (b'A' + (random() % 26) as u8) as char).collect();
        let method = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        let path = if i % 2 == 0 { format!("/api/objects/{}", random()) } else { format!("/nowhere/{}", random()) };
        let r = anonymous.request(method, server.url(&path)).send().await.unwrap();
        assert!(r.status().is_client_error(), "{}", r.status());
    }
    let text = server.get("/metrics").await.text().await.unwrap();
    let allowed = ["GET", "HEAD", "POST", "PUT", "DELETE", "CONNECT", "OPTIONS", "TRACE", "PATCH", "other"];
    let mut series = 0;
    for line in text.lines().filter(|l| l.starts_with("grasplab_http_requests_total{")) {
        series += 1;
        let method = line.split("method=\"").nth(1).and_then(|m| m.split('"').next()).unwrap();
        assert!(allowed.contains(&method), "{line}");
        let route = line.split("route=\"").nth(1).and_then(|m| m.split('"').next()).unwrap();
        assert!(route == "unmatched" || route.starts_with('/') && !route.contains(char::is_numeric), "{line}");
    }
    assert!(series <= 10, "200 random requests made {series} series:\n{text}");
    server.stop().await;
}

/// Table I (a) on a small lattice: the window is [-0.01, 0.01]² at 1 mm.
fn small_region() -> Value {
    let mut spec = example("table1-a.json");
    spec["grid"] = json!({"x": [-0.01, 0.01], "y": [-0.01, 0.01], "step": 0.001});
    spec
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bench_trial_listing_a_point_twice_is_refused_with_both_pointers() {
    // Regression: a success then a failure at the same point was stored as a feasible trial.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let mut spec = example("fig16-search.json");
    spec["oracle"] = json!("bench");
    let (status, body) = server.post_json("/api/searches", &spec).await;
    assert_eq!(status, 202, "{body}");
    let id = body["id"].as_str().unwrap().to_string();
    let proposal = loop {
        let r = server.get(&format!("/api/searches/{id}/proposal")).await;
        if r.status().is_success() {
            break r.json::<Value>().await.unwrap();
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let points = proposal["points"].as_array().unwrap();
    let mut outcomes: Vec<Value> = points.iter().map(|p| json!({"x": p[0], "y": p[1], "success": true})).collect();
    outcomes.push(json!({"x": points[3][0], "y": points[3][1], "success": false}));
    let n = outcomes.len() - 1;
    let (status, body) = server
        .post_json(&format!("/api/searches/{id}/bench-trials"), &json!({"trial_index": 1, "outcomes": outcomes}))
        .await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(pointers(&body), [format!("/outcomes/{n}")]);
    assert!(message_at(&body, &format!("/outcomes/{n}")).contains("/outcomes/3"), "{body}");
    let trials = server.get_json(&format!("/api/searches/{id}/trials")).await;
    assert_eq!(trials["total"], 0, "nothing was stored");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn verification_uploads_refuse_repeated_poses_repeated_columns_and_poses_off_the_window() {
    // Regression: repeated poses, repeated columns and poses off the lattice window were accepted.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let region = server.completed("regions", &small_region()).await.0;
    let upload = |outcomes: Value| json!({"region_id": region, "outcomes": outcomes});

    let same = json!({"x": 0.001, "y": 0.002, "success": true});
    let (status, body) = server.post_json("/api/verifications", &upload(json!([same, same, same]))).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(pointers(&body), ["/outcomes/1", "/outcomes/2"]);
    let both = json!([{"x": 0.001, "y": 0.002, "success": true}, {"x": 0.001, "y": 0.002, "success": false}]);
    let (status, _) = server.post_json("/api/verifications", &upload(both)).await;
    assert_eq!(status, 422, "a pose both a success and a failure");

    let csv = "x,x,y,success\n0.001,0.002,0.0,true\n";
    let r = server.post_text(&format!("/api/verifications?region_id={region}"), "text/csv", csv).await;
    assert_eq!(r.status().as_u16(), 422);
    let body: Value = r.json().await.unwrap();
    assert!(body["errors"][0]["message"].as_str().unwrap().contains("\"x\" appears more than once"), "{body}");

    let (status, body) =
        server.post_json("/api/verifications", &upload(json!([{"x": 1e300, "y": 0.0, "success": true}]))).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "/outcomes/0/x");
    assert!(message.contains("[-0.01, 0.01]") && !message.contains("millimetres"), "{message}");
    let (status, body) =
        server.post_json("/api/verifications", &upload(json!([{"x": 4.0, "y": -2.0, "success": true}]))).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/outcomes/0/x").contains("millimetres"), "{body}");
    assert!(message_at(&body, "/outcomes/0/y").contains("-0.002 m"), "{body}");

    // Inside the window, on or off the lattice, is fine; a label that a spreadsheet would run is
    // exported neutralised.
    let fine = json!([
        {"x": 0.001, "y": 0.002, "success": true, "fingertip": "=HYPERLINK(\"http://evil\")", "notes": "@SUM(A1)"},
        {"x": 0.0015, "y": -0.0025, "success": true, "notes": "-0.5"}
    ]);
    let (status, body) = server.post_json("/api/verifications", &upload(fine)).await;
    assert_eq!(status, 201, "{body}");
    let id = body["id"].as_str().unwrap();
    let text = server.get(&format!("/api/verifications/{id}/outcomes.csv")).await.text().await.unwrap();
    assert!(text.contains("'=HYPERLINK") && text.contains("'@SUM(A1)"), "{text}");
    assert!(text.contains(",-0.5,"), "a number stays a number: {text}");
    assert!(!text.lines().any(|l| l.split(',').any(|c| c.trim_start_matches('"').starts_with('='))), "{text}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idempotency_key_reused_with_a_different_body_is_a_conflict() {
    // Regression: the old job came back with 202 and the new spec was dropped silently.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let post = |spec: Value| {
        server.client.post(server.url("/api/regions")).header("idempotency-key", "run-12").json(&spec).send()
    };
    let first = post(small_region()).await.unwrap();
    assert_eq!(first.status().as_u16(), 202);
    let id = first.json::<Value>().await.unwrap()["id"].clone();
    let again = post(small_region()).await.unwrap();
    assert_eq!(again.status().as_u16(), 202, "the same request is a safe retry");
    assert_eq!(again.json::<Value>().await.unwrap()["id"], id);
    let mut other = small_region();
    other["motion"]["l_dot"] = json!(-0.003);
    let r = post(other).await.unwrap();
    assert_eq!(r.status().as_u16(), 409);
    let body: Value = r.json().await.unwrap();
    assert!(body["detail"].as_str().unwrap().contains(id.as_str().unwrap()), "{body}");
    let mut renamed = small_region();
    renamed["name"] = json!("another name");
    assert_eq!(post(renamed).await.unwrap().status().as_u16(), 409);
    assert_eq!(server.get_json("/api/regions").await["total"], 1);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lattice_too_coarse_to_resolve_what_it_measures_is_refused_and_results_give_their_resolution() {
    // Regression: `"step": 0.5` made a 1 x 1 lattice reported with ra_covered: true, and
    // `grid_step: 0.05` checked a 10 mm R_a on one point and certified a wrong optimum.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let mut coarse = example("table1-a.json");
    coarse["grid"]["step"] = json!(0.5);
    let (status, body) = server.post_json("/api/regions", &coarse).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "/grid/step");
    assert!(message.contains("gives 1 lattice points along x") && message.contains("at least 5"), "{message}");
    assert!(message.contains("0.015 m"), "the finest step that would do: {message}");

    let mut sparse_ra = example("table1-a.json");
    sparse_ra["grid"]["step"] = json!(0.01);
    let (status, body) = server.post_json("/api/regions", &sparse_ra).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/grid/step").contains("R_a holds 5 lattice points"), "{body}");

    let mut search = example("fig16-search.json");
    search["grid_step"] = json!(0.05);
    let (status, body) = server.post_json("/api/searches", &search).await;
    assert_eq!(status, 422, "{body}");
    let message = message_at(&body, "/grid_step");
    assert!(message.contains("R_a holds 1 lattice points") && message.contains("at least 9"), "{message}");

    let region = server.completed("regions", &small_region()).await.0;
    let job = server.get_json(&format!("/api/regions/{region}")).await;
    let result = &job["result"];
    assert_eq!((result["grid"]["nx"].as_u64(), result["grid"]["ny"].as_u64()), (Some(21), Some(21)));
    assert_eq!(result["ra_points"], 317, "R_a (r = 10 mm) at 1 mm: {result}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_key_named_twice_and_a_subnormal_size_are_refused_at_their_pointers() {
    // Regression: the last of two equal keys won silently; 1e-320 was a valid radius.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let text = r#"{"name": "disc", "spec": {"shape": "disc", "radius": 0.01, "radius": -1}}"#;
    let r = server.post_text("/api/objects", "application/json", text).await;
    assert_eq!(r.status().as_u16(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(pointers(&body), ["/spec/radius"], "{body}");
    let (status, body) =
        server.post_json("/api/objects", &json!({"name": "dust", "spec": {"shape": "disc", "radius": 1e-320}})).await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/spec/radius").contains("at least"), "{body}");
    let mut scenario = table1_scenario();
    scenario["fingers"]["radius"] = json!(1e-12);
    let (status, body) = server.post_json("/api/simulations", &scenario).await;
    assert_eq!(status, 422, "{body}");
    assert!(pointers(&body).contains(&"/fingers/radius".to_string()), "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stored_hands_are_validated_as_the_motions_that_use_them() {
    // Regression: 0 or 17 fingers, a negative duration or l0 were stored with 201.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    let chuck = |motion: Value| json!({"name": "h", "spec": {"fingers": {"radius": 0.005}, "motion": motion}});
    for (motion, pointer) in [
        (json!({"kind": "chuck", "fingers": 0}), "/spec/motion/fingers"),
        (json!({"kind": "chuck", "fingers": 17}), "/spec/motion/fingers"),
        (json!({"kind": "chuck", "fingers": 3, "l0": -0.05}), "/spec/motion/l0"),
        (json!({"kind": "chuck", "fingers": 3, "l_dot": 0.002}), "/spec/motion/l_dot"),
        (
            json!({"kind": "linear", "fingers": [{"start": [0.05, 0.0], "velocity": [-0.01, 0.0]}], "duration": -2}),
            "/spec/motion/duration",
        ),
        (json!({"kind": "linear", "fingers": [], "duration": 2}), "/spec/motion/fingers"),
        (json!({"kind": "chuck", "fingers": 3, "duration": 2}), "/spec/motion/duration"),
    ] {
        let (status, body) = server.post_json("/api/hands", &chuck(motion.clone())).await;
        assert_eq!(status, 422, "{motion}: {body}");
        assert_eq!(pointers(&body), [pointer], "{motion}: {body}");
    }
    // A hand that leaves the searched parameters out is still a hand.
    let (status, body) = server.post_json("/api/hands", &chuck(json!({"kind": "chuck", "fingers": 3}))).await;
    assert_eq!(status, 201, "{body}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn smaller_findings_filters_are_literal_ids_are_cut_and_every_error_is_a_problem() {
    // Regression tests of the smaller limits.
    let db = super::server::Database::new();
    let server = Server::start(&db).await;
    // `name=_` matched every object, `%` too: they are characters, not wildcards.
    for name in ["a_b%", "plain"] {
        let (status, body) =
            server.post_json("/api/objects", &json!({"name": name, "spec": {"shape": "disc", "radius": 0.01}})).await;
        assert_eq!(status, 201, "{body}");
    }
    for (filter, expected) in [("_", 1), ("%25", 1), ("a_b", 1), ("lai", 1), ("x_", 0), ("", 2)] {
        let page = server.get_json(&format!("/api/objects?name={filter}")).await;
        assert_eq!(page["total"], expected, "name={filter}: {page}");
    }
    // An R_a polygon is only a containment test: a sampled ellipse of 720 vertices is fine.
    let ellipse: Vec<Value> = (0..720)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 720.0;
            json!([0.01 * a.cos(), 0.005 * a.sin()])
        })
        .collect();
    let (status, body) = server
        .post_json("/api/error-regions", &json!({"name": "ellipse", "spec": {"shape": "polygon", "vertices": ellipse}}))
        .await;
    assert_eq!(status, 201, "{body}");
    // ... while a simulated object keeps the simulator's cap.
    let (status, body) = server
        .post_json("/api/objects", &json!({"name": "ellipse", "spec": {"shape": "polygon", "vertices": ellipse}}))
        .await;
    assert_eq!(status, 422, "{body}");
    assert!(message_at(&body, "/spec/vertices").contains("256"), "{body}");
    // Ids echoed in 404s are cut to a sane length.
    let long = "a".repeat(5000);
    let r = server.get(&format!("/api/objects/{long}")).await;
    assert_eq!(r.status().as_u16(), 404);
    let body: Value = r.json().await.unwrap();
    assert!(body["detail"].as_str().unwrap().len() < 200, "{body}");
    // Every error is problem+json: a missing static file, a method a path does not answer, a URI
    // too long, a limit that is not a whole number.
    let huge = "a".repeat(20_000);
    for (method, path, status) in [
        ("GET", "/missing.js".to_string(), 404),
        ("PUT", "/api/objects".to_string(), 405),
        ("GET", format!("/api/objects?name={huge}"), 414),
        ("GET", "/api/objects?limit=1e9".to_string(), 422),
    ] {
        let method = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        let r = server.client.request(method.clone(), server.url(&path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), status, "{method} {}", &path[..path.len().min(40)]);
        let content_type = r.headers()["content-type"].to_str().unwrap().to_string();
        assert_eq!(content_type, "application/problem+json", "{method} {status}");
        if status == 405 {
            assert_eq!(r.headers()["allow"], "POST,GET,HEAD");
        }
        let body: Value = r.json().await.unwrap();
        assert_eq!(body["status"], status);
        if status == 422 {
            assert_eq!(message_at(&body, "/limit"), "must be a whole number in [1, 500]");
        }
    }
    // A malformed token on a public route is ignored, not a 401.
    let anonymous = reqwest::Client::new();
    let r =
        anonymous.get(server.url("/api/objects")).header("authorization", "Bearer not-a-token").send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_during_heavy_trajectory_requests_exits_within_the_grace_period() {
    // Regression: a heavy response held the runtime; SIGTERM with a 5 s grace took 25 s.
    let db = super::server::Database::new();
    let server = super::server::ChildServer::start_with(
        &db,
        &[
            "--auth",
            "off",
            "--shutdown-grace-seconds",
            "1",
            "--request-timeout-seconds",
            "120",
            "--max-simulation-seconds",
            "86400",
        ],
    );
    let client = reqwest::Client::new();
    let mut tasks = Vec::new();
    for _ in 0..4 {
        let (client, url) = (client.clone(), server.url("/api/simulations?trajectory=true"));
        tasks.push(tokio::spawn(async move { client.post(url).json(&heavy_scenario()).send().await.is_ok() }));
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let started = Instant::now();
    let status = tokio::task::spawn_blocking(move || server.terminate()).await.unwrap();
    let took = started.elapsed();
    assert!(status.success(), "{status}");
    // One second of grace, two of watchdog margin, and slack for a loaded machine.
    assert!(took < Duration::from_secs(8), "took {took:?}");
    for t in tasks {
        let _ = t.await;
    }
}
