//! Scenes on the wire: robots, obstacles and roadmap parameters to a validated, hashed
//! [`core::scene::Scene`], and back to the canonical wire form.

use std::sync::Arc;

use armplan_api as wire;
use armplan_api::ProblemCode;
use armplan_core as core;
use core::robot::RobotError;
use core::scene::{ObstacleError, SceneError};

use super::join;
use super::policy::estimated_table_bytes;
use crate::config::Limits;
use crate::error::Error;

/// A validated scene, and its wire form with every roadmap default written out (what the
/// store keeps to rebuild it).
pub struct SceneInput {
    /// The validated scene (hashed).
    pub scene: core::scene::Scene,
    /// The wire scene with every roadmap default written out: what the store keeps and
    /// `GET /v1/scenes/{id}` answers (shared, not copied, by the cache's entries).
    pub canonical: Arc<wire::Scene>,
}

/// Validates a wire scene under the service's `limits` and the cache budget
/// `cache_bytes`, collision world included ([`scene_hashed`], then [`accept`]).
///
/// # Errors
/// `limit_exceeded` (too many obstacles, too large a mesh, too many samples, tables over
/// the cache budget), `invalid_robot`, `invalid_obstacle`, `invalid_params`, each naming
/// the field.
pub fn scene(
    s: &wire::Scene,
    prefix: &str,
    limits: &Limits,
    cache_bytes: u64,
) -> Result<SceneInput, Error> {
    let input = scene_hashed(s, prefix, limits, cache_bytes)?;
    accept(&input, prefix)?;
    Ok(input)
}

/// Builds the collision world of a validated scene (parry3d's hull and mesh acceptance,
/// shape support); the scene keeps it, so a build of this input does not build it again.
///
/// # Errors
/// `invalid_obstacle` naming the obstacle parry3d rejects, under `prefix`.
pub fn accept(input: &SceneInput, prefix: &str) -> Result<(), Error> {
    input
        .scene
        .checker()
        .map(drop)
        .map_err(|c| collision_error(prefix, &c))
}

/// [`scene`] without the collision world: everything checked but parry3d's acceptance of
/// hulls and meshes, and hashed. For a caller that looks the hash up first and needs the
/// world only for a scene nobody has accepted yet ([`accept`]).
///
/// # Errors
/// As [`scene`], but for the shapes parry3d rejects.
pub fn scene_hashed(
    s: &wire::Scene,
    prefix: &str,
    limits: &Limits,
    cache_bytes: u64,
) -> Result<SceneInput, Error> {
    let robot = robot(&s.robot, &join(prefix, "robot"), limits)?;
    if s.obstacles.len() > limits.obstacles {
        return Err(Error::limit(
            join(prefix, "obstacles"),
            format!(
                "{} obstacles; this service accepts at most {}",
                s.obstacles.len(),
                limits.obstacles
            ),
        ));
    }
    let mut obstacles = Vec::with_capacity(s.obstacles.len());
    let mut named = std::collections::HashMap::new();
    for (i, o) in s.obstacles.iter().enumerate() {
        let at = join(prefix, &format!("obstacles[{i}]"));
        obstacles.push(obstacle(o, &at, limits)?);
        if let Some(name) = o.name() {
            obstacle_name(name, &at)?;
            if let Some(j) = named.insert(name, i) {
                return Err(Error::field(
                    ProblemCode::InvalidObstacle,
                    join(&at, "name"),
                    format!(
                        "obstacles[{j}] and obstacles[{i}] are both named {name:?}; names are unique in a scene"
                    ),
                ));
            }
        }
    }
    let params = roadmap_params(&s.roadmap);
    let rp = |f: &str| join(prefix, &format!("roadmap.{f}"));
    if params.samples > limits.samples {
        return Err(Error::limit(
            rp("samples"),
            format!(
                "{} samples; this service accepts at most {}",
                params.samples, limits.samples
            ),
        ));
    }
    let scene = core::scene::Scene::new(robot, obstacles, params)
        .map_err(|e| match e {
            SceneError::Obstacle { index, source } => {
                obstacle_error(&join(prefix, &format!("obstacles[{index}]")), &source)
            }
            SceneError::Params(p) => {
                Error::field(ProblemCode::InvalidParams, rp(p.field), p.reason)
            }
            SceneError::Collision(c) => collision_error(prefix, &c),
        })?
        .with_names(
            s.obstacles
                .iter()
                .map(|o| o.name().map(str::to_owned))
                .collect(),
        );
    let estimate = estimated_table_bytes(scene.params());
    if estimate > cache_bytes {
        return Err(Error::limit(
            rp("samples"),
            format!(
                "the roadmap's tables would take up to {estimate} bytes, more than this \
                 service's cache budget of {cache_bytes} bytes; use fewer samples or sheets"
            ),
        ));
    }
    let canonical = Arc::new(wire::Scene {
        robot: s.robot.clone(),
        obstacles: s.obstacles.clone(),
        roadmap: wire_params(scene.params()),
    });
    let cost = crate::scenes::cost::estimate(&canonical);
    if cost.total_ms() > limits.build_ms as f64 {
        let field = if cost.obstacle_bound() {
            join(prefix, "obstacles")
        } else {
            rp("samples")
        };
        return Err(Error::limit(
            field,
            format!(
                "the build is estimated at {:.0} ms (tables {:.0} ms, edge checks {:.0} ms), \
                 more than this service's build budget of {} ms; use fewer samples or \
                 sheets, or simpler obstacles",
                cost.total_ms(),
                cost.tables_ms,
                cost.edges_ms,
                limits.build_ms
            ),
        ));
    }
    Ok(SceneInput { scene, canonical })
}

fn collision_error(prefix: &str, c: &core::collision::CollisionError) -> Error {
    use core::collision::CollisionError as C;
    match c {
        C::Obstacle { index, source } => {
            obstacle_error(&join(prefix, &format!("obstacles[{index}]")), source)
        }
        C::Shape { index, reason } => Error::field(
            ProblemCode::InvalidObstacle,
            join(prefix, &format!("obstacles[{index}]")),
            format!("the shape was rejected: {reason}"),
        ),
        C::Unsupported { index, .. } => Error::field(
            ProblemCode::InvalidObstacle,
            join(prefix, &format!("obstacles[{index}]")),
            format!("the shape was rejected: {c}"),
        ),
        C::Margin(m) => Error::field(
            ProblemCode::InvalidParams,
            join(prefix, "roadmap.margin"),
            format!(
                "margin must be a finite number >= 0, got {}",
                core::math::Short(*m)
            ),
        ),
    }
}

/// The roadmap parameters of a wire scene, defaults filled in.
pub fn roadmap_params(p: &wire::RoadmapParams) -> core::roadmap::RoadmapParams {
    let d = core::roadmap::RoadmapParams::default();
    core::roadmap::RoadmapParams {
        samples: p.samples.unwrap_or(d.samples),
        seed: p.seed.unwrap_or(d.seed),
        margin: p.margin.unwrap_or(d.margin),
        sheets: p.sheets.unwrap_or(d.sheets),
        phi_grid: p.phi_grid.unwrap_or(d.phi_grid),
        max_edge_step: p.max_edge_step.unwrap_or(d.max_edge_step),
        engine: match p.engine {
            None => d.engine,
            Some(wire::Engine::Auto) => core::all_pairs::Engine::Auto,
            Some(wire::Engine::FloydWarshall) => core::all_pairs::Engine::FloydWarshall,
            Some(wire::Engine::Dijkstra) => core::all_pairs::Engine::Dijkstra,
        },
    }
}

fn wire_params(p: &core::roadmap::RoadmapParams) -> wire::RoadmapParams {
    wire::RoadmapParams {
        samples: Some(p.samples),
        seed: Some(p.seed),
        margin: Some(p.margin),
        sheets: Some(p.sheets),
        phi_grid: Some(p.phi_grid),
        max_edge_step: Some(p.max_edge_step),
        engine: Some(match p.engine {
            core::all_pairs::Engine::Auto => wire::Engine::Auto,
            core::all_pairs::Engine::FloydWarshall => wire::Engine::FloydWarshall,
            core::all_pairs::Engine::Dijkstra => wire::Engine::Dijkstra,
        }),
    }
}

/// Validates a wire robot; `at` is the path of the `robot` field.
///
/// # Errors
/// `invalid_robot` naming the field: an unknown preset, or a DH table that
/// [`core::robot::Robot::new`] rejects.
pub fn robot(r: &wire::Robot, at: &str, limits: &Limits) -> Result<core::robot::Robot, Error> {
    match r {
        wire::Robot::Preset(name) => core::robot::preset(name).ok_or_else(|| {
            Error::field(
                ProblemCode::InvalidRobot,
                at,
                format!(
                    "unknown robot preset {name:?}; known presets: {}",
                    core::robot::preset::NAMES.join(", ")
                ),
            )
        }),
        wire::Robot::Urdf(u) => urdf_robot(u, at, limits),
        wire::Robot::Dh(dh) => {
            let joints = dh
                .joints
                .iter()
                .map(|j| core::robot::Joint {
                    alpha: j.alpha,
                    a: j.a,
                    d: j.d,
                    theta_offset: j.theta_offset.unwrap_or(0.0),
                    min: j.min,
                    max: j.max,
                })
                .collect();
            let convention = match dh.convention {
                wire::Convention::Modified => core::robot::Convention::Modified,
                wire::Convention::Standard => core::robot::Convention::Standard,
            };
            let radii = match &dh.link_radius {
                wire::LinkRadius::Uniform(r) => vec![*r],
                wire::LinkRadius::PerLink(r) => r.clone(),
            };
            if radii.is_empty() {
                return Err(Error::field(
                    ProblemCode::InvalidRobot,
                    join(at, "link_radius"),
                    "link_radius is an empty list; give one radius, or one per link",
                ));
            }
            core::robot::Robot::new(convention, joints, &radii)
                .map_err(|e| {
                    let field = match &e {
                        RobotError::NoJoints | RobotError::TooManyJoints { .. } => {
                            join(at, "joints")
                        }
                        RobotError::NotFinite { field } | RobotError::OutOfRange { field, .. } => {
                            join(at, field)
                        }
                        RobotError::LimitsInverted { joint, .. } => {
                            join(at, &format!("joints[{joint}].min"))
                        }
                        RobotError::RadiusCount { .. } => join(at, "link_radius"),
                        RobotError::MissingMesh { .. } | RobotError::TooManyShapes { .. } => {
                            at.to_string()
                        }
                    };
                    Error::field(ProblemCode::InvalidRobot, field, e.to_string())
                })
                .map(|r| {
                    if dh.self_collision == Some(false) {
                        r.without_self_collision()
                    } else {
                        r
                    }
                })
        }
    }
}

/// Configurations sampled to find the self-collision pairs that always collide, for a
/// URDF robot given without an SRDF (seeded: the same robot, the same pairs).
const ALWAYS_COLLIDING_SAMPLES: usize = 1000;

/// A URDF robot: the document parsed within the default [`core::robot::urdf::UrdfLimits`]
/// (4 MiB, 256 links and joints, 4,096 collision elements), the chain selected, meshes
/// decoded (base64) and read ([`core::robot::urdf::mesh`], their convex hulls), the SRDF's
/// pairs disabled, or without one the pairs colliding in every sampled configuration.
///
/// # Errors
/// `invalid_robot` naming the field: `robot.urdf.<element path>` for the document,
/// `robot.srdf...`, `robot.base_link`, `robot.tip_link`, `robot.meshes["file"]` for a
/// mesh that is missing, not base64, not STL/OBJ, or flat.
fn urdf_robot(u: &wire::UrdfRobot, at: &str, limits: &Limits) -> Result<core::robot::Robot, Error> {
    use base64::Engine as _;
    use core::robot::urdf::{Geometry, UrdfError, UrdfLimits, UrdfModel, mesh, parse_srdf};
    let invalid =
        |field: String, message: String| Error::field(ProblemCode::InvalidRobot, field, message);
    let urdf_error = |doc: &str, e: UrdfError| {
        let field = match (&e, e.field()) {
            (UrdfError::LinkNotFound { field, .. }, _) => join(at, field),
            (_, Some(f)) => join(at, &format!("{doc}.{f}")),
            (_, None) => join(at, doc),
        };
        match e {
            UrdfError::TooLarge { .. } => Error::limit(field, format!("{e} of this service")),
            _ => invalid(field, e.to_string()),
        }
    };
    let urdf_limits = UrdfLimits {
        max_bytes: limits.urdf_bytes,
        max_links: limits.robot_links,
        max_joints: limits.robot_links,
        max_geometries: limits.robot_shapes,
    };
    let mesh_limits = mesh::MeshLimits {
        max_bytes: limits.urdf_bytes,
        max_triangles: limits.robot_mesh_triangles,
        max_vertices: limits.robot_mesh_triangles,
    };
    let model = UrdfModel::parse_with(&u.urdf, &urdf_limits).map_err(|e| urdf_error("urdf", e))?;
    let chain = model
        .select(u.base_link.as_deref(), u.tip_link.as_deref())
        .map_err(|e| urdf_error("urdf", e))?;
    let disabled = match &u.srdf {
        Some(srdf) => parse_srdf(srdf, &model).map_err(|e| urdf_error("srdf", e))?,
        None => Vec::new(),
    };
    let mut meshes = std::collections::BTreeMap::new();
    for g in chain.geometries() {
        let Geometry::Mesh { filename, .. } = &g.collision.geometry else {
            continue;
        };
        if meshes.contains_key(filename) {
            continue;
        }
        let link = &chain.links()[g.link].name;
        let field = join(at, &format!("meshes[{filename:?}]"));
        let Some(encoded) = u.meshes.get(filename) else {
            return Err(invalid(
                field,
                format!(
                    "link {link}: mesh file {filename:?} was not given: send its bytes, base64-encoded, in robot.meshes"
                ),
            ));
        };
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(encoded.trim())
            .map_err(|e| {
                invalid(
                    field.clone(),
                    format!("link {link}: {filename:?} is not base64: {e}"),
                )
            })?;
        let vertices = mesh::read_mesh(filename, &bytes, &mesh_limits).map_err(|e| {
            let message = format!("link {link}: {e}");
            match e {
                mesh::MeshError::TooLarge { .. } => Error::limit(field.clone(), message),
                _ => invalid(field.clone(), message),
            }
        })?;
        let hull = mesh::convex_hull(&vertices, [1.0, 1.0, 1.0])
            .map_err(|e| invalid(field.clone(), format!("link {link}: {filename:?}: {e}")))?;
        let points: Vec<core::math::Point3> =
            hull.into_iter().map(core::math::Point3::from).collect();
        meshes.insert(filename.clone(), points);
    }
    let robot = core::robot::Robot::from_urdf(chain, &disabled, &meshes)
        .map_err(|e| invalid(join(at, "urdf"), e.to_string()))?;
    if u.srdf.is_some() {
        return Ok(robot);
    }
    let always = core::collision::always_colliding(&robot, ALWAYS_COLLIDING_SAMPLES, 0);
    if always.is_empty() {
        return Ok(robot);
    }
    let body = robot.body().clone();
    Ok(robot.without_pairs(|p| {
        let (a, b) = (body.shapes()[p.a].link, body.shapes()[p.b].link);
        always.binary_search(&(a.min(b), a.max(b))).is_ok()
    }))
}

/// What the service made of `robot` (`robot` of scene status answers), with the link
/// pairs left unchecked after sampling ([`core::robot::Robot::without_pairs`]) named.
pub fn robot_info(robot: &core::robot::Robot) -> wire::RobotInfo {
    let body = robot.body();
    let names = body.link_names();
    let checked = body.link_pairs();
    let always = body
        .dropped_link_pairs()
        .iter()
        .map(|&(a, b)| [names[a].clone(), names[b].clone()])
        .collect();
    wire::RobotInfo {
        joint_names: robot.joint_names(),
        tip_link: robot.urdf().map(|c| c.links()[c.tip()].name.clone()),
        collision_shapes: body.shapes().len(),
        self_collision_pairs: checked.len(),
        always_colliding: always,
    }
}

/// Longest obstacle name, in bytes.
pub const MAX_OBSTACLE_NAME: usize = 64;

/// Checks an obstacle's `name` (at `at`): 1 to [`MAX_OBSTACLE_NAME`] characters of
/// `A-Z a-z 0-9 _ . -`, not only digits and not `-` (those are array indices in a JSON
/// Pointer, so a name can stand where a patch path would put an index).
fn obstacle_name(name: &str, at: &str) -> Result<(), Error> {
    let valid = !name.is_empty()
        && name.len() <= MAX_OBSTACLE_NAME
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-'))
        && !name.bytes().all(|b| b.is_ascii_digit())
        && name != "-";
    if valid {
        Ok(())
    } else {
        Err(Error::field(
            ProblemCode::InvalidObstacle,
            join(at, "name"),
            format!(
                "{name:?} is not an obstacle name: 1 to {MAX_OBSTACLE_NAME} of A-Z a-z 0-9 _ . -, \
                 not only digits and not \"-\""
            ),
        ))
    }
}

fn obstacle(o: &wire::Obstacle, at: &str, limits: &Limits) -> Result<core::scene::Obstacle, Error> {
    use core::scene::{IDENTITY_ROTATION, Obstacle as O};
    let count = |field: &str, n: usize| {
        if n > limits.mesh_triangles {
            Err(Error::limit(
                join(at, field),
                format!(
                    "{n} {field}; this service accepts at most {} per obstacle",
                    limits.mesh_triangles
                ),
            ))
        } else {
            Ok(())
        }
    };
    Ok(match o {
        wire::Obstacle::Box {
            center,
            size,
            rotation,
            ..
        } => O::Box {
            center: *center,
            size: *size,
            rotation: rotation.unwrap_or(IDENTITY_ROTATION),
        },
        wire::Obstacle::Sphere { center, radius, .. } => O::Sphere {
            center: *center,
            radius: *radius,
        },
        wire::Obstacle::Cylinder {
            center,
            radius,
            height,
            rotation,
            ..
        } => O::Cylinder {
            center: *center,
            radius: *radius,
            height: *height,
            rotation: rotation.unwrap_or(IDENTITY_ROTATION),
        },
        wire::Obstacle::Capsule { a, b, radius, .. } => O::Capsule {
            a: *a,
            b: *b,
            radius: *radius,
        },
        wire::Obstacle::Convex { points, .. } => {
            count("points", points.len())?;
            O::Convex {
                points: points.clone(),
            }
        }
        wire::Obstacle::Mesh {
            vertices,
            triangles,
            ..
        } => {
            count("vertices", vertices.len())?;
            count("triangles", triangles.len())?;
            O::Mesh {
                vertices: vertices.clone(),
                triangles: triangles.clone(),
            }
        }
        wire::Obstacle::HalfSpace { normal, offset, .. } => O::HalfSpace {
            normal: *normal,
            offset: *offset,
        },
    })
}

fn obstacle_error(at: &str, e: &ObstacleError) -> Error {
    let field = match e {
        ObstacleError::NotFinite { field }
        | ObstacleError::TooLarge { field, .. }
        | ObstacleError::NotPositive { field, .. }
        | ObstacleError::BadIndex { field, .. }
        | ObstacleError::Count { field, .. } => join(at, field),
        ObstacleError::NotUnitQuaternion { .. } => join(at, "rotation"),
        ObstacleError::ZeroNormal => join(at, "normal"),
        ObstacleError::FlatHull => join(at, "points"),
    };
    Error::field(ProblemCode::InvalidObstacle, field, e.to_string())
}
