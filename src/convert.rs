//! Wire types (`armplan-api`) to validated core types (`armplan-core`) and back: the only
//! place where the two meet.
//!
//! Every rejection names the field at fault as a path into the request body, e.g.
//! `scene.obstacles[2].size[1]`, `scene.robot.joints[0].min` or `start.joints`. Functions
//! that read a scene take the `prefix` under which the scene sits in the body (`"scene"`
//! in plan requests, `""` when the scene is the body).

mod status;
pub use status::{scene_list, scene_status};

use std::sync::Arc;
use std::time::Duration;

use armplan_api as wire;
use armplan_api::ProblemCode;
use armplan_core as core;
use core::planner::{EndpointError, Method, PlanOutcome, PlanStatus};
use core::robot::{JointsError, RobotError};
use core::scene::{ObstacleError, SceneError};

use crate::config::Limits;
use crate::error::Error;

/// `prefix.rest`, or `rest` for an empty prefix.
pub fn join(prefix: &str, rest: &str) -> String {
    if prefix.is_empty() {
        rest.to_owned()
    } else if rest.starts_with('[') {
        format!("{prefix}{rest}")
    } else {
        format!("{prefix}.{rest}")
    }
}

/// Bytes the all-pairs tables of a scene may take at most: 6 bytes per node pair (f32
/// distance + u16 next hop), `samples * sheets` nodes at most.
pub fn estimated_table_bytes(params: &core::roadmap::RoadmapParams) -> u64 {
    let nodes = (params.samples as u64).saturating_mul(params.sheets as u64);
    nodes.saturating_mul(nodes).saturating_mul(6)
}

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
/// `cache_bytes`.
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
    let robot = robot(&s.robot, &join(prefix, "robot"))?;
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
    for (i, o) in s.obstacles.iter().enumerate() {
        obstacles.push(obstacle(
            o,
            &join(prefix, &format!("obstacles[{i}]")),
            limits,
        )?);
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
    let scene = core::scene::Scene::new(robot, obstacles, params).map_err(|e| match e {
        SceneError::Obstacle { index, source } => {
            obstacle_error(&join(prefix, &format!("obstacles[{index}]")), &source)
        }
        SceneError::Params(p) => Error::field(ProblemCode::InvalidParams, rp(p.field), p.reason),
        SceneError::Collision(c) => collision_error(prefix, &c),
    })?;
    // parry3d may still reject a hull or mesh: find out now, not in the build.
    scene.checker().map_err(|c| collision_error(prefix, &c))?;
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
        C::Margin(m) => Error::field(
            ProblemCode::InvalidParams,
            join(prefix, "roadmap.margin"),
            format!("margin must be a finite number >= 0, got {m}"),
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
pub fn robot(r: &wire::Robot, at: &str) -> Result<core::robot::Robot, Error> {
    match r {
        wire::Robot::Preset(name) => core::robot::Robot::preset(name).ok_or_else(|| {
            Error::field(
                ProblemCode::InvalidRobot,
                at,
                format!(
                    "unknown robot preset {name:?}; known presets: {}",
                    core::robot::Robot::preset_names().join(", ")
                ),
            )
        }),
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
            core::robot::Robot::new(convention, joints, &radii).map_err(|e| {
                let field = match &e {
                    RobotError::NoJoints | RobotError::TooManyJoints { .. } => join(at, "joints"),
                    RobotError::NotFinite { field } | RobotError::OutOfRange { field, .. } => {
                        join(at, field)
                    }
                    RobotError::LimitsInverted { joint, .. } => {
                        join(at, &format!("joints[{joint}].min"))
                    }
                    RobotError::RadiusCount { .. } => join(at, "link_radius"),
                };
                Error::field(ProblemCode::InvalidRobot, field, e.to_string())
            })
        }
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
        } => O::Box {
            center: *center,
            size: *size,
            rotation: rotation.unwrap_or(IDENTITY_ROTATION),
        },
        wire::Obstacle::Sphere { center, radius } => O::Sphere {
            center: *center,
            radius: *radius,
        },
        wire::Obstacle::Cylinder {
            center,
            radius,
            height,
            rotation,
        } => O::Cylinder {
            center: *center,
            radius: *radius,
            height: *height,
            rotation: rotation.unwrap_or(IDENTITY_ROTATION),
        },
        wire::Obstacle::Capsule { a, b, radius } => O::Capsule {
            a: *a,
            b: *b,
            radius: *radius,
        },
        wire::Obstacle::Convex { points } => {
            count("points", points.len())?;
            O::Convex {
                points: points.clone(),
            }
        }
        wire::Obstacle::Mesh {
            vertices,
            triangles,
        } => {
            count("vertices", vertices.len())?;
            count("triangles", triangles.len())?;
            O::Mesh {
                vertices: vertices.clone(),
                triangles: triangles.clone(),
            }
        }
        wire::Obstacle::HalfSpace { normal, offset } => O::HalfSpace {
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

/// A wire endpoint as the planner's.
pub fn endpoint(e: &wire::Endpoint) -> core::planner::Endpoint {
    match e {
        wire::Endpoint::Joints { joints } => core::planner::Endpoint::Joints(joints.clone()),
        wire::Endpoint::Position {
            position,
            phi,
            elbow,
            shoulder,
        } => core::planner::Endpoint::Position {
            point: *position,
            phi: *phi,
            elbow: elbow.map(core_elbow),
            shoulder: shoulder.map(core_shoulder),
        },
    }
}

fn core_elbow(e: wire::Elbow) -> core::robot::ik::Elbow {
    match e {
        wire::Elbow::Up => core::robot::ik::Elbow::Up,
        wire::Elbow::Down => core::robot::ik::Elbow::Down,
    }
}

fn core_shoulder(s: wire::Shoulder) -> core::robot::ik::Shoulder {
    match s {
        wire::Shoulder::Front => core::robot::ik::Shoulder::Front,
        wire::Shoulder::Back => core::robot::ik::Shoulder::Back,
    }
}

fn wire_elbow(e: core::robot::ik::Elbow) -> wire::Elbow {
    match e {
        core::robot::ik::Elbow::Up => wire::Elbow::Up,
        core::robot::ik::Elbow::Down => wire::Elbow::Down,
    }
}

fn wire_shoulder(s: core::robot::ik::Shoulder) -> wire::Shoulder {
    match s {
        core::robot::ik::Shoulder::Front => wire::Shoulder::Front,
        core::robot::ik::Shoulder::Back => wire::Shoulder::Back,
    }
}

/// Plan options with defaults filled in, and the service's bounds applied.
#[derive(Clone, Debug)]
pub struct PlanSettings {
    /// The planner's options.
    pub options: core::planner::PlanOptions,
    /// How long to wait for the scene's build.
    pub wait: Duration,
    /// The planning deadline per query.
    pub timeout: Duration,
}

/// Smallest `options.step` (radians). The refined path has a waypoint every `step`
/// radians (per joint), so the step bounds the size of the answer: a path of joint
/// length `L` has at most about `L / step` waypoints. (Found by the fuzz test: a step of
/// 1e-300 made one plan allocate without bound; the core now clamps to the same bound.)
pub const MIN_STEP: f64 = armplan_core::planner::MIN_STEP;

/// Default `options.wait_ms`.
pub const DEFAULT_WAIT_MS: u64 = 30_000;
/// Default `options.timeout_ms`.
pub const DEFAULT_TIMEOUT_MS: u64 = 1_000;

/// Validates plan options.
///
/// # Errors
/// `limit_exceeded` for `options.wait_ms` or `options.timeout_ms` over the service's
/// bounds, `invalid_params` for a `step` outside `[MIN_STEP, 2 pi]`.
pub fn plan_options(o: &wire::PlanOptions, limits: &Limits) -> Result<PlanSettings, Error> {
    let wait_ms = within(
        "options.wait_ms",
        o.wait_ms.unwrap_or(DEFAULT_WAIT_MS.min(limits.wait_ms)),
        limits.wait_ms,
        "ms",
    )?;
    let timeout_ms = within(
        "options.timeout_ms",
        o.timeout_ms
            .unwrap_or(DEFAULT_TIMEOUT_MS.min(limits.timeout_ms)),
        limits.timeout_ms,
        "ms",
    )?;
    let mut options = core::planner::PlanOptions::default();
    if let Some(step) = o.step {
        if !(MIN_STEP..=std::f64::consts::TAU).contains(&step) {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "options.step",
                format!("step must be in [{MIN_STEP}, 2 pi] radians, got {step}"),
            ));
        }
        options.step = step;
    }
    if let Some(optimize) = o.optimize {
        options.optimize = optimize;
    }
    if let Some(seed) = o.seed {
        options.seed = seed;
    }
    Ok(PlanSettings {
        options,
        wait: Duration::from_millis(wait_ms),
        timeout: Duration::from_millis(timeout_ms),
    })
}

/// `value` of the request's `field`, if within the service's `bound` (in `unit`).
///
/// # Errors
/// `limit_exceeded` naming `field` when `value > bound`.
pub fn within<T: PartialOrd + std::fmt::Display>(
    field: &str,
    value: T,
    bound: T,
    unit: &str,
) -> Result<T, Error> {
    if value > bound {
        let name = field.rsplit('.').next().unwrap_or(field);
        return Err(Error::limit(
            field,
            format!("{name} {value} exceeds this service's bound of {bound} {unit}"),
        ));
    }
    Ok(value)
}

/// Where a plan request names its scene.
pub enum SceneRef<'a> {
    /// By id.
    Id(&'a str),
    /// Inline.
    Inline(&'a wire::Scene),
}

/// Exactly one of `scene_id` and `scene`.
///
/// # Errors
/// `invalid_request` when both or neither are given.
pub fn scene_ref<'a>(
    id: &'a Option<String>,
    scene: &'a Option<wire::Scene>,
) -> Result<SceneRef<'a>, Error> {
    match (id, scene) {
        (Some(id), None) => Ok(SceneRef::Id(id)),
        (None, Some(s)) => Ok(SceneRef::Inline(s)),
        (Some(_), Some(_)) => Err(Error::field(
            ProblemCode::InvalidRequest,
            "scene_id",
            "give either scene_id or scene, not both",
        )),
        (None, None) => Err(Error::client(
            ProblemCode::InvalidRequest,
            "give scene_id (a prepared scene) or scene (inline)",
        )),
    }
}

/// A planner outcome as a query result, or the problem with its start or goal.
///
/// `total_us` is the request's own time (waiting for the build excluded).
///
/// # Errors
/// `invalid_joints`, `invalid_position`, `start_invalid`, `goal_invalid`, `unreachable`,
/// `invalid_request` (IK hints for an arm without the analytic solver), naming the field
/// (`start.joints[2]`, `goal.position`, ...).
pub fn outcome(o: &PlanOutcome, timeout: Duration) -> Result<wire::QueryResult, Error> {
    let method = match (o.method, o.timing.local > 0.0) {
        (Some(m), _) => method(m),
        (None, true) => wire::PlanMethod::Local,
        (None, false) => wire::PlanMethod::Roadmap,
    };
    let t = &o.timing;
    let us = |v: f64| v.max(0.0).round() as u64;
    let timing_us = wire::PlanTiming {
        total: us(t.total),
        connect: us(t.connect),
        table: us(t.table),
        optimize: us(t.optimize),
        refine: us(t.refine),
        shortcut: us(t.shortcut),
        verify: us(t.verify),
    };
    match &o.status {
        PlanStatus::Found => Ok(wire::QueryResult {
            status: wire::PlanStatus::Found,
            method,
            path: o.path.as_ref().map(path),
            timing_us,
            detail: None,
        }),
        PlanStatus::NoPath => Ok(wire::QueryResult {
            status: wire::PlanStatus::NoPath,
            method,
            path: None,
            timing_us,
            detail: Some(if o.stats.timed_out {
                format!(
                    "the planning deadline of {} ms passed before a path was found",
                    timeout.as_millis()
                )
            } else {
                "start and goal are not connected by the roadmap, the direct motion or the \
                 local planner"
                    .to_owned()
            }),
        }),
        PlanStatus::InvalidStart(e) => Err(endpoint_error("start", e)),
        PlanStatus::InvalidGoal(e) => Err(endpoint_error("goal", e)),
    }
}

fn method(m: Method) -> wire::PlanMethod {
    match m {
        Method::Roadmap => wire::PlanMethod::Roadmap,
        Method::Direct => wire::PlanMethod::Direct,
        Method::Local => wire::PlanMethod::Local,
    }
}

/// The problem with a start (`which = "start"`) or goal.
pub fn endpoint_error(which: &str, e: &EndpointError) -> Error {
    let invalid = if which == "start" {
        ProblemCode::StartInvalid
    } else {
        ProblemCode::GoalInvalid
    };
    match e {
        EndpointError::Joints(j) => match j {
            JointsError::WrongLength { .. } => Error::field(
                ProblemCode::InvalidJoints,
                format!("{which}.joints"),
                format!("{which}: {j}"),
            ),
            JointsError::NotFinite { index } => Error::field(
                ProblemCode::InvalidJoints,
                format!("{which}.joints[{index}]"),
                format!("{which}: {j}"),
            ),
            JointsError::OutOfLimits { index, .. } => Error::field(
                invalid,
                format!("{which}.joints[{index}]"),
                format!("the {which} configuration is out of limits: {j}"),
            ),
        },
        EndpointError::NotFinite => Error::field(
            ProblemCode::InvalidPosition,
            format!("{which}.position"),
            format!("the {which} position is not finite"),
        ),
        EndpointError::InCollision => Error::field(
            invalid,
            which,
            format!("the {which} is in collision (link radii and margin included)"),
        ),
        EndpointError::Unreachable(ik) => Error::field(
            ProblemCode::Unreachable,
            format!("{which}.position"),
            format!("the {which} position has no IK solution within the limits: {ik}"),
        ),
        EndpointError::BranchUnsupported => {
            Error::field(ProblemCode::InvalidRequest, which, e.to_string())
        }
    }
}

/// A planned path on the wire.
pub fn path(p: &core::planner::Path) -> wire::PlannedPath {
    wire::PlannedPath {
        waypoints: (0..p.len())
            .map(|i| wire::Waypoint {
                joints: p.waypoint(i).to_vec(),
                position: p.positions[i],
            })
            .collect(),
        cartesian_length: p.cartesian_length,
        joint_length: p.joint_length,
        max_joint_step: p.max_joint_step,
    }
}

/// A roadmap's statistics on the wire.
pub fn stats(s: &core::roadmap::BuildStats) -> wire::SceneStats {
    let t = &s.timing_ms;
    wire::SceneStats {
        points: s.points,
        nodes: s.nodes,
        candidate_edges: s.candidate_edges,
        kept_edges: s.kept_edges,
        self_motion_edges: s.self_motion_edges,
        components: s.components,
        largest_component: s.largest_component,
        table_bytes: s.table_bytes as u64,
        engine: s.engine.to_owned(),
        timing_ms: wire::BuildTiming {
            sampling: t.sampling,
            delaunay: t.delaunay,
            continuation: t.continuation,
            edges: t.edges,
            tables: t.tables,
            total: t.total,
        },
    }
}

/// The first `limit` points of a roadmap with their nodes and the edges among them.
pub fn roadmap_export(id: &str, r: &core::roadmap::Roadmap, limit: usize) -> wire::RoadmapExport {
    let points = r.points().len().min(limit);
    // Nodes are point-major: the nodes on the first `points` points are a prefix.
    let nodes = (0..r.node_count())
        .take_while(|&n| r.node_point(n) < points)
        .count();
    let mut edges: Vec<[u32; 2]> = r
        .edges()
        .iter()
        .filter(|(a, b, _)| (*a as usize) < nodes && (*b as usize) < nodes)
        .map(|&(a, b, _)| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    wire::RoadmapExport {
        scene_id: id.to_owned(),
        points: r.points()[..points].to_vec(),
        nodes: (0..nodes)
            .map(|n| wire::RoadmapNode {
                point: r.node_point(n) as u32,
                sheet: r.node_sheet(n) as u32,
                joints: r.node_config(n).to_vec(),
            })
            .collect(),
        truncated: points < r.points().len(),
        edges,
        totals: wire::RoadmapTotals {
            points: r.points().len(),
            nodes: r.node_count(),
            edges: r.edges().len(),
        },
    }
}

/// Forward kinematics on the wire.
///
/// # Errors
/// `invalid_robot`, and `invalid_joints` naming `joints` or `joints[i]` (wrong length,
/// out of limits).
pub fn fk(req: &wire::FkRequest) -> Result<wire::FkResponse, Error> {
    let robot = robot(&req.robot, "robot")?;
    robot.check_joints(&req.joints).map_err(|e| {
        let field = match &e {
            JointsError::WrongLength { .. } => "joints".to_owned(),
            JointsError::NotFinite { index } | JointsError::OutOfLimits { index, .. } => {
                format!("joints[{index}]")
            }
        };
        Error::field(ProblemCode::InvalidJoints, field, e.to_string())
    })?;
    let frames = robot.fk(&req.joints);
    let frames: Vec<wire::Frame> = (0..frames.len())
        .map(|k| {
            let iso = frames.isometry(k);
            let q = iso.rotation;
            let o = frames.origin(k);
            wire::Frame {
                origin: [o.x, o.y, o.z],
                rotation: [q.w, q.i, q.j, q.k],
            }
        })
        .collect();
    let e = robot.end_effector(&req.joints);
    Ok(wire::FkResponse {
        position: [e.x, e.y, e.z],
        frames,
    })
}

/// Numerical IK seeds tried when the request gives none.
const IK_SEEDS: usize = 8;

/// Inverse kinematics on the wire: analytic for the paper's arm family, damped least
/// squares otherwise. An unreachable point is an empty list.
///
/// # Errors
/// `invalid_robot`; `invalid_position` (beyond the accepted magnitude); `invalid_params`
/// (`phi_grid` out of `1..=360`); `invalid_request` (`phi`/`elbow`/`shoulder` for an arm
/// without the analytic solver); `invalid_joints` for a `seed` of the wrong length or out
/// of limits.
pub fn ik(req: &wire::IkRequest) -> Result<wire::IkResponse, Error> {
    use core::robot::ik::{Branch, DlsParams, PiArm, solve_position};
    let robot = robot(&req.robot, "robot")?;
    for (i, v) in req.position.iter().enumerate() {
        if !v.is_finite() || v.abs() > core::scene::MAX_COORDINATE {
            return Err(Error::field(
                ProblemCode::InvalidPosition,
                format!("position[{i}]"),
                format!(
                    "position[{i}] = {v} is beyond the accepted magnitude {}",
                    core::scene::MAX_COORDINATE
                ),
            ));
        }
    }
    let point = core::math::Point3::from(req.position);
    let mut solutions = Vec::new();
    if let Some(arm) = PiArm::from_robot(&robot) {
        let grid = req.phi_grid.unwrap_or(core::defaults::PHI_GRID);
        if grid == 0 || grid > core::roadmap::MAX_PHI_GRID {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "phi_grid",
                format!("phi_grid must be in 1..={}", core::roadmap::MAX_PHI_GRID),
            ));
        }
        if let Some(phi) = req.phi
            && !phi.is_finite()
        {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "phi",
                "phi is not finite",
            ));
        }
        let phis: Vec<f64> = match req.phi {
            Some(phi) => vec![phi],
            None => (0..grid)
                .map(|k| -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / grid as f64)
                .collect(),
        };
        let j5 = &robot.joints()[4];
        let q5 = 0.0f64.clamp(j5.min, j5.max);
        for phi in phis {
            for b in Branch::ALL {
                if req.elbow.is_some_and(|e| core_elbow(e) != b.elbow)
                    || req.shoulder.is_some_and(|s| core_shoulder(s) != b.shoulder)
                {
                    continue;
                }
                if let Ok(q) = arm.solve(point, phi, b, q5, None) {
                    solutions.push(wire::IkSolution {
                        joints: q.to_vec(),
                        phi: Some(phi),
                        elbow: Some(wire_elbow(b.elbow)),
                        shoulder: Some(wire_shoulder(b.shoulder)),
                    });
                }
            }
        }
        return Ok(wire::IkResponse { solutions });
    }
    for (field, given) in [
        ("phi", req.phi.is_some()),
        ("elbow", req.elbow.is_some()),
        ("shoulder", req.shoulder.is_some()),
    ] {
        if given {
            return Err(Error::field(
                ProblemCode::InvalidRequest,
                field,
                "phi, elbow and shoulder apply only to arms of the paper's family (analytic IK)",
            ));
        }
    }
    let seeds: Vec<Vec<f64>> = match &req.seed {
        Some(seed) => {
            robot.check_joints(seed).map_err(|e| {
                let field = match &e {
                    JointsError::WrongLength { .. } => "seed".to_owned(),
                    JointsError::NotFinite { index } | JointsError::OutOfLimits { index, .. } => {
                        format!("seed[{index}]")
                    }
                }
                .to_string();
                Error::field(ProblemCode::InvalidJoints, field, e.to_string())
            })?;
            vec![seed.clone()]
        }
        // Deterministic seeds spread over the limits: fractions 1/2, 1/4, 3/4, ... of
        // each joint's range, staggered per joint.
        None => (0..IK_SEEDS)
            .map(|s| {
                robot
                    .joints()
                    .iter()
                    .enumerate()
                    .map(|(j, jt)| {
                        let f = ((s * 5 + j * 3) % 8) as f64 / 8.0 + 1.0 / 16.0;
                        jt.min + (jt.max - jt.min) * if s == 0 { 0.5 } else { f }
                    })
                    .collect()
            })
            .collect(),
    };
    for seed in seeds {
        if let Ok(q) = solve_position(&robot, point, &seed, &DlsParams::default()) {
            let q = q.to_vec();
            let duplicate = solutions
                .iter()
                .any(|s: &wire::IkSolution| core::robot::max_joint_step(&s.joints, &q) < 1e-6);
            if !duplicate {
                solutions.push(wire::IkSolution {
                    joints: q,
                    phi: None,
                    elbow: None,
                    shoulder: None,
                });
            }
        }
    }
    Ok(wire::IkResponse { solutions })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_join_under_their_prefix() {
        assert_eq!(join("", "robot"), "robot");
        assert_eq!(join("scene", "robot"), "scene.robot");
        assert_eq!(join("queries", "[2]"), "queries[2]");
    }

    #[test]
    fn the_estimate_is_six_bytes_per_node_pair() {
        let p = core::roadmap::RoadmapParams::default();
        assert_eq!(estimated_table_bytes(&p), 6 * 4000 * 4000);
    }
}
