//! Errors in the user's terms. Every field error of a document at once, malformed
//! JSON as a 400, the unit and the likely slip in range errors, and warnings in the result for a
//! valid but implausible angular rate or angle.

use super::server::{Database, Server};
use serde_json::{Value, json};

fn pointers(body: &Value) -> Vec<&str> {
    body["errors"].as_array().map_or(Vec::new(), |e| e.iter().filter_map(|e| e["pointer"].as_str()).collect())
}

/// Fig. 4 in millimetres and degrees: the slips a new user makes.
fn fig4(l0: f64, theta_dot: f64) -> Value {
    json!({
        "object": {"shape": "disc", "radius": 0.01},
        "fingers": {"radius": 0.005},
        "motion": {"kind": "chuck", "fingers": 3, "l0": l0, "l_dot": -0.001875, "theta_dot": theta_dot},
        "initial_pose": {"x": 0.009, "y": 0.01, "theta": 0.0}
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_names_every_missing_field_refuses_bad_json_with_400_and_hints_at_millimetres() {
    let db = Database::new();
    let server = Server::start(&db).await;
    // Both missing top-level fields, not "document: missing field `initial_pose`".
    let partial = json!({"object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005}});
    let (status, body) = server.post_json("/api/simulations", &partial).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(pointers(&body), ["/motion", "/initial_pose"], "{body}");
    // Nested ones and a wrong type, together.
    let nested = json!({
        "object": {"radius": 0.01},
        "fingers": {"radius": "5 mm"},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.785},
        "initial_pose": {"y": 0.0}
    });
    let (status, body) = server.post_json("/api/simulations", &nested).await;
    assert_eq!(status, 422, "{body}");
    let found = pointers(&body);
    for p in ["/object/shape", "/fingers/radius", "/initial_pose/x"] {
        assert!(found.contains(&p), "{p} in {body}");
    }
    // Malformed JSON is a bad request, not an invalid document.
    let r = server.post_text("/api/simulations", "application/json", r#"{"object": {"shape": "disc","#).await;
    assert_eq!(r.status().as_u16(), 400);
    let body: Value = r.json().await.unwrap();
    assert!(body["detail"].as_str().unwrap().contains("not valid JSON"), "{body}");
    // A length in millimetres: the unit and the likely slip.
    let (status, body) = server.post_json("/api/simulations", &fig4(30.0, 0.785)).await;
    assert_eq!(status, 422, "{body}");
    let message = body["errors"][0]["message"].as_str().unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/motion/l0");
    assert!(message.contains("at most 10 m") && message.contains("looks like millimetres (0.03 m)"), "{message}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_angular_rate_in_degrees_runs_but_the_result_warns_of_it() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, body) = server.post_json("/api/simulations", &fig4(0.03, 45.0)).await;
    assert_eq!(status, 200, "{body}");
    let warnings = body["warnings"].as_array().expect("a warning");
    assert_eq!(warnings.len(), 1, "{body}");
    assert_eq!(warnings[0]["pointer"], "/motion/theta_dot");
    let message = warnings[0]["message"].as_str().unwrap();
    assert!(message.contains("7.2 turns a second") && message.contains("0.7854 rad/s"), "{message}");
    // The paper's pi/4 rad/s warns of nothing: the field is absent.
    let (status, body) = server.post_json("/api/simulations", &fig4(0.03, std::f64::consts::FRAC_PI_4)).await;
    assert_eq!(status, 200, "{body}");
    assert!(body.get("warnings").is_none(), "{body}");
    // A region carries its spec's warnings too.
    let mut region = super::server::example("table1-a.json");
    region["motion"]["theta_dot"] = json!(90.0);
    region["grid"] = json!({"x": [-0.004, 0.004], "y": [-0.004, 0.004], "step": 0.002});
    region.as_object_mut().unwrap().remove("ra");
    let (status, body) = server.post_json("/api/regions", &region).await;
    assert_eq!(status, 202, "{body}");
    let job = server
        .wait_done(&format!("/api/regions/{}", body["id"].as_str().unwrap()), std::time::Duration::from_secs(120))
        .await;
    assert_eq!(job["result"]["warnings"][0]["pointer"], "/motion/theta_dot", "{}", job["result"]);
    server.stop().await;
}

#[test]
fn the_command_line_lists_every_missing_field_and_warns_of_degrees() {
    let run = |doc: &Value| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("doc.json");
        std::fs::write(&path, doc.to_string()).unwrap();
        std::process::Command::new(env!("CARGO_BIN_EXE_grasplab"))
            .args(["simulate", path.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let out = run(&json!({"object": {"shape": "disc", "radius": 0.01}, "fingers": {"radius": 0.005}}));
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/motion: is required") && stderr.contains("/initial_pose: is required"), "{stderr}");
    let out = run(&fig4(0.03, 45.0));
    assert!(out.status.success());
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["warnings"][0]["pointer"], "/motion/theta_dot");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_searched_rate_in_degrees_warns_in_the_search_result_of_the_api_and_the_command_line() {
    let mut spec = super::server::example("fig16-search.json");
    spec["space"] = json!({
        "l_dot": {"min": -0.003, "max": -0.003, "step": 0.001},
        "theta_dot": {"min": 45.0, "max": 45.0, "step": 1.0},
        "l0": {"min": 0.026, "max": 0.026, "step": 0.002}
    });
    let cli = super::server::command_line_search(&spec).await;
    assert_eq!(cli["warnings"][0]["pointer"], "/space/theta_dot/min", "{cli}");
    assert_eq!(cli["warnings"][1]["pointer"], "/space/theta_dot/max", "{cli}");
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, body) = server.post_json("/api/searches", &spec).await;
    assert_eq!(status, 202, "{body}");
    let job = server
        .wait_done(&format!("/api/searches/{}", body["id"].as_str().unwrap()), std::time::Duration::from_secs(120))
        .await;
    assert_eq!(job["result"]["warnings"], cli["warnings"], "{}", job["result"]);
    server.stop().await;
}

/// A Scenario missing `initial_pose` whose fingers have a negative radius: a structural error and a
/// value error.
fn missing_pose_and_negative_finger() -> Value {
    let mut doc = fig4(0.03, 0.785);
    doc.as_object_mut().unwrap().remove("initial_pose");
    doc["fingers"]["radius"] = json!(-0.005);
    doc
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_missing_field_and_a_bad_value_are_both_reported_by_the_api_and_the_command_line() {
    let doc = missing_pose_and_negative_finger();
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, body) = server.post_json("/api/simulations", &doc).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(pointers(&body), ["/initial_pose", "/fingers/radius"], "{body}");
    assert_eq!(body["errors"][1]["message"], "must be a finite number > 0");
    // A region hears of its bad value beside a missing grid, and of a bad R_a.
    let mut region = super::server::example("table1-a.json");
    region.as_object_mut().unwrap().remove("grid");
    region["object"]["radius"] = json!(0.0);
    region["ra"]["radius"] = json!(-1.0);
    let (status, body) = server.post_json("/api/regions", &region).await;
    assert_eq!(status, 422, "{body}");
    let found = pointers(&body);
    for p in ["/grid", "/object/radius", "/ra/radius"] {
        assert!(found.contains(&p), "{p} in {body}");
    }
    server.stop().await;

    let (code, _, stderr) = super::process::run_on(&["simulate", "-"], &doc);
    assert_eq!(code, 2);
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert_eq!(stderr.trim_end(), "/initial_pose: is required; /fingers/radius: must be a finite number > 0");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_object_ten_metres_across_is_named_as_likely_millimetres_beside_the_error_it_causes() {
    // r_O = 10 "m" (meant as 10 mm): valid on its own, but the chuck's l0 of 30 mm is then inside it.
    let mut doc = fig4(0.03, 0.785);
    doc["object"]["radius"] = json!(10.0);
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, body) = server.post_json("/api/simulations", &doc).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(pointers(&body), ["/motion/l0", "/object/radius"], "{body}");
    let hint = body["errors"][1]["message"].as_str().unwrap();
    assert!(hint.contains("10 looks like millimetres (0.01 m)"), "{hint}");
    // A large part that is consistent runs, and the result warns of it.
    let mut large = fig4(1.6, 0.1);
    large["object"]["radius"] = json!(1.5);
    large["motion"]["l_dot"] = json!(-0.02);
    large["initial_pose"] = json!({"x": 0.01, "y": 0.0, "theta": 0.0});
    let (status, body) = server.post_json("/api/simulations", &large).await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["warnings"][0]["pointer"], "/object/radius", "{body}");
    assert!(body["warnings"][0]["message"].as_str().unwrap().contains("1.5 looks like millimetres"), "{body}");
    server.stop().await;

    let (code, _, stderr) = super::process::run_on(&["simulate", "-"], &doc);
    assert_eq!(code, 2);
    assert!(stderr.starts_with("/motion/l0: must be greater than l_final"), "{stderr}");
    assert!(stderr.contains("/object/radius: 10 m is larger than any part"), "{stderr}");
}
