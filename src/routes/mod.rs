//! The HTTP routes, one module per resource, and the router that joins them.
//!
//! [`router`] is the whole service; [`ROUTES`] lists its `(method, path)` pairs, the set
//! that `openapi.yaml`'s paths must equal (the contract test checks both directions, and
//! that every listed pair is really routed).

mod health;
mod kinematics;
mod metrics;
mod plan;
mod scenes;
pub mod web;

use armplan_api::ProblemCode;
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{Method, Uri};
use axum::response::IntoResponse;
use axum::routing::{get, post};

use crate::AppState;
use crate::error::Error;

/// Every route: `(method, path pattern)`.
pub const ROUTES: &[(&str, &str)] = &[
    ("GET", "/v1/scenes"),
    ("POST", "/v1/scenes"),
    ("GET", "/v1/scenes/{scene_id}"),
    ("DELETE", "/v1/scenes/{scene_id}"),
    ("GET", "/v1/scenes/{scene_id}/roadmap"),
    ("POST", "/v1/plan"),
    ("POST", "/v1/plan/batch"),
    ("POST", "/v1/fk"),
    ("POST", "/v1/ik"),
    ("GET", "/healthz"),
    ("GET", "/readyz"),
    ("GET", "/metrics"),
    ("GET", "/"),
    ("GET", "/assets/{file}"),
];

/// The service's router over `state`.
pub fn router(state: AppState) -> Router {
    let body_limit = state.config().limits.body_bytes;
    Router::new()
        .route("/v1/scenes", post(scenes::create).get(scenes::list))
        .route(
            "/v1/scenes/{scene_id}",
            get(scenes::status).delete(scenes::delete),
        )
        .route("/v1/scenes/{scene_id}/roadmap", get(scenes::roadmap))
        .route("/v1/plan", post(plan::plan))
        .route("/v1/plan/batch", post(plan::batch))
        .route("/v1/fk", post(kinematics::fk))
        .route("/v1/ik", post(kinematics::ik))
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(metrics::metrics))
        .merge(web::router())
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            crate::telemetry::observe,
        ))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(
            |_: Box<dyn std::any::Any + Send>| {
                Error::internal("a handler panicked").into_response()
            },
        ))
        .with_state(state)
}

async fn not_found(method: Method, uri: Uri) -> Error {
    Error::client(
        ProblemCode::NotFound,
        format!("no route for {method} {}", uri.path()),
    )
}

async fn method_not_allowed(method: Method, uri: Uri) -> axum::response::Response {
    let allowed = allowed_methods(uri.path());
    let mut response = Error::client(
        ProblemCode::MethodNotAllowed,
        format!(
            "{} does not accept {method}; it accepts {}",
            uri.path(),
            allowed.join(", ")
        ),
    )
    .into_response();
    if let Ok(v) = axum::http::HeaderValue::from_str(&allowed.join(", ")) {
        response.headers_mut().insert(axum::http::header::ALLOW, v);
    }
    response
}

/// The methods [`ROUTES`] has for `path` (a `{param}` matches any one segment; `GET`
/// implies `HEAD`).
fn allowed_methods(path: &str) -> Vec<&'static str> {
    let segments: Vec<&str> = path.trim_end_matches('/').split('/').collect();
    let mut methods = Vec::new();
    for (method, pattern) in ROUTES {
        let pat: Vec<&str> = pattern.split('/').collect();
        let matches = pat.len() == segments.len()
            && pat
                .iter()
                .zip(&segments)
                .all(|(p, s)| p.starts_with('{') || p == s);
        if matches {
            methods.push(*method);
            if *method == "GET" {
                methods.push("HEAD");
            }
        }
    }
    methods
}
