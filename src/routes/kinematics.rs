//! `POST /v1/fk` and `POST /v1/ik`: kinematics of any supported arm, no scene needed.
//! FK is microseconds and runs inline; IK may run several damped-least-squares solves
//! (milliseconds) and so runs on the bounded blocking pool.

use armplan_api::{FkRequest, FkResponse, IkRequest, IkResponse};
use axum::extract::State;

use crate::AppState;
use crate::convert;
use crate::error::Result;
use crate::extract::Json;

pub(super) async fn fk(Json(req): Json<FkRequest>) -> Result<Json<FkResponse>> {
    convert::fk(&req).map(Json)
}

pub(super) async fn ik(
    State(state): State<AppState>,
    Json(req): Json<IkRequest>,
) -> Result<Json<IkResponse>> {
    state
        .plans()
        .run(move || convert::ik(&req))
        .await?
        .map(Json)
}
