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
//! - [`all_pairs`]: all-pairs shortest-path tables (Floyd-Warshall or Dijkstra) with
//!   next-hop path read-out.
#![warn(missing_docs)]

pub mod all_pairs;
pub mod math;
pub mod termination;
