//! Happy paths through every route with the paper scene.

use serde_json::json;

use crate::common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scenes_plan_batch_export_and_delete() {
    let dir = tempfile::tempdir().unwrap();
    let (app, state) = service(config(Some(dir.path())));
    let scene = paper(SMALL);

    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert_eq!(created.status, 202, "{:?}", created.body);
    assert_eq!(created.body["status"], "building");
    let id = created.body["scene_id"].as_str().unwrap().to_owned();
    assert_eq!(
        created.headers["location"].to_str().unwrap(),
        format!("/v1/scenes/{id}")
    );

    // A plan by id while (or after) it builds: it waits for the shared build.
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    let planned = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(planned.status, 200, "{:?}", planned.body);
    assert_eq!(planned.body["status"], "found");
    assert_eq!(planned.body["scene_id"], id.as_str());
    assert!(["built", "hit"].contains(&planned.body["cache"].as_str().unwrap()));
    check_path(&scene, &planned.body["path"]);
    let timing = &planned.body["timing_us"];
    assert_stages_add_up(timing);

    let ready = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert_eq!(ready.status, 200);
    assert_eq!(ready.body["status"], "ready");
    assert!(ready.body["stats"]["nodes"].as_u64().unwrap() > 0);

    // Ready at once; the tables follow in the background.
    assert!(
        state
            .scenes()
            .flush(std::time::Duration::from_secs(60))
            .await
    );
    let status = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status.status, 200);
    assert_eq!(status.body["status"], "ready");
    let stats = &status.body["stats"];
    assert_eq!(stats["points"], SMALL);
    assert!(stats["table_bytes"].as_u64().unwrap() > 0);
    assert!(stats["timing_ms"]["total"].as_f64().unwrap() > 0.0);

    // Inline scene, joints to position, not optimised: the roadmap path as read.
    let raw = json!({"scene": scene, "start": paper_start(), "goal": {"position": [0, 20, 0]},
                     "options": {"optimize": false}});
    let planned = call(&app, "POST", "/v1/plan", Some(&raw)).await;
    assert_eq!(planned.status, 200, "{:?}", planned.body);
    assert_eq!(planned.body["cache"], "hit");
    // Found (a regression to `no_path` fails here), from the start to the position.
    assert_eq!(planned.body["status"], "found", "{:?}", planned.body);
    check_query_path(
        &scene,
        &planned.body["path"],
        &paper_start(),
        &raw["goal"],
        1e-6,
    );

    let batch = json!({"scene_id": id, "queries": [
        {"start": paper_start(), "goal": paper_goal()},
        {"start": paper_start(), "goal": {"position": [0, 20, 0]}},
        {"start": {"joints": [0, -1, 0, 0, 0]}, "goal": paper_goal()},
        {"start": paper_start(), "goal": {"joints": [1, 2]}}
    ]});
    let answered = call(&app, "POST", "/v1/plan/batch", Some(&batch)).await;
    assert_eq!(answered.status, 200, "{:?}", answered.body);
    let results = answered.body["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    assert_eq!(results[0]["status"], "found");
    check_query_path(
        &scene,
        &results[0]["path"],
        &paper_start(),
        &paper_goal(),
        1e-6,
    );
    assert_eq!(results[1]["status"], "found", "{:?}", results[1]);
    check_query_path(
        &scene,
        &results[1]["path"],
        &paper_start(),
        &json!({"position": [0, 20, 0]}),
        1e-6,
    );
    assert_eq!(results[2]["status"], "invalid");
    assert_eq!(results[2]["error"]["code"], "start_invalid");
    assert_eq!(results[2]["error"]["field"], "queries[2].start.joints[1]");
    assert_eq!(results[3]["error"]["code"], "invalid_joints");
    assert_eq!(results[3]["error"]["field"], "queries[3].goal.joints");

    let export = call(
        &app,
        "GET",
        &format!("/v1/scenes/{id}/roadmap?limit=20"),
        None,
    )
    .await;
    assert_eq!(export.status, 200, "{:?}", export.body);
    assert_eq!(export.body["points"].as_array().unwrap().len(), 20);
    assert_eq!(export.body["truncated"], true);
    let nodes = export.body["nodes"].as_array().unwrap().len() as u64;
    assert!(nodes > 0);
    for e in export.body["edges"].as_array().unwrap() {
        let (a, b) = (e[0].as_u64().unwrap(), e[1].as_u64().unwrap());
        assert!(a < b && b < nodes);
    }
    assert_eq!(export.body["totals"]["points"], SMALL);
    let whole = call(&app, "GET", &format!("/v1/scenes/{id}/roadmap"), None).await;
    assert_eq!(whole.body["truncated"], false);
    assert_eq!(
        whole.body["edges"].as_array().unwrap().len() as u64,
        whole.body["totals"]["edges"].as_u64().unwrap()
    );

    assert!(
        state
            .scenes()
            .flush(std::time::Duration::from_secs(30))
            .await
    );
    assert!(dir.path().join(format!("{id}.roadmap")).exists());
    let deleted = call(&app, "DELETE", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(deleted.status, 204);
    assert!(!dir.path().join(format!("{id}.roadmap")).exists());
    let gone = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(gone.status, 404);
    assert_eq!(gone.code(), "unknown_scene");
    let again = call(&app, "DELETE", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(again.status, 404);
}

/// The paper's own query on the paper scene at its default size (2,000 samples).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_paper_query_at_the_default_size() {
    let (app, _) = service(config(None));
    let scene = json!({
        "robot": "pi-5dof",
        "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}]
    });
    let body = plan_body(&scene, &paper_start(), &paper_goal());
    let planned = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(planned.status, 200, "{:?}", planned.body);
    assert_eq!(planned.body["status"], "found");
    assert_eq!(planned.body["cache"], "built");
    check_path(&scene, &planned.body["path"]);
    let path = &planned.body["path"];
    assert!(path["max_joint_step"].as_f64().unwrap() <= 0.8 + 1e-9);
    let status = call(
        &app,
        "GET",
        &format!("/v1/scenes/{}", planned.body["scene_id"].as_str().unwrap()),
        None,
    )
    .await;
    assert_eq!(status.body["stats"]["points"], 2000);
    let again = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(again.body["cache"], "hit");
    check_path(&scene, &again.body["path"]);
}

#[tokio::test]
async fn kinematics_health_and_metrics() {
    let (app, _) = service(config(None));
    let fk = call(
        &app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "pi-5dof", "joints": [1.11, 1.23, -0.13, -4.07, 0.0]})),
    )
    .await;
    assert_eq!(fk.status, 200);
    let p: Vec<f64> = serde_json::from_value(fk.body["position"].clone()).unwrap();
    assert!((p[0] - 5.0).abs() < 0.05 && (p[1] - 10.0).abs() < 0.05 && (p[2] - 20.0).abs() < 0.05);
    assert_eq!(fk.body["frames"].as_array().unwrap().len(), 6);

    let ik = call(
        &app,
        "POST",
        "/v1/ik",
        Some(
            &json!({"robot": "pi-5dof", "position": [0, 20, 0], "elbow": "up",
                     "shoulder": "front", "phi_grid": 16}),
        ),
    )
    .await;
    assert_eq!(ik.status, 200);
    let solutions = ik.body["solutions"].as_array().unwrap();
    assert!(!solutions.is_empty());
    for s in solutions {
        assert_eq!(s["elbow"], "up");
        let q: Vec<f64> = serde_json::from_value(s["joints"].clone()).unwrap();
        let fk = call(
            &app,
            "POST",
            "/v1/fk",
            Some(&json!({"robot": "pi-5dof", "joints": q})),
        )
        .await;
        let p: Vec<f64> = serde_json::from_value(fk.body["position"].clone()).unwrap();
        assert!((p[0].powi(2) + (p[1] - 20.0).powi(2) + p[2].powi(2)).sqrt() < 1e-6);
    }
    // A DH arm without the analytic solver: numerical IK.
    let ur5: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/api/examples/scene-ur5.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let numeric = call(
        &app,
        "POST",
        "/v1/ik",
        Some(&json!({"robot": ur5["robot"], "position": [0.3, 0.2, 0.4]})),
    )
    .await;
    assert_eq!(numeric.status, 200, "{:?}", numeric.body);
    assert!(!numeric.body["solutions"].as_array().unwrap().is_empty());
    let unreachable = call(
        &app,
        "POST",
        "/v1/ik",
        Some(&json!({"robot": "pi-5dof", "position": [100, 0, 0]})),
    )
    .await;
    assert_eq!(unreachable.status, 200);
    assert_eq!(unreachable.body["solutions"], json!([]));

    let health = call(&app, "GET", "/healthz", None).await;
    assert_eq!(health.status, 200);
    assert_eq!(health.body, json!({"status": "ok"}));
    let ready = call(&app, "GET", "/readyz", None).await;
    assert_eq!(ready.status, 200);
    assert_eq!(ready.body["status"], "ready");

    let metrics = call(&app, "GET", "/metrics", None).await;
    assert_eq!(metrics.status, 200);
    let text = metrics.body.as_str().unwrap();
    assert!(
        text.contains(
            "armplan_http_requests_total{route=\"/v1/fk\",method=\"POST\",status=\"200\"}"
        )
    );
    assert!(text.contains("armplan_http_request_duration_seconds_bucket{route=\"/v1/ik\""));
    assert!(text.contains("armplan_scene_cache_total{outcome=\"hit\"}"));
}

#[tokio::test]
async fn request_ids_are_echoed_or_made() {
    let (app, _) = service(config(None));
    let req = axum::http::Request::builder()
        .uri("/healthz")
        .header("x-request-id", "abc-123")
        .body(axum::body::Body::empty())
        .unwrap();
    let r = send(&app, req).await;
    assert_eq!(r.headers["x-request-id"], "abc-123");
    let r = call(&app, "GET", "/healthz", None).await;
    assert!(!r.headers["x-request-id"].is_empty());
}

/// Table-path queries between joint vectors run their first part inline on the runtime
/// and, when the roadmap and the direct motion give nothing, the local planner on the pool:
/// either way the answer is the core's `plan` for the same query.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn table_path_queries_answer_as_the_core_does_inline_or_on_the_pool() {
    let (app, _state) = service(config(None));
    let mut methods = std::collections::BTreeSet::new();
    // The small roadmap answers nearly every random pair itself; a roadmap of 6 points
    // sends most of them to the local planner.
    for samples in [SMALL, 6] {
        table_path_queries_on(&app, paper(samples), &mut methods).await;
    }
    assert!(
        methods.contains("roadmap") && methods.contains("local"),
        "{methods:?}"
    );
}

async fn table_path_queries_on(
    app: &axum::Router,
    scene: serde_json::Value,
    methods: &mut std::collections::BTreeSet<String>,
) {
    use armplan_core::planner::{Endpoint, PlanOptions, Prepared};
    use armplan_core::termination::Termination;
    let created = call(app, "POST", "/v1/scenes", Some(&scene)).await;
    let id = created.body["scene_id"].as_str().unwrap().to_owned();
    // The tables: answers read from them are the core's, to the bit (a search of the
    // graph before them finds the same path up to ties).
    for _ in 0..3000 {
        let got = call(app, "GET", &format!("/v1/scenes/{id}"), None).await;
        if got.body["stats"]["table_bytes"].as_u64() > Some(0) {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    let wire: armplan_api::Scene = serde_json::from_value(scene.clone()).unwrap();
    let input =
        armplan::convert::scene(&wire, "", &armplan::config::Limits::default(), u64::MAX).unwrap();
    let prep = Prepared::build(input.scene, &Termination::never()).unwrap();
    let checker = prep.checker();
    // Seeded valid configurations (xorshift; the service tests need no RNG crate).
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut random = || loop {
        let q: Vec<f64> = checker
            .robot()
            .limits()
            .iter()
            .map(|&(min, max)| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                min + (max - min) * ((x >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect();
        if checker.is_valid(&q) {
            return q;
        }
    };
    let options = PlanOptions {
        optimize: false,
        ..PlanOptions::default()
    };
    for _ in 0..40 {
        // The values the server reads back from the JSON text (serde_json's default float
        // parsing is not always the exact inverse of its printing).
        let reread = |q: Vec<f64>| -> Vec<f64> {
            serde_json::from_str(&serde_json::to_string(&q).unwrap()).unwrap()
        };
        let (a, b) = (reread(random()), reread(random()));
        let body = json!({"scene_id": id, "start": {"joints": a}, "goal": {"joints": b},
                          "options": {"optimize": false, "wait_ms": 30000}});
        let got = call(app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(got.status, 200, "{:?}", got.body);
        let want = prep.plan(
            &Endpoint::Joints(a),
            &Endpoint::Joints(b),
            &options,
            &Termination::never(),
        );
        let method = got.body["method"].as_str().unwrap().to_owned();
        match want.path() {
            Some(path) => {
                assert_eq!(got.body["status"], "found");
                let joints: Vec<Vec<f64>> = got.body["path"]["waypoints"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|w| serde_json::from_value(w["joints"].clone()).unwrap())
                    .collect();
                let expected: Vec<Vec<f64>> =
                    (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect();
                assert_eq!(joints.len(), expected.len(), "{method}");
                for (g, w) in joints.iter().zip(&expected) {
                    assert!(
                        g.iter().zip(w).all(|(x, y)| (x - y).abs() < 1e-12),
                        "{method}"
                    );
                }
            }
            None => assert_eq!(got.body["status"], "no_path"),
        }
        methods.insert(method);
    }
}

/// Issue 13.11: every microsecond of `timing_us.total` belongs to a named stage (the local
/// planner's time was in none, so `total` could be 31,176 us against 57 us of stages).
fn assert_stages_add_up(timing: &serde_json::Value) {
    let stages = [
        "connect", "table", "local", "optimize", "refine", "shortcut", "verify", "other",
    ];
    let mut sum = 0;
    for k in stages {
        sum += timing[k]
            .as_u64()
            .unwrap_or_else(|| panic!("timing_us.{k} in {timing}"));
    }
    assert_eq!(timing["total"].as_u64(), Some(sum), "{timing}");
}
