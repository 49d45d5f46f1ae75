//! [`UrdfError`]: why a URDF or SRDF document, or a chain selection, was refused.

use crate::math::{Real, Short};

/// Why a URDF or SRDF document, or a base/tip selection, was refused.
///
/// Every variant about an element carries its path in `field`, written as
/// `link[NAME]` / `joint[NAME]` (or `link#K` / `joint#K`, the K-th such element of the
/// document counting from 0, while its name is not known yet) followed by the child
/// elements and the attribute, e.g. `joint[panda_joint3].origin.rpy` or
/// `link[panda_hand].collision[2].geometry.sphere.radius`; [`UrdfError::field`] returns
/// it. Messages name the element too, so they can be shown as they are.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The document is larger than [`super::UrdfLimits::max_bytes`], or has more links,
    /// joints or collision geometries than the limits allow.
    #[error("the document has more {what} than the limit of {max}")]
    TooLarge {
        /// `bytes`, `links`, `joints`, `collision geometries` or `XML nodes`.
        what: &'static str,
        /// The limit.
        max: usize,
    },
    /// A document type declaration (`<!DOCTYPE ...>`): refused, so no entity is ever
    /// expanded (no "billion laughs").
    #[error("documents with a DTD (<!DOCTYPE ...>) are refused")]
    Dtd,
    /// Not well-formed XML.
    #[error("not well-formed XML at line {line}, column {column}: {message}")]
    Xml {
        /// The XML parser's message.
        message: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
    },
    /// The root element is not `<robot>`.
    #[error("the root element is <{found}>, expected <robot>")]
    NoRobot {
        /// The root element's name.
        found: String,
    },
    /// No `<link>` element.
    #[error("the robot has no links")]
    NoLinks,
    /// A required attribute is missing or empty.
    #[error("{field} is missing")]
    MissingAttribute {
        /// The attribute's path.
        field: String,
    },
    /// A required child element is missing.
    #[error("{field} is missing")]
    MissingElement {
        /// The element's path.
        field: String,
    },
    /// Two links, or two joints, share a name.
    #[error("{field}: the name {name:?} is used twice")]
    DuplicateName {
        /// The second element's path.
        field: String,
        /// The name.
        name: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("{field} names the link {link:?}, which does not exist")]
    UnknownLink {
        /// `joint[NAME].parent` or `joint[NAME].child`.
        field: String,
        /// The name given.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link {link:?} has two parents: joints {first:?} and {second:?}")]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second.
        second: String,
    },
    /// The joints form a cycle: the named links are not reachable from a root.
    #[error("the joints form a cycle through the links {links:?}")]
    Cycle {
        /// The links on or below the cycle (document order, at most 8).
        links: Vec<String>,
    },
    /// More than one link has no parent joint: not one tree.
    #[error("the robot is not one tree: {roots:?} have no parent joint")]
    SeveralRoots {
        /// The parentless links (document order, at most 8).
        roots: Vec<String>,
    },
    /// A joint `type` the URDF specification does not define.
    #[error("joint[{joint}].type {kind:?} is not a URDF joint type")]
    UnknownJointType {
        /// The joint.
        joint: String,
        /// The type given.
        kind: String,
    },
    /// A joint type the planner does not support (`floating`, `planar`), or a movable
    /// joint with `<mimic>`.
    #[error("joint[{joint}]: {what} is not supported")]
    Unsupported {
        /// The joint.
        joint: String,
        /// `type "floating"`, `type "planar"` or `<mimic>`.
        what: String,
    },
    /// A number that does not parse, or a list of the wrong length.
    #[error("{field} = {value:?} is not {expected}")]
    Malformed {
        /// The attribute's path.
        field: String,
        /// The text given.
        value: String,
        /// `a number` or `N numbers separated by spaces`.
        expected: String,
    },
    /// NaN or infinity.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// The attribute's path.
        field: String,
    },
    /// A number beyond the accepted magnitude.
    #[error("{field} = {} is outside the accepted range [{}, {}]", Short(*value), Short(*low), Short(*high))]
    OutOfRange {
        /// The attribute's path.
        field: String,
        /// The value.
        value: Real,
        /// Lowest accepted.
        low: Real,
        /// Highest accepted.
        high: Real,
    },
    /// A radius, length or box size that must be positive is not (or a mesh scale that
    /// must be non-zero is zero).
    #[error("{field} must be positive, got {}", Short(*value))]
    NotPositive {
        /// The attribute's path.
        field: String,
        /// The value.
        value: Real,
    },
    /// `lower > upper` in a joint's `<limit>`.
    #[error("joint[{joint}].limit: lower {} is greater than upper {}", Short(*lower), Short(*upper))]
    LimitsInverted {
        /// The joint.
        joint: String,
        /// `lower`.
        lower: Real,
        /// `upper`.
        upper: Real,
    },
    /// A movable joint whose `<axis xyz>` is the zero vector.
    #[error("joint[{joint}].axis.xyz is the zero vector")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A `<geometry>` whose shape is not `box`, `cylinder`, `sphere` or `mesh`.
    #[error("{field}: <{kind}> is not a URDF geometry (box, cylinder, sphere, mesh)")]
    UnknownGeometry {
        /// The geometry's path.
        field: String,
        /// The element found.
        kind: String,
    },
    /// `base_link` or `tip_link` names no link of the model.
    #[error("{field} {name:?} is not a link of the robot")]
    LinkNotFound {
        /// `base_link` or `tip_link`.
        field: &'static str,
        /// The name given.
        name: String,
    },
    /// `tip_link` is not a descendant of `base_link`.
    #[error("tip_link {tip:?} is not below base_link {base:?}")]
    TipNotBelowBase {
        /// The base.
        base: String,
        /// The tip.
        tip: String,
    },
    /// No `tip_link` given and the movable joints below the base branch.
    #[error("the robot's movable joints branch below {base:?}; choose tip_link among {tips:?}")]
    SeveralTips {
        /// The base.
        base: String,
        /// The candidate tips: the child links of the movable joints with no movable
        /// joint below them (document order).
        tips: Vec<String>,
    },
    /// The chain from base to tip has no movable joint.
    #[error("{}", no_movable(base, tip.as_deref()))]
    NoMovableJoint {
        /// The base.
        base: String,
        /// The tip (`None` when no tip was given and none is below the base).
        tip: Option<String>,
    },
    /// The chain has more movable joints than the planner supports.
    #[error("the chain has {count} movable joints; at most {max} are supported")]
    TooManyJoints {
        /// Movable joints in the chain.
        count: usize,
        /// [`crate::math::MAX_DOF`].
        max: usize,
    },
}

impl UrdfError {
    /// The path of the element or attribute at fault (`joint[panda_joint3].origin.rpy`,
    /// `base_link`, `disable_collisions[4].link1`), where the error is about one.
    pub fn field(&self) -> Option<String> {
        use UrdfError as E;
        match self {
            E::MissingAttribute { field }
            | E::MissingElement { field }
            | E::DuplicateName { field, .. }
            | E::UnknownLink { field, .. }
            | E::Malformed { field, .. }
            | E::NotFinite { field }
            | E::OutOfRange { field, .. }
            | E::NotPositive { field, .. }
            | E::UnknownGeometry { field, .. } => Some(field.clone()),
            E::TwoParents { link, .. } => Some(format!("link[{link}]")),
            E::UnknownJointType { joint, .. } => Some(format!("joint[{joint}].type")),
            E::Unsupported { joint, .. } => Some(format!("joint[{joint}]")),
            E::LimitsInverted { joint, .. } => Some(format!("joint[{joint}].limit")),
            E::ZeroAxis { joint } => Some(format!("joint[{joint}].axis.xyz")),
            E::LinkNotFound { field, .. } => Some((*field).to_string()),
            E::TipNotBelowBase { .. } => Some("tip_link".to_string()),
            E::SeveralTips { .. } => Some("tip_link".to_string()),
            E::TooLarge { .. }
            | E::Dtd
            | E::Xml { .. }
            | E::NoRobot { .. }
            | E::NoLinks
            | E::Cycle { .. }
            | E::SeveralRoots { .. }
            | E::NoMovableJoint { .. }
            | E::TooManyJoints { .. } => None,
        }
    }
}

fn no_movable(base: &str, tip: Option<&str>) -> String {
    match tip {
        Some(tip) => format!("the chain from {base:?} to {tip:?} has no movable joint"),
        None => format!("there is no movable joint below {base:?}"),
    }
}
