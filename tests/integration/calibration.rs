//! Calibration from bench trials: `grasplab calibrate` on trials the simulator made at a
//! fingertip friction the test hides, from a document and from a CSV file, and `POST /api/calibrations`
//! agreeing with it.

use super::process::run_on as grasplab;
use super::server::{ChildServer, Database, Server, example, wait_done};
use serde_json::{Value, json};
use std::time::Duration;

const JOB_TIMEOUT: Duration = Duration::from_secs(180);

/// Table I (a)'s setup (no lattice, no R_a).
fn setup() -> Value {
    let mut s = example("table1-a.json");
    let m = s.as_object_mut().unwrap();
    m.remove("grid");
    m.remove("ra");
    s
}

/// Bench trials made by the simulator at `mu` on a 2 mm grid over ±16 mm, every `flip_every`-th label
/// flipped (0: none); interference poses are left out as a bench would.
pub(crate) fn hidden_friction_trials(mu: f64, flip_every: usize) -> Vec<Value> {
    let mut spec = example("table1-a.json");
    spec["fingers"]["friction"] = json!(mu);
    spec["grid"] = json!({"x": [-0.016, 0.016], "y": [-0.016, 0.016], "step": 0.002});
    spec.as_object_mut().unwrap().remove("ra");
    let (code, region, _) = super::process::reference(&["region", "-"], &spec);
    assert_eq!(code, 0);
    let (x0, y0) = (region["grid"]["x0"].as_f64().unwrap(), region["grid"]["y0"].as_f64().unwrap());
    let mut out = Vec::new();
    for (k, row) in region["rows"].as_array().unwrap().iter().enumerate() {
        for (i, c) in row.as_str().unwrap().chars().enumerate() {
            if c != 'I' {
                let flip = flip_every > 0 && out.len() % flip_every == flip_every - 1;
                let x = ((x0 + i as f64 * 0.002) * 1e4).round() / 1e4;
                let y = ((y0 + k as f64 * 0.002) * 1e4).round() / 1e4;
                out.push(json!({"x": x, "y": y, "success": (c == 'G') != flip}));
            }
        }
    }
    out
}

#[test]
fn grasplab_calibrate_recovers_a_hidden_fingertip_friction_from_a_document_and_from_csv() {
    let trials = hidden_friction_trials(0.3, 20);
    let mut spec = setup();
    spec["bench"] = json!(trials);
    spec["fit"] = json!({"finger_friction": {"min": 0.0, "max": 1.0}});
    let (code, r, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(code, 0, "{err}");
    let mu = r["parameters"]["finger_friction"].as_f64().unwrap();
    let [lo, hi] = [0, 1].map(|i| r["confidence"]["finger_friction"][i].as_f64().unwrap());
    assert!((mu - 0.3).abs() < 0.05 && lo <= 0.3 && 0.3 <= hi, "{mu} in [{lo}, {hi}]");
    assert_eq!(r["confidence"]["level"], 0.95);
    assert!((r["label_noise"].as_f64().unwrap() - 0.05).abs() < 0.03, "{}", r["label_noise"]);
    let (before, after) = (&r["agreement"]["before"], &r["agreement"]["after"]);
    assert!(after["accuracy"].as_f64() > before["accuracy"].as_f64(), "{before} -> {after}");
    for field in ["accuracy", "iou", "true_positive", "false_positive", "true_negative", "false_negative"] {
        assert!(after.get(field).is_some(), "{field}");
    }
    assert!(r["cross_validation"]["accuracy"].as_f64().unwrap() > 0.85);
    assert!(r["profile"].as_array().unwrap().len() >= 41);

    // The same trials from a CSV file give the same answer.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bench.csv");
    let mut text = String::from("x,y,success\n");
    for t in &trials {
        text.push_str(&format!("{},{},{}\n", t["x"], t["y"], t["success"]));
    }
    std::fs::write(&csv, text).unwrap();
    let plot = dir.path().join("profile.svg");
    spec.as_object_mut().unwrap().remove("bench");
    let (code, from_csv, err) =
        grasplab(&["calibrate", "-", "--bench", csv.to_str().unwrap(), "--plot", plot.to_str().unwrap()], &spec);
    assert_eq!(code, 0, "{err}");
    assert_eq!(from_csv["parameters"], r["parameters"]);
    assert_eq!(from_csv["confidence"], r["confidence"]);
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

#[test]
fn grasplab_calibrate_names_the_field_of_a_bad_document() {
    let mut spec = setup();
    spec["bench"] = json!([{"x": 4.0, "y": 0.0, "success": true}]);
    spec["fit"] = json!({"finger_friction": {"min": 0.5, "max": 0.2}});
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(code, 2);
    assert!(err.contains("/fit/finger_friction/max") || err.contains("/bench/0/x"), "{err}");
    spec["fit"] = json!({"finger_friction": {"min": 0.0, "max": 1.0}});
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(code, 2);
    assert!(err.contains("/bench/0/x: must be at most 1 m") && err.contains("millimetres"), "{err}");
    spec.as_object_mut().unwrap().remove("bench");
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!((code, err.contains("/bench: is required")), (2, true), "{err}");
}

/// A CalibrationSpec of Table I (a) over `trials`.
pub(crate) fn calibration_spec(trials: &[Value], steps: usize) -> Value {
    let mut spec = setup();
    spec["bench"] = json!(trials);
    spec["fit"] = json!({"finger_friction": {"min": 0.0, "max": 1.0, "steps": steps}});
    spec
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calibration_job_agrees_with_the_command_line_and_applies_as_a_calibrated_hand() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let trials = hidden_friction_trials(0.3, 20);
    let spec = calibration_spec(&trials, 41);
    let r = server.post("/api/calibrations", &spec).await;
    assert_eq!(r.status().as_u16(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let job = server.wait_done(&location, JOB_TIMEOUT).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert_eq!(job["progress"]["done"], job["progress"]["total"]);
    let (code, cli, _) = super::process::reference(&["calibrate", "-"], &spec);
    assert_eq!(code, 0);
    assert_eq!(job["result"], cli, "the API's CalibrationResult is the command line's");
    let listed = server.get_json("/api/calibrations").await;
    assert_eq!(listed["total"], 1);
    assert_eq!(listed["items"][0]["result"]["parameters"], cli["parameters"]);
    let id = job["id"].as_str().unwrap();
    let svg = server.get(&format!("/api/calibrations/{id}/plot")).await.text().await.unwrap();
    assert!(svg.contains("<svg") && svg.contains("confidence set"));

    // Apply: a stored hand with the fitted friction, usable by the next region.
    let (status, applied) =
        server.post_json(&format!("/api/calibrations/{id}/apply"), &json!({"name": "normal, calibrated"})).await;
    assert_eq!(status, 201, "{applied}");
    let hand = server.get_json(&format!("/api/hands/{}", applied["hand_id"].as_str().unwrap())).await;
    assert_eq!(hand["spec"]["fingers"]["friction"], cli["parameters"]["finger_friction"]);

    // From a stored verification: its region's setup and its outcomes.
    let mut region = example("table1-a.json");
    region["grid"] = json!({"x": [-0.016, 0.016], "y": [-0.016, 0.016], "step": 0.002});
    region.as_object_mut().unwrap().remove("ra");
    let r = server.post("/api/regions", &region).await;
    let region_id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    server.wait_done(&format!("/api/regions/{region_id}"), JOB_TIMEOUT).await;
    let outcomes: Vec<Value> = trials
        .iter()
        .map(|t| json!({"x": t["x"], "y": t["y"], "success": t["success"], "fingertip": "normal"}))
        .collect();
    let (status, v) =
        server.post_json("/api/verifications", &json!({"region_id": region_id, "outcomes": outcomes})).await;
    assert_eq!(status, 201, "{v}");
    let from_v = json!({"verification_id": v["id"], "fingertip": "normal", "fit": {"finger_friction": {"min": 0.0, "max": 1.0}}});
    let r = server.post("/api/calibrations", &from_v).await;
    assert_eq!(r.status().as_u16(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let job = server.wait_done(&location, JOB_TIMEOUT).await;
    assert_eq!(job["result"]["parameters"], cli["parameters"], "{job}");
    // Bad requests: an unknown verification, a label with no outcome.
    let missing =
        json!({"verification_id": uuid::Uuid::new_v4(), "fit": {"finger_friction": {"min": 0.0, "max": 1.0}}});
    assert_eq!(server.post("/api/calibrations", &missing).await.status().as_u16(), 404);
    let (status, p) = server
        .post_json("/api/calibrations", &json!({"verification_id": v["id"], "fingertip": "bearing", "fit": {"finger_friction": {"min": 0.0, "max": 1.0}}}))
        .await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/verification_id")), "{p}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calibration_killed_with_sigkill_is_fitted_again_on_restart_and_gives_the_same_answer() {
    let db = Database::new();
    let client = db.client().await;
    let lease = ["--lease-seconds", "3"];
    let server = ChildServer::start_with(&db, &lease);
    // A fine profile (401 points over 250 trials) takes a few seconds: long enough to be killed.
    let spec = calibration_spec(&hidden_friction_trials(0.3, 20), 401);
    let r = client.post(server.url("/api/calibrations")).json(&spec).send().await.unwrap();
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    loop {
        let job: Value =
            client.get(server.url(&format!("/api/calibrations/{id}"))).send().await.unwrap().json().await.unwrap();
        assert_ne!(job["status"], "completed", "the calibration ended before it could be killed");
        if job["status"] == "running" && job["progress"]["done"].as_i64() > Some(0) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    server.kill();
    let server = ChildServer::start_with(&db, &lease);
    let job = wait_done(&client, &server.url(&format!("/api/calibrations/{id}")), JOB_TIMEOUT).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert!(job["attempts"].as_i64().unwrap() >= 2, "the unit was claimed again: {job}");
    let (_, cli, _) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(job["result"], cli);
    assert!(server.terminate().success());
}

/// The Fig. 16 problem cut to 2 × 2 × 4 strategies, searched exhaustively.
fn small_search() -> Value {
    let mut spec = example("fig16-search.json");
    spec["space"]["l_dot"] = json!({"min": -0.003, "max": -0.0028, "step": 0.0002});
    // The two fastest spins of the paper's space: its last two theta_dot values.
    let theta = spec["space"]["theta_dot"].clone();
    let (max, step) = (theta["max"].as_f64().unwrap(), theta["step"].as_f64().unwrap());
    spec["space"]["theta_dot"] = json!({"min": max - step, "max": max, "step": step});
    spec["space"]["l0"] = json!({"min": 0.026, "max": 0.032, "step": 0.002});
    spec["method"] = json!("exhaustive");
    spec
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn regions_and_searches_over_a_model_set_hold_for_every_model_through_the_cli_and_the_api() {
    // Table I (d) over mu_c in {0, 0.05, 0.1}: the success-probability map counts the models that grasp.
    let mut region = example("table1-d.json");
    region["grid"]["step"] = json!(0.001);
    region["model_set"] = json!({"finger_friction": {"min": 0.0, "max": 0.1, "samples": 3}});
    let (code, r, _) = grasplab(&["region", "-"], &region);
    assert_eq!(code, 0);
    let m = &r["model_set"];
    assert_eq!(m["finger_friction"], json!([0.0, 0.05, 0.1]));
    let per_model: Vec<u64> = m["permissible"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert!(r["permissible"].as_u64().unwrap() <= *per_model.iter().min().unwrap());
    let rows = r["rows"].as_array().unwrap();
    let probability = &m["success_probability"][0];
    for (k, row) in rows.iter().enumerate() {
        for (i, c) in row.as_str().unwrap().chars().enumerate() {
            let p = probability[k][i].as_f64().unwrap();
            assert_eq!(c == 'G', (p - 1.0).abs() < 1e-12, "({i}, {k}): {c} with probability {p}");
        }
    }

    // A search under the set is feasible exactly where it is feasible for each model alone.
    let robust = {
        let mut s = small_search();
        s["model_set"] = json!({"finger_friction": [0.0, 0.2]});
        s
    };
    let feasible = |result: &Value| -> Vec<(String, bool)> {
        result["trials"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| (t["params"].to_string(), t["feasible"].as_bool().unwrap()))
            .collect()
    };
    let (_, all, _) = grasplab(&["search", "-"], &robust);
    let each: Vec<Vec<(String, bool)>> = [0.0, 0.2]
        .iter()
        .map(|mu| {
            let mut s = small_search();
            s["fingers"]["friction"] = json!(mu);
            feasible(&grasplab(&["search", "-"], &s).1)
        })
        .collect();
    let expected: Vec<(String, bool)> = each[0].iter().zip(&each[1]).map(|(a, b)| (a.0.clone(), a.1 && b.1)).collect();
    assert_eq!(feasible(&all), expected);
    assert!(
        expected.iter().any(|e| !e.1) && expected.iter().any(|e| e.1),
        "the set changes some verdicts: {expected:?}"
    );

    // The service gives the command line's answers.
    let db = Database::new();
    let server = Server::start(&db).await;
    for (collection, spec, cli) in [("regions", &region, &r), ("searches", &robust, &all)] {
        let resp = server.post(&format!("/api/{collection}"), spec).await;
        assert_eq!(resp.status().as_u16(), 202);
        let location = resp.headers()["location"].to_str().unwrap().to_string();
        let job = server.wait_done(&location, JOB_TIMEOUT).await;
        assert_eq!(job["status"], "completed", "{job}");
        if collection == "regions" {
            assert_eq!(job["result"]["model_set"], cli["model_set"]);
            assert_eq!(job["result"]["rows"], cli["rows"]);
        } else {
            assert_eq!(feasible(&job["result"]), feasible(cli));
            assert_eq!(job["result"]["optimum"], cli["optimum"]);
        }
    }
}

/// The three feet of equal loads of [`off_centre_trials`]' document (centroid (0, -2/3) mm).
pub(crate) fn equal_feet() -> Value {
    json!([[-0.006, -0.004, 1], [0.006, -0.004, 1], [0.0, 0.006, 1]])
}

/// Bench trials made by the simulator with Table I (a)'s disc on [`equal_feet`] but its weight 2 mm
/// right of their centroid, on a 2 mm grid over ±16 mm (interference poses left out).
pub(crate) fn off_centre_trials() -> Vec<Value> {
    let mut truth = example("table1-a.json");
    truth["grid"] = json!({"x": [-0.016, 0.016], "y": [-0.016, 0.016], "step": 0.002});
    truth.as_object_mut().unwrap().remove("ra");
    // Loads putting the centre of pressure at (2, -2/3) mm: barycentric coordinates in the triangle.
    truth["support"] = json!({"pressure": {"kind": "points", "points": [[-0.006, -0.004, 1.0 / 6.0], [0.006, -0.004, 0.5], [0.0, 0.006, 1.0 / 3.0]]}});
    let (code, region, err) = super::process::reference(&["region", "-"], &truth);
    assert_eq!(code, 0, "{err}");
    let (x0, y0) = (region["grid"]["x0"].as_f64().unwrap(), region["grid"]["y0"].as_f64().unwrap());
    let mut bench = Vec::new();
    for (k, row) in region["rows"].as_array().unwrap().iter().enumerate() {
        for (i, c) in row.as_str().unwrap().chars().enumerate() {
            if c != 'I' {
                bench.push(json!({"x": x0 + i as f64 * 0.002, "y": y0 + k as f64 * 0.002, "success": c == 'G'}));
            }
        }
    }
    bench
}

/// A CalibrationSpec of the centre of pressure along X over [`off_centre_trials`].
pub(crate) fn pressure_centre_spec() -> Value {
    let mut spec = setup();
    spec["support"] = json!({"pressure": {"kind": "points", "points": equal_feet()}});
    spec["bench"] = json!(off_centre_trials());
    spec["fit"] = json!({"pressure_centre_x": {"min": -0.0035, "max": 0.0035, "steps": 15}});
    spec
}

#[test]
fn grasplab_calibrate_fits_the_centre_of_pressure_of_a_part_on_three_feet() {
    // The document's equal loads are the "before" model, the fitted centre of pressure the "after".
    let mut spec = pressure_centre_spec();
    let (code, r, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(code, 0, "{err}");
    let x = r["parameters"]["pressure_centre_x"].as_f64().unwrap();
    assert!((x - 0.002).abs() < 5e-4, "{r}");
    let [lo, hi] = [0, 1].map(|i| r["confidence"]["pressure_centre_x"][i].as_f64().unwrap());
    assert!(lo <= 0.002 && 0.002 <= hi, "[{lo}, {hi}]");
    assert!(r["agreement"]["after"]["accuracy"].as_f64() > r["agreement"]["before"]["accuracy"].as_f64());
    // The parameter needs three feet, and a range inside their triangle.
    spec["fit"] = json!({"pressure_centre_x": {"min": -0.005, "max": 0.0035}});
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!(code, 2);
    assert!(err.contains("/fit/pressure_centre_x: must stay within"), "{err}");
    spec.as_object_mut().unwrap().remove("support");
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!((code, err.contains("needs a support of exactly three feet")), (2, true), "{err}");
    spec["fit"] = json!({"finger_friction": {"min": 0.0, "max": 1.0}, "pressure_centre_x": {"min": 0.0, "max": 0.001}});
    let (code, _, err) = grasplab(&["calibrate", "-"], &spec);
    assert_eq!((code, err.contains("/fit: name exactly one parameter")), (2, true), "{err}");
}
