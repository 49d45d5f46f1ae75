//! `POST /v1/fk` and `POST /v1/ik`: kinematics of any supported arm, no scene needed.
//! FK is microseconds and runs inline; IK may run several damped-least-squares solves
//! (milliseconds) and so runs on the bounded blocking pool.

use armplan_api::{FkRequest, FkResponse, IkRequest, IkResponse};
use axum::extract::State;

use crate::AppState;
use crate::convert;
use crate::error::Result;
use crate::extract::Json;

pub(super) async fn fk(
    State(state): State<AppState>,
    Json(req): Json<FkRequest>,
) -> Result<Json<FkResponse>> {
    convert::fk(&req, &state.config().limits).map(Json)
}

pub(super) async fn ik(
    State(state): State<AppState>,
    Json(req): Json<IkRequest>,
) -> Result<Json<IkResponse>> {
    let limits = state.config().limits.clone();
    state
        .plans()
        .run(move || convert::ik(&req, &limits))
        .await?
        .map(Json)
}
