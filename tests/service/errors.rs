//! Every error status of the API (README.md, "Errors"; `openapi.yaml`), each with its
//! stable code and field, as `application/problem+json`.

use std::time::Duration;

use armplan::config::{Config, Limits};
use axum::body::Body;
use axum::http::Request;
use serde_json::json;

use crate::common::*;

fn is_problem(r: &Reply, status: u16, code: &str) {
    assert_eq!(r.status, status, "{:?}", r.body);
    assert_eq!(r.code(), code, "{:?}", r.body);
    assert_eq!(r.headers["content-type"], "application/problem+json");
    assert_eq!(r.body["status"], status);
    assert_eq!(r.body["type"], format!("urn:armplan:problem:{code}"));
    assert!(r.body["title"].is_string() && r.body["detail"].is_string());
}

#[tokio::test]
async fn malformed_json_wrong_type_and_too_large() {
    let (app, _) = service(Config {
        limits: Limits {
            body_bytes: 1024,
            ..Limits::default()
        },
        ..config(None)
    });
    let raw = |ct: Option<&str>, body: Vec<u8>| {
        let mut b = Request::builder().method("POST").uri("/v1/plan");
        if let Some(ct) = ct {
            b = b.header("content-type", ct);
        }
        b.body(Body::from(body)).unwrap()
    };
    let r = send(
        &app,
        raw(Some("application/json"), b"{\"scene_id\": ".to_vec()),
    )
    .await;
    is_problem(&r, 400, "malformed_json");
    let r = send(&app, raw(Some("application/json"), b"{} trailing".to_vec())).await;
    is_problem(&r, 400, "malformed_json");
    let r = send(&app, raw(Some("text/plain"), b"{}".to_vec())).await;
    is_problem(&r, 415, "unsupported_media_type");
    let r = send(&app, raw(None, b"{}".to_vec())).await;
    is_problem(&r, 415, "unsupported_media_type");
    let big = format!("{{\"scene_id\": \"{}\"}}", "a".repeat(4096));
    let r = send(&app, raw(Some("application/json"), big.into_bytes())).await;
    is_problem(&r, 413, "body_too_large");
    // JSON of the wrong shape: 422 with the path.
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&json!({"scene_id": "x", "start": {"joints": [0]}, "goal": {"joints": "no"}})),
    )
    .await;
    is_problem(&r, 422, "invalid_request");
    assert_eq!(r.field(), "goal.joints");
    let r = call(
        &app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "pi-5dof", "joints": [0], "x": 1})),
    )
    .await;
    is_problem(&r, 422, "invalid_request");
}

#[tokio::test]
async fn unknown_routes_methods_and_scenes() {
    let (app, _) = service(config(None));
    is_problem(
        &call(&app, "GET", "/v2/nothing", None).await,
        404,
        "not_found",
    );
    is_problem(
        &call(&app, "PUT", "/v1/plan", None).await,
        405,
        "method_not_allowed",
    );
    let r = call(
        &app,
        "GET",
        "/v1/scenes/0123456789abcdef0123456789abcdef",
        None,
    )
    .await;
    is_problem(&r, 404, "unknown_scene");
    assert_eq!(r.field(), "scene_id");
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&json!({"scene_id": "../../etc", "start": paper_start(), "goal": paper_goal()})),
    )
    .await;
    is_problem(&r, 404, "unknown_scene");
    let r = call(&app, "GET", "/v1/scenes/abc/roadmap", None).await;
    is_problem(&r, 404, "unknown_scene");
}

#[tokio::test]
async fn invalid_scenes_name_the_field() {
    let (app, _) = service(Config {
        limits: Limits {
            samples: 5_000,
            obstacles: 2,
            mesh_triangles: 3,
            ..Limits::default()
        },
        ..config(None)
    });
    let cases = [
        (json!({"robot": "ur10"}), "invalid_robot", "robot"),
        (
            json!({"robot": {"convention": "modified", "link_radius": 1.0, "joints": [
                {"alpha": 0, "a": 0, "d": 1, "min": 1, "max": -1}]}}),
            "invalid_robot",
            "robot.joints[0].min",
        ),
        (
            json!({"robot": {"convention": "standard", "link_radius": [1.0, 2.0], "joints": [
                {"alpha": 0, "a": 0, "d": 1, "min": -1, "max": 1}]}}),
            "invalid_robot",
            "robot.link_radius",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [{"type": "sphere", "center": [0, 0, 30], "radius": 1},
                {"type": "box", "center": [0, 0, 0], "size": [1, -13, 1]}]}),
            "invalid_obstacle",
            "obstacles[1].size[1]",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [{"type": "box", "center": [0, 0, 0], "size": [1, 1, 1],
                "rotation": [2, 0, 0, 0]}]}),
            "invalid_obstacle",
            "obstacles[0].rotation",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [{"type": "mesh", "vertices": [[0,0,0],[1,0,0],[0,1,0]],
                "triangles": [[0, 1, 5]]}]}),
            "invalid_obstacle",
            "obstacles[0].triangles[0][2]",
        ),
        (
            json!({"robot": "pi-5dof", "roadmap": {"sheets": 9}}),
            "invalid_params",
            "roadmap.sheets",
        ),
        (
            json!({"robot": "pi-5dof", "roadmap": {"samples": 6000}}),
            "limit_exceeded",
            "roadmap.samples",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [
                {"type": "sphere", "center": [0, 0, 30], "radius": 1},
                {"type": "sphere", "center": [0, 0, 40], "radius": 1},
                {"type": "sphere", "center": [0, 0, 50], "radius": 1}]}),
            "limit_exceeded",
            "obstacles",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [{"type": "mesh",
                "vertices": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]], "triangles": [[0, 1, 2]]}]}),
            "limit_exceeded",
            "obstacles[0].vertices",
        ),
    ];
    for (scene, code, field) in cases {
        let r = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
        is_problem(&r, 422, code);
        assert_eq!(r.field(), field, "{scene}");
        // The same scene inline in a plan request: the field sits under `scene`.
        let r = plan_paper_query(&app, &scene).await;
        is_problem(&r, 422, code);
        assert_eq!(r.field(), format!("scene.{field}"));
    }
}

#[tokio::test]
async fn tables_over_the_cache_budget_are_refused_before_any_work() {
    let (app, state) = service(Config {
        cache_bytes: 1 << 20,
        ..config(None)
    });
    let r = call(&app, "POST", "/v1/scenes", Some(&paper(1000))).await;
    is_problem(&r, 422, "limit_exceeded");
    assert_eq!(r.field(), "roadmap.samples");
    assert_eq!(state.scenes().builds_running(), 0);
    assert_eq!(state.scenes().ready_count(), 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_starts_and_goals_and_options() {
    let (app, _) = service(config(None));
    let scene = paper(SMALL);
    let plan = |start: serde_json::Value, goal: serde_json::Value| plan_body(&scene, &start, &goal);
    let cases = [
        // Out of limits (t2 >= 0).
        (
            plan(json!({"joints": [0, -1, 0, 0, 0]}), paper_goal()),
            "start_invalid",
            "start.joints[1]",
        ),
        (
            plan(paper_start(), json!({"joints": [0, 0, 0, 3, 0]})),
            "goal_invalid",
            "goal.joints[3]",
        ),
        // Wrong length.
        (
            plan(json!({"joints": [0, 1]}), paper_goal()),
            "invalid_joints",
            "start.joints",
        ),
        // Inside the box: every IK solution collides.
        (
            plan(json!({"position": [6.5, 15.5, 9.0]}), paper_goal()),
            "start_invalid",
            "start",
        ),
        (
            plan(paper_start(), json!({"position": [100, 0, 0]})),
            "unreachable",
            "goal.position",
        ),
        // Beyond the accepted magnitude: the code `/v1/ik` answers (issue 14; it was
        // `unreachable` here).
        (
            plan(paper_start(), json!({"position": [0, 1e300, 0]})),
            "invalid_position",
            "goal.position[1]",
        ),
    ];
    for (body, code, field) in cases {
        let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
        is_problem(&r, 422, code);
        assert_eq!(r.field(), field, "{body}");
    }
    // The start configuration colliding with the box: found by IK at the box centre.
    let ik = call(
        &app,
        "POST",
        "/v1/ik",
        Some(&json!({"robot": "pi-5dof", "position": [6.5, 15.5, 9.0]})),
    )
    .await;
    let q = ik.body["solutions"][0]["joints"].clone();
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&plan(paper_start(), json!({"joints": q}))),
    )
    .await;
    is_problem(&r, 422, "goal_invalid");
    assert_eq!(r.field(), "goal");

    let with_options = |options: serde_json::Value| json!({"scene": scene, "start": paper_start(), "goal": paper_goal(), "options": options});
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&with_options(json!({"wait_ms": 10_000_000}))),
    )
    .await;
    is_problem(&r, 422, "limit_exceeded");
    assert_eq!(r.field(), "options.wait_ms");
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&with_options(json!({"step": 0.0}))),
    )
    .await;
    is_problem(&r, 422, "invalid_params");
    assert_eq!(r.field(), "options.step");
    let both =
        json!({"scene": scene, "scene_id": "x", "start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&both)).await;
    is_problem(&r, 422, "invalid_request");
    let neither = json!({"start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&neither)).await;
    is_problem(&r, 422, "invalid_request");
    let empty = json!({"scene": scene, "queries": []});
    let r = call(&app, "POST", "/v1/plan/batch", Some(&empty)).await;
    is_problem(&r, 422, "invalid_request");
    let r = call(
        &app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "pi-5dof", "joints": [0, 0, 0, 0]})),
    )
    .await;
    is_problem(&r, 422, "invalid_joints");
    assert_eq!(r.field(), "joints");
}

#[tokio::test]
async fn batch_size_is_bounded() {
    let (app, _) = service(Config {
        limits: Limits {
            batch: 2,
            ..Limits::default()
        },
        ..config(None)
    });
    let q = json!({"start": paper_start(), "goal": paper_goal()});
    let r = call(
        &app,
        "POST",
        "/v1/plan/batch",
        Some(&json!({"scene_id": "x", "queries": [q, q, q]})),
    )
    .await;
    is_problem(&r, 422, "limit_exceeded");
    assert_eq!(r.field(), "queries");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn build_timeout_and_overload_are_503_with_retry_after() {
    let (app, state) = service(Config {
        build_concurrency: 1,
        build_queue: 0,
        ..config(None)
    });
    // wait_ms 0 on an unseen scene: the build starts, the request does not wait.
    let body = json!({"scene": paper(600), "start": paper_start(), "goal": paper_goal(),
                      "options": {"wait_ms": 0}});
    let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
    is_problem(&r, 503, "build_timeout");
    assert_eq!(
        r.headers["retry-after"],
        r.body["retry_after_s"].to_string().as_str()
    );
    // A second scene while the first builds: no slot and no queue.
    let r = call(&app, "POST", "/v1/scenes", Some(&paper(601))).await;
    is_problem(&r, 503, "overloaded");
    assert!(r.headers.contains_key("retry-after"));
    // The first build went on; it finishes and serves.
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
    let body = json!({"scene": paper(600), "start": paper_start(), "goal": paper_goal()});
    let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.body["cache"], "hit");
}

/// Issue 14: one code for one fault, numbers printed short. An oversized position is
/// `invalid_position` on `/v1/plan` and on `/v1/ik`, with the same wording, and `1e300`
/// prints as `1e300`, not as 301 digits.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_position_is_one_fault_with_a_short_number() {
    let (app, _) = service(config(None));
    let ik = call(
        &app,
        "POST",
        "/v1/ik",
        Some(&json!({"robot": "pi-5dof", "position": [1e300, 0, 0]})),
    )
    .await;
    is_problem(&ik, 422, "invalid_position");
    assert_eq!(ik.field(), "position[0]");
    let scene = paper(SMALL);
    let body = plan_body(&scene, &json!({"position": [1e300, 0, 0]}), &paper_goal());
    let plan = call(&app, "POST", "/v1/plan", Some(&body)).await;
    is_problem(&plan, 422, "invalid_position");
    assert_eq!(plan.field(), "start.position[0]");
    for (r, field) in [(&ik, "position[0]"), (&plan, "start.position[0]")] {
        let detail = r.body["detail"].as_str().unwrap();
        assert_eq!(
            detail,
            format!("{field} = 1e300 is beyond the accepted magnitude 1e6"),
            "{detail}"
        );
    }
    // A scene coordinate too.
    let mut bad = paper(SMALL);
    bad["obstacles"][0]["center"][0] = json!(1e300);
    let r = call(&app, "POST", "/v1/scenes", Some(&bad)).await;
    let detail = r.body["detail"].as_str().unwrap();
    assert!(detail.contains("1e300") && detail.len() < 200, "{detail}");
}

/// A raw `POST` with `content_type` and `body` text.
fn raw_post(uri: &str, content_type: &str, body: &str) -> Request<Body> {
    Request::builder()
        .method("POST")
        .uri(uri)
        .header("content-type", content_type)
        .body(Body::from(body.to_owned()))
        .unwrap()
}

#[tokio::test]
async fn method_not_allowed_on_the_root_lists_its_methods() {
    let (app, _) = service(config(None));
    let r = call(&app, "POST", "/", None).await;
    is_problem(&r, 405, "method_not_allowed");
    assert_eq!(r.headers["allow"], "GET, HEAD");
    assert_eq!(
        r.body["detail"],
        "/ does not accept POST; it accepts GET, HEAD"
    );
    let r = call(&app, "DELETE", "/assets/x.js", None).await;
    assert_eq!(r.headers["allow"], "GET, HEAD");
    let r = call(&app, "PUT", "/v1/scenes/abc", None).await;
    assert_eq!(r.headers["allow"], "GET, HEAD, PATCH, DELETE");
}

#[tokio::test]
async fn an_object_is_never_read_from_an_array() {
    let (app, _) = service(config(None));
    for (uri, body) in [
        ("/v1/fk", r#"["pi-5dof", [0, 1, 0, 0, 0]]"#),
        ("/v1/ik", r#"["pi-5dof", [10, 0, 10]]"#),
        ("/v1/scenes", r#"["pi-5dof"]"#),
        (
            "/v1/plan",
            r#"[null, null, {"joints": [0]}, {"joints": [0]}]"#,
        ),
    ] {
        let r = send(&app, raw_post(uri, "application/json", body)).await;
        is_problem(&r, 422, "invalid_request");
        assert!(
            r.body["detail"].as_str().unwrap().contains("sequence"),
            "{uri}: {:?}",
            r.body
        );
    }
    // Nested objects too: an endpoint, the roadmap parameters.
    let r = send(
        &app,
        raw_post(
            "/v1/plan",
            "application/json",
            r#"{"scene_id": "x", "start": [[0, 1, 0, 0, 0]], "goal": {"joints": [0, 1, 0, 0, 0]}}"#,
        ),
    )
    .await;
    is_problem(&r, 422, "invalid_request");
    assert_eq!(r.field(), "start");
    let r = send(
        &app,
        raw_post(
            "/v1/scenes",
            "application/json",
            r#"{"robot": "pi-5dof", "roadmap": [100, 1]}"#,
        ),
    )
    .await;
    is_problem(&r, 422, "invalid_request");
    assert_eq!(r.field(), "roadmap");
    // An obstacle (an internally tagged enum) too: serde alone took `["box", ...]` as a
    // box, the tag first.
    let r = send(
        &app,
        raw_post(
            "/v1/scenes",
            "application/json",
            r#"{"robot": "pi-5dof", "obstacles": [["box", [1, 2, 3], [1, 1, 1]]]}"#,
        ),
    )
    .await;
    is_problem(&r, 422, "invalid_request");
    assert_eq!(r.field(), "obstacles[0]");
    assert!(
        r.body["detail"].as_str().unwrap().contains("sequence"),
        "{:?}",
        r.body
    );
}

#[tokio::test]
async fn json_media_types_by_rfc_6839_suffix() {
    let (app, _) = service(config(None));
    let fk = r#"{"robot": "pi-5dof", "joints": [0, 1, 0, 0, 0]}"#;
    for ct in [
        "application/json",
        "application/json; charset=utf-8",
        "APPLICATION/JSON",
        "application/vnd.api+json",
        "application/merge-patch+json",
    ] {
        let r = send(&app, raw_post("/v1/fk", ct, fk)).await;
        assert_eq!(r.status, 200, "{ct}: {:?}", r.body);
    }
    for ct in [
        "text/json",
        "text/plain",
        "application/jsonx",
        "application/+json",
        "application/x-www-form-urlencoded",
        "multipart/form-data",
        "application/json-seq",
    ] {
        let r = send(&app, raw_post("/v1/fk", ct, fk)).await;
        is_problem(&r, 415, "unsupported_media_type");
    }
}

#[tokio::test]
async fn integral_floats_are_integers() {
    let (app, _) = service(config(None));
    let scene_id = |body: &str| {
        let app = app.clone();
        let req = raw_post("/v1/scenes", "application/json", body);
        let body = body.to_owned();
        async move {
            let r = send(&app, req).await;
            assert!(
                [200, 202].contains(&r.status.as_u16()),
                "{body}: {:?}",
                r.body
            );
            r.body["scene_id"].as_str().unwrap().to_owned()
        }
    };
    // `samples` and `seed` written as integers, as floats, in exponent form: one scene.
    let plain = scene_id(r#"{"robot": "pi-5dof", "roadmap": {"samples": 50, "seed": 7}}"#).await;
    for body in [
        r#"{"robot": "pi-5dof", "roadmap": {"samples": 50.0, "seed": 7.0}}"#,
        r#"{"robot": "pi-5dof", "roadmap": {"samples": 5e1, "seed": 0.7e1}}"#,
        r#"{"robot": "pi-5dof", "roadmap": {"samples": 5.0E+1, "seed": 700e-2}}"#,
    ] {
        assert_eq!(scene_id(body).await, plain, "{body}");
    }
    // Mesh indices inside an internally tagged obstacle (read from a buffer); float
    // fields keep their bits (`-0.0` stays `-0.0`).
    let mesh = |t: &str, z: &str| {
        format!(
            r#"{{"robot": "pi-5dof", "roadmap": {{"samples": 50}}, "obstacles": [{{"type": "mesh",
               "vertices": [[20, 0, {z}], [21, 0, 0], [20, 1, 0]], "triangles": [{t}]}}]}}"#
        )
    };
    let ints = scene_id(&mesh("[0, 1, 2]", "0")).await;
    assert_eq!(scene_id(&mesh("[0.0, 1e0, 2.0]", "0.0")).await, ints);
    let parsed: armplan_api::Scene =
        armplan::extract::parse(mesh("[0, 1, 2.0]", "-0.0").as_bytes()).unwrap();
    let armplan_api::Obstacle::Mesh { vertices, .. } = &parsed.obstacles[0] else {
        panic!("{parsed:?}");
    };
    assert_eq!(vertices[0][2].to_bits(), (-0.0f64).to_bits());
    // Still refused: a fraction, a negative, out of range.
    for (body, field) in [
        (
            r#"{"robot": "pi-5dof", "roadmap": {"samples": 50.5}}"#,
            "roadmap.samples",
        ),
        (
            r#"{"robot": "pi-5dof", "roadmap": {"seed": -1.0}}"#,
            "roadmap.seed",
        ),
        (
            r#"{"robot": "pi-5dof", "roadmap": {"seed": 1e20}}"#,
            "roadmap.seed",
        ),
    ] {
        let r = send(&app, raw_post("/v1/scenes", "application/json", body)).await;
        is_problem(&r, 422, "invalid_request");
        assert_eq!(r.field(), field, "{body}");
    }
    // An option of a plan, and the IK grid.
    let r = send(
        &app,
        raw_post(
            "/v1/ik",
            "application/json",
            r#"{"robot": "pi-5dof", "position": [10, 0, 10], "phi_grid": 8.0}"#,
        ),
    )
    .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
}

#[tokio::test]
async fn a_content_length_over_the_limit_is_413_from_the_header() {
    let (app, _) = service(Config {
        limits: Limits {
            body_bytes: 1024,
            ..Limits::default()
        },
        ..config(None)
    });
    // The header says more than the limit; the body (which would fit) is not read.
    let req = Request::builder()
        .method("POST")
        .uri("/v1/fk")
        .header("content-type", "application/json")
        .header("content-length", "5000")
        .body(Body::from(
            r#"{"robot": "pi-5dof", "joints": [0, 1, 0, 0, 0]}"#,
        ))
        .unwrap();
    let r = send(&app, req).await;
    is_problem(&r, 413, "body_too_large");
    assert_eq!(r.headers["connection"], "close");
    assert!(r.headers.contains_key("x-request-id"));
}
