//! Inverse kinematics: Cartesian end-effector point to joint vectors.
//!
//! - [`PiArm`]: the analytic solver of the paper's arm family (a yaw joint, three parallel
//!   pitch joints, a wrist roll; modified DH). A point has a one-parameter family of
//!   solutions, parametrised by the approach angle `phi = t2 + t3 + t4` (DH angles), times
//!   elbow up/down times shoulder front/back ([`Branch`]).
//! - [`solve_position`]: damped least squares for any chain (position only), seeded.
//! - [`solve_pose`]: damped least squares on the 6-D pose error (position and orientation)
//!   for any chain, with [`solve_pose_restarts`] over seeds and random restarts.
//! - [`Solver`]: the seam every caller uses: the analytic solver where one exists, the
//!   numerical one otherwise, with one approach-angle grid ([`phi_grid`]), one "every
//!   solution for a point under constraints" and one "the solution near a seed".

mod analytic;
mod numeric;
mod pose;
mod solver;

pub use analytic::{Branch, Elbow, IkSolution, PiArm, Shoulder};
pub use numeric::{DlsParams, solve_position, solve_position_near_posture};
pub use pose::{PoseError, PoseTarget, PoseTolerance, solve_pose, solve_pose_restarts};
pub use solver::{Constraints, ConstraintsUnsupported, Solution, Solver, phi_grid};

use crate::math::Real;

/// Why no joint vector was found.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The point lies outside the workspace for the requested approach angle/branch.
    #[error("the point is out of reach")]
    Unreachable,
    /// A solution exists geometrically, but joint `joint` falls outside its limits.
    #[error("the solution violates the limits of joint {joint}")]
    OutOfLimits {
        /// Index of the first joint out of limits.
        joint: usize,
    },
    /// The numerical solver stopped with this residual distance.
    #[error("the numerical solver did not converge (residual {residual})")]
    NotConverged {
        /// Distance from the end effector to the target at the end.
        residual: Real,
    },
}
