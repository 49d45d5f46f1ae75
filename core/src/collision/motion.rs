//! Certified motion validity (docs/design.md, Corrections to the paper).
//!
//! The motion from `q_a` to `q_b` is the linear joint interpolation `q(s) = q_a + s dq`,
//! `s` in `[0, 1]`. Along it, a point of shape `i` moves at most
//! `D_i = sum_j |dq_j| reach(j, i)` (see [`Robot::reach`](crate::robot::Robot::reach)), so
//! from a configuration where shape `i` has clearance `c_i > 0` it cannot touch anything
//! for `|s' - s| < c_i / D_i`. A self-collision pair `(a, b)` at distance `d_k > 0`
//! likewise stays apart for `|s' - s| < d_k / P_k`, `P_k` summing `|dq_j| reach(j, b)`
//! over only the joints between the two shapes (those before both move them together).
//! Each evaluated configuration therefore certifies a free interval of radius
//! `rho(s) = min(min_i c_i / D_i, min_k d_k / P_k)` around itself. The check evaluates both
//! ends; while an interval `[a, b]` is not covered (`rho(a) + rho(b) < b - a`) it evaluates
//! the middle of the uncovered gap and splits there. Any evaluation with `c_i <= 0` is a
//! collision; a gap narrower than [`MIN_GAP`] of the motion (a near-tangent contact) is
//! counted as one, so the check is conservative: it never passes a motion that touches an
//! obstacle (margin included), however thin the obstacle.
//!
//! Cost: a motion with wide clearance is certified by its two end evaluations; each
//! evaluation is one FK plus capped clearance queries (an obstacle further than the
//! whole motion's displacement bound is skipped by its AABB, a link at once by its
//! bounding sphere), and exact self-collision distances only for the pair groups whose
//! bounding spheres could lower the certified radius.

use super::CollisionChecker;
use crate::math::{MAX_DOF, Real};
use crate::robot::Joints;
use crate::robot::body::Posture;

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
        let body = self.robot.body();
        let shapes = body.shapes().len();
        let pairs = body.pairs();
        let mut stats = MotionStats::default();
        let dq: [Real; MAX_DOF] =
            std::array::from_fn(|j| if j < n { (qb[j] - qa[j]).abs() } else { 0.0 });
        // bound[s]: how far any point of shape s can move over the whole motion.
        let bound: Vec<Real> = (0..shapes)
            .map(|s| (0..n).map(|j| dq[j] * body.reach(j, s)).sum())
            .collect();
        // pair_bound[k]: how much the distance of pair k can shrink over the motion;
        // group_bound[g]: the largest of its group's.
        let pair_bound: Vec<Real> = pairs
            .iter()
            .map(|p| (p.first..p.last).map(|j| dq[j] * body.reach(j, p.b)).sum())
            .collect();
        let groups = if self.self_collision {
            body.groups()
        } else {
            &[]
        };
        let group_bound: Vec<Real> = groups
            .iter()
            .map(|g| {
                pair_bound[g.pairs.clone()]
                    .iter()
                    .copied()
                    .fold(0.0, Real::max)
            })
            .collect();
        // Clearance beyond the whole motion's displacement is of no use: cap there.
        let cap: Vec<Real> = bound.iter().map(|b| b * 1.000_001 + 1e-12).collect();
        let mut q = Joints::from_slice(qa);
        let mut posture = Posture::new();
        // Free radius (in s) around q(s), or None when q(s) is in collision.
        let mut radius_at = |s: Real, stats: &mut MotionStats| -> Option<Real> {
            for j in 0..n {
                q[j] = qa[j] + s * (qb[j] - qa[j]);
            }
            stats.evaluations += 1;
            self.robot.pose_into(&q, &mut posture);
            let mut rho = self.world_radius(&posture, &bound, &cap)?;
            for (g, gb) in groups.iter().zip(&group_bound) {
                // Every pair of the group is at least `gap` apart, so none can lower rho
                // below gap / gb: skip the exact distances when that is no lower than
                // what rho already is (the answer is the same).
                let gap = self.group_gap(&posture, g);
                if gap > 0.0 && (*gb == 0.0 || gap >= rho * gb) {
                    continue;
                }
                for run in super::runs(pairs, g) {
                    let gap = self.run_gap(&posture, &run);
                    if gap > 0.0 && (*gb == 0.0 || gap >= rho * gb) {
                        continue;
                    }
                    for k in run {
                        let d = self.pair_distance(&posture, &pairs[k]);
                        if d <= 0.0 {
                            return None;
                        }
                        let b = pair_bound[k];
                        if b > 0.0 {
                            rho = rho.min(d / b);
                        }
                    }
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

impl CollisionChecker {
    /// The certified radius (in `s`) the obstacles allow around posture `p`:
    /// `min_i c_i / bound[i]` over the shapes that move, `None` when a shape touches an
    /// obstacle. Clearances are only computed as far as they can matter: shape `i`'s
    /// query is capped at `min(cap[i], rho bound[i])`, `rho` the radius found so far (a
    /// larger clearance cannot lower it), and a link is skipped for an obstacle at once
    /// when its bounding sphere is further than every cap of its shapes. Shapes that do not
    /// move (`bound[i] == 0`) are only checked for contact.
    fn world_radius(&self, p: &Posture, bound: &[Real], cap: &[Real]) -> Option<Real> {
        let mut rho = Real::INFINITY;
        let mut near = Vec::with_capacity(self.bodies.len());
        let cap_of = |s: usize, rho: Real| cap[s].min(rho * bound[s]).max(Real::MIN_POSITIVE);
        for (k, bound_k) in self.robot.body().bounds().iter().enumerate() {
            let widest = bound_k
                .shapes
                .clone()
                .map(|s| cap_of(s, rho))
                .fold(Real::MIN_POSITIVE, Real::max);
            near.clear();
            near.extend(self.bodies.iter().filter(|o| {
                o.aabb_point_distance(&p.centers[k]) - bound_k.radius - self.margin < widest
            }));
            for s in bound_k.shapes.clone() {
                let c = self.shape_clearance(p, s, &near, cap_of(s, rho));
                if c <= 0.0 {
                    return None;
                }
                if bound[s] > 0.0 {
                    rho = rho.min(c / bound[s]);
                }
            }
        }
        Some(rho)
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
