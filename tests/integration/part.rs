//! `grasplab part` and the service's drawing uploads: a part drawn in CAD (an SVG with cubic Bézier
//! curves, a DXF with arcs and circles) becomes an object that simulates, and a drawing that gives
//! no outline is refused in one line (exit 2, or a 422).

use super::process::run as grasplab;
use super::server::{Database, Server};
use serde_json::{Value, json};

/// Twice the signed area of a polygon (positive when counter-clockwise).
fn double_area(vertices: &[Value]) -> f64 {
    let p: Vec<[f64; 2]> = vertices.iter().map(|v| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]).collect();
    (0..p.len()).map(|i| p[i][0] * p[(i + 1) % p.len()][1] - p[(i + 1) % p.len()][0] * p[i][1]).sum()
}

/// The object `grasplab part FILE ARGS` prints, and its stderr line.
fn part(file: &str, args: &[&str]) -> (Value, String) {
    let out = grasplab(&[&["part", file][..], args].concat(), "");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "stderr: {stderr}");
    (serde_json::from_slice(&out.stdout).expect("stdout is one object document"), stderr)
}

/// A chuck closing on `object` from 60 mm, the object placed off-centre.
fn scenario(object: &Value) -> Value {
    json!({
        "object": object,
        "fingers": {"radius": 0.004},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 0.06, "l_dot": -0.01, "theta_dot": 0.2},
        "initial_pose": {"x": 0.002, "y": -0.001, "theta": 0.1}
    })
}

fn simulates(object: &Value) -> Value {
    let out = grasplab(&["simulate", "-"], &scenario(object).to_string());
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(result["outcome"].is_string(), "{result}");
    result
}

#[test]
fn an_svg_bracket_of_cubic_beziers_becomes_a_centred_counter_clockwise_polygon_that_simulates() {
    let (object, stderr) = part("examples/parts/bracket.svg", &[]);
    assert_eq!(object["shape"], "polygon");
    assert_eq!(object.as_object().unwrap().len(), 2, "only shape and vertices: {object}");
    let vertices = object["vertices"].as_array().unwrap();
    assert!(vertices.len() > 12 && vertices.len() <= 256, "{}", vertices.len());
    assert!(double_area(vertices) > 0.0, "counter-clockwise");
    // The L of 40 mm by 30 mm: 40·12 + 12·18 mm² less the rounded corners' trimmings.
    let area = double_area(vertices) / 2.0;
    assert!(area > 6.5e-4 && area < 6.96e-4, "{area}");
    assert!(stderr.contains("Hausdorff") && stderr.contains("1 hole"), "{stderr}");
    let bound: f64 = stderr.split("within ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(bound > 0.0 && bound <= 1e-4, "{stderr}");
    simulates(&object);
}

#[test]
fn a_dxf_flange_of_lines_and_arcs_in_millimetres_becomes_a_stadium_that_simulates() {
    let (object, stderr) = part("examples/parts/flange.dxf", &["--tolerance", "0.00005"]);
    let vertices = object["vertices"].as_array().unwrap();
    assert!(double_area(vertices) > 0.0);
    // 25 mm between the centres of two half circles of 15 mm: 25·30 + π·15² mm².
    let area = double_area(vertices) / 2.0;
    let exact = (25.0 * 30.0 + std::f64::consts::PI * 225.0) * 1e-6;
    assert!((area - exact).abs() < exact * 0.005, "{area} vs {exact}");
    assert!(stderr.contains("3 holes") && stderr.contains("units the drawing's own"), "{stderr}");
    let xs: Vec<f64> = vertices.iter().map(|v| v[0].as_f64().unwrap()).collect();
    let width = xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    assert!((width - 0.055).abs() < 1e-4, "{width}");
    simulates(&object);
}

/// Runs `grasplab part` on a drawing written to a file named `name`: exit code and stderr.
fn refused(name: &str, drawing: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, drawing).unwrap();
    let out = grasplab(&["part", path.to_str().unwrap()], "");
    assert!(out.stdout.is_empty(), "nothing on stdout");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn svg(body: &str) -> String {
    format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="50mm" viewBox="0 0 50 50">{body}</svg>"#)
}

#[test]
fn open_self_crossing_and_separate_outlines_are_refused_in_one_line_with_exit_status_2() {
    for (drawing, expected) in [
        (svg(r#"<path d="M 0 0 L 20 0 L 20 20 L 0 20"/>"#), "the outline is open"),
        (svg(r#"<path d="M 0 0 L 20 20 L 20 0 L 0 20 Z"/>"#), "crosses itself"),
        (
            svg(r#"<rect x="0" y="0" width="10" height="10"/><rect x="20" y="0" width="10" height="10"/>"#),
            "2 separate outlines",
        ),
        (svg(""), "no outline"),
    ] {
        let (code, stderr) = refused("part.svg", &drawing);
        assert_eq!(code, 2, "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
        assert!(stderr.contains(expected), "{expected} in {stderr}");
        assert!(stderr.contains("part.svg: "), "the file is named: {stderr}");
    }
    let (code, stderr) = refused("part.txt", "");
    assert_eq!(code, 2);
    assert!(stderr.contains("must be .svg or .dxf"), "{stderr}");
    let out = grasplab(&["part", "examples/parts/bracket.svg", "--units", "furlong"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("--units: must be one of"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_service_stores_an_uploaded_drawing_and_previews_it_without_storing() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let bracket = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/parts/bracket.svg")).unwrap();
    let r = server.post_text("/api/objects/preview?tolerance=0.0002", "image/svg+xml", bracket.clone()).await;
    assert_eq!(r.status().as_u16(), 200);
    let preview: Value = r.json().await.unwrap();
    assert!(preview["flattened"].as_array().unwrap().len() > preview["object"]["vertices"].as_array().unwrap().len());
    assert!(preview["outline"]["hausdorff"].as_f64().unwrap() <= 2e-4, "{preview}");
    assert_eq!(preview["outline"]["holes"], 1);
    let listed = server.get_json("/api/objects").await;
    assert_eq!(listed["total"], 0, "a preview stores nothing");

    let r = server.post_text("/api/objects?tolerance=0.0002&name=bracket", "image/svg+xml", bracket.clone()).await;
    assert_eq!(r.status().as_u16(), 201);
    let stored: Value = r.json().await.unwrap();
    assert_eq!(stored["name"], "bracket");
    assert_eq!(stored["spec"], preview["object"], "the previewed object is what is stored");
    assert_eq!(stored["outline"], preview["outline"]);
    let id = stored["id"].as_str().unwrap();
    let fetched = server.get_json(&format!("/api/objects/{id}")).await;
    assert_eq!(fetched["spec"], stored["spec"]);
    assert!(fetched.get("outline").is_none(), "the stored object is an object document");

    let flange = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/parts/flange.dxf")).unwrap();
    let r = server.post_text("/api/objects", "application/dxf", flange).await;
    assert_eq!(r.status().as_u16(), 201);
    let stored: Value = r.json().await.unwrap();
    assert_eq!(stored["outline"]["holes"], 3);
    assert_eq!(stored["outline"]["units"], "drawing");

    let open = svg(r#"<path d="M 0 0 L 20 0 L 20 20 L 0 20"/>"#);
    let r = server.post_text("/api/objects", "image/svg+xml", open).await;
    assert_eq!(r.status().as_u16(), 422);
    let problem: Value = r.json().await.unwrap();
    assert_eq!(problem["errors"][0]["pointer"], "");
    assert!(problem["errors"][0]["message"].as_str().unwrap().contains("open"), "{problem}");
    let r = server.post_text("/api/objects?units=furlong", "image/svg+xml", bracket.clone()).await;
    assert_eq!(r.status().as_u16(), 422);
    let problem: Value = r.json().await.unwrap();
    assert_eq!(problem["errors"][0]["pointer"], "/units");
    let r = server.post_text("/api/objects", "text/plain", "hello").await;
    assert_eq!(r.status().as_u16(), 415);
    // A JSON object is stored as before.
    let (status, body) = server.post_json("/api/objects", &json!({"shape": "disc", "radius": 0.01})).await;
    assert_eq!(status, 201, "{body}");
    assert!(body.get("outline").is_none());
    server.stop().await;
}
