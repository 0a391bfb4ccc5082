//! Frictional fingertips and point supports, through every layer: the CLI, the API's
//! simulations and regions, stored hands, and bench verifications that compare each fingertip label
//! with its own model (the paper's Fig. 14 (a) bearing and (b) normal fingertips).

use super::process::run_on as grasplab;
use super::server::{Database, Server, example};
use serde_json::{Value, json};

/// Fig. 4's grasp with fingertip friction `mu`.
fn fig4(mu: f64) -> Value {
    let mut s = example("fig4-disc.json");
    s["fingers"]["friction"] = json!(mu);
    s
}

#[test]
fn the_cli_simulates_frictional_fingertips_and_parts_on_feet_and_names_bad_coefficients() {
    // Fig. 4 at mu_c = 0.3: two fingers pinch the disc within their friction cones (a jam, wedged).
    let (code, r, _) = grasplab(&["simulate", "-"], &fig4(0.3));
    assert_eq!(code, 0);
    assert_eq!((r["outcome"].as_str(), r["wedged"].as_bool()), (Some("jammed"), Some(true)), "{r}");
    // Frictionless fingertips: the paper's Fig. 4, unchanged.
    let (_, r, _) = grasplab(&["simulate", "-"], &example("fig4-disc.json"));
    assert_eq!((r["outcome"].as_str(), r["wedged"].as_bool()), (Some("grasped"), Some(false)));
    assert_eq!(r["centre_of_friction"], json!([0.0, 0.0]));

    // A disc on three feet off its centre: the centre of friction is their weighted mean.
    let mut feet = example("fig4-disc.json");
    feet["support"] =
        json!({"pressure": {"kind": "points", "points": [[-0.006, 0.004, 1], [0.006, 0.004, 1], [0.0, -0.002, 2]]}});
    let (code, r, _) = grasplab(&["simulate", "-", "--trajectory"], &feet);
    assert_eq!(code, 0, "{r}");
    let cof = r["centre_of_friction"].as_array().unwrap();
    // (−6 + 6 + 0) / 4 mm and (4 + 4 − 2 × 2) / 4 mm.
    assert!(cof[0].as_f64().unwrap().abs() < 1e-15 && (cof[1].as_f64().unwrap() - 0.001).abs() < 1e-15, "{r}");
    // Off-centre feet turn the disc: its final orientation is no longer 0.
    assert!(r["final_pose"]["theta"].as_f64().unwrap().abs() > 1e-3, "{}", r["final_pose"]);

    // Per-finger coefficients, and the trajectory's contacts carry their tangential force and mode.
    let mut per = fig4(0.0);
    per["fingers"]["friction"] = json!([0.1, 0.0, 0.2]);
    let (code, r, _) = grasplab(&["simulate", "-", "--trajectory"], &per);
    assert_eq!(code, 0);
    let contacts: Vec<&Value> =
        r["trajectory"].as_array().unwrap().iter().flat_map(|p| p["contacts"].as_array().unwrap()).collect();
    assert!(contacts.iter().any(|c| c["mode"] == "sticking" || c["mode"] == "sliding"));
    assert!(contacts.iter().all(|c| {
        let (f, t, mu) =
            (c["force"].as_f64().unwrap(), c["tangent_force"].as_f64().unwrap(), c["friction"].as_f64().unwrap());
        t.abs() <= mu * f * (1.0 + 1e-9) + 1e-15
    }));

    // A coefficient list of the wrong length, a negative one, a foot off the part: exit 2 and a pointer.
    let mut bad = fig4(0.0);
    bad["fingers"]["friction"] = json!([0.1, 0.2]);
    let (code, _, err) = grasplab(&["simulate", "-"], &bad);
    assert_eq!(code, 2);
    assert!(err.contains("/fingers/friction: needs one coefficient per finger (3)"), "{err}");
    bad["fingers"]["friction"] = json!(-0.1);
    let (code, _, err) = grasplab(&["simulate", "-"], &bad);
    assert_eq!((code, err.contains("/fingers/friction")), (2, true), "{err}");
    feet["support"]["pressure"]["points"][0] = json!([0.02, 0.0, 1]);
    let (code, _, err) = grasplab(&["simulate", "-"], &feet);
    assert_eq!(code, 2);
    assert!(err.contains("/support/pressure/points/0: must lie on the object's footprint"), "{err}");
}

#[test]
fn the_cli_region_of_table_one_a_shrinks_as_fingertip_friction_grows() {
    // Table I (a) on a 1 mm lattice: every coefficient loses grasps to jams (wedging between two
    // fingers), and frictionless fingertips jam nowhere.
    let mut last = u64::MAX;
    for mu in [0.0, 0.2, 0.5] {
        let mut spec = example("table1-a.json");
        spec["grid"]["step"] = json!(0.001);
        spec["fingers"]["friction"] = json!(mu);
        let (code, r, _) = grasplab(&["region", "-"], &spec);
        assert_eq!(code, 0);
        let permissible = r["permissible"].as_u64().unwrap();
        let jams: usize =
            r["rows"].as_array().unwrap().iter().map(|row| row.as_str().unwrap().matches('J').count()).sum();
        assert!(permissible < last, "mu {mu}: {permissible} after {last}");
        assert_eq!(jams == 0, mu == 0.0, "mu {mu}: {jams} jams");
        last = permissible;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_simulates_frictional_hands_stores_their_fingertips_and_refuses_bad_ones() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (status, r) = server.post_json("/api/simulations?trajectory=true", &fig4(0.3)).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!((r["outcome"].as_str(), r["wedged"].as_bool()), (Some("jammed"), Some(true)));
    let last = r["trajectory"].as_array().unwrap().last().unwrap();
    assert!(last["contacts"].as_array().unwrap().iter().any(|c| c["friction"] == 0.3));

    // A stored hand keeps its fingertips, label and friction, and is refused with a pointer when bad.
    let hand = json!({"name": "normal tips", "spec": {
        "fingers": {"radius": 0.005, "friction": 0.3, "tip": "normal"},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.0}}});
    let (status, stored) = server.post_json("/api/hands", &hand).await;
    assert_eq!(status, 201, "{stored}");
    let id = stored["id"].as_str().unwrap();
    let got = server.get_json(&format!("/api/hands/{id}")).await;
    assert_eq!(got["spec"]["fingers"], hand["spec"]["fingers"]);
    let mut bad = hand.clone();
    bad["spec"]["fingers"]["friction"] = json!([0.3, 0.3]);
    let (status, p) = server.post_json("/api/hands", &bad).await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/spec/fingers/friction")), "{p}");
    bad["spec"]["fingers"]["friction"] = json!(9.0);
    let (status, p) = server.post_json("/api/hands", &bad).await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/spec/fingers/friction")), "{p}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_verification_compares_each_fingertip_label_with_its_own_model() {
    // The region is Table I (a) with frictionless bearings; the bench also tried normal fingertips.
    // Outcomes made by the mu_c = 0.3 model itself agree perfectly with it when uploaded as `normal`
    // with that model, and disagree with the bearing region where friction jams.
    let db = Database::new();
    let server = Server::start(&db).await;
    let mut spec = example("table1-a.json");
    spec["grid"] = json!({"x": [-0.016, 0.016], "y": [-0.016, 0.016], "step": 0.001});
    spec["fingers"]["tip"] = json!("bearing");
    let (region, _) = server.completed("regions", &spec).await;

    // The normal fingertips' truth: the same region at mu_c = 0.3, on a 2 mm bench grid (as the paper).
    let mut normal = spec.clone();
    normal["fingers"]["friction"] = json!(0.3);
    normal["fingers"]["tip"] = json!("normal");
    normal["grid"]["step"] = json!(0.002);
    let (code, truth, _) = grasplab(&["region", "-"], &normal);
    assert_eq!(code, 0);
    let (x0, y0, step) = (truth["grid"]["x0"].as_f64().unwrap(), truth["grid"]["y0"].as_f64().unwrap(), 0.002);
    let mut outcomes = Vec::new();
    for (k, row) in truth["rows"].as_array().unwrap().iter().enumerate() {
        for (i, c) in row.as_str().unwrap().chars().enumerate() {
            if c != 'I' {
                let (x, y) = (x0 + i as f64 * step, y0 + k as f64 * step);
                outcomes.push(json!({"x": x, "y": y, "success": c == 'G', "fingertip": "normal"}));
            }
        }
    }
    let upload = |models: Value| json!({"region_id": region, "outcomes": outcomes, "fingertips": models});
    let (status, own) = server.post_json("/api/verifications", &upload(json!({"normal": {"friction": 0.3}}))).await;
    assert_eq!(status, 201, "{own}");
    let (status, bearing) = server.post_json("/api/verifications", &upload(json!({}))).await;
    assert_eq!(status, 201, "{bearing}");
    let own_normal = &own["agreement"]["by_fingertip"]["normal"];
    assert_eq!(
        (own_normal["false_positive"].as_u64(), own_normal["false_negative"].as_u64()),
        (Some(0), Some(0)),
        "{own}"
    );
    assert!(bearing["agreement"]["by_fingertip"]["normal"]["false_positive"].as_u64().unwrap() > 0, "{bearing}");
    let id = own["id"].as_str().unwrap();
    let full = server.get_json(&format!("/api/verifications/{id}")).await;
    assert!(full["outcomes"].as_array().unwrap().iter().all(|o| o["model"] == "normal"));

    // The region's own label needs no model; a bad coefficient is a 422 at its pointer.
    let (status, p) = server.post_json("/api/verifications", &upload(json!({"bearing": {"friction": 0.0}}))).await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/fingertips/bearing")), "{p}");
    let (status, p) = server.post_json("/api/verifications", &upload(json!({"normal": {"friction": -1}}))).await;
    assert_eq!((status, p["errors"][0]["pointer"].as_str()), (422, Some("/fingertips/normal/friction")), "{p}");
}
