//! Design jobs (`/api/designs`): the service designs a family as `grasplab design` does, with one
//! worker unit per (hand, part) search, shows its progress, draws its figure, survives SIGKILL, and
//! refuses an empty family with pointers.

use super::design::family;
use super::process::reference;
use super::server::{ChildServer, Database, Server, config, wait_done};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

fn command_line_design(doc: &Value) -> Value {
    let (code, out, err) = reference(&["design", "-"], doc);
    assert_eq!(code, 0, "stderr: {err}");
    out
}

/// A server with one worker unit at a time: the design's units are asked and answered in the
/// command line's order, so its result is the command line's, simulation counts included.
async fn one_worker(db: &Database) -> Server {
    let mut c = config(&db.url());
    c.units.workers = 1;
    Server::start_with(c).await
}

async fn a_design_job_gives_the_command_lines_result_progress_list_and_figure(db: Database) {
    let doc = family();
    let reference = command_line_design(&doc);
    let server = one_worker(&db).await;
    let mut named = doc.clone();
    named["name"] = json!("cell 7 family");
    let (id, job) = server.completed("designs", &named).await;
    assert_eq!(job["result"], reference, "the API's DesignResult is the command line's");
    assert_eq!(job["result"]["certified"], true);
    let pairs = reference["pairs"].as_i64().unwrap();
    assert_eq!(job["progress"]["done"], json!(pairs), "{job}");
    assert_eq!(job["progress"]["total"], json!(pairs), "{job}");
    assert_eq!(job["name"], "cell 7 family");
    // The list carries the candidates without their per-part searches; the best keeps its parts.
    let page = server.get_json("/api/designs?name=cell").await;
    assert_eq!(page["total"], 1, "{page}");
    let listed = &page["items"][0]["result"];
    assert_eq!(listed["best"], reference["best"]);
    for c in listed["candidates"].as_array().unwrap() {
        assert!(c.get("parts").is_none(), "{c}");
    }
    let r = server.get(&format!("/api/designs/{id}/plot")).await;
    assert_eq!(r.status().as_u16(), 200);
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    let svg = r.text().await.unwrap();
    assert!(svg.contains("Candidate hands against the weighted cycle time"), "the figure is the design's");
    // Each part's figure is the best hand's optimal strategy for it, titled with the part's name.
    let parts = doc["parts"].as_array().unwrap();
    for (k, part) in parts.iter().enumerate() {
        let r = server.get(&format!("/api/designs/{id}/parts/{k}/strategy-plot")).await;
        assert_eq!(r.status().as_u16(), 200, "part {k}");
        let svg = r.text().await.unwrap();
        let name = part["name"].as_str().unwrap();
        assert!(svg.contains(&format!("{name}: the best hand")), "part {k}: {name}");
        assert!(svg.contains("optimal robust strategy, with R_a and its R_g"), "part {k}");
    }
    let r = server.get(&format!("/api/designs/{id}/parts/{}/strategy-plot", parts.len())).await;
    assert_eq!(r.status().as_u16(), 404, "no such part");
}

async fn two_workers_sharing_a_design_find_the_command_lines_best_hand_total_and_optima(db: Database) {
    let mut doc = family();
    doc["method"] = json!("exhaustive");
    let reference = command_line_design(&doc);
    let mut c = config(&db.url());
    c.units.workers = 2;
    let server = Server::start_with(c).await;
    let (_, job) = server.completed("designs", &doc).await;
    let result = &job["result"];
    // Answers arrive in any order: the proved best is the same, whatever the losers cost.
    assert_eq!(result["certified"], reference["certified"]);
    assert_eq!(result["best"]["hand"], reference["best"]["hand"], "{result}");
    let (a, b) = (result["best"]["total_time"].as_f64().unwrap(), reference["best"]["total_time"].as_f64().unwrap());
    assert!((a - b).abs() <= 1e-9 * b, "{a} against {b}");
    for (p, part) in reference["best"]["parts"].as_array().unwrap().iter().enumerate() {
        assert_eq!(result["best"]["parts"][p]["optimum"], part["optimum"], "part {p}");
    }
    let statuses =
        |r: &Value| r["candidates"].as_array().unwrap().iter().map(|c| c["status"].clone()).collect::<Vec<_>>();
    assert_eq!(statuses(result), statuses(&reference), "brute force decides every candidate the same way");
}

async fn an_empty_or_degenerate_family_is_a_422_naming_each_field(db: Database) {
    let server = Server::start(&db).await;
    let mut doc = family();
    doc["parts"] = json!([]);
    doc["hands"]["fingers"] = json!([]);
    let (status, body) = server.post_json("/api/designs", &doc).await;
    assert_eq!(status, 422, "{body}");
    let pointers: Vec<&str> = body["errors"].as_array().unwrap().iter().filter_map(|e| e["pointer"].as_str()).collect();
    assert!(pointers.contains(&"/parts"), "{body}");
    assert!(pointers.contains(&"/hands/fingers"), "{body}");
    let page = server.get_json("/api/designs").await;
    assert_eq!(page["total"], 0, "nothing was stored: {page}");
}

async fn a_design_part_may_name_a_stored_object(db: Database) {
    let server = one_worker(&db).await;
    let doc = family();
    let (status, stored) =
        server.post_json("/api/objects", &json!({"name": "washer", "spec": doc["parts"][0]["object"]})).await;
    assert_eq!(status, 201, "{stored}");
    let mut by_reference = doc.clone();
    let part = by_reference["parts"][0].as_object_mut().unwrap();
    part.remove("object");
    part.insert("object_id".into(), stored["id"].clone());
    let (_, job) = server.completed("designs", &by_reference).await;
    assert_eq!(job["result"], command_line_design(&doc), "a referenced object designs as the inline one");
    let mut unknown = doc.clone();
    unknown["parts"][1]["object_id"] = json!("00000000-0000-4000-8000-000000000000");
    unknown["parts"][1].as_object_mut().unwrap().remove("object");
    let (status, body) = server.post_json("/api/designs", &unknown).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/parts/1/object_id", "{body}");
}

/// Two parts on a chuck of three 5 mm fingers: `washer` is a stand-in for the calibrated disc, and the
/// second friction candidate for a calibrated fingertip.
fn calibrated_family(centre_calibration: &Value, friction_calibration: &Value) -> Value {
    let ra = json!({"shape": "disc", "center": [0.0, 0.0], "radius": 0.003});
    let mut doc = family();
    doc["parts"] = json!([
        {"name": "washer", "calibration_id": centre_calibration, "ra": ra, "weight": 2},
        {"name": "pin", "object": {"shape": "disc", "radius": 0.006}, "ra": ra},
    ]);
    doc["hands"] = json!({"kind": "chuck", "fingers": [3], "finger_radius": [0.005],
                          "friction": [0.0, {"calibration_id": friction_calibration}]});
    doc
}

async fn a_design_builds_on_calibrations_a_part_on_its_calibrated_feet_and_a_calibrated_fingertip(db: Database) {
    use super::calibration::{calibration_spec, equal_feet, hidden_friction_trials, pressure_centre_spec};
    let mut c = config(&db.url());
    c.units.workers = 2;
    let server = Server::start_with(c).await;
    let centre = server.submit("calibrations", &pressure_centre_spec()).await;
    let friction = server.submit("calibrations", &calibration_spec(&hidden_friction_trials(0.3, 20), 15)).await;
    let calibrated = |id: &str| format!("/api/calibrations/{id}");
    let centre_job = server.wait_done(&calibrated(&centre), Duration::from_secs(600)).await;
    let friction_job = server.wait_done(&calibrated(&friction), Duration::from_secs(600)).await;
    assert_eq!((&centre_job["status"], &friction_job["status"]), (&json!("completed"), &json!("completed")));
    let fitted_x = centre_job["result"]["parameters"]["pressure_centre_x"].as_f64().unwrap();
    let fitted_mu = &friction_job["result"]["parameters"]["finger_friction"];

    let (_, job) = server.completed("designs", &calibrated_family(&json!(centre), &json!(friction))).await;
    // The stored design holds the values it was computed with: the calibration's disc, its feet
    // loaded at the fitted centre of pressure (the other coordinate as the trials had it), and the
    // fitted friction as the second candidate fingertip.
    let spec = &job["spec"];
    let washer = &spec["parts"][0];
    assert_eq!(washer["object"], centre_job["spec"]["groups"][0]["object"], "{spec}");
    let points = washer["support"]["pressure"]["points"].as_array().unwrap();
    let feet = equal_feet();
    let mut centre_of_pressure = [0.0; 2];
    let mut total = 0.0;
    for (k, point) in points.iter().enumerate() {
        let [x, y, w] = [0, 1, 2].map(|i| point[i].as_f64().unwrap());
        assert_eq!([point[0].clone(), point[1].clone()], [feet[k][0].clone(), feet[k][1].clone()], "the feet stay put");
        assert!(w > 0.0, "{points:?}");
        centre_of_pressure = [centre_of_pressure[0] + w * x, centre_of_pressure[1] + w * y];
        total += w;
    }
    assert!((total - 1.0).abs() < 1e-12, "the loads carry the whole weight: {total}");
    assert!((centre_of_pressure[0] - fitted_x).abs() < 1e-12, "{centre_of_pressure:?} against x = {fitted_x}");
    assert!((centre_of_pressure[1] - (-0.002 / 3.0)).abs() < 1e-12, "{centre_of_pressure:?}");
    assert_eq!(spec["hands"]["friction"], json!([0.0, fitted_mu]), "{spec}");
    assert!(spec["parts"][0].get("calibration_id").is_none(), "{spec}");
    // Designed as the command line designs the document with the values written out.
    assert_eq!(job["result"], command_line_design(spec), "the calibrated values are the ones computed with");
    assert_eq!(job["result"]["candidates"].as_array().unwrap().len(), 2);

    // A region (any document with an object) takes the calibrated part the same way.
    let mut region = centre_job["spec"]["groups"][0].clone();
    for field in ["object", "support", "bench", "fit"] {
        region.as_object_mut().unwrap().remove(field);
    }
    region["calibration_id"] = json!(centre);
    region["grid"] = json!({"x": [-0.012, 0.012], "y": [-0.012, 0.012], "step": 0.003});
    let (_, job) = server.completed("regions", &region).await;
    assert_eq!(job["spec"]["support"], washer["support"], "{}", job["spec"]);
    let (code, cli, err) = super::process::reference(&["region", "-"], &job["spec"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(job["result"]["rows"], cli["rows"], "the region of the calibrated part is the command line's");

    // Each kind of calibration says something about one thing only, and only once it is fitted.
    let cases = [
        (calibrated_family(&json!(friction), &json!(friction)), "/parts/0/calibration_id", "belongs to the hand"),
        (calibrated_family(&json!(centre), &json!(centre)), "/hands/friction/1/calibration_id", "belongs to the part"),
        (
            calibrated_family(&json!("00000000-0000-4000-8000-000000000000"), &json!(friction)),
            "/parts/0/calibration_id",
            "no calibration job",
        ),
        (
            {
                let mut both = calibrated_family(&json!(centre), &json!(friction));
                both["parts"][0]["object"] = json!({"shape": "disc", "radius": 0.01});
                both
            },
            "/parts/0/object",
            "given both here and by /parts/0/calibration_id",
        ),
    ];
    for (doc, pointer, message) in cases {
        let (status, body) = server.post_json("/api/designs", &doc).await;
        assert_eq!(status, 422, "{body}");
        assert_eq!(body["errors"][0]["pointer"], pointer, "{body}");
        assert!(body["errors"][0]["message"].as_str().unwrap().contains(message), "{body}");
    }
    // A calibration that has not finished has no fitted value to lend.
    let pending = server.submit("calibrations", &calibration_spec(&hidden_friction_trials(0.3, 20), 401)).await;
    let (status, _) = server.post_json(&format!("/api/calibrations/{pending}/cancel"), &json!(null)).await;
    assert_eq!(status, 202);
    let (status, body) = server.post_json("/api/designs", &calibrated_family(&json!(centre), &json!(pending))).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], "/hands/friction/1/calibration_id", "{body}");
    assert!(body["errors"][0]["message"].as_str().unwrap().contains("only a completed calibration"), "{body}");
}

async fn a_stored_result_that_does_not_decode_is_a_server_error_never_a_job_without_a_result(db: Database) {
    let server = one_worker(&db).await;
    let (id, _) = server.completed("designs", &family()).await;
    let (healthy, _) = server.completed("designs", &family()).await;
    let store = grasplab::db::Db::connect(&db.url(), 1).await.expect("the database opens");
    // Cut short, as a disk that filled up mid-write would leave it (the list reads the summary).
    let corrupt = "UPDATE jobs SET result = '{\"best\": ', summary = '{\"best\": ' WHERE id = $1";
    sqlx::query(corrupt).bind(&id).execute(store.pool()).await.unwrap();
    let r = server.get(&format!("/api/designs/{id}")).await;
    assert_eq!(r.status().as_u16(), 500, "a corrupt row is not shown as a job without a result");
    let problem: Value = r.json().await.unwrap();
    assert_eq!(problem["status"], 500, "{problem}");
    assert_eq!(server.get("/api/designs").await.status().as_u16(), 500, "nor listed as one");
    let other = server.get_json(&format!("/api/designs/{healthy}")).await;
    assert_eq!(other["status"], "completed", "the other jobs read as before");
}

on_both_backends!(
    a_stored_result_that_does_not_decode_is_a_server_error_never_a_job_without_a_result,
    a_design_job_gives_the_command_lines_result_progress_list_and_figure,
    two_workers_sharing_a_design_find_the_command_lines_best_hand_total_and_optima,
    an_empty_or_degenerate_family_is_a_422_naming_each_field,
    a_design_part_may_name_a_stored_object,
    a_design_builds_on_calibrations_a_part_on_its_calibrated_feet_and_a_calibrated_fingertip,
);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_design_killed_with_sigkill_mid_run_finishes_on_restart_with_the_command_lines_result() {
    // A finer R_a lattice than the other tests': a few seconds to kill it in.
    let mut doc = family();
    doc["grid_step"] = json!(0.001);
    let reference = command_line_design(&doc);
    let db = Database::new();
    let client = db.client().await;
    let server = ChildServer::start(&db);
    let r = client.post(server.url("/api/designs")).json(&doc).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let id = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
    let path = format!("/api/designs/{id}");
    // Killed once a pair is settled and the design still runs: mid-way, with units done and out.
    let started = Instant::now();
    loop {
        let job: Value = client.get(server.url(&path)).send().await.unwrap().json().await.unwrap();
        assert_ne!(job["status"], "completed", "the design ended before it could be killed: {job}");
        if job["progress"]["done"].as_i64().unwrap_or(0) >= 1 {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(120), "no pair settled: {job}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    server.kill();
    let server = ChildServer::start(&db);
    let job = wait_done(&client, &server.url(&path), Duration::from_secs(300)).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert_eq!(job["result"], reference, "the restarted design's result is the command line's");
}
