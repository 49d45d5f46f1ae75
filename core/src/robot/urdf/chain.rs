//! [`UrdfRobot`]: the chain chosen from a [`UrdfModel`], its moving links and their
//! forward kinematics.

use super::{Collision, JointType, UrdfError, UrdfModel};
use crate::math::{Isometry3, MAX_DOF, Real, UnitQuaternion, Vector3};
use crate::robot::JointsError;
use nalgebra::{Translation3, Unit};

/// A movable joint of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic (never fixed).
    pub kind: JointType,
    /// Unit axis in the joint frame (= the frame of the link it drives).
    pub axis: Vector3,
    /// Lower bound (radians, or metres for prismatic; `-pi` for continuous).
    pub lower: Real,
    /// Upper bound (`pi` for continuous).
    pub upper: Real,
    /// `<limit velocity>` when given.
    pub velocity: Option<Real>,
    /// `<limit effort>` when given.
    pub effort: Option<Real>,
    /// Index in [`UrdfRobot::links`] of the link it drives (its child).
    pub link: usize,
}

/// A link of the robot: the base, a chain link, or a link attached to one of those by
/// fixed joints.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLink {
    /// The URDF link name.
    pub name: String,
    /// Index in [`UrdfRobot::links`] of its parent link; `None` only for the base
    /// (index 0). Always smaller than the link's own index.
    pub parent: Option<usize>,
    /// The joint origin: this link's joint frame in the parent link's frame (identity
    /// for the base).
    pub origin: Isometry3,
    /// The movable joint ([`UrdfRobot::joints`] index) whose child this link is; `None`
    /// when it hangs off its parent by a fixed joint, and for the base.
    pub joint: Option<usize>,
    /// The last movable joint between the base and this link: the joint that moves it
    /// (with all joints before it). `None`: the link is static (the base, and links fixed
    /// to the base before the first movable joint). Two links with the same `moved_by`
    /// are rigidly attached to each other; a link's `moved_by` and its parent's differ
    /// by at most its own joint (what self-collision adjacency is derived from).
    pub moved_by: Option<usize>,
    /// Index of the link in [`UrdfModel::links`].
    pub model_link: usize,
}

/// One collision geometry of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkGeometry {
    /// Index in [`UrdfRobot::links`] of the link it belongs to.
    pub link: usize,
    /// The shape and its pose in that link's frame.
    pub collision: Collision,
}

/// The part of a URDF model the planner moves, chosen by [`UrdfModel::select`].
///
/// - The chain is the path of joints from the base link down to the tip link; its
///   movable (non-fixed) joints, base to tip, are [`UrdfRobot::joints`], and joint vectors
///   `q` follow that order.
/// - Its links are the base's subtree, less every subtree behind a movable joint that is
///   not in the chain (its pose would depend on a joint nobody sets; see
///   [`UrdfRobot::excluded`]). So the links fixed to chain links (flange, hand, fingers)
///   move with them and keep their geometry, and links above the base are not part of
///   the robot.
/// - Link order ([`UrdfRobot::links`], [`UrdfRobot::link_poses`]): depth-first from the
///   base (index 0), children in the document order of their joints; a link always
///   comes after its parent.
/// - Poses are in the base link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfRobot {
    name: String,
    joints: Vec<ChainJoint>,
    links: Vec<RobotLink>,
    geometries: Vec<LinkGeometry>,
    tip: usize,
    excluded: Vec<String>,
}

/// The links on the path from `base` down to `link` (both included, base first), or
/// `None` when `link` is not in `base`'s subtree.
fn path_from(model: &UrdfModel, base: usize, link: usize) -> Option<Vec<usize>> {
    let mut path = vec![link];
    let mut l = link;
    while l != base {
        l = model.joints()[model.parent_joint(l)?].parent;
        path.push(l);
    }
    path.reverse();
    Some(path)
}

pub(super) fn select(
    model: &UrdfModel,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<UrdfRobot, UrdfError> {
    let find = |field: &'static str, name: &str| {
        model.link_index(name).ok_or(UrdfError::LinkNotFound {
            field,
            name: name.to_string(),
        })
    };
    let base = base_link.map_or(Ok(model.root()), |n| find("base_link", n))?;
    let base_name = model.links()[base].name.clone();

    // The base's subtree, parents before children (preorder, children in joint order).
    let mut subtree = Vec::new();
    let mut stack = vec![base];
    while let Some(l) = stack.pop() {
        subtree.push(l);
        stack.extend(
            model
                .child_joints(l)
                .iter()
                .rev()
                .map(|&j| model.joints()[j].child),
        );
    }

    let tip = match tip_link {
        Some(n) => find("tip_link", n)?,
        None => default_tip(model, &subtree, &base_name)?,
    };
    let path = path_from(model, base, tip).ok_or_else(|| UrdfError::TipNotBelowBase {
        base: base_name.clone(),
        tip: model.links()[tip].name.clone(),
    })?;
    // The chain's joints: the parent joints of the path's links after the base.
    let chain: Vec<usize> = path[1..]
        .iter()
        .filter_map(|&l| model.parent_joint(l))
        .filter(|&j| model.joints()[j].kind.is_movable())
        .collect();
    if chain.is_empty() {
        return Err(UrdfError::NoMovableJoint {
            base: base_name,
            tip: Some(model.links()[tip].name.clone()),
        });
    }
    if chain.len() > MAX_DOF {
        return Err(UrdfError::TooManyJoints {
            count: chain.len(),
            max: MAX_DOF,
        });
    }

    let mut links = vec![RobotLink {
        name: base_name,
        parent: None,
        origin: Isometry3::identity(),
        joint: None,
        moved_by: None,
        model_link: base,
    }];
    let mut joints: Vec<ChainJoint> = Vec::with_capacity(chain.len());
    let mut excluded = Vec::new();
    // (model link, robot index of its parent link, joint); preorder again.
    let mut stack: Vec<(usize, usize)> = model
        .child_joints(base)
        .iter()
        .rev()
        .map(|&j| (j, 0))
        .collect();
    while let Some((j, parent)) = stack.pop() {
        let mj = &model.joints()[j];
        let (joint, moved_by) = if !mj.kind.is_movable() {
            (None, links[parent].moved_by)
        } else if let Some(k) = chain.iter().position(|&c| c == j) {
            (Some(k), Some(k))
        } else {
            excluded.push(model.links()[mj.child].name.clone());
            continue;
        };
        let index = links.len();
        if let Some(k) = joint {
            // Chain joints are met in chain order: each is below the one before.
            debug_assert_eq!(k, joints.len());
            joints.push(ChainJoint {
                name: mj.name.clone(),
                kind: mj.kind,
                axis: mj.axis,
                lower: mj.lower,
                upper: mj.upper,
                velocity: mj.velocity,
                effort: mj.effort,
                link: index,
            });
        }
        links.push(RobotLink {
            name: model.links()[mj.child].name.clone(),
            parent: Some(parent),
            origin: mj.origin,
            joint,
            moved_by,
            model_link: mj.child,
        });
        stack.extend(
            model
                .child_joints(mj.child)
                .iter()
                .rev()
                .map(|&c| (c, index)),
        );
    }
    let geometries = links
        .iter()
        .enumerate()
        .flat_map(|(i, l)| {
            model.links()[l.model_link]
                .collisions
                .iter()
                .map(move |c| LinkGeometry {
                    link: i,
                    collision: c.clone(),
                })
        })
        .collect();
    // The tip is in the subtree and not behind an excluded joint (its path is the chain).
    let tip = links
        .iter()
        .position(|l| l.model_link == tip)
        .ok_or_else(|| UrdfError::TipNotBelowBase {
            base: links[0].name.clone(),
            tip: model.links()[tip].name.clone(),
        })?;
    Ok(UrdfRobot {
        name: model.name().to_string(),
        joints,
        links,
        geometries,
        tip,
        excluded,
    })
}

/// The child link of the one movable joint of `subtree` with no movable joint below it.
fn default_tip(model: &UrdfModel, subtree: &[usize], base: &str) -> Result<usize, UrdfError> {
    // movable_below[l]: some movable joint lies in l's subtree (children come after
    // parents in `subtree`, so a reverse pass sees children first).
    let mut movable_below = vec![false; model.links().len()];
    let mut tips = Vec::new();
    for &l in subtree.iter().rev() {
        for &j in model.child_joints(l) {
            let mj = &model.joints()[j];
            if mj.kind.is_movable() {
                if !movable_below[mj.child] {
                    tips.push(mj.child);
                }
                movable_below[l] = true;
            }
            movable_below[l] |= movable_below[mj.child];
        }
    }
    match tips.as_slice() {
        [] => Err(UrdfError::NoMovableJoint {
            base: base.to_string(),
            tip: None,
        }),
        [tip] => Ok(*tip),
        _ => {
            tips.sort_unstable();
            Err(UrdfError::SeveralTips {
                base: base.to_string(),
                tips: tips
                    .iter()
                    .map(|&l| model.links()[l].name.clone())
                    .collect(),
            })
        }
    }
}

impl UrdfRobot {
    /// The `<robot name>`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Degrees of freedom: movable joints of the chain.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints, base to tip (the order of joint vectors).
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// The movable joints' names, base to tip.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The links, in the order of [`UrdfRobot::link_poses`]; index 0 is the base.
    pub fn links(&self) -> &[RobotLink] {
        &self.links
    }

    /// Index of the link called `name`, if it is part of the robot. `O(links)`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the base link (always 0).
    pub fn base(&self) -> usize {
        0
    }

    /// Index of the tip link.
    pub fn tip(&self) -> usize {
        self.tip
    }

    /// All collision geometries, grouped by link in link order, each naming its link.
    pub fn geometries(&self) -> &[LinkGeometry] {
        &self.geometries
    }

    /// The links left out: the children of movable joints that are not in the chain
    /// (each with its whole subtree), in the order met.
    pub fn excluded(&self) -> &[String] {
        &self.excluded
    }

    /// Checks a joint vector: length, finiteness and bounds (with
    /// [`crate::robot::LIMIT_TOLERANCE`]), like [`crate::robot::Robot::check_joints`].
    ///
    /// # Errors
    /// [`JointsError`] naming the first offending entry.
    pub fn check_joints(&self, q: &[Real]) -> Result<(), JointsError> {
        crate::robot::check_within(q, self.joints.iter().map(|j| (j.lower, j.upper)))
    }

    /// The transform of link `i` in its parent's frame at joint vector `q` (checked).
    fn local(&self, i: usize, q: &[Real]) -> Isometry3 {
        let link = &self.links[i];
        let Some(k) = link.joint else {
            return link.origin;
        };
        let (j, v) = (&self.joints[k], q[k]);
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

    /// The pose of every link (in [`UrdfRobot::links`] order) in the base link's frame.
    ///
    /// # Errors
    /// [`JointsError`] as [`UrdfRobot::check_joints`].
    ///
    /// # Complexity
    /// `O(links)`: one pose product per link, one axis-angle per movable joint.
    pub fn link_poses(&self, q: &[Real]) -> Result<Vec<Isometry3>, JointsError> {
        let mut out = Vec::with_capacity(self.links.len());
        self.link_poses_into(q, &mut out)?;
        Ok(out)
    }

    /// As [`UrdfRobot::link_poses`], into `out` (cleared first; no allocation once it
    /// has the capacity).
    ///
    /// # Errors
    /// [`JointsError`] as [`UrdfRobot::check_joints`]; `out` is left empty.
    pub fn link_poses_into(&self, q: &[Real], out: &mut Vec<Isometry3>) -> Result<(), JointsError> {
        out.clear();
        self.check_joints(q)?;
        self.link_poses_unchecked(q, out);
        Ok(())
    }

    /// As [`UrdfRobot::link_poses_into`] without the limit check (FK is defined
    /// everywhere; the planner interpolates and perturbs freely). `q` has `dof` entries.
    pub(crate) fn link_poses_unchecked(&self, q: &[Real], out: &mut Vec<Isometry3>) {
        out.clear();
        out.push(Isometry3::identity());
        for i in 1..self.links.len() {
            let parent = self.links[i]
                .parent
                .map_or(Isometry3::identity(), |p| out[p]);
            out.push(parent * self.local(i, q));
        }
    }

    /// The tip link's pose in the base frame.
    ///
    /// # Errors
    /// [`JointsError`] as [`UrdfRobot::check_joints`].
    ///
    /// # Complexity
    /// `O(depth of the tip)`: only the links on the way to it.
    pub fn tip_pose(&self, q: &[Real]) -> Result<Isometry3, JointsError> {
        self.check_joints(q)?;
        Ok(self.tip_pose_unchecked(q))
    }

    /// As [`UrdfRobot::tip_pose`] without the limit check.
    pub(crate) fn tip_pose_unchecked(&self, q: &[Real]) -> Isometry3 {
        let mut pose = Isometry3::identity();
        let mut i = self.tip;
        while let Some(p) = self.links[i].parent {
            pose = self.local(i, q) * pose;
            i = p;
        }
        pose
    }
}
