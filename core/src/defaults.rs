//! Tuned defaults, in one documented place (after OMPL's `MagicConstants.h`).
//!
//! Every roadmap parameter a scene may omit takes its value from here, and the scene hash
//! is computed after these defaults are filled in, so writing a default out or leaving it
//! out gives the same scene.

use crate::math::Real;

/// Valid Monte-Carlo samples (end-effector points) per roadmap. 2,000 points on two
/// sheets plus the sampled layer give about 4,500 nodes, whose all-pairs tables take about
/// 121 MB.
pub const SAMPLES: usize = 2_000;
/// Seed of the Monte-Carlo sampler.
pub const SEED: u64 = 1;
/// Safety margin added to every link radius (robot units). Zero: the model as given.
pub const MARGIN: Real = 0.0;
/// Configurations per point (IK sheets): elbow up and elbow down.
pub const SHEETS: usize = 2;
/// Approach angles tried per point and branch by the analytic IK (grid over `[-pi, pi)`).
pub const PHI_GRID: usize = 32;
/// Largest per-joint difference (radians) of a kept roadmap edge between two points.
pub const MAX_EDGE_STEP: Real = 1.0;
/// Largest per-joint difference (radians) of a self-motion edge (one point, two sheets).
pub const MAX_SELF_MOTION_STEP: Real = std::f64::consts::PI;
/// One point in this many gives its own sampled configuration as a node of the sampled
/// layer (joint-space coverage beside the IK sheets). Measured on the paper scene and the
/// Panda workcell (`coverage` tool, docs/design.md): every point (1) answers 100% / 97%
/// of random pairs from the tables but makes the paper's tables 216 MB and its build
/// 2.7 s; every fourth point answers 99% / 97% with 4,500 nodes (121 MB, 1.5 s).
pub const SAMPLED_LAYER_EVERY: usize = 4;
/// Joint-space nearest neighbours (any layer) each sampled-layer node is offered as
/// roadmap edges: more connects the joint-space layer better, at one certified motion
/// check each.
pub const JOINT_LAYER_NEIGHBOURS: usize = 10;
/// Largest per-joint difference (radians) of a kept joint-layer edge.
pub const MAX_JOINT_LAYER_STEP: Real = std::f64::consts::PI;
/// Candidate draws allowed per requested sample before sampling gives up.
pub const ATTEMPTS_PER_SAMPLE: usize = 200;
/// Neighbours per point used instead of Delaunay edges when the point cloud is flat.
pub const FLAT_NEIGHBOURS: usize = 12;
/// The most samples a roadmap may ask for (tables grow with the square).
pub const MAX_SAMPLES: usize = 30_000;
/// Joint step (radians) between evaluations when integrating the end-effector trace
/// length of a motion.
pub const TRACE_STEP: Real = 0.1;

// --- Query planner tunables -------------------------------------------------------------
//
// Each trades answer quality against query time; none changes what a roadmap build
// produces (so none is part of the scene hash). Changing one changes answers: the
// service's byte-identical-answer checks would show it.

/// Default refining step (radians), [`crate::planner::PlanOptions::step`]: the largest
/// per-joint difference between returned waypoints of an optimised path, as in the
/// paper. Smaller gives more waypoints (finer execution), no other change.
pub const PLAN_STEP: Real = 0.8;
/// Smallest refining step (radians) the planner subdivides to: bounds the waypoints of a
/// path of joint length `L` by about `L / MIN_STEP`, whatever a request asks.
pub const MIN_STEP: Real = 0.01;
/// Default weight of the difference to the goal configuration in path point optimisation
/// (the paper's `e2`): higher pulls interior waypoints towards the goal's posture at the
/// cost of larger steps between them.
pub const GOAL_WEIGHT: Real = 0.1;
/// Default seed of the shortcutting and local planner RNG.
pub const PLAN_SEED: u64 = 1;
/// Default roadmap points tried around each endpoint (their nodes on every layer), and
/// nodes nearest in joint space: more finds connections past obstacles more often, at
/// `O(k^2)` table look-ups, up to `k` IK solves and a few certified motion checks per
/// candidate node. Measured (`coverage` tool, 200 random pairs): 6 answers as many from
/// the tables as 8 on the paper scene (199) and the Panda (196), with the paper's
/// table-path median 42 us instead of 58 us; 4 loses three Panda pairs.
pub const NEIGHBOURS: usize = 6;
/// Default iteration budget of the local planner (RRT-Connect): more solves harder
/// queries the roadmap misses, at up to that many certified motion checks.
pub const LOCAL_ITERATIONS: usize = 4_000;
/// Largest per-joint difference (radians) of a connection motion between an endpoint and
/// a roadmap node: larger accepts longer (riskier, costlier to certify) connections.
pub const MAX_CONNECTION_STEP: Real = std::f64::consts::PI;
/// Approach angles (uniform over `[-pi, pi)`) tried when a Cartesian endpoint needs
/// configurations of its own (fallbacks, and telling "unreachable" from "in collision"):
/// more finds narrow collision-free postures, at four IK solves per angle.
pub const ENDPOINT_PHI_GRID: usize = 64;
/// Solutions of a Cartesian endpoint (those nearest the other end's joints) whose
/// joint-space neighbours in the roadmap become connection candidates: more connects
/// more goals through the roadmap, at `NEIGHBOURS` candidates each.
pub const FREE_SOLUTION_SEEDS: usize = 3;
/// Default position tolerance of a pose goal (robot units: 1 mm for a robot in metres).
pub const POSE_TOLERANCE_POSITION: Real = 1e-3;
/// Default orientation tolerance of a pose goal (radians).
pub const POSE_TOLERANCE_ANGLE: Real = 0.01;
/// Random restarts of pose IK when an endpoint's seeds (nearby roadmap nodes, the middle
/// of the limits) find too few collision-free solutions: more tells "unreachable" from
/// "hard to reach" better, at one damped-least-squares solve each.
pub const POSE_RESTARTS: usize = 48;
/// Collision-free pose solutions an endpoint collects before it stops restarting.
pub const POSE_SOLUTIONS: usize = 8;
/// Seed of pose IK's random restarts (fixed: answers are deterministic).
pub const POSE_RESTART_SEED: u64 = 0x706f7365;
/// Uniform approach angles tried per waypoint by path point optimisation: more gives a
/// better optimum, at four IK solves and one validity check per angle and waypoint.
pub const OPTIMISE_PHI_GRID: usize = 8;
/// Approach-angle offsets (radians) tried around a waypoint's own by path point
/// optimisation: the fine search next to the current posture.
pub const OPTIMISE_LOCAL_PHI: [Real; 4] = [-0.3, -0.15, 0.15, 0.3];
/// Re-runs of the optimisation's dynamic program after forbidding failed transitions:
/// more rescues more optimisations, each re-run certifying the new transitions.
pub const OPTIMISE_ROUNDS: usize = 6;
/// Largest per-joint difference (radians) of a new transition in path point optimisation.
pub const OPTIMISE_MAX_TRANSITION_STEP: Real = std::f64::consts::PI;
/// Joint step (radians) a path is subdivided to before shortcutting, so shortcuts can
/// start and end inside the original segments (measured on the paper scene: hard-pair
/// paths 3% shorter than shortcutting between the original waypoints only), at more
/// shortcut attempts.
pub const SHORTCUT_DENSITY: Real = 0.5;
/// Depth of the midpoint recursion of straightening (up to `2^depth` pieces a segment):
/// deeper pulls traces closer to their chords, at more IK solves and motion checks.
pub const STRAIGHTEN_DEPTH: usize = 4;
/// A segment whose end-effector trace is within this factor of its chord is left as it is
/// by straightening: lower straightens more, at more work for little gain.
pub const STRAIGHT_ENOUGH: Real = 1.01;
/// Largest per-joint change (radians) of one local-planner extension: larger explores
/// faster but each extension's motion check fails more often near obstacles.
pub const RRT_EXTEND_STEP: Real = 0.5;
/// Share of the local planner's samples that are the other tree's root instead of a
/// uniform draw (goal bias): more heads straight for the goal in open space, fewer
/// explores around obstacles.
pub const RRT_GOAL_BIAS: f64 = 0.05;
/// Distance (robot units) within which a Cartesian endpoint is taken as the other
/// endpoint's own end-effector point, so the query is a null motion (zero-length path).
pub const NULL_MOTION_TOLERANCE: Real = 1e-9;

// --- Roadmap build tunables outside the scene parameters ---------------------------------

/// Labelled neighbours used as numerical IK seeds by the continuation on sheets for arms
/// without the analytic solver: more labels more points, at one IK solve per seed.
pub const NUMERIC_SEEDS: usize = 3;
/// Null-space steps of the numerical "solve near a posture": more comes closer to the
/// seed posture, at one DLS solve per step.
pub const POSTURE_STEPS: usize = 12;
/// Fraction of the null-space difference taken per posture step (stability vs speed).
pub const POSTURE_GAIN: Real = 0.5;

// --- Trajectory (time parameterisation) tunables ------------------------------------------

/// Default blend tolerance of [`crate::trajectory::TrajectoryOptions::max_deviation`]: the
/// largest distance (L2, joint space, radians) a corner's circular blend may keep from the
/// corner. Larger blends cut corners more (faster, since the arm need not slow down as much
/// for a wider arc) at a larger departure from the certified waypoint polyline; 0 stops at
/// every corner.
pub const TRAJECTORY_MAX_DEVIATION: Real = 0.01;
/// Default sampling step (seconds) of [`crate::trajectory::Trajectory::samples`]: smaller
/// gives more points (finer execution), no other change.
pub const TRAJECTORY_DT: Real = 0.01;

// --- Trajectory limits -------------------------------------------------------------------

/// Joint velocity limit (rad/s, or m/s for a prismatic joint) of a trajectory when neither
/// the request nor the robot (URDF `<limit velocity>`) gives one.
pub const VELOCITY_LIMIT: Real = 1.0;
/// Joint acceleration limit (rad/s^2, or m/s^2) of a trajectory when the request gives
/// none (URDF has no acceleration limits).
pub const ACCELERATION_LIMIT: Real = 2.0;
