//! An independent dense path checker for tests: samples every segment of a path at a
//! fixed joint resolution and tests each capsule against each obstacle with parry3d's own
//! intersection test. It shares no code with the core's collision module (only the robot's
//! FK), so a bug in the certified check or in the analytic distances cannot hide itself.

use armplan_core::math::{Isometry3, Point3, Real, Vector3};
use armplan_core::robot::Robot;
use armplan_core::scene::Obstacle;
use parry3d::query;
use parry3d::shape::{Ball, Capsule, Cuboid, Shape};

pub struct DenseChecker {
    robot: Robot,
    margin: Real,
    shapes: Vec<(Isometry3, Box<dyn Shape>)>,
}

impl DenseChecker {
    /// Supports the obstacle types the planner tests use (box, sphere).
    pub fn new(robot: &Robot, obstacles: &[Obstacle], margin: Real) -> Self {
        let shapes = obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Box {
                    center,
                    size,
                    rotation: r,
                } => {
                    let rot = armplan_core::math::UnitQuaternion::from_quaternion(
                        nalgebra::Quaternion::new(r[0], r[1], r[2], r[3]),
                    );
                    let pose = Isometry3::from_parts(Vector3::from(*center).into(), rot);
                    let s: Box<dyn Shape> = Box::new(Cuboid::new(Vector3::from(*size) * 0.5));
                    (pose, s)
                }
                Obstacle::Sphere { center, radius } => {
                    let pose = Isometry3::translation(center[0], center[1], center[2]);
                    let s: Box<dyn Shape> = Box::new(Ball::new(*radius));
                    (pose, s)
                }
                other => panic!("the dense checker does not support {other:?}"),
            })
            .collect();
        Self {
            robot: robot.clone(),
            margin,
            shapes,
        }
    }

    pub fn config_valid(&self, q: &[Real]) -> bool {
        let f = self.robot.fk(q);
        for i in 0..self.robot.dof() {
            let (a, b): (Point3, Point3) = (f.origin(i), f.origin(i + 1));
            let cap = Capsule::new(a, b, self.robot.link_radius(i) + self.margin);
            for (pose, shape) in &self.shapes {
                if query::intersection_test(&Isometry3::identity(), &cap, pose, shape.as_ref())
                    .unwrap()
                {
                    return false;
                }
            }
        }
        true
    }

    /// Every segment sampled so that no joint moves more than `resolution` between samples.
    pub fn path_valid(&self, waypoints: &[Vec<Real>], resolution: Real) -> bool {
        waypoints.windows(2).all(|w| {
            let (a, b) = (&w[0], &w[1]);
            let step = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, Real::max);
            let n = (step / resolution).ceil().max(1.0) as usize;
            (0..=n).all(|k| {
                let s = k as Real / n as Real;
                let q: Vec<Real> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
                self.config_valid(&q)
            })
        })
    }
}
