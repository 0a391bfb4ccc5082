//! The endpoints the dashboard draws its figures from: a region's geometry (Fig. 9's object, finger
//! paths and R_a), the replay of one cell's grasp, and a search's optimum with its R_g (Fig. 17).

use super::server::{Database, Server, example};
use serde_json::{Value, json};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_region_gives_its_figure_geometry_and_replays_the_grasp_of_any_cell() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let mut spec = example("table1-a.json");
    spec["grid"] = json!({"x": [-0.02, 0.02], "y": [-0.02, 0.02], "step": 0.002});
    let (id, _) = server.completed("regions", &spec).await;

    let g = server.get_json(&format!("/api/regions/{id}/geometry")).await;
    let paths = g["finger_paths"].as_array().unwrap();
    assert_eq!(paths.len(), 3, "Table I (a) has three fingers");
    let radius = g["finger_radius"].as_f64().unwrap();
    assert!((radius - 0.005).abs() < 1e-12);
    // The chuck closes: each finger ends nearer the centre than it starts, touching the goal disc.
    for p in paths {
        let p = p.as_array().unwrap();
        let norm = |q: &Value| q[0].as_f64().unwrap().hypot(q[1].as_f64().unwrap());
        let (start, end) = (norm(&p[0]), norm(p.last().unwrap()));
        assert!(end < start, "start {start}, end {end}");
        assert!((end - (0.01 + radius)).abs() < 1e-6, "a finger ends at r_O + r_F, not {end}");
    }
    let object = g["object"].as_array().unwrap();
    assert_eq!(object.first(), object.last(), "a closed outline");

    // The centre cell grasps; the replay's trajectory ends at the goal.
    let replay = server.get_json(&format!("/api/regions/{id}/replay?x=0.002&y=-0.004")).await;
    assert_eq!(replay["outcome"], "grasped", "{replay}");
    let trajectory = replay["trajectory"].as_array().unwrap();
    assert!(trajectory.len() > 10);
    let first = &trajectory[0]["pose"];
    assert!(
        (first["x"].as_f64().unwrap() - 0.002).abs() < 1e-12 && (first["y"].as_f64().unwrap() + 0.004).abs() < 1e-12
    );
    let r = server.get(&format!("/api/regions/{id}/replay?x=nan&y=0")).await;
    assert_eq!(r.status().as_u16(), 422);
    let r = server.get(&format!("/api/regions/{id}/replay?x=5&y=0")).await;
    assert_eq!(r.status().as_u16(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/x");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_search_gives_its_optimum_with_its_rg_and_the_optimal_finger_paths() {
    let db = Database::new();
    let server = Server::start(&db).await;
    let (id, job) = server.completed("searches", &example("fig16-search.json")).await;
    let o = server.get_json(&format!("/api/searches/{id}/optimum")).await;
    assert_eq!(o["params"], job["result"]["optimum"]["params"]);
    assert!((o["time"].as_f64().unwrap() - 11.0 / 3.0).abs() < 1e-9);
    assert_eq!(o["certified"], true);
    assert!(o["region"]["rows"].as_array().is_some_and(|r| !r.is_empty()), "{}", o["region"]);
    assert!(o["region"]["area"].as_f64().unwrap() > 7e-4, "the optimum's R_g of Fig. 17 is about 7.4e-4 m²");
    assert_eq!(o["geometry"]["finger_paths"].as_array().unwrap().len(), 3);
    assert!(o["geometry"]["ra"].is_array(), "R_a's outline");

    // Fig. 16's optimum ties with three others, so its R_g is the search's own tie-breaking grid.
    assert!(optimum_grids(&db, &id).await.is_empty());

    // Regression: with one theta_dot there is no tie, and each anonymous read recomputed the
    // optimum's R_g (about 1 s). The first one stores it, as a grid the search never replays; the
    // next reads and the plot use it.
    let mut untied = example("fig16-search.json");
    let fastest = untied["space"]["theta_dot"]["max"].clone();
    untied["space"]["theta_dot"] = json!({"min": fastest, "max": fastest, "step": 0.1});
    let (id, job) = server.completed("searches", &untied).await;
    assert!(job["result"]["ties"].as_array().is_none_or(|t| t.len() <= 1), "{}", job["result"]);
    let o = server.get_json(&format!("/api/searches/{id}/optimum")).await;
    assert_eq!(o["params"], job["result"]["optimum"]["params"]);
    let stored = optimum_grids(&db, &id).await;
    assert_eq!(stored.len(), 1, "one stored R_g of the optimum: {stored:?}");
    assert_eq!(stored[0].0, o["strategy"].as_i64().unwrap());
    let read = server.get_json(&format!("/api/searches/{id}/optimum")).await;
    for (k, v) in o["region"].as_object().unwrap() {
        assert_eq!(&read["region"][k], v, "region.{k}");
    }
    assert_eq!(read, o);
    let plot = server.get(&format!("/api/searches/{id}/strategy-plot")).await;
    assert_eq!(plot.status().as_u16(), 200);
    assert_eq!(optimum_grids(&db, &id).await, stored, "read again, not computed again");
    let again = server.get_json(&format!("/api/searches/{id}")).await;
    assert_eq!(again["result"], job["result"], "the stored R_g is not told to the search's replay");
}

/// The stored optimum grids of a job: `(strategy, id)`.
async fn optimum_grids(db: &Database, job: &str) -> Vec<(i64, String)> {
    use sqlx::Row;
    let pool = sqlx::SqlitePool::connect(&db.url()).await.unwrap();
    let rows = sqlx::query("SELECT strategy, id FROM grids WHERE job_id = ? AND role = 'optimum'")
        .bind(job)
        .fetch_all(&pool)
        .await
        .unwrap();
    pool.close().await;
    rows.iter().map(|r| (r.get("strategy"), r.get("id"))).collect()
}
