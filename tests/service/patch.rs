//! `PATCH /v1/scenes/{id}`: a JSON Patch of a scene's definition names a new scene (the
//! content hash of the patched definition: posting it names the same id), which repairs
//! from the robot layer and answers plans whose paths pass the oracle; obstacles are
//! addressed by index or by name; bad patches are typed errors naming the operation.

use std::time::Duration;

use serde_json::{Value, json};

use crate::common::*;

fn named() -> Value {
    json!({"robot": "pi-5dof",
        "obstacles": [{"type": "box", "name": "block", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}],
        "roadmap": {"samples": SMALL}})
}

async fn patch(app: &axum::Router, id: &str, ops: Value) -> Reply {
    call(app, "PATCH", &format!("/v1/scenes/{id}"), Some(&ops)).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_patch_names_the_patched_scene_which_plans_by_its_id() {
    let (app, state) = service(config(None));
    let base = call(&app, "POST", "/v1/scenes", Some(&named())).await;
    let base_id = base.body["scene_id"].as_str().unwrap().to_owned();
    assert!(state.scenes().flush(Duration::from_secs(60)).await);

    // Move the box by name and add a second obstacle.
    let r = patch(
        &app,
        &base_id,
        json!([
            {"op": "test", "path": "/obstacles/block/size", "value": [10.0, 13.0, 10.0]},
            {"op": "replace", "path": "/obstacles/block/center", "value": [6.5, 15.5, 11.0]},
            {"op": "add", "path": "/obstacles/-", "value": {"type": "sphere", "name": "part", "center": [-12, -12, 20], "radius": 2}}
        ]),
    )
    .await;
    assert!([200, 202].contains(&r.status.as_u16()), "{:?}", r.body);
    let id = r.body["scene_id"].as_str().unwrap().to_owned();
    assert_ne!(id, base_id);
    assert_eq!(
        r.headers["location"].to_str().unwrap(),
        format!("/v1/scenes/{id}")
    );

    // The patched definition, posted in full, names the same scene.
    let mut full = named();
    full["obstacles"][0]["center"] = json!([6.5, 15.5, 11.0]);
    full["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "sphere", "name": "part", "center": [-12, -12, 20], "radius": 2}));
    let posted = call(&app, "POST", "/v1/scenes", Some(&full)).await;
    assert_eq!(posted.body["scene_id"], id.as_str());
    let got = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(got.body["scene"]["obstacles"][1]["name"], "part");

    // Plans by id on the patched scene pass the oracle; the base scene is unchanged.
    let body = json!({"scene_id": id, "start": paper_start(), "goal": paper_goal(),
                      "options": {"wait_ms": 30000}});
    let plan = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(plan.status, 200, "{:?}", plan.body);
    check_path(&full, &plan.body["path"]);
    let base_get = call(&app, "GET", &format!("/v1/scenes/{base_id}"), None).await;
    assert_eq!(
        base_get.body["scene"]["obstacles"][0]["center"],
        json!([6.5, 15.5, 9.0])
    );

    // Removing the obstacles again by name returns to a scene with the base's box only
    // at its old place: the base's id.
    let back = patch(
        &app,
        &id,
        json!([
            {"op": "remove", "path": "/obstacles/part"},
            {"op": "replace", "path": "/obstacles/0/center", "value": [6.5, 15.5, 9.0]}
        ]),
    )
    .await;
    assert_eq!(back.status, 200, "{:?}", back.body);
    assert_eq!(back.body["scene_id"], base_id.as_str());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn names_are_part_of_the_scene_and_checked() {
    let (app, _state) = service(config(None));
    let unnamed = paper(SMALL);
    let a = call(&app, "POST", "/v1/scenes", Some(&unnamed)).await;
    let b = call(&app, "POST", "/v1/scenes", Some(&named())).await;
    assert_ne!(
        a.body["scene_id"], b.body["scene_id"],
        "a name is part of the definition GET answers, so of its id"
    );
    for (name, why) in [
        (json!(""), "empty"),
        (json!("12"), "an index"),
        (json!("-"), "the end"),
        (json!("a/b"), "a slash"),
        (json!("x".repeat(65)), "too long"),
    ] {
        let mut s = named();
        s["obstacles"][0]["name"] = name;
        let r = call(&app, "POST", "/v1/scenes", Some(&s)).await;
        assert_eq!(r.status, 422, "{why}: {:?}", r.body);
        assert_eq!(r.code(), "invalid_obstacle", "{why}");
        assert_eq!(r.field(), "obstacles[0].name", "{why}");
    }
    let mut twice = named();
    let second = twice["obstacles"][0].clone();
    twice["obstacles"].as_array_mut().unwrap().push(second);
    let r = call(&app, "POST", "/v1/scenes", Some(&twice)).await;
    assert_eq!((r.status.as_u16(), r.field()), (422, "obstacles[1].name"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_patches_are_typed_errors_naming_the_operation() {
    let (app, _state) = service(config(None));
    let base = call(&app, "POST", "/v1/scenes", Some(&named())).await;
    let id = base.body["scene_id"].as_str().unwrap().to_owned();
    let cases = [
        (
            json!([{"op": "remove", "path": "/obstacles/nothing"}]),
            422,
            "invalid_patch",
            "[0].path",
        ),
        (
            json!([{"op": "test", "path": "/robot", "value": "pi-5dof"}, {"op": "remove", "path": "/obstacles/3"}]),
            422,
            "invalid_patch",
            "[1].path",
        ),
        (
            json!([{"op": "test", "path": "/robot", "value": "ur5"}]),
            409,
            "patch_conflict",
            "[0].value",
        ),
        (
            json!([{"op": "copy", "from": "/none", "path": "/obstacles/-"}]),
            422,
            "invalid_patch",
            "[0].from",
        ),
        (
            json!([{"op": "frobnicate", "path": ""}]),
            422,
            "invalid_request",
            "[0]",
        ),
        (
            json!({"op": "remove", "path": "/obstacles/0"}),
            422,
            "invalid_request",
            "",
        ),
        // The patched scene is checked like a posted one, its fields in the result.
        (
            json!([{"op": "replace", "path": "/obstacles/block/size", "value": [1, -1, 1]}]),
            422,
            "invalid_obstacle",
            "obstacles[0].size",
        ),
        (
            json!([{"op": "add", "path": "/colour", "value": "red"}]),
            422,
            "invalid_request",
            "colour",
        ),
        (
            json!([{"op": "replace", "path": "/obstacles/0/name", "value": "7"}]),
            422,
            "invalid_obstacle",
            "obstacles[0].name",
        ),
    ];
    for (ops, status, code, field) in cases {
        let r = patch(&app, &id, ops.clone()).await;
        assert_eq!(r.status.as_u16(), status, "{ops}: {:?}", r.body);
        assert_eq!(r.code(), code, "{ops}: {:?}", r.body);
        if !field.is_empty() {
            assert!(r.field().starts_with(field), "{ops}: {:?}", r.body);
        }
    }
    let r = patch(&app, "0123456789abcdef0123456789abcdef", json!([])).await;
    assert_eq!((r.status.as_u16(), r.code()), (404, "unknown_scene"));
    // An empty patch names the same scene.
    let same = patch(&app, &id, json!([])).await;
    assert_eq!(same.body["scene_id"], id.as_str());
}
