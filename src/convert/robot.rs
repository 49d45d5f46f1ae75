//! A scene's robot model on the wire (`GET /v1/scenes/{scene_id}/robot`): the kinematic
//! tree and collision shapes, for a client's own forward kinematics (see
//! [`armplan_api::robot`]).

use armplan_api as wire;
use armplan_core as core;
use core::math::{Isometry3, Point3, Real, UnitQuaternion, Vector3};
use core::robot::urdf::{JointType, UrdfRobot};
use core::robot::{Convention, Dh, Robot, Shape, ShapeGeometry};

fn point(v: &Vector3) -> wire::Point {
    [v.x, v.y, v.z]
}

fn quaternion(q: &UnitQuaternion) -> wire::Quaternion {
    [q.w, q.i, q.j, q.k]
}

fn kind(k: JointType) -> wire::JointKind {
    match k {
        JointType::Revolute => wire::JointKind::Revolute,
        JointType::Continuous => wire::JointKind::Continuous,
        JointType::Prismatic => wire::JointKind::Prismatic,
        JointType::Fixed => wire::JointKind::Fixed,
    }
}

/// The model of `robot` for scene `id`: a URDF robot's links and collision shapes as the
/// core has them, or a DH table as the chain of frames [`wire::ModelLink`] describes.
pub fn robot_model(id: &str, robot: &Robot) -> wire::RobotModel {
    let (links, tip, shapes) = match robot.urdf() {
        Some(chain) => (
            urdf_links(chain),
            chain.tip(),
            robot.body().shapes().iter().map(urdf_shape).collect(),
        ),
        // Every robot without a URDF chain has a DH table.
        None => robot.dh().map(dh_chain).unwrap_or_default(),
    };
    wire::RobotModel {
        scene_id: id.to_owned(),
        joint_names: robot.joint_names(),
        limits: robot.limits().iter().map(|&(lo, hi)| [lo, hi]).collect(),
        links,
        tip,
        shapes,
    }
}

fn urdf_links(chain: &UrdfRobot) -> Vec<wire::ModelLink> {
    chain
        .links()
        .iter()
        .map(|l| {
            let joint = l.joint.map(|k| &chain.joints()[k]);
            wire::ModelLink {
                name: l.name.clone(),
                parent: l.parent,
                origin: point(&l.origin.translation.vector),
                rotation: quaternion(&l.origin.rotation),
                joint: l.joint,
                joint_type: joint.map_or(wire::JointKind::Fixed, |j| kind(j.kind)),
                axis: joint.map(|j| point(&j.axis)),
            }
        })
        .collect()
}

/// A URDF robot's shape as its body has it: spheres are capsules with equal ends in the
/// link frame (identity pose), solids have their pose.
fn urdf_shape(s: &Shape) -> wire::ModelShape {
    let pose = &s.pose;
    let at = |p: &Point3| point(&(pose * p).coords);
    let (origin, geometry) = match &s.geometry {
        ShapeGeometry::Capsule { a, b, radius } if a == b => {
            (at(a), wire::ModelGeometry::Sphere { radius: *radius })
        }
        ShapeGeometry::Capsule { a, b, radius } => (
            point(&pose.translation.vector),
            wire::ModelGeometry::Capsule {
                a: point(&a.coords),
                b: point(&b.coords),
                radius: *radius,
            },
        ),
        ShapeGeometry::Cuboid { half } => (
            point(&pose.translation.vector),
            wire::ModelGeometry::Box {
                size: point(&(half * 2.0)),
            },
        ),
        ShapeGeometry::Cylinder {
            radius,
            half_height,
        } => (
            point(&pose.translation.vector),
            wire::ModelGeometry::Cylinder {
                radius: *radius,
                length: 2.0 * half_height,
            },
        ),
        ShapeGeometry::Hull { points } => (
            point(&pose.translation.vector),
            wire::ModelGeometry::Hull {
                points: points.iter().map(|p| point(&p.coords)).collect(),
            },
        ),
    };
    wire::ModelShape {
        link: s.link,
        origin,
        rotation: quaternion(&pose.rotation),
        geometry,
    }
}

fn link(name: String, parent: usize, origin: &Isometry3, joint: Option<usize>) -> wire::ModelLink {
    wire::ModelLink {
        name,
        parent: Some(parent),
        origin: point(&origin.translation.vector),
        rotation: quaternion(&origin.rotation),
        joint,
        joint_type: joint.map_or(wire::JointKind::Fixed, |_| wire::JointKind::Revolute),
        axis: joint.map(|_| [0.0, 0.0, 1.0]),
    }
}

/// Segment `i`'s capsule on link `link`, from its origin to `end`.
fn segment(dh: &Dh, i: usize, link: usize, end: &Isometry3) -> wire::ModelShape {
    let (a, b) = ([0.0; 3], point(&end.translation.vector));
    let radius = dh.link_radius(i);
    wire::ModelShape {
        link,
        origin: [0.0; 3],
        rotation: [1.0, 0.0, 0.0, 0.0],
        geometry: if a == b {
            wire::ModelGeometry::Sphere { radius }
        } else {
            wire::ModelGeometry::Capsule { a, b, radius }
        },
    }
}

/// A DH table as links in the URDF form `parent * origin * Rz(q)` (see
/// [`wire::ModelLink`]), the tip link and one capsule per segment (a sphere when the
/// segment has no length).
///
/// Modified: `T = Rx(alpha) Dx(a) Rz(q + offset) Dz(d) = [Rx(alpha) Dx(a) Dz(d)
/// Rz(offset)] Rz(q)`, so frame `k` is a link with that origin; segment `k - 1` joins
/// frame `k - 1`'s origin to frame `k`'s, a constant point of frame `k - 1`. Standard:
/// `T = Rz(q) [Rz(offset) Dz(d) Dx(a) Rx(alpha)]`: a moving link (frame `k - 1` turned by
/// `q`) and the fixed frame `k` below it; segment `k - 1` joins their origins and lies in
/// the moving link.
fn dh_chain(dh: &Dh) -> (Vec<wire::ModelLink>, usize, Vec<wire::ModelShape>) {
    let rx = |alpha: Real| Isometry3::rotation(Vector3::x() * alpha);
    let rz = |theta: Real| Isometry3::rotation(Vector3::z() * theta);
    let mut links = vec![wire::ModelLink {
        name: "frame0".to_owned(),
        parent: None,
        origin: [0.0; 3],
        rotation: [1.0, 0.0, 0.0, 0.0],
        joint: None,
        joint_type: wire::JointKind::Fixed,
        axis: None,
    }];
    let mut shapes = Vec::with_capacity(dh.joints().len());
    for (i, j) in dh.joints().iter().enumerate() {
        let shift = Isometry3::translation(j.a, 0.0, j.d);
        let frame = links.len() - 1;
        match dh.convention() {
            Convention::Modified => {
                let origin = rx(j.alpha) * shift * rz(j.theta_offset);
                shapes.push(segment(dh, i, frame, &origin));
                links.push(link(format!("frame{}", i + 1), frame, &origin, Some(i)));
            }
            Convention::Standard => {
                let fixed = rz(j.theta_offset) * shift * rx(j.alpha);
                let moving = frame + 1;
                shapes.push(segment(dh, i, moving, &fixed));
                links.push(link(
                    format!("link{i}"),
                    frame,
                    &Isometry3::identity(),
                    Some(i),
                ));
                links.push(link(format!("frame{}", i + 1), moving, &fixed, None));
            }
        }
    }
    let tip = links.len() - 1;
    (links, tip, shapes)
}
