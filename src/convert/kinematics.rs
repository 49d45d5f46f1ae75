//! Kinematics on the wire: `/v1/fk` and `/v1/ik` (through the core's one IK seam,
//! [`core::robot::ik::Solver`]).

use armplan_api as wire;
use armplan_api::ProblemCode;
use armplan_core as core;
use core::robot::ik::{
    Constraints, PoseError, PoseTarget, PoseTolerance, Solver, solve_pose_restarts,
};
use core::robot::{Joints, JointsError};

use super::plan::{core_elbow, core_shoulder};
use super::policy::position;
use super::scene::robot;
use crate::config::Limits;
use crate::error::Error;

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

/// Forward kinematics on the wire.
///
/// # Errors
/// `invalid_robot` (`limit_exceeded` past the URDF limits), and `invalid_joints` naming `joints` or `joints[i]` (wrong length,
/// out of limits).
pub fn fk(req: &wire::FkRequest, limits: &Limits) -> Result<wire::FkResponse, Error> {
    let robot = robot(&req.robot, "robot", limits)?;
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
    let links = match robot.urdf() {
        Some(chain) => chain
            .links()
            .iter()
            .zip(robot.link_poses(&req.joints))
            .map(|(l, p)| {
                let (t, q) = (p.translation.vector, p.rotation);
                wire::LinkPose {
                    name: l.name.clone(),
                    origin: [t.x, t.y, t.z],
                    rotation: [q.w, q.i, q.j, q.k],
                }
            })
            .collect(),
        None => Vec::new(),
    };
    Ok(wire::FkResponse {
        position: [e.x, e.y, e.z],
        frames,
        links,
    })
}

/// Numerical IK seeds tried when the request gives none.
const IK_SEEDS: usize = 8;

/// Inverse kinematics on the wire, through the core's [`Solver`]: analytic for the paper's
/// arm family (every approach angle of the grid, or the one given, times the admitted
/// branches), damped least squares otherwise (from the given seed or from
/// [`IK_SEEDS`] seeds spread over the limits, duplicates dropped). An unreachable point
/// is an empty list.
///
/// # Errors
/// `invalid_robot`; `invalid_position` (not finite, or beyond the accepted magnitude:
/// the same code and wording as a plan endpoint's); `invalid_params` (`phi_grid` out of
/// `1..=360`, `phi` not finite); `invalid_request` (`phi`/`elbow`/`shoulder` for an arm
/// without the analytic solver); `invalid_joints` for a `seed` of the wrong length or
/// out of limits.
pub fn ik(req: &wire::IkRequest, limits: &Limits) -> Result<wire::IkResponse, Error> {
    let robot = robot(&req.robot, "robot", limits)?;
    for (i, v) in req.position.iter().enumerate() {
        position(&format!("position[{i}]"), *v)?;
    }
    if let Some(orientation) = req.orientation {
        return pose_ik(&robot, req, orientation);
    }
    if req.tolerance.is_some() {
        return Err(Error::field(
            ProblemCode::InvalidRequest,
            "tolerance",
            "tolerance applies to a pose: give orientation too",
        ));
    }
    let point = core::math::Point3::from(req.position);
    let solver = Solver::new(&robot);
    let constraints = Constraints {
        phi: req.phi,
        elbow: req.elbow.map(core_elbow),
        shoulder: req.shoulder.map(core_shoulder),
    };
    let grid = req.phi_grid.unwrap_or(core::defaults::PHI_GRID);
    let seeds = if solver.keeps_branch() {
        // Analytic: the grid and the approach angle are its parameters; no seeds.
        if grid == 0 || grid > core::roadmap::MAX_PHI_GRID {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "phi_grid",
                format!("phi_grid must be in 1..={}", core::roadmap::MAX_PHI_GRID),
            ));
        }
        if req.phi.is_some_and(|phi| !phi.is_finite()) {
            return Err(Error::field(
                ProblemCode::InvalidParams,
                "phi",
                "phi is not finite",
            ));
        }
        Vec::new()
    } else {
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
        seeds(&robot, req.seed.as_deref())?
    };
    let mut found = Vec::new();
    // No solution is an empty list, not an error.
    let _ = solver.solutions(
        point,
        &constraints,
        grid,
        seeds.iter().map(|s| Joints::from_slice(s)),
        &mut found,
    );
    let mut solutions: Vec<wire::IkSolution> = Vec::with_capacity(found.len());
    for s in found {
        let q = s.q.to_vec();
        // Numerical solutions from different seeds may coincide.
        let duplicate = s.phi.is_none()
            && solutions
                .iter()
                .any(|w| core::robot::max_joint_step(&w.joints, &q) < 1e-6);
        if !duplicate {
            solutions.push(wire::IkSolution {
                joints: q,
                phi: s.phi,
                elbow: s.branch.map(|b| wire_elbow(b.elbow)),
                shoulder: s.branch.map(|b| wire_shoulder(b.shoulder)),
            });
        }
    }
    Ok(wire::IkResponse { solutions })
}

/// Distinct pose solutions `/v1/ik` collects before it stops restarting.
const POSE_IK_SOLUTIONS: usize = 8;

/// Pose IK on the wire: numerical for every arm, from the request's seed (or [`IK_SEEDS`]
/// spread seeds), then [`core::defaults::POSE_RESTARTS`] random restarts, until
/// [`POSE_IK_SOLUTIONS`] distinct solutions; no collision check (no scene).
///
/// # Errors
/// `invalid_request` for `phi`, `elbow`, `shoulder` or `phi_grid` with an orientation;
/// `invalid_position` for a bad orientation; `invalid_params` for a tolerance out of
/// range; `invalid_joints` for a bad seed.
fn pose_ik(
    robot: &core::robot::Robot,
    req: &wire::IkRequest,
    orientation: wire::Quaternion,
) -> Result<wire::IkResponse, Error> {
    for (field, given) in [
        ("phi", req.phi.is_some()),
        ("elbow", req.elbow.is_some()),
        ("shoulder", req.shoulder.is_some()),
        ("phi_grid", req.phi_grid.is_some()),
    ] {
        if given {
            return Err(Error::field(
                ProblemCode::InvalidRequest,
                field,
                format!("{field} does not apply to a pose (orientation given)"),
            ));
        }
    }
    let default = PoseTolerance::default();
    let tolerance = req.tolerance.clone().unwrap_or_default();
    let tolerance = PoseTolerance {
        position: tolerance.position.unwrap_or(default.position),
        angle: tolerance.angle.unwrap_or(default.angle),
    };
    let target = PoseTarget::new(req.position, orientation, tolerance).map_err(|e| {
        let (code, field) = match &e {
            PoseError::NotFinite(f) => (ProblemCode::InvalidPosition, (*f).to_owned()),
            PoseError::TooLarge { index, .. } => {
                (ProblemCode::InvalidPosition, format!("position[{index}]"))
            }
            PoseError::NotUnit { .. } => (ProblemCode::InvalidPosition, "orientation".to_owned()),
            PoseError::Tolerance { which, .. } => {
                (ProblemCode::InvalidParams, format!("tolerance.{which}"))
            }
        };
        Error::field(code, field, e.to_string())
    })?;
    let seeds = seeds(robot, req.seed.as_deref())?;
    let mut found = Vec::new();
    // No solution is an empty list, not an error.
    let _ = solve_pose_restarts(
        robot,
        &target,
        seeds.iter().map(|s| Joints::from_slice(s)),
        core::defaults::POSE_RESTARTS,
        POSE_IK_SOLUTIONS,
        |_| true,
        &mut found,
    );
    Ok(wire::IkResponse {
        solutions: found
            .into_iter()
            .map(|q| wire::IkSolution {
                joints: q.to_vec(),
                phi: None,
                elbow: None,
                shoulder: None,
            })
            .collect(),
    })
}

/// The numerical seeds: the request's (checked against the robot), else [`IK_SEEDS`]
/// deterministic seeds spread over the limits (fractions 1/2, 1/4, 3/4, ... of each
/// joint's range, staggered per joint).
fn seeds(robot: &core::robot::Robot, given: Option<&[f64]>) -> Result<Vec<Vec<f64>>, Error> {
    if let Some(seed) = given {
        robot.check_joints(seed).map_err(|e| {
            let field = match &e {
                JointsError::WrongLength { .. } => "seed".to_owned(),
                JointsError::NotFinite { index } | JointsError::OutOfLimits { index, .. } => {
                    format!("seed[{index}]")
                }
            };
            Error::field(ProblemCode::InvalidJoints, field, e.to_string())
        })?;
        return Ok(vec![seed.to_vec()]);
    }
    Ok((0..IK_SEEDS)
        .map(|s| {
            robot
                .limits()
                .iter()
                .enumerate()
                .map(|(j, &(min, max))| {
                    let f = ((s * 5 + j * 3) % 8) as f64 / 8.0 + 1.0 / 16.0;
                    min + (max - min) * if s == 0 { 0.5 } else { f }
                })
                .collect()
        })
        .collect())
}
