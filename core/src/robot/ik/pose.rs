//! Pose inverse kinematics: a joint vector whose end effector (the last DH frame, or the
//! URDF tip link) takes a target position and orientation within a tolerance. Damped least
//! squares on the 6 x dof geometric Jacobian, restarted from several seeds.

use super::IkError;
use crate::math::{MAX_DOF, Matrix3, Point3, Real, UnitQuaternion, Vector3};
use crate::robot::{Joints, Robot};
use nalgebra::{Matrix6, Rotation3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How close a pose must be: the position within `position` (robot units), the
/// orientation within `angle` (radians of the rotation between the two orientations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseTolerance {
    /// Largest distance between the tip's origin and the target position.
    pub position: Real,
    /// Largest rotation angle between the tip's orientation and the target's.
    pub angle: Real,
}

impl Default for PoseTolerance {
    /// 1 mm (for a robot in metres) and 0.01 rad, MoveIt's usual goal tolerances.
    fn default() -> Self {
        Self {
            position: crate::defaults::POSE_TOLERANCE_POSITION,
            angle: crate::defaults::POSE_TOLERANCE_ANGLE,
        }
    }
}

/// A target pose of the end effector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseTarget {
    /// Target origin of the end-effector frame.
    pub position: Point3,
    /// Target orientation of the end-effector frame.
    pub orientation: UnitQuaternion,
    /// Acceptance tolerance.
    pub tolerance: PoseTolerance,
}

/// Why a pose target is malformed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// A position coordinate or quaternion component is NaN or infinite.
    #[error("{0} is not finite")]
    NotFinite(&'static str),
    /// A position coordinate beyond [`crate::geometry::MAX_COORDINATE`].
    #[error("position[{index}] = {} is beyond the accepted magnitude {}", crate::math::Short(*value), crate::math::Short(crate::geometry::MAX_COORDINATE))]
    TooLarge {
        /// The coordinate's index.
        index: usize,
        /// Its value.
        value: Real,
    },
    /// The quaternion is not of unit norm (within 1e-3).
    #[error(
        "orientation must be a unit quaternion [w, x, y, z] (norm {}, expected 1 within 1e-3)",
        crate::math::Short(*norm)
    )]
    NotUnit {
        /// Its norm.
        norm: Real,
    },
    /// A tolerance is not in its range (position `> 0`, angle in `(0, pi]`).
    #[error("tolerance.{which} = {} is out of range ({range})", crate::math::Short(*value))]
    Tolerance {
        /// `"position"` or `"angle"`.
        which: &'static str,
        /// The value.
        value: Real,
        /// The accepted range, in words.
        range: &'static str,
    },
}

impl PoseTarget {
    /// A target from a position, a quaternion `[w, x, y, z]` (unit norm within 1e-3; it is
    /// normalised) and a tolerance.
    ///
    /// # Errors
    /// [`PoseError`] for a non-finite or too large value, a quaternion that is not of unit norm, or a
    /// tolerance out of range.
    pub fn new(
        position: [Real; 3],
        orientation: [Real; 4],
        tolerance: PoseTolerance,
    ) -> Result<Self, PoseError> {
        if position.iter().any(|v| !v.is_finite()) {
            return Err(PoseError::NotFinite("position"));
        }
        let max = crate::geometry::MAX_COORDINATE;
        if let Some(index) = position.iter().position(|v| v.abs() > max) {
            let value = position[index];
            return Err(PoseError::TooLarge { index, value });
        }
        if orientation.iter().any(|v| !v.is_finite()) {
            return Err(PoseError::NotFinite("orientation"));
        }
        let [w, x, y, z] = orientation;
        let q = nalgebra::Quaternion::new(w, x, y, z);
        let norm = q.norm();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(PoseError::NotUnit { norm });
        }
        if !(tolerance.position > 0.0 && tolerance.position.is_finite()) {
            return Err(PoseError::Tolerance {
                which: "position",
                value: tolerance.position,
                range: "> 0",
            });
        }
        if !(tolerance.angle > 0.0 && tolerance.angle <= std::f64::consts::PI) {
            return Err(PoseError::Tolerance {
                which: "angle",
                value: tolerance.angle,
                range: "(0, pi]",
            });
        }
        Ok(Self {
            position: Point3::from(position),
            orientation: UnitQuaternion::new_normalize(q),
            tolerance,
        })
    }

    /// The position and angle errors of an end-effector pose against this target.
    pub fn errors(&self, position: &Point3, rotation: &Matrix3) -> (Real, Real) {
        let r = Rotation3::from_matrix_unchecked(*rotation);
        let q = UnitQuaternion::from_rotation_matrix(&r);
        // 2 atan2(|v|, |w|) of the relative rotation: exact near zero, where acos is not.
        let d = self.orientation.inverse() * q;
        let angle = 2.0 * d.imag().norm().atan2(d.w.abs());
        ((self.position - position).norm(), angle)
    }

    /// Whether configuration `q` of `robot` reaches this target within its tolerance.
    ///
    /// # Complexity
    /// One FK.
    pub fn reached_by(&self, robot: &Robot, q: &[Real]) -> bool {
        let f = robot.fk(q);
        let (dp, da) = self.errors(&f.end_effector(), f.tip_rotation());
        dp <= self.tolerance.position && da <= self.tolerance.angle
    }
}

/// Iterations of one pose solve.
const MAX_ITERATIONS: usize = 150;
/// Largest joint step per iteration (radians).
const MAX_STEP: Real = 0.4;

/// The 6-vector error (position; orientation as a rotation vector scaled by `w`) of a pose.
fn error(target: &PoseTarget, p: &Point3, r: &Matrix3, w: Real) -> Vector6<Real> {
    let dp = target.position - p;
    let current = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let dr = rotation_vector(&(target.orientation * current.inverse())) * w;
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// The rotation vector (axis times angle in `[0, pi]`) of `q`, exact near the identity
/// (where the matrix logarithm through `acos` of the trace loses half the digits).
fn rotation_vector(q: &UnitQuaternion) -> Vector3 {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Damped least squares towards `target` from `seed` (clamped into the limits): each step
/// is the damped minimum-norm correction of the 6-D error (position, and orientation as a
/// rotation vector weighted by the arm's length scale so that both are in robot units),
/// with the Levenberg-Marquardt damping adapted as in [`super::solve_position`]. The
/// solve runs to convergence (or a stall); the result is accepted when it is within the
/// target's tolerance, so an arm with fewer than six joints reaches a pose its joints can
/// take within tolerance.
///
/// # Errors
/// [`IkError::NotConverged`] with the final position residual when the tolerance is not
/// met (target out of reach, or a local minimum at the limits: restart from another seed,
/// [`solve_pose_restarts`]).
///
/// # Complexity
/// `O(iterations x (FK + dof))`, at most 150 iterations of up to 12 trial FKs each.
pub fn solve_pose(robot: &Robot, target: &PoseTarget, seed: &[Real]) -> Result<Joints, IkError> {
    let n = robot.dof();
    let mut q = Joints::from_slice(seed);
    robot.clamp(&mut q);
    let scale = robot.scale().max(1e-9);
    let w = scale;
    let mut lambda2 = 1e-3 * scale * scale;
    let mut frames = robot.fk(&q);
    let mut err = error(target, &frames.end_effector(), frames.tip_rotation(), w);
    let mut err_norm = err.norm();
    let mut jac = [Vector6::<Real>::zeros(); MAX_DOF];
    let converged = 1e-12 * scale;
    for _ in 0..MAX_ITERATIONS {
        if err_norm <= converged {
            break;
        }
        let p = frames.end_effector();
        for (j, col) in jac.iter_mut().enumerate().take(n) {
            let (o, z) = robot.joint_axis(&frames, j);
            let (lin, ang) = if robot.is_prismatic(j) {
                (z, Vector3::zeros())
            } else {
                (z.cross(&(p - o)), z * w)
            };
            *col = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
        }
        let jjt = jac[..n]
            .iter()
            .fold(Matrix6::zeros(), |acc, c| acc + c * c.transpose());
        let mut accepted = false;
        for _ in 0..12 {
            let a = jjt + Matrix6::identity() * lambda2;
            let Some(y) = a.cholesky().map(|c| c.solve(&err)) else {
                lambda2 *= 10.0;
                continue;
            };
            let mut trial = q;
            let mut step: Real = 0.0;
            let mut dq = [0.0; MAX_DOF];
            for j in 0..n {
                dq[j] = jac[j].dot(&y);
                step = step.max(dq[j].abs());
            }
            let shrink = if step > MAX_STEP {
                MAX_STEP / step
            } else {
                1.0
            };
            for j in 0..n {
                trial[j] += dq[j] * shrink;
            }
            robot.clamp(&mut trial);
            let f = robot.fk(&trial);
            let e = error(target, &f.end_effector(), f.tip_rotation(), w);
            let en = e.norm();
            if en < err_norm {
                q = trial;
                frames = f;
                err = e;
                err_norm = en;
                lambda2 = (lambda2 * 0.1).max(1e-16 * scale * scale);
                accepted = true;
                break;
            }
            lambda2 *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    let (dp, da) = target.errors(&frames.end_effector(), frames.tip_rotation());
    if dp <= target.tolerance.position && da <= target.tolerance.angle {
        Ok(q)
    } else {
        Err(IkError::NotConverged { residual: dp })
    }
}

/// Solutions of `target`: one [`solve_pose`] from each of `seeds`, then from random
/// restarts (uniform within the limits, from a fixed seed, so answers are deterministic)
/// until `want` solutions accepted by `keep` were found or `restarts` random seeds were
/// tried. Solutions closer than 1e-6 rad (largest joint difference) to one already found
/// are dropped.
///
/// # Errors
/// The last solve's [`IkError`] when nothing was found ([`IkError::Unreachable`] when
/// nothing was tried); solutions `keep` rejects do not count as found but are no error.
///
/// # Complexity
/// `O((seeds + restarts) x solve_pose)`.
pub fn solve_pose_restarts(
    robot: &Robot,
    target: &PoseTarget,
    seeds: impl IntoIterator<Item = Joints>,
    restarts: usize,
    want: usize,
    mut keep: impl FnMut(&Joints) -> bool,
    out: &mut Vec<Joints>,
) -> Result<(), IkError> {
    let mut last = IkError::Unreachable;
    let mut any = false;
    let mut rng = ChaCha8Rng::seed_from_u64(crate::defaults::POSE_RESTART_SEED);
    let random = std::iter::repeat_with(|| {
        let q: Vec<Real> = robot
            .limits()
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        Joints::from_slice(&q)
    })
    .take(restarts);
    for seed in seeds.into_iter().chain(random) {
        if out.len() >= want {
            break;
        }
        match solve_pose(robot, target, &seed) {
            Ok(q) => {
                any = true;
                let fresh = out
                    .iter()
                    .all(|o| crate::robot::max_joint_step(o, &q) >= 1e-6);
                if fresh && keep(&q) {
                    out.push(q);
                }
            }
            Err(e) => last = e,
        }
    }
    if any { Ok(()) } else { Err(last) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target_of(robot: &Robot, q: &[Real]) -> PoseTarget {
        let f = robot.fk(q);
        let r = Rotation3::from_matrix_unchecked(*f.tip_rotation());
        let o = UnitQuaternion::from_rotation_matrix(&r);
        let e = f.end_effector();
        PoseTarget::new(
            [e.x, e.y, e.z],
            [o.w, o.i, o.j, o.k],
            PoseTolerance::default(),
        )
        .unwrap()
    }

    #[test]
    fn panda_reaches_poses_of_random_configurations() {
        let panda = Robot::preset("panda").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut solved = 0;
        for _ in 0..40 {
            let q: Vec<Real> = panda
                .limits()
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                .collect();
            let t = target_of(&panda, &q);
            let mut out = Vec::new();
            let seeds = [panda.mid_limits()];
            if solve_pose_restarts(&panda, &t, seeds, 16, 1, |_| true, &mut out).is_ok()
                && !out.is_empty()
            {
                assert!(t.reached_by(&panda, &out[0]));
                assert!(panda.within_limits(&out[0]));
                solved += 1;
            }
        }
        // Every pose of a configuration within the limits is reachable; restarts find it.
        assert!(solved >= 38, "{solved} of 40");
    }

    #[test]
    fn a_near_seed_converges_to_the_pose_exactly() {
        let ur5 = Robot::preset("ur5").unwrap();
        let q = [0.3, -1.2, 1.4, -1.5, -1.4, 0.2];
        let t = target_of(&ur5, &q);
        let seed = [0.4, -1.1, 1.3, -1.4, -1.5, 0.3];
        let s = solve_pose(&ur5, &t, &seed).unwrap();
        let f = ur5.fk(&s);
        let (dp, da) = t.errors(&f.end_effector(), f.tip_rotation());
        assert!(dp < 1e-9 && da < 1e-9, "{dp} {da}");
    }

    #[test]
    fn an_orientation_a_five_joint_arm_cannot_take_is_not_converged() {
        let arm = Robot::pi_5dof();
        let q = [0.5, 1.0, -0.5, -1.0, 0.3];
        let mut t = target_of(&arm, &q);
        // Its own pose is reachable...
        assert!(solve_pose(&arm, &t, &[0.4, 1.1, -0.4, -1.1, 0.2]).is_ok());
        // ...a roll about a horizontal axis the 5-DOF wrist cannot make is not.
        t.orientation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1.0) * t.orientation;
        let mut out = Vec::new();
        let r = solve_pose_restarts(&arm, &t, [], 32, 1, |_| true, &mut out);
        assert!(out.is_empty() && matches!(r, Err(IkError::NotConverged { .. })));
    }

    #[test]
    fn malformed_targets_are_refused() {
        let tol = PoseTolerance::default();
        let id = [1.0, 0.0, 0.0, 0.0];
        assert!(matches!(
            PoseTarget::new([0.0, Real::NAN, 0.0], id, tol),
            Err(PoseError::NotFinite("position"))
        ));
        assert!(matches!(
            PoseTarget::new([0.0; 3], [0.0; 4], tol),
            Err(PoseError::NotUnit { .. })
        ));
        let bad = PoseTolerance {
            position: 0.0,
            ..tol
        };
        assert!(matches!(
            PoseTarget::new([0.0; 3], id, bad),
            Err(PoseError::Tolerance {
                which: "position",
                ..
            })
        ));
        let bad = PoseTolerance { angle: 4.0, ..tol };
        assert!(PoseTarget::new([0.0; 3], id, bad).is_err());
    }
}
