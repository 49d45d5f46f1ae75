//! Roadmaps on the wire: build statistics and exports.

use armplan_api as wire;
use armplan_core as core;

/// A roadmap's statistics on the wire.
pub fn stats(s: &core::roadmap::BuildStats) -> wire::SceneStats {
    let t = &s.timing_ms;
    wire::SceneStats {
        points: s.points,
        nodes: s.nodes,
        candidate_edges: s.candidate_edges,
        kept_edges: s.kept_edges,
        self_motion_edges: s.self_motion_edges,
        sampled_nodes: s.sampled_nodes,
        joint_layer_edges: s.joint_layer_edges,
        components: s.components,
        largest_component: s.largest_component,
        blocked_nodes: s.blocked_nodes,
        blocked_edges: s.blocked_edges,
        table_bytes: s.table_bytes as u64,
        engine: s.engine.to_owned(),
        timing_ms: wire::BuildTiming {
            sampling: t.sampling,
            delaunay: t.delaunay,
            continuation: t.continuation,
            edges: t.edges,
            scene: t.scene,
            tables: t.tables,
            total: t.total,
        },
    }
}

/// The first `limit` points of a roadmap with their nodes and the edges among them.
pub fn roadmap_export(id: &str, r: &core::roadmap::Roadmap, limit: usize) -> wire::RoadmapExport {
    let points = r.points().len().min(limit);
    // Nodes are point-major: the nodes on the first `points` points are a prefix.
    let nodes = (0..r.node_count())
        .take_while(|&n| r.node_point(n) < points)
        .count();
    let mut edges: Vec<[u32; 2]> = r
        .edges()
        .iter()
        .filter(|(a, b, _)| (*a as usize) < nodes && (*b as usize) < nodes)
        .map(|&(a, b, _)| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    wire::RoadmapExport {
        scene_id: id.to_owned(),
        points: r.points()[..points].to_vec(),
        nodes: (0..nodes)
            .map(|n| wire::RoadmapNode {
                point: r.node_point(n) as u32,
                sheet: r.node_sheet(n) as u32,
                joints: r.node_config(n).to_vec(),
            })
            .collect(),
        truncated: points < r.points().len(),
        edges,
        totals: wire::RoadmapTotals {
            points: r.points().len(),
            nodes: r.node_count(),
            edges: r.edges().len(),
        },
    }
}
