//! What a query answers: outcomes are data (OMPL's `PlannerStatus`), not errors.

use crate::math::Real;
use crate::robot::JointsError;
use crate::robot::ik::{IkError, PoseError};

/// Why a start or goal cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EndpointError {
    /// The joint vector is malformed or outside the limits.
    #[error(transparent)]
    Joints(#[from] JointsError),
    /// A Cartesian position with a NaN/inf coordinate.
    #[error("position is not finite")]
    NotFinite,
    /// A Cartesian position with a coordinate beyond
    /// [`crate::geometry::MAX_COORDINATE`] (the bound every coordinate of a scene has).
    #[error("position[{index}] = {} is beyond the accepted magnitude {}", crate::math::Short(*value), crate::math::Short(crate::geometry::MAX_COORDINATE))]
    TooLarge {
        /// The coordinate's index.
        index: usize,
        /// Its value.
        value: Real,
    },
    /// The configuration (or every IK solution of the position) collides.
    #[error("in collision (margin included)")]
    InCollision,
    /// No IK solution reaches the position (with the given approach angle/branch).
    #[error("unreachable: {0}")]
    Unreachable(IkError),
    /// No IK solution reaches the pose within its tolerance (seeds and restarts spent).
    #[error("unreachable pose: {0}")]
    PoseUnreachable(IkError),
    /// A malformed pose (non-finite, not a unit quaternion, tolerance out of range).
    #[error(transparent)]
    Pose(#[from] PoseError),
    /// Approach angle or branch given for a robot without the analytic IK family.
    #[error("phi, elbow and shoulder apply only to robots of the paper's arm family")]
    BranchUnsupported,
}

/// Which planner produced a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Read from the roadmap's tables (with connections at both ends).
    Roadmap,
    /// The straight joint motion from start to goal.
    Direct,
    /// The bounded local planner (RRT-Connect) between start and goal.
    Local,
}

impl Method {
    /// The wire name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Roadmap => "roadmap",
            Method::Direct => "direct",
            Method::Local => "local",
        }
    }
}

/// The outcome of a query: what was found, or why nothing was. The planner that produced
/// a path, or the last one tried, is part of the answer (never inferred from timings).
#[derive(Clone, Debug, PartialEq)]
pub enum PlanStatus {
    /// A certified collision-free path, and the planner that produced it.
    Found {
        /// The planner that produced the path.
        method: Method,
        /// The path.
        path: Path,
    },
    /// No path within the budget.
    NoPath {
        /// The last planner tried: [`Method::Roadmap`] when the deadline passed during
        /// the roadmap stage, [`Method::Direct`] when the direct motion failed and the
        /// local planner was off, [`Method::Local`] when the local planner failed too.
        tried: Method,
    },
    /// The start cannot be used.
    InvalidStart(EndpointError),
    /// The goal cannot be used.
    InvalidGoal(EndpointError),
}

impl PlanStatus {
    /// The planner of a found path, or the last one tried for no path; `None` for an
    /// invalid endpoint (no planner ran).
    pub fn method(&self) -> Option<Method> {
        match self {
            PlanStatus::Found { method, .. } => Some(*method),
            PlanStatus::NoPath { tried } => Some(*tried),
            PlanStatus::InvalidStart(_) | PlanStatus::InvalidGoal(_) => None,
        }
    }

    /// The path, when found.
    pub fn path(&self) -> Option<&Path> {
        match self {
            PlanStatus::Found { path, .. } => Some(path),
            _ => None,
        }
    }

    /// Whether a path was found.
    pub fn is_found(&self) -> bool {
        matches!(self, PlanStatus::Found { .. })
    }

    /// The outcome's name: `found`, `no_path` or `invalid` (the metrics label).
    pub fn name(&self) -> &'static str {
        match self {
            PlanStatus::Found { .. } => "found",
            PlanStatus::NoPath { .. } => "no_path",
            PlanStatus::InvalidStart(_) | PlanStatus::InvalidGoal(_) => "invalid",
        }
    }
}

/// A path: waypoints whose consecutive linear joint motions are certified collision-free.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// Joints per waypoint.
    pub dof: usize,
    /// Waypoint configurations, row-major.
    pub joints: Vec<Real>,
    /// End-effector position of each waypoint.
    pub positions: Vec<[Real; 3]>,
    /// Length of the end-effector trace along the joint motions (integrated, not chords).
    pub cartesian_length: Real,
    /// Sum of the joint-space (L2) lengths of the segments.
    pub joint_length: Real,
    /// Largest per-joint difference between consecutive waypoints.
    pub max_joint_step: Real,
}

impl Path {
    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none (never the case for a returned path).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Waypoint `i`.
    pub fn waypoint(&self, i: usize) -> &[Real] {
        &self.joints[i * self.dof..(i + 1) * self.dof]
    }
}

/// Wall time per query stage, microseconds (0 for stages that did not run).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Resolving endpoints and connecting them to roadmap nodes.
    pub connect: f64,
    /// Table look-ups and path read-out.
    pub table: f64,
    /// The direct motion and the local planner (the fallbacks after the roadmap).
    pub local: f64,
    /// Path point optimisation (IK re-solve, Viterbi).
    pub optimize: f64,
    /// Shortcutting.
    pub shortcut: f64,
    /// Refining (subdividing large joint steps).
    pub refine: f64,
    /// Final whole-path verification.
    pub verify: f64,
    /// Everything: the sum of the stages above plus the little between them (building the
    /// answer's lengths and positions).
    pub total: f64,
}

/// What a query did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanStats {
    /// Certified motion checks run.
    pub motion_checks: u32,
    /// Start/goal node pairs tried.
    pub pairs_tried: u32,
    /// Local planner iterations.
    pub local_iterations: u32,
    /// Whether the deadline cut the query short.
    pub timed_out: bool,
}

/// A query's full answer.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOutcome {
    /// Found (with method and path), no path (with the last planner tried), or which
    /// endpoint is invalid and why.
    pub status: PlanStatus,
    /// Time per stage.
    pub timing: Timing,
    /// Counters.
    pub stats: PlanStats,
}

impl PlanOutcome {
    /// The path, when found.
    pub fn path(&self) -> Option<&Path> {
        self.status.path()
    }

    /// See [`PlanStatus::method`].
    pub fn method(&self) -> Option<Method> {
        self.status.method()
    }
}
