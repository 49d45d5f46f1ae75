//! The canonical scene hash: the `scene_id` of the service and the key of every cache.
//!
//! The hash is BLAKE3 over a canonical byte encoding of the *validated* scene, so it is
//! independent of how the scene was written: JSON key order and whitespace never reach it,
//! defaults are filled in before it is computed (written out or left out, the same), a
//! preset robot is expanded into its DH table, obstacles are encoded in canonical form
//! (unit quaternions with `w >= 0`, unit normals) and sorted (the obstacle list is a set:
//! order does not change the roadmap), and every float is encoded by its IEEE bits after
//! mapping `-0.0` to `0.0`. Everything that changes the roadmap is covered: the DH table,
//! limits, radii, every obstacle number, every roadmap parameter, and
//! [`ALGORITHM_VERSION`], bumped whenever the build changes its output.
//!
//! Encoding (all integers little-endian): `"armplan-scene\0"`, `ALGORITHM_VERSION` (u32),
//! convention (u8: 0 modified, 1 standard), dof (u32), per joint `alpha a d theta_offset
//! min max` (f64), per segment radius (f64), self-collision pair count (u32) and each pair's
//! capsule indices (u32, u32), obstacle count (u32), each obstacle's encoding
//! (a tag byte then its numbers, lists prefixed by their length; in a scene with named
//! obstacles followed by `0xfe`, the name's length (u32) and bytes, empty for an unnamed
//! one) in sorted byte order,
//! then `samples seed` (u64), `margin` (f64), `sheets phi_grid` (u64), `max_edge_step`
//! (f64), engine (u8).

use crate::geometry::Obstacle;
use crate::math::Real;
use crate::roadmap::RoadmapParams;
use crate::robot::{Convention, Robot};

/// Bumped whenever the roadmap build changes what it produces for the same scene.
pub const ALGORITHM_VERSION: u32 = 4;

/// A scene hash (BLAKE3, 32 bytes). Its `Display` is the 32-hex-digit `scene_id` (the
/// first 16 bytes).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SceneHash(pub [u8; 32]);

impl SceneHash {
    /// The `scene_id` string.
    pub fn id(&self) -> String {
        self.0[..16].iter().map(|b| format!("{b:02x}")).collect()
    }
}

impl std::fmt::Display for SceneHash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.id())
    }
}

impl std::fmt::Debug for SceneHash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SceneHash({})", self.id())
    }
}

struct Enc(Vec<u8>);

impl Enc {
    fn f(&mut self, v: Real) {
        let v = if v == 0.0 { 0.0 } else { v };
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn fs(&mut self, v: &[Real]) {
        for &x in v {
            self.f(x);
        }
    }
    fn u(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn b(&mut self, v: u8) {
        self.0.push(v);
    }
}

/// A quaternion with its sign fixed (`q` and `-q` are one rotation).
fn canonical_quaternion(q: &[Real; 4]) -> [Real; 4] {
    let first = q.iter().copied().find(|v| *v != 0.0).unwrap_or(1.0);
    if first < 0.0 { q.map(|v| -v) } else { *q }
}

/// The canonical encoding of one validated obstacle (what the scene hash sorts and
/// encodes; the scene layer's key of an obstacle).
pub(crate) fn encode_obstacle(o: &Obstacle) -> Vec<u8> {
    let mut e = Enc(Vec::new());
    match o {
        Obstacle::Box {
            center,
            size,
            rotation,
        } => {
            e.b(1);
            e.fs(center);
            e.fs(size);
            e.fs(&canonical_quaternion(rotation));
        }
        Obstacle::Sphere { center, radius } => {
            e.b(2);
            e.fs(center);
            e.f(*radius);
        }
        Obstacle::Cylinder {
            center,
            radius,
            height,
            rotation,
        } => {
            e.b(3);
            e.fs(center);
            e.f(*radius);
            e.f(*height);
            e.fs(&canonical_quaternion(rotation));
        }
        Obstacle::Capsule { a, b, radius } => {
            e.b(4);
            e.fs(a);
            e.fs(b);
            e.f(*radius);
        }
        Obstacle::Convex { points } => {
            e.b(5);
            e.u(points.len() as u64);
            for p in points {
                e.fs(p);
            }
        }
        Obstacle::Mesh {
            vertices,
            triangles,
        } => {
            e.b(6);
            e.u(vertices.len() as u64);
            for p in vertices {
                e.fs(p);
            }
            e.u(triangles.len() as u64);
            for t in triangles {
                for &i in t {
                    e.u32(i);
                }
            }
        }
        Obstacle::HalfSpace { normal, offset } => {
            e.b(7);
            e.fs(normal);
            e.f(*offset);
        }
    }
    e.0
}

/// A URDF robot: tag 2, its names, joints, links, tip, shapes and self-collision pairs
/// (everything its roadmap and answers depend on; the document's text, whitespace,
/// comments, visuals and inertias do not reach the hash).
fn encode_urdf_robot(e: &mut Enc, robot: &Robot) {
    use crate::robot::ShapeGeometry;
    use crate::robot::urdf::JointType;
    let Some(chain) = robot.urdf() else {
        return;
    };
    let name = |e: &mut Enc, s: &str| {
        e.u32(s.len() as u32);
        e.0.extend_from_slice(s.as_bytes());
    };
    let pose = |e: &mut Enc, p: &crate::math::Isometry3| {
        e.fs(p.translation.vector.as_slice());
        let q = p.rotation.quaternion();
        let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
        e.fs(&[sign * q.w, sign * q.i, sign * q.j, sign * q.k]);
    };
    e.b(2);
    e.u32(robot.dof() as u32);
    for j in chain.joints() {
        name(e, &j.name);
        e.b(match j.kind {
            JointType::Revolute => 0,
            JointType::Continuous => 1,
            JointType::Prismatic => 2,
            JointType::Fixed => 3,
        });
        e.fs(j.axis.as_slice());
        e.fs(&[j.lower, j.upper]);
        e.u32(j.link as u32);
    }
    e.u32(chain.links().len() as u32);
    for l in chain.links() {
        name(e, &l.name);
        e.u32(l.parent.map_or(u32::MAX, |p| p as u32));
        e.u32(l.joint.map_or(u32::MAX, |j| j as u32));
        pose(e, &l.origin);
    }
    e.u32(chain.tip() as u32);
    let body = robot.body();
    e.u32(body.shapes().len() as u32);
    for s in body.shapes() {
        e.u32(s.link as u32);
        pose(e, &s.pose);
        match &s.geometry {
            ShapeGeometry::Capsule { a, b, radius } => {
                e.b(0);
                e.fs(a.coords.as_slice());
                e.fs(b.coords.as_slice());
                e.f(*radius);
            }
            ShapeGeometry::Cuboid { half } => {
                e.b(1);
                e.fs(half.as_slice());
            }
            ShapeGeometry::Cylinder {
                radius,
                half_height,
            } => {
                e.b(2);
                e.fs(&[*radius, *half_height]);
            }
            ShapeGeometry::Hull { points } => {
                e.b(3);
                e.u32(points.len() as u32);
                for p in points {
                    e.fs(p.coords.as_slice());
                }
            }
        }
    }
    e.u32(body.pairs().len() as u32);
    for p in body.pairs() {
        e.u32(p.a as u32);
        e.u32(p.b as u32);
    }
}

/// The canonical hash of a validated scene with its obstacles' `names` (one per obstacle,
/// or empty for none; see the module documentation).
pub(crate) fn scene_hash(
    robot: &Robot,
    obstacles: &[Obstacle],
    names: &[Option<String>],
    p: &RoadmapParams,
) -> SceneHash {
    encoded_hash(b"armplan-scene\0", robot, Some((obstacles, names)), p)
}

/// The hash of a scene's robot layer: the scene's encoding with the prefix
/// `"armplan-robot-layer\0"` and no obstacle count or obstacles (what every scene with
/// this robot and these parameters shares).
pub(crate) fn layer_hash(robot: &Robot, p: &RoadmapParams) -> SceneHash {
    encoded_hash(b"armplan-robot-layer\0", robot, None, p)
}

fn encoded_hash(
    prefix: &[u8],
    robot: &Robot,
    obstacles: Option<(&[Obstacle], &[Option<String>])>,
    p: &RoadmapParams,
) -> SceneHash {
    let mut e = Enc(Vec::with_capacity(1024));
    e.0.extend_from_slice(prefix);
    e.u32(ALGORITHM_VERSION);
    match robot.dh() {
        Some(dh) => {
            e.b(match dh.convention() {
                Convention::Modified => 0,
                Convention::Standard => 1,
            });
            e.u32(robot.dof() as u32);
            for j in dh.joints() {
                e.fs(&[j.alpha, j.a, j.d, j.theta_offset, j.min, j.max]);
            }
            e.fs(dh.link_radii());
            // The self-collision pairs (all of the DH rule, or none when turned off).
            let pairs = robot.body().pairs();
            e.u32(pairs.len() as u32);
            for p in pairs {
                e.u32(p.a as u32);
                e.u32(p.b as u32);
            }
        }
        None => encode_urdf_robot(&mut e, robot),
    }
    if let Some((obstacles, names)) = obstacles {
        let mut obstacles: Vec<Vec<u8>> = obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let mut e = Enc(encode_obstacle(o));
                // Only a scene with names encodes them, so that unnamed scenes keep
                // their ids.
                if let Some(name) = names.get(i) {
                    let name = name.as_deref().unwrap_or("");
                    e.b(0xfe);
                    e.u32(name.len() as u32);
                    e.0.extend_from_slice(name.as_bytes());
                }
                e.0
            })
            .collect();
        obstacles.sort_unstable();
        e.u32(obstacles.len() as u32);
        for o in &obstacles {
            e.0.extend_from_slice(o);
        }
    }
    e.u(p.samples as u64);
    e.u(p.seed);
    e.f(p.margin);
    e.u(p.sheets as u64);
    e.u(p.phi_grid as u64);
    e.f(p.max_edge_step);
    e.b(p.engine.code());
    SceneHash(*blake3::hash(&e.0).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::IDENTITY_ROTATION;
    use crate::scene::Scene;

    fn scene(obstacles: Vec<Obstacle>, params: RoadmapParams) -> Scene {
        Scene::new(Robot::pi_5dof(), obstacles, params).unwrap()
    }

    fn ball(x: f64) -> Obstacle {
        Obstacle::Sphere {
            center: [x, 0.0, 0.0],
            radius: 1.0,
        }
    }

    #[test]
    fn names_are_hashed_with_their_obstacles_and_only_when_given() {
        let p = RoadmapParams::default();
        let plain = scene(vec![ball(1.0), ball(2.0)], p);
        let named = |a: Option<&str>, b: Option<&str>, swap: bool| {
            let (o, n) = if swap {
                (vec![ball(2.0), ball(1.0)], vec![b, a])
            } else {
                (vec![ball(1.0), ball(2.0)], vec![a, b])
            };
            scene(o, p)
                .with_names(n.into_iter().map(|s| s.map(str::to_owned)).collect())
                .hash()
        };
        assert_eq!(
            named(None, None, false),
            plain.hash(),
            "no names: the old id"
        );
        let a = named(Some("a"), None, false);
        assert_ne!(a, plain.hash());
        assert_eq!(
            a,
            named(Some("a"), None, true),
            "a name goes with its obstacle"
        );
        assert_ne!(a, named(None, Some("a"), false));
        assert_ne!(a, named(Some("b"), None, false));
        assert_eq!(plain.layer_key(), scene(vec![], p).layer_key());
    }

    #[test]
    fn same_scene_written_differently_has_one_hash() {
        let p = RoadmapParams::default();
        let a = scene(vec![ball(1.0), ball(2.0)], p);
        // Obstacle order, -0.0, a negated quaternion and an unnormalised normal.
        assert_eq!(a.hash(), scene(vec![ball(2.0), ball(1.0)], p).hash());
        assert_eq!(
            scene(vec![ball(0.0)], p).hash(),
            scene(vec![ball(-0.0)], p).hash()
        );
        let boxed = |r: [f64; 4]| Obstacle::Box {
            center: [1.0, 2.0, 3.0],
            size: [1.0; 3],
            rotation: r,
        };
        assert_eq!(
            scene(vec![boxed(IDENTITY_ROTATION)], p).hash(),
            scene(vec![boxed([-1.0, 0.0, 0.0, 0.0])], p).hash()
        );
        let floor = |n: [f64; 3]| Obstacle::HalfSpace {
            normal: n,
            offset: 0.0,
        };
        assert_eq!(
            scene(vec![floor([0.0, 0.0, 1.0])], p).hash(),
            scene(vec![floor([0.0, 0.0, 3.0])], p).hash()
        );
        // A preset and its expanded DH table are the same robot.
        let r = Robot::pi_5dof();
        let d = r.dh().unwrap();
        let expanded = Robot::new(d.convention(), d.joints().to_vec(), d.link_radii()).unwrap();
        assert_eq!(
            a.hash(),
            Scene::new(expanded, vec![ball(1.0), ball(2.0)], p)
                .unwrap()
                .hash()
        );
    }

    #[test]
    fn anything_that_changes_the_roadmap_changes_the_hash() {
        let p = RoadmapParams::default();
        let base = scene(vec![ball(1.0)], p).hash();
        let variants = [
            scene(vec![ball(1.5)], p),
            scene(vec![ball(1.0), ball(1.0)], p),
            scene(vec![], p),
            scene(vec![ball(1.0)], RoadmapParams { seed: 2, ..p }),
            scene(vec![ball(1.0)], RoadmapParams { samples: 2001, ..p }),
            scene(vec![ball(1.0)], RoadmapParams { margin: 0.1, ..p }),
            scene(vec![ball(1.0)], RoadmapParams { sheets: 1, ..p }),
            scene(vec![ball(1.0)], RoadmapParams { phi_grid: 16, ..p }),
            scene(
                vec![ball(1.0)],
                RoadmapParams {
                    max_edge_step: 0.9,
                    ..p
                },
            ),
            scene(
                vec![ball(1.0)],
                RoadmapParams {
                    engine: crate::all_pairs::Engine::FloydWarshall,
                    ..p
                },
            ),
        ];
        for v in &variants {
            assert_ne!(v.hash(), base, "{:?}", v.params());
        }
        let mut joints = Robot::pi_5dof().dh().unwrap().joints().to_vec();
        joints[3].max = 1.0;
        let r = Robot::new(crate::robot::Convention::Modified, joints, &[1.0]).unwrap();
        assert_ne!(Scene::new(r, vec![ball(1.0)], p).unwrap().hash(), base);
        let thick = Robot::new(
            crate::robot::Convention::Modified,
            Robot::pi_5dof().dh().unwrap().joints().to_vec(),
            &[1.5],
        )
        .unwrap();
        assert_ne!(Scene::new(thick, vec![ball(1.0)], p).unwrap().hash(), base);
    }
}
