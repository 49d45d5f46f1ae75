//! The roadmap build pipeline: the robot layer, the scene layer, the graph they leave and
//! its all-pairs tables.

use super::{Roadmap, RoadmapParams, RobotLayer, SceneLayer};
use crate::all_pairs::AllPairsError;
use crate::collision::CollisionChecker;
use crate::defaults;
use crate::delaunay::DelaunayError;
use crate::geometry::Obstacle;
use crate::math::{Point3, Real};
use crate::robot::{Robot, max_joint_step};
use crate::sampling::SamplingError;
use crate::termination::Termination;

/// Why a build failed.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The parameters are out of range.
    #[error(transparent)]
    Params(#[from] super::ParamsError),
    /// Sampling found too few valid configurations.
    #[error(transparent)]
    Sampling(SamplingError),
    /// The obstacles block every node of the robot layer.
    #[error("the obstacles block every one of the roadmap's {nodes} nodes (margin included)")]
    Blocked {
        /// The robot layer's nodes.
        nodes: usize,
    },
    /// The tetrahedralisation failed (other than a flat cloud, which falls back).
    #[error("delaunay: {0}")]
    Delaunay(DelaunayError),
    /// The roadmap graph was rejected (a bug: weights are positive by construction).
    #[error("roadmap graph: {0}")]
    Graph(crate::all_pairs::GraphError),
    /// The all-pairs stage failed.
    #[error("all-pairs tables: {0}")]
    Tables(AllPairsError),
    /// Tables were asked for over edges a lazy scene layer left unchecked (a bug of the
    /// caller: complete the layer first).
    #[error("the scene layer has unchecked edges")]
    Incomplete,
    /// The termination condition fired.
    #[error("the build was cancelled")]
    Cancelled,
}

/// Builds the roadmap of `checker`'s robot and world with `params` (the checker carries
/// the margin; `params.margin` must have been used to make it), tables included: the
/// robot layer ([`RobotLayer::build`] against the robot alone), the scene layer of the
/// checker's obstacles ([`SceneLayer::new`]), the graph of what they leave
/// ([`Roadmap::from_layers`]) and its tables ([`Roadmap::compute_tables`]).
///
/// # Errors
/// [`BuildError`]; cancellation is checked between stages and inside the long ones.
///
/// # Complexity
/// That of [`RobotLayer::build`], the scene layer's checks near the obstacles, and the
/// tables `O(nodes^2 log nodes)` (Dijkstra) or `O(nodes^3)` (Floyd-Warshall); memory
/// `6 * nodes^2` bytes.
pub fn build(
    checker: &CollisionChecker,
    obstacles: &[Obstacle],
    params: &RoadmapParams,
    term: &Termination,
) -> Result<Roadmap, BuildError> {
    let layer = RobotLayer::build(&checker.robot_only(), params, term)?;
    let scene =
        SceneLayer::new(&layer, checker, obstacles, term).map_err(|_| BuildError::Cancelled)?;
    let roadmap = Roadmap::from_layers(&layer, &scene, params.engine).map_err(BuildError::Graph)?;
    if roadmap.node_count() == 0 {
        return Err(BuildError::Blocked {
            nodes: layer.node_count(),
        });
    }
    roadmap.compute_tables(params.engine, term)
}

/// The length of the end-effector trace of the linear joint motion `qa -> qb`,
/// integrated with evaluations at most [`defaults::TRACE_STEP`] radians apart (per joint).
///
/// ```
/// use armplan_core::robot::Robot;
/// use armplan_core::roadmap::trace_length;
/// let arm = Robot::pi_5dof();
/// // Turning the base by pi/2 moves the end effector along a quarter circle.
/// let q = [0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0];
/// let mut q2 = q;
/// q2[0] = std::f64::consts::FRAC_PI_2;
/// let r = 10.3 + 12.7 + 11.5;
/// assert!((trace_length(&arm, &q, &q2) - r * std::f64::consts::FRAC_PI_2).abs() < 0.05);
/// ```
pub fn trace_length(robot: &Robot, qa: &[Real], qb: &[Real]) -> Real {
    trace_length_from(robot, qa, robot.end_effector(qa), qb)
}

/// [`trace_length`] given `pa`, the end-effector point of `qa` (one FK fewer when the
/// caller has it; the same result, to the bit, when `pa == robot.end_effector(qa)`).
pub(crate) fn trace_length_from(robot: &Robot, qa: &[Real], pa: Point3, qb: &[Real]) -> Real {
    let steps = (max_joint_step(qa, qb) / defaults::TRACE_STEP)
        .ceil()
        .max(1.0) as usize;
    let mut q = crate::robot::Joints::from_slice(qa);
    let mut prev: Point3 = pa;
    let mut len = 0.0;
    for k in 1..=steps {
        let s = k as Real / steps as Real;
        for j in 0..qa.len() {
            q[j] = qa[j] + s * (qb[j] - qa[j]);
        }
        let p = robot.end_effector(&q);
        len += (p - prev).norm();
        prev = p;
    }
    len
}

/// k-nearest-neighbour edges (i < j), for flat point clouds.
pub(super) fn nearest_neighbour_edges(points: &[[Real; 3]]) -> Vec<(u32, u32)> {
    let index = crate::spatial::PointIndex::new(points, (0..points.len() as u32).collect());
    let mut edges = Vec::new();
    for (i, p) in points.iter().enumerate() {
        for j in index.nearest(p, defaults::FLAT_NEIGHBOURS + 1) {
            if j != i as u32 {
                edges.push(((i as u32).min(j), (i as u32).max(j)));
            }
        }
    }
    edges
}
