//! The scene id is the canonical hash: stable under key order, whitespace, defaults
//! written or omitted, `-0.0` and obstacle order; changed by anything that changes the
//! roadmap. Ids are computed the service's way (parse, convert), without building.

use armplan::config::Limits;
use serde_json::json;

use crate::common::*;

fn id_of_text(text: &str) -> String {
    let scene: armplan_api::Scene = armplan::extract::parse(text.as_bytes()).unwrap();
    armplan::convert::scene(&scene, "", &Limits::default(), u64::MAX)
        .unwrap()
        .scene
        .hash()
        .id()
}

fn id_of(v: &serde_json::Value) -> String {
    id_of_text(&v.to_string())
}

const PAPER_TEXT: &str =
    r#"{"robot":"pi-5dof","obstacles":[{"type":"box","center":[6.5,15.5,9.0],"size":[10,13,10]}]}"#;

#[test]
fn the_same_scene_written_differently_has_one_id() {
    let base = id_of_text(PAPER_TEXT);
    assert_eq!(base.len(), 32);
    let variants = [
        // Key order and whitespace.
        "{ \"obstacles\" : [ { \"size\" : [10, 13, 10], \"center\": [6.5, 15.5, 9], \"type\": \"box\" } ],\n\t\"robot\" : \"pi-5dof\" }".to_owned(),
        // Defaults written out: rotation, every roadmap parameter.
        json!({"robot": "pi-5dof",
               "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10],
                              "rotation": [1, 0, 0, 0]}],
               "roadmap": {"samples": 2000, "seed": 1, "margin": 0, "sheets": 2, "phi_grid": 32,
                           "max_edge_step": 1.0, "engine": "auto"}}).to_string(),
        // -0.0 for 0.0 (a sign-flipped quaternion is the same rotation too).
        json!({"robot": "pi-5dof",
               "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10],
                              "rotation": [-1.0, -0.0, 0.0, -0.0]}],
               "roadmap": {"margin": -0.0}}).to_string(),
        // The preset written out as its DH table.
        json!({"robot": {"convention": "modified", "link_radius": 1.0, "joints": [
                  {"alpha": 0, "a": 0, "d": 10.3, "min": -std::f64::consts::PI, "max": std::f64::consts::PI},
                  {"alpha": std::f64::consts::FRAC_PI_2, "a": 0, "d": 0, "min": 0, "max": std::f64::consts::PI},
                  {"alpha": 0, "a": 10.3, "d": 0, "theta_offset": 0, "min": -std::f64::consts::PI, "max": std::f64::consts::PI},
                  {"alpha": 0, "a": 12.7, "d": 0, "min": -1.5 * std::f64::consts::PI, "max": std::f64::consts::FRAC_PI_2},
                  {"alpha": -std::f64::consts::FRAC_PI_2, "a": 0, "d": 11.5, "min": -std::f64::consts::PI, "max": std::f64::consts::PI}]},
               "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}]}).to_string(),
    ];
    for v in &variants {
        assert_eq!(id_of_text(v), base, "{v}");
    }
    // Obstacle order does not matter (the list is a set).
    let a = json!({"robot": "pi-5dof", "obstacles": [
        {"type": "sphere", "center": [0, 0, 40], "radius": 2},
        {"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}]});
    let b = json!({"robot": "pi-5dof", "obstacles": [
        {"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]},
        {"type": "sphere", "center": [0, 0, 40], "radius": 2}]});
    assert_eq!(id_of(&a), id_of(&b));
}

#[test]
fn anything_that_changes_the_roadmap_changes_the_id() {
    let base: serde_json::Value = serde_json::from_str(PAPER_TEXT).unwrap();
    let base_id = id_of(&base);
    let changed = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = base.clone();
        f(&mut v);
        id_of(&v)
    };
    let ids = [
        changed(&|v| v["roadmap"] = json!({"seed": 2})),
        changed(&|v| v["roadmap"] = json!({"samples": 2001})),
        changed(&|v| v["roadmap"] = json!({"margin": 0.1})),
        changed(&|v| v["roadmap"] = json!({"sheets": 1})),
        changed(&|v| v["roadmap"] = json!({"phi_grid": 16})),
        changed(&|v| v["roadmap"] = json!({"max_edge_step": 0.9})),
        changed(&|v| v["roadmap"] = json!({"engine": "floyd_warshall"})),
        changed(&|v| v["obstacles"][0]["size"][1] = json!(13.001)),
        changed(&|v| v["obstacles"][0]["center"][0] = json!(6.4)),
        changed(&|v| v["obstacles"][0]["rotation"] = json!([0.0, 0.0, 0.0, 1.0])),
        changed(&|v| v["obstacles"] = json!([])),
        // Self-collision off: the paper's table written out with the flag.
        changed(&|v| {
            let pi = std::f64::consts::PI;
            v["robot"] = json!({"convention": "modified", "link_radius": 1.0, "self_collision": false, "joints": [
                {"alpha": 0, "a": 0, "d": 10.3, "min": -pi, "max": pi},
                {"alpha": pi / 2.0, "a": 0, "d": 0, "min": 0, "max": pi},
                {"alpha": 0, "a": 10.3, "d": 0, "min": -pi, "max": pi},
                {"alpha": 0, "a": 12.7, "d": 0, "min": -1.5 * pi, "max": pi / 2.0},
                {"alpha": -pi / 2.0, "a": 0, "d": 11.5, "min": -pi, "max": pi}]})
        }),
        changed(&|v| {
            v["obstacles"]
                .as_array_mut()
                .unwrap()
                .push(json!({"type": "halfspace", "normal": [0, 0, 1], "offset": -1}))
        }),
    ];
    let mut all: Vec<&String> = ids.iter().collect();
    all.push(&base_id);
    let n = all.len();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), n, "every change gives a new id");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_service_answers_with_the_same_id() {
    let (app, _) = service(config(None));
    let text = r#"{"roadmap":{"seed":1,"samples":300},"robot":"pi-5dof",
        "obstacles":[{"size":[10,13,10],"center":[6.5,15.5,9],"type":"box"}]}"#;
    let r = send(
        &app,
        axum::http::Request::builder()
            .method("POST")
            .uri("/v1/scenes")
            .header("content-type", "application/json")
            .body(axum::body::Body::from(text))
            .unwrap(),
    )
    .await;
    let posted = call(&app, "POST", "/v1/scenes", Some(&paper(SMALL))).await;
    assert_eq!(r.body["scene_id"], posted.body["scene_id"]);
    assert_eq!(r.body["scene_id"].as_str().unwrap(), id_of_text(text));
}
