//! Helpers shared by the service tests: apps over temporary data directories, requests
//! through `oneshot`, the paper scene at a chosen sample count, and an independent
//! re-check of every returned path.

use std::path::Path;

use armplan::AppState;
use armplan::config::Config;
use axum::Router;
use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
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

/// The paper's scene (robot, box) with `samples` samples.
pub fn paper(samples: usize) -> Value {
    json!({
        "robot": "pi-5dof",
        "obstacles": [{"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}],
        "roadmap": {"samples": samples, "seed": 1}
    })
}

/// The paper's start configuration.
pub fn paper_start() -> Value {
    json!({"joints": [1.11, 1.23, -0.13, -4.07, 0.0]})
}

/// The paper's goal configuration.
pub fn paper_goal() -> Value {
    json!({"joints": [1.57, 1.02, -1.82, -1.82, 0.0]})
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

/// Re-checks a returned path against `scene` with the core's checker (not the planner):
/// at least two waypoints, each within limits and collision-free, each motion between
/// consecutive waypoints certified, and each reported position the waypoint's FK.
pub fn check_path(scene: &Value, path: &Value) {
    let wire: armplan_api::Scene = serde_json::from_value(scene.clone()).unwrap();
    let input =
        armplan::convert::scene(&wire, "", &armplan::config::Limits::default(), u64::MAX).unwrap();
    let checker = input.scene.checker().unwrap();
    let robot = checker.robot();
    let waypoints = path["waypoints"].as_array().expect("waypoints");
    assert!(waypoints.len() >= 2, "a path has at least two waypoints");
    let joints: Vec<Vec<f64>> = waypoints
        .iter()
        .map(|w| serde_json::from_value(w["joints"].clone()).unwrap())
        .collect();
    for (w, q) in waypoints.iter().zip(&joints) {
        assert!(robot.within_limits(q), "waypoint out of limits: {q:?}");
        assert!(checker.is_valid(q), "waypoint in collision: {q:?}");
        let p: [f64; 3] = serde_json::from_value(w["position"].clone()).unwrap();
        let e = robot.end_effector(q);
        assert!((e - armplan_core::math::Point3::from(p)).norm() < 1e-9);
    }
    for pair in joints.windows(2) {
        assert!(
            checker.check_motion(&pair[0], &pair[1]),
            "motion {:?} -> {:?} collides",
            pair[0],
            pair[1]
        );
    }
}

/// One HTTP/1.1 request on a fresh connection; the status and the body.
pub async fn http(
    addr: std::net::SocketAddr,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> (u16, String) {
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).await.unwrap();
    stream.write_all(body.as_bytes()).await.unwrap();
    let mut out = Vec::new();
    stream.read_to_end(&mut out).await.unwrap();
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let body = text
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_owned();
    (status, body)
}
