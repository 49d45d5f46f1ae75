//! Path refining (paper 5.3, DESIGN 1.11): shortcutting, then subdividing steps larger
//! than `step`.
//!
//! Shortcutting replaces a sub-path by the direct motion between its ends when that motion
//! is certified collision-free *and* does not lengthen the end-effector trace (a shortcut in
//! joint space can lengthen the Cartesian path; accepting only non-lengthening ones is what
//! brought the prototype from ~55 to ~44 cm). It runs a greedy pass (from each waypoint,
//! the farthest reachable one) then seeded random pairs: deterministic for a seed.
//!
//! Subdividing inserts points on the existing linear motions, so it never changes the
//! motion the arm executes, only bounds the joint step between waypoints. It runs last
//! because shortcuts create long segments.

use super::{PlanStats, Prepared};
use crate::math::Real;
use crate::roadmap::trace_length;
use crate::robot::{Joints, max_joint_step};
use crate::termination::Termination;
use rand::{RngExt, SeedableRng};

/// Slack (relative) when comparing trace lengths, against integration noise.
const TRACE_SLACK: Real = 1e-9;

/// Shortcuts `path` in place.
pub(super) fn shortcut(
    prep: &Prepared,
    path: &mut Vec<Joints>,
    seed: u64,
    stats: &mut PlanStats,
    term: &Termination,
) {
    let robot = prep.checker.robot();
    let try_shortcut = |path: &mut Vec<Joints>, i: usize, j: usize, stats: &mut PlanStats| {
        let along: Real = path[i..=j]
            .windows(2)
            .map(|w| trace_length(robot, &w[0], &w[1]))
            .sum();
        let direct = trace_length(robot, &path[i], &path[j]);
        if direct > along * (1.0 + TRACE_SLACK) {
            return false;
        }
        stats.motion_checks += 1;
        if prep.checker.check_motion(&path[i], &path[j]) {
            path.drain(i + 1..j);
            true
        } else {
            false
        }
    };
    // Greedy: from each waypoint, the farthest one reachable directly.
    let budget = 4 * path.len() + 32;
    let mut tries = 0;
    let mut i = 0;
    while i + 2 < path.len() && tries < budget {
        if term.should_stop() {
            return;
        }
        let mut j = path.len() - 1;
        while j > i + 1 && tries < budget {
            tries += 1;
            if try_shortcut(path, i, j, stats) {
                break;
            }
            j -= 1;
        }
        i += 1;
    }
    // Random pairs.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..2 * path.len() {
        if path.len() < 3 || term.should_stop() {
            return;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        try_shortcut(path, i, j, stats);
    }
}

/// Inserts points on the segments whose per-joint difference exceeds `step` so that no
/// step between waypoints does.
pub(super) fn subdivide(path: &mut Vec<Joints>, step: Real) {
    if step.is_nan() || step <= 0.0 || path.len() < 2 {
        return;
    }
    let mut out = Vec::with_capacity(path.len());
    out.push(path[0]);
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let pieces = (max_joint_step(a, b) / step).ceil().max(1.0) as usize;
        for k in 1..pieces {
            let s = k as Real / pieces as Real;
            let mut q = *a;
            for j in 0..q.len() {
                q[j] = a[j] + s * (b[j] - a[j]);
            }
            out.push(q);
        }
        out.push(*b);
    }
    *path = out;
}
