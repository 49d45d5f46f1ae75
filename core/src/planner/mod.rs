//! Queries on a prepared roadmap: connect start and goal, read the path from the tables,
//! then optimise, shortcut, refine and re-verify it (docs/design.md, Method).
//!
//! [`Prepared`] holds a scene's collision checker, roadmap and a k-d tree over the
//! roadmap's points; it is immutable and `Sync`, so any number of threads query it at once.
//! [`Prepared::plan`] never fails: every outcome, including invalid endpoints and "no
//! path", is a [`PlanOutcome`].

mod connection;
mod endpoints;
mod optimise;
mod outcome;
mod refine;
mod rrt;
mod staging;
mod timed;

pub use outcome::{EndpointError, Method, Path, PlanOutcome, PlanStats, PlanStatus, Timing};
pub use staging::{FirstPart, PlanRest};
pub use timed::{DEVIATION_RETRIES, MAX_ARC_DEPTH, Timed, TimedError, time_path};

use std::sync::Arc;

use crate::collision::{CollisionChecker, CollisionError};
use crate::defaults;
use crate::math::Real;
use crate::roadmap::{self, BuildError, Roadmap, RobotLayer, SceneLayer};
use crate::robot::ik::{Elbow, PoseTolerance, Shoulder, Solver};
use crate::scene::Scene;
use crate::spatial::{ConfigIndex, PointIndex};
use crate::termination::Termination;

/// A start or goal.
#[derive(Clone, Debug, PartialEq)]
pub enum Endpoint {
    /// A joint vector (must be within limits and collision-free).
    Joints(Vec<Real>),
    /// An end-effector position; the planner chooses the configuration (IK), optionally
    /// constrained to an approach angle and branch (paper's arm family only).
    Position {
        /// The point.
        point: [Real; 3],
        /// Approach angle `t2 + t3 + t4`.
        phi: Option<Real>,
        /// Elbow branch.
        elbow: Option<Elbow>,
        /// Shoulder branch.
        shoulder: Option<Shoulder>,
    },
    /// An end-effector pose (the last DH frame, or the URDF tip link); the planner solves
    /// it by numerical IK with restarts and chooses among the collision-free solutions.
    Pose {
        /// Target origin.
        position: [Real; 3],
        /// Target orientation, quaternion `[w, x, y, z]` (unit norm within 1e-3).
        orientation: [Real; 4],
        /// How close the reached pose must be.
        tolerance: PoseTolerance,
    },
}

impl Endpoint {
    /// A position without constraints.
    pub fn position(point: [Real; 3]) -> Self {
        Endpoint::Position {
            point,
            phi: None,
            elbow: None,
            shoulder: None,
        }
    }
}

pub use crate::defaults::MIN_STEP;

/// Query options; defaults per field.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    /// Post-process (path point optimisation, shortcutting, refining). Default `true`;
    /// `false` returns the roadmap path as read from the tables.
    pub optimize: bool,
    /// Refining step: the largest per-joint difference between returned waypoints when
    /// optimising (radians, default 0.8 as in the paper). A step below [`MIN_STEP`] (or
    /// NaN) is taken as [`MIN_STEP`], so the number of waypoints stays bounded by the
    /// path's joint length over [`MIN_STEP`].
    pub step: Real,
    /// Per-joint weights of the joint differences in path point optimisation (default
    /// all 1).
    pub weights: Option<Vec<Real>>,
    /// Weight of the difference to the goal configuration (the paper's `e2`), default 0.1.
    pub goal_weight: Real,
    /// Seed of the shortcutting and local planner RNG (default 1).
    pub seed: u64,
    /// Roadmap points tried around each endpoint, and nodes nearest it in joint space
    /// (default 6).
    pub neighbours: usize,
    /// Run the local planner when the roadmap gives nothing (default `true`).
    pub local_planner: bool,
    /// Iteration budget of the local planner (default 4,000).
    pub local_iterations: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            optimize: true,
            step: defaults::PLAN_STEP,
            weights: None,
            goal_weight: defaults::GOAL_WEIGHT,
            seed: defaults::PLAN_SEED,
            neighbours: defaults::NEIGHBOURS,
            local_planner: true,
            local_iterations: defaults::LOCAL_ITERATIONS,
        }
    }
}

/// Why a scene could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    /// The collision world could not be built.
    #[error(transparent)]
    Collision(#[from] CollisionError),
    /// The roadmap build failed.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// A stored roadmap does not fit the scene.
    #[error("the roadmap does not fit the scene: {0}")]
    Mismatch(&'static str),
}

/// A scene ready for queries.
pub struct Prepared {
    scene: Scene,
    /// The scene's own checker (shared with the scene, built once).
    checker: Arc<CollisionChecker>,
    roadmap: Roadmap,
    index: PointIndex,
    /// Joint-space index over the node configurations.
    configs: ConfigIndex,
    /// Nodes of point `p`: `first_node[p]..first_node[p + 1]` (nodes are point-major).
    first_node: Vec<u32>,
    /// The robot's IK (analytic where the arm has one).
    solver: Solver,
    /// Per joint, its largest reach over the robot's shapes ([`crate::robot::Robot::reach`]).
    reach: Vec<Real>,
    /// The robot layer it was prepared from, held only until its tables are computed
    /// ([`Prepared::with_tables`] needs it to complete a lazy scene layer).
    robot_layer: Option<Arc<RobotLayer>>,
    /// The scene layer it was prepared from ([`Prepared::from_layer`]); none when built
    /// whole or loaded.
    scene_layer: Option<Arc<SceneLayer>>,
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Prepared")
            .field("scene", &self.scene.hash())
            .field("nodes", &self.roadmap.node_count())
            .finish()
    }
}

impl Prepared {
    /// Builds the scene's roadmap, with the scene's collision world (built now unless the
    /// scene already holds it).
    ///
    /// # Errors
    /// [`PrepareError`].
    pub fn build(scene: Scene, term: &Termination) -> Result<Self, PrepareError> {
        let checker = scene.checker()?;
        let roadmap = roadmap::build(&checker, scene.obstacles(), scene.params(), term)?;
        Self::assemble(scene, checker, roadmap)
    }

    /// Wraps a roadmap (e.g. loaded from the store) for its scene.
    ///
    /// # Errors
    /// [`PrepareError::Mismatch`] if the roadmap's dimensions do not fit the scene.
    pub fn from_roadmap(scene: Scene, roadmap: Roadmap) -> Result<Self, PrepareError> {
        let checker = scene.checker()?;
        if roadmap.dof() != scene.robot().dof() {
            return Err(PrepareError::Mismatch("dof"));
        }
        Self::assemble(scene, checker, roadmap)
    }

    /// Prepares `scene` from its robot layer (built for `scene.layer_key()`): the scene
    /// layer, lazy ([`SceneLayer::lazy`]: nodes checked, the edges near new obstacles left
    /// for the search to certify as it uses them) and repaired from `parent` (the scene
    /// layer of another scene over the same robot layer) when given, and the graph it
    /// leaves, without tables: queries search the graph ([`Roadmap::has_tables`]) until
    /// [`Self::with_tables`] (which completes the scene layer first) replaces it.
    ///
    /// # Errors
    /// [`PrepareError::Collision`] if the scene's world cannot be built,
    /// [`PrepareError::Mismatch`] if the layer is of another dimension,
    /// [`BuildError::Blocked`] when the obstacles block every node,
    /// [`BuildError::Cancelled`] when `term` fires.
    ///
    /// # Complexity
    /// Per obstacle not in `parent`, the certified checks of the items its box reaches
    /// ([`SceneLayer`]); then `O(nodes + edges)` and the indexes `O(nodes log nodes)`.
    pub fn from_layer(
        scene: Scene,
        layer: Arc<RobotLayer>,
        parent: Option<&SceneLayer>,
        term: &Termination,
    ) -> Result<Self, PrepareError> {
        let checker = scene.checker()?;
        if layer.dof() != scene.robot().dof() {
            return Err(PrepareError::Mismatch("dof"));
        }
        let obstacles = scene.obstacles();
        let scene_layer = SceneLayer::lazy(parent, &layer, &checker, obstacles, term)
            .map_err(|_| BuildError::Cancelled)?;
        let roadmap = Roadmap::from_layers(&layer, &scene_layer, scene.params().engine)
            .map_err(BuildError::Graph)?;
        if roadmap.node_count() == 0 {
            return Err(BuildError::Blocked {
                nodes: layer.node_count(),
            }
            .into());
        }
        let mut prepared = Self::assemble(scene, checker, roadmap)?;
        prepared.robot_layer = Some(layer);
        prepared.scene_layer = Some(Arc::new(scene_layer));
        Ok(prepared)
    }

    /// This scene with its all-pairs tables computed, over its completed scene layer (the
    /// same nodes; the edges a lazy layer deferred are checked now).
    ///
    /// # Errors
    /// [`BuildError::Cancelled`] when `term` fires; [`BuildError::Tables`].
    ///
    /// # Complexity
    /// That of [`Roadmap::compute_tables`].
    pub fn with_tables(&self, term: &Termination) -> Result<Self, PrepareError> {
        let engine = self.scene.params().engine;
        let (roadmap, scene_layer) = match (&self.robot_layer, &self.scene_layer) {
            (Some(layer), Some(scene_layer)) if scene_layer.is_lazy() => {
                let complete = scene_layer
                    .complete(layer, &self.checker, self.scene.obstacles(), term)
                    .map_err(|_| BuildError::Cancelled)?;
                let roadmap =
                    Roadmap::from_layers(layer, &complete, engine).map_err(BuildError::Graph)?;
                (roadmap, Some(Arc::new(complete)))
            }
            _ => (self.roadmap.clone(), self.scene_layer.clone()),
        };
        let roadmap = roadmap.compute_tables(engine, term)?;
        let mut prepared = Self::assemble(self.scene.clone(), self.checker.clone(), roadmap)?;
        // The robot layer is not needed any more: the cache of robot layers decides how
        // long it lives.
        prepared.scene_layer = scene_layer;
        Ok(prepared)
    }

    /// The scene layer it was prepared from, if it was ([`Self::from_layer`]; completed
    /// by [`Self::with_tables`]).
    pub fn scene_layer(&self) -> Option<&Arc<SceneLayer>> {
        self.scene_layer.as_ref()
    }

    fn assemble(
        scene: Scene,
        checker: Arc<CollisionChecker>,
        roadmap: Roadmap,
    ) -> Result<Self, PrepareError> {
        let points = roadmap.points();
        let mut first_node = vec![0u32; points.len() + 1];
        for n in 0..roadmap.node_count() {
            let p = roadmap.node_point(n);
            if p >= points.len() || (n > 0 && roadmap.node_point(n - 1) > p) {
                return Err(PrepareError::Mismatch("nodes are not point-major"));
            }
            first_node[p + 1] += 1;
        }
        for p in 0..points.len() {
            first_node[p + 1] += first_node[p];
        }
        let (mut with_nodes, mut ids) = (Vec::new(), Vec::new());
        for (p, point) in points.iter().enumerate() {
            if first_node[p + 1] > first_node[p] {
                with_nodes.push(*point);
                ids.push(p as u32);
            }
        }
        let index = PointIndex::new(&with_nodes, ids);
        let configs = ConfigIndex::new(roadmap.node_configs(), roadmap.dof());
        let solver = Solver::new(scene.robot());
        let robot = scene.robot();
        let reach = (0..robot.dof())
            .map(|j| {
                (0..robot.body().shapes().len())
                    .map(|s| robot.reach(j, s))
                    .fold(0.0, Real::max)
            })
            .collect();
        Ok(Self {
            scene,
            checker,
            roadmap,
            index,
            configs,
            first_node,
            solver,
            reach,
            robot_layer: None,
            scene_layer: None,
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The roadmap.
    pub fn roadmap(&self) -> &Roadmap {
        &self.roadmap
    }

    /// The collision checker.
    pub fn checker(&self) -> &CollisionChecker {
        &self.checker
    }

    /// Heap bytes held (roadmap, tables, indices, layers; the robot layer counted while it
    /// is held, until the tables are computed, although the cache of robot layers may hold
    /// it too).
    pub fn bytes(&self) -> usize {
        self.scene_layer.as_ref().map_or(0, |s| s.bytes())
            + self.robot_layer.as_ref().map_or(0, |r| r.bytes())
            + self.roadmap.bytes()
            + self.first_node.len() * 4
            + self.roadmap.points().len() * 40
            + self.configs.len() * (crate::math::MAX_DOF + 1) * 8
    }

    /// Plans from `start` to `goal`; see the [module documentation](self).
    ///
    /// # Complexity
    /// Table part: `O(k^2)` look-ups for `k` candidate nodes per end plus `O(path)`
    /// read-out; post-processing `O(path * phi grid)` IK and `O(path)` motion checks.
    pub fn plan(
        &self,
        start: &Endpoint,
        goal: &Endpoint,
        options: &PlanOptions,
        term: &Termination,
    ) -> PlanOutcome {
        staging::plan(self, start, goal, options, term)
    }

    /// The first part of [`Self::plan`], for callers that run cheap work where they are
    /// and hand only the costly rest to a worker: resolves the endpoints, reads the
    /// roadmap path and tries the direct motion (all bounded: at most a fixed number of
    /// node pairs, each a few certified motion checks) and, without `optimize`, returns
    /// the path. What is left, the local planner or the post-processing, comes back as
    /// [`FirstPart::Rest`] for [`PlanRest::finish`].
    ///
    /// The roadmap stage stops when `budget` (usually `term` with a shorter deadline)
    /// says so; if it does while `term` has not, the answer is [`FirstPart::OverBudget`]
    /// and the caller plans again with [`Self::plan`]. Every outcome, and every path,
    /// is the one [`Self::plan`] gives for the same input.
    pub fn plan_first(
        &self,
        start: &Endpoint,
        goal: &Endpoint,
        options: &PlanOptions,
        term: &Termination,
        budget: &Termination,
    ) -> FirstPart {
        staging::first(self, start, goal, options, term, Some(budget))
    }

    fn nodes_of_point(&self, p: usize) -> std::ops::Range<usize> {
        self.first_node[p] as usize..self.first_node[p + 1] as usize
    }
}
