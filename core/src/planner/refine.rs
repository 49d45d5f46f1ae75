//! Path refining (docs/design.md, Method): shortcutting, straightening by IK at
//! intermediate points, then subdividing steps larger than `step`.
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

use super::MIN_STEP;
use super::{PlanStats, Prepared};
use crate::math::Real;
use crate::roadmap::trace_length;
use crate::robot::{Joints, max_joint_step};
use crate::termination::Termination;
use rand::{RngExt, SeedableRng};

pub(super) use crate::defaults::SHORTCUT_DENSITY;
use crate::defaults::{STRAIGHT_ENOUGH, STRAIGHTEN_DEPTH};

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
    // seg[k]: trace length of the motion path[k] -> path[k + 1], kept in step with `path`.
    let mut seg: Vec<Real> = path
        .windows(2)
        .map(|w| trace_length(robot, &w[0], &w[1]))
        .collect();
    let mut try_shortcut = |path: &mut Vec<Joints>, i: usize, j: usize, stats: &mut PlanStats| {
        let along: Real = seg[i..j].iter().sum();
        let direct = trace_length(robot, &path[i], &path[j]);
        if direct > along * (1.0 + TRACE_SLACK) {
            return false;
        }
        stats.motion_checks += 1;
        if prep.checker.check_motion(&path[i], &path[j]) {
            path.drain(i + 1..j);
            seg.splice(i..j, std::iter::once(direct));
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

/// Pulls the end-effector trace towards the chords between waypoints (the paper's
/// refining by IK at intermediate points; paper's arm family only): a segment whose trace is
/// longer than its chord gets the IK solution at the chord's midpoint (approach angle and
/// wrist roll interpolated, same branch), recursively, when that makes the trace shorter
/// and both new motions are certified.
pub(super) fn straighten(
    prep: &Prepared,
    path: &mut Vec<Joints>,
    stats: &mut PlanStats,
    term: &Termination,
) {
    if prep.solver.analytic().is_none() || path.len() < 2 {
        return;
    }
    let mut out = Vec::with_capacity(path.len() * 2);
    out.push(path[0]);
    for w in path.windows(2) {
        if term.should_stop() {
            out.push(w[1]);
            continue;
        }
        let t = trace_length(prep.checker.robot(), &w[0], &w[1]);
        bisect(prep, &w[0], &w[1], t, STRAIGHTEN_DEPTH, stats, &mut out);
    }
    *path = out;
}

/// Appends the refinement of `a -> b` (excluding `a`, including `b`) to `out`.
fn bisect(
    prep: &Prepared,
    a: &Joints,
    b: &Joints,
    trace_ab: Real,
    depth: usize,
    stats: &mut PlanStats,
    out: &mut Vec<Joints>,
) {
    let robot = prep.checker.robot();
    let ik = prep.solver.analytic().expect("checked by straighten");
    let (pa, pb) = (robot.end_effector(a), robot.end_effector(b));
    let chord = (pb - pa).norm();
    let (phi_a, br_a) = ik.classify(a);
    let (phi_b, br_b) = ik.classify(b);
    if depth == 0 || trace_ab <= chord * STRAIGHT_ENOUGH + 1e-9 || br_a != br_b {
        out.push(*b);
        return;
    }
    let mid = crate::math::Point3::from((pa.coords + pb.coords) * 0.5);
    let phi = phi_a + 0.5 * crate::math::wrap_angle(phi_b - phi_a);
    let mut near = *a;
    for j in 0..near.len() {
        near[j] = 0.5 * (a[j] + b[j]);
    }
    let m = match ik.solve(mid, phi, br_a, near[4], Some(&near)) {
        Ok(m) if prep.checker.is_valid(&m) => m,
        _ => {
            out.push(*b);
            return;
        }
    };
    let (t_am, t_mb) = (trace_length(robot, a, &m), trace_length(robot, &m, b));
    if t_am + t_mb >= trace_ab {
        out.push(*b);
        return;
    }
    stats.motion_checks += 2;
    if !prep.checker.check_motion(a, &m) || !prep.checker.check_motion(&m, b) {
        out.push(*b);
        return;
    }
    bisect(prep, a, &m, t_am, depth - 1, stats, out);
    bisect(prep, &m, b, t_mb, depth - 1, stats, out);
}

/// Inserts points on the segments whose per-joint difference exceeds `step` so that no
/// step between waypoints does. `step` is clamped to at least [`MIN_STEP`] (NaN too), so
/// the output has at most about `joint length / MIN_STEP` points more than the input.
pub(super) fn subdivide(path: &mut Vec<Joints>, step: Real) {
    if path.len() < 2 {
        return;
    }
    let step = if step.is_nan() {
        MIN_STEP
    } else {
        step.max(MIN_STEP)
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn line(to: Real) -> Vec<Joints> {
        let a = Joints::from_slice(&[0.0; 5]);
        let b = Joints::from_slice(&[to, 0.0, 0.0, 0.0, 0.0]);
        vec![a, b]
    }

    #[test]
    fn subdivide_bounds_every_step() {
        let mut path = line(2.0);
        subdivide(&mut path, 0.3);
        assert_eq!(path.len(), 8); // ceil(2 / 0.3) = 7 pieces
        assert!(
            path.windows(2)
                .all(|w| max_joint_step(&w[0], &w[1]) <= 0.3 + 1e-12)
        );
        assert_eq!(path[7], line(2.0)[1]);
    }

    #[test]
    fn a_tiny_or_nan_step_is_clamped_to_min_step() {
        for step in [1e-300, 0.0, -1.0, Real::NAN] {
            let mut path = line(1.0);
            subdivide(&mut path, step);
            assert_eq!(
                path.len(),
                (1.0 / MIN_STEP).round() as usize + 1,
                "step {step}"
            );
        }
    }
}
