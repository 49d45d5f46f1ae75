//! Certified motion validity (docs/design.md, Corrections to the paper).
//!
//! The motion from `q_a` to `q_b` is the linear joint interpolation `q(s) = q_a + s dq`,
//! `s` in `[0, 1]`. Along it, a point of segment `i` moves at most
//! `D_i = sum_j |dq_j| reach(j, i)` (see [`Robot::reach`](crate::robot::Robot::reach)), so
//! from a configuration where segment `i` has clearance `c_i > 0` it cannot touch anything
//! for `|s' - s| < c_i / D_i`. Each evaluated configuration therefore certifies a free
//! interval of radius `rho(s) = min_i c_i / D_i` around itself. The check evaluates both
//! ends; while an interval `[a, b]` is not covered (`rho(a) + rho(b) < b - a`) it evaluates
//! the middle of the uncovered gap and splits there. Any evaluation with `c_i <= 0` is a
//! collision; a gap narrower than [`MIN_GAP`] of the motion (a near-tangent contact) is
//! counted as one, so the check is conservative: it never passes a motion that touches an
//! obstacle (margin included), however thin the obstacle.
//!
//! Cost: a motion with wide clearance is certified by its two end evaluations; each
//! evaluation is one FK plus capped clearance queries (an obstacle further than the
//! whole motion's displacement bound is skipped by its AABB).

use super::CollisionChecker;
use crate::math::{MAX_DOF, Real};
use crate::robot::Joints;

/// Gaps narrower than this fraction of the motion are treated as collisions.
pub const MIN_GAP: Real = 1e-9;

/// What a motion check cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MotionStats {
    /// Configurations evaluated (FK + clearance).
    pub evaluations: u32,
}

impl CollisionChecker {
    /// Whether the linear joint motion from `qa` to `qb` is collision-free (margin
    /// included), certified: see the [module documentation](crate::collision::motion).
    ///
    /// ```
    /// use armplan_core::{collision::CollisionChecker, robot::Robot, scene::Obstacle};
    /// let ball = Obstacle::Sphere { center: [7.7, 0.0, 24.9], radius: 2.0 };
    /// let c = CollisionChecker::new(Robot::pi_5dof(), &[ball], 0.0).unwrap();
    /// let left = [-1.0, 1.2, -0.3, -1.0, 0.0];
    /// let right = [1.0, 1.2, -0.3, -1.0, 0.0];
    /// // Both ends are clear, but swinging t1 through 0 sweeps the forearm through the ball.
    /// assert!(c.is_valid(&left) && c.is_valid(&right));
    /// assert!(!c.check_motion(&left, &right));
    /// ```
    pub fn check_motion(&self, qa: &[Real], qb: &[Real]) -> bool {
        self.check_motion_with_stats(qa, qb).0
    }

    /// As [`Self::check_motion`], also reporting the evaluations made.
    pub fn check_motion_with_stats(&self, qa: &[Real], qb: &[Real]) -> (bool, MotionStats) {
        let n = self.robot.dof();
        let mut stats = MotionStats::default();
        let mut bound = [0.0; MAX_DOF];
        for (i, b) in bound.iter_mut().enumerate().take(n) {
            *b = (0..n)
                .map(|j| (qb[j] - qa[j]).abs() * self.robot.reach(j, i))
                .sum();
        }
        let mut q = Joints::from_slice(qa);
        let mut clear = [0.0; MAX_DOF];
        // Free radius (in s) around q(s), or None when q(s) is in collision.
        let mut radius_at = |s: Real, stats: &mut MotionStats| -> Option<Real> {
            for j in 0..n {
                q[j] = qa[j] + s * (qb[j] - qa[j]);
            }
            stats.evaluations += 1;
            let frames = self.robot.origins(&q);
            // Clearance beyond the whole motion's displacement is of no use: cap there.
            let cap: [Real; MAX_DOF] = std::array::from_fn(|i| bound[i] * 1.000_001 + 1e-12);
            if self.segment_clearances(&frames, &cap, &mut clear) <= 0.0 {
                return None;
            }
            let mut rho = Real::INFINITY;
            for i in 0..n {
                if bound[i] > 0.0 {
                    rho = rho.min(clear[i] / bound[i]);
                }
            }
            Some(rho)
        };
        let Some(ra) = radius_at(0.0, &mut stats) else {
            return (false, stats);
        };
        let Some(rb) = radius_at(1.0, &mut stats) else {
            return (false, stats);
        };
        let mut stack: Vec<(Real, Real, Real, Real)> = Vec::new();
        stack.push((0.0, 1.0, ra, rb));
        while let Some((a, b, ra, rb)) = stack.pop() {
            let gap_lo = a + ra;
            let gap_hi = b - rb;
            if gap_lo >= gap_hi {
                continue;
            }
            if gap_hi - gap_lo < MIN_GAP {
                return (false, stats);
            }
            let m = 0.5 * (gap_lo + gap_hi);
            let Some(rm) = radius_at(m, &mut stats) else {
                return (false, stats);
            };
            stack.push((m, b, rm, rb));
            stack.push((a, m, ra, rm));
        }
        (true, stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{IDENTITY_ROTATION, Obstacle};
    use crate::robot::Robot;

    #[test]
    fn wide_clearance_costs_two_evaluations() {
        let far = Obstacle::Sphere {
            center: [100.0, 100.0, 100.0],
            radius: 1.0,
        };
        let c = CollisionChecker::new(Robot::pi_5dof(), &[far], 0.0).unwrap();
        let (ok, stats) =
            c.check_motion_with_stats(&[0.0, 1.0, -0.5, -1.0, 0.0], &[0.3, 1.2, -0.3, -1.2, 0.1]);
        assert!(ok);
        assert_eq!(stats.evaluations, 2);
    }

    #[test]
    fn zero_motion_is_a_state_check() {
        let c = CollisionChecker::new(Robot::pi_5dof(), &[], 0.0).unwrap();
        let q = [0.0, 1.0, -0.5, -1.0, 0.0];
        assert!(c.check_motion(&q, &q));
        let wall = Obstacle::Box {
            center: [0.0, 0.0, 5.0],
            size: [4.0, 4.0, 4.0],
            rotation: IDENTITY_ROTATION,
        };
        let c = CollisionChecker::new(Robot::pi_5dof(), &[wall], 0.0).unwrap();
        assert!(!c.check_motion(&q, &q));
    }
}
