//! The robot model of a scene: `GET /v1/scenes/{scene_id}/robot`, the kinematic tree and
//! the collision shapes a client needs to draw the arm in any configuration with its own
//! forward kinematics.
//!
//! # Forward kinematics from the model
//! Links come parents first (`parent < index`); link 0 is the base, whose frame is the
//! world (base) frame. A link's frame is
//! `parent frame * (origin, rotation) * motion`, where the motion is, for the link's movable
//! joint `k` with value `q[k]`: a rotation by `q[k]` about `axis` (revolute, continuous), a
//! translation by `q[k]` along `axis` (prismatic), nothing (fixed). This is URDF's
//! `parent * joint origin * joint motion`, and what `POST /v1/fk` computes. A shape's
//! frame is its link's frame times the shape's `(origin, rotation)`.

use serde::{Deserialize, Serialize};

use crate::{Point, Quaternion};

/// Answer of `GET /v1/scenes/{scene_id}/robot`.
///
/// A URDF robot: its links (the chain's and those fixed to them) in the order of
/// `POST /v1/fk`'s `links`, and its collision shapes. A DH robot: a chain of frames
/// written in the same form (see [`ModelLink`]), one capsule per DH segment.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The scene's canonical hash.
    pub scene_id: String,
    /// The movable joints, base to tip: the order of every joint vector.
    pub joint_names: Vec<String>,
    /// Each joint's `[min, max]` (radians, or length units for prismatic joints).
    pub limits: Vec<[f64; 2]>,
    /// The links, parents before children; index 0 is the base.
    pub links: Vec<ModelLink>,
    /// Index in `links` of the end-effector link (its origin is the end-effector point).
    pub tip: usize,
    /// The collision shapes, grouped by link in link order.
    pub shapes: Vec<ModelShape>,
}

/// One link of a [`RobotModel`]: its joint frame in its parent's frame and the joint
/// that moves it.
///
/// A DH robot's links: `frame0` (the base) and then, with the modified convention,
/// `frame{k}` for `k = 1..=dof` (the DH frames; joint `k - 1` turns it about its `z`),
/// or, with the standard convention, for each `k = 1..=dof` a moving `link{k-1}` (frame
/// `k - 1` turned by joint `k - 1` about its `z`) and a fixed `frame{k}` below it; the
/// DH frame `k` of `POST /v1/fk`'s `frames` is link `frame{k}`'s frame either way.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ModelLink {
    /// The link name (a URDF robot's own; `frame{k}`/`link{i}` for a DH robot).
    pub name: String,
    /// Index of the parent link; `null` for the base (always written out).
    pub parent: Option<usize>,
    /// The joint frame's origin in the parent link's frame.
    pub origin: Point,
    /// The joint frame's orientation in the parent link's frame, `[w, x, y, z]`.
    pub rotation: Quaternion,
    /// Index of the movable joint (in `joint_names`) that moves this link relative to its
    /// parent; `null` for a fixed joint and the base (always written out).
    pub joint: Option<usize>,
    /// The kind of that joint (`fixed` for the base).
    pub joint_type: JointKind,
    /// Unit axis of the motion in the joint frame (movable joints only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<Point>,
}

/// How a link moves relative to its parent.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis within the limits.
    Revolute,
    /// Rotation about the axis, limits `[-pi, pi]`.
    Continuous,
    /// Translation along the axis within the limits.
    Prismatic,
    /// No motion.
    Fixed,
}

/// One collision shape: its link, its frame in that link's frame and its geometry.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ModelShape {
    /// Index in `links` of the link carrying it.
    pub link: usize,
    /// The shape frame's origin in the link frame (a sphere's centre).
    pub origin: Point,
    /// The shape frame's orientation in the link frame, `[w, x, y, z]`.
    pub rotation: Quaternion,
    /// The geometry, in the shape frame.
    #[serde(flatten)]
    pub geometry: ModelGeometry,
}

/// A collision shape's geometry, tagged by `type`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ModelGeometry {
    /// `{"type": "sphere", "radius"}`: a ball about the shape frame's origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// `{"type": "capsule", "a", "b", "radius"}`: the points within `radius` of the
    /// segment `a`-`b` (a DH segment: from its frame's origin to the next frame's).
    Capsule {
        /// One end of the segment.
        a: Point,
        /// The other end.
        b: Point,
        /// Radius, `>= 0`.
        radius: f64,
    },
    /// `{"type": "box", "size"}`: a box centred on the origin.
    Box {
        /// Full side lengths along x, y, z.
        size: Point,
    },
    /// `{"type": "cylinder", "radius", "length"}`: a solid cylinder about the shape
    /// frame's `z` axis, centred on the origin.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length along `z`.
        length: f64,
    },
    /// `{"type": "hull", "points"}`: the convex hull of `points` (a mesh's hull vertices,
    /// scaled).
    Hull {
        /// The hull's vertices.
        points: Vec<Point>,
    },
}
