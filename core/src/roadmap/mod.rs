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
pub mod storage;

pub(crate) use builder::trace_length_from;
pub use builder::{BuildError, build, trace_length};
pub use params::{MAX_PHI_GRID, MAX_SHEETS, ParamsError, RoadmapParams, max_nodes};

use crate::all_pairs::AllPairs;
use crate::math::Real;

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
    /// All-pairs tables.
    pub tables: f64,
    /// Whole build.
    pub total: f64,
}

/// A prepared roadmap: immutable once built or loaded.
#[derive(Clone, Debug)]
pub struct Roadmap {
    dof: usize,
    points: Vec<[Real; 3]>,
    node_point: Vec<u32>,
    node_sheet: Vec<u8>,
    node_configs: Vec<Real>,
    edges: Vec<(u32, u32, f32)>,
    tables: AllPairs,
    stats: BuildStats,
}

impl Roadmap {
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

    /// The all-pairs tables over the nodes.
    pub fn tables(&self) -> &AllPairs {
        &self.tables
    }

    /// The build statistics.
    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }

    /// Heap bytes held (tables dominate: about 6 bytes per node pair).
    pub fn bytes(&self) -> usize {
        self.tables.bytes()
            + self.points.len() * 24
            + self.node_point.len() * 5
            + self.node_configs.len() * 8
            + self.edges.len() * 12
    }
}
