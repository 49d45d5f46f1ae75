//! `GET /v1/scenes/{id}` carries the scene's definition (`scene`, canonical: every roadmap
//! default written out) while it builds, once it is ready, after it failed, and after a
//! restart from the store; posting that definition names the same scene. `POST` answers
//! leave it out.

use std::time::Duration;

use armplan_api::Scene;
use serde_json::{Value, json};

use crate::common::*;

/// `scene` with every roadmap default written out, as the service's canonical form has it.
fn canonical(scene: &Value) -> Scene {
    let mut roadmap = json!({"samples": 2000, "seed": 1, "margin": 0.0, "sheets": 2,
                             "phi_grid": 32, "max_edge_step": 1.0, "engine": "auto"});
    if let Some(given) = scene["roadmap"].as_object() {
        for (k, v) in given {
            roadmap[k] = v.clone();
        }
    }
    let mut s = scene.clone();
    s["roadmap"] = roadmap;
    serde_json::from_value(s).unwrap()
}

/// The `scene` of a `GET /v1/scenes/{id}` answer, parsed as the request type.
fn definition(body: &Value) -> Scene {
    serde_json::from_value(body["scene"].clone())
        .unwrap_or_else(|e| panic!("no valid scene in {body}: {e}"))
}

/// The UR5-like example (standard DH, per-link radii, a `theta_offset`, a rotated box, a
/// floor) at `samples` samples.
fn ur5(samples: usize) -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/scene-ur5.json");
    let mut scene: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    scene["roadmap"]["samples"] = json!(samples);
    scene
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn get_carries_the_definition_and_posting_it_names_the_same_scene() {
    let (app, state) = service(config(None));
    // Roadmap parameters partly given (paper) and mostly given (ur5).
    let sparse = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}],
        "roadmap": {"samples": SMALL}});
    for scene in [sparse, ur5(SMALL)] {
        let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
        assert!(
            [200, 202].contains(&created.status.as_u16()),
            "{:?}",
            created.body
        );
        assert!(
            created.body.get("scene").is_none(),
            "POST answers leave the definition out: {}",
            created.body
        );
        let id = created.body["scene_id"].as_str().unwrap().to_owned();
        let uri = format!("/v1/scenes/{id}");

        let first = call(&app, "GET", &uri, None).await;
        assert_eq!(first.status, 200, "{:?}", first.body);
        assert!(["building", "ready"].contains(&first.body["status"].as_str().unwrap()));
        assert_eq!(definition(&first.body), canonical(&scene), "{}", first.body);

        assert!(state.scenes().flush(Duration::from_secs(60)).await);
        let ready = call(&app, "GET", &uri, None).await;
        assert_eq!(ready.body["status"], "ready", "{:?}", ready.body);
        assert!(ready.body["stats"]["nodes"].as_u64().unwrap() > 0);
        assert_eq!(definition(&ready.body), canonical(&scene));

        // The definition, posted as it came, is the same scene, prepared already.
        let again = call(&app, "POST", "/v1/scenes", Some(&ready.body["scene"])).await;
        assert_eq!(again.status, 200, "{:?}", again.body);
        assert_eq!(again.body["scene_id"], id.as_str());
        assert_eq!(again.body["status"], "ready");
    }
    assert_eq!(
        state.builds_completed(),
        2,
        "no rebuild for a re-posted definition"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_scene_keeps_its_definition() {
    let (app, state) = service(config(None));
    // A floor above the base: every configuration collides, sampling finds nothing.
    let scene = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "halfspace", "normal": [0, 0, 1], "offset": 5}],
        "roadmap": {"samples": 8}});
    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    let id = created.body["scene_id"].as_str().unwrap().to_owned();
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let failed = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(failed.status, 200);
    assert_eq!(failed.body["status"], "failed", "{:?}", failed.body);
    assert_eq!(failed.body["error"]["code"], "scene_failed");
    assert_eq!(definition(&failed.body), canonical(&scene));
    // Posting it again is the same id, built again.
    let again = call(&app, "POST", "/v1/scenes", Some(&failed.body["scene"])).await;
    assert_eq!(again.status, 202, "{:?}", again.body);
    assert_eq!(again.body["scene_id"], id.as_str());
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn after_a_restart_the_definition_comes_from_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let scene = paper(SMALL);
    let id = {
        let (app, state) = service(config(Some(dir.path())));
        let r = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
        assert_eq!(r.status, 202, "{:?}", r.body);
        assert!(state.scenes().flush(Duration::from_secs(30)).await);
        r.body["scene_id"].as_str().unwrap().to_owned()
    };
    // A new service over the same directory: nothing in memory.
    let (app, state) = service(config(Some(dir.path())));
    let uri = format!("/v1/scenes/{id}");
    let status = call(&app, "GET", &uri, None).await;
    assert_eq!(status.status, 200, "{:?}", status.body);
    assert_eq!(status.body["status"], "ready", "known from the store");
    assert_eq!(definition(&status.body), canonical(&scene));
    let again = call(&app, "POST", "/v1/scenes", Some(&status.body["scene"])).await;
    assert_eq!(again.status, 200, "{:?}", again.body);
    assert_eq!(again.body["scene_id"], id.as_str());
    // Loaded into memory by a plan, the answer is the same.
    let by_id = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal()});
    let planned = call(&app, "POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(planned.body["cache"], "loaded", "{:?}", planned.body);
    let loaded = call(&app, "GET", &uri, None).await;
    assert_eq!(loaded.body["status"], "ready");
    assert_eq!(loaded.body["scene"], status.body["scene"]);
    assert_eq!(state.builds_completed(), 0, "no build ran");

    // Deleted, it is unknown again: no definition outlives the scene.
    let deleted = call(&app, "DELETE", &uri, None).await;
    assert_eq!(deleted.status, 204);
    let gone = call(&app, "GET", &uri, None).await;
    assert_eq!(gone.status, 404);
    assert_eq!(gone.code(), "unknown_scene");
}
