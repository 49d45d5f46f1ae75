//! The prepared roadmap: Monte-Carlo points, their configurations on IK sheets, the kept
//! edges and the all-pairs tables (docs/design.md, Method and Corrections to the paper).
//!
//! Graph nodes are `(point, sheet)` pairs: each end-effector point carries up to `sheets`
//! configurations, one per IK sheet (default two: elbow up and elbow down), chosen by IK
//! continuation along the Delaunay graph so that neighbours on a sheet carry compatible
//! joints. Edges join Delaunay neighbours on the same sheet (a valid, short joint motion),
//! and the configurations of one point on different sheets (self-motion edges). Every
//! edge weight is the end-effector trace length of its joint motion.

mod builder;
mod continuation;
mod params;
mod robot_layer;
mod scene_layer;
pub mod storage;
mod swept;

pub(crate) use builder::trace_length_from;
pub use builder::{BuildError, build, trace_length};
pub use params::{MAX_PHI_GRID, MAX_SHEETS, ParamsError, RoadmapParams, max_nodes};
pub use robot_layer::{LayerStats, RobotLayer};
pub use scene_layer::{Cancelled, SceneLayer, SceneLayerStats};

use crate::all_pairs::{self, AllPairs, AllPairsError, Engine, Graph, GraphError};
use crate::math::Real;
use crate::termination::Termination;
use robot_layer::EdgeKind;
use std::time::Instant;

/// Build statistics, reported per build.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Monte-Carlo points.
    pub points: usize,
    /// Graph nodes (labelled `(point, sheet)` pairs).
    pub nodes: usize,
    /// Candidate edges checked (Delaunay edges times sheets, plus self-motion pairs).
    pub candidate_edges: usize,
    /// Edges kept (including self-motion edges).
    pub kept_edges: usize,
    /// Self-motion edges kept.
    pub self_motion_edges: usize,
    /// Nodes of the sampled layer (points' own sampled configurations no sheet took).
    pub sampled_nodes: usize,
    /// Joint-layer edges kept (joint-space nearest neighbours of the sampled layer).
    pub joint_layer_edges: usize,
    /// Connected components of the graph.
    pub components: usize,
    /// Nodes in the largest component.
    pub largest_component: usize,
    /// Heap bytes of the all-pairs tables.
    pub table_bytes: usize,
    /// Duplicate points merged by the Delaunay stage.
    pub duplicate_points: usize,
    /// Whether the point cloud was flat and k-nearest-neighbour edges replaced Delaunay's.
    pub flat_fallback: bool,
    /// The all-pairs engine that ran.
    pub engine: &'static str,
    /// Candidate draws of the sampler.
    pub sample_attempts: u64,
    /// Nodes of the robot layer the obstacles block (not in the graph).
    pub blocked_nodes: usize,
    /// Edges of the robot layer the obstacles block (not in the graph).
    pub blocked_edges: usize,
    /// Wall time per stage, milliseconds.
    pub timing_ms: StageTimes,
}

/// Wall time per build stage, milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Monte-Carlo sampling.
    pub sampling: f64,
    /// Delaunay tetrahedralisation.
    pub delaunay: f64,
    /// IK continuation on sheets.
    pub continuation: f64,
    /// Edge checks (certified motions) and weights.
    pub edges: f64,
    /// The scene layer: what the obstacles block, checked near each obstacle.
    pub scene: f64,
    /// All-pairs tables.
    pub tables: f64,
    /// Whole build.
    pub total: f64,
}

/// A prepared roadmap: the graph a scene leaves of its robot layer, with its all-pairs
/// tables once they are computed ([`Roadmap::compute_tables`]; until then queries search
/// the graph). Immutable once built or loaded.
#[derive(Clone, Debug)]
pub struct Roadmap {
    dof: usize,
    points: Vec<[Real; 3]>,
    node_point: Vec<u32>,
    node_sheet: Vec<u8>,
    node_configs: Vec<Real>,
    edges: Vec<(u32, u32, f32)>,
    graph: Graph,
    tables: Option<AllPairs>,
    /// Graph edges a lazy scene layer left unchecked against some obstacle.
    lazy: std::sync::Arc<LazyEdges>,
    stats: BuildStats,
}

/// The graph edges of a roadmap that an obstacle may still block (from a lazy scene
/// layer, [`SceneLayer::lazy`]): each is certified against the whole world the first time
/// a search uses it, and the verdict is kept (Lazy PRM). Shared by the threads that query
/// the roadmap; a verdict is a pure function of the edge, so a race only repeats a check.
#[derive(Debug, Default)]
pub struct LazyEdges {
    index: std::collections::HashMap<(u32, u32), u32>,
    /// Per lazy edge: 0 unknown, 1 free, 2 blocked.
    state: Vec<std::sync::atomic::AtomicU8>,
}

impl LazyEdges {
    /// Whether no edge is lazy.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }

    /// Lazy edges.
    pub fn len(&self) -> usize {
        self.state.len()
    }

    /// Whether the edge `a`-`b` is known to be blocked.
    pub fn known_blocked(&self, a: u32, b: u32) -> bool {
        use std::sync::atomic::Ordering;
        !self.is_empty()
            && self
                .index
                .get(&(a.min(b), a.max(b)))
                .is_some_and(|&i| self.state[i as usize].load(Ordering::Relaxed) == 2)
    }

    /// Whether the edge `a`-`b` (of `roadmap`) may be used: certified at build time, or,
    /// for a lazy edge, by `free(qa, qb)` now (once) or before. `Some(checked)` says
    /// whether a check ran.
    pub fn usable(
        &self,
        roadmap: &Roadmap,
        a: u32,
        b: u32,
        free: impl FnOnce(&[Real], &[Real]) -> bool,
    ) -> (bool, bool) {
        use std::sync::atomic::Ordering;
        let Some(&i) = self.index.get(&(a.min(b), a.max(b))) else {
            return (true, false);
        };
        match self.state[i as usize].load(Ordering::Relaxed) {
            1 => (true, false),
            2 => (false, false),
            _ => {
                let ok = free(
                    roadmap.node_config(a as usize),
                    roadmap.node_config(b as usize),
                );
                self.state[i as usize].store(if ok { 1 } else { 2 }, Ordering::Relaxed);
                (ok, true)
            }
        }
    }
}

impl Roadmap {
    /// The graph that `scene` leaves of `layer`: the nodes and edges no obstacle blocks,
    /// renumbered in order (still point-major), without tables (`engine`, resolved on the
    /// graph, is the one the stats name for them).
    ///
    /// # Errors
    /// [`GraphError`] (a bug: weights are positive by construction).
    ///
    /// # Complexity
    /// `O(nodes + edges)`, then the components `O(nodes + edges)`.
    pub fn from_layers(
        layer: &RobotLayer,
        scene: &SceneLayer,
        engine: Engine,
    ) -> Result<Self, GraphError> {
        let t = Instant::now();
        let dof = layer.dof;
        let mut renumber = vec![u32::MAX; layer.node_count()];
        let (mut node_point, mut node_sheet, mut node_configs) =
            (Vec::new(), Vec::new(), Vec::new());
        for (n, slot) in renumber.iter_mut().enumerate() {
            if !scene.node_blocked(n) {
                *slot = node_point.len() as u32;
                node_point.push(layer.node_point[n]);
                node_sheet.push(layer.node_sheet[n]);
                node_configs.extend_from_slice(layer.node_config(n));
            }
        }
        let (mut edges, mut self_motion_edges, mut joint_layer_edges) = (Vec::new(), 0, 0);
        let mut lazy = LazyEdges::default();
        for (e, &(a, b, w)) in layer.edges.iter().enumerate() {
            let (ra, rb) = (renumber[a as usize], renumber[b as usize]);
            if scene.edge_blocked(e) || ra == u32::MAX || rb == u32::MAX {
                continue;
            }
            if scene.edge_deferred(e) {
                lazy.index
                    .insert((ra.min(rb), ra.max(rb)), lazy.state.len() as u32);
                lazy.state.push(std::sync::atomic::AtomicU8::new(0));
            }
            edges.push((ra, rb, w));
            match layer.edge_kind[e] {
                EdgeKind::SelfMotion => self_motion_edges += 1,
                EdgeKind::JointLayer => joint_layer_edges += 1,
                EdgeKind::Delaunay => {}
            }
        }
        let sampled_nodes = node_sheet.iter().filter(|&&s| s == layer.sheets).count();
        let graph = Graph::from_edges(node_point.len(), &edges)?;
        let (component, count) = graph.components();
        let mut sizes = vec![0usize; count];
        for &c in &component {
            sizes[c as usize] += 1;
        }
        let ls = &layer.stats;
        let mut timing_ms = ls.timing_ms;
        timing_ms.edges += ls.index_ms;
        timing_ms.scene = scene.stats().ms + t.elapsed().as_secs_f64() * 1e3;
        let stats = BuildStats {
            points: layer.points.len(),
            nodes: node_point.len(),
            candidate_edges: ls.candidate_edges,
            kept_edges: edges.len(),
            self_motion_edges,
            sampled_nodes,
            joint_layer_edges,
            components: count,
            largest_component: sizes.iter().copied().max().unwrap_or(0),
            table_bytes: 0,
            duplicate_points: ls.duplicate_points,
            flat_fallback: ls.flat_fallback,
            engine: engine.resolve(&graph).name(),
            sample_attempts: ls.sample_attempts,
            blocked_nodes: scene.stats().blocked_nodes,
            blocked_edges: scene.stats().blocked_edges,
            timing_ms,
        };
        Ok(Self {
            dof,
            points: layer.points.clone(),
            node_point,
            node_sheet,
            node_configs,
            edges,
            graph,
            tables: None,
            lazy: std::sync::Arc::new(lazy),
            stats,
        })
    }

    /// The edges still to be certified when a search uses them (none once the scene
    /// layer is complete, and always none with tables).
    pub fn lazy_edges(&self) -> &LazyEdges {
        &self.lazy
    }

    /// This roadmap with its all-pairs tables computed by `engine` (`Auto` resolved on
    /// the graph); the stats' `tables` and `total` times grow by the time taken.
    ///
    /// # Errors
    /// [`BuildError::Cancelled`] when `term` fires, [`BuildError::Tables`] otherwise;
    /// [`BuildError::Incomplete`] for a graph with lazy edges.
    ///
    /// # Complexity
    /// `O(nodes^2 log nodes)` (Dijkstra) or `O(nodes^3)` (Floyd-Warshall); memory
    /// `6 * nodes^2` bytes.
    pub fn compute_tables(
        mut self,
        engine: Engine,
        term: &Termination,
    ) -> Result<Self, BuildError> {
        let t = Instant::now();
        let engine = engine.resolve(&self.graph);
        let tables = all_pairs::compute(&self.graph, engine, term).map_err(|e| match e {
            AllPairsError::Cancelled => BuildError::Cancelled,
            e => BuildError::Tables(e),
        })?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        self.stats.table_bytes = tables.bytes();
        self.stats.engine = engine.name();
        self.stats.timing_ms.tables = ms;
        let tm = &mut self.stats.timing_ms;
        tm.total = tm.sampling + tm.delaunay + tm.continuation + tm.edges + tm.scene + tm.tables;
        self.tables = Some(tables);
        Ok(self)
    }

    /// Whether the all-pairs tables are computed.
    pub fn has_tables(&self) -> bool {
        self.tables.is_some()
    }

    /// The graph of the kept edges.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Joints per configuration.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The Monte-Carlo end-effector points.
    pub fn points(&self) -> &[[Real; 3]] {
        &self.points
    }

    /// Number of graph nodes.
    pub fn node_count(&self) -> usize {
        self.node_point.len()
    }

    /// The point of node `n`.
    pub fn node_point(&self, n: usize) -> usize {
        self.node_point[n] as usize
    }

    /// The end-effector position of node `n`.
    pub fn node_position(&self, n: usize) -> [Real; 3] {
        self.points[self.node_point[n] as usize]
    }

    /// The sheet of node `n`.
    pub fn node_sheet(&self, n: usize) -> usize {
        self.node_sheet[n] as usize
    }

    /// The configuration of node `n`.
    pub fn node_config(&self, n: usize) -> &[Real] {
        &self.node_configs[n * self.dof..(n + 1) * self.dof]
    }

    /// Every node's configuration, row-major (`dof` values each).
    pub fn node_configs(&self) -> &[Real] {
        &self.node_configs
    }

    /// The kept edges `(a, b, weight)`, `a < b`.
    pub fn edges(&self) -> &[(u32, u32, f32)] {
        &self.edges
    }

    /// The all-pairs tables over the nodes, once computed.
    pub fn tables(&self) -> Option<&AllPairs> {
        self.tables.as_ref()
    }

    /// The build statistics.
    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }

    /// Heap bytes held (tables dominate: about 6 bytes per node pair).
    pub fn bytes(&self) -> usize {
        self.tables.as_ref().map_or(0, AllPairs::bytes)
            + self.edges.len() * 20
            + self.points.len() * 24
            + self.node_point.len() * 5
            + self.node_configs.len() * 8
            + self.edges.len() * 12
    }
}
