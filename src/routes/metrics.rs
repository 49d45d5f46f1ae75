//! `GET /metrics`: the Prometheus text exposition.

use std::fmt::Write;

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;

use crate::AppState;

pub(super) async fn metrics(State(state): State<AppState>) -> impl IntoResponse {
    let mut text = state.metrics().render();
    // Gauges of work in progress, read from the pools themselves.
    let _ = write!(
        text,
        "# HELP armplan_pool_in_flight Plans, IK and exports admitted and not finished \
         (running or queued; abandoned work counts until it has stopped).\n\
         # TYPE armplan_pool_in_flight gauge\n\
         armplan_pool_in_flight{{pool=\"plan\"}} {}\n\
         # HELP armplan_builds_in_flight Scene preparations admitted and not finished.\n\
         # TYPE armplan_builds_in_flight gauge\n\
         armplan_builds_in_flight {}\n",
        state.plans().in_flight(),
        state.scenes().builds_pending()
    );
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        text,
    )
}
