//! The roadmap build pipeline: sample, tetrahedralise, continue IK on sheets, check edges,
//! compute the all-pairs tables.

use super::continuation::{Adjacency, continue_on_sheets};
use super::{BuildStats, Roadmap, RoadmapParams, StageTimes};
use crate::all_pairs::{self, AllPairsError, Graph};
use crate::collision::CollisionChecker;
use crate::defaults;
use crate::delaunay::{DelaunayError, Tetrahedralization};
use crate::math::{Point3, Real};
use crate::robot::{Robot, max_joint_step};
use crate::sampling::{self, SamplingError};
use crate::spatial::ConfigIndex;
use crate::termination::Termination;
use rayon::prelude::*;
use std::time::Instant;

/// Why a build failed.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The parameters are out of range.
    #[error(transparent)]
    Params(#[from] super::ParamsError),
    /// Sampling found too few valid configurations.
    #[error(transparent)]
    Sampling(SamplingError),
    /// The tetrahedralisation failed (other than a flat cloud, which falls back).
    #[error("delaunay: {0}")]
    Delaunay(DelaunayError),
    /// The roadmap graph was rejected (a bug: weights are positive by construction).
    #[error("roadmap graph: {0}")]
    Graph(crate::all_pairs::GraphError),
    /// The all-pairs stage failed.
    #[error("all-pairs tables: {0}")]
    Tables(AllPairsError),
    /// The termination condition fired.
    #[error("the build was cancelled")]
    Cancelled,
}

/// Builds the roadmap of `checker`'s robot and world with `params` (the checker carries
/// the margin; `params.margin` must have been used to make it).
///
/// # Errors
/// [`BuildError`]; cancellation is checked between stages and inside the long ones.
///
/// # Complexity
/// Sampling `O(samples / acceptance)`, Delaunay `O(n log n)`, continuation
/// `O(n * phi_grid)`, edges `O(n)` certified motion checks, tables `O(nodes^2 log nodes)`
/// (Dijkstra) or `O(nodes^3)` (Floyd-Warshall); memory `6 * nodes^2` bytes.
pub fn build(
    checker: &CollisionChecker,
    params: &RoadmapParams,
    term: &Termination,
) -> Result<Roadmap, BuildError> {
    params.validate()?;
    let t_all = Instant::now();
    let mut times = StageTimes::default();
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
        Err(DelaunayError::Flat) => (nearest_neighbour_edges(&samples.points), 0, true),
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
    let (mut node_point, mut node_sheet, mut node_configs) = (Vec::new(), Vec::new(), Vec::new());
    // The sampled layer: every SAMPLED_LAYER_EVERY-th point's own sampled configuration is
    // a node too (unless a sheet took it), so the nodes cover the free joint space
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
    // Candidates: Delaunay edges on every sheet, then self-motions.
    let mut candidates: Vec<(u32, u32, Real)> = Vec::new();
    for &(a, b) in &point_edges {
        for s in 0..sheets {
            let (na, nb) = (
                node_of[a as usize * sheets + s],
                node_of[b as usize * sheets + s],
            );
            if na != u32::MAX && nb != u32::MAX {
                candidates.push((na, nb, params.max_edge_step));
            }
        }
    }
    let delaunay_candidates = candidates.len();
    for p in 0..samples.len() {
        for s in 0..sheets {
            for s2 in s + 1..sheets {
                let (na, nb) = (node_of[p * sheets + s], node_of[p * sheets + s2]);
                if na != u32::MAX && nb != u32::MAX {
                    candidates.push((na, nb, defaults::MAX_SELF_MOTION_STEP));
                }
            }
        }
    }
    let self_motion_end = candidates.len();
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
            .map(|(a, b)| (a, b, defaults::MAX_JOINT_LAYER_STEP)),
    );
    let kept: Vec<Option<f32>> = candidates
        .par_iter()
        .map(|&(a, b, bound)| {
            if term.should_stop() {
                return None;
            }
            let (qa, qb) = (config(a), config(b));
            if max_joint_step(qa, qb) > bound || !checker.check_motion(qa, qb) {
                return None;
            }
            Some((trace_length(robot, qa, qb) as f32).max(f32::MIN_POSITIVE * 1e10))
        })
        .collect();
    if term.should_stop() {
        return Err(BuildError::Cancelled);
    }
    let mut edges = Vec::new();
    let (mut self_motion_edges, mut joint_layer_edges) = (0, 0);
    for (i, (&(a, b, _), w)) in candidates.iter().zip(&kept).enumerate() {
        if let Some(w) = w {
            edges.push((a.min(b), a.max(b), *w));
            if i >= self_motion_end {
                joint_layer_edges += 1;
            } else if i >= delaunay_candidates {
                self_motion_edges += 1;
            }
        }
    }
    times.edges = ms(t);

    let t = Instant::now();
    let graph = Graph::from_edges(node_point.len(), &edges).map_err(BuildError::Graph)?;
    let (component, count) = graph.components();
    let mut sizes = vec![0usize; count];
    for &c in &component {
        sizes[c as usize] += 1;
    }
    let engine = params.engine.resolve(&graph);
    let tables = all_pairs::compute(&graph, engine, term).map_err(|e| match e {
        AllPairsError::Cancelled => BuildError::Cancelled,
        e => BuildError::Tables(e),
    })?;
    times.tables = ms(t);
    times.total = ms(t_all);

    let stats = BuildStats {
        points: samples.len(),
        nodes: node_point.len(),
        candidate_edges: candidates.len(),
        kept_edges: edges.len(),
        self_motion_edges,
        sampled_nodes: sampled_nodes.len(),
        joint_layer_edges,
        components: count,
        largest_component: sizes.iter().copied().max().unwrap_or(0),
        table_bytes: tables.bytes(),
        duplicate_points: duplicates,
        flat_fallback: flat,
        engine: engine.name(),
        sample_attempts: samples.attempts,
        timing_ms: times,
    };
    Ok(Roadmap {
        dof,
        points: samples.points,
        node_point,
        node_sheet,
        node_configs,
        edges,
        tables,
        stats,
    })
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The length of the end-effector trace of the linear joint motion `qa -> qb`,
/// integrated with evaluations at most [`defaults::TRACE_STEP`] radians apart (per joint).
///
/// ```
/// use armplan_core::robot::Robot;
/// use armplan_core::roadmap::trace_length;
/// let arm = Robot::pi_5dof();
/// // Turning the base by pi/2 moves the end effector along a quarter circle.
/// let q = [0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0];
/// let mut q2 = q;
/// q2[0] = std::f64::consts::FRAC_PI_2;
/// let r = 10.3 + 12.7 + 11.5;
/// assert!((trace_length(&arm, &q, &q2) - r * std::f64::consts::FRAC_PI_2).abs() < 0.05);
/// ```
pub fn trace_length(robot: &Robot, qa: &[Real], qb: &[Real]) -> Real {
    trace_length_from(robot, qa, robot.end_effector(qa), qb)
}

/// [`trace_length`] given `pa`, the end-effector point of `qa` (one FK fewer when the
/// caller has it; the same result, to the bit, when `pa == robot.end_effector(qa)`).
pub(crate) fn trace_length_from(robot: &Robot, qa: &[Real], pa: Point3, qb: &[Real]) -> Real {
    let steps = (max_joint_step(qa, qb) / defaults::TRACE_STEP)
        .ceil()
        .max(1.0) as usize;
    let mut q = crate::robot::Joints::from_slice(qa);
    let mut prev: Point3 = pa;
    let mut len = 0.0;
    for k in 1..=steps {
        let s = k as Real / steps as Real;
        for j in 0..qa.len() {
            q[j] = qa[j] + s * (qb[j] - qa[j]);
        }
        let p = robot.end_effector(&q);
        len += (p - prev).norm();
        prev = p;
    }
    len
}

/// k-nearest-neighbour edges (i < j), for flat point clouds.
fn nearest_neighbour_edges(points: &[[Real; 3]]) -> Vec<(u32, u32)> {
    let index = crate::spatial::PointIndex::new(points, (0..points.len() as u32).collect());
    let mut edges = Vec::new();
    for (i, p) in points.iter().enumerate() {
        for j in index.nearest(p, defaults::FLAT_NEIGHBOURS + 1) {
            if j != i as u32 {
                edges.push(((i as u32).min(j), (i as u32).max(j)));
            }
        }
    }
    edges
}
