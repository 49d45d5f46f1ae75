//! # armplan-core: the pure planning core
//!
//! Synchronous, deterministic, no async and no HTTP. The pipeline (after Pi, Zhang, Zhang,
//! Li and Yu, "Research on robot manipulator path planning based on Delaunay map",
//! corrected as in docs/design.md, Corrections to the paper): Monte-Carlo joint samples,
//! forward kinematics to an end-effector point cloud, collision filtering, a 3D Delaunay
//! tetrahedral roadmap with IK continuation on sheets, all-pairs shortest-path tables, then
//! queries answered from the tables and post-processed by IK path-point optimisation,
//! refining and shortcutting.
//!
//! Modules, one concept each:
//! - [`math`]: the scalar/point/pose vocabulary.
//! - [`termination`]: deadlines and cancel flags passed into long loops.
//! - [`defaults`]: tuned defaults and planner tunables in one place, each saying what it
//!   trades.
//! - [`robot`]: the DH chain, forward kinematics, and the IK seam [`robot::ik::Solver`]
//!   (analytic for the paper's arm family, numerical otherwise).
//! - [`geometry`]: obstacle geometry as plain data (`Obstacle`, its validation errors and
//!   coordinate limits); no parry types.
//! - [`collision`]: state validity, clearance and certified motion checks (parry3d), and
//!   the collision-model version stored roadmaps record.
//! - [`sampling`]: seeded Monte-Carlo collision-free samples.
//! - [`delaunay`]: exact, degeneracy-proof 3-D Delaunay tetrahedralisation of point clouds.
//! - [`all_pairs`]: all-pairs shortest-path tables (Floyd-Warshall, Dijkstra) and path read-out.
//! - [`spatial`]: k-nearest queries over points (k-d tree).
//! - [`roadmap`]: the roadmap build (IK continuation on sheets, certified edges) and its
//!   storage format.
//! - [`scene`]: robot + obstacles + roadmap parameters, validated and hashed: the unit a
//!   roadmap is built from; it builds its collision world once and shares it.
//! - [`trajectory`]: time-optimal parameterisation of a joint-space path (Kunz & Stilman):
//!   circular blends, phase-plane integration to velocity and acceleration limits, samples
//!   and the blended geometry for certification.
//! - [`planner`]: queries: endpoint resolution, connection search, staging, optimisation,
//!   refining, the local planner; the typed outcome; timed trajectories of its paths with
//!   their blends certified.
//!
//! # Dependency order
//! Each module uses only modules above it (read from the `use` lines; no circles):
//!
//! ```text
//! math, termination
//! defaults            -> math
//! robot               -> math, defaults
//! geometry            -> math
//! collision           -> math, robot, geometry
//! sampling            -> math, termination, collision
//! delaunay, spatial   -> math
//! all_pairs           -> termination
//! roadmap             -> math, termination, defaults, robot, collision, sampling,
//!                        delaunay, all_pairs, spatial
//! scene               -> math, robot, geometry, collision, roadmap
//! trajectory          -> math, defaults
//! planner             -> everything above
//! ```
#![warn(missing_docs)]

pub mod all_pairs;
pub mod collision;
pub mod defaults;
pub mod delaunay;
pub mod geometry;
pub mod math;
pub mod planner;
pub mod roadmap;
pub mod robot;
pub mod sampling;
pub mod scene;
pub mod spatial;
pub mod termination;
pub mod trajectory;
