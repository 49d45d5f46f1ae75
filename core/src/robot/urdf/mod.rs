//! Robots from URDF (and SRDF) documents: a parsed tree ([`UrdfModel`]), the chain the
//! planner moves ([`UrdfRobot`], chosen by base and tip link) and its forward kinematics.
//!
//! Pure data and arithmetic: no I/O (mesh files are named, never opened) and no panics
//! on any input. The XML parser (roxmltree) refuses DTDs, so no entity is ever expanded.
//!
//! # What is read, per the URDF specification
//! - `<link name>` with its `<collision>` elements (each with an optional `<origin>` and
//!   a `<geometry>` holding `<sphere radius>`, `<box size>`, `<cylinder radius length>`
//!   (axis along the collision frame's `z`) or `<mesh filename scale>`; of several shapes
//!   in one `<geometry>`, the first is taken, as urdfdom does). `<visual>`, `<inertial>`
//!   and everything else are ignored.
//! - `<joint name type>` with `<parent link>`, `<child link>`, `<origin xyz rpy>`
//!   (defaults zero; `rpy` is fixed-axis roll about `x`, then pitch about `y`, then yaw
//!   about `z`: `R = Rz(yaw) Ry(pitch) Rx(roll)`), `<axis xyz>` (default `1 0 0`,
//!   normalised; zero is an error for movable joints; ignored for fixed ones) and
//!   `<limit lower upper velocity effort>` (required for `revolute` and `prismatic`;
//!   `lower`/`upper` default to 0 as in the specification; radians or metres).
//! - Joint types: `revolute`, `prismatic`, `fixed`, and `continuous`, whose bounds are
//!   always `[-pi, pi]` (any `lower`/`upper` given is ignored: one turn covers every
//!   pose). `floating` and `planar` are refused, and so is a `<mimic>` on a movable
//!   joint (a `<mimic>` on a fixed joint, as the Panda's finger joint has, means nothing
//!   and is ignored).
//! - The child link's frame is `parent frame * origin * motion(q)`, the motion being a
//!   rotation by `q` about the axis (revolute, continuous) or a translation by `q` along
//!   it (prismatic).
//!
//! Numbers must be finite; lengths and positions at most [`MAX_LENGTH`] in magnitude,
//! angles (`rpy`, revolute limits) at most [`MAX_LIMIT`].
//!
//! # Example
//! ```
//! use armplan_core::robot::urdf::UrdfModel;
//! let urdf = r#"<robot name="r">
//!   <link name="a"/> <link name="b"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
//!   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
//!     <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
//! </robot>"#;
//! let robot = UrdfModel::parse(urdf).unwrap().select(None, None).unwrap();
//! assert_eq!(robot.joint_names(), ["j"]);
//! let tip = robot.tip_pose(&[0.5]).unwrap();
//! assert!((tip.translation.vector.z - 1.0).abs() < 1e-12);
//! ```

mod chain;
mod error;
pub mod mesh;
mod parse;
mod srdf;

pub use chain::{ChainJoint, LinkGeometry, RobotLink, UrdfRobot};
pub use error::UrdfError;
pub use srdf::{parse_srdf, parse_srdf_with};

use super::{MAX_LENGTH, MAX_LIMIT};
use crate::math::{Isometry3, Real, Vector3};

/// Size limits checked before and while parsing, so a hostile document costs bounded
/// time and memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UrdfLimits {
    /// Largest document, in bytes (checked before parsing).
    pub max_bytes: usize,
    /// Most `<link>` elements.
    pub max_links: usize,
    /// Most `<joint>` elements.
    pub max_joints: usize,
    /// Most `<collision>` elements, all links together.
    pub max_geometries: usize,
}

impl Default for UrdfLimits {
    /// 4 MiB, 256 links, 256 joints, 4,096 collision geometries.
    fn default() -> Self {
        Self {
            max_bytes: 4 << 20,
            max_links: 256,
            max_joints: 256,
            max_geometries: 4096,
        }
    }
}

/// A collision shape, in its collision frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A ball about the frame's origin; radius > 0.
    Sphere {
        /// Radius.
        radius: Real,
    },
    /// A box centred on the origin with full side lengths `size` (each > 0).
    Box {
        /// Full side lengths along x, y, z.
        size: [Real; 3],
    },
    /// A solid cylinder about the frame's `z` axis, centred on the origin.
    Cylinder {
        /// Radius, > 0.
        radius: Real,
        /// Full length along `z`, > 0.
        length: Real,
    },
    /// A mesh file, not opened here (resolved later); scale components > 0.
    Mesh {
        /// The `filename` attribute as written (e.g. `package://...`).
        filename: String,
        /// Scale along x, y, z (default `1 1 1`).
        scale: [Real; 3],
    },
}

/// One `<collision>` element: a shape and its pose in the link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// Collision frame in the link frame (`<origin>`; identity when absent).
    pub origin: Isometry3,
    /// The shape.
    pub geometry: Geometry,
}

/// One `<link>`.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfLink {
    /// Its name (unique in the model).
    pub name: String,
    /// Its collision geometry, in document order.
    pub collisions: Vec<Collision>,
}

/// A joint type the model supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointType {
    /// Rotation about the axis within `[lower, upper]` (radians).
    Revolute,
    /// Unlimited rotation about the axis; bounds `[-pi, pi]`.
    Continuous,
    /// Translation along the axis within `[lower, upper]` (metres).
    Prismatic,
    /// No motion.
    Fixed,
}

impl JointType {
    /// Whether the joint has a value (every type but [`JointType::Fixed`]).
    pub fn is_movable(self) -> bool {
        self != JointType::Fixed
    }
}

/// One `<joint>`, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// Its name (unique in the model).
    pub name: String,
    /// Its type.
    pub kind: JointType,
    /// Index of the parent link in [`UrdfModel::links`].
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Joint frame in the parent link's frame (`<origin>`).
    pub origin: Isometry3,
    /// Unit axis in the joint frame; `(1, 0, 0)` for fixed joints.
    pub axis: Vector3,
    /// Lower bound of the joint value: `lower` (revolute, prismatic), `-pi`
    /// (continuous), 0 (fixed).
    pub lower: Real,
    /// Upper bound: `upper`, `pi` or 0 likewise.
    pub upper: Real,
    /// `<limit velocity>` when given (rad/s or m/s).
    pub velocity: Option<Real>,
    /// `<limit effort>` when given.
    pub effort: Option<Real>,
}

/// A parsed, validated URDF document: one tree of links joined by joints.
///
/// Invariants (established by [`UrdfModel::parse`]): names are unique; every joint's
/// links exist; every link but the root has exactly one parent joint; every link is
/// reachable from the root; all numbers are finite and within range.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfModel {
    name: String,
    links: Vec<UrdfLink>,
    joints: Vec<UrdfJoint>,
    root: usize,
    // Per link: the joint whose child it is (None for the root).
    parent_joint: Vec<Option<usize>>,
    // Per link: the joints whose parent it is, in document order.
    child_joints: Vec<Vec<usize>>,
}

impl UrdfModel {
    /// Parses a URDF document with the default [`UrdfLimits`].
    ///
    /// # Errors
    /// [`UrdfError`] naming the element at fault; see [`UrdfModel::parse_with`].
    pub fn parse(urdf: &str) -> Result<Self, UrdfError> {
        Self::parse_with(urdf, &UrdfLimits::default())
    }

    /// Parses a URDF document within `limits`.
    ///
    /// # Errors
    /// Over a limit ([`UrdfError::TooLarge`]), a DTD, not XML (with the position), no
    /// `<robot>` root, no links, missing or malformed attributes and numbers, duplicate
    /// names, a joint naming a missing link, a link with two parents, a cycle or several
    /// roots, an unknown or unsupported joint type, `lower > upper`, a zero axis on a
    /// movable joint, a non-positive size, an unknown geometry.
    ///
    /// # Complexity
    /// `O(bytes + links + joints)` time and memory.
    pub fn parse_with(urdf: &str, limits: &UrdfLimits) -> Result<Self, UrdfError> {
        parse::parse(urdf, limits)
    }

    /// The `<robot name>`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All links, in document order.
    pub fn links(&self) -> &[UrdfLink] {
        &self.links
    }

    /// All joints, in document order.
    pub fn joints(&self) -> &[UrdfJoint] {
        &self.joints
    }

    /// Index of the root link (the one link without a parent joint).
    pub fn root(&self) -> usize {
        self.root
    }

    /// Index of the link called `name`. `O(links)`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The joint whose child is link `link` (`None` for the root).
    pub fn parent_joint(&self, link: usize) -> Option<usize> {
        self.parent_joint.get(link).copied().flatten()
    }

    /// The joints whose parent is link `link`, in document order.
    pub fn child_joints(&self, link: usize) -> &[usize] {
        self.child_joints.get(link).map_or(&[], Vec::as_slice)
    }

    /// Selects the chain the planner moves: see [`UrdfRobot`].
    ///
    /// `base_link` defaults to the root. `tip_link` defaults to the end of the only chain
    /// of movable joints below the base: the child link of the one movable joint with no
    /// movable joint below it.
    ///
    /// # Errors
    /// [`UrdfError::LinkNotFound`], [`UrdfError::TipNotBelowBase`],
    /// [`UrdfError::SeveralTips`] (no tip given and the movable joints branch; it names
    /// the candidate tips), [`UrdfError::NoMovableJoint`],
    /// [`UrdfError::TooManyJoints`] (more than [`crate::math::MAX_DOF`]).
    ///
    /// # Complexity
    /// `O(links + joints)`.
    pub fn select(
        &self,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> Result<UrdfRobot, UrdfError> {
        chain::select(self, base_link, tip_link)
    }
}
