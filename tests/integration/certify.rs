//! Time-step certificates through the command line and the service: a region job and a search job
//! with `"certify": true` give the command line's converged cells and certificate, and charge the
//! certificate's simulations to the job.

use super::process;
use super::server::{Database, Server, command_line_search, example};
use serde_json::{Value, json};

on_both_backends!(
    a_certified_region_job_gives_the_command_lines_converged_cells_and_certificate,
    a_certified_search_job_gives_the_command_lines_certificate_of_its_optimum,
);

/// Table I (c) on a 1 mm lattice around the cell (-1, 9) mm whose squeeze holds only at dt = 1e-3,
/// with Table I's R_a.
fn table1_c_near_its_unstable_squeeze() -> Value {
    let mut spec = example("table1-c.json");
    spec["grid"] = json!({"x": [-0.005, 0.003], "y": [0.005, 0.013], "step": 0.001});
    spec["certify"] = json!(true);
    spec
}

/// The Fig. 16 problem cut to 8 strategies on a 2 mm lattice, searched exhaustively and certified.
fn small_certified_search() -> Value {
    let mut spec = example("fig16-search.json");
    spec["grid_step"] = json!(0.002);
    spec["space"] = json!({
        "l_dot": {"min": -0.003, "max": -0.002, "step": 0.001},
        "theta_dot": {"min": 0.0, "max": std::f64::consts::FRAC_PI_4, "step": std::f64::consts::FRAC_PI_4},
        "l0": {"min": 0.026, "max": 0.03, "step": 0.004}
    });
    spec["method"] = json!("exhaustive");
    spec["certify"] = json!(true);
    spec
}

fn command_line(command: &str, spec: &Value) -> Value {
    let out = process::run(&[command, "-"], &spec.to_string());
    assert!(out.status.success(), "grasplab {command}: {}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("certificate:"), "the certificate is logged");
    serde_json::from_slice(&out.stdout).expect("a result document")
}

async fn a_certified_region_job_gives_the_command_lines_converged_cells_and_certificate(db: Database) {
    let spec = table1_c_near_its_unstable_squeeze();
    let cli = tokio::task::spawn_blocking({
        let spec = spec.clone();
        move || command_line("region", &spec)
    })
    .await
    .unwrap();
    let c = &cli["certificate"];
    assert!(c["checked"].as_u64().unwrap() > 0, "{c}");
    assert_eq!(c["settled"], true);
    // The cell (-1, 9) mm is column 4, row 4 of the 9 × 9 lattice: escaped once certified.
    assert_eq!(&cli["rows"][4].as_str().unwrap()[4..5], "E", "{}", cli["rows"]);
    let server = Server::start(&db).await;
    let (_, job) = server.completed("regions", &spec).await;
    let r = &job["result"];
    assert_eq!(r["rows"], cli["rows"]);
    assert_eq!(r["certificate"], cli["certificate"]);
    assert_eq!(r["ra_covered"], cli["ra_covered"]);
    // The certificate's simulations are the job's too.
    let simulations = r["stats"]["simulations"].as_u64().unwrap();
    assert!(simulations >= c["simulations"].as_u64().unwrap());
    assert_eq!(
        job["simulations"].as_u64().or(job["progress"]["simulations"].as_u64()).unwrap_or(simulations),
        simulations
    );
}

async fn a_certified_search_job_gives_the_command_lines_certificate_of_its_optimum(db: Database) {
    let spec = small_certified_search();
    let cli = command_line_search(&spec).await;
    let c = &cli["certificate"];
    assert_eq!(c["params"], cli["optimum"]["params"], "{c}");
    assert!(c["region"]["checked"].as_u64().unwrap() > 0);
    assert!(c["ra_covered"].is_boolean());
    let server = Server::start(&db).await;
    let (_, job) = server.completed("searches", &spec).await;
    let r = &job["result"];
    assert_eq!(r["certificate"], cli["certificate"]);
    assert_eq!(r["optimum"], cli["optimum"]);
    assert_eq!(r["evaluations"], cli["evaluations"]);
}
