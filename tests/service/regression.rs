//! Regression tests: one named test per bug found so far (docs/reliability.md, "Bugs
//! found"), each failing on the code before its fix. Bugs whose tests live elsewhere
//! (the lead's `cache.rs`, the service's unit tests) are listed at the end.

use std::time::{Duration, Instant};

use serde_json::json;

use crate::common::*;

/// Found by the fuzz test (2,000,000-case run): `options.step` was accepted down to any
/// positive number, and the refined path has a waypoint every `step` radians: a step of
/// 1e-300 made one plan allocate without bound (the fuzz process grew to 24 GB). The
/// step is now at least `convert::MIN_STEP` (commit d68523a).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refining_step_of_1e_300_allocated_without_bound() {
    let (app, _) = service(config(None));
    let scene = paper(SMALL);
    let with_step = |step: f64| {
        json!({"scene": scene, "start": paper_start(), "goal": paper_goal(),
               "options": {"step": step}})
    };
    for step in [1e-300, f64::EPSILON, 1e-9, 0.009_999, 6.3] {
        let started = Instant::now();
        let r = call(&app, "POST", "/v1/plan", Some(&with_step(step))).await;
        assert_eq!(r.code(), "invalid_params", "{step}: {:?}", r.body);
        assert_eq!(r.field(), "options.step");
        assert!(started.elapsed() < Duration::from_secs(30));
    }
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&with_step(armplan::convert::MIN_STEP)),
    )
    .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    let path = &r.body["path"];
    let waypoints = path["waypoints"].as_array().unwrap().len() as f64;
    let bound = path["joint_length"].as_f64().unwrap() / armplan::convert::MIN_STEP + 64.0;
    assert!(waypoints <= bound, "{waypoints} waypoints");
    check_path(&scene, path);
}

/// Found by the kill -9 test: the temporary files of writes cut short by a crash stayed
/// in the data directory for ever. A store opened over such files removes them, and
/// leaves complete entries and foreign files alone.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn temporaries_of_a_write_cut_short_by_a_crash_were_never_removed() {
    let dir = tempfile::tempdir().unwrap();
    let id = "0123456789abcdef0123456789abcdef";
    let stale = [
        format!(".{id}.roadmap.tmp-4242-0"),
        format!(".{id}.scene.json.tmp-4242-1"),
    ];
    for f in &stale {
        assert!(armplan::store::is_temporary(f), "{f}");
        std::fs::write(dir.path().join(f), b"half a write").unwrap();
    }
    std::fs::write(dir.path().join("notes.txt"), b"not the store's").unwrap();
    let (app, _) = service(config(Some(dir.path())));
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(left, ["notes.txt"], "{left:?}");
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(r.status, 404, "{:?}", r.body);
}

// Elsewhere (files this module may not own; see docs/reliability.md):
// - a DELETE during the store write, and a GET or plan right after DELETE finding the
//   store's files: `cache.rs::a_scene_deleted_during_its_store_write_stays_deleted`;
// - GET's definition re-posted to the same id (serde_json `float_roundtrip`):
//   `src/extract.rs` unit test over 200,000 bit patterns;
// - the build pool's priority: `src/cache.rs::builds_run_at_a_lower_priority`;
// - an abandoned batch resolving every remaining query: `limits.rs::a_dropped_request_stops_its_work`.
