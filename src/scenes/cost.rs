//! What a build will cost, estimated before any work, and the lane it runs in.
//!
//! The estimate is a model of the build's stages in the scene's sizes, fitted to builds
//! measured on the reference machine (2 cores, release build; the figures are in
//! `docs/reliability.md`, "Build budget"):
//! - **tables**: all-pairs shortest paths over `n` nodes, the upper bound
//!   [`armplan_core::roadmap::max_nodes`] (`samples * sheets` plus the sampled layer): `TABLES_MS_AT_REF * (n / REF_NODES)^2.46`. The exponent fits the
//!   measured 2.6 s at the paper's 4,000 nodes and 136 s at 20,000 (Dijkstra from every
//!   node is `n * e log n` with `e ~ 3.5 n` edges, plus `n^2` table writes that leave the
//!   cache);
//! - **edges**: `3.5 n` candidate edges, each a certified motion check whose cost grows
//!   with the obstacles' primitives: `EDGE_MS * (1 + Σ primitives / PRIMITIVES_PER_UNIT)`
//!   (a mesh counts its triangles, a convex obstacle its points, any other shape 1); fits
//!   ~0.01 ms an edge next to a box and 16 ms an edge next to a 20,000-triangle mesh;
//! - **sampling and continuation**: per sample, with the same obstacle factor for the
//!   collision filter.
//!
//! The model errs large: it is a bound to refuse what cannot finish
//! (`422 limit_exceeded` naming the estimate) and to keep small builds out of the lane of
//! large ones, not a prediction to schedule by. A build that still runs past its budget
//! is stopped by its deadline.

use armplan_api as wire;

/// Nodes of the reference build (the paper scene: 2,000 samples, 2 sheets).
const REF_NODES: f64 = 4_000.0;
/// All-pairs table time of the reference build (ms).
const TABLES_MS_AT_REF: f64 = 2_600.0;
/// Growth exponent of the table time in the node count.
const TABLES_EXPONENT: f64 = 2.46;
/// Candidate edges per node (Delaunay neighbours on the same sheet, self-motion, and the
/// sampled layer's joint-space neighbours: 10 per layer node, one node in nine).
const EDGES_PER_NODE: f64 = 4.6;
/// One certified edge check next to a single primitive obstacle (ms).
const EDGE_MS: f64 = 0.01;
/// Obstacle primitives that double an edge check's cost.
const PRIMITIVES_PER_UNIT: f64 = 12.5;
/// Sampling, collision filtering and IK continuation per sample, with one primitive
/// obstacle (ms).
const SAMPLE_MS: f64 = 0.1;

/// Builds estimated at most this long run in the small lane (ms).
pub const SMALL_BUILD_MS: f64 = 5_000.0;

/// The lane a build runs in: small builds never wait behind large ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lane {
    /// Estimated at most [`SMALL_BUILD_MS`].
    Small,
    /// The rest.
    Large,
}

/// The estimated cost of a build, by stage (milliseconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// All-pairs tables.
    pub tables_ms: f64,
    /// Certified edge checks.
    pub edges_ms: f64,
    /// Sampling, collision filtering and continuation.
    pub sampling_ms: f64,
}

impl Estimate {
    /// The whole build.
    pub fn total_ms(&self) -> f64 {
        self.tables_ms + self.edges_ms + self.sampling_ms
    }

    /// Whether the obstacles (not the size of the roadmap) make most of the cost.
    pub fn obstacle_bound(&self) -> bool {
        self.edges_ms + self.sampling_ms > self.tables_ms
    }
}

/// The estimated wall time of building `scene` (its canonical form: every roadmap
/// parameter written out), in milliseconds. `O(obstacles)`.
pub fn estimate_ms(scene: &wire::Scene) -> f64 {
    estimate(scene).total_ms()
}

/// The estimated cost of building `scene` by stage (see [`estimate_ms`]).
pub fn estimate(scene: &wire::Scene) -> Estimate {
    let samples = scene.roadmap.samples.unwrap_or(0) as f64;
    let sheets = scene.roadmap.sheets.unwrap_or(1).max(1);
    let nodes = armplan_core::roadmap::max_nodes(samples as u64, sheets as u64) as f64;
    let primitives: f64 = scene
        .obstacles
        .iter()
        .map(|o| match o {
            wire::Obstacle::Mesh { triangles, .. } => triangles.len().max(1) as f64,
            wire::Obstacle::Convex { points, .. } => points.len().max(1) as f64,
            _ => 1.0,
        })
        .sum();
    let obstacle_factor = 1.0 + primitives / PRIMITIVES_PER_UNIT;
    Estimate {
        tables_ms: TABLES_MS_AT_REF * (nodes / REF_NODES).powf(TABLES_EXPONENT),
        edges_ms: EDGES_PER_NODE * nodes * EDGE_MS * obstacle_factor,
        sampling_ms: samples * SAMPLE_MS * obstacle_factor.sqrt(),
    }
}

/// The lane of a build estimated at `estimate_ms`.
pub fn lane(estimate_ms: f64) -> Lane {
    if estimate_ms <= SMALL_BUILD_MS {
        Lane::Small
    } else {
        Lane::Large
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(samples: usize, obstacles: Vec<wire::Obstacle>) -> wire::Scene {
        wire::Scene {
            robot: wire::Robot::Preset(wire::PI_5DOF.to_owned()),
            obstacles,
            roadmap: wire::RoadmapParams {
                samples: Some(samples),
                sheets: Some(2),
                ..wire::RoadmapParams::default()
            },
        }
    }

    fn boxed() -> wire::Obstacle {
        wire::Obstacle::Box {
            center: [6.5, 15.5, 9.0],
            size: [10.0, 13.0, 10.0],
            rotation: None,
            name: None,
        }
    }

    fn mesh(triangles: usize) -> wire::Obstacle {
        wire::Obstacle::Mesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]; triangles],
            name: None,
        }
    }

    #[test]
    fn the_estimate_brackets_the_measured_builds() {
        // The paper scene: measured 0.75-6 s (cores free to loaded).
        let paper = estimate_ms(&scene(2_000, vec![boxed()]));
        assert!((2_000.0..8_000.0).contains(&paper), "{paper}");
        // 10,000 samples: measured 136 s.
        let big = estimate_ms(&scene(10_000, vec![boxed()]));
        assert!((100_000.0..200_000.0).contains(&big), "{big}");
        // A 20,000-triangle mesh: measured 223 s (edges 217 s).
        let heavy = estimate_ms(&scene(2_000, vec![mesh(20_000)]));
        assert!((150_000.0..400_000.0).contains(&heavy), "{heavy}");
    }

    #[test]
    fn small_scenes_take_the_small_lane() {
        assert_eq!(lane(estimate_ms(&scene(300, vec![boxed()]))), Lane::Small);
        assert_eq!(
            lane(estimate_ms(&scene(2_000, vec![mesh(2_000)]))),
            Lane::Large
        );
        assert!(estimate_ms(&scene(400, vec![boxed()])) < estimate_ms(&scene(400, vec![mesh(50)])));
    }
}
