//! The documented answers are the service's real answers: every example request in
//! `api/examples/` is sent through the router, in the order the README's "Try it" block
//! sends them, and each answer is compared with the example answer that documents it
//! (`api/examples/response-*.json`; `contract.rs` checks that `openapi.yaml`'s inlined
//! copies equal those files).
//!
//! Compared: the status code, the key set of every object, and every stable value:
//! strings, booleans and counts exactly, other numbers to within [`TOLERANCE`] (the
//! examples are rounded to four decimals). Not compared: the times in `timing_us` and
//! `timing_ms` (only their stages), `scene_id` (only that both are 32 hex digits) and scene
//! ids inside messages.
//!
//! After a change that alters an answer on purpose, run
//! `ARMPLAN_BLESS_EXAMPLES=1 cargo test --test service examples` to rewrite the answer
//! files from the service (rounded), then copy them into `openapi.yaml` (the contract test
//! names any copy that differs).

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use axum::Router;
use axum::http::StatusCode;
use serde_json::{Map, Value, json};

use crate::common::*;

/// Largest difference between a documented and a real number (the examples are rounded
/// to four decimals).
const TOLERANCE: f64 = 1e-4;

/// Keys whose values change from run to run: compared by shape only.
const TIMINGS: [&str; 2] = ["timing_us", "timing_ms"];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("api/examples")
        .join(name)
}

fn example(name: &str) -> Value {
    let text = std::fs::read_to_string(path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn is_id(v: &Value) -> bool {
    v.as_str()
        .is_some_and(|s| s.len() == 32 && s.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// The differences between the documented value `doc` and the real one, at `at`.
fn differences(doc: &Value, real: &Value, at: &str, out: &mut Vec<String>) {
    match (doc, real) {
        (Value::Object(d), Value::Object(r)) => {
            let dk: BTreeSet<&String> = d.keys().collect();
            let rk: BTreeSet<&String> = r.keys().collect();
            if dk != rk {
                out.push(format!("{at}: keys {dk:?} documented, {rk:?} answered"));
            }
            for (k, dv) in d {
                let Some(rv) = r.get(k) else { continue };
                let at = format!("{at}.{k}");
                if TIMINGS.contains(&k.as_str()) {
                    // The stages are stable, their times are not.
                    match (dv.as_object(), rv.as_object()) {
                        (Some(d), Some(r)) if d.keys().eq(r.keys()) => {}
                        _ => out.push(format!("{at}: stages {dv} documented, {rv} answered")),
                    }
                } else if k == "scene_id" {
                    if !(is_id(dv) && is_id(rv)) {
                        out.push(format!("{at}: {dv} / {rv}: not 32 hex digits"));
                    }
                } else {
                    differences(dv, rv, &at, out);
                }
            }
        }
        (Value::Array(d), Value::Array(r)) => {
            if d.len() != r.len() {
                out.push(format!(
                    "{at}: {} items documented, {} answered",
                    d.len(),
                    r.len()
                ));
            }
            for (i, (dv, rv)) in d.iter().zip(r).enumerate() {
                differences(dv, rv, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Number(d), Value::Number(r)) => {
            let exact = d.is_f64() == r.is_f64() && !d.is_f64();
            let (x, y) = (d.as_f64().unwrap(), r.as_f64().unwrap());
            if (exact && d != r) || (!exact && (x - y).abs() > TOLERANCE) {
                out.push(format!("{at}: {d} documented, {r} answered"));
            }
        }
        (Value::String(d), Value::String(r)) => {
            if without_ids(d) != without_ids(r) {
                out.push(format!("{at}: {doc} documented, {real} answered"));
            }
        }
        _ => {
            if doc != real {
                out.push(format!("{at}: {doc} documented, {real} answered"));
            }
        }
    }
}

/// `s` with every run of exactly 32 hex digits (a scene id in a message) replaced by `<id>`.
fn without_ids(s: &str) -> String {
    let mut out = String::new();
    let mut run = String::new();
    for c in s.chars().chain(std::iter::once(' ')) {
        if c.is_ascii_hexdigit() {
            run.push(c);
            continue;
        }
        out.push_str(if run.len() == 32 { "<id>" } else { &run });
        run.clear();
        out.push(c);
    }
    out.pop();
    out
}

/// `real` with every non-integer rounded to four decimals (what the examples show), but
/// for scene definitions.
fn rounded(v: &Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = (n.as_f64().unwrap() * 1e4).round() / 1e4;
            json!(x)
        }
        Value::Array(a) => Value::Array(a.iter().map(rounded).collect()),
        // A scene definition is shown exactly: it can be posted again.
        Value::Object(m) => Value::Object(
            m.iter()
                .map(|(k, v)| (k.clone(), if k == "scene" { v.clone() } else { rounded(v) }))
                .collect::<Map<_, _>>(),
        ),
        _ => v.clone(),
    }
}

/// Keys written first, in this order, by [`pretty`] (the rest follow alphabetically): the
/// order the service writes them in, which a parsed `Value` does not keep.
const KEY_ORDER: [&str; 20] = [
    "type",
    "title",
    "status",
    "scene_id",
    "cache",
    "method",
    "detail",
    "code",
    "field",
    "retry_after_s",
    "error",
    "path",
    "waypoints",
    "joints",
    "position",
    "results",
    "stats",
    "robot",
    "obstacles",
    "roadmap",
];

/// JSON with two-space indentation, arrays of scalars on one line.
fn pretty(v: &Value, indent: usize, out: &mut String) {
    let pad = |n: usize| "  ".repeat(n);
    match v {
        Value::Object(m) if !m.is_empty() => {
            let rank = |k: &str| {
                KEY_ORDER
                    .iter()
                    .position(|o| *o == k)
                    .unwrap_or(KEY_ORDER.len())
            };
            let mut entries: Vec<(&String, &Value)> = m.iter().collect();
            entries.sort_by(|a, b| rank(a.0).cmp(&rank(b.0)).then(a.0.cmp(b.0)));
            out.push_str("{\n");
            for (i, (k, v)) in entries.into_iter().enumerate() {
                out.push_str(&pad(indent + 1));
                out.push_str(&serde_json::to_string(k).unwrap());
                out.push_str(": ");
                pretty(v, indent + 1, out);
                out.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(indent));
            out.push('}');
        }
        Value::Array(a) if a.iter().any(|v| v.is_object() || v.is_array()) => {
            out.push_str("[\n");
            for (i, v) in a.iter().enumerate() {
                out.push_str(&pad(indent + 1));
                pretty(v, indent + 1, out);
                out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(indent));
            out.push(']');
        }
        Value::Array(a) => {
            let items: Vec<String> = a.iter().map(|v| v.to_string()).collect();
            out.push_str(&format!("[{}]", items.join(", ")));
        }
        _ => out.push_str(&v.to_string()),
    }
}

/// Checks one answer against its documenting file (or, blessing, rewrites the file).
fn check(file: &str, reply: &Reply, status: StatusCode, failures: &mut Vec<String>) {
    if reply.status != status {
        failures.push(format!(
            "{file}: status {} answered, {status} expected: {}",
            reply.status, reply.body
        ));
        return;
    }
    let mut out = Vec::new();
    differences(&example(file), &reply.body, "", &mut out);
    if !out.is_empty() && std::env::var_os("ARMPLAN_BLESS_EXAMPLES").is_some() {
        let mut text = String::new();
        pretty(&rounded(&reply.body), 0, &mut text);
        text.push('\n');
        std::fs::write(path(file), text).unwrap();
        return;
    }
    if !out.is_empty() {
        let mut real = String::new();
        pretty(&rounded(&reply.body), 0, &mut real);
        failures.push(format!(
            "{file} is not what the service answers:\n  {}\nthe answer:\n{real}",
            out.join("\n  ")
        ));
    }
}

/// Polls `GET /v1/scenes/{id}` until its status is not `building`.
/// The scene's state once it is no longer building and, when ready, once its tables
/// (computed in the background) are too: the examples document answers from the tables.
async fn settled(app: &Router, id: &str) -> Value {
    let deadline = Instant::now() + Duration::from_secs(600);
    loop {
        let r = call(app, "GET", &format!("/v1/scenes/{id}"), None).await;
        assert_eq!(r.status, StatusCode::OK, "{:?}", r.body);
        let tabled = r.body["stats"]["table_bytes"].as_u64() > Some(0);
        if r.body["status"] == "failed" || (r.body["status"] == "ready" && tabled) {
            return r.body;
        }
        assert!(Instant::now() < deadline, "{id} still building");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test]
async fn every_example_answer_is_the_services_answer_to_its_example_request() {
    let (app, _) = service(config(None));
    let mut failures = Vec::new();
    let post = |uri: &'static str, body: Value| {
        let app = app.clone();
        async move { call(&app, "POST", uri, Some(&body)).await }
    };

    let r = call(&app, "GET", "/healthz", None).await;
    check("response-healthz.json", &r, StatusCode::OK, &mut failures);

    // Prepare the paper's scene; while it builds, a second scene waits for the build slot.
    let r = post("/v1/scenes", example("paper-scene.json")).await;
    check(
        "response-scene-building.json",
        &r,
        StatusCode::ACCEPTED,
        &mut failures,
    );
    let paper_id = r.body["scene_id"].as_str().unwrap().to_owned();

    let r = post("/v1/scenes", example("scene-ur5.json")).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{:?}", r.body);
    let ur5_id = r.body["scene_id"].as_str().unwrap().to_owned();
    let r = call(&app, "GET", &format!("/v1/scenes/{ur5_id}"), None).await;
    check(
        "response-scene-get-building.json",
        &r,
        StatusCode::OK,
        &mut failures,
    );
    let joints = json!({"joints": [0.0, -1.0, 1.0, 0.0, 1.0, 0.0]});
    let r = post(
        "/v1/plan",
        json!({"scene_id": ur5_id, "start": joints, "goal": {"position": [0.4, -0.2, 0.3]},
               "options": {"wait_ms": 100}}),
    )
    .await;
    check(
        "response-problem-build-timeout.json",
        &r,
        StatusCode::SERVICE_UNAVAILABLE,
        &mut failures,
    );
    let r = call(&app, "DELETE", &format!("/v1/scenes/{ur5_id}"), None).await;
    assert_eq!(r.status, StatusCode::NO_CONTENT, "{:?}", r.body);

    let mut bad = example("plan-paper.json");
    bad["scene"]["obstacles"][0]["size"][1] = json!(-13);
    let r = post("/v1/plan", bad).await;
    check(
        "response-problem.json",
        &r,
        StatusCode::UNPROCESSABLE_ENTITY,
        &mut failures,
    );

    // The paper's scene, ready.
    assert_eq!(settled(&app, &paper_id).await["status"], "ready");
    let r = post("/v1/scenes", example("paper-scene.json")).await;
    check(
        "response-scene-ready.json",
        &r,
        StatusCode::OK,
        &mut failures,
    );
    let r = call(&app, "GET", &format!("/v1/scenes/{paper_id}"), None).await;
    check(
        "response-scene-get-ready.json",
        &r,
        StatusCode::OK,
        &mut failures,
    );

    // Plans on it (inline: the same scene, so a hit).
    let r = post("/v1/plan", example("plan-paper.json")).await;
    check("response-plan.json", &r, StatusCode::OK, &mut failures);
    let r = post("/v1/plan", example("plan-joints-to-position.json")).await;
    assert_eq!(r.status, StatusCode::OK, "{:?}", r.body);
    assert_eq!(r.body["status"], "found", "{:?}", r.body);
    let r = post("/v1/plan/batch", example("batch.json")).await;
    check("response-batch.json", &r, StatusCode::OK, &mut failures);
    let r = call(
        &app,
        "GET",
        &format!("/v1/scenes/{paper_id}/roadmap?limit=3"),
        None,
    )
    .await;
    check("response-roadmap.json", &r, StatusCode::OK, &mut failures);

    // No path: the fence scene, built for this request.
    let r = post("/v1/plan", example("plan-no-path.json")).await;
    check(
        "response-plan-no-path.json",
        &r,
        StatusCode::OK,
        &mut failures,
    );

    // Kinematics.
    let r = post("/v1/fk", example("fk.json")).await;
    check("response-fk.json", &r, StatusCode::OK, &mut failures);
    let r = post("/v1/ik", example("ik.json")).await;
    check("response-ik.json", &r, StatusCode::OK, &mut failures);

    // A scene whose build fails (a floor above the arm's base): its status once settled.
    let failing = example("response-scene-get-failed.json")["scene"].clone();
    let r = post("/v1/scenes", failing).await;
    assert_eq!(r.status, StatusCode::ACCEPTED, "{:?}", r.body);
    let id = r.body["scene_id"].as_str().unwrap().to_owned();
    settled(&app, &id).await;
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    check(
        "response-scene-get-failed.json",
        &r,
        StatusCode::OK,
        &mut failures,
    );

    // Readiness once every build has ended: the paper's scene and the fence scene.
    let deadline = Instant::now() + Duration::from_secs(60);
    let r = loop {
        let r = call(&app, "GET", "/readyz", None).await;
        if r.body["builds_running"] == 0 || Instant::now() > deadline {
            break r;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    check("response-readyz.json", &r, StatusCode::OK, &mut failures);

    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
