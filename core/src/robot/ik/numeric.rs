//! Damped-least-squares inverse kinematics for any chain (position only).

use super::IkError;
use crate::math::{MAX_DOF, Matrix3, Point3, Real, Vector3};
use crate::robot::{Joints, Robot, fk::Frames};

/// Parameters of [`solve_position`]. The defaults suit arms from centimetres to metres.
#[derive(Clone, Copy, Debug)]
pub struct DlsParams {
    /// Iteration budget.
    pub max_iterations: usize,
    /// Success when the end effector is this close to the target (robot units).
    pub tolerance: Real,
    /// Largest joint step per iteration (radians).
    pub max_step: Real,
    /// Initial damping, relative to the square of the arm's scale.
    pub initial_damping: Real,
}

impl Default for DlsParams {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-10,
            max_step: 0.4,
            initial_damping: 1e-3,
        }
    }
}

/// Finds a joint vector within limits whose end effector is at `target`, starting from
/// `seed` (clamped into the limits). Joints the target does not need stay near the seed:
/// each damped step is the minimum-norm correction.
///
/// An adaptive Levenberg-Marquardt damping `lambda` shrinks after every improving step and
/// grows after a rejected one, so far from the target the steps are cautious and near it the
/// convergence is quadratic (Gauss-Newton).
///
/// # Errors
/// [`IkError::NotConverged`] with the final residual when the budget runs out or the
/// damping saturates (target out of reach or blocked by limits).
///
/// # Complexity
/// `O(max_iterations * dof)` (each iteration: one FK, one 3x3 solve).
///
/// ```
/// use armplan_core::robot::{Robot, ik::{solve_position, DlsParams}};
/// let arm = Robot::pi_5dof();
/// let target = arm.end_effector(&[0.5, 1.0, -0.5, -1.0, 0.0]);
/// let q = solve_position(&arm, target, &[0.4, 1.1, -0.4, -1.1, 0.0], &DlsParams::default()).unwrap();
/// assert!((arm.end_effector(&q) - target).norm() < 1e-9);
/// ```
pub fn solve_position(
    robot: &Robot,
    target: Point3,
    seed: &[Real],
    params: &DlsParams,
) -> Result<Joints, IkError> {
    let n = robot.dof();
    let mut q = Joints::from_slice(seed);
    robot.clamp(&mut q);
    let scale = robot.scale().max(1e-9);
    let mut lambda2 = params.initial_damping * scale * scale;
    let mut frames: Frames = robot.fk(&q);
    let mut err = target - frames.end_effector();
    let mut err_norm = err.norm();
    let mut jac = [Vector3::zeros(); MAX_DOF];
    for _ in 0..params.max_iterations {
        if err_norm <= params.tolerance {
            return Ok(q);
        }
        robot.position_jacobian(&frames, &mut jac);
        let jjt = jac[..n]
            .iter()
            .fold(Matrix3::zeros(), |acc, c| acc + c * c.transpose());
        let mut accepted = false;
        // Try increasing damping until a step improves the error.
        for _ in 0..12 {
            let a = jjt + Matrix3::identity() * lambda2;
            let Some(y) = a.lu().solve(&err) else {
                lambda2 *= 10.0;
                continue;
            };
            let mut dq = Joints::zeros(n);
            let mut step = 0.0;
            for j in 0..n {
                dq[j] = jac[j].dot(&y);
                step = Real::max(step, dq[j].abs());
            }
            let shrink = if step > params.max_step {
                params.max_step / step
            } else {
                1.0
            };
            let mut trial = q;
            for j in 0..n {
                trial[j] += dq[j] * shrink;
            }
            robot.clamp(&mut trial);
            let f = robot.fk(&trial);
            let e = target - f.end_effector();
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
    if err_norm <= params.tolerance {
        Ok(q)
    } else {
        Err(IkError::NotConverged { residual: err_norm })
    }
}

/// As [`solve_position`], then moves the solution along the self-motion manifold (the
/// joint motions that leave the end effector in place) towards `posture`: repeated
/// null-space steps `N (posture - q)`, `N = I - J^+ J`, each followed by a position
/// re-projection. For a redundant arm this makes the solution a (locally) continuous
/// function of the target, so nearby targets get nearby configurations whatever the seed's
/// drift; for a non-redundant arm it changes nothing.
///
/// # Errors
/// As [`solve_position`]; a null-space step that cannot be re-projected is dropped.
pub fn solve_position_near_posture(
    robot: &Robot,
    target: Point3,
    seed: &[Real],
    posture: &[Real],
    params: &DlsParams,
) -> Result<Joints, IkError> {
    let mut q = solve_position(robot, target, seed, params)?;
    let n = robot.dof();
    if n <= 3 {
        return Ok(q);
    }
    let mut jac = [Vector3::zeros(); MAX_DOF];
    let polish = DlsParams {
        max_iterations: 20,
        ..*params
    };
    for _ in 0..POSTURE_STEPS {
        let frames = robot.fk(&q);
        robot.position_jacobian(&frames, &mut jac);
        let jjt = jac[..n]
            .iter()
            .fold(Matrix3::zeros(), |acc, c| acc + c * c.transpose());
        let Some(inv) = (jjt + Matrix3::identity() * 1e-12).try_inverse() else {
            break;
        };
        // d = posture - q; null-space part: d - J^T (J J^T)^-1 J d.
        let d: Vec<Real> = (0..n).map(|j| posture[j] - q[j]).collect();
        let jd: Vector3 = (0..n).fold(Vector3::zeros(), |acc, j| acc + jac[j] * d[j]);
        let y = inv * jd;
        let mut step = 0.0;
        let mut trial = q;
        for j in 0..n {
            let dn = POSTURE_GAIN * (d[j] - jac[j].dot(&y));
            trial[j] += dn;
            step = Real::max(step, dn.abs());
        }
        if step < 1e-6 {
            break;
        }
        robot.clamp(&mut trial);
        match solve_position(robot, target, &trial, &polish) {
            Ok(next) => q = next,
            Err(_) => break,
        }
    }
    Ok(q)
}

use crate::defaults::{POSTURE_GAIN, POSTURE_STEPS};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Convention, Joint};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn ur5() -> Robot {
        let joints = armplan_testkit::fixtures::UR5_DH
            .iter()
            .map(|&(alpha, a, d)| Joint::new(alpha, a, d, -2.0 * PI, 2.0 * PI))
            .collect();
        Robot::new(Convention::Standard, joints, &[0.05]).unwrap()
    }

    #[test]
    fn posture_bias_makes_nearby_targets_get_nearby_configurations() {
        let arm = ur5();
        let posture = [0.3, -1.2, 1.4, -1.5, -1.4, 0.2];
        let p0 = arm.end_effector(&posture);
        // Two very different seeds for two nearby targets.
        let a = solve_position_near_posture(
            &arm,
            p0,
            &[0.5, -1.0, 1.0, 0.5, 0.8, 1.0],
            &posture,
            &DlsParams::default(),
        )
        .unwrap();
        let b = solve_position_near_posture(
            &arm,
            p0 + Vector3::new(0.01, 0.0, 0.0),
            &[0.1, -1.5, 1.8, -2.5, -2.0, -1.0],
            &posture,
            &DlsParams::default(),
        )
        .unwrap();
        assert!((arm.end_effector(&a) - p0).norm() < 1e-9);
        let far = crate::robot::max_joint_step(&a, &b);
        assert!(far < 0.3, "{a:?} vs {b:?}");
    }

    #[test]
    fn unreachable_target_does_not_converge() {
        let arm = Robot::pi_5dof();
        let r = solve_position(
            &arm,
            Point3::new(500.0, 0.0, 0.0),
            &[0.0, 1.0, 0.0, 0.0, 0.0],
            &DlsParams::default(),
        );
        assert!(matches!(r, Err(IkError::NotConverged { .. })));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]
        /// From a seed near a random configuration, DLS reaches that configuration's
        /// point; FK(IK(p)) == p to 1e-9 wherever it succeeds, and it succeeds from near
        /// seeds.
        #[test]
        fn dls_reaches_nearby_targets(
            q in proptest::collection::vec(-3.0..3.0f64, 6),
            dq in proptest::collection::vec(-0.2..0.2f64, 6),
        ) {
            let arm = ur5();
            let target = arm.end_effector(&q);
            let seed: Vec<Real> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
            let sol = solve_position(&arm, target, &seed, &DlsParams::default());
            let sol = sol.map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert!((arm.end_effector(&sol) - target).norm() < 1e-9);
            prop_assert!(arm.within_limits(&sol));
        }
    }
}
