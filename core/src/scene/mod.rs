//! Scenes: the robot, its obstacles and the roadmap parameters that together determine a
//! prepared roadmap.

mod obstacle;

pub use obstacle::{
    IDENTITY_ROTATION, MAX_COORDINATE, MAX_MESH_TRIANGLES, MAX_MESH_VERTICES, Obstacle,
    ObstacleError,
};

/// The paper's obstacle: a 10 x 13 x 10 cm box, placed (the paper gives no position) so
/// that it blocks the straight end-effector line from the paper's start (5, 10, 20) to its
/// goal (0, 20, 0) while the start and goal configurations
/// `(1.11, 1.23, -0.13, -4.07, 0)` and `(1.57, 1.02, -1.82, -1.82, 0)` stay clear of it.
pub fn paper_box() -> Obstacle {
    Obstacle::Box {
        center: PAPER_BOX_CENTER,
        size: [10.0, 13.0, 10.0],
        rotation: IDENTITY_ROTATION,
    }
}

/// Centre of [`paper_box`]: the box spans x in [1.5, 11.5], y in [9, 22], z in [4, 14].
pub const PAPER_BOX_CENTER: [crate::math::Real; 3] = [6.5, 15.5, 9.0];
/// The paper's start configuration (t5 = 0).
pub const PAPER_START: [crate::math::Real; 5] = [1.11, 1.23, -0.13, -4.07, 0.0];
/// The paper's goal configuration (t5 = 0).
pub const PAPER_GOAL: [crate::math::Real; 5] = [1.57, 1.02, -1.82, -1.82, 0.0];
