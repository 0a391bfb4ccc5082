//! Bench data through the service: a verification's agreement with its simulated region (Fig. 14),
//! and a search whose trials a bench answers, mixed with the simulator's.

use super::api::{JOB_TIMEOUT, assert_paper_optimum, close};
use super::server::{Database, Server, example};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::time::Duration;

on_both_backends!(
    a_bench_verification_reports_its_agreement_with_the_simulated_region_as_fig_14,
    a_bench_search_proposes_trials_continues_from_uploaded_outcomes_and_mixes_oracles,
);

/// Bench outcomes from the region's own cells on the paper's 2 mm test lattice, with every seventh
/// compared pose flipped, and one pose off the lattice; returns them with the confusion matrix they
/// must give.
fn bench_outcomes(cells_csv: &str) -> (Vec<Value>, [u64; 5]) {
    let mut outcomes = Vec::new();
    let [mut tp, mut fp, mut tn, mut fn_, mut excluded] = [0u64; 5];
    let mut compared = 0;
    for line in cells_csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (x, y): (f64, f64) = (f[0].parse().unwrap(), f[1].parse().unwrap());
        let on_test_lattice = |v: f64| ((v / 0.002).round() * 0.002 - v).abs() < 1e-9 && v.abs() <= 0.02 + 1e-9;
        if !(on_test_lattice(x) && on_test_lattice(y)) {
            continue;
        }
        let simulated = f[3] == "grasped";
        let mut success = simulated;
        if f[3] == "interference" {
            excluded += 1;
        } else {
            compared += 1;
            if compared % 7 == 0 {
                success = !success;
            }
            match (simulated, success) {
                (true, true) => tp += 1,
                (true, false) => fp += 1,
                (false, false) => tn += 1,
                (false, true) => fn_ += 1,
            }
        }
        outcomes.push(json!({"x": x, "y": y, "success": success, "fingertip": "frictionless"}));
    }
    // Off the lattice and well inside R_g: simulated on its own, and grasped.
    outcomes.push(json!({"x": 0.0011, "y": 0.0003, "success": true, "fingertip": "normal", "notes": "off-lattice"}));
    tp += 1;
    (outcomes, [tp, fp, tn, fn_, excluded])
}

async fn a_bench_verification_reports_its_agreement_with_the_simulated_region_as_fig_14(db: Database) {
    let server = Server::start(&db).await;
    let (region, _) = server.completed("regions", &example("table1-a.json")).await;
    let cells = server.get(&format!("/api/regions/{region}/cells.csv")).await.text().await.unwrap();
    let (outcomes, [tp, fp, tn, fn_, excluded]) = bench_outcomes(&cells);
    let r = server
        .post("/api/verifications", &json!({"region_id": region, "name": "Fig. 14 (a)", "outcomes": outcomes}))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let v: Value = r.json().await.unwrap();
    let a = &v["agreement"];
    assert_eq!(
        [&a["true_positive"], &a["false_positive"], &a["true_negative"], &a["false_negative"], &a["excluded"]],
        [tp, fp, tn, fn_, excluded].map(Value::from).each_ref()
    );
    assert!(close(&a["accuracy"], (tp + tn) as f64 / (tp + fp + tn + fn_) as f64));
    assert!(close(&a["iou"], tp as f64 / (tp + fp + fn_) as f64));
    assert_eq!(a["simulated_off_lattice"], 1);
    assert_eq!(a["by_fingertip"]["normal"]["true_positive"], 1);
    assert_eq!(a["disagreements"].as_array().unwrap().len() as u64, fp + fn_);

    // The same outcomes as CSV agree in the same way.
    let mut csv = String::from("x,y,success,fingertip,notes\n");
    for o in &outcomes {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            o["x"],
            o["y"],
            o["success"],
            o["fingertip"].as_str().unwrap(),
            o["notes"].as_str().unwrap_or("")
        ));
    }
    let r = server.post_text(&format!("/api/verifications?region_id={region}&name=csv"), "text/csv", csv).await;
    assert_eq!(r.status().as_u16(), 201);
    let w: Value = r.json().await.unwrap();
    assert_eq!(w["agreement"], v["agreement"]);

    let id = v["id"].as_str().unwrap();
    let full = server.get_json(&format!("/api/verifications/{id}")).await;
    assert_eq!(full["outcomes"].as_array().unwrap().len(), outcomes.len());
    let exported = server.get(&format!("/api/verifications/{id}/outcomes.csv")).await.text().await.unwrap();
    assert_eq!(exported.lines().count(), outcomes.len() + 1);
    let plot = server.get(&format!("/api/verifications/{id}/plot")).await.text().await.unwrap();
    assert!(plot.contains("<svg") && plot.contains("normal fingertip"));
    let listed = server.get_json(&format!("/api/verifications?region_id={region}")).await;
    assert_eq!(listed["total"], 2);

    // The region against its verification: the comparison counts the same matrix on the shared poses
    // (all but the off-lattice one).
    let cmp = server.get_json(&format!("/api/compare?a={region}&b={id}")).await;
    assert_eq!(cmp["a"]["kind"], "region");
    assert_eq!(cmp["b"]["kind"], "verification");
    assert_eq!(cmp["comparison"]["shared"].as_u64(), Some(outcomes.len() as u64 - 1));
    assert_eq!(cmp["comparison"]["agreement"]["true_positive"].as_u64(), Some(tp - 1));
    assert_eq!(cmp["comparison"]["only_a"].as_array().unwrap().len() as u64, fp);

    let (status, p) = server
        .post_json(
            "/api/verifications",
            &json!({"region_id": region, "outcomes": [{"x": "a", "y": 0, "success": true}]}),
        )
        .await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/outcomes/0/x")));
    let r = server
        .post_text(&format!("/api/verifications?region_id={region}"), "text/csv", "x,y,success\n0,0,perhaps\n")
        .await;
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["errors"][0]["pointer"], "/outcomes/0/success");
}

async fn a_bench_search_proposes_trials_continues_from_uploaded_outcomes_and_mixes_oracles(db: Database) {
    let server = Server::start(&db).await;
    let mut spec = example("fig16-search.json");
    spec["oracle"] = json!("bench");
    let id = server.submit("searches", &spec).await;
    let proposal = loop {
        let r = server.get(&format!("/api/searches/{id}/proposal")).await;
        if r.status().is_success() {
            break r.json::<Value>().await.unwrap();
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(proposal["trial_index"], 1);
    let points = proposal["points"].as_array().unwrap();
    assert_eq!(points.len(), 1257, "the paper's R_a lattice");
    let job = server.get_json(&format!("/api/searches/{id}")).await;
    assert_eq!((job["status"].as_str(), job["oracle"].as_str()), (Some("running"), Some("bench")));
    // Waiting for people, it is `running` in the API but `waiting` in the metrics, where
    // `running` counts the jobs that workers run.
    let text = server.get("/metrics").await.text().await.unwrap();
    let metrics: HashMap<&str, &str> = text.lines().filter_map(|l| l.rsplit_once(' ')).collect();
    assert_eq!(metrics.get("grasplab_jobs{kind=\"search\",status=\"waiting\"}"), Some(&"1"), "{text}");
    assert_eq!(metrics.get("grasplab_jobs{kind=\"search\",status=\"running\"}"), Some(&"0"), "{text}");

    // A stale trial number and an incomplete answer are refused.
    let (status, _) =
        server.post_json(&format!("/api/searches/{id}/bench-trials"), &json!({"trial_index": 2, "outcomes": []})).await;
    assert_eq!(status, 409);
    let ok = json!({"x": points[0][0], "y": points[0][1], "success": true});
    let (status, p) = server
        .post_json(&format!("/api/searches/{id}/bench-trials"), &json!({"trial_index": 1, "outcomes": [ok]}))
        .await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/outcomes")));

    // The bench: the first point fails.
    let fail = json!({"x": points[0][0], "y": points[0][1], "success": false});
    let (status, trial) = server
        .post_json(&format!("/api/searches/{id}/bench-trials"), &json!({"trial_index": 1, "outcomes": [fail]}))
        .await;
    assert_eq!(status, 201, "{trial}");
    assert_eq!((trial["feasible"].as_bool(), trial["oracle"].as_str()), (Some(false), Some("bench")));
    let next = loop {
        let r = server.get(&format!("/api/searches/{id}/proposal")).await;
        if r.status().is_success() {
            let p: Value = r.json().await.unwrap();
            if p["trial_index"] == 2 {
                break p;
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_ne!(next["params"], proposal["params"]);

    // The simulator takes over and finishes the search from the bench's trial.
    let (status, _) = server.post_json(&format!("/api/searches/{id}/oracle"), &json!({"oracle": "simulation"})).await;
    assert_eq!(status, 202);
    let job = server.wait_done(&format!("/api/searches/{id}"), JOB_TIMEOUT).await;
    assert_eq!(job["status"], "completed", "{job}");
    assert_paper_optimum(&job["result"]);
    let trials = server.get_json(&format!("/api/searches/{id}/trials")).await;
    let oracles: Vec<&str> =
        trials["items"].as_array().unwrap().iter().map(|t| t["oracle"].as_str().unwrap()).collect();
    assert_eq!(oracles[0], "bench");
    assert!(oracles.len() > 1 && oracles[1..].iter().all(|o| *o == "simulation"), "{oracles:?}");
    assert_eq!(server.get(&format!("/api/searches/{id}/proposal")).await.status().as_u16(), 404);
}
