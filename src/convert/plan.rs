//! Plans on the wire: endpoints and options in, the planner's typed outcome out.

use std::time::Duration;

use armplan_api as wire;
use armplan_api::ProblemCode;
use armplan_core as core;
use core::math::Short;
use core::planner::{EndpointError, Method, PlanOutcome, PlanStatus};
use core::robot::JointsError;
use core::robot::ik::PoseError;

use super::policy::{DEFAULT_TIMEOUT_MS, DEFAULT_WAIT_MS, MIN_STEP, too_large_position, within};
use crate::config::Limits;
use crate::error::Error;

/// A wire endpoint as the planner's.
pub fn endpoint(e: &wire::Endpoint) -> core::planner::Endpoint {
    match e {
        wire::Endpoint::Joints { joints } => core::planner::Endpoint::Joints(joints.clone()),
        wire::Endpoint::Position {
            position,
            phi,
            elbow,
            shoulder,
        } => core::planner::Endpoint::Position {
            point: *position,
            phi: *phi,
            elbow: elbow.map(core_elbow),
            shoulder: shoulder.map(core_shoulder),
        },
        wire::Endpoint::Pose { pose, tolerance } => {
            let default = core::robot::ik::PoseTolerance::default();
            let tolerance = tolerance.clone().unwrap_or_default();
            core::planner::Endpoint::Pose {
                position: pose.position,
                orientation: pose.orientation,
                tolerance: core::robot::ik::PoseTolerance {
                    position: tolerance.position.unwrap_or(default.position),
                    angle: tolerance.angle.unwrap_or(default.angle),
                },
            }
        }
    }
}

pub(super) fn core_elbow(e: wire::Elbow) -> core::robot::ik::Elbow {
    match e {
        wire::Elbow::Up => core::robot::ik::Elbow::Up,
        wire::Elbow::Down => core::robot::ik::Elbow::Down,
    }
}

pub(super) fn core_shoulder(s: wire::Shoulder) -> core::robot::ik::Shoulder {
    match s {
        wire::Shoulder::Front => core::robot::ik::Shoulder::Front,
        wire::Shoulder::Back => core::robot::ik::Shoulder::Back,
    }
}

/// Plan options with defaults filled in, and the service's bounds applied.
#[derive(Clone, Debug)]
pub struct PlanSettings {
    /// The planner's options.
    pub options: core::planner::PlanOptions,
    /// How long to wait for the scene's build.
    pub wait: Duration,
    /// The planning deadline per query.
    pub timeout: Duration,
    /// The trajectory asked for, if any.
    pub trajectory: Option<super::trajectory::TrajectoryAsk>,
}

/// Validates plan options.
///
/// # Errors
/// `limit_exceeded` for `options.wait_ms` or `options.timeout_ms` over the service's
/// bounds, `invalid_params` for a `step` outside `[MIN_STEP, 2 pi]` and for the
/// scalars of `options.trajectory` ([`super::trajectory::ask`]).
pub fn plan_options(o: &wire::PlanOptions, limits: &Limits) -> Result<PlanSettings, Error> {
    let wait_ms = within(
        "options.wait_ms",
        o.wait_ms.unwrap_or(DEFAULT_WAIT_MS.min(limits.wait_ms)),
        limits.wait_ms,
        "ms",
    )?;
    let timeout_ms = within(
        "options.timeout_ms",
        o.timeout_ms
            .unwrap_or(DEFAULT_TIMEOUT_MS.min(limits.timeout_ms)),
        limits.timeout_ms,
        "ms",
    )?;
    let mut options = core::planner::PlanOptions::default();
    if let Some(step) = o.step {
        if !(MIN_STEP..=std::f64::consts::TAU).contains(&step) {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "options.step",
                format!(
                    "step must be in [{MIN_STEP}, 2 pi] radians, got {}",
                    Short(step)
                ),
            ));
        }
        options.step = step;
    }
    if let Some(optimize) = o.optimize {
        options.optimize = optimize;
    }
    if let Some(seed) = o.seed {
        options.seed = seed;
    }
    Ok(PlanSettings {
        options,
        wait: Duration::from_millis(wait_ms),
        timeout: Duration::from_millis(timeout_ms),
        trajectory: super::trajectory::ask(&o.trajectory)?,
    })
}

/// Where a plan request names its scene.
pub enum SceneRef<'a> {
    /// By id.
    Id(&'a str),
    /// Inline.
    Inline(&'a wire::Scene),
}

/// Exactly one of `scene_id` and `scene`.
///
/// # Errors
/// `invalid_request` when both or neither are given.
pub fn scene_ref<'a>(
    id: &'a Option<String>,
    scene: &'a Option<wire::Scene>,
) -> Result<SceneRef<'a>, Error> {
    match (id, scene) {
        (Some(id), None) => Ok(SceneRef::Id(id)),
        (None, Some(s)) => Ok(SceneRef::Inline(s)),
        (Some(_), Some(_)) => Err(Error::field(
            ProblemCode::InvalidRequest,
            "scene_id",
            "give either scene_id or scene, not both",
        )),
        (None, None) => Err(Error::client(
            ProblemCode::InvalidRequest,
            "give scene_id (a prepared scene) or scene (inline)",
        )),
    }
}

/// A planner outcome as a query result, or the problem with its start or goal.
///
/// `method` is the outcome's own ([`PlanStatus::method`]: the planner of the path, or the
/// last one tried). `timing_us.total` is the planner's; the caller sets the request's own
/// time (waiting for the build excluded) with [`wire::PlanTiming::close`], which books the
/// difference to `other`.
///
/// # Errors
/// `invalid_joints`, `invalid_position`, `start_invalid`, `goal_invalid`, `unreachable`,
/// `invalid_request` (IK hints for an arm without the analytic solver), naming the field
/// (`start.joints[2]`, `goal.position`, ...).
pub fn outcome(o: &PlanOutcome, timeout: Duration) -> Result<wire::QueryResult, Error> {
    let t = &o.timing;
    let us = |v: f64| v.max(0.0).round() as u64;
    let mut timing_us = wire::PlanTiming {
        connect: us(t.connect),
        table: us(t.table),
        local: us(t.local),
        optimize: us(t.optimize),
        refine: us(t.refine),
        shortcut: us(t.shortcut),
        verify: us(t.verify),
        ..wire::PlanTiming::default()
    };
    timing_us.close(us(t.total));
    match &o.status {
        PlanStatus::Found { method: m, path: p } => Ok(wire::QueryResult {
            status: wire::PlanStatus::Found,
            method: method(*m),
            path: Some(path(p)),
            trajectory: None,
            timing_us,
            detail: None,
        }),
        PlanStatus::NoPath { tried } => Ok(wire::QueryResult {
            status: wire::PlanStatus::NoPath,
            method: method(*tried),
            path: None,
            trajectory: None,
            timing_us,
            detail: Some(if o.stats.timed_out {
                format!(
                    "the planning deadline of {} ms passed before a path was found",
                    timeout.as_millis()
                )
            } else {
                match tried {
                    Method::Roadmap => "start and goal are not connected by the roadmap",
                    Method::Direct => {
                        "start and goal are not connected by the roadmap or the direct motion \
                         (the local planner is off)"
                    }
                    Method::Local => {
                        "start and goal are not connected by the roadmap, the direct motion or \
                         the local planner"
                    }
                }
                .to_owned()
            }),
        }),
        PlanStatus::InvalidStart(e) => Err(endpoint_error("start", e)),
        PlanStatus::InvalidGoal(e) => Err(endpoint_error("goal", e)),
    }
}

fn method(m: Method) -> wire::PlanMethod {
    match m {
        Method::Roadmap => wire::PlanMethod::Roadmap,
        Method::Direct => wire::PlanMethod::Direct,
        Method::Local => wire::PlanMethod::Local,
    }
}

/// The problem with a start (`which = "start"`) or goal.
pub fn endpoint_error(which: &str, e: &EndpointError) -> Error {
    let invalid = if which == "start" {
        ProblemCode::StartInvalid
    } else {
        ProblemCode::GoalInvalid
    };
    match e {
        EndpointError::Joints(j) => match j {
            JointsError::WrongLength { .. } => Error::field(
                ProblemCode::InvalidJoints,
                format!("{which}.joints"),
                format!("{which}: {j}"),
            ),
            JointsError::NotFinite { index } => Error::field(
                ProblemCode::InvalidJoints,
                format!("{which}.joints[{index}]"),
                format!("{which}: {j}"),
            ),
            JointsError::OutOfLimits { index, .. } => Error::field(
                invalid,
                format!("{which}.joints[{index}]"),
                format!("the {which} configuration is out of limits: {j}"),
            ),
        },
        EndpointError::NotFinite => Error::field(
            ProblemCode::InvalidPosition,
            format!("{which}.position"),
            format!("the {which} position is not finite"),
        ),
        EndpointError::TooLarge { index, value } => {
            too_large_position(&format!("{which}.position[{index}]"), *value)
        }
        EndpointError::InCollision => Error::field(
            invalid,
            which,
            format!("the {which} is in collision (link radii and margin included)"),
        ),
        EndpointError::Unreachable(ik) => Error::field(
            ProblemCode::Unreachable,
            format!("{which}.position"),
            format!("the {which} position has no IK solution within the limits: {ik}"),
        ),
        EndpointError::PoseUnreachable(ik) => Error::field(
            ProblemCode::Unreachable,
            format!("{which}.pose"),
            format!(
                "no IK solution within the limits reaches the {which} pose within its tolerance: {ik}"
            ),
        ),
        EndpointError::Pose(p) => pose_error(which, p),
        EndpointError::BranchUnsupported => {
            Error::field(ProblemCode::InvalidRequest, which, e.to_string())
        }
    }
}

/// A malformed pose endpoint: `invalid_position` naming `{which}.pose.position[i]` or
/// `{which}.pose.orientation`, or `invalid_params` naming `{which}.tolerance.position` or
/// `{which}.tolerance.angle`.
fn pose_error(which: &str, e: &PoseError) -> Error {
    let (code, field) = match e {
        PoseError::NotFinite(f) => (ProblemCode::InvalidPosition, format!("{which}.pose.{f}")),
        PoseError::TooLarge { index, .. } => (
            ProblemCode::InvalidPosition,
            format!("{which}.pose.position[{index}]"),
        ),
        PoseError::NotUnit { .. } => (
            ProblemCode::InvalidPosition,
            format!("{which}.pose.orientation"),
        ),
        PoseError::Tolerance { which: t, .. } => {
            (ProblemCode::InvalidParams, format!("{which}.tolerance.{t}"))
        }
    };
    Error::field(code, field, format!("the {which} pose: {e}"))
}

/// A planned path on the wire.
pub fn path(p: &core::planner::Path) -> wire::PlannedPath {
    wire::PlannedPath {
        waypoints: (0..p.len())
            .map(|i| wire::Waypoint {
                joints: p.waypoint(i).to_vec(),
                position: p.positions[i],
            })
            .collect(),
        cartesian_length: p.cartesian_length,
        joint_length: p.joint_length,
        max_joint_step: p.max_joint_step,
    }
}
