//! Trajectories on the wire: `options.trajectory` in, the timed trajectory out.

use armplan_api as wire;
use armplan_api::ProblemCode;
use armplan_core as core;
use core::math::Short;
use core::planner::{Timed, TimedError};
use core::robot::Robot;
use core::trajectory::{TrajectoryError, TrajectoryOptions};

use crate::error::Error;

/// A validated `options.trajectory` (its scalars; the per-joint limits are checked
/// against the robot by [`limits`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryAsk {
    /// Where the settings sit in the request (`options.trajectory`, `trajectory`): the
    /// prefix of every field a refusal names.
    pub at: &'static str,
    /// Sampling step and blend deviation.
    pub options: TrajectoryOptions,
    /// Per-joint overrides, as given.
    pub velocity: Option<Vec<f64>>,
    /// Per-joint overrides, as given.
    pub acceleration: Option<Vec<f64>>,
    /// Factor on every velocity limit, in `(0, 1]`.
    pub velocity_scale: f64,
    /// Factor on every acceleration limit, in `(0, 1]`.
    pub acceleration_scale: f64,
}

/// Where a plan request's trajectory settings sit.
pub const PLAN_FIELD: &str = "options.trajectory";

fn invalid_at(at: &str, field: &str, detail: String) -> Error {
    Error::field(ProblemCode::InvalidParams, format!("{at}.{field}"), detail)
}

/// Validates `options.trajectory`: `None` for absent or `false`.
///
/// # Errors
/// `invalid_params` naming the field: `dt` outside `[1e-4, 1]`, `max_deviation` negative
/// or not finite, a scale outside `(0, 1]`, any `limits.jerk` (jerk-limited profiles are
/// not supported yet).
pub fn ask(o: &Option<wire::TrajectoryOption>) -> Result<Option<TrajectoryAsk>, Error> {
    let settings = match o {
        None | Some(wire::TrajectoryOption::Flag(false)) => return Ok(None),
        Some(wire::TrajectoryOption::Flag(true)) => wire::TrajectorySettings::default(),
        Some(wire::TrajectoryOption::Settings(s)) => s.clone(),
    };
    settings_at(PLAN_FIELD, &settings).map(Some)
}

/// Validates trajectory `settings` found at `at` in the request (as [`ask`]).
///
/// # Errors
/// As [`ask`], fields under `at`.
pub fn settings_at(
    at: &'static str,
    settings: &wire::TrajectorySettings,
) -> Result<TrajectoryAsk, Error> {
    let invalid = |field: &str, detail: String| invalid_at(at, field, detail);
    let mut options = TrajectoryOptions::default();
    if let Some(dt) = settings.dt {
        let (low, high) = (core::trajectory::MIN_DT, core::trajectory::MAX_DT);
        if !(low..=high).contains(&dt) {
            return Err(invalid(
                "dt",
                format!("dt must be in [{low}, {high}] seconds, got {}", Short(dt)),
            ));
        }
        options.dt = dt;
    }
    if let Some(d) = settings.max_deviation {
        if !d.is_finite() || !(0.0..=std::f64::consts::PI).contains(&d) {
            return Err(invalid(
                "max_deviation",
                format!("max_deviation must be in [0, pi] radians, got {}", Short(d)),
            ));
        }
        options.max_deviation = d;
    }
    let scale = |field: &str, v: Option<f64>| match v {
        None => Ok(1.0),
        Some(v) if v > 0.0 && v <= 1.0 => Ok(v),
        Some(v) => Err(invalid(
            field,
            format!("{field} must be in (0, 1], got {}", Short(v)),
        )),
    };
    let limits = settings.limits.clone().unwrap_or_default();
    if limits.jerk.is_some() {
        return Err(invalid(
            "limits.jerk",
            "jerk-limited trajectories are not supported yet; leave out `jerk` for a \
             velocity- and acceleration-limited one"
                .to_owned(),
        ));
    }
    Ok(TrajectoryAsk {
        at,
        options,
        velocity: limits.velocity,
        acceleration: limits.acceleration,
        velocity_scale: scale("velocity_scale", settings.velocity_scale)?,
        acceleration_scale: scale("acceleration_scale", settings.acceleration_scale)?,
    })
}

/// The velocity and acceleration limits for `robot`: the request's, else the robot's
/// (URDF `<limit velocity>`), else [`core::defaults::VELOCITY_LIMIT`] and
/// [`core::defaults::ACCELERATION_LIMIT`]; scaled.
///
/// # Errors
/// `invalid_params` naming `options.trajectory.limits.velocity` (wrong length) or
/// `...velocity[i]` (not a finite number `> 0`), likewise for `acceleration`.
pub fn limits(ask: &TrajectoryAsk, robot: &Robot) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let invalid = |field: &str, detail: String| invalid_at(ask.at, field, detail);
    let dof = robot.dof();
    let urdf: Vec<Option<f64>> = match robot.urdf() {
        Some(u) => u.joints().iter().map(|j| j.velocity).collect(),
        None => vec![None; dof],
    };
    let pick = |name: &str,
                given: &Option<Vec<f64>>,
                own: &dyn Fn(usize) -> f64,
                scale: f64|
     -> Result<Vec<f64>, Error> {
        let values = match given {
            Some(v) if v.len() != dof => {
                return Err(invalid(
                    &format!("limits.{name}"),
                    format!("{name} has {} entries; the robot has {dof} joints", v.len()),
                ));
            }
            Some(v) => v.clone(),
            None => (0..dof).map(own).collect(),
        };
        for (i, &v) in values.iter().enumerate() {
            if !v.is_finite() || v <= 0.0 || v > core::trajectory::MAX_LIMIT {
                return Err(invalid(
                    &format!("limits.{name}[{i}]"),
                    format!(
                        "{name}[{i}] must be a number in (0, {}], got {}",
                        core::trajectory::MAX_LIMIT,
                        Short(v)
                    ),
                ));
            }
        }
        Ok(values.into_iter().map(|v| v * scale).collect())
    };
    let velocity = pick(
        "velocity",
        &ask.velocity,
        &|j| {
            urdf[j]
                .filter(|v| v.is_finite() && *v > 0.0)
                .unwrap_or(core::defaults::VELOCITY_LIMIT)
        },
        ask.velocity_scale,
    )?;
    let acceleration = pick(
        "acceleration",
        &ask.acceleration,
        &|_| core::defaults::ACCELERATION_LIMIT,
        ask.acceleration_scale,
    )?;
    Ok((velocity, acceleration))
}

/// The most points a trajectory answer may carry: about 50 MB of JSON for a 7-joint arm
/// (a point with full-precision numbers is about 0.5 KB).
pub const MAX_POINTS: f64 = 100_000.0;

/// Checks that the answer of `t` stays within [`MAX_POINTS`] points.
///
/// # Errors
/// `limit_exceeded` naming `dt` under the settings' place (`options.trajectory.dt`).
pub fn within_points(at: &str, t: &Timed) -> Result<(), Error> {
    let points = t.trajectory.duration() / t.trajectory.dt();
    if points > MAX_POINTS {
        return Err(Error::limit(
            format!("{at}.dt"),
            format!(
                "the trajectory lasts {} s: {} points at dt = {} s; this service answers at \
                 most {MAX_POINTS} points (use a larger dt)",
                Short(t.trajectory.duration()),
                Short(points),
                Short(t.trajectory.dt())
            ),
        ));
    }
    Ok(())
}

/// Refuses, before any integration, a trajectory of `waypoints` that cannot have at most
/// [`MAX_POINTS`] points: its duration is at least `max_j |q_last,j - q_first,j| / v_j`
/// (a joint cannot cover its net change faster than its limit). A bound, not the
/// duration: paths that come back on themselves are caught by [`within_points`] after
/// timing, within the integration's own step cap.
///
/// # Errors
/// `limit_exceeded` naming `dt` under the settings' place (`options.trajectory.dt`).
pub fn plausible(at: &str, waypoints: &[Vec<f64>], velocity: &[f64], dt: f64) -> Result<(), Error> {
    let (Some(first), Some(last)) = (waypoints.first(), waypoints.last()) else {
        return Ok(());
    };
    let lower = first
        .iter()
        .zip(last)
        .zip(velocity)
        .map(|((a, b), v)| (b - a).abs() / v)
        .fold(0.0, f64::max);
    if lower / dt > MAX_POINTS {
        return Err(Error::limit(
            format!("{at}.dt"),
            format!(
                "the trajectory lasts at least {} s: over {MAX_POINTS} points at dt = {} s \
                 (use a larger dt or higher limits)",
                Short(lower),
                Short(dt)
            ),
        ));
    }
    Ok(())
}

/// A timed trajectory on the wire.
pub fn timed(t: &Timed, robot: &Robot, limits: &(Vec<f64>, Vec<f64>)) -> wire::TimedTrajectory {
    let points = t
        .trajectory
        .samples()
        .into_iter()
        .map(|p| wire::TrajectoryPoint {
            positions: p.positions,
            velocities: p.velocities,
            accelerations: p.accelerations,
            time_from_start: p.time,
        })
        .collect();
    wire::TimedTrajectory {
        joint_names: robot.joint_names(),
        points,
        duration: t.trajectory.duration(),
        dt: t.trajectory.dt(),
        max_deviation: t.max_deviation,
        velocity_limits: limits.0.clone(),
        acceleration_limits: limits.1.clone(),
    }
}

/// The problem with timing a planned path.
///
/// For a planned path (settings at [`PLAN_FIELD`]) [`TimedError::NotFree`] is an internal
/// fault (the path was certified); for a given path it is `path_invalid` naming the
/// waypoint. The parameterisation's own refusals (too many samples for `dt`) name the
/// field under `at`.
pub fn error(at: &str, e: &TimedError) -> Error {
    let invalid = |field: &str, detail: String| invalid_at(at, field, detail);
    match e {
        TimedError::Trajectory(TrajectoryError::TooManySamples { .. }) => {
            invalid("dt", format!("{e}; use a larger dt"))
        }
        TimedError::Trajectory(t @ TrajectoryError::Integration { .. }) => Error::field(
            ProblemCode::InvalidParams,
            at,
            format!("{t}; try a larger dt, higher limits or a smaller max_deviation"),
        ),
        TimedError::Trajectory(t) => match t.field() {
            Some(f) if f.starts_with("velocity") || f.starts_with("acceleration") => {
                invalid(&format!("limits.{f}"), t.to_string())
            }
            Some(f) if f == "dt" || f == "max_deviation" => invalid(&f, t.to_string()),
            // A given path's waypoint the parameterisation refuses (checked against the
            // robot's limits before, so not expected): the client's, named.
            Some(f) if f.starts_with("waypoints") && at != PLAN_FIELD => {
                Error::field(ProblemCode::InvalidJoints, f, t.to_string())
            }
            _ => Error::internal(format!("timing a path failed: {t}")),
        },
        TimedError::NotFree { index } if at != PLAN_FIELD => Error::field(
            ProblemCode::PathInvalid,
            format!("waypoints[{index}]"),
            format!("{e} (certified check, link radii and margin included)"),
        ),
        TimedError::NotFree { .. } => {
            Error::internal(format!("a planned path failed its trajectory check: {e}"))
        }
    }
}
