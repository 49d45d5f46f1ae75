//! The robot layer of a roadmap: everything that depends only on the robot and the
//! roadmap parameters, built once and shared by every scene with that robot
//! (docs/design.md, "Robot layer and scene layer").
//!
//! Its stages are the paper's, run against the robot alone (self-collision checked, no
//! obstacles): Monte-Carlo samples, their end-effector points, the Delaunay graph, the IK
//! sheets by continuation, the sampled layer, and the candidate edges that the robot alone
//! allows (certified motions, weighted by their end-effector trace length). For every node
//! and kept edge it also records, per link, a ball that holds everything the link can
//! occupy (for an edge: over its whole motion, by the same displacement bound the
//! certified motion check uses), indexed by a [`SweptIndex`]: a scene asks the index which
//! items an obstacle can touch and checks only those ([`super::SceneLayer`]).

use super::continuation::{Adjacency, continue_on_sheets};
use super::swept::{Capsule, SweptIndex};
use super::{BuildError, RoadmapParams, StageTimes};
use crate::collision::CollisionChecker;
use crate::defaults;
use crate::delaunay::{DelaunayError, Tetrahedralization};
use crate::math::Real;
use crate::robot::body::Posture;
use crate::robot::max_joint_step;
use crate::sampling::{self, SamplingError};
use crate::spatial::ConfigIndex;
use crate::termination::Termination;
use rayon::prelude::*;
use std::time::Instant;

/// What kind of candidate an edge was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EdgeKind {
    /// A Delaunay edge on one sheet.
    Delaunay,
    /// Two sheets' configurations of one point.
    SelfMotion,
    /// A joint-space neighbour of a sampled-layer node.
    JointLayer,
}

/// A roadmap's robot layer (see the module documentation). Immutable once built.
#[derive(Clone, Debug)]
pub struct RobotLayer {
    pub(crate) dof: usize,
    pub(crate) margin: Real,
    pub(crate) points: Vec<[Real; 3]>,
    pub(crate) node_point: Vec<u32>,
    pub(crate) node_sheet: Vec<u8>,
    /// IK sheets; the sampled layer's nodes have sheet `sheets`.
    pub(crate) sheets: u8,
    pub(crate) node_configs: Vec<Real>,
    /// Edges the robot alone allows, `(a, b, weight)` with `a < b`.
    pub(crate) edges: Vec<(u32, u32, f32)>,
    pub(crate) edge_kind: Vec<EdgeKind>,
    /// Items `0..nodes` are the nodes, `nodes..nodes + edges` the edges.
    pub(crate) index: SweptIndex,
    pub(crate) stats: LayerStats,
}

/// What building a robot layer did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayerStats {
    /// Candidate edges checked.
    pub candidate_edges: usize,
    /// Nodes of the sampled layer.
    pub sampled_nodes: usize,
    /// Duplicate points merged by the Delaunay stage.
    pub duplicate_points: usize,
    /// Whether the point cloud was flat and k-nearest-neighbour edges replaced Delaunay's.
    pub flat_fallback: bool,
    /// Candidate draws of the sampler.
    pub sample_attempts: u64,
    /// Capsules in the workspace index.
    pub capsules: usize,
    /// Wall time per stage: `sampling`, `delaunay`, `continuation` and `edges` (the
    /// capsule index not included), and `total`, the layer's whole build; `scene` and
    /// `tables` are zero.
    pub timing_ms: StageTimes,
    /// Wall time of the workspace index (balls and hierarchy), milliseconds.
    pub index_ms: f64,
}

impl RobotLayer {
    /// Builds the robot layer of `robot_checker`'s robot (a checker with no obstacles,
    /// [`CollisionChecker::robot_only`], whose margin the balls include) with `params`.
    ///
    /// # Errors
    /// [`BuildError`]; cancellation is checked between stages and inside the long ones.
    ///
    /// # Complexity
    /// Sampling `O(samples / acceptance)`, Delaunay `O(n log n)`, continuation
    /// `O(n * phi_grid)`, edges `O(n)` certified motion checks, the index
    /// `O((nodes + edges) * links * log)`.
    pub fn build(
        robot_checker: &CollisionChecker,
        params: &RoadmapParams,
        term: &Termination,
    ) -> Result<Self, BuildError> {
        params.validate()?;
        let t_all = Instant::now();
        let mut times = StageTimes::default();
        let checker = robot_checker;
        let robot = checker.robot();

        let t = Instant::now();
        let max_attempts = (params.samples * defaults::ATTEMPTS_PER_SAMPLE) as u64;
        let samples = sampling::sample(checker, params.samples, params.seed, max_attempts, term)
            .map_err(|e| match e {
                SamplingError::Cancelled => BuildError::Cancelled,
                e => BuildError::Sampling(e),
            })?;
        times.sampling = ms(t);

        let t = Instant::now();
        let (mut point_edges, duplicates, flat) = match Tetrahedralization::new(&samples.points) {
            Ok(tet) => {
                let mut edges = tet.edges();
                // Duplicates take no part in the tetrahedra: tie each to its representative.
                let mut dups = 0;
                for i in 0..samples.len() as u32 {
                    let r = tet.representative(i);
                    if r != i {
                        edges.push((r.min(i), r.max(i)));
                        dups += 1;
                    }
                }
                (edges, dups, false)
            }
            Err(DelaunayError::Flat) => (
                super::builder::nearest_neighbour_edges(&samples.points),
                0,
                true,
            ),
            Err(e) => return Err(BuildError::Delaunay(e)),
        };
        point_edges.sort_unstable();
        point_edges.dedup();
        times.delaunay = ms(t);
        if term.should_stop() {
            return Err(BuildError::Cancelled);
        }

        let t = Instant::now();
        let adjacency = Adjacency::new(samples.len(), &point_edges);
        let labels = continue_on_sheets(
            checker,
            &samples,
            &adjacency,
            params.sheets,
            params.phi_grid,
        );
        let sheets = labels.len();
        // Nodes, point-major.
        let mut node_of = vec![u32::MAX; samples.len() * sheets];
        let (mut node_point, mut node_sheet, mut node_configs) =
            (Vec::new(), Vec::new(), Vec::new());
        // The sampled layer: every SAMPLED_LAYER_EVERY-th point's own sampled configuration
        // is a node too (unless a sheet took it), so the nodes cover the free joint space
        // uniformly and not only the few IK sheets over the point cloud (docs/design.md,
        // "Joint-space coverage").
        let mut sampled_nodes = Vec::new();
        for p in 0..samples.len() {
            for (s, sheet) in labels.iter().enumerate() {
                if let Some(q) = &sheet[p] {
                    node_of[p * sheets + s] = node_point.len() as u32;
                    node_point.push(p as u32);
                    node_sheet.push(s as u8);
                    node_configs.extend_from_slice(q);
                }
            }
            let own = samples.config(p);
            if p % defaults::SAMPLED_LAYER_EVERY == 0
                && !labels
                    .iter()
                    .any(|sheet| sheet[p].as_ref().is_some_and(|q| &q[..] == own))
            {
                sampled_nodes.push(node_point.len() as u32);
                node_point.push(p as u32);
                node_sheet.push(sheets as u8);
                node_configs.extend_from_slice(own);
            }
        }
        times.continuation = ms(t);
        if term.should_stop() {
            return Err(BuildError::Cancelled);
        }

        let t = Instant::now();
        let dof = robot.dof();
        let config = |n: u32| &node_configs[n as usize * dof..(n as usize + 1) * dof];
        // Candidates: Delaunay edges on every sheet, then self-motions, then the joint
        // layer's neighbours.
        let mut candidates: Vec<(u32, u32, Real, EdgeKind)> = Vec::new();
        for &(a, b) in &point_edges {
            for s in 0..sheets {
                let (na, nb) = (
                    node_of[a as usize * sheets + s],
                    node_of[b as usize * sheets + s],
                );
                if na != u32::MAX && nb != u32::MAX {
                    candidates.push((na, nb, params.max_edge_step, EdgeKind::Delaunay));
                }
            }
        }
        for p in 0..samples.len() {
            for s in 0..sheets {
                for s2 in s + 1..sheets {
                    let (na, nb) = (node_of[p * sheets + s], node_of[p * sheets + s2]);
                    if na != u32::MAX && nb != u32::MAX {
                        candidates.push((
                            na,
                            nb,
                            defaults::MAX_SELF_MOTION_STEP,
                            EdgeKind::SelfMotion,
                        ));
                    }
                }
            }
        }
        // Joint-space neighbours of the sampled layer (PRM-style k-nearest, any layer).
        let index = ConfigIndex::new(&node_configs, dof);
        let mut layer: Vec<(u32, u32)> = sampled_nodes
            .par_iter()
            .flat_map_iter(|&n| {
                index
                    .nearest(config(n), defaults::JOINT_LAYER_NEIGHBOURS + 1)
                    .into_iter()
                    .filter(move |&m| m != n)
                    .map(move |m| (n.min(m), n.max(m)))
            })
            .collect();
        layer.sort_unstable();
        layer.dedup();
        candidates.extend(
            layer
                .into_iter()
                .map(|(a, b)| (a, b, defaults::MAX_JOINT_LAYER_STEP, EdgeKind::JointLayer)),
        );
        let kept: Vec<Option<f32>> = candidates
            .par_iter()
            .map(|&(a, b, bound, _)| {
                if term.should_stop() {
                    return None;
                }
                let (qa, qb) = (config(a), config(b));
                if max_joint_step(qa, qb) > bound || !checker.check_motion(qa, qb) {
                    return None;
                }
                Some((super::trace_length(robot, qa, qb) as f32).max(f32::MIN_POSITIVE * 1e10))
            })
            .collect();
        if term.should_stop() {
            return Err(BuildError::Cancelled);
        }
        let (mut edges, mut edge_kind) = (Vec::new(), Vec::new());
        for (&(a, b, _, kind), w) in candidates.iter().zip(&kept) {
            if let Some(w) = w {
                edges.push((a.min(b), a.max(b), *w));
                edge_kind.push(kind);
            }
        }
        times.edges = ms(t);

        let t = Instant::now();
        let nodes = node_point.len();
        let capsules = capsules(checker, &node_configs, &edges);
        let index = SweptIndex::new(capsules, nodes + edges.len());
        let capsule_count = index.len();
        let index_ms = ms(t);
        times.total = ms(t_all);
        if term.should_stop() {
            return Err(BuildError::Cancelled);
        }
        Ok(Self {
            dof,
            margin: checker.margin(),
            points: samples.points,
            node_point,
            node_sheet,
            sheets: sheets as u8,
            node_configs,
            edges,
            edge_kind,
            index,
            stats: LayerStats {
                candidate_edges: candidates.len(),
                sampled_nodes: sampled_nodes.len(),
                duplicate_points: duplicates,
                flat_fallback: flat,
                sample_attempts: samples.attempts,
                capsules: capsule_count,
                timing_ms: times,
                index_ms,
            },
        })
    }

    /// Joints per configuration.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Nodes (every one the robot alone allows).
    pub fn node_count(&self) -> usize {
        self.node_point.len()
    }

    /// Edges the robot alone allows.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The configuration of node `n`.
    pub fn node_config(&self, n: usize) -> &[Real] {
        &self.node_configs[n * self.dof..(n + 1) * self.dof]
    }

    /// The build statistics.
    pub fn stats(&self) -> &LayerStats {
        &self.stats
    }

    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.points.len() * 24
            + self.node_point.len() * 5
            + self.node_configs.len() * 8
            + self.edges.len() * 13
            + self.index.bytes()
    }
}

/// Most pieces an edge's motion is cut into for its capsules.
const MAX_PIECES: usize = 8;

/// A piece of an edge sweeps at most this many link radii (where [`MAX_PIECES`] allows).
const PIECE_SWEEP: Real = 8.0;

/// The capsules of every node and edge, per link bound of the robot. A link is held by
/// its own capsule when it is one capsule (a DH link), else by its bounding sphere; in
/// both cases inflated by the margin. Along an edge `qa -> qb` every point of shape `s`
/// moves at most `D_s = sum_j |dq_j| reach(j, s)` (the displacement bound of
/// [`crate::collision::motion`]), so over a piece `[s0, s1]` of the motion it stays
/// within `(s1 - s0) D_s / 2` of where it is at the piece's middle: the link's capsule at
/// the middle, grown by that, holds the piece. The motion is cut into as many pieces as
/// keep that growth below about twice the link's own radius (at most [`MAX_PIECES`]).
fn capsules(
    checker: &CollisionChecker,
    configs: &[Real],
    edges: &[(u32, u32, f32)],
) -> Vec<Capsule> {
    let robot = checker.robot();
    let body = robot.body();
    let bounds = body.bounds();
    let shapes = body.shapes();
    let dof = robot.dof();
    let margin = checker.margin();
    let nodes = configs.len() / dof;
    let config = |n: u32| &configs[n as usize * dof..(n as usize + 1) * dof];
    // Per bound: Some(shape) when the bound is that one capsule.
    let single: Vec<Option<usize>> = bounds
        .iter()
        .map(|b| {
            (b.shapes.len() == 1 && shapes[b.shapes.start].is_capsule()).then_some(b.shapes.start)
        })
        .collect();
    let radius = |k: usize| match single[k] {
        Some(s) => shapes[s].radius(),
        None => bounds[k].radius,
    };
    let push = |out: &mut Vec<Capsule>, p: &Posture, k: usize, grow: Real, item: u32| {
        let (a, b) = match single[k] {
            Some(s) => (p.a[s], p.b[s]),
            None => (p.centers[k], p.centers[k]),
        };
        out.push(Capsule::new(&a, &b, radius(k) + margin + grow, item));
    };
    let node_capsules = (0..nodes as u32).into_par_iter().flat_map_iter(|n| {
        let mut posture = Posture::new();
        robot.pose_into(config(n), &mut posture);
        let mut out = Vec::with_capacity(bounds.len());
        for k in 0..bounds.len() {
            push(&mut out, &posture, k, 0.0, n);
        }
        out
    });
    let edge_capsules = edges
        .par_iter()
        .enumerate()
        .flat_map_iter(|(e, &(a, b, _))| {
            let (qa, qb) = (config(a), config(b));
            let sweep: Vec<Real> = bounds
                .iter()
                .map(|bound| {
                    bound
                        .shapes
                        .clone()
                        .map(|s| {
                            (0..dof)
                                .map(|j| (qb[j] - qa[j]).abs() * body.reach(j, s))
                                .sum::<Real>()
                        })
                        .fold(0.0, Real::max)
                })
                .collect();
            let pieces = (0..bounds.len())
                .map(|k| {
                    (sweep[k] / (PIECE_SWEEP * (radius(k) + margin)).max(1e-9)).ceil() as usize
                })
                .max()
                .unwrap_or(1)
                .clamp(1, MAX_PIECES);
            let mut posture = Posture::new();
            let mut q = vec![0.0; dof];
            let mut out = Vec::with_capacity(bounds.len() * pieces);
            for i in 0..pieces {
                let t = (i as Real + 0.5) / pieces as Real;
                for j in 0..dof {
                    q[j] = qa[j] + t * (qb[j] - qa[j]);
                }
                robot.pose_into(&q, &mut posture);
                for (k, sw) in sweep.iter().enumerate() {
                    // Half the piece's displacement, rounded up.
                    let grow = sw * (0.5 / pieces as Real) * (1.0 + 1e-9) + 1e-12;
                    push(&mut out, &posture, k, grow, (nodes + e) as u32);
                }
            }
            out
        });
    let mut all: Vec<Capsule> = node_capsules.collect();
    all.extend(edge_capsules.collect::<Vec<_>>());
    all
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
