//! `GET /healthz` (liveness: always `200`, never waits on work) and `GET /readyz`
//! (readiness: `503 not_ready` once shutdown has begun).

use armplan_api::{Health, Readiness, ReadyStatus};
use axum::extract::State;
use axum::http::StatusCode;

use crate::AppState;
use crate::extract::Json;

pub(super) async fn healthz() -> Json<Health> {
    Json(Health::default())
}

pub(super) async fn readyz(State(state): State<AppState>) -> (StatusCode, Json<Readiness>) {
    let ready = !state.shutting_down();
    let body = Readiness {
        status: if ready {
            ReadyStatus::Ready
        } else {
            ReadyStatus::NotReady
        },
        scenes_ready: state.scenes().ready_count(),
        builds_running: state.scenes().builds_running(),
    };
    let status = if ready {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (status, Json(body))
}
