//! The oracle's own URDF robots: an independent reader of URDF/SRDF text, chain
//! selection, forward kinematics of every robot link, self-collision pairs and signed
//! distances between collision shapes. Shares no code with `armplan-core`.
//!
//! # What is read
//! - `<link name>` with its `<collision>` elements: an optional `<origin xyz rpy>` and a
//!   `<geometry>` whose first element is `<sphere radius>`, `<box size>` or
//!   `<cylinder radius length>` (axis along the collision frame's `z`, centred on its
//!   origin). A `<mesh>` on a link of the robot is an error ("mesh geometry not supported
//!   by the oracle"); on a link outside the robot it is never looked at.
//! - `<joint name type>` with `<parent link>`, `<child link>`, `<origin xyz rpy>`
//!   (`R = Rz(yaw) Ry(pitch) Rx(roll)`), `<axis xyz>` (default `1 0 0`, normalised; zero
//!   is an error on a movable joint, ignored on a fixed one), `<limit lower upper>`
//!   (required for revolute and prismatic, each bound defaulting to 0). Types:
//!   `revolute`, `continuous` (bounds always `[-pi, pi]`), `prismatic`, `fixed`; others,
//!   and a `<mimic>` on a movable joint, are errors.
//! - SRDF: the `<disable_collisions link1 link2>` children of `<robot>` (`reason` and
//!   everything else ignored); a link the URDF does not have is an error.
//!
//! # Chain and links
//! Base = `base_link` or the root (the one link that is no joint's child). Tip =
//! `tip_link` or the child of the unique movable joint of the base's subtree with no
//! movable joint below it. The chain's joints ([`UrdfArm::joints`], the order of joint
//! vectors) are the movable joints on the path base -> tip. The robot's links
//! ([`UrdfArm::links`], depth first from the base, children in document order) are the
//! base's subtree less every subtree behind a movable joint that is not on the chain.
//! A child link's frame is `parent * origin * motion(q)` (a rotation by `q` about the
//! axis, or a translation by `q` along it for prismatic); poses are in the base frame.
//!
//! # Self-collision pairs ([`UrdfArm::pairs`])
//! Two robot links, both with collision geometry, are checked unless (a) no movable
//! joint lies on the tree path between them (rigidly attached), (b) exactly one does
//! (adjacent, counting links fixed to a link as part of it, as MoveIt does), (c) the
//! SRDF disables the pair, or (d) the pair was disabled later by
//! [`UrdfArm::disable_pairs`].
//!
//! # Distances ([`shape_distance`])
//! Signed: negative is penetration. Exact where a sphere is involved and the other
//! shape's point distance is exact: sphere-sphere `|c1 - c2| - r1 - r2`; sphere-other
//! `point_distance(other, c) - r` (exact while the centre is outside the other shape;
//! `-r` when it is inside, so the sign is right but the depth understated). Between two
//! other shapes (box, cylinder, capsule, triangle, hull; [`convex_distance`] also takes
//! spheres) the value comes from GJK, a sphere or capsule entering as its core point or
//! segment with its radius subtracted afterwards. When the shapes are apart it is GJK's lower bound of the
//! distance, never above the true distance: within 1e-11 when GJK meets its stopping
//! test (upper minus lower bound below 1e-11, as polytope pairs do), else the best lower
//! bound after 512 iterations (curved pairs, cylinder against box or cylinder: the worst
//! seen over 20,000 random pairs was 4e-11 below). When they touch (closer than 1e-12) or
//! overlap it is minus an upper bound of the penetration depth: the smallest support
//! overlap over 200 fixed directions plus the shapes' face normals and axes and the line
//! of their centres (the sign is right; the depth is exact when the separating direction
//! is one of those, as for two boxes meeting face to face, and over-stated otherwise).
//! Against a halfspace the value is exact (`min n.x - o` over the shape).

use std::collections::{HashMap, HashSet};

use serde_json::Value;

use crate::oracle::{
    I3, M3, Solid, V3, add, apply, cross, dot, mul, norm, point_distance, rot_x, rot_z, scale, sub,
    transpose,
};

/// The Panda's sphere-model URDF (`robots/panda/panda_spherized.urdf`).
pub const PANDA_URDF: &str = include_str!("../../robots/panda/panda_spherized.urdf");
/// The Panda's SRDF (`robots/panda/panda.srdf`).
pub const PANDA_SRDF: &str = include_str!("../../robots/panda/panda.srdf");
/// The UR5's sphere-model URDF (`robots/ur5/ur5_spherized.urdf`).
pub const UR5_URDF: &str = include_str!("../../robots/ur5/ur5_spherized.urdf");
/// The UR5's SRDF (`robots/ur5/ur5.srdf`).
pub const UR5_SRDF: &str = include_str!("../../robots/ur5/ur5.srdf");

/// The message for a mesh collision on a robot link.
pub const MESH_UNSUPPORTED: &str = "mesh geometry not supported by the oracle";

// ---- rigid transforms ------------------------------------------------------------------

/// A rigid transform: `x -> rot x + pos`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rot: M3,
    pub pos: V3,
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        rot: I3,
        pos: [0.0; 3],
    };

    /// `self * other` (first `other`, then `self`).
    pub fn then(&self, other: &Pose) -> Pose {
        Pose {
            rot: mul(&self.rot, &other.rot),
            pos: add(self.pos, apply(&self.rot, other.pos)),
        }
    }

    /// The image of the point `p`.
    pub fn apply(&self, p: V3) -> V3 {
        add(self.pos, apply(&self.rot, p))
    }
}

/// Rotation about `y`.
pub fn rot_y(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// URDF `rpy`: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> M3 {
    mul(&rot_z(yaw), &mul(&rot_y(pitch), &rot_x(roll)))
}

/// Rotation by `t` about the unit `axis` (Rodrigues).
pub fn axis_angle(axis: V3, t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    let [x, y, z] = axis;
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

// ---- the model ---------------------------------------------------------------------------

/// A collision shape in its collision frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Sphere {
        radius: f64,
    },
    /// Full side lengths.
    Box {
        size: V3,
    },
    /// About the frame's `z`, centred; full length.
    Cylinder {
        radius: f64,
        length: f64,
    },
}

/// One `<collision>`: the shape and its frame in the link frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    pub origin: Pose,
    pub shape: Shape,
}

/// A joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

/// A movable joint of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    /// Never [`JointKind::Fixed`].
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: V3,
    pub lower: f64,
    pub upper: f64,
}

/// A link of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLink {
    pub name: String,
    /// Index in [`UrdfArm::links`] of the parent link (smaller); `None` for the base.
    pub parent: Option<usize>,
    /// The joint origin in the parent's frame (identity for the base).
    pub origin: Pose,
    /// The chain joint ([`UrdfArm::joints`] index) whose child this is; `None` for a
    /// fixed joint and the base.
    pub joint: Option<usize>,
    pub collisions: Vec<Collision>,
}

/// The oracle's URDF robot (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfArm {
    pub name: String,
    pub joints: Vec<ChainJoint>,
    pub links: Vec<RobotLink>,
    /// Index in [`UrdfArm::links`] of the tip (its origin is the end effector).
    pub tip: usize,
    /// Link index pairs `(i, j)`, `i < j`, checked for self-collision.
    pub pairs: Vec<(usize, usize)>,
}

enum Parsed {
    Shape(Collision),
    Mesh,
}

struct MLink {
    name: String,
    collisions: Vec<Parsed>,
}

struct MJoint {
    name: String,
    kind: JointKind,
    parent: usize,
    child: usize,
    origin: Pose,
    axis: V3,
    lower: f64,
    upper: f64,
}

fn numbers(text: &str, n: usize, what: &str) -> Result<Vec<f64>, String> {
    let v = text
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{what}: {t:?} is not a finite number"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if v.len() != n {
        return Err(format!("{what}: {} numbers, not {n}", v.len()));
    }
    Ok(v)
}

fn attr<'a>(node: roxmltree::Node<'a, '_>, name: &str, what: &str) -> Result<&'a str, String> {
    node.attribute(name)
        .ok_or_else(|| format!("{what}: no attribute {name:?}"))
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
}

fn origin_of(node: roxmltree::Node<'_, '_>, what: &str) -> Result<Pose, String> {
    let Some(o) = child(node, "origin") else {
        return Ok(Pose::IDENTITY);
    };
    let xyz = match o.attribute("xyz") {
        Some(t) => numbers(t, 3, &format!("{what}: origin xyz"))?,
        None => vec![0.0; 3],
    };
    let rpy = match o.attribute("rpy") {
        Some(t) => numbers(t, 3, &format!("{what}: origin rpy"))?,
        None => vec![0.0; 3],
    };
    Ok(Pose {
        rot: rpy_matrix(rpy[0], rpy[1], rpy[2]),
        pos: [xyz[0], xyz[1], xyz[2]],
    })
}

fn positive(text: &str, what: &str) -> Result<f64, String> {
    let x = numbers(text, 1, what)?[0];
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{what}: {x} is not positive"))
    }
}

fn parse_collision(c: roxmltree::Node<'_, '_>, what: &str) -> Result<Parsed, String> {
    let origin = origin_of(c, what)?;
    let g = child(c, "geometry").ok_or_else(|| format!("{what}: no <geometry>"))?;
    let shape = g
        .children()
        .find(|n| n.is_element())
        .ok_or_else(|| format!("{what}: empty <geometry>"))?;
    let what = format!("{what}: {}", shape.tag_name().name());
    let s = match shape.tag_name().name() {
        "sphere" => Shape::Sphere {
            radius: positive(attr(shape, "radius", &what)?, &what)?,
        },
        "box" => {
            let v = numbers(attr(shape, "size", &what)?, 3, &what)?;
            if v.iter().any(|x| *x <= 0.0) {
                return Err(format!("{what}: sizes must be positive"));
            }
            Shape::Box {
                size: [v[0], v[1], v[2]],
            }
        }
        "cylinder" => Shape::Cylinder {
            radius: positive(attr(shape, "radius", &what)?, &what)?,
            length: positive(attr(shape, "length", &what)?, &what)?,
        },
        "mesh" => return Ok(Parsed::Mesh),
        other => return Err(format!("{what}: unknown geometry {other:?}")),
    };
    Ok(Parsed::Shape(Collision { origin, shape: s }))
}

struct Model {
    links: Vec<MLink>,
    joints: Vec<MJoint>,
    by_name: HashMap<String, usize>,
    parent_joint: Vec<Option<usize>>,
    child_joints: Vec<Vec<usize>>,
}

fn parse_model(urdf: &str) -> Result<Model, String> {
    let doc = roxmltree::Document::parse(urdf).map_err(|e| format!("URDF: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err("URDF: the root element is not <robot>".into());
    }
    let mut links = Vec::new();
    let mut by_name = HashMap::new();
    for l in root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "link")
    {
        let name = attr(l, "name", "link")?.to_string();
        let what = format!("link {name:?}");
        let collisions = l
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "collision")
            .map(|c| parse_collision(c, &what))
            .collect::<Result<Vec<_>, _>>()?;
        if by_name.insert(name.clone(), links.len()).is_some() {
            return Err(format!("two links named {name:?}"));
        }
        links.push(MLink { name, collisions });
    }
    let mut joints = Vec::new();
    let mut joint_names = HashSet::new();
    let mut parent_joint = vec![None; links.len()];
    let mut child_joints = vec![Vec::new(); links.len()];
    for j in root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "joint")
    {
        let name = attr(j, "name", "joint")?.to_string();
        let what = format!("joint {name:?}");
        if !joint_names.insert(name.clone()) {
            return Err(format!("two joints named {name:?}"));
        }
        let kind = match attr(j, "type", &what)? {
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "fixed" => JointKind::Fixed,
            other => return Err(format!("{what}: type {other:?} is not modelled")),
        };
        let link_of = |tag: &str| -> Result<usize, String> {
            let n = child(j, tag).ok_or_else(|| format!("{what}: no <{tag}>"))?;
            let l = attr(n, "link", &what)?;
            by_name
                .get(l)
                .copied()
                .ok_or_else(|| format!("{what}: unknown {tag} link {l:?}"))
        };
        let (parent, child_link) = (link_of("parent")?, link_of("child")?);
        let origin = origin_of(j, &what)?;
        let movable = kind != JointKind::Fixed;
        let mut axis = [1.0, 0.0, 0.0];
        if movable {
            if let Some(a) = child(j, "axis").and_then(|a| a.attribute("xyz")) {
                let v = numbers(a, 3, &format!("{what}: axis"))?;
                let n = norm([v[0], v[1], v[2]]);
                if n <= 0.0 {
                    return Err(format!("{what}: zero axis"));
                }
                axis = [v[0] / n, v[1] / n, v[2] / n];
            }
            if child(j, "mimic").is_some() {
                return Err(format!(
                    "{what}: <mimic> on a movable joint is not modelled"
                ));
            }
        }
        let (lower, upper) = match kind {
            JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
            JointKind::Fixed => (0.0, 0.0),
            _ => {
                let l = child(j, "limit").ok_or_else(|| format!("{what}: no <limit>"))?;
                let b = |k: &str| match l.attribute(k) {
                    Some(t) => numbers(t, 1, &format!("{what}: limit {k}")).map(|v| v[0]),
                    None => Ok(0.0),
                };
                let (lo, hi) = (b("lower")?, b("upper")?);
                if lo > hi {
                    return Err(format!("{what}: lower {lo} above upper {hi}"));
                }
                (lo, hi)
            }
        };
        if parent_joint[child_link].is_some() {
            return Err(format!(
                "{what}: link {:?} has two parents",
                links[child_link].name
            ));
        }
        parent_joint[child_link] = Some(joints.len());
        child_joints[parent].push(joints.len());
        joints.push(MJoint {
            name,
            kind,
            parent,
            child: child_link,
            origin,
            axis,
            lower,
            upper,
        });
    }
    Ok(Model {
        links,
        joints,
        by_name,
        parent_joint,
        child_joints,
    })
}

/// The `<disable_collisions>` pairs of an SRDF document (link names as written).
///
/// # Errors
/// Malformed XML, no `<robot>` root, a pair without `link1`/`link2`.
pub fn srdf_pairs(srdf: &str) -> Result<Vec<(String, String)>, String> {
    let doc = roxmltree::Document::parse(srdf).map_err(|e| format!("SRDF: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err("SRDF: the root element is not <robot>".into());
    }
    root.children()
        .filter(|n| n.is_element() && n.tag_name().name() == "disable_collisions")
        .enumerate()
        .map(|(k, n)| {
            let what = format!("SRDF disable_collisions[{k}]");
            Ok((
                attr(n, "link1", &what)?.to_string(),
                attr(n, "link2", &what)?.to_string(),
            ))
        })
        .collect()
}

impl UrdfArm {
    /// The Panda preset (`robots/panda`, its SRDF, default base and tip).
    ///
    /// # Errors
    /// Only if the embedded files were broken.
    pub fn panda() -> Result<Self, String> {
        Self::parse(PANDA_URDF, Some(PANDA_SRDF), None, None)
    }

    /// The UR5 preset (`robots/ur5`, its SRDF, default base and tip).
    ///
    /// # Errors
    /// Only if the embedded files were broken.
    pub fn ur5() -> Result<Self, String> {
        Self::parse(UR5_URDF, Some(UR5_SRDF), None, None)
    }

    /// The wire robot: `"panda"`, `"ur5"` or `{"urdf", "srdf"?, "base_link"?,
    /// "tip_link"?, "meshes"?}` (`meshes` is ignored).
    ///
    /// # Errors
    /// Anything else, or what [`UrdfArm::parse`] finds.
    pub fn from_wire(robot: &Value) -> Result<Self, String> {
        match robot {
            Value::String(s) if s == "panda" => Self::panda(),
            Value::String(s) if s == "ur5" => Self::ur5(),
            Value::Object(o) => {
                let text = |k: &str| match o.get(k) {
                    None | Some(Value::Null) => Ok(None),
                    Some(Value::String(s)) => Ok(Some(s.as_str())),
                    Some(v) => Err(format!("robot.{k}: not a string: {v}")),
                };
                let urdf = text("urdf")?.ok_or("robot.urdf: missing")?;
                Self::parse(urdf, text("srdf")?, text("base_link")?, text("tip_link")?)
            }
            other => Err(format!("not a URDF robot: {other}")),
        }
    }

    /// Reads a URDF (and SRDF) and selects the chain (see the module doc).
    ///
    /// # Errors
    /// A message for malformed XML, a bad element, an unknown base or tip link, a tip not
    /// below the base, no or several default tips, no movable joint, a cycle, a mesh on a
    /// robot link, an SRDF pair naming a link the URDF lacks.
    ///
    /// # Complexity
    /// `O(bytes + links^2)` (the pair derivation walks tree paths).
    pub fn parse(
        urdf: &str,
        srdf: Option<&str>,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> Result<Self, String> {
        let m = parse_model(urdf)?;
        let find = |what: &str, n: &str| {
            m.by_name
                .get(n)
                .copied()
                .ok_or_else(|| format!("{what} {n:?}: no such link"))
        };
        let base = match base_link {
            Some(n) => find("base_link", n)?,
            None => {
                let roots: Vec<usize> = (0..m.links.len())
                    .filter(|&l| m.parent_joint[l].is_none())
                    .collect();
                match roots.as_slice() {
                    [r] => *r,
                    [] => return Err("no root link (every link is a joint's child)".into()),
                    many => {
                        let names: Vec<&str> =
                            many.iter().map(|&l| m.links[l].name.as_str()).collect();
                        return Err(format!("several root links: {names:?}"));
                    }
                }
            }
        };
        // The base's subtree in preorder (children in document order); a link seen twice
        // means a cycle.
        let mut seen = vec![false; m.links.len()];
        let mut subtree = Vec::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                return Err(format!("a cycle through link {:?}", m.links[l].name));
            }
            subtree.push(l);
            stack.extend(m.child_joints[l].iter().rev().map(|&j| m.joints[j].child));
        }
        let movable = |j: usize| m.joints[j].kind != JointKind::Fixed;
        let tip = match tip_link {
            Some(n) => find("tip_link", n)?,
            None => {
                let mut below = vec![false; m.links.len()];
                let mut tips = Vec::new();
                for &l in subtree.iter().rev() {
                    for &j in &m.child_joints[l] {
                        let c = m.joints[j].child;
                        if movable(j) {
                            if !below[c] {
                                tips.push(c);
                            }
                            below[l] = true;
                        }
                        below[l] |= below[c];
                    }
                }
                match tips.as_slice() {
                    [t] => *t,
                    [] => {
                        return Err(format!(
                            "no movable joint below the base {:?}",
                            m.links[base].name
                        ));
                    }
                    many => {
                        let mut names: Vec<&str> =
                            many.iter().map(|&l| m.links[l].name.as_str()).collect();
                        names.sort_unstable();
                        return Err(format!("several candidate tips {names:?}: name a tip_link"));
                    }
                }
            }
        };
        if !seen[tip] {
            return Err(format!(
                "the tip {:?} is not below the base {:?}",
                m.links[tip].name, m.links[base].name
            ));
        }
        // The chain: the movable parent joints on the path tip -> base, reversed.
        let mut chain = Vec::new();
        let mut l = tip;
        while l != base {
            let j = m.parent_joint[l].ok_or("the tip is not below the base")?;
            if movable(j) {
                chain.push(j);
            }
            l = m.joints[j].parent;
        }
        chain.reverse();
        if chain.is_empty() {
            return Err(format!(
                "no movable joint between the base {:?} and the tip {:?}",
                m.links[base].name, m.links[tip].name
            ));
        }
        // The robot's links: preorder from the base, skipping subtrees behind movable
        // joints off the chain.
        let collisions_of = |l: usize| -> Result<Vec<Collision>, String> {
            m.links[l]
                .collisions
                .iter()
                .map(|c| match c {
                    Parsed::Shape(c) => Ok(*c),
                    Parsed::Mesh => Err(format!("link {:?}: {MESH_UNSUPPORTED}", m.links[l].name)),
                })
                .collect()
        };
        let mut links = vec![RobotLink {
            name: m.links[base].name.clone(),
            parent: None,
            origin: Pose::IDENTITY,
            joint: None,
            collisions: collisions_of(base)?,
        }];
        let mut joints = Vec::new();
        let mut tip_index = (base == tip).then_some(0);
        let mut stack: Vec<(usize, usize)> =
            m.child_joints[base].iter().rev().map(|&j| (j, 0)).collect();
        while let Some((j, parent)) = stack.pop() {
            let mj = &m.joints[j];
            let joint = if movable(j) {
                match chain.iter().position(|&c| c == j) {
                    Some(_) => {
                        joints.push(ChainJoint {
                            name: mj.name.clone(),
                            kind: mj.kind,
                            axis: mj.axis,
                            lower: mj.lower,
                            upper: mj.upper,
                        });
                        Some(joints.len() - 1)
                    }
                    None => continue,
                }
            } else {
                None
            };
            let index = links.len();
            if mj.child == tip {
                tip_index = Some(index);
            }
            links.push(RobotLink {
                name: m.links[mj.child].name.clone(),
                parent: Some(parent),
                origin: mj.origin,
                joint,
                collisions: collisions_of(mj.child)?,
            });
            stack.extend(m.child_joints[mj.child].iter().rev().map(|&c| (c, index)));
        }
        let tip = tip_index.ok_or("the tip is not a robot link")?;
        // Chain joints are met base to tip, so `joints` is in chain order; check it.
        if joints.len() != chain.len()
            || joints
                .iter()
                .zip(&chain)
                .any(|(a, &b)| a.name != m.joints[b].name)
        {
            return Err("internal: chain order".into());
        }
        let mut arm = UrdfArm {
            name: root_name(urdf),
            joints,
            links,
            tip,
            pairs: Vec::new(),
        };
        arm.pairs = arm.derive_pairs();
        if let Some(s) = srdf {
            let disabled = srdf_pairs(s)?;
            for (a, b) in &disabled {
                for n in [a, b] {
                    if !m.by_name.contains_key(n) {
                        return Err(format!("SRDF: unknown link {n:?}"));
                    }
                }
            }
            arm.remove_pairs(&disabled);
        }
        Ok(arm)
    }

    /// Pairs by rules (a) and (b) of the module doc (at least two movable joints on the
    /// tree path between the links), among links with geometry.
    fn derive_pairs(&self) -> Vec<(usize, usize)> {
        let n = self.links.len();
        let ancestors = |mut l: usize| {
            let mut v = vec![l];
            while let Some(p) = self.links[l].parent {
                v.push(p);
                l = p;
            }
            v
        };
        let mut out = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (&self.links[i], &self.links[j]);
                if a.collisions.is_empty() || b.collisions.is_empty() {
                    continue;
                }
                let (pa, pb) = (ancestors(i), ancestors(j));
                let lca = pa.iter().find(|x| pb.contains(x)).copied().unwrap_or(0);
                // Movable joints on the tree path: links strictly below the common
                // ancestor, on either side, that hang off their parent by a chain joint.
                let below = |path: &[usize]| {
                    path.iter()
                        .take_while(|&&x| x != lca)
                        .filter(|&&x| self.links[x].joint.is_some())
                        .count()
                };
                if below(&pa) + below(&pb) >= 2 {
                    out.push((i, j));
                }
            }
        }
        out
    }

    fn remove_pairs(&mut self, names: &[(String, String)]) {
        let set: HashSet<(&str, &str)> = names
            .iter()
            .flat_map(|(a, b)| [(a.as_str(), b.as_str()), (b.as_str(), a.as_str())])
            .collect();
        let links = &self.links;
        self.pairs
            .retain(|&(i, j)| !set.contains(&(links[i].name.as_str(), links[j].name.as_str())));
    }

    /// Removes the named pairs (either order) from [`UrdfArm::pairs`]: rule (d).
    ///
    /// # Errors
    /// A name that is not a robot link.
    pub fn disable_pairs(&mut self, names: &[(String, String)]) -> Result<(), String> {
        for (a, b) in names {
            for n in [a, b] {
                if self.link_index(n).is_none() {
                    return Err(format!("disabled pair: {n:?} is not a robot link"));
                }
            }
        }
        self.remove_pairs(names);
        Ok(())
    }

    /// The index in [`UrdfArm::links`] of the link `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Number of chain joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The chain's joint names, base to tip.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// The chain's `(lower, upper)` bounds.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(|j| (j.lower, j.upper)).collect()
    }

    /// Whether `q` has one finite value per joint within its bounds (`tol`).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.joints)
                .all(|(v, j)| v.is_finite() && *v >= j.lower - tol && *v <= j.upper + tol)
    }

    /// The pose of every robot link in the base frame, [`UrdfArm::links`] order. Missing
    /// joint values count as 0. `O(links)`.
    pub fn link_poses(&self, q: &[f64]) -> Vec<Pose> {
        let mut out: Vec<Pose> = Vec::with_capacity(self.links.len());
        for l in &self.links {
            let Some(p) = l.parent else {
                out.push(Pose::IDENTITY);
                continue;
            };
            let mut pose = out[p].then(&l.origin);
            if let Some(k) = l.joint {
                let j = &self.joints[k];
                let v = q.get(k).copied().unwrap_or(0.0);
                let motion = match j.kind {
                    JointKind::Prismatic => Pose {
                        rot: I3,
                        pos: scale(j.axis, v),
                    },
                    _ => Pose {
                        rot: axis_angle(j.axis, v),
                        pos: [0.0; 3],
                    },
                };
                pose = pose.then(&motion);
            }
            out.push(pose);
        }
        out
    }

    /// The pose of the link `name`, if it is a robot link.
    pub fn link_pose(&self, name: &str, q: &[f64]) -> Option<Pose> {
        let i = self.link_index(name)?;
        Some(self.link_poses(q)[i])
    }

    /// The tip link's origin.
    pub fn end_effector(&self, q: &[f64]) -> V3 {
        self.link_poses(q)[self.tip].pos
    }

    /// An upper bound of the reach: the joint offsets base to tip plus the prismatic
    /// travel, at least 1.
    pub fn reach(&self) -> f64 {
        let mut r = 0.0;
        let mut l = self.tip;
        while let Some(p) = self.links[l].parent {
            r += norm(self.links[l].origin.pos);
            if let Some(k) = self.links[l].joint {
                let j = &self.joints[k];
                if j.kind == JointKind::Prismatic {
                    r += j.lower.abs().max(j.upper.abs());
                }
            }
            l = p;
        }
        r.max(1.0)
    }

    /// Every collision shape of every link at `q`, in the base frame, one list per link.
    pub fn shapes(&self, q: &[f64]) -> Vec<Vec<Solid>> {
        self.link_poses(q)
            .iter()
            .zip(&self.links)
            .map(|(pose, l)| {
                l.collisions
                    .iter()
                    .map(|c| shape_solid(&pose.then(&c.origin), &c.shape))
                    .collect()
            })
            .collect()
    }

    /// The smallest signed distance over the checked pairs ([`shape_distance`], no
    /// margin) and its pair of link indices; `None` without pairs.
    /// `O(pairs * shapes^2)`.
    pub fn self_distance(&self, shapes: &[Vec<Solid>]) -> Option<(f64, usize, usize)> {
        let mut best: Option<(f64, usize, usize)> = None;
        for &(i, j) in &self.pairs {
            for a in &shapes[i] {
                for b in &shapes[j] {
                    let d = shape_distance(a, b);
                    if best.is_none_or(|(x, _, _)| d < x) {
                        best = Some((d, i, j));
                    }
                }
            }
        }
        best
    }
}

fn root_name(urdf: &str) -> String {
    roxmltree::Document::parse(urdf)
        .ok()
        .and_then(|d| d.root_element().attribute("name").map(str::to_string))
        .unwrap_or_default()
}

/// The solid of `shape` placed at `pose`.
pub fn shape_solid(pose: &Pose, shape: &Shape) -> Solid {
    match *shape {
        Shape::Sphere { radius } => Solid::Sphere(pose.pos, radius),
        Shape::Box { size } => Solid::Box(pose.pos, scale(size, 0.5), pose.rot),
        Shape::Cylinder { radius, length } => {
            Solid::Cylinder(pose.pos, radius, length / 2.0, pose.rot)
        }
    }
}

// ---- distances ---------------------------------------------------------------------------

/// The signed distance between two solids (negative: overlap), as the module doc says:
/// closed forms with a sphere, exact against a halfspace, GJK otherwise.
pub fn shape_distance(a: &Solid, b: &Solid) -> f64 {
    match (a, b) {
        (Solid::Sphere(c1, r1), Solid::Sphere(c2, r2)) => norm(sub(*c1, *c2)) - r1 - r2,
        (Solid::Sphere(c, r), other) | (other, Solid::Sphere(c, r)) => {
            point_distance(other, *c) - r
        }
        _ => convex_distance(a, b),
    }
}

fn support(s: &Solid, d: V3) -> V3 {
    let sgn = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
    let unit = |d: V3| {
        let n = norm(d);
        if n > 0.0 { scale(d, 1.0 / n) } else { [0.0; 3] }
    };
    let far = |pts: &mut dyn Iterator<Item = V3>| {
        pts.fold((f64::NEG_INFINITY, [0.0; 3]), |(bd, bp), p| {
            let x = dot(p, d);
            if x > bd { (x, p) } else { (bd, bp) }
        })
        .1
    };
    match s {
        Solid::Box(c, h, r) => {
            let l = apply(&transpose(r), d);
            add(
                *c,
                apply(r, [h[0] * sgn(l[0]), h[1] * sgn(l[1]), h[2] * sgn(l[2])]),
            )
        }
        Solid::Sphere(c, r) => add(*c, scale(unit(d), *r)),
        Solid::Cylinder(c, r, hh, m) => {
            let l = apply(&transpose(m), d);
            let rad = (l[0] * l[0] + l[1] * l[1]).sqrt();
            let (x, y) = if rad > 0.0 {
                (r * l[0] / rad, r * l[1] / rad)
            } else {
                (0.0, 0.0)
            };
            add(*c, apply(m, [x, y, hh * sgn(l[2])]))
        }
        Solid::Capsule(a, b, r) => {
            let e = if dot(*a, d) >= dot(*b, d) { *a } else { *b };
            add(e, scale(unit(d), *r))
        }
        Solid::Triangle(a, b, c) => far(&mut [*a, *b, *c].into_iter()),
        Solid::Hull(tris, _) => far(&mut tris.iter().flat_map(|t| t.iter().copied())),
        // Never called with a plane (convex_distance handles it first): a point of it.
        Solid::Plane(n, o) => scale(*n, *o),
    }
}

/// Closest point to the origin on segment `ab` and the vertices supporting it.
fn closest_segment(a: V3, b: V3) -> (V3, Vec<V3>) {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 <= 1e-300 {
        return (a, vec![a]);
    }
    let t = -dot(a, ab) / l2;
    if t <= 0.0 {
        (a, vec![a])
    } else if t >= 1.0 {
        (b, vec![b])
    } else {
        (add(a, scale(ab, t)), vec![a, b])
    }
}

/// Closest point to the origin on triangle `abc` and its support: the projection on the
/// plane when it falls inside (sign tests of the edge normals), else the closest of the
/// three edges. Written this way rather than by barycentric formulas, whose cancellation
/// on long thin triangles (GJK's simplex near a flat contact) stalled GJK 5e-10 above the
/// distance.
fn closest_triangle(a: V3, b: V3, c: V3) -> (V3, Vec<V3>) {
    let n = cross(sub(b, a), sub(c, a));
    let nn = norm(n);
    let edges = || {
        [
            closest_segment(a, b),
            closest_segment(b, c),
            closest_segment(a, c),
        ]
        .into_iter()
        .min_by(|x, y| dot(x.0, x.0).total_cmp(&dot(y.0, y.0)))
        .unwrap_or((a, vec![a]))
    };
    if nn <= 1e-300 {
        return edges();
    }
    let n = scale(n, 1.0 / nn);
    let p = scale(n, dot(n, a));
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(u, v)| dot(cross(sub(v, u), sub(p, u)), n) > 0.0);
    if inside { (p, vec![a, b, c]) } else { edges() }
}

/// Closest point to the origin on the hull of the simplex, and the reduced simplex;
/// `None` when the origin is strictly inside a tetrahedron.
fn closest_simplex(s: &[V3]) -> Option<(V3, Vec<V3>)> {
    match s {
        [a] => Some((*a, vec![*a])),
        [a, b] => Some(closest_segment(*a, *b)),
        [a, b, c] => Some(closest_triangle(*a, *b, *c)),
        [a, b, c, d] => {
            let faces = [
                [*a, *b, *c, *d],
                [*a, *b, *d, *c],
                [*a, *c, *d, *b],
                [*b, *c, *d, *a],
            ];
            let inside = faces.iter().all(|f| {
                let n = cross(sub(f[1], f[0]), sub(f[2], f[0]));
                let so = dot(n, sub(f[3], f[0]));
                let sp = -dot(n, f[0]);
                so.abs() > 1e-30 && so * sp > 0.0
            });
            if inside {
                return None;
            }
            faces
                .iter()
                .map(|f| closest_triangle(f[0], f[1], f[2]))
                .min_by(|x, y| dot(x.0, x.0).total_cmp(&dot(y.0, y.0)))
        }
        _ => Some(([0.0; 3], Vec::new())),
    }
}

/// GJK on `a - b`: a lower bound of the distance within 1e-11 when apart; `None` when
/// the shapes touch (closer than 1e-12) or overlap.
const GJK_ITERATIONS: usize = 512;

fn gjk(a: &Solid, b: &Solid) -> Option<f64> {
    let x0 = [1.0, 0.0, 0.0];
    let mut v = sub(support(a, x0), support(b, scale(x0, -1.0)));
    let mut simplex = vec![v];
    let mut lower = f64::NEG_INFINITY;
    for _ in 0..GJK_ITERATIONS {
        let vn = norm(v);
        if vn <= 1e-12 {
            return None;
        }
        let w = sub(support(a, scale(v, -1.0)), support(b, v));
        lower = lower.max(dot(v, w) / vn);
        if vn - lower <= 1e-11 {
            return Some(lower);
        }
        simplex.push(w);
        let (p, s) = closest_simplex(&simplex)?;
        v = p;
        simplex = s;
    }
    (lower > 0.0).then_some(lower)
}

fn fibonacci_directions(n: usize) -> Vec<V3> {
    let g = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let t = g * i as f64;
            [r * t.cos(), r * t.sin(), z]
        })
        .collect()
}

/// The directions a solid adds to the penetration search: its face normals and axes.
fn own_directions(s: &Solid, out: &mut Vec<V3>) {
    match s {
        Solid::Box(_, _, r) | Solid::Cylinder(_, _, _, r) => {
            let t = transpose(r);
            out.extend(t.iter().copied());
        }
        Solid::Capsule(a, b, _) => out.push(sub(*b, *a)),
        Solid::Triangle(a, b, c) => out.push(cross(sub(*b, *a), sub(*c, *a))),
        Solid::Hull(_, planes) => out.extend(planes.iter().map(|(n, _)| *n)),
        Solid::Sphere(..) | Solid::Plane(..) => {}
    }
}

fn centre(s: &Solid) -> V3 {
    match s {
        Solid::Box(c, ..) | Solid::Sphere(c, _) | Solid::Cylinder(c, ..) => *c,
        Solid::Capsule(a, b, _) => scale(add(*a, *b), 0.5),
        Solid::Triangle(a, b, c) => scale(add(add(*a, *b), *c), 1.0 / 3.0),
        Solid::Hull(t, _) => t.first().map_or([0.0; 3], |t| t[0]),
        Solid::Plane(n, o) => scale(*n, *o),
    }
}

/// The signed distance between two convex solids by GJK (see the module doc); a
/// halfspace is handled exactly (two halfspaces give `-INFINITY`). Costs at most 512
/// GJK iterations, each one support query per solid (`O(1)`, or `O(vertices)` for a
/// hull), plus 400+ support queries when the solids overlap.
pub fn convex_distance(a: &Solid, b: &Solid) -> f64 {
    match (a, b) {
        (Solid::Plane(..), Solid::Plane(..)) => f64::NEG_INFINITY,
        (Solid::Plane(n, o), s) | (s, Solid::Plane(n, o)) => {
            // min over s of n.x, minus the offset.
            dot(*n, support(s, scale(*n, -1.0))) - o
        }
        _ => {
            // Round shapes as their core (a point or a segment) and a radius: GJK then
            // meets only polytopes and cylinders.
            let (ca, ra) = core(a);
            let (cb, rb) = core(b);
            penetration_or_gjk(&ca, &cb) - ra - rb
        }
    }
}

/// A sphere or capsule as its core segment (radius 0) and its radius; other solids as
/// themselves.
fn core(s: &Solid) -> (Solid, f64) {
    match s {
        Solid::Sphere(c, r) => (Solid::Capsule(*c, *c, 0.0), *r),
        Solid::Capsule(a, b, r) => (Solid::Capsule(*a, *b, 0.0), *r),
        other => (other.clone(), 0.0),
    }
}

fn penetration_or_gjk(a: &Solid, b: &Solid) -> f64 {
    if let Some(d) = gjk(a, b) {
        return d;
    }
    let mut dirs = fibonacci_directions(200);
    own_directions(a, &mut dirs);
    own_directions(b, &mut dirs);
    dirs.push(sub(centre(a), centre(b)));
    let depth = dirs
        .iter()
        .filter_map(|d| {
            let n = norm(*d);
            (n > 0.0).then(|| scale(*d, 1.0 / n))
        })
        .flat_map(|d| [d, scale(d, -1.0)])
        .map(|d| dot(support(a, d), d) + dot(support(b, scale(d, -1.0)), scale(d, -1.0)))
        .fold(f64::INFINITY, f64::min);
    -depth
}
