//! The command line as docs/formats/ describes it: documents in, JSON out, exit status 0 / 1 / 2, and a
//! one-line diagnostic naming the offending field by its JSON pointer.

use super::process::run as grasplab;
use std::process::Output;

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

#[test]
fn simulating_fig4_prints_a_grasp_at_the_origin_after_eight_seconds() {
    let out = grasplab(&["simulate", "examples/fig4-disc.json"], "");
    let r = json(&out);
    assert_eq!(r["outcome"], "grasped");
    assert_eq!(r["success"], true);
    assert!((r["time"].as_f64().unwrap() - 8.0).abs() < 1e-9);
    assert!(r["final_pose"]["x"].as_f64().unwrap().abs() < 1e-4);
    assert!(out.stderr.is_empty(), "nothing but logs on stderr");
}

#[test]
fn simulating_fig7_ends_in_the_form_closure_grasp_at_two_and_a_half_seconds() {
    let r = json(&grasplab(&["simulate", "examples/fig7-rectangle.json"], ""));
    assert_eq!(r["outcome"], "grasped");
    assert!((r["time"].as_f64().unwrap() - 2.5).abs() < 1e-12);
    assert!(r["final_pose"]["theta"].as_f64().unwrap().abs() < 1e-3);
}

#[test]
fn a_dash_reads_the_document_from_standard_input_and_numbers_are_plain_decimals() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/fig4-disc.json")).unwrap();
    let out = grasplab(&["simulate", "-"], &doc);
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert!(!text.contains("e-") && !text.contains("E-"), "exponent notation in {text}");
    assert_eq!(json(&out)["outcome"], "grasped");
}

#[test]
fn the_trajectory_holds_poses_fingers_and_contact_forces() {
    let r = json(&grasplab(&["simulate", "examples/fig4-disc.json", "--trajectory"], ""));
    let points = r["trajectory"].as_array().unwrap();
    assert!(points.len() > 700, "samples every 10 ms over 8 s");
    let last = points.last().unwrap();
    assert!((last["t"].as_f64().unwrap() - 8.0).abs() < 1e-9);
    assert_eq!(last["fingers"].as_array().unwrap().len(), 3);
    let touching = points.iter().filter(|p| !p["contacts"].as_array().unwrap().is_empty()).count();
    assert!(touching > 100);
    // A pushing finger's force on a sliding object is mu m g = 0.3 × 0.0195 × 9.81 N when it pushes alone.
    let forces: Vec<f64> = points
        .iter()
        .flat_map(|p| p["contacts"].as_array().unwrap().iter().map(|c| c["force"].as_f64().unwrap()))
        .collect();
    assert!(forces.iter().all(|&f| f >= 0.0));
    assert!(forces.iter().any(|&f| (f - 0.3 * 0.0195 * 9.81).abs() < 1e-9));
}

/// Runs `simulate -` on `doc` and returns stderr, checking exit status 2 and a single line.
fn invalid(doc: &str) -> String {
    let out = grasplab(&["simulate", "-"], doc);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}

const HAND: &str = r#""fingers":{"radius":0.005},"motion":{"kind":"chuck","fingers":3,"l0":0.03,"l_dot":-0.001875,"theta_dot":0},"initial_pose":{"x":0,"y":0}"#;

#[test]
fn invalid_documents_exit_with_status_2_naming_the_field_by_its_json_pointer() {
    let cases = [
        (format!(r#"{{"object":{{"shape":"disc","radius":-0.01}},{HAND}}}"#), "/object/radius: must be a finite number > 0"),
        (format!(r#"{{"object":{{"shape":"disc","radius":0}},{HAND}}}"#), "/object/radius: must be a finite number > 0"),
        (format!(r#"{{"object":{{"shape":"disc","radius":1e400}},{HAND}}}"#), "/object/radius: number out of range"),
        (format!(r#"{{"object":{{"shape":"disc","radius":"NaN"}},{HAND}}}"#), "/object/radius: invalid type"),
        (format!(r#"{{"object":{{"shape":"disc","radius":0.01,"colour":"red"}},{HAND}}}"#), "/object/colour: unknown field"),
        (format!(r#"{{"object":{{"shape":"polygon","vertices":[[0,0],[0.01,0],[0.01,0],[0,0.01]]}},{HAND}}}"#), "/object/vertices/2: vertices 1 and 2 coincide"),
        (format!(r#"{{"object":{{"shape":"polygon","vertices":[[0,0],[0.01,0.01],[0.01,0],[0,0.01]]}},{HAND}}}"#), "/object/vertices: edges 0 and 2 intersect"),
        (format!(r#"{{"object":{{"shape":"polygon","vertices":[[0,0],[0,0.01],[0.01,0]]}},{HAND}}}"#), "/object/vertices: vertices must be given counter-clockwise"),
        (format!(r#"{{"object":{{"shape":"rectangle","width":0.06}},{HAND}}}"#), "/object/height: is required for a rectangle"),
        (
            r#"{"object":{"shape":"disc","radius":0.01},"fingers":{"radius":0.005},"motion":{"kind":"chuck","fingers":3,"l0":0.03,"l_dot":0.001,"theta_dot":0},"initial_pose":{"x":0,"y":0}}"#.to_string(),
            "/motion/l_dot: must be a finite number < 0",
        ),
        (
            r#"{"object":{"shape":"disc","radius":0.01},"fingers":{"radius":0.005},"motion":{"kind":"chuck","fingers":300,"l0":0.03,"l_dot":-0.001,"theta_dot":0},"initial_pose":{"x":0,"y":0}}"#.to_string(),
            "/motion/fingers: must be a whole number in [1, 16]",
        ),
        (format!(r#"{{"object":{{"shape":"disc","radius":0.01}},{HAND},"dt":-1}}"#), "/dt: must be a finite number in"),
        ("{\"object\": ".to_string(), "/object: EOF while parsing"),
        ("[1, 2]".to_string(), "document: must be an object, not an array"),
    ];
    for (doc, expected) in cases {
        let err = invalid(&doc);
        assert!(err.starts_with(expected), "{doc}\n  expected {expected:?}\n  got      {err:?}");
    }
}

#[test]
fn a_missing_file_exits_with_status_1() {
    let out = grasplab(&["simulate", "no/such/file.json"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/file.json"));
}

#[test]
fn region_prints_the_lattice_rows_area_and_ra_coverage_of_table1_a() {
    let r = json(&grasplab(&["region", "examples/table1-a.json"], ""));
    let rows = r["rows"].as_array().unwrap();
    assert_eq!((rows.len(), r["grid"]["nx"].as_u64().unwrap()), (121, 121));
    assert!(rows.iter().all(|row| row.as_str().unwrap().len() == 121));
    let permissible: usize = rows.iter().map(|row| row.as_str().unwrap().matches('G').count()).sum();
    assert_eq!(permissible as u64, r["permissible"].as_u64().unwrap());
    assert!((r["area"].as_f64().unwrap() - permissible as f64 * 0.0005 * 0.0005).abs() < 1e-15);
    assert_eq!(r["total"], 14641);
    assert_eq!(r["ra_covered"], false);
    assert!(!r["ra_failures"].as_array().unwrap().is_empty());
    assert!(!r["boundary"].as_array().unwrap().is_empty());
}

#[test]
fn region_draws_svg_and_png_plots() {
    let dir = std::env::temp_dir().join(format!("grasplab-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["r.svg", "r.png"] {
        let path = dir.join(name);
        let out = grasplab(&["region", "examples/table1-b.json", "--plot", path.to_str().unwrap()], "");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let bytes = std::fs::read(&path).unwrap();
        if name.ends_with("svg") {
            assert!(String::from_utf8_lossy(&bytes).contains("<svg"));
        } else {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invalid_region_specs_name_the_grid_field() {
    let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/table1-a.json")).unwrap();
    let with_grid = |grid: &str| {
        let mut v: serde_json::Value = serde_json::from_str(&spec).unwrap();
        v["grid"] = serde_json::from_str(grid).unwrap();
        v.to_string()
    };
    let cases = [
        (with_grid(r#"{"x":[-0.03,0.03],"y":[-0.03,0.03],"step":0}"#), "/grid/step: must be a finite number in"),
        (with_grid(r#"{"x":[0.03,-0.03],"y":[-0.03,0.03],"step":0.001}"#), "/grid/x: the range must be [min, max]"),
        (
            with_grid(r#"{"x":[-0.03,0.03],"y":[-0.03,0.03],"step":0.001,"theta":[0,1],"theta_step":0.1}"#),
            "/grid/theta: a disc's orientation has no effect",
        ),
        (with_grid(r#"{"x":[-1,1],"y":[-1,1],"step":0.0001}"#), "/grid: has 400040001 lattice points"),
    ];
    for (doc, expected) in cases {
        let out = grasplab(&["region", "-"], &doc);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.starts_with(expected), "expected {expected:?}, got {err:?}");
    }
}

#[test]
#[allow(clippy::approx_constant)] // the space's own value for theta_dot, as the document writes it
fn search_reproduces_the_papers_optimal_strategy_of_section_v_c() {
    let r = json(&grasplab(&["search", "examples/fig16-search.json"], ""));
    let o = &r["optimum"];
    assert_eq!(o["params"]["l_dot"], -0.003);
    assert_eq!(o["params"]["theta_dot"], 1.5707963268);
    assert_eq!(o["params"]["l0"], 0.026);
    assert!((o["time"].as_f64().unwrap() - 3.67).abs() < 0.005);
    assert_eq!(r["certified"], true);
    assert_eq!(r["method"], "active");
    let trials = r["trials"].as_array().unwrap();
    assert!(trials.len() <= 10);
    let k = r["trials_to_optimum"].as_u64().unwrap() as usize;
    assert_eq!(trials[k - 1]["params"], o["params"]);
    assert!(r["ties"].as_array().unwrap().iter().any(|t| *t == o["params"]));
    let simulations: u64 = trials.iter().map(|t| t["simulations"].as_u64().unwrap()).sum();
    assert!(r["evaluations"].as_u64().unwrap() >= simulations);
}

#[test]
fn invalid_search_specs_name_the_space_and_motion_fields() {
    let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/fig16-search.json")).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&spec).unwrap();
        f(&mut v);
        v.to_string()
    };
    let cases = [
        (
            edit(&|v| v["space"]["spin"] = serde_json::json!({"min": 0, "max": 1, "step": 0.1})),
            "/space/spin: is not a searchable parameter",
        ),
        (edit(&|v| v["motion"]["l0"] = serde_json::json!(0.03)), "/motion/l0: is searched in /space/l0"),
        (
            edit(&|v| {
                v["space"].as_object_mut().unwrap().remove("l_dot");
            }),
            "/motion/l_dot: is required",
        ),
        (edit(&|v| v["space"]["l0"]["step"] = serde_json::json!(0)), "/space/l0: needs min <= max and step > 0"),
        (
            edit(&|v| v["method"] = serde_json::json!("magic")),
            "/method: must be one of `active`, `noda`, `exhaustive`, `random`, not `magic`",
        ),
    ];
    for (doc, expected) in cases {
        let out = grasplab(&["search", "-"], &doc);
        assert_eq!(out.status.code(), Some(2), "{doc}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.starts_with(expected), "expected {expected:?}, got {err:?}");
    }
}
