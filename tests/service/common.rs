//! Helpers shared by the service tests: apps over temporary data directories, requests
//! through `oneshot`, the paper scene at a chosen sample count (the test kit's fixtures),
//! and the test kit's independent oracle for every returned path.

use std::path::Path;

use armplan::AppState;
use armplan::config::Config;
use armplan_testkit::{fixtures, oracle};
use axum::Router;
use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tower::ServiceExt;

/// Samples of the small paper scenes most tests use (fast builds).
pub const SMALL: usize = 300;

/// The default configuration over `dir` (or memory only).
pub fn config(dir: Option<&Path>) -> Config {
    Config {
        data_dir: dir.map(Path::to_owned),
        ..Config::default()
    }
}

/// An app and its state.
pub fn service(config: Config) -> (Router, AppState) {
    let state = AppState::new(config);
    (armplan::app(state.clone()), state)
}

/// The paper's scene (robot, box) with `samples` samples (the test kit's fixture).
pub fn paper(samples: usize) -> Value {
    fixtures::paper(samples)
}

/// The paper's start configuration.
pub fn paper_start() -> Value {
    fixtures::paper_start()
}

/// The paper's goal configuration.
pub fn paper_goal() -> Value {
    fixtures::paper_goal()
}

/// A response: status, headers, body (JSON when it parses, else a string).
pub struct Reply {
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub body: Value,
}

impl Reply {
    /// The problem code of an error body.
    pub fn code(&self) -> &str {
        self.body["code"].as_str().unwrap_or("")
    }

    /// The field of an error body.
    pub fn field(&self) -> &str {
        self.body["field"].as_str().unwrap_or("")
    }
}

/// Sends a request with a JSON body (or none).
pub async fn call(app: &Router, method: &str, uri: &str, body: Option<&Value>) -> Reply {
    let mut req = Request::builder().method(method).uri(uri);
    let body = match body {
        Some(v) => {
            req = req.header("content-type", "application/json");
            Body::from(serde_json::to_vec(v).unwrap())
        }
        None => Body::empty(),
    };
    send(app, req.body(body).unwrap()).await
}

/// Sends a prepared request.
pub async fn send(app: &Router, req: Request<Body>) -> Reply {
    let res = app.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let headers = res.headers().clone();
    let bytes = res.into_body().collect().await.unwrap().to_bytes();
    let body = serde_json::from_slice(&bytes)
        .unwrap_or_else(|_| Value::String(String::from_utf8_lossy(&bytes).into_owned()));
    Reply {
        status,
        headers,
        body,
    }
}

/// `POST /v1/plan` with an inline scene.
pub fn plan_body(scene: &Value, start: &Value, goal: &Value) -> Value {
    json!({"scene": scene, "start": start, "goal": goal})
}

/// `POST /v1/plan` of the paper's start and goal on `scene` (inline).
pub async fn plan_paper_query(app: &Router, scene: &Value) -> Reply {
    call(
        app,
        "POST",
        "/v1/plan",
        Some(&plan_body(scene, &paper_start(), &paper_goal())),
    )
    .await
}

/// Re-checks a returned path against `scene` with the test kit's independent dense
/// oracle (`armplan_testkit::oracle`: its own FK from the DH table, its own distances, no
/// code of the core): at least two waypoints within limits, each reported position the
/// waypoint's FK, and every segment sampled every 0.005 rad collision-free.
pub fn check_path(scene: &Value, path: &Value) {
    oracle::assert_path(scene, path);
}

/// As [`check_path`], and the path runs from `start` to `goal` (joints, or a position
/// within `tolerance`).
pub fn check_query_path(scene: &Value, path: &Value, start: &Value, goal: &Value, tolerance: f64) {
    let oracle = oracle::Oracle::new(scene).expect("the oracle reads the scene");
    if let Err(e) = oracle.verify_query(path, start, goal, tolerance) {
        panic!("the oracle rejects the path: {e}\npath: {path}");
    }
}

/// One HTTP/1.1 request on a fresh connection (the test kit's client); the status and
/// the body.
pub async fn http(
    addr: std::net::SocketAddr,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> (u16, String) {
    let a = armplan_testkit::http::request(addr, method, path, body)
        .await
        .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
    (a.status, a.text())
}
