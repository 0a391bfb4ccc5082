//! `grasplab design`: one hand for a family of parts, as docs/formats/design.md describes it — the best
//! hand and its optima agree with brute force and with `grasplab search` on the best pair, a part no
//! hand serves is named, and an empty or degenerate family exits 2 naming its fields.

use super::process::run_on;
use serde_json::{Value, json};

/// Two discs of different radii and a square, three and four fingers of two radii; coarse, to be quick.
pub(crate) fn family() -> Value {
    json!({
        "parts": [
            {"name": "washer", "object": {"shape": "disc", "radius": 0.01},
             "ra": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.003}, "weight": 2},
            {"name": "pin", "object": {"shape": "disc", "radius": 0.006},
             "ra": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.003}},
            {"name": "nut", "object": {"shape": "polygon",
                                       "vertices": [[0.006, 0.0], [0.0, 0.006], [-0.006, 0.0], [0.0, -0.006]]},
             "ra": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.003}}
        ],
        "hands": {"kind": "chuck", "fingers": [3, 4], "finger_radius": [0.004, 0.006]},
        "space": {"l_dot": {"min": -0.004, "max": -0.002, "step": 0.002},
                  "theta_dot": {"min": 0.0, "max": 0.4, "step": 0.4},
                  "l0": {"min": 0.022, "max": 0.03, "step": 0.004}},
        "grid_step": 0.0015
    })
}

fn design(doc: &Value) -> Value {
    let (code, out, err) = super::process::reference(&["design", "-"], doc);
    assert_eq!(code, 0, "stderr: {err}");
    out
}

#[test]
fn the_design_of_a_small_family_matches_brute_force_and_a_lone_search_of_each_best_pair() {
    let doc = family();
    let active = design(&doc);
    let mut brute = doc.clone();
    brute["method"] = json!("exhaustive");
    let brute = design(&brute);
    assert_eq!(active["certified"], true);
    assert_eq!(active["candidates"].as_array().unwrap().len(), 4);
    let best = &active["best"];
    assert_eq!(best["hand"], brute["best"]["hand"]);
    let (a, b) = (best["total_time"].as_f64().unwrap(), brute["best"]["total_time"].as_f64().unwrap());
    assert!((a - b).abs() <= 1e-9 * b, "{a} against {b}");
    for (p, part) in best["parts"].as_array().unwrap().iter().enumerate() {
        assert_eq!(part["optimum"]["params"], brute["best"]["parts"][p]["optimum"]["params"], "part {p}");
        // The pair searched on its own, as the SearchSpec the design validates it as.
        let spec = &doc["parts"][p];
        let search = json!({
            "object": spec["object"], "ra": spec["ra"], "space": doc["space"], "grid_step": doc["grid_step"],
            "fingers": {"radius": best["hand"]["finger_radius"], "friction": best["hand"]["friction"]},
            "motion": {"kind": "chuck", "fingers": best["hand"]["fingers"]}, "method": "exhaustive"
        });
        let (code, lone, err) = run_on(&["search", "-"], &search);
        assert_eq!(code, 0, "stderr: {err}");
        assert_eq!(part["optimum"]["params"], lone["optimum"]["params"], "part {p} against its lone search");
        assert_eq!(part["optimum"]["time"], lone["optimum"]["time"]);
        assert_eq!(part["ties"], lone["ties"]);
    }
    assert!(
        active["evaluations"].as_u64().unwrap() < brute["evaluations"].as_u64().unwrap(),
        "the design spends fewer simulations than brute force"
    );
}

#[test]
fn a_part_that_no_hand_serves_is_named_by_every_candidate_and_no_hand_is_best() {
    let mut doc = family();
    // Wider than the fingers' circle: from some R_a point the pin overlaps a finger at t = 0 for every
    // strategy, so no strategy absorbs it.
    doc["parts"][1]["ra"]["radius"] = json!(0.03);
    let out = design(&doc);
    assert_eq!(out["best"], Value::Null);
    assert_eq!(out["certified"], true);
    for c in out["candidates"].as_array().unwrap() {
        assert_eq!(c["status"], "infeasible", "{c}");
        assert_eq!(c["infeasible_parts"], json!(["pin"]));
        assert_eq!(c["total_time"], Value::Null);
    }
}

/// Runs `design -` on `doc` and returns its one-line stderr, checking exit status 2.
fn invalid(doc: &Value) -> String {
    let (code, out, err) = run_on(&["design", "-"], doc);
    assert_eq!(code, 2, "stdout: {out}");
    assert_eq!(out, Value::Null);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}

#[test]
fn an_empty_or_degenerate_family_exits_2_naming_each_field_by_its_pointer() {
    let mut empty = family();
    empty["parts"] = json!([]);
    assert!(invalid(&empty).contains("/parts: needs at least one part"));

    let mut twice = family();
    twice["hands"]["finger_radius"] = json!([0.004, 0.004]);
    twice["hands"]["fingers"] = json!([]);
    twice["parts"][1]["name"] = json!("washer");
    twice["parts"][0]["weight"] = json!(0);
    let err = invalid(&twice);
    for expected in [
        "/hands/fingers: needs at least one value",
        "/hands/finger_radius/1: is listed twice",
        "/parts/1/name: `washer` names another part too",
        "/parts/0/weight: must be a finite number in (0, 1000000]",
    ] {
        assert!(err.contains(expected), "{expected} in {err}");
    }

    let mut fields = family();
    fields["parts"][2]["object"]["vertices"] = json!([[0.0, 0.0], [0.01, 0.0]]);
    fields["parts"][0]["space"] = json!({"l0": {"min": 0.018, "max": 0.03, "step": 0.004}});
    fields["hands"]["finger_radius"] = json!([0.004, -0.006]);
    let err = invalid(&fields);
    for expected in [
        "/parts/2/object/vertices",
        "/parts/0/space/l0: must lie within the shared range [0.022, 0.03]",
        "/hands/finger_radius/1: must be a finite number in",
    ] {
        assert!(err.contains(expected), "{expected} in {err}");
    }

    let mut space = family();
    space["space"].as_object_mut().unwrap().remove("theta_dot");
    assert!(invalid(&space).contains("/space/theta_dot: is required"));

    // An R_a too small for the lattice is the part's error whatever the hand.
    let mut ra = family();
    ra["parts"][0]["ra"]["radius"] = json!(0.0005);
    assert!(invalid(&ra).contains("/grid_step: R_a holds 1 lattice points"));
}

#[test]
fn the_plot_draws_every_candidate_against_its_total() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("design.svg");
    let (code, out, err) = run_on(&["design", "-", "--plot", path.to_str().unwrap()], &family());
    assert_eq!(code, 0, "stderr: {err}");
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"), "an SVG");
    assert!(svg.contains("best hand"), "the legend names the best hand");
    let n = out["candidates"].as_array().unwrap().len();
    assert_eq!(n, 4);
}
