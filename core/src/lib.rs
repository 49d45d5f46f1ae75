//! # armplan-core: the pure planning core
//!
//! Synchronous, deterministic, no async and no HTTP. The pipeline (after Pi et al., corrected
//! as in `DESIGN.md`): Monte-Carlo joint samples, forward kinematics to an end-effector point
//! cloud, collision filtering, a 3D Delaunay tetrahedral roadmap with IK continuation on
//! sheets, all-pairs shortest-path tables, then queries answered from the tables and
//! post-processed by IK path-point optimisation, refining and shortcutting.
//!
//! Modules, one concept each:
//! - [`math`]: the scalar/point/pose vocabulary.
//! - [`termination`]: deadlines and cancel flags passed into long loops.
//! - [`defaults`]: tuned defaults in one place.
//! - [`robot`]: the DH chain, forward and inverse kinematics.
//! - [`scene`]: robot + obstacles + roadmap parameters, validated, and the canonical hash.
//! - [`collision`]: state validity, clearance and certified motion checks (parry3d).
//! - [`sampling`]: seeded Monte-Carlo collision-free samples.
//! - [`delaunay`]: exact, degeneracy-proof 3-D Delaunay tetrahedralisation of point clouds.
//! - [`all_pairs`]: all-pairs shortest-path tables (Floyd-Warshall, Dijkstra) and path read-out.
//! - [`roadmap`]: the roadmap build (IK continuation on sheets, certified edges) and its
//!   storage format.
//! - [`spatial`]: k-nearest queries over points (k-d tree).
//! - [`planner`]: queries: connection, table path, optimisation, refining, local planner.
#![warn(missing_docs)]

pub mod all_pairs;
pub mod collision;
pub mod defaults;
pub mod delaunay;
pub mod math;
pub mod planner;
pub mod roadmap;
pub mod robot;
pub mod sampling;
pub mod scene;
pub mod spatial;
pub mod termination;
