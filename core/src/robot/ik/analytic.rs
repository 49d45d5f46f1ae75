//! The analytic inverse kinematics of the paper's arm family.

use super::IkError;
use crate::math::{Point3, Real, wrap_angle};
use crate::robot::{Convention, Joints, Robot};
use std::f64::consts::{FRAC_PI_2, PI};

/// Elbow branch: the sign of the (wrapped) elbow DH angle `t3`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Elbow {
    /// `t3 <= 0`: the elbow lies above the shoulder-wrist line (for a front shoulder).
    Up,
    /// `t3 > 0`.
    Down,
}

/// Shoulder branch: which side of the base axis the arm plane reaches to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shoulder {
    /// `t1 = atan2(y, x)`: the arm reaches towards the point.
    Front,
    /// `t1 = atan2(y, x) + pi`: the arm leans back over the base.
    Back,
}

/// A discrete IK branch of the paper's arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Branch {
    /// Elbow up or down.
    pub elbow: Elbow,
    /// Shoulder front or back.
    pub shoulder: Shoulder,
}

impl Branch {
    /// All four branches, in a fixed order.
    pub const ALL: [Branch; 4] = [
        Branch {
            elbow: Elbow::Up,
            shoulder: Shoulder::Front,
        },
        Branch {
            elbow: Elbow::Down,
            shoulder: Shoulder::Front,
        },
        Branch {
            elbow: Elbow::Up,
            shoulder: Shoulder::Back,
        },
        Branch {
            elbow: Elbow::Down,
            shoulder: Shoulder::Back,
        },
    ];
}

/// One analytic IK solution with the parameters that produced it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// The joint vector (within limits).
    pub q: Joints,
    /// The approach angle used.
    pub phi: Real,
    /// The branch used.
    pub branch: Branch,
}

/// The paper's arm family, recognised from a DH table: modified convention with rows
/// `(0,0,L1) (pi/2,0,0) (0,L2,0) (0,L3,0) (-pi/2,0,L4)` (any lengths > 0, any theta
/// offsets). Holds the lengths and a copy of the limits.
#[derive(Clone, Debug)]
pub struct PiArm {
    l: [Real; 4],
    offset: [Real; 5],
    robot: Robot,
}

const PATTERN_TOLERANCE: Real = 1e-12;
/// Slack allowed on `|cos t3| <= 1` before a point counts as unreachable.
const REACH_SLACK: Real = 1e-12;

impl PiArm {
    /// Recognises the family; `None` if `robot` is not of it.
    ///
    /// ```
    /// use armplan_core::robot::{Robot, ik::PiArm};
    /// assert!(PiArm::from_robot(&Robot::pi_5dof()).is_some());
    /// ```
    pub fn from_robot(robot: &Robot) -> Option<Self> {
        let dh = robot.dh()?;
        if dh.convention() != Convention::Modified || robot.dof() != 5 {
            return None;
        }
        let j = dh.joints();
        let eq = |a: Real, b: Real| (a - b).abs() <= PATTERN_TOLERANCE;
        let alphas = [0.0, FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2];
        if !j.iter().zip(alphas).all(|(j, a)| eq(j.alpha, a)) {
            return None;
        }
        let zero_a = [0, 1, 4];
        let zero_d = [1, 2, 3];
        if !zero_a.iter().all(|&i| eq(j[i].a, 0.0)) || !zero_d.iter().all(|&i| eq(j[i].d, 0.0)) {
            return None;
        }
        let l = [j[0].d, j[2].a, j[3].a, j[4].d];
        if l[1] <= 0.0 || l[2] <= 0.0 {
            return None;
        }
        let mut offset = [0.0; 5];
        for (o, j) in offset.iter_mut().zip(j) {
            *o = j.theta_offset;
        }
        Some(Self {
            l,
            offset,
            robot: robot.clone(),
        })
    }

    /// The closed-form end-effector position (docs/design.md, Corrections to the paper: the paper's typos corrected):
    /// `r = L2 cos t2 + L3 cos(t2+t3) - L4 sin(t2+t3+t4)`, `x = r cos t1`, `y = r sin t1`,
    /// `z = L1 + L2 sin t2 + L3 sin(t2+t3) + L4 cos(t2+t3+t4)` (DH angles).
    pub fn forward(&self, q: &[Real]) -> Point3 {
        let t: [Real; 4] = std::array::from_fn(|i| q[i] + self.offset[i]);
        let [l1, l2, l3, l4] = self.l;
        let t23 = t[1] + t[2];
        let t234 = t23 + t[3];
        let r = l2 * t[1].cos() + l3 * t23.cos() - l4 * t234.sin();
        let z = l1 + l2 * t[1].sin() + l3 * t23.sin() + l4 * t234.cos();
        Point3::new(r * t[0].cos(), r * t[0].sin(), z)
    }

    /// The approach angle `phi = t2 + t3 + t4` (DH angles, wrapped to `(-pi, pi]`) and the
    /// branch of a configuration.
    pub fn classify(&self, q: &[Real]) -> (Real, Branch) {
        let t: [Real; 4] = std::array::from_fn(|i| q[i] + self.offset[i]);
        let [_, l2, l3, l4] = self.l;
        let t23 = t[1] + t[2];
        let t234 = t23 + t[3];
        let r = l2 * t[1].cos() + l3 * t23.cos() - l4 * t234.sin();
        let elbow = if wrap_angle(t[2]) <= 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        };
        // Front means t1 = atan2(y, x): the end effector's signed radius is positive. (On
        // the base axis both labels describe the same configuration; solve() keeps t1.)
        let shoulder = if r >= 0.0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        };
        (wrap_angle(t234), Branch { elbow, shoulder })
    }

    /// Solves for `point` with approach angle `phi` on `branch`; the wrist roll `q5` is
    /// passed through. Angles are brought into the limits by multiples of `2 pi`, choosing
    /// the representative nearest to `near` (or to the middle of the range).
    ///
    /// # Errors
    /// [`IkError::Unreachable`] if the wrist centre is out of the two-link reach;
    /// [`IkError::OutOfLimits`] if a joint cannot be brought into its limits.
    ///
    /// # Complexity
    /// `O(1)`: a handful of trigonometric calls.
    ///
    /// ```
    /// use armplan_core::robot::{Robot, ik::PiArm};
    /// let arm = Robot::pi_5dof();
    /// let ik = PiArm::from_robot(&arm).unwrap();
    /// let q = [1.11, 1.23, -0.13, -4.07, 0.0];
    /// let (phi, branch) = ik.classify(&q);
    /// let sol = ik.solve(arm.end_effector(&q), phi, branch, 0.0, Some(&q)).unwrap();
    /// assert!(sol.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9));
    /// ```
    pub fn solve(
        &self,
        point: Point3,
        phi: Real,
        branch: Branch,
        q5: Real,
        near: Option<&[Real]>,
    ) -> Result<Joints, IkError> {
        let [l1, l2, l3, l4] = self.l;
        let rho = (point.x * point.x + point.y * point.y).sqrt();
        let base = if rho > 1e-12 {
            point.y.atan2(point.x)
        } else {
            // On the base axis t1 is free: keep the reference's, else 0.
            near.map_or(0.0, |q| q[0] + self.offset[0])
        };
        let (t1, r) = match branch.shoulder {
            Shoulder::Front => (base, rho),
            Shoulder::Back => (base + PI, -rho),
        };
        let (sphi, cphi) = phi.sin_cos();
        let rw = r + l4 * sphi;
        let zw = point.z - l1 - l4 * cphi;
        let c3 = (rw * rw + zw * zw - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
        if !(-1.0 - REACH_SLACK..=1.0 + REACH_SLACK).contains(&c3) {
            return Err(IkError::Unreachable);
        }
        let c3 = c3.clamp(-1.0, 1.0);
        let t3 = match branch.elbow {
            Elbow::Up => -c3.acos(),
            Elbow::Down => c3.acos(),
        };
        let s3 = t3.sin();
        let t2 = zw.atan2(rw) - (l3 * s3).atan2(l2 + l3 * c3);
        let t4 = phi - t2 - t3;
        let theta = [t1, t2, t3, t4];
        let mut out = Joints::zeros(5);
        for i in 0..4 {
            let (lo, hi) = self.robot.limits()[i];
            let reference = near.map_or(0.5 * (lo + hi), |q| q[i]);
            out[i] = self
                .robot
                .fit_angle(i, theta[i] - self.offset[i], reference)
                .ok_or(IkError::OutOfLimits { joint: i })?;
        }
        let (min5, max5) = self.robot.limits()[4];
        if q5 < min5 - crate::robot::LIMIT_TOLERANCE || q5 > max5 + crate::robot::LIMIT_TOLERANCE {
            return Err(IkError::OutOfLimits { joint: 4 });
        }
        out[4] = q5.clamp(min5, max5);
        Ok(out)
    }

    /// Every solution for `point` on a grid of `phi_count` approach angles
    /// (`phi_k = -pi + 2 pi k / phi_count`) times the four branches, appended to `out`
    /// in grid-major, branch-minor order. Solutions out of reach or out of limits are
    /// skipped.
    ///
    /// # Complexity
    /// `O(phi_count)`.
    pub fn solutions(&self, point: Point3, phi_count: usize, q5: Real, out: &mut Vec<IkSolution>) {
        for phi in super::phi_grid(phi_count) {
            for branch in Branch::ALL {
                if let Ok(q) = self.solve(point, phi, branch, q5, None) {
                    out.push(IkSolution { q, phi, branch });
                }
            }
        }
    }

    /// The link lengths `(L1, L2, L3, L4)`.
    pub fn lengths(&self) -> [Real; 4] {
        self.l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arm() -> (Robot, PiArm) {
        let r = Robot::pi_5dof();
        let ik = PiArm::from_robot(&r).unwrap();
        (r, ik)
    }

    #[test]
    fn reproduces_paper_start_and_goal_on_their_branch() {
        let (robot, ik) = arm();
        for q in [
            [1.11, 1.23, -0.13, -4.07, 0.0],
            [1.57, 1.02, -1.82, -1.82, 0.0],
        ] {
            let (phi, branch) = ik.classify(&q);
            assert_eq!(branch.shoulder, Shoulder::Front);
            assert_eq!(branch.elbow, Elbow::Up);
            let p = robot.end_effector(&q);
            let sol = ik.solve(p, phi, branch, q[4], None).unwrap();
            for (a, b) in sol.iter().zip(q) {
                assert!((a - b).abs() < 1e-9, "{sol:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn far_points_are_unreachable() {
        let (_, ik) = arm();
        let b = Branch::ALL[0];
        assert_eq!(
            ik.solve(Point3::new(100.0, 0.0, 0.0), 0.0, b, 0.0, None),
            Err(IkError::Unreachable)
        );
    }

    #[test]
    fn solution_set_covers_the_paper_goal() {
        let (robot, ik) = arm();
        let p = Point3::new(0.0, 20.0, 0.0);
        let mut out = Vec::new();
        ik.solutions(p, 64, 0.0, &mut out);
        assert!(!out.is_empty());
        for s in &out {
            assert!(robot.within_limits(&s.q));
            assert!((robot.end_effector(&s.q) - p).norm() < 1e-9);
        }
    }

    #[test]
    fn other_arms_are_not_recognised() {
        let mut joints = Robot::pi_5dof().dh().unwrap().joints().to_vec();
        joints[1].alpha = 0.3;
        let r = Robot::new(Convention::Modified, joints, &[1.0]).unwrap();
        assert!(PiArm::from_robot(&r).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// FK(IK(p)) == p wherever IK succeeds, for random points, angles and branches.
        #[test]
        fn fk_of_ik_is_identity(
            x in -40.0..40.0f64, y in -40.0..40.0f64, z in -30.0..50.0f64,
            phi in -PI..PI, b in 0usize..4,
        ) {
            let (robot, ik) = arm();
            let p = Point3::new(x, y, z);
            if let Ok(q) = ik.solve(p, phi, Branch::ALL[b], 0.0, None) {
                prop_assert!(robot.within_limits(&q));
                let e = (robot.end_effector(&q) - p).norm();
                prop_assert!(e < 1e-9, "residual {e}");
                let (phi2, b2) = ik.classify(&q);
                prop_assert!((wrap_angle(phi2 - phi)).abs() < 1e-9);
                prop_assert_eq!(b2.elbow, Branch::ALL[b].elbow);
            }
        }

        /// IK at the FK point of a random configuration, with its own phi and branch,
        /// gives back that configuration.
        #[test]
        fn ik_of_fk_recovers_configuration(
            t1 in -3.1..3.1f64, t2 in 0.0..PI, t3 in -3.1..3.1f64, t4 in (-1.5 * PI)..FRAC_PI_2,
        ) {
            let (robot, ik) = arm();
            let q = [t1, t2, t3, t4, 0.0];
            let (phi, branch) = ik.classify(&q);
            let p = robot.end_effector(&q);
            let sol = ik.solve(p, phi, branch, 0.0, Some(&q)).unwrap();
            prop_assert!((robot.end_effector(&sol) - p).norm() < 1e-9);
            for (a, b) in sol.iter().zip(q) {
                prop_assert!((a - b).abs() < 1e-7, "{:?} vs {:?}", sol, q);
            }
        }
    }
}
