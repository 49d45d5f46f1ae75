//! Path point optimisation (docs/design.md, Method): re-solve every interior waypoint by
//! IK and choose among each point's solutions, by a dynamic program over the whole path
//! (Viterbi), the sequence minimising the weighted adjacent joint differences (`e1`) plus
//! the weighted difference to the goal configuration (`e2`).
//!
//! Only collision-free candidates enter; transitions are certified lazily: the optimal
//! sequence's new motions are checked, a failing transition is forbidden and the program
//! re-run. Each waypoint's original configuration is always a candidate and the original
//! transitions are known valid, so the original path stays feasible and is kept where
//! nothing better is valid.

use super::{PlanOptions, PlanStats, Prepared};
use crate::math::{Point3, Real};
use crate::robot::ik::{Branch, phi_grid};
use crate::robot::{Joints, max_joint_step};
use std::collections::HashSet;

use crate::defaults::{
    OPTIMISE_LOCAL_PHI as LOCAL_PHI, OPTIMISE_MAX_TRANSITION_STEP as MAX_TRANSITION_STEP,
    OPTIMISE_PHI_GRID as UNIFORM_PHI, OPTIMISE_ROUNDS as MAX_ROUNDS,
};

/// Re-solves the interior waypoints of `path` in place (paper's arm family only; other
/// arms keep their waypoints).
pub(super) fn resolve_path_points(
    prep: &Prepared,
    path: &mut [Joints],
    options: &PlanOptions,
    stats: &mut PlanStats,
) {
    let Some(ik) = prep.solver.analytic() else {
        return;
    };
    let n = path.len();
    if n <= 2 {
        return;
    }
    let robot = prep.checker.robot();
    let dof = robot.dof();
    let w: Vec<Real> = match &options.weights {
        Some(w) if w.len() == dof => w.clone(),
        _ => vec![1.0; dof],
    };
    let e1 =
        |a: &Joints, b: &Joints| -> Real { (0..dof).map(|j| w[j] * (a[j] - b[j]).abs()).sum() };
    let goal = path[n - 1];
    let e2 = |c: &Joints| options.goal_weight * e1(c, &goal);

    // Candidate sets: the original first, then IK solutions at the same point.
    let mut cands: Vec<Vec<Joints>> = Vec::with_capacity(n);
    for (i, q) in path.iter().enumerate() {
        let mut set = vec![*q];
        if i > 0 && i + 1 < n {
            let p: Point3 = robot.end_effector(q);
            let (phi0, b0) = ik.classify(q);
            let phis = phi_grid(UNIFORM_PHI).chain(LOCAL_PHI.iter().map(|d| phi0 + d));
            for phi in phis {
                for elbow in [b0.elbow, flip(b0.elbow)] {
                    let branch = Branch {
                        elbow,
                        shoulder: b0.shoulder,
                    };
                    if let Ok(s) = ik.solve(p, phi, branch, q[4], Some(q))
                        && prep.checker.is_valid(&s)
                    {
                        set.push(s);
                    }
                }
            }
        }
        cands.push(set);
    }

    let mut forbidden: HashSet<(usize, usize, usize)> = HashSet::new();
    let mut verified: HashSet<(usize, usize, usize)> = HashSet::new();
    for _ in 0..MAX_ROUNDS {
        // Forward pass: cost[i][c], back[i][c].
        let mut cost: Vec<Vec<Real>> = vec![vec![0.0]];
        let mut back: Vec<Vec<usize>> = vec![vec![0]];
        for i in 1..n {
            let mut ci = Vec::with_capacity(cands[i].len());
            let mut bi = Vec::with_capacity(cands[i].len());
            for (c, q) in cands[i].iter().enumerate() {
                let mut best = (Real::INFINITY, 0);
                for (p, prev) in cands[i - 1].iter().enumerate() {
                    let base = cost[i - 1][p];
                    if !base.is_finite() || forbidden.contains(&(i, p, c)) {
                        continue;
                    }
                    let original = p == 0 && c == 0;
                    if !original && max_joint_step(prev, q) > MAX_TRANSITION_STEP {
                        continue;
                    }
                    let v = base + e1(prev, q);
                    if v < best.0 {
                        best = (v, p);
                    }
                }
                ci.push(best.0 + e2(q));
                bi.push(best.1);
            }
            cost.push(ci);
            back.push(bi);
        }
        // Backtrack from the goal (a single candidate).
        let mut choice = vec![0usize; n];
        for i in (1..n).rev() {
            choice[i - 1] = back[i][choice[i]];
        }
        // Certify the new transitions.
        let mut ok = true;
        for i in 1..n {
            let key = (i, choice[i - 1], choice[i]);
            if (key.1 == 0 && key.2 == 0) || verified.contains(&key) {
                continue;
            }
            stats.motion_checks += 1;
            if prep
                .checker
                .check_motion(&cands[i - 1][key.1], &cands[i][key.2])
            {
                verified.insert(key);
            } else {
                forbidden.insert(key);
                ok = false;
            }
        }
        if ok {
            for i in 0..n {
                path[i] = cands[i][choice[i]];
            }
            return;
        }
    }
}

fn flip(e: crate::robot::ik::Elbow) -> crate::robot::ik::Elbow {
    use crate::robot::ik::Elbow;
    match e {
        Elbow::Up => Elbow::Down,
        Elbow::Down => Elbow::Up,
    }
}
