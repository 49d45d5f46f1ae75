//! Scenes: the robot, its obstacles and the roadmap parameters that together determine a
//! prepared roadmap; the status and statistics of a scene's build; the roadmap export.
//!
//! A scene's `scene_id` is its canonical hash, computed by the service after defaults are
//! filled in: stable under key order, whitespace, defaults written out or left out, and
//! `-0.0`; different for anything that changes the roadmap.

use std::fmt;

use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

use crate::problem::Problem;
use crate::{Point, Quaternion};

/// Name of the built-in preset for the paper's 5-DOF arm (Pi et al.; cm).
pub const PI_5DOF: &str = "pi-5dof";

/// A scene: `{"robot": ROBOT, "obstacles": [OBSTACLE...], "roadmap": PARAMS}`.
///
/// Body of `POST /v1/scenes`, and the inline `scene` of plan requests.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The arm: a preset name or a DH table.
    pub robot: Robot,
    /// Obstacles, in the robot's unit and world frame. Optional; default: none. An empty
    /// list is left out when serialized.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
    /// Roadmap parameters. Optional; default: every parameter at its default. An all-default
    /// (all-`None`) value is left out when serialized.
    #[serde(default, skip_serializing_if = "RoadmapParams::is_empty")]
    pub roadmap: RoadmapParams,
}

/// The arm: a preset name (`"pi-5dof"`, `"panda"`, `"ur5"`), a Denavit-Hartenberg table,
/// or a URDF document.
///
/// On the wire it is a JSON string or a JSON object (no tag): an object with a `urdf`
/// member is a URDF robot, any other object a DH table. Deserializing dispatches on the
/// JSON type and that member, so a malformed table reports the table's own error (e.g. an
/// unknown field of a joint) rather than "matched no variant".
#[derive(Serialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum Robot {
    /// A built-in robot by name. Known presets: `"pi-5dof"` (the paper's arm: modified DH,
    /// cm, link radius 1.0 cm, limits `t1 [-pi,pi], t2 [0,pi], t3 [-pi,pi],
    /// t4 [-3pi/2,pi/2], t5 [-pi,pi]`). An unknown name is rejected by the service
    /// (`invalid_robot`).
    Preset(String),
    /// Any serial chain of revolute joints given by its DH table.
    Dh(DhRobot),
    /// A robot described by URDF (and SRDF) documents.
    Urdf(UrdfRobot),
}

/// A robot from its URDF document: `{"urdf", "srdf", "base_link", "tip_link", "meshes"}`.
///
/// Lengths are metres (the URDF's); the whole scene shares them.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UrdfRobot {
    /// The URDF document (XML text). Required.
    pub urdf: String,
    /// An SRDF document whose `disable_collisions` pairs are not checked for
    /// self-collision. Optional; without it, link pairs in collision in every one of a
    /// seeded sample of configurations are not checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub srdf: Option<String>,
    /// Where the movable chain starts. Optional; default: the root link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// Where it ends (its origin is the end-effector point). Optional; default: the end
    /// of the only chain of movable joints below the base.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// Mesh files named by `<mesh filename>`: filename as written in the URDF to the
    /// base64 of the STL or OBJ file. Optional; needed for every mesh the robot uses.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub meshes: std::collections::BTreeMap<String, String>,
}

/// Every member a robot object may have (DH or URDF), read first so that an object can
/// be dispatched on its `urdf` member with the strict field checks of each form.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotObject {
    convention: Option<Convention>,
    joints: Option<Vec<DhJoint>>,
    link_radius: Option<LinkRadius>,
    urdf: Option<String>,
    srdf: Option<String>,
    base_link: Option<String>,
    tip_link: Option<String>,
    #[serde(default)]
    meshes: std::collections::BTreeMap<String, String>,
    self_collision: Option<bool>,
}

impl RobotObject {
    fn into_robot<E: de::Error>(self) -> Result<Robot, E> {
        match self.urdf {
            Some(urdf) => {
                for (given, name) in [
                    (self.convention.is_some(), "convention"),
                    (self.joints.is_some(), "joints"),
                    (self.link_radius.is_some(), "link_radius"),
                    (self.self_collision.is_some(), "self_collision"),
                ] {
                    if given {
                        return Err(E::custom(format!(
                            "unknown field `{name}` of a URDF robot (a robot is either a DH table or a URDF document)"
                        )));
                    }
                }
                Ok(Robot::Urdf(UrdfRobot {
                    urdf,
                    srdf: self.srdf,
                    base_link: self.base_link,
                    tip_link: self.tip_link,
                    meshes: self.meshes,
                }))
            }
            None => {
                for (given, name) in [
                    (self.srdf.is_some(), "srdf"),
                    (self.base_link.is_some(), "base_link"),
                    (self.tip_link.is_some(), "tip_link"),
                    (!self.meshes.is_empty(), "meshes"),
                ] {
                    if given {
                        return Err(E::custom(format!(
                            "`{name}` belongs to a URDF robot, which needs `urdf`"
                        )));
                    }
                }
                Ok(Robot::Dh(DhRobot {
                    convention: self
                        .convention
                        .ok_or_else(|| E::missing_field("convention"))?,
                    joints: self.joints.ok_or_else(|| E::missing_field("joints"))?,
                    link_radius: self
                        .link_radius
                        .ok_or_else(|| E::missing_field("link_radius"))?,
                    self_collision: self.self_collision,
                }))
            }
        }
    }
}

/// What the service made of a scene's robot: `robot` of scene status answers.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotInfo {
    /// The movable joints, base to tip: the order of every joint vector.
    pub joint_names: Vec<String>,
    /// The end-effector link (URDF robots).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// Links carrying collision geometry, and geometries in all.
    pub collision_shapes: usize,
    /// Link pairs checked for self-collision.
    pub self_collision_pairs: usize,
    /// Link pairs left unchecked because they collided in every sampled configuration
    /// (URDF robots given without an SRDF).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub always_colliding: Vec<[String; 2]>,
}

impl<'de> Deserialize<'de> for Robot {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RobotVisitor;

        impl<'de> Visitor<'de> for RobotVisitor {
            type Value = Robot;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a robot preset name (e.g. \"pi-5dof\"), a DH table object or a URDF robot object")
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<Robot, E> {
                Ok(Robot::Preset(v.to_owned()))
            }

            fn visit_string<E: de::Error>(self, v: String) -> Result<Robot, E> {
                Ok(Robot::Preset(v))
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Robot, A::Error> {
                RobotObject::deserialize(MapAccessDeserializer::new(map))?.into_robot()
            }
        }

        deserializer.deserialize_any(RobotVisitor)
    }
}

/// A serial chain of revolute joints: `{"convention", "joints": [...], "link_radius"}`.
///
/// Lengths (`a`, `d`, `link_radius`) are in the robot's unit, which every other length of
/// the scene shares; angles in radians.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DhRobot {
    /// How the DH rows are to be read. Required.
    pub convention: Convention,
    /// One row per joint, base to tip (1 to 12 joints).
    pub joints: Vec<DhJoint>,
    /// Collision radius of the links: one number for all, or one per link. Link `i` is the
    /// segment from frame `i` to frame `i + 1` (frame 0 is the world origin, the base
    /// column), so a list has one radius per joint. Robot units, `>= 0`.
    pub link_radius: LinkRadius,
    /// Check self-collision between links with at least one link between them (pairs
    /// whose links in between are too short to keep them apart touch in every
    /// configuration and are not checked). Optional; default `true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub self_collision: Option<bool>,
}

/// Which Denavit-Hartenberg convention a table is written in.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Convention {
    /// Modified (Craig): row `i` is `(alpha_{i-1}, a_{i-1}, d_i, theta_i)` and
    /// `T_i = Rx(alpha) Dx(a) Rz(theta) Dz(d)`. The paper's convention.
    Modified,
    /// Standard (classic): `T_i = Rz(theta) Dz(d) Dx(a) Rx(alpha)`.
    Standard,
}

/// One revolute joint: its DH row and its limits.
///
/// The DH angle is `theta = q + theta_offset`, `q` being the joint's value in a joint
/// vector, which must lie in `[min, max]`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    /// Link twist (radians).
    pub alpha: f64,
    /// Link length (robot units).
    pub a: f64,
    /// Link offset (robot units).
    pub d: f64,
    /// Constant added to the joint value to give the DH angle (radians). Optional;
    /// default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_offset: Option<f64>,
    /// Lower joint limit (radians), `<= max`.
    pub min: f64,
    /// Upper joint limit (radians).
    pub max: f64,
}

/// Link collision radius: one number for every link, or one per link.
#[derive(Serialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum LinkRadius {
    /// The same radius for every link (robot units).
    Uniform(f64),
    /// One radius per link, base to tip (robot units); as many as there are joints.
    PerLink(Vec<f64>),
}

impl<'de> Deserialize<'de> for LinkRadius {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RadiusVisitor;

        impl<'de> Visitor<'de> for RadiusVisitor {
            type Value = LinkRadius;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a link radius: a number, or an array of numbers (one per link)")
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<LinkRadius, E> {
                Ok(LinkRadius::Uniform(v))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<LinkRadius, E> {
                Ok(LinkRadius::Uniform(v as f64))
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<LinkRadius, E> {
                Ok(LinkRadius::Uniform(v as f64))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<LinkRadius, A::Error> {
                Vec::<f64>::deserialize(SeqAccessDeserializer::new(seq)).map(LinkRadius::PerLink)
            }
        }

        deserializer.deserialize_any(RadiusVisitor)
    }
}

/// One obstacle, tagged by `"type"`. Coordinates in the robot's unit, world frame.
///
/// Rotations are optional unit quaternions `[w, x, y, z]` (default: the identity
/// `[1, 0, 0, 0]`), applied about the obstacle's centre.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// `{"type": "box", "center", "size", "rotation"?}`: a box with full side lengths
    /// `size` about `center`.
    Box {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Centre.
        center: Point,
        /// Full side lengths along the box's local x, y, z axes (not half-extents), each
        /// `> 0`.
        size: Point,
        /// Orientation. Optional; default identity.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rotation: Option<Quaternion>,
    },
    /// `{"type": "sphere", "center", "radius"}`: a ball.
    Sphere {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Centre.
        center: Point,
        /// Radius, `> 0`.
        radius: f64,
    },
    /// `{"type": "cylinder", "center", "radius", "height", "rotation"?}`: a solid cylinder
    /// whose axis is its local z axis, `height` long, centred on `center`.
    Cylinder {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Centre (midpoint of the axis).
        center: Point,
        /// Radius, `> 0`.
        radius: f64,
        /// Full height along the local z axis, `> 0`.
        height: f64,
        /// Orientation. Optional; default identity (axis along world z).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rotation: Option<Quaternion>,
    },
    /// `{"type": "capsule", "a", "b", "radius"}`: the segment `a`-`b` swept by a ball.
    Capsule {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// One end of the core segment.
        a: Point,
        /// The other end.
        b: Point,
        /// Radius, `> 0`.
        radius: f64,
    },
    /// `{"type": "convex", "points"}`: the convex hull of `points` (at least 4, not all
    /// coplanar).
    Convex {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// The points `[[x, y, z], ...]`.
        points: Vec<Point>,
    },
    /// `{"type": "mesh", "vertices", "triangles"}`: a triangle mesh, treated as a surface
    /// (an arm link entirely inside a closed mesh does not touch it; use `convex` or boxes
    /// for solids).
    Mesh {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Vertices `[[x, y, z], ...]`.
        vertices: Vec<Point>,
        /// Triangles as zero-based indices into `vertices`, `[[i, j, k], ...]`.
        triangles: Vec<[u32; 3]>,
    },
    /// `{"type": "halfspace", "normal", "offset"}`: the solid half-space of points `p` with
    /// `normal . p <= offset` (`normal` is normalised first), e.g. a floor just below the
    /// base: `normal = [0, 0, 1]`, `offset = -0.1` fills everything below `z = -0.1`.
    #[serde(rename = "halfspace")]
    HalfSpace {
        /// A name, unique in the scene (1-64 of `A-Z a-z 0-9 _ . -`, not only digits and
        /// not `-`), by which `PATCH /v1/scenes/{id}` can address it. Optional.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Outward normal (non-zero; need not be unit length).
        normal: Point,
        /// Offset along the unit normal (robot units).
        offset: f64,
    },
}

impl Obstacle {
    /// Its `name`, if it has one.
    pub fn name(&self) -> Option<&str> {
        match self {
            Self::Box { name, .. }
            | Self::Sphere { name, .. }
            | Self::Cylinder { name, .. }
            | Self::Capsule { name, .. }
            | Self::Convex { name, .. }
            | Self::Mesh { name, .. }
            | Self::HalfSpace { name, .. } => name.as_deref(),
        }
    }
}

/// Roadmap parameters (`PARAMS`). Every field is optional; `None` means the default stated
/// on the field (the defaults of `armplan-core`'s `defaults` module).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct RoadmapParams {
    /// Collision-free Monte-Carlo samples (end-effector points) to draw. Default 2000;
    /// `1..=30000` (the all-pairs tables grow with the square of the node count).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Seed of the sampler: the same scene and seed give the same roadmap, byte for byte.
    /// Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Safety margin added to every link radius (robot units), `>= 0`. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// Configurations per point (IK sheets; two are elbow up and elbow down), `1..=4`.
    /// Default 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sheets: Option<usize>,
    /// Approach angles `phi` tried per point and branch by the analytic IK (a grid over
    /// `[-pi, pi)`), `>= 1`. Default 32.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_grid: Option<usize>,
    /// Largest per-joint difference of a kept roadmap edge (radians), `> 0`. Default 1.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_edge_step: Option<f64>,
    /// All-pairs shortest-path engine. Default `auto`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<Engine>,
}

impl RoadmapParams {
    /// True when every parameter is left at its default (`None`).
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// Which algorithm fills the all-pairs distance and next-hop tables. Both give the same
/// reachability and, to float precision, the same distances.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "snake_case")]
pub enum Engine {
    /// Chosen by graph size and density. The default.
    #[default]
    Auto,
    /// Blocked, parallel Floyd-Warshall (the paper's algorithm).
    FloydWarshall,
    /// Dijkstra from every source (faster on sparse graphs).
    Dijkstra,
}

/// The scenes this service knows, in memory or in its store: the answer of
/// `GET /v1/scenes?limit=N&after=ID`, ordered by `scene_id`. Pages follow one another by
/// `after` (the `next_after` of the previous page).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SceneList {
    /// At most `limit` scenes, by `scene_id`.
    pub scenes: Vec<SceneListing>,
    /// The `after` of the next page; absent on the last page.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_after: Option<String>,
}

/// One scene of a [`SceneList`].
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SceneListing {
    /// The scene's id.
    pub scene_id: String,
    /// Where its build stands (`ready`: in memory or in the store).
    pub status: BuildState,
    /// Bytes its prepared roadmap takes in memory (0 when not in memory).
    pub memory_bytes: u64,
    /// Bytes of its files in the store (0 when not stored).
    pub store_bytes: u64,
    /// When it was last used (prepared, planned on, read from the store), in
    /// milliseconds since the Unix epoch; absent while it builds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_used_ms: Option<u64>,
}

/// The state of a scene and, once it is ready, its statistics: the answer of
/// `POST /v1/scenes` (`202` while building, `200` otherwise) and `GET /v1/scenes/{id}`
/// (which also carries the scene's definition, `scene`).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SceneStatus {
    /// The scene's canonical hash, opaque to clients.
    pub scene_id: String,
    /// Where its build stands.
    pub status: BuildState,
    /// Roadmap statistics; present when `status` is `ready`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stats: Option<SceneStats>,
    /// Why the build failed (code `scene_failed`); present when `status` is `failed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<Problem>,
    /// What the service made of the robot: joint order, shapes, self-collision pairs.
    /// Present in answers of `POST /v1/scenes` and `GET /v1/scenes/{scene_id}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotInfo>,
    /// The scene's definition in the service's canonical form: every roadmap parameter
    /// written out, the robot and obstacles as the scene was first prepared under this id
    /// (another spelling of the same scene, e.g. its obstacles in another order, names the
    /// same `scene_id`). Posting it names the same scene. Present in answers of
    /// `GET /v1/scenes/{scene_id}` whatever the `status` (also for a scene known only from
    /// the store); left out of `POST /v1/scenes` answers, whose client has just sent it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
}

/// Where a scene's build stands.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum BuildState {
    /// The roadmap is being built.
    Building,
    /// The roadmap is prepared; plan requests are answered from it.
    Ready,
    /// The build failed (e.g. no collision-free samples could be drawn); see `error`.
    Failed,
}

/// Statistics of a prepared roadmap.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SceneStats {
    /// Collision-free Monte-Carlo samples (end-effector points).
    pub points: usize,
    /// Graph nodes: (point, sheet) pairs that carry a configuration, and the sampled layer.
    pub nodes: usize,
    /// Candidate edges from the Delaunay tetrahedralisation.
    pub candidate_edges: usize,
    /// Candidate edges kept (valid motion, within `max_edge_step`).
    pub kept_edges: usize,
    /// Self-motion edges joining two configurations of one point.
    pub self_motion_edges: usize,
    /// Nodes of the sampled layer: points' own sampled configurations that no sheet took
    /// (joint-space coverage beside the IK sheets; their `sheet` is `sheets`).
    pub sampled_nodes: usize,
    /// Kept edges between a sampled-layer node and its joint-space nearest neighbours.
    pub joint_layer_edges: usize,
    /// Connected components of the graph.
    pub components: usize,
    /// Nodes in the largest component.
    pub largest_component: usize,
    /// Robot-layer nodes the obstacles block (left out of the graph).
    #[serde(default)]
    pub blocked_nodes: usize,
    /// Robot-layer edges the obstacles block (left out of the graph).
    #[serde(default)]
    pub blocked_edges: usize,
    /// Bytes held by the all-pairs distance and next-hop tables (0 while they are
    /// computed in the background: plans then answer `"tables": "pending"`).
    pub table_bytes: u64,
    /// The all-pairs engine that ran: `floyd_warshall` or `dijkstra`.
    pub engine: String,
    /// Build time per stage (milliseconds).
    pub timing_ms: BuildTiming,
}

/// Build time per stage, in milliseconds. `total` is the whole build, so it is at least
/// the sum of the stages.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct BuildTiming {
    /// Monte-Carlo sampling, self-collision filtered (ms; the robot layer's, shared by every
    /// scene with this robot and these roadmap parameters, as are `delaunay`,
    /// `continuation` and `edges`).
    pub sampling: f64,
    /// Delaunay tetrahedralisation (ms).
    pub delaunay: f64,
    /// IK continuation over the sheets (ms).
    pub continuation: f64,
    /// Edge motion checks (ms).
    pub edges: f64,
    /// The scene layer: what the obstacles block, checked near each obstacle (ms).
    #[serde(default)]
    pub scene: f64,
    /// All-pairs tables (ms; 0 while they are computed in the background).
    pub tables: f64,
    /// The whole build (ms).
    pub total: f64,
}

/// The roadmap of a ready scene, for a viewer: the answer of
/// `GET /v1/scenes/{scene_id}/roadmap?limit=N`.
///
/// At most `limit` points are returned (the first ones, in point order; default 5000,
/// `1..=30000`), with the nodes on those points and the edges between returned nodes.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RoadmapExport {
    /// The scene's canonical hash.
    pub scene_id: String,
    /// End-effector points `[x, y, z]` (robot units); a point's index is its id.
    pub points: Vec<Point>,
    /// Graph nodes, in node order; an edge's indices refer to this list.
    pub nodes: Vec<RoadmapNode>,
    /// Kept edges (Delaunay and self-motion) as pairs of indices into `nodes`, smaller
    /// index first, sorted.
    pub edges: Vec<[u32; 2]>,
    /// True when `limit` cut the export short of the whole roadmap.
    pub truncated: bool,
    /// Sizes of the whole roadmap.
    pub totals: RoadmapTotals,
}

/// One graph node: a point and the sheet whose configuration it carries.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RoadmapNode {
    /// Index into `points`.
    pub point: u32,
    /// Sheet index (`0..sheets`), or `sheets` for a node of the sampled layer (the point's
    /// own sampled configuration).
    pub sheet: u32,
    /// The node's configuration (radians).
    pub joints: Vec<f64>,
}

/// Sizes of a whole roadmap, whatever part of it an export returns.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RoadmapTotals {
    /// Points.
    pub points: usize,
    /// Nodes.
    pub nodes: usize,
    /// Edges.
    pub edges: usize,
}
