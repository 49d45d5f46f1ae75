//! The kinematic tree of a URDF robot as the planning robot uses it: every link's pose
//! from the joint vector without limit checks (FK is defined everywhere; the planner
//! interpolates and perturbs freely and checks limits where they matter). The FK itself
//! is the chain's ([`UrdfRobot`]), written once.

use super::urdf::UrdfRobot;
use crate::math::{Isometry3, Real};

/// A URDF chain (links ordered parents before children), ready for FK.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Tree {
    chain: UrdfRobot,
}

impl Tree {
    pub fn new(chain: UrdfRobot) -> Self {
        Self { chain }
    }

    /// The chain it was built from.
    pub fn chain(&self) -> &UrdfRobot {
        &self.chain
    }

    /// Number of links.
    pub fn link_count(&self) -> usize {
        self.chain.links().len()
    }

    /// Every link's pose in the base frame, in link order, into `out` (cleared first).
    ///
    /// # Complexity
    /// `O(links)`: one pose product per link, one axis-angle per movable joint.
    pub fn link_poses_into(&self, q: &[Real], out: &mut Vec<Isometry3>) {
        self.chain.link_poses_unchecked(q, out);
    }

    /// The tip link's pose, computing only the links on the way to it.
    pub fn tip_pose(&self, q: &[Real]) -> Isometry3 {
        self.chain.tip_pose_unchecked(q)
    }
}
