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
mod trajectory;
pub mod web;

use armplan_api::ProblemCode;
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{Method, Uri};
use axum::response::IntoResponse;
use axum::routing::{get, post};

use crate::AppState;
use crate::error::Error;
use crate::extract::BodyPolicy;

/// Every route: `(method, path pattern)`.
pub const ROUTES: &[(&str, &str)] = &[
    ("GET", "/v1/scenes"),
    ("POST", "/v1/scenes"),
    ("GET", "/v1/scenes/{scene_id}"),
    ("PATCH", "/v1/scenes/{scene_id}"),
    ("DELETE", "/v1/scenes/{scene_id}"),
    ("GET", "/v1/scenes/{scene_id}/roadmap"),
    ("GET", "/v1/scenes/{scene_id}/robot"),
    ("POST", "/v1/plan"),
    ("POST", "/v1/plan/batch"),
    ("POST", "/v1/trajectory"),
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
    let routes = Router::new()
        .route("/v1/scenes", post(scenes::create).get(scenes::list))
        .route(
            "/v1/scenes/{scene_id}",
            get(scenes::status)
                .patch(scenes::patch)
                .delete(scenes::delete),
        )
        .route("/v1/scenes/{scene_id}/roadmap", get(scenes::roadmap))
        .route("/v1/scenes/{scene_id}/robot", get(scenes::robot))
        .route("/v1/plan", post(plan::plan))
        .route("/v1/plan/batch", post(plan::batch))
        .route("/v1/trajectory", post(trajectory::trajectory))
        .route("/v1/fk", post(kinematics::fk))
        .route("/v1/ik", post(kinematics::ik))
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(metrics::metrics))
        .merge(web::router());
    layered(routes, state)
}

/// `routes` with the service's fallbacks and request layers, outermost first:
/// - [`crate::telemetry::observe`]: request id, span, metrics, the request's log line;
/// - panic catching: a handler's panic is a `500 internal` answered (and logged) inside
///   the request's span, so it carries `x-request-id` and is counted like any answer;
/// - the body policy ([`BodyPolicy`]: size limit, also from `Content-Length`, and read
///   deadline) and axum's streaming body limit.
///
/// [`router`] is this over the service's routes; tests wrap routes of their own (one that
/// panics, say) to check the layers.
pub fn layered(routes: Router<AppState>, state: AppState) -> Router {
    let policy = BodyPolicy {
        max_bytes: state.config().limits.body_bytes,
        read_timeout: state.config().http.body_read,
    };
    routes
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(policy.max_bytes))
        .layer(axum::Extension(policy))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(panicked))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            crate::telemetry::observe,
        ))
        .with_state(state)
}

/// The answer to a handler's panic (logged with its message by [`Error`]).
fn panicked(payload: Box<dyn std::any::Any + Send>) -> axum::response::Response {
    let message = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_owned());
    Error::internal(format!("a handler panicked: {message}")).into_response()
}

async fn not_found(method: Method, uri: Uri) -> Error {
    Error::client(
        ProblemCode::NotFound,
        format!("no route for {method} {}", uri.path()),
    )
}

async fn method_not_allowed(method: Method, uri: Uri) -> axum::response::Response {
    let allowed = allowed_methods(uri.path()).join(", ");
    let detail = if allowed.is_empty() {
        format!("{} does not accept {method}", uri.path())
    } else {
        format!(
            "{} does not accept {method}; it accepts {allowed}",
            uri.path()
        )
    };
    let mut response = Error::client(ProblemCode::MethodNotAllowed, detail).into_response();
    if let Ok(v) = axum::http::HeaderValue::from_str(&allowed) {
        response.headers_mut().insert(axum::http::header::ALLOW, v);
    }
    response
}

/// The methods [`ROUTES`] has for `path` (a `{param}` matches any one segment; `GET`
/// implies `HEAD`). Linear in the number of routes.
fn allowed_methods(path: &str) -> Vec<&'static str> {
    // "/" has no segments, "/v1/plan" two; a trailing slash adds none.
    let split =
        |p: &'static str| -> Vec<&'static str> { p.split('/').filter(|s| !s.is_empty()).collect() };
    let segments: Vec<&str> = path.split('/').filter(|s| !s.is_empty()).collect();
    let mut methods = Vec::new();
    for (method, pattern) in ROUTES {
        let pat = split(pattern);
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

#[cfg(test)]
mod tests {
    use super::allowed_methods;

    #[test]
    fn allowed_methods_of_every_kind_of_path() {
        assert_eq!(allowed_methods("/"), ["GET", "HEAD"]);
        assert_eq!(allowed_methods("/v1/plan"), ["POST"]);
        assert_eq!(allowed_methods("/v1/plan/"), ["POST"]);
        assert_eq!(
            allowed_methods("/v1/scenes/abc"),
            ["GET", "HEAD", "PATCH", "DELETE"]
        );
        assert_eq!(allowed_methods("/assets/x.js"), ["GET", "HEAD"]);
        assert!(allowed_methods("/nothing/here/at/all").is_empty());
    }
}
