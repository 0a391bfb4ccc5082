//! Issue 12, "Hardening, round two": bounded work per request, bounded metrics, honest bench data
//! and meaningful lattices. Each test shows one finding: it failed before its fix.

use super::server::{Server, config, example};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

const JOB_TIMEOUT: Duration = Duration::from_secs(120);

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

    // A region's replay is capped the same way: a one-point region of the same slow hand.
    let mut region = example("table1-a.json");
    region["motion"]["l_dot"] = json!(-0.0001875);
    region["grid"] = json!({"x": [0.0, 0.0], "y": [0.0, 0.0], "step": 0.001});
    region.as_object_mut().unwrap().remove("ra");
    let (status, body) = server.post_json("/api/regions", &region).await;
    assert_eq!(status, 202, "{body}");
    let id = body["id"].as_str().unwrap().to_string();
    server.wait_done(&format!("/api/regions/{id}"), JOB_TIMEOUT).await;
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
    c.threads = 1;
    c.request_timeout_seconds = 0.2;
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
    c.threads = 1;
    c.auth = grasplab::config::AuthMode::Off;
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
    // Issue 12, item 3: every random method made new series; /metrics grew without bound.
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
