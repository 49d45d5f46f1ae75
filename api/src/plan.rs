//! Planning: `POST /v1/plan` and `POST /v1/plan/batch`.
//!
//! A request names its scene by `scene_id` (a scene prepared before, or known to the
//! store) or carries it inline as `scene`; exactly one of the two must be given. That rule
//! spans two fields, so serde does not check it: the service rejects both-or-neither with
//! `invalid_request`.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize};

use crate::kinematics::{Elbow, Shoulder};
use crate::problem::Problem;
use crate::scene::Scene;
use crate::{Point, Quaternion};

/// `POST /v1/plan`: `{"scene_id" | "scene", "start", "goal", "options"?}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// A known scene's id. Exactly one of `scene_id` and `scene`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene_id: Option<String>,
    /// The scene inline; an unseen one is built (the build is shared with every concurrent
    /// request for the same scene). Exactly one of `scene_id` and `scene`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
    /// Where the path starts.
    pub start: Endpoint,
    /// Where the path ends.
    pub goal: Endpoint,
    /// Planning options. Optional; default: every option at its default. All-default
    /// options are left out when serialized.
    #[serde(default, skip_serializing_if = "PlanOptions::is_empty")]
    pub options: PlanOptions,
}

/// A start or goal: a joint vector, an end-effector point with optional IK hints, or an
/// end-effector pose.
///
/// On the wire, `{"joints": [...]}`, `{"position": [x, y, z], "phi"?, "elbow"?,
/// "shoulder"?}` or `{"pose": {"position", "orientation"}, "tolerance"?}` (no tag).
/// Unknown fields are rejected, and so is an object with more than one of `joints`,
/// `position` and `pose`, or with none; the error names the accepted fields.
#[derive(Serialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum Endpoint {
    /// `{"joints": [...]}`: a configuration, one value per joint (radians).
    Joints {
        /// The joint vector (radians).
        joints: Vec<f64>,
    },
    /// `{"position": [x, y, z], ...}`: an end-effector point; the service picks the
    /// configuration (by IK, honouring the hints given) that connects best to the roadmap.
    Position {
        /// The point (robot units).
        position: Point,
        /// Approach angle `phi = t2 + t3 + t4` (radians; analytic IK arms only). Optional;
        /// default: any.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        phi: Option<f64>,
        /// Elbow branch (analytic IK arms only). Optional; default: any.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        elbow: Option<Elbow>,
        /// Shoulder branch (analytic IK arms only). Optional; default: any.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shoulder: Option<Shoulder>,
    },
    /// `{"pose": {"position", "orientation"}, "tolerance"?}`: a pose of the end effector
    /// (the last DH frame, or a URDF robot's tip link); the service solves it by numerical
    /// IK with restarts and picks the collision-free solution that connects best.
    Pose {
        /// The target pose.
        pose: Pose,
        /// How close the reached pose must be. Optional; default 0.001 (robot units) and
        /// 0.01 rad.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tolerance: Option<PoseTolerance>,
    },
}

/// An end-effector pose in world coordinates.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Origin of the end-effector frame (robot units).
    pub position: Point,
    /// Orientation of the end-effector frame, unit quaternion `[w, x, y, z]` (norm 1 within
    /// 1e-3; normalised).
    pub orientation: Quaternion,
}

/// Tolerance of a pose goal; each field optional.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct PoseTolerance {
    /// Largest distance of the reached origin from the target's (robot units, `> 0`).
    /// Default 0.001.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// Largest rotation angle between the reached and the target orientation (radians, in
    /// `(0, pi]`). Default 0.01.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
}

/// Every field an endpoint may have: deserialized first (so unknown fields get serde's
/// "expected one of" message), then sorted into a variant.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EndpointFields {
    joints: Option<Vec<f64>>,
    position: Option<Point>,
    phi: Option<f64>,
    elbow: Option<Elbow>,
    shoulder: Option<Shoulder>,
    pose: Option<Pose>,
    tolerance: Option<PoseTolerance>,
}

/// Why an endpoint object has the wrong set of fields.
struct EndpointShapeError(&'static str);

impl fmt::Display for EndpointShapeError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{}: an endpoint is {{\"joints\": [...]}}, {{\"position\": [x, y, z]}} with \
             optional \"phi\", \"elbow\", \"shoulder\", or {{\"pose\": {{\"position\", \
             \"orientation\"}}}} with optional \"tolerance\"",
            self.0
        )
    }
}

impl TryFrom<EndpointFields> for Endpoint {
    type Error = EndpointShapeError;

    fn try_from(f: EndpointFields) -> Result<Self, Self::Error> {
        let hints = f.phi.is_some() || f.elbow.is_some() || f.shoulder.is_some();
        let given = [f.joints.is_some(), f.position.is_some(), f.pose.is_some()];
        if given.iter().filter(|g| **g).count() > 1 {
            return Err(EndpointShapeError(
                "more than one of `joints`, `position` and `pose` given",
            ));
        }
        if f.tolerance.is_some() && f.pose.is_none() {
            return Err(EndpointShapeError("`tolerance` applies to a `pose` only"));
        }
        if hints && f.position.is_none() {
            return Err(EndpointShapeError(
                "`phi`, `elbow` and `shoulder` apply to a `position` only",
            ));
        }
        if let Some(joints) = f.joints {
            return Ok(Endpoint::Joints { joints });
        }
        if let Some(position) = f.position {
            return Ok(Endpoint::Position {
                position,
                phi: f.phi,
                elbow: f.elbow,
                shoulder: f.shoulder,
            });
        }
        match f.pose {
            Some(pose) => Ok(Endpoint::Pose {
                pose,
                tolerance: f.tolerance,
            }),
            None => Err(EndpointShapeError(
                "none of `joints`, `position` and `pose` given",
            )),
        }
    }
}

impl<'de> Deserialize<'de> for Endpoint {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        EndpointFields::deserialize(deserializer)?
            .try_into()
            .map_err(serde::de::Error::custom)
    }
}

/// Planning options (`options`). Every field is optional; `None` means the stated default.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct PlanOptions {
    /// How long to wait for the scene's build (milliseconds). Past it the answer is `503`
    /// `build_timeout` with `Retry-After`; the build goes on. Default 30000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wait_ms: Option<u64>,
    /// `true`: path point optimisation (IK re-solving), refining and shortcutting, then a
    /// whole-path re-verification. `false`: the roadmap path as read from the tables.
    /// Default `true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<bool>,
    /// Planning deadline once the roadmap is ready (milliseconds); a query that runs out of
    /// it answers `no_path` with a `detail`. Default 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout_ms: Option<u64>,
    /// Refining step: the largest joint difference between adjacent waypoints (radians),
    /// `> 0`. Default 0.8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// Seed of the shortcutting RNG. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Ask for a timed trajectory of the path: `true` (the defaults) or the settings.
    /// `false` or absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectoryOption>,
}

/// `options.trajectory`: `true`/`false`, or the settings of the trajectory.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum TrajectoryOption {
    /// `true`: a trajectory with the defaults; `false`: none.
    Flag(bool),
    /// A trajectory with these settings.
    Settings(TrajectorySettings),
}

/// Settings of a timed trajectory; every field optional.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySettings {
    /// Sampling step of the returned points (seconds), in `[0.0001, 1]`. Default 0.01.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Largest distance (radians, joint space) of a corner blend from its corner, `>= 0`
    /// (`0`: stop at every corner). Default 0.01; smaller where a blend could not be
    /// certified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deviation: Option<f64>,
    /// Per-joint limits overriding the robot's (URDF `<limit velocity>`) and the defaults
    /// (1 rad/s, 2 rad/s^2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<JointLimits>,
    /// Factor in `(0, 1]` on every velocity limit. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_scale: Option<f64>,
    /// Factor in `(0, 1]` on every acceleration limit. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_scale: Option<f64>,
}

/// Per-joint limits, one value per movable joint, base to tip.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Velocity limits (rad/s; m/s for prismatic joints), each `> 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Acceleration limits (rad/s^2; m/s^2), each `> 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<Vec<f64>>,
    /// Jerk limits (rad/s^3): not supported yet, refused with `422 invalid_params`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk: Option<Vec<f64>>,
}

/// A timed trajectory, in the shape of ROS `trajectory_msgs/JointTrajectory` (times in
/// seconds as numbers).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct TimedTrajectory {
    /// The movable joints, base to tip (the order of every vector).
    pub joint_names: Vec<String>,
    /// Samples every `dt`, the first at rest at the start, the last at rest at the goal.
    pub points: Vec<TrajectoryPoint>,
    /// Seconds from the first point to the last.
    pub duration: f64,
    /// The sampling step (seconds).
    pub dt: f64,
    /// The blend deviation used (radians): the requested one, or smaller when a blend of
    /// that size could not be certified (0: stops at every corner).
    pub max_deviation: f64,
    /// The velocity limits used (after scaling).
    pub velocity_limits: Vec<f64>,
    /// The acceleration limits used (after scaling).
    pub acceleration_limits: Vec<f64>,
}

/// One sample of a trajectory.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Joint positions.
    pub positions: Vec<f64>,
    /// Joint velocities.
    pub velocities: Vec<f64>,
    /// Joint accelerations.
    pub accelerations: Vec<f64>,
    /// Seconds from the start.
    pub time_from_start: f64,
}

impl PlanOptions {
    /// True when every option is left at its default (`None`).
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// Answer of `POST /v1/plan` (`200`, also when no path was found).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct PlanResponse {
    /// Whether a path was found.
    pub status: PlanStatus,
    /// The scene's canonical hash.
    pub scene_id: String,
    /// Where the prepared roadmap came from.
    pub cache: CacheOutcome,
    /// Whether the scene's all-pairs tables were ready (`pending`: the answer came from a
    /// search of the roadmap graph while the tables are computed in the background).
    pub tables: TablesState,
    /// Which planner produced the answer (for `no_path`: the last one tried).
    pub method: PlanMethod,
    /// The path; present when `status` is `found`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PlannedPath>,
    /// The timed trajectory of the path, when `options.trajectory` asked for one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TimedTrajectory>,
    /// Time per stage (microseconds).
    pub timing_us: PlanTiming,
    /// Why no path was found, or other remarks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

impl PlanResponse {
    /// The single-query answer made of one query's result and the scene it ran on.
    pub fn new(
        scene_id: String,
        cache: CacheOutcome,
        tables: TablesState,
        result: QueryResult,
    ) -> Self {
        let QueryResult {
            status,
            method,
            path,
            trajectory,
            timing_us,
            detail,
        } = result;
        Self {
            status,
            scene_id,
            cache,
            tables,
            method,
            path,
            trajectory,
            timing_us,
            detail,
        }
    }
}

/// Whether a path was found. "No path" is an answer, not an error.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A verified collision-free path is in `path`.
    Found,
    /// No path was found (start and goal in different components, no local connection, or
    /// the deadline passed); `detail` says which.
    NoPath,
}

/// Where the prepared roadmap came from.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum CacheOutcome {
    /// In memory already.
    Hit,
    /// Built for this request (or by a concurrent one it waited for).
    Built,
    /// Read from the on-disk store.
    Loaded,
}

/// Whether a scene's all-pairs tables were ready for an answer.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum TablesState {
    /// Computed: the roadmap part of the answer was read from them.
    Ready,
    /// Being computed in the background: the roadmap part came from a search of the
    /// roadmap graph (the same certified edges; the same path, ties aside).
    Pending,
}

/// Which planner produced an answer.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum PlanMethod {
    /// Start and goal connected to roadmap nodes; the path read from the tables.
    Roadmap,
    /// The straight joint-space motion from start to goal was valid.
    Direct,
    /// A local planner alone, without the roadmap.
    Local,
}

/// A path: waypoints joined by straight joint-space motions, every one verified.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct PlannedPath {
    /// Waypoints from start to goal (at least two).
    pub waypoints: Vec<Waypoint>,
    /// Length of the end-effector trace along the motions (robot units).
    pub cartesian_length: f64,
    /// Sum over motions of the Euclidean joint-space distance (radians).
    pub joint_length: f64,
    /// Largest single-joint difference between adjacent waypoints (radians).
    pub max_joint_step: f64,
}

/// One waypoint.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// The configuration (radians).
    pub joints: Vec<f64>,
    /// Its end-effector point (robot units).
    pub position: Point,
}

/// Time per planning stage, in microseconds; a stage that did not run is 0. The stages
/// add up to `total` exactly: `total = connect + table + local + optimize + refine +
/// shortcut + verify + other`.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PlanTiming {
    /// The whole request, waiting for the build excluded (us).
    pub total: u64,
    /// Connecting start and goal to the roadmap, IK included (us).
    pub connect: u64,
    /// Choosing the node pair and reading the path from the tables (us).
    pub table: u64,
    /// The direct motion and the local planner, the fallbacks after the roadmap (us).
    pub local: u64,
    /// Path point optimisation (us).
    pub optimize: u64,
    /// Refining (us).
    pub refine: u64,
    /// Shortcutting (us).
    pub shortcut: u64,
    /// Re-verifying the whole path (us).
    pub verify: u64,
    /// Timing the path and certifying its blends, when a trajectory was asked for (us).
    #[serde(default)]
    pub trajectory: u64,
    /// Everything outside the planner's stages: reading the request's endpoints, waiting
    /// for and handing over to a planning thread, measuring the path (us).
    pub other: u64,
}

impl PlanTiming {
    /// The sum of the named planner stages (everything but `total` and `other`).
    pub fn stages(&self) -> u64 {
        self.connect
            + self.table
            + self.local
            + self.optimize
            + self.refine
            + self.shortcut
            + self.verify
            + self.trajectory
    }

    /// Sets `total` to `total_us` (at least the stages' sum, against rounding) and
    /// `other` to what the stages leave of it, so the stages add up to `total`.
    pub fn close(&mut self, total_us: u64) {
        let stages = self.stages();
        self.total = total_us.max(stages);
        self.other = self.total - stages;
    }
}

/// `POST /v1/plan/batch`: many queries on one scene, `{"scene_id" | "scene", "queries",
/// "options"?}`. Exactly one of `scene_id` and `scene`, as for [`PlanRequest`].
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BatchRequest {
    /// A known scene's id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene_id: Option<String>,
    /// The scene inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
    /// The queries, answered in order (at least one; the service bounds the count).
    pub queries: Vec<Query>,
    /// Options for every query. Optional; default: every option at its default.
    #[serde(default, skip_serializing_if = "PlanOptions::is_empty")]
    pub options: PlanOptions,
}

/// One query of a batch.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Query {
    /// Where the path starts.
    pub start: Endpoint,
    /// Where the path ends.
    pub goal: Endpoint,
}

/// Answer of `POST /v1/plan/batch` (`200`): one item per query, in order.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct BatchResponse {
    /// The scene's canonical hash.
    pub scene_id: String,
    /// Where the prepared roadmap came from.
    pub cache: CacheOutcome,
    /// Whether the scene's all-pairs tables were ready (see [`PlanResponse::tables`]).
    pub tables: TablesState,
    /// One result per query, in the order of `queries`.
    pub results: Vec<BatchItem>,
}

/// The result of one batch query: a plan result, or the reason its start or goal was
/// rejected (so that one bad query does not fail the batch). Told apart by `status`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum BatchItem {
    /// `status` `found` or `no_path`.
    Plan(QueryResult),
    /// `status` `invalid`.
    Invalid(InvalidQuery),
}

/// The result of one query: [`PlanResponse`] without the scene fields.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct QueryResult {
    /// Whether a path was found.
    pub status: PlanStatus,
    /// Which planner produced the answer (for `no_path`: the last one tried).
    pub method: PlanMethod,
    /// The path; present when `status` is `found`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PlannedPath>,
    /// The timed trajectory of the path, when `options.trajectory` asked for one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TimedTrajectory>,
    /// Time per stage (microseconds).
    pub timing_us: PlanTiming,
    /// Why no path was found, or other remarks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// A batch query whose start or goal was rejected: `{"status": "invalid", "error"}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct InvalidQuery {
    /// Always `invalid`.
    pub status: InvalidStatus,
    /// What was wrong (e.g. `start_invalid`, `goal_invalid`, `unreachable`,
    /// `invalid_joints`), with `field` the path in the batch request (e.g.
    /// `queries[2].start.joints[3]`).
    pub error: Problem,
}

/// The status of a rejected batch query: the single value `invalid`.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "snake_case")]
pub enum InvalidStatus {
    /// The query's start or goal was rejected.
    #[default]
    Invalid,
}

/// `POST /v1/trajectory`: times a given path on a scene, `{"scene_id" | "scene",
/// "waypoints", "trajectory"?, "wait_ms"?}`. Exactly one of `scene_id` and `scene`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRequest {
    /// A known scene's id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene_id: Option<String>,
    /// The scene inline (prepared like a plan's inline scene).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
    /// The path: joint vectors (the robot's joint order), at least one; the straight
    /// motions between consecutive ones must be collision-free.
    pub waypoints: Vec<Vec<f64>>,
    /// Settings of the trajectory; defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectorySettings>,
    /// How long to wait for the scene's build (milliseconds), as a plan's `wait_ms`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wait_ms: Option<u64>,
}

/// Answer of `POST /v1/trajectory`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct TrajectoryResponse {
    /// The scene's canonical hash.
    pub scene_id: String,
    /// Where the prepared scene came from.
    pub cache: CacheOutcome,
    /// The timed trajectory.
    pub trajectory: TimedTrajectory,
    /// Timing the path and certifying it (microseconds).
    pub timing_us: u64,
}
