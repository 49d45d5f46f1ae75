//! The scene cache and the store: single-flight builds, failures that do not poison,
//! eviction under a small budget, restart from the store, corrupt files rebuilt.

use std::time::Duration;

use armplan::config::Config;
use serde_json::json;

use crate::common::*;

/// Builds `scene` (the paper query, inline) in a service over `dir`, waits for its store
/// write and drops the service: the scene's id, its files in `dir`.
async fn built_and_stored(dir: &std::path::Path, scene: &serde_json::Value) -> String {
    let (app, state) = service(config(Some(dir)));
    let r = plan_paper_query(&app, scene).await;
    assert_eq!(r.body["cache"], "built");
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    r.body["scene_id"].as_str().unwrap().to_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_first_requests_share_one_build() {
    let (app, state) = service(config(None));
    let scene = paper(400);
    let body = plan_body(&scene, &paper_start(), &paper_goal());
    let mut tasks = tokio::task::JoinSet::new();
    for _ in 0..8 {
        let (app, body) = (app.clone(), body.clone());
        tasks.spawn(async move { call(&app, "POST", "/v1/plan", Some(&body)).await });
    }
    let mut ids = Vec::new();
    while let Some(r) = tasks.join_next().await {
        let r = r.unwrap();
        assert_eq!(r.status, 200, "{:?}", r.body);
        assert_eq!(r.body["status"], "found");
        assert!(["built", "hit"].contains(&r.body["cache"].as_str().unwrap()));
        check_path(&scene, &r.body["path"]);
        ids.push(r.body["scene_id"].clone());
    }
    ids.dedup();
    assert_eq!(ids.len(), 1);
    assert_eq!(
        state.builds_completed(),
        1,
        "exactly one build for eight requests"
    );
    let text = call(&app, "GET", "/metrics", None).await.body;
    assert!(
        text.as_str()
            .unwrap()
            .contains("armplan_builds_total{outcome=\"built\"} 1")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_build_is_reported_and_retried_later() {
    let (app, state) = service(config(None));
    // A floor above the base: every configuration collides, sampling finds nothing.
    let scene = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "halfspace", "normal": [0, 0, 1], "offset": 5}],
        "roadmap": {"samples": 8}});
    let body = plan_body(&scene, &paper_start(), &paper_goal());
    let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
    assert_eq!(r.code(), "scene_failed");
    let id = {
        let p = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
        p.body["scene_id"].as_str().unwrap().to_owned()
    };
    // The POST started a new attempt (a failure does not poison the id).
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let status = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status.status, 200);
    assert_eq!(status.body["status"], "failed");
    assert_eq!(status.body["error"]["code"], "scene_failed");
    let text = call(&app, "GET", "/metrics", None).await.body;
    assert!(
        text.as_str()
            .unwrap()
            .contains("armplan_builds_total{outcome=\"failed\"} 2")
    );
    // A good scene still builds.
    let ok = plan_paper_query(&app, &paper(SMALL)).await;
    assert_eq!(ok.status, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_least_recently_used_scene_is_evicted_under_a_small_budget() {
    let dir = tempfile::tempdir().unwrap();
    // Room for one 300-sample roadmap (~2.2 MB of tables), not two, in the scenes' three
    // quarters of the budget (the robot layers have the rest).
    let scenes_budget = armplan::scenes::layers::scene_budget(4_700_000);
    let (app, state) = service(Config {
        cache_bytes: 4_700_000,
        ..config(Some(dir.path()))
    });
    let a = paper(SMALL);
    let b = paper(SMALL + 1);
    let plan = |s: &serde_json::Value| plan_body(s, &paper_start(), &paper_goal());
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&plan(&a))).await.body["cache"],
        "built"
    );
    assert_eq!(state.scenes().ready_count(), 1);
    // A scene whose store write still runs is not evicted: let a's write end (on a busy
    // disk its fsync can outlast b's build).
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&plan(&b))).await.body["cache"],
        "built"
    );
    // b's tables (computed in the background) are what no longer fit beside a.
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    assert_eq!(state.scenes().ready_count(), 1, "a was evicted");
    assert!(state.scenes().bytes() <= scenes_budget);
    let text = call(&app, "GET", "/metrics", None).await.body;
    assert!(
        text.as_str()
            .unwrap()
            .contains("armplan_scene_cache_total{outcome=\"eviction\"} 1")
    );
    // b is a hit; a comes back from the store without a rebuild.
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&plan(&b))).await.body["cache"],
        "hit"
    );
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let r = call(&app, "POST", "/v1/plan", Some(&plan(&a))).await;
    assert_eq!(r.body["cache"], "loaded");
    check_path(&a, &r.body["path"]);
    assert_eq!(state.builds_completed(), 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_serves_known_scenes_from_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let scene = paper(SMALL);
    let id = built_and_stored(dir.path(), &scene).await;
    // A new service over the same directory.
    let (app, state) = service(config(Some(dir.path())));
    let status = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status.body["status"], "ready", "known from the store");
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["cache"], "loaded");
    check_path(&scene, &r.body["path"]);
    assert_eq!(state.builds_completed(), 0, "no build ran");
    let r = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(r.body["cache"], "hit");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn corrupt_or_foreign_store_files_are_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let scene = paper(SMALL);
    let other = paper(SMALL + 2);
    let plan = |s: &serde_json::Value| plan_body(s, &paper_start(), &paper_goal());
    let (id, other_id) = {
        let (app, state) = service(config(Some(dir.path())));
        let a = call(&app, "POST", "/v1/plan", Some(&plan(&scene))).await;
        let b = call(&app, "POST", "/v1/plan", Some(&plan(&other))).await;
        assert!(state.scenes().flush(Duration::from_secs(30)).await);
        (
            a.body["scene_id"].as_str().unwrap().to_owned(),
            b.body["scene_id"].as_str().unwrap().to_owned(),
        )
    };
    let file = dir.path().join(format!("{id}.roadmap"));
    // This scene's (sound) roadmap under the other scene's name: a foreign file.
    std::fs::copy(&file, dir.path().join(format!("{other_id}.roadmap"))).unwrap();
    let mut bytes = std::fs::read(&file).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0xff;
    std::fs::write(&file, &bytes).unwrap();

    let (app, state) = service(config(Some(dir.path())));
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(
        r.body["cache"], "built",
        "the corrupt file was skipped and rebuilt"
    );
    check_path(&scene, &r.body["path"]);
    let r = call(&app, "POST", "/v1/plan", Some(&plan(&other))).await;
    assert_eq!(
        r.body["cache"], "built",
        "the foreign file was skipped and rebuilt"
    );
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    assert_eq!(state.builds_completed(), 2);
    // The rebuild overwrote the bad files: a third service loads both.
    let (app, state) = service(config(Some(dir.path())));
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&by_id)).await.body["cache"],
        "loaded"
    );
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&plan(&other)))
            .await
            .body["cache"],
        "loaded"
    );
    assert_eq!(state.builds_completed(), 0);
    // A garbage scene file is a miss (unknown by id), not a crash.
    std::fs::write(dir.path().join(format!("{id}.scene.json")), b"{not json").unwrap();
    let (app, _) = service(config(Some(dir.path())));
    let r = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(r.status, 404);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unwritable_data_dir_degrades_to_memory_only() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the directory should be: the store cannot be created.
    let blocked = dir.path().join("not-a-dir");
    std::fs::write(&blocked, b"x").unwrap();
    let (app, _) = service(config(Some(&blocked)));
    let r = plan_paper_query(&app, &paper(SMALL)).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.body["cache"], "built");
}

/// Regression: a `DELETE` that landed while the scene's roadmap was being written to the
/// store found no file yet, and the write then put the scene back: `GET` after the `204`
/// said `ready` (seen in the soak, 22 of 262 deletions), and a restart served it. The
/// debug-build fault `store_write_delay_ms` holds every write open for 400 ms before its
/// first file, so the `DELETE` lands inside the write on every run (a timing race caught
/// the old bug about 1 run in 5).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scene_deleted_during_its_store_write_stays_deleted() {
    let dir = tempfile::tempdir().unwrap();
    let held = Config {
        faults: armplan::config::Faults {
            store_write_delay_ms: Some(400),
            ..Default::default()
        },
        ..config(Some(dir.path()))
    };
    let (app, state) = service(held);
    let id = call(&app, "POST", "/v1/scenes", Some(&paper(SMALL)))
        .await
        .body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while state.scenes().store_writes() == 0 {
        assert!(std::time::Instant::now() < deadline, "no store write seen");
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    // The write is held before its first file: the `DELETE` is inside it.
    let r = call(&app, "DELETE", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(r.status, 204);
    // From the answer on: gone, and a plan by id cannot load it back from the store.
    let plan = serde_json::json!({"scene_id": id, "start": {"joints": [1.11, 1.23, -0.13, -4.07, 0.0]},
        "goal": {"joints": [1.57, 1.02, -1.82, -1.82, 0.0]}});
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(r.status, 404, "deleted, yet {:?}", r.body);
    let r = call(&app, "POST", "/v1/plan", Some(&plan)).await;
    assert_eq!(r.status, 404, "deleted, yet planned on: {:?}", r.body);
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
    assert_eq!(state.scenes().store_writes(), 0);
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(r.status, 404, "deleted, yet {:?}", r.body);
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "files left: {left:?}");
    let (app, _) = service(config(Some(dir.path())));
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(r.status, 404);
}

/// Regression (issue: plan by id on a failed scene): a plan naming a scene whose build
/// failed answered `404 unknown_scene`, while `GET` said `failed`; it answers the
/// failure, `422 scene_failed` with its reason.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_by_id_on_a_failed_scene_answers_the_failure() {
    let (app, state) = service(config(None));
    let scene = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "halfspace", "normal": [0, 0, 1], "offset": 5}],
        "roadmap": {"samples": 8}});
    let id = call(&app, "POST", "/v1/scenes", Some(&scene)).await.body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let status = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status.body["status"], "failed");
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
    assert_eq!(r.code(), "scene_failed");
    assert_eq!(
        r.body["detail"], status.body["error"]["detail"],
        "the same reason as GET"
    );
}

/// Regression (issue: a leftover `.roadmap` without its `.scene.json`): a crash between
/// the store's two renames (or a failed scene-file write) left a roadmap file alone, and
/// every inline plan of that scene answered `404` ("deleted while it was being
/// prepared") forever. A store entry is whole or it is a miss: the scene is rebuilt and
/// its entry completed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_roadmap_left_without_its_scene_file_is_a_miss_and_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let scene = paper(SMALL);
    let id = built_and_stored(dir.path(), &scene).await;
    let scene_file = dir.path().join(format!("{id}.scene.json"));
    std::fs::remove_file(&scene_file).unwrap();
    assert!(dir.path().join(format!("{id}.roadmap")).exists());
    let (app, state) = service(config(Some(dir.path())));
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&by_id)).await.status,
        404
    );
    let r = plan_paper_query(&app, &scene).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["cache"], "built");
    check_path(&scene, &r.body["path"]);
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    assert!(scene_file.exists(), "the rebuild completed the entry");
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&by_id)).await.status,
        200
    );
}

/// `GET /v1/scenes` lists what memory and the store know, by id, a page at a time (a
/// lost id is not lost).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_scene_list_pages_through_memory_and_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let mut stored = Vec::new();
    {
        let (app, state) = service(config(Some(dir.path())));
        for samples in [SMALL, SMALL + 1] {
            let r = plan_paper_query(&app, &paper(samples)).await;
            stored.push(r.body["scene_id"].as_str().unwrap().to_owned());
        }
        assert!(state.scenes().flush(Duration::from_secs(30)).await);
    }
    // A restart: those two are only in the store; a third fails in memory.
    let (app, state) = service(config(Some(dir.path())));
    let failing = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "halfspace", "normal": [0, 0, 1], "offset": 5}],
        "roadmap": {"samples": 8}});
    let failed = call(&app, "POST", "/v1/scenes", Some(&failing)).await.body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let mut all = stored.clone();
    all.push(failed.clone());
    all.sort();
    let first = call(&app, "GET", "/v1/scenes?limit=2", None).await;
    assert_eq!(first.status, 200, "{:?}", first.body);
    let page: Vec<_> = first.body["scenes"].as_array().unwrap().clone();
    assert_eq!(page.len(), 2);
    assert_eq!(first.body["next_after"], all[1]);
    let second = call(&app, "GET", &format!("/v1/scenes?after={}", all[1]), None).await;
    assert_eq!(second.status, 200);
    assert!(second.body.get("next_after").is_none(), "the last page");
    let listed: Vec<_> = page
        .iter()
        .chain(second.body["scenes"].as_array().unwrap())
        .cloned()
        .collect();
    let ids: Vec<_> = listed
        .iter()
        .map(|s| s["scene_id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, all);
    for s in &listed {
        if s["scene_id"] == failed.as_str() {
            assert_eq!(s["status"], "failed");
            assert_eq!(s["store_bytes"], 0);
        } else {
            assert_eq!(s["status"], "ready");
            assert_eq!(s["memory_bytes"], 0, "not loaded since the restart");
            assert!(s["store_bytes"].as_u64().unwrap() > 100_000, "{s}");
        }
        assert!(s["last_used_ms"].as_u64().unwrap() > 1_700_000_000_000);
    }
    // Planning on one loads it: it is in memory too now.
    let by_id = json!({"scene_id": stored[0], "start": paper_start(), "goal": paper_goal()});
    assert_eq!(
        call(&app, "POST", "/v1/plan", Some(&by_id)).await.status,
        200
    );
    let r = call(&app, "GET", "/v1/scenes", None).await;
    let loaded = r.body["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scene_id"] == stored[0].as_str())
        .unwrap()
        .clone();
    assert!(loaded["memory_bytes"].as_u64().unwrap() > 0, "{loaded}");
    for (query, code) in [
        ("limit=0", "invalid_params"),
        ("limit=1001", "limit_exceeded"),
        ("colour=red", "invalid_request"),
        // openapi.yaml: maxLength 64 (schemathesis found a 65-character one accepted).
        (&format!("after={}", "0".repeat(65)), "invalid_params"),
    ] {
        let r = call(&app, "GET", &format!("/v1/scenes?{query}"), None).await;
        assert_eq!(
            (r.status.as_u16(), r.code()),
            (422, code),
            "{query}: {:?}",
            r.body
        );
    }
}
