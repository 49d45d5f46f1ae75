//! Timed trajectories of certified paths: the time-optimal parameterisation
//! ([`crate::trajectory`]) of a path, with its blended geometry certified collision-free
//! against the scene.
//!
//! The parameterisation replaces every corner of the path by a circular arc within
//! `max_deviation` of it, so the robot sweeps the arcs, not the certified straight
//! motions. [`time_path`] certifies what is swept:
//! - each straight piece by the certified motion check;
//! - each arc by balls: a point `m` of the arc with clearance `c` (obstacles, margin and
//!   self-collision pairs, [`CollisionChecker::clearance`]) certifies every configuration
//!   within joint distance `c / (2 R)` of it, `R` the largest `||(reach(j, s))_j||_2`
//!   over the robot's shapes (a joint change `dq` moves a point of shape `s` by at most
//!   `sum_j |dq_j| reach(j, s) <= ||dq||_2 R`; two shapes of a pair approach by at most
//!   twice that). An arc piece of length `2h` around `m` is certified when `c > 2 R h`;
//!   otherwise it is halved, down to [`MAX_ARC_DEPTH`] levels.
//!
//! When an arc cannot be certified, the path is timed again with a quarter of the
//! deviation, up to [`DEVIATION_RETRIES`] times, and then with none: the trajectory stops at
//! every corner and follows the path exactly, each straight piece certified as before.

use crate::collision::CollisionChecker;
use crate::math::Real;
use crate::trajectory::{Arc, PathSegment, Trajectory, TrajectoryError, TrajectoryOptions};

/// Halvings of an arc piece before the arc is given up as not certifiable (`2^-24` of the
/// arc: far below any clearance the check could use).
pub const MAX_ARC_DEPTH: u32 = 24;
/// Times the deviation is divided by 4 before the corners are stopped at.
pub const DEVIATION_RETRIES: usize = 3;

/// Why a path could not be timed.
#[derive(Debug, thiserror::Error)]
pub enum TimedError {
    /// The parameterisation rejected its input (field named by
    /// [`TrajectoryError::field`]).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// A straight piece of the path itself is not collision-free (certified check): the
    /// path given was not a certified path of this scene. `index` is the waypoint the
    /// piece starts at, when the piece is one of the path's own segments.
    #[error("the motion from waypoint {index} is not collision-free")]
    NotFree {
        /// The waypoint the failing piece starts at.
        index: usize,
    },
}

/// A trajectory whose swept geometry is certified, with what certified it.
#[derive(Clone, Debug)]
pub struct Timed {
    /// The trajectory.
    pub trajectory: Trajectory,
    /// The blend deviation it was made with (the requested one, or a smaller one when an
    /// arc of that one could not be certified; 0: stops at every corner).
    pub max_deviation: Real,
    /// Clearance evaluations spent on arcs.
    pub arc_checks: u32,
    /// Certified motion checks spent on straight pieces.
    pub motion_checks: u32,
}

/// Times `waypoints` (within the robot's limits, each consecutive motion expected to be
/// certified for `checker`'s scene) under per-joint `velocity` and `acceleration` limits,
/// and certifies the swept geometry: straight pieces by the certified motion check, arcs
/// by clearance balls, a smaller deviation (then none) where an arc fails
/// (docs/design.md, "Trajectories").
///
/// # Errors
/// [`TimedError::Trajectory`] for bad limits, `dt`, deviation or waypoints;
/// [`TimedError::NotFree`] when a straight piece of the path collides.
///
/// # Complexity
/// One parameterisation per deviation tried (at most `DEVIATION_RETRIES + 2`), one
/// certified motion check per straight piece and `O(arc length / clearance)` clearance
/// evaluations per arc.
pub fn time_path(
    checker: &CollisionChecker,
    waypoints: &[Vec<Real>],
    velocity: &[Real],
    acceleration: &[Real],
    options: &TrajectoryOptions,
) -> Result<Timed, TimedError> {
    let reach = largest_reach(checker);
    let mut deviation = options.max_deviation;
    let (mut arc_checks, mut motion_checks) = (0u32, 0u32);
    for attempt in 0..=DEVIATION_RETRIES + 1 {
        if attempt == DEVIATION_RETRIES + 1 {
            deviation = 0.0;
        }
        let opts = TrajectoryOptions {
            max_deviation: deviation,
            ..*options
        };
        let trajectory = Trajectory::new(waypoints, velocity, acceleration, &opts)?;
        let mut certified = true;
        for segment in trajectory.path_segments() {
            match &segment {
                PathSegment::Line(line) => {
                    motion_checks += 1;
                    if !checker.check_motion(&line.start, &line.end) {
                        if deviation == 0.0 {
                            return Err(TimedError::NotFree {
                                index: waypoint_of(waypoints, &line.start),
                            });
                        }
                        certified = false;
                        break;
                    }
                }
                PathSegment::Arc(arc) => {
                    if !certify_arc(checker, arc, reach, &mut arc_checks) {
                        certified = false;
                        break;
                    }
                }
            }
        }
        if certified {
            return Ok(Timed {
                trajectory,
                max_deviation: deviation,
                arc_checks,
                motion_checks,
            });
        }
        deviation /= 4.0;
    }
    unreachable!("the last attempt has no arcs and returns or fails above")
}

/// The waypoint nearest to `q` (where a failing straight piece starts).
fn waypoint_of(waypoints: &[Vec<Real>], q: &[Real]) -> usize {
    waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| (crate::robot::joint_distance(w, q), i))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(0, |(_, i)| i)
}

/// `R`: the largest Euclidean norm over shapes of the per-joint reaches.
fn largest_reach(checker: &CollisionChecker) -> Real {
    let robot = checker.robot();
    (0..robot.body().shapes().len())
        .map(|s| {
            (0..robot.dof())
                .map(|j| robot.reach(j, s).powi(2))
                .sum::<Real>()
                .sqrt()
        })
        .fold(0.0, Real::max)
}

/// Whether every configuration on `arc` is collision-free, by balls (module docs).
fn certify_arc(checker: &CollisionChecker, arc: &Arc, reach: Real, checks: &mut u32) -> bool {
    // Pieces [a, b] of the angle still to certify, and their depth.
    let mut stack = vec![(0.0, arc.angle, 0u32)];
    while let Some((a, b, depth)) = stack.pop() {
        let m = 0.5 * (a + b);
        // Every point of the piece is within arc length radius * (b - a) / 2 of its middle,
        // and the joint distance is at most the arc length.
        let h = arc.radius * 0.5 * (b - a);
        *checks += 1;
        let c = checker.clearance(&arc.point(m));
        if c <= 0.0 {
            return false;
        }
        if c > 2.0 * reach * h {
            continue;
        }
        if depth >= MAX_ARC_DEPTH {
            return false;
        }
        stack.push((m, b, depth + 1));
        stack.push((a, m, depth + 1));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;
    use crate::scene::Obstacle;

    /// A corner next to an obstacle: the blend toward the obstacle is refused at the
    /// default deviation and certified at a smaller one (or a stop); far from everything
    /// the requested deviation is kept.
    #[test]
    fn arcs_are_certified_or_the_deviation_shrinks() {
        let arm = Robot::pi_5dof();
        let free = CollisionChecker::new(arm.clone(), &[], 0.0).unwrap();
        let wp = vec![
            vec![0.0, 1.2, -0.3, -1.0, 0.0],
            vec![1.5, 1.2, -0.3, -1.0, 0.0],
            vec![1.5, 1.2, 1.2, -1.0, 0.0],
        ];
        let opts = TrajectoryOptions {
            max_deviation: 0.5,
            ..TrajectoryOptions::default()
        };
        let t = time_path(&free, &wp, &[1.0; 5], &[2.0; 5], &opts).unwrap();
        assert_eq!(t.max_deviation, 0.5);
        assert!(t.arc_checks >= 1);
        // A small ball where the end effector is at the middle of that blend: the blend
        // at 0.5 rad collides, the straight path (checked below) does not.
        let arc = t
            .trajectory
            .path_segments()
            .into_iter()
            .find_map(|s| match s {
                PathSegment::Arc(a) => Some(a),
                PathSegment::Line(_) => None,
            })
            .expect("the corner is blended");
        let p = arm.end_effector(&arc.point(0.5 * arc.angle));
        let ball = Obstacle::Sphere {
            center: [p.x, p.y, p.z],
            radius: 0.3,
        };
        let near = CollisionChecker::new(arm, &[ball], 0.0).unwrap();
        for w in wp.windows(2) {
            assert!(near.check_motion(&w[0], &w[1]));
        }
        let t = time_path(&near, &wp, &[1.0; 5], &[2.0; 5], &opts).unwrap();
        assert!(t.max_deviation < 0.5, "{}", t.max_deviation);
        // Whatever it chose, dense sampling of the timed trajectory is free.
        let d = t.trajectory.duration();
        for k in 0..=2000 {
            let q = t.trajectory.position(d * k as Real / 2000.0);
            assert!(near.is_valid(&q), "t = {}", d * k as Real / 2000.0);
        }
    }

    /// A path whose own straight motion collides is refused, naming its waypoint.
    #[test]
    fn a_colliding_path_is_refused() {
        let arm = Robot::pi_5dof();
        let p = arm.end_effector(&[0.0, 1.2, -0.3, -1.0, 0.0]);
        let ball = Obstacle::Sphere {
            center: [-p.x, -p.y, p.z],
            radius: 2.0,
        };
        let c = CollisionChecker::new(arm, &[ball], 0.0).unwrap();
        let wp = vec![
            vec![0.0, 1.2, -0.3, -1.0, 0.0],
            vec![3.1, 1.2, -0.3, -1.0, 0.0],
        ];
        let err = time_path(&c, &wp, &[1.0; 5], &[2.0; 5], &TrajectoryOptions::default());
        assert!(
            matches!(err, Err(TimedError::NotFree { index: 0 })),
            "{err:?}"
        );
    }
}
