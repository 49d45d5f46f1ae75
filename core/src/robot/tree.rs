//! The kinematic tree of a URDF robot, compiled for forward kinematics: every link's pose
//! from the joint vector, without limit checks (FK is defined everywhere; the planner
//! interpolates and perturbs freely and checks limits where they matter).

use super::urdf::{JointType, UrdfRobot};
use crate::math::{Isometry3, Real, UnitQuaternion};
use nalgebra::{Translation3, Unit};

/// A URDF chain with its link order fixed (parents before children), ready for FK.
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

    /// The transform of link `i` in its parent's frame at joint vector `q`.
    #[inline]
    fn local(&self, i: usize, q: &[Real]) -> Isometry3 {
        let link = &self.chain.links()[i];
        let Some(k) = link.joint else {
            return link.origin;
        };
        let j = &self.chain.joints()[k];
        let v = q[k];
        let motion = match j.kind {
            JointType::Prismatic => {
                Isometry3::from_parts(Translation3::from(j.axis * v), UnitQuaternion::identity())
            }
            JointType::Revolute | JointType::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Unit::new_unchecked(j.axis), v),
            ),
            JointType::Fixed => Isometry3::identity(),
        };
        link.origin * motion
    }

    /// Every link's pose in the base frame, in link order, into `out` (cleared first).
    ///
    /// # Complexity
    /// `O(links)`: one pose product per link, one axis-angle per movable joint.
    pub fn link_poses_into(&self, q: &[Real], out: &mut Vec<Isometry3>) {
        out.clear();
        out.push(Isometry3::identity());
        for i in 1..self.link_count() {
            let parent = self.chain.links()[i]
                .parent
                .map_or(Isometry3::identity(), |p| out[p]);
            out.push(parent * self.local(i, q));
        }
    }

    /// The tip link's pose, computing only the links on the way to it.
    pub fn tip_pose(&self, q: &[Real]) -> Isometry3 {
        let links = self.chain.links();
        let mut pose = Isometry3::identity();
        let mut i = self.chain.tip();
        while let Some(p) = links[i].parent {
            pose = self.local(i, q) * pose;
            i = p;
        }
        pose
    }
}
