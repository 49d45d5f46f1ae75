//! Forward and inverse kinematics: `POST /v1/fk` and `POST /v1/ik`, and the names of the
//! analytic IK branches shared with plan endpoints.

use serde::{Deserialize, Serialize};

use crate::plan::PoseTolerance;
use crate::scene::Robot;
use crate::{Point, Quaternion};

/// Elbow branch of the analytic IK (the `pi-5dof` arm family).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// `t3 <= 0`: the elbow above the shoulder-wrist line (for a front shoulder).
    Up,
    /// `t3 > 0`.
    Down,
}

/// Shoulder branch of the analytic IK: which side of the base axis the arm reaches to.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Shoulder {
    /// `t1 = atan2(y, x)`: towards the point.
    Front,
    /// `t1 = atan2(y, x) + pi`: leaning back over the base.
    Back,
}

/// `POST /v1/fk`: `{"robot", "joints"}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FkRequest {
    /// The arm.
    pub robot: Robot,
    /// One value per joint (radians), within the joint limits.
    pub joints: Vec<f64>,
}

/// Answer of `POST /v1/fk`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct FkResponse {
    /// The end-effector point: the origin of the last DH frame, or of a URDF robot's
    /// tip link (robot units).
    pub position: Point,
    /// `dof + 1` frames in world coordinates: frame 0 is the base (world) frame. DH: frame
    /// `k` is the pose after the first `k` link transforms (the links' collision capsules
    /// run between consecutive origins). URDF: frame `k` is the frame of the link that
    /// movable joint `k` (1-based) drives.
    pub frames: Vec<Frame>,
    /// URDF robots: the pose of every link of the robot (the chain's links and those fixed
    /// to them), in the base link's frame, by name.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<LinkPose>,
}

/// A named link's pose.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct LinkPose {
    /// The URDF link name.
    pub name: String,
    /// Origin (metres).
    pub origin: Point,
    /// Orientation, unit quaternion `[w, x, y, z]`.
    pub rotation: Quaternion,
}

/// A pose in world coordinates.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Frame {
    /// Origin (robot units).
    pub origin: Point,
    /// Orientation, unit quaternion `[w, x, y, z]`.
    pub rotation: Quaternion,
}

/// `POST /v1/ik`: the joint vectors that put the end effector at `position` (and, with
/// `orientation`, in that pose).
///
/// A position alone: arms of the `pi-5dof` family are solved analytically: for each
/// approach angle `phi` (given, or a grid of `phi_grid` values over `[-pi, pi)`) and each
/// branch (given, or all four), the solutions within the joint limits. Other arms are
/// solved numerically (damped least squares) from `seed`, or from seeds the service
/// chooses. A pose (`orientation` given): every arm is solved numerically on the 6-D pose
/// error, from `seed` or the service's seeds, then random restarts (deterministic) until
/// 8 distinct solutions within `tolerance` are found or the restarts are spent.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IkRequest {
    /// The arm.
    pub robot: Robot,
    /// Target end-effector point (robot units).
    pub position: Point,
    /// Approach angle `phi = t2 + t3 + t4` (radians; analytic solver only). Optional;
    /// default: every value of the `phi` grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
    /// Elbow branch (analytic solver only). Optional; default: both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow: Option<Elbow>,
    /// Shoulder branch (analytic solver only). Optional; default: both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shoulder: Option<Shoulder>,
    /// Initial joint vector for the numerical solver (radians, one per joint), for arms
    /// without the analytic solver. Optional; default: seeds chosen by the service.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Vec<f64>>,
    /// Number of `phi` values tried when `phi` is not given (analytic solver), `>= 1`.
    /// Optional; default 32.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_grid: Option<usize>,
    /// Target orientation of the end effector, unit quaternion `[w, x, y, z]`: asks for
    /// pose IK (not with `phi`, `elbow`, `shoulder`, `phi_grid`). Optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<Quaternion>,
    /// Tolerance of the pose (with `orientation` only). Optional; default 0.001 and
    /// 0.01 rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<PoseTolerance>,
}

/// Answer of `POST /v1/ik`. An unreachable point is an empty list, not an error.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct IkResponse {
    /// Solutions within the joint limits, in a deterministic order (by `phi`, then branch).
    pub solutions: Vec<IkSolution>,
}

/// One IK solution.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The joint vector (radians).
    pub joints: Vec<f64>,
    /// The approach angle used (radians); analytic solutions only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
    /// The elbow branch; analytic solutions only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow: Option<Elbow>,
    /// The shoulder branch; analytic solutions only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shoulder: Option<Shoulder>,
}
