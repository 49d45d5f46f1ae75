//! Helpers shared by the test modules of this binary.

use armplan_core::collision::CollisionChecker;
use armplan_core::math::Real;
use armplan_core::robot::{Robot, max_joint_step};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Samples the motion so that no joint moves more than `step` between samples and checks
/// every sample: an oracle independent of the certified bisection.
pub fn sampled_motion_valid(c: &CollisionChecker, a: &[Real], b: &[Real], step: Real) -> bool {
    let n = (max_joint_step(a, b) / step).ceil().max(1.0) as usize;
    let mut q = a.to_vec();
    (0..=n).all(|k| {
        let s = k as Real / n as Real;
        for j in 0..a.len() {
            q[j] = a[j] + s * (b[j] - a[j]);
        }
        c.is_valid(&q)
    })
}

/// A configuration drawn uniformly within the limits.
pub fn random_config(robot: &Robot, rng: &mut ChaCha8Rng) -> Vec<Real> {
    robot
        .limits()
        .iter()
        .map(|&(lo, hi)| rng.random_range(lo..=hi))
        .collect()
}
