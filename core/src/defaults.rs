//! Tuned defaults, in one documented place (after OMPL's `MagicConstants.h`).
//!
//! Every roadmap parameter a scene may omit takes its value from here, and the scene hash
//! is computed after these defaults are filled in, so writing a default out or leaving it
//! out gives the same scene.

use crate::math::Real;

/// Valid Monte-Carlo samples (end-effector points) per roadmap. 2,000 points on two
/// sheets give about 4,000 nodes, whose all-pairs tables take about 96 MB.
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
/// Candidate draws allowed per requested sample before sampling gives up.
pub const ATTEMPTS_PER_SAMPLE: usize = 200;
/// Neighbours per point used instead of Delaunay edges when the point cloud is flat.
pub const FLAT_NEIGHBOURS: usize = 12;
/// The most samples a roadmap may ask for (tables grow with the square).
pub const MAX_SAMPLES: usize = 30_000;
/// Joint step (radians) between evaluations when integrating the end-effector trace
/// length of a motion.
pub const TRACE_STEP: Real = 0.1;
