//! Collision: is a configuration valid, how far is the arm from the obstacles, and is a
//! motion valid, certified. The only module that names parry3d types.
//!
//! The arm is the robot's chain of capsules (see [`crate::robot`]); obstacles are
//! [`Obstacle`]s of [`crate::geometry`], converted once into parry3d shapes (or analytic balls and
//! half-spaces). A configuration is *valid* when every capsule, inflated by the safety
//! `margin`, stays clear of every obstacle. Self-collision is not modelled (as in the
//! paper); joint limits are the caller's concern ([`crate::robot::Robot::check_joints`]).
//!
//! # Broad phase
//! Every segment is first tested against each obstacle's world AABB; only overlapping
//! pairs reach the exact query. Clearance queries take a `cap`: obstacles whose AABB lower
//! bound already exceeds it are skipped, so a configuration far from everything costs one
//! FK plus a few AABB tests.

mod body;
pub mod motion;

pub use motion::MotionStats;

use crate::geometry::{Obstacle, ObstacleError};
use crate::math::{MAX_DOF, Point3, Real};
use crate::robot::Robot;
use crate::robot::fk::Origins;
use body::{Body, segment_aabb};

/// Version of the collision model: what [`CollisionChecker`] answers for a configuration
/// or motion (the arm's capsules, the obstacle bodies, the distance and certification
/// rules). Bump it with any change that can turn an answer; stored roadmaps record it
/// ([`crate::roadmap::storage`]) and one written under another version is not trusted.
pub const MODEL_VERSION: u32 = 1;

/// Why a collision world could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// An obstacle failed validation.
    #[error("obstacles[{index}]: {source}")]
    Obstacle {
        /// Index in the obstacle list.
        index: usize,
        /// What is wrong with it.
        source: ObstacleError,
    },
    /// parry3d rejected a mesh or hull.
    #[error("obstacles[{index}]: {reason}")]
    Shape {
        /// Index in the obstacle list.
        index: usize,
        /// Why.
        reason: String,
    },
    /// parry3d has no query for this shape against the arm's segments or capsules
    /// (`Unsupported`): rejected up front rather than taken as colliding at query time.
    #[error("obstacles[{index}]: parry3d cannot query this shape against the arm ({shape})")]
    Unsupported {
        /// Index in the obstacle list.
        index: usize,
        /// The shape kind.
        shape: &'static str,
    },
    /// The margin is negative or not finite.
    #[error("margin must be a finite number >= 0, got {}", crate::math::Short(*.0))]
    Margin(Real),
}

/// The state and motion validity checker of one robot in one obstacle world.
///
/// Immutable and `Send + Sync`: the roadmap builder's threads and the query planner share
/// one. Methods take joint vectors of the robot's `dof` (not re-validated).
#[derive(Clone)]
pub struct CollisionChecker {
    robot: Robot,
    bodies: Vec<Body>,
    margin: Real,
    /// Segment radius plus margin, per segment.
    inflated: [Real; MAX_DOF],
}

impl std::fmt::Debug for CollisionChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionChecker")
            .field("dof", &self.robot.dof())
            .field("obstacles", &self.bodies.len())
            .field("margin", &self.margin)
            .finish()
    }
}

impl CollisionChecker {
    /// Validates the obstacles and builds the collision world.
    ///
    /// # Errors
    /// [`CollisionError`] naming the obstacle at fault, or a bad margin.
    ///
    /// ```
    /// use armplan_core::{collision::CollisionChecker, robot::Robot, scene::Obstacle};
    /// // Solid floor below z = -2; the arm's base column starts at z = 0, radius 1.
    /// let floor = Obstacle::HalfSpace { normal: [0.0, 0.0, 1.0], offset: -2.0 };
    /// let c = CollisionChecker::new(Robot::pi_5dof(), &[floor], 0.0).unwrap();
    /// let up = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
    /// assert!(c.is_valid(&up));
    /// assert!((c.clearance(&up) - 1.0).abs() < 1e-9);
    /// assert!(!c.is_valid(&[0.0, 0.2, -2.0, -1.0, 0.0])); // reaching down through the floor
    /// ```
    pub fn new(robot: Robot, obstacles: &[Obstacle], margin: Real) -> Result<Self, CollisionError> {
        let canonical = obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                o.validate()
                    .map_err(|source| CollisionError::Obstacle { index, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_canonical(robot, &canonical, margin)
    }

    /// [`Self::new`] for obstacles already validated into canonical form
    /// ([`Obstacle::validate`]), as a [`crate::scene::Scene`] holds them: not validated
    /// again.
    ///
    /// # Errors
    /// [`CollisionError::Shape`] and [`CollisionError::Unsupported`] naming the obstacle,
    /// or a bad margin.
    pub(crate) fn from_canonical(
        robot: Robot,
        obstacles: &[Obstacle],
        margin: Real,
    ) -> Result<Self, CollisionError> {
        if !margin.is_finite() || margin < 0.0 {
            return Err(CollisionError::Margin(margin));
        }
        let mut bodies = Vec::with_capacity(obstacles.len());
        for (index, o) in obstacles.iter().enumerate() {
            let body = Body::from_obstacle(o).map_err(|e| match e {
                body::BodyError::Hull => CollisionError::Shape {
                    index,
                    reason: "the convex hull could not be computed".into(),
                },
                body::BodyError::Mesh(m) => CollisionError::Shape {
                    index,
                    reason: format!("invalid mesh: {m}"),
                },
                body::BodyError::Unsupported(shape) => CollisionError::Unsupported { index, shape },
            })?;
            bodies.push(body);
        }
        let mut inflated = [0.0; MAX_DOF];
        for (i, v) in inflated.iter_mut().enumerate().take(robot.dof()) {
            *v = robot.link_radius(i) + margin;
        }
        Ok(Self {
            robot,
            bodies,
            margin,
            inflated,
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The safety margin.
    pub fn margin(&self) -> Real {
        self.margin
    }

    /// Number of obstacles.
    pub fn obstacle_count(&self) -> usize {
        self.bodies.len()
    }

    /// Whether configuration `q` is collision-free (margin included).
    ///
    /// # Complexity
    /// One FK, then `dof x obstacles` AABB tests and an exact test per overlapping pair.
    pub fn is_valid(&self, q: &[Real]) -> bool {
        self.is_valid_origins(&self.robot.origins(q))
    }

    /// As [`Self::is_valid`] for precomputed frame origins.
    pub fn is_valid_origins(&self, frames: &Origins) -> bool {
        for i in 0..self.robot.dof() {
            let (a, b) = (frames.origin(i), frames.origin(i + 1));
            let r = self.inflated[i];
            let seg = segment_aabb(&a, &b, r);
            for body in &self.bodies {
                if body.aabb_distance(&seg) > 0.0 {
                    continue;
                }
                if body.within(&a, &b, r) {
                    return false;
                }
            }
        }
        true
    }

    /// The clearance of configuration `q`: the smallest distance from any capsule to any
    /// obstacle, minus the margin. Positive means valid; `<= 0` means in collision or
    /// within the margin. `Real::INFINITY` with no obstacles.
    pub fn clearance(&self, q: &[Real]) -> Real {
        let frames = self.robot.origins(q);
        let mut out = [0.0; MAX_DOF];
        self.segment_clearances(&frames, &[Real::INFINITY; MAX_DOF], &mut out)
    }

    /// Per-segment clearances for the frame origins `frames`, each capped at `cap[i]` (an obstacle that
    /// cannot come closer than `cap[i]` is not queried exactly), written to `out[i]`.
    /// Returns the minimum. Stops early (returning that non-positive value) at the first
    /// segment in collision.
    pub fn segment_clearances(&self, frames: &Origins, cap: &[Real], out: &mut [Real]) -> Real {
        let mut min = Real::INFINITY;
        for i in 0..self.robot.dof() {
            let c = self.segment_clearance(frames.origin(i), frames.origin(i + 1), i, cap[i]);
            out[i] = c;
            min = min.min(c);
            if c <= 0.0 {
                break;
            }
        }
        min
    }

    fn segment_clearance(&self, a: Point3, b: Point3, i: usize, cap: Real) -> Real {
        let r = self.inflated[i];
        let seg = segment_aabb(&a, &b, 0.0);
        let mut best = cap;
        for body in &self.bodies {
            if body.aabb_distance(&seg) - r >= best {
                continue;
            }
            let d = body.distance(&a, &b) - r;
            if d < best {
                best = d;
                if best <= 0.0 {
                    return best;
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::IDENTITY_ROTATION;

    fn boxed(center: [Real; 3], size: [Real; 3]) -> Obstacle {
        Obstacle::Box {
            center,
            size,
            rotation: IDENTITY_ROTATION,
        }
    }

    /// The straight-up arm (t2 = pi/2, others 0) is a vertical chain from z = 0 to
    /// z = L1 + L2 + L3 = 33.3 with the last link horizontal (phi = pi/2: r -= L4).
    #[test]
    fn clearance_matches_hand_computation_for_every_shape() {
        let robot = Robot::pi_5dof();
        let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
        // Arm: base column (0,0,0)-(0,0,10.3); upper arm to (0,0,20.6); forearm to
        // (0,0,33.3); last link: phi = pi/2, r -= L4 -> (-11.5, 0, 33.3).
        let f = robot.fk(&q);
        assert!((f.end_effector() - Point3::new(-11.5, 0.0, 33.3)).norm() < 1e-9);
        let cases: Vec<(Obstacle, Real)> = vec![
            (
                Obstacle::Sphere {
                    center: [10.0, 0.0, 5.0],
                    radius: 2.0,
                },
                10.0 - 2.0 - 1.0,
            ),
            (boxed([10.0, 0.0, 5.0], [2.0, 2.0, 2.0]), 9.0 - 1.0),
            (
                Obstacle::Cylinder {
                    center: [10.0, 0.0, 5.0],
                    radius: 2.0,
                    height: 4.0,
                    rotation: IDENTITY_ROTATION,
                },
                8.0 - 1.0,
            ),
            (
                Obstacle::Capsule {
                    a: [10.0, -5.0, 5.0],
                    b: [10.0, 5.0, 5.0],
                    radius: 1.5,
                },
                10.0 - 1.5 - 1.0,
            ),
            (
                Obstacle::Convex {
                    points: vec![
                        [9.0, -1.0, 4.0],
                        [11.0, -1.0, 4.0],
                        [9.0, 1.0, 4.0],
                        [9.0, -1.0, 6.0],
                    ],
                },
                9.0 - 1.0,
            ),
            (
                Obstacle::Mesh {
                    vertices: vec![[9.0, -5.0, -5.0], [9.0, 5.0, -5.0], [9.0, 0.0, 5.0]],
                    triangles: vec![[0, 1, 2]],
                },
                9.0 - 1.0,
            ),
            (
                Obstacle::HalfSpace {
                    normal: [0.0, 0.0, 1.0],
                    offset: -3.0,
                },
                3.0 - 1.0,
            ),
        ];
        for (o, expected) in cases {
            let c = CollisionChecker::new(robot.clone(), std::slice::from_ref(&o), 0.0).unwrap();
            let got = c.clearance(&q);
            assert!((got - expected).abs() < 1e-6, "{o:?}: {got} vs {expected}");
            assert!(c.is_valid(&q));
            // With a margin beyond the clearance it becomes invalid.
            let c = CollisionChecker::new(robot.clone(), std::slice::from_ref(&o), expected + 0.01)
                .unwrap();
            assert!(!c.is_valid(&q), "{o:?} with margin");
            assert!(c.clearance(&q) <= 0.0);
        }
    }

    #[test]
    fn rotated_box_is_rotated() {
        // A bar long in y at x = 5 clears the vertical arm; turned 90 degrees about z it
        // runs along x through the arm's column.
        let robot = Robot::pi_5dof();
        let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
        let plate = |rot: [Real; 4]| Obstacle::Box {
            center: [5.0, 0.0, 5.0],
            size: [0.2, 20.0, 0.2],
            rotation: rot,
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let free = CollisionChecker::new(robot.clone(), &[plate(IDENTITY_ROTATION)], 0.0).unwrap();
        assert!(free.is_valid(&q));
        let hit = CollisionChecker::new(robot, &[plate([s, 0.0, 0.0, s])], 0.0).unwrap();
        assert!(!hit.is_valid(&q));
    }

    #[test]
    fn bad_obstacles_and_margins_are_typed_errors() {
        let robot = Robot::pi_5dof();
        let e = CollisionChecker::new(
            robot.clone(),
            &[
                boxed([0.0; 3], [1.0, 1.0, 1.0]),
                boxed([0.0; 3], [1.0, -1.0, 1.0]),
            ],
            0.0,
        )
        .unwrap_err();
        assert!(matches!(e, CollisionError::Obstacle { index: 1, .. }));
        assert_eq!(
            CollisionChecker::new(robot, &[], -1.0).unwrap_err(),
            CollisionError::Margin(-1.0)
        );
    }
}
