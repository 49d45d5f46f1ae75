//! `POST /v1/trajectory`: times a given path on a scene, without planning. The path's
//! waypoints are checked (limits, collision), its straight motions and the blends the
//! trajectory sweeps are certified as a plan's are, on the bounded blocking pool.

use std::time::Instant;

use armplan_api::{ProblemCode, TrajectoryRequest, TrajectoryResponse};
use armplan_core::collision::CollisionChecker;
use armplan_core::planner::{Timed, time_path};
use armplan_core::robot::JointsError;
use axum::extract::State;

use crate::AppState;
use crate::convert;
use crate::convert::policy::{DEFAULT_WAIT_MS, within};
use crate::convert::trajectory::TrajectoryAsk;
use crate::error::{Error, Result};
use crate::extract::Json;

/// The most waypoints a given path may have.
pub const MAX_WAYPOINTS: usize = 10_000;

/// Where the settings sit in this route's body.
const AT: &str = "trajectory";

pub(super) async fn trajectory(
    State(state): State<AppState>,
    Json(req): Json<TrajectoryRequest>,
) -> Result<Json<TrajectoryResponse>> {
    let limits = &state.config().limits;
    if req.waypoints.is_empty() {
        return Err(Error::field(
            ProblemCode::InvalidRequest,
            "waypoints",
            "a path needs at least one waypoint",
        ));
    }
    if req.waypoints.len() > MAX_WAYPOINTS {
        return Err(Error::limit(
            "waypoints",
            format!(
                "{} waypoints; this service times at most {MAX_WAYPOINTS}",
                req.waypoints.len()
            ),
        ));
    }
    let ask = convert::trajectory::settings_at(AT, &req.trajectory.clone().unwrap_or_default())?;
    let wait_ms = within(
        "wait_ms",
        req.wait_ms.unwrap_or(DEFAULT_WAIT_MS.min(limits.wait_ms)),
        limits.wait_ms,
        "ms",
    )?;
    let scene = convert::scene_ref(&req.scene_id, &req.scene)?;
    let (prepared, cache) = state
        .prepared(scene, std::time::Duration::from_millis(wait_ms))
        .await?;
    let robot = prepared.scene().robot().clone();
    for (i, q) in req.waypoints.iter().enumerate() {
        robot.check_joints(q).map_err(|e| joints_error(i, &e))?;
    }
    let bounds = convert::trajectory::limits(&ask, &robot)?;
    let waypoints = req.waypoints;
    let (timed, us) = {
        let (ask, bounds) = (ask.clone(), bounds.clone());
        let prepared = prepared.clone();
        state
            .plans()
            .run(move || {
                let checker = prepared.checker();
                // A lone waypoint has no motion to check: check it here (and every other
                // one, so the error names the waypoint, not the motion after it).
                if let Some(i) = waypoints.iter().position(|q| !checker.is_valid(q)) {
                    return (
                        Err(Error::field(
                            ProblemCode::PathInvalid,
                            format!("waypoints[{i}]"),
                            format!(
                                "waypoint {i} is in collision (link radii and margin included)"
                            ),
                        )),
                        0.0,
                    );
                }
                time_waypoints(checker, &waypoints, &ask, &bounds)
            })
            .await?
    };
    let timed = timed?;
    Ok(Json(TrajectoryResponse {
        scene_id: prepared.scene().hash().id(),
        cache,
        trajectory: convert::trajectory::timed(&timed, &robot, &bounds),
        timing_us: us.round() as u64,
    }))
}

/// Times `waypoints` (joint vectors of `checker`'s robot) with the settings `ask` and the
/// limits `bounds`, certifying what the trajectory sweeps: the net joint change checked
/// against the points bound before integrating, the points bound again after. The one
/// way both `POST /v1/trajectory` and a plan's `options.trajectory` time a path. Also
/// returns the microseconds it took.
///
/// # Errors
/// The refusals of [`convert::trajectory::plausible`], [`convert::trajectory::error`] and
/// [`convert::trajectory::within_points`], named under `ask.at`.
pub(super) fn time_waypoints(
    checker: &CollisionChecker,
    waypoints: &[Vec<f64>],
    ask: &TrajectoryAsk,
    bounds: &(Vec<f64>, Vec<f64>),
) -> (Result<Timed>, f64) {
    let started = Instant::now();
    let timed = convert::trajectory::plausible(ask.at, waypoints, &bounds.0, ask.options.dt)
        .and_then(|()| {
            time_path(checker, waypoints, &bounds.0, &bounds.1, &ask.options)
                .map_err(|e| convert::trajectory::error(ask.at, &e))
        })
        .and_then(|t| convert::trajectory::within_points(ask.at, &t).map(|()| t));
    (timed, started.elapsed().as_secs_f64() * 1e6)
}

/// A waypoint that is not a joint vector of the robot within its limits.
fn joints_error(i: usize, e: &JointsError) -> Error {
    match e {
        JointsError::WrongLength { .. } => Error::field(
            ProblemCode::InvalidJoints,
            format!("waypoints[{i}]"),
            format!("waypoints[{i}]: {e}"),
        ),
        JointsError::NotFinite { index } => Error::field(
            ProblemCode::InvalidJoints,
            format!("waypoints[{i}][{index}]"),
            format!("waypoints[{i}]: {e}"),
        ),
        JointsError::OutOfLimits { index, .. } => Error::field(
            ProblemCode::PathInvalid,
            format!("waypoints[{i}][{index}]"),
            format!("waypoint {i} is out of limits: {e}"),
        ),
    }
}
