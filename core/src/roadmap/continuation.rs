//! IK continuation on sheets (docs/design.md, Method): give every Monte-Carlo point one configuration per
//! sheet such that Delaunay neighbours on a sheet carry compatible joints.
//!
//! The Delaunay graph is visited breadth-first (restarting in every unvisited component, in
//! point order); each newly reached point takes, among its collision-free candidates on the
//! sheet, the one with the smallest summed joint distance to its already-labelled
//! neighbours. Candidates:
//! - for the paper's arm family ([`PiArm`]): the analytic solutions on a `phi_grid` of
//!   approach angles times the branches that belong to the sheet, plus the sampled
//!   configuration when its branch does;
//! - for any other arm: damped-least-squares IK seeded from each labelled neighbour's
//!   configuration (position only; the extra joints follow the neighbour), then moved along
//!   the self-motion manifold towards the sheet's posture, plus the sampled configuration.
//!   Sheet `s` takes the `s`-th sampled configuration as its posture; the posture pull keeps
//!   a redundant arm's configurations a continuous function of the point, so two search
//!   fronts meet with compatible joints instead of drifting apart.

use crate::collision::CollisionChecker;
use crate::math::{Point3, Real};
use crate::robot::ik::{Branch, Constraints, Elbow, PiArm, Shoulder, Solver};
use crate::robot::{Joints, joint_distance};
use crate::sampling::Samples;
use rayon::prelude::*;

/// Undirected adjacency in CSR form over the points.
pub(crate) struct Adjacency {
    start: Vec<u32>,
    next: Vec<u32>,
}

impl Adjacency {
    pub fn new(n: usize, edges: &[(u32, u32)]) -> Self {
        let mut deg = vec![0u32; n + 1];
        for &(a, b) in edges {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
        let mut start = vec![0u32; n + 1];
        for i in 0..n {
            start[i + 1] = start[i] + deg[i];
        }
        let mut fill = start.clone();
        let mut next = vec![0u32; start[n] as usize];
        for &(a, b) in edges {
            next[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            next[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        Self { start, next }
    }

    pub fn neighbours(&self, p: usize) -> &[u32] {
        &self.next[self.start[p] as usize..self.start[p + 1] as usize]
    }
}

/// Which sheet an analytic branch belongs to, for `sheets` sheets.
pub(crate) fn sheet_of(branch: Branch, sheets: usize) -> usize {
    let elbow = match branch.elbow {
        Elbow::Up => 0,
        Elbow::Down => 1,
    };
    let back = branch.shoulder == Shoulder::Back;
    match sheets {
        1 => 0,
        2 => elbow,
        3 => {
            if back {
                2
            } else {
                elbow
            }
        }
        _ => elbow + if back { 2 } else { 0 },
    }
}

/// Labels: `labels[sheet][point]`.
pub(crate) type Labels = Vec<Vec<Option<Joints>>>;

/// Runs the continuation. Returns the labels and the number of sheets actually used.
pub(crate) fn continue_on_sheets(
    checker: &CollisionChecker,
    samples: &Samples,
    adjacency: &Adjacency,
    sheets: usize,
    phi_grid: usize,
) -> Labels {
    let solver = Solver::new(checker.robot());
    match solver.analytic() {
        Some(ik) => analytic(checker, &solver, ik, samples, adjacency, sheets, phi_grid),
        None => (0..sheets)
            .map(|s| {
                numeric(
                    checker,
                    &solver,
                    samples,
                    adjacency,
                    s % samples.len().max(1),
                )
            })
            .collect(),
    }
}

fn analytic(
    checker: &CollisionChecker,
    solver: &Solver,
    ik: &PiArm,
    samples: &Samples,
    adjacency: &Adjacency,
    sheets: usize,
    phi_grid: usize,
) -> Labels {
    let q5 = solver.default_roll();
    // Collision-free candidates per point, tagged with their sheet; the sampled
    // configuration (its roll replaced: t5 moves nothing) comes first.
    let candidates: Vec<Vec<(Joints, u8)>> = (0..samples.len())
        .into_par_iter()
        .map(|p| {
            let mut out = Vec::new();
            let mut sampled = Joints::from_slice(samples.config(p));
            sampled[4] = q5;
            let (_, branch) = ik.classify(&sampled);
            out.push((sampled, sheet_of(branch, sheets) as u8));
            let mut sols = Vec::with_capacity(phi_grid * 4);
            let point = Point3::from(samples.points[p]);
            let none = Constraints::default();
            let _ = solver.solutions(point, &none, phi_grid, [], &mut sols);
            for s in sols {
                if let Some(branch) = s.branch
                    && checker.is_valid(&s.q)
                {
                    out.push((s.q, sheet_of(branch, sheets) as u8));
                }
            }
            out
        })
        .collect();
    (0..sheets)
        .map(|sheet| {
            bfs(samples.len(), adjacency, |p, labelled: &[&Joints]| {
                pick(
                    candidates[p]
                        .iter()
                        .filter(|(_, s)| *s as usize == sheet)
                        .map(|(q, _)| *q),
                    labelled,
                )
            })
        })
        .collect()
}

use crate::defaults::NUMERIC_SEEDS;

fn numeric(
    checker: &CollisionChecker,
    solver: &Solver,
    samples: &Samples,
    adjacency: &Adjacency,
    posture_sample: usize,
) -> Vec<Option<Joints>> {
    let posture = Joints::from_slice(samples.config(posture_sample));
    bfs(samples.len(), adjacency, |p, labelled: &[&Joints]| {
        let target = Point3::from(samples.points[p]);
        let sampled = Joints::from_slice(samples.config(p));
        let seeds: Vec<Joints> = if labelled.is_empty() {
            vec![sampled]
        } else {
            labelled.iter().take(NUMERIC_SEEDS).map(|q| **q).collect()
        };
        let solved = seeds.into_iter().filter_map(|seed| {
            solver
                .solve_near_posture(target, &seed, &posture)
                .ok()
                .filter(|q| checker.is_valid(q))
        });
        let all: Vec<Joints> = std::iter::once(sampled).chain(solved).collect();
        pick(all.into_iter(), labelled)
    })
}

/// The candidate with the smallest summed joint distance to the labelled neighbours (the
/// first candidate when there are none).
fn pick(candidates: impl Iterator<Item = Joints>, labelled: &[&Joints]) -> Option<Joints> {
    let mut best: Option<(Real, Joints)> = None;
    for c in candidates {
        let cost: Real = labelled.iter().map(|l| joint_distance(&c, l)).sum();
        if best.as_ref().is_none_or(|(b, _)| cost < *b) {
            best = Some((cost, c));
        }
    }
    best.map(|(_, q)| q)
}

/// Breadth-first labelling; `choose(p, labelled neighbours)` gives point `p`'s label or
/// `None` (the point then stays unlabelled and does not relay the search).
fn bfs(
    n: usize,
    adjacency: &Adjacency,
    mut choose: impl FnMut(usize, &[&Joints]) -> Option<Joints>,
) -> Vec<Option<Joints>> {
    let mut labels: Vec<Option<Joints>> = vec![None; n];
    let mut tried = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    for root in 0..n {
        if tried[root] {
            continue;
        }
        tried[root] = true;
        labels[root] = choose(root, &[]);
        if labels[root].is_none() {
            continue;
        }
        queue.push_back(root);
        while let Some(p) = queue.pop_front() {
            for &q in adjacency.neighbours(p) {
                let q = q as usize;
                if tried[q] {
                    continue;
                }
                tried[q] = true;
                let labelled: Vec<&Joints> = adjacency
                    .neighbours(q)
                    .iter()
                    .filter_map(|&r| labels[r as usize].as_ref())
                    .collect();
                labels[q] = choose(q, &labelled);
                if labels[q].is_some() {
                    queue.push_back(q);
                }
            }
        }
    }
    labels
}
