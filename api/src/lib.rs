//! # armplan-api: the wire contract of armplan
//!
//! Serde types that mirror the service's JSON bodies exactly, and nothing more: they parse
//! at the boundary (shape, types, unknown fields) and the service converts them into the
//! validated types of `armplan-core` in one place. `openapi.yaml` at the repository root
//! describes the same bodies; `api/examples/*.json` are request (and response) bodies that
//! deserialize into these types and validate against the spec's schemas.
//!
//! ## Conventions
//! - **Units.** Lengths and positions are in the robot's unit (centimetres for the built-in
//!   `pi-5dof` arm; whatever the DH table is written in otherwise, e.g. metres); angles and
//!   joint values are radians; durations say their unit in the field name (`_ms`, `_us`,
//!   `_s`).
//! - **Rotations** are unit quaternions `[w, x, y, z]`.
//! - **Defaults.** An optional request field is an `Option` (or an empty list, or an
//!   all-`None` struct) that stays `None` here; its default, stated in its doc comment and in
//!   the spec, is filled in by the service. Writing a default out or leaving it out names the
//!   same scene (the scene hash is computed after defaults are filled in).
//! - **Strictness.** Request types reject unknown fields (`deny_unknown_fields`), so a typo is
//!   an error rather than a silently ignored option. Response types accept unknown fields so
//!   that clients keep working when responses grow; the one exception is the definition a
//!   scene status carries (`SceneStatus::scene`), which is the request type [`Scene`] and as
//!   strict: a scene the service answers is one it accepts.
//! - **Determinism.** No maps: every response serializes its fields in declaration order, and
//!   `None` fields are left out, except the robot model's tree links (`parent`, `joint`),
//!   written out as `null` for none.
//!
//! ## Modules
//! - [`scene`]: the scene (robot, obstacles, roadmap parameters), scene status and
//!   statistics, and the roadmap export.
//! - [`patch`]: the JSON Patch of a scene (`PATCH /v1/scenes/{scene_id}`).
//! - [`plan`]: single and batch planning requests and their answers.
//! - [`kinematics`]: forward and inverse kinematics requests, and the IK branch names.
//! - [`robot`]: a scene's robot model (links, joints, collision shapes) for viewers.
//! - [`problem`]: the `application/problem+json` error body and its stable codes.
//! - [`status`]: liveness and readiness.
#![warn(missing_docs)]

pub mod kinematics;
pub mod patch;
pub mod plan;
pub mod problem;
pub mod robot;
pub mod scene;
pub mod status;

pub use kinematics::{
    Elbow, FkRequest, FkResponse, Frame, IkRequest, IkResponse, IkSolution, LinkPose, Shoulder,
};
pub use patch::PatchOp;
pub use plan::{
    BatchItem, BatchRequest, BatchResponse, CacheOutcome, Endpoint, InvalidQuery, InvalidStatus,
    JointLimits, PlanMethod, PlanOptions, PlanRequest, PlanResponse, PlanStatus, PlanTiming,
    PlannedPath, Pose, PoseTolerance, Query, QueryResult, TablesState, TimedTrajectory,
    TrajectoryOption, TrajectoryPoint, TrajectoryRequest, TrajectoryResponse, TrajectorySettings,
    Waypoint,
};
pub use problem::{PROBLEM_CONTENT_TYPE, Problem, ProblemCode};
pub use robot::{JointKind, ModelGeometry, ModelLink, ModelShape, RobotModel};
pub use scene::{
    BuildState, BuildTiming, Convention, DhJoint, DhRobot, Engine, LinkRadius, Obstacle, PI_5DOF,
    RoadmapExport, RoadmapNode, RoadmapParams, RoadmapTotals, Robot, RobotInfo, Scene, SceneList,
    SceneListing, SceneStats, SceneStatus, UrdfRobot,
};
pub use status::{Health, HealthStatus, Readiness, ReadyStatus};

/// A point or vector in the robot's unit: `[x, y, z]`.
pub type Point = [f64; 3];

/// A unit quaternion `[w, x, y, z]` (the service normalises it; a norm far from 1 is
/// rejected).
pub type Quaternion = [f64; 4];
