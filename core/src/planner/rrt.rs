//! The bounded local planner: RRT-Connect (Kuffner and LaValle, 2000) in joint space with
//! the certified motion check, seeded, with goal bias (a share of the samples is the
//! other tree's root) and nearest neighbours from a k-d tree. It covers queries the
//! roadmap cannot connect; its time is `timing_us.local`.

use super::Prepared;
use crate::math::Real;
use crate::robot::{Joints, joint_distance, max_joint_step};
use crate::termination::Termination;
use rand::{RngExt, SeedableRng};

use crate::defaults::{RRT_EXTEND_STEP as EXTEND_STEP, RRT_GOAL_BIAS as GOAL_BIAS};
use crate::spatial::ConfigIndex;

pub(super) struct RrtResult {
    pub path: Option<Vec<Joints>>,
    pub iterations: u32,
    pub motion_checks: u32,
}

struct Tree {
    nodes: Vec<Joints>,
    parent: Vec<u32>,
    /// k-d tree over `nodes[..indexed]`; the rest (at most [`UNINDEXED`]) are scanned.
    index: ConfigIndex,
    indexed: usize,
}

/// Nodes added since the last k-d tree rebuild before the next one: the tree is rebuilt
/// (`O(n log n)`) every this many additions, so a nearest query costs one k-d tree query
/// plus at most this many distances (a static-to-dynamic transformation; a linear scan of
/// every node made RRT quadratic in its iterations).
const UNINDEXED: usize = 128;

impl Tree {
    fn new(root: Joints) -> Self {
        Self {
            nodes: vec![root],
            parent: vec![u32::MAX],
            index: ConfigIndex::new(&[], root.len().max(1)),
            indexed: 0,
        }
    }

    fn push(&mut self, q: Joints, parent: u32) {
        self.nodes.push(q);
        self.parent.push(parent);
        if self.nodes.len() - self.indexed > UNINDEXED {
            let flat: Vec<Real> = self.nodes.iter().flat_map(|n| n.iter().copied()).collect();
            self.index = ConfigIndex::new(&flat, q.len());
            self.indexed = self.nodes.len();
        }
    }

    /// The node nearest to `q` (joint distance; ties to the lower index).
    fn nearest(&self, q: &Joints) -> usize {
        let mut best = match self.index.nearest_one(q) {
            Some((i, d2)) => (d2.sqrt(), i as usize),
            None => (Real::INFINITY, 0),
        };
        for (i, n) in self.nodes.iter().enumerate().skip(self.indexed) {
            let d = joint_distance(n, q);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Root-to-`i` configurations.
    fn branch(&self, mut i: usize) -> Vec<Joints> {
        let mut out = vec![self.nodes[i]];
        while self.parent[i] != u32::MAX {
            i = self.parent[i] as usize;
            out.push(self.nodes[i]);
        }
        out.reverse();
        out
    }
}

enum Extend {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

/// Plans from `a` to `b` (both valid) within `max_iterations` and `term`.
pub(super) fn connect(
    prep: &Prepared,
    a: &Joints,
    b: &Joints,
    max_iterations: usize,
    seed: u64,
    term: &Termination,
) -> RrtResult {
    let checker = &prep.checker;
    let robot = checker.robot();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut trees = [Tree::new(*a), Tree::new(*b)];
    let mut checks = 0u32;
    let extend = |tree: &mut Tree, target: &Joints, checks: &mut u32| -> Extend {
        let near = tree.nearest(target);
        let from = tree.nodes[near];
        let step = max_joint_step(&from, target);
        let (q, reached) = if step <= EXTEND_STEP {
            (*target, true)
        } else {
            let s = EXTEND_STEP / step;
            let mut q = from;
            for j in 0..q.len() {
                q[j] = from[j] + s * (target[j] - from[j]);
            }
            (q, false)
        };
        *checks += 1;
        if !checker.is_valid(&q) || !checker.check_motion(&from, &q) {
            return Extend::Trapped;
        }
        tree.push(q, near as u32);
        let i = tree.nodes.len() - 1;
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    };
    let mut q_rand = *a;
    for it in 0..max_iterations {
        if it % 32 == 0 && term.should_stop() {
            return RrtResult {
                path: None,
                iterations: it as u32,
                motion_checks: checks,
            };
        }
        let (first, second) = if it % 2 == 0 { (0, 1) } else { (1, 0) };
        if rng.random_bool(GOAL_BIAS) {
            // Goal bias: grow towards the other tree's root.
            q_rand = trees[second].nodes[0];
        } else {
            for (v, &(lo, hi)) in q_rand.iter_mut().zip(robot.limits()) {
                *v = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
        }
        let new = match extend(&mut trees[first], &q_rand, &mut checks) {
            Extend::Trapped => continue,
            Extend::Reached(i) | Extend::Advanced(i) => i,
        };
        let target = trees[first].nodes[new];
        // Connect the other tree to the new node.
        loop {
            match extend(&mut trees[second], &target, &mut checks) {
                Extend::Advanced(_) => continue,
                Extend::Trapped => break,
                Extend::Reached(j) => {
                    let mut from_first = trees[first].branch(new);
                    let mut from_second = trees[second].branch(j);
                    from_second.pop(); // the meeting configuration appears in both
                    from_second.reverse();
                    from_first.extend(from_second);
                    if first == 1 {
                        from_first.reverse();
                    }
                    return RrtResult {
                        path: Some(from_first),
                        iterations: it as u32 + 1,
                        motion_checks: checks,
                    };
                }
            }
        }
    }
    RrtResult {
        path: None,
        iterations: max_iterations as u32,
        motion_checks: checks,
    }
}
