//! Connection search: the best start/goal node pairs by table look-up, tried in order
//! until both connections (endpoint configuration to its node) are certified, and the
//! waypoints of the path through the roadmap.

use super::Prepared;
use super::endpoints::{Candidate, Resolved};
use super::outcome::PlanStats;
use crate::defaults::MAX_CONNECTION_STEP;
use crate::math::Point3;
use crate::robot::ik::Constraints;
use crate::robot::{Joints, max_joint_step};
use crate::termination::Termination;

/// Pairs sorted before the first is tried (see [`roadmap_path`]).
const FIRST_PAIRS: usize = 32;

/// Searches of a graph with lazy edges before the roadmap stage gives up (each finds a
/// shortest path, certifies its lazy edges and, if one is blocked, searches again).
const LAZY_ROUNDS: usize = 64;

/// A path read from the roadmap: its waypoints, and which of them are roadmap nodes.
pub(super) struct RoadmapPath {
    /// Endpoint, connection waypoints, the nodes, connection waypoints, endpoint.
    pub waypoints: Vec<Joints>,
    /// The known part: waypoints `nodes.0..=nodes.1` are the roadmap path between the two
    /// candidate nodes, of end-effector trace length `nodes.2` (the table's distance: the
    /// sum of its edges' weights, each the trace length computed at build time).
    pub nodes: (usize, usize, f64),
}

impl RoadmapPath {
    /// Start candidate `a`, its connection waypoint, the roadmap `nodes` (from `a`'s node
    /// to `b`'s), `b`'s connection waypoint and `b`: the path, with `known` the length of
    /// its roadmap part.
    fn through(
        prep: &Prepared,
        (a, via_a): (&Candidate, Option<Joints>),
        nodes: &[u32],
        (b, via_b): (&Candidate, Option<Joints>),
        known: f64,
    ) -> Self {
        let mut path = Vec::with_capacity(nodes.len() + 4);
        path.push(a.config);
        path.extend(via_a);
        let first = path.len();
        path.extend(
            nodes
                .iter()
                .map(|&n| Joints::from_slice(prep.roadmap.node_config(n as usize))),
        );
        let last = path.len() - 1;
        path.extend(via_b);
        path.push(b.config);
        Self {
            waypoints: path,
            nodes: (first, last, known),
        }
    }
}

/// The best start/goal node pair by table look-up whose connections are certified, and
/// the waypoints of the path through the roadmap.
pub(super) fn roadmap_path(
    prep: &Prepared,
    s: &Resolved,
    g: &Resolved,
    stats: &mut PlanStats,
    term: &Termination,
) -> Option<RoadmapPath> {
    let Some(tables) = prep.roadmap.tables() else {
        return searched_path(prep, s, g, stats, term);
    };
    let mut pairs: Vec<(f32, u32, u32)> =
        Vec::with_capacity(s.candidates.len() * g.candidates.len());
    for (i, a) in s.candidates.iter().enumerate() {
        let row = tables.dist_row(a.node);
        for (j, b) in g.candidates.iter().enumerate() {
            let d = row[b.node as usize];
            if d.is_finite() {
                pairs.push((a.estimate + d + b.estimate, i as u32, j as u32));
            }
        }
    }
    // Every pair is tried, best estimate first (a total order: ties broken by the
    // candidate indices). The work is bounded by the candidates, not the pairs: each
    // candidate's connection is certified at most once, and a pair whose candidate failed
    // is skipped at the cost of a comparison. Most queries connect within the first few
    // pairs, so only the best FIRST_PAIRS are sorted up front (selected, then sorted);
    // the rest are sorted when reached, which gives the full sort's order.
    let order = |x: &(f32, u32, u32), y: &(f32, u32, u32)| {
        x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2))
    };
    let head = pairs.len().min(FIRST_PAIRS);
    if pairs.len() > head {
        pairs.select_nth_unstable_by(head, order);
    }
    pairs[..head].sort_unstable_by(order);
    let mut s_ok: Vec<Option<Option<Option<Joints>>>> = vec![None; s.candidates.len()];
    let mut g_ok: Vec<Option<Option<Option<Joints>>>> = vec![None; g.candidates.len()];
    for k in 0..pairs.len() {
        if k == head {
            pairs[head..].sort_unstable_by(order);
        }
        let (_, i, j) = pairs[k];
        if term.should_stop() {
            stats.timed_out = true;
            return None;
        }
        stats.pairs_tried += 1;
        let (a, b) = (&s.candidates[i as usize], &g.candidates[j as usize]);
        let sa =
            *s_ok[i as usize].get_or_insert_with(|| connect(prep, a, s.fixed.is_some(), stats));
        let Some(via_a) = sa else { continue };
        let gb =
            *g_ok[j as usize].get_or_insert_with(|| connect(prep, b, g.fixed.is_some(), stats));
        let Some(via_b) = gb else { continue };
        let mut nodes = Vec::new();
        if !tables
            .path_into(a.node, b.node, &mut nodes)
            .unwrap_or(false)
        {
            continue;
        }
        let known = f64::from(tables.dist_row(a.node)[b.node as usize]);
        return Some(RoadmapPath::through(
            prep,
            (a, via_a),
            &nodes,
            (b, via_b),
            known,
        ));
    }
    None
}

/// [`roadmap_path`] without tables (a scene whose tables are still being computed): every
/// candidate's connection is certified first, then one multi-source Dijkstra over the
/// roadmap graph, from the connected start candidates (each at its estimate), finds the
/// connected goal candidate of least `estimate + distance + estimate`: the pair the
/// tables would have chosen among the connected ones (ties aside). Edges a lazy scene
/// layer left unchecked ([`crate::roadmap::LazyEdges`]) are certified when a found path
/// uses them; a blocked one is remembered and the search runs again (at most
/// [`LAZY_ROUNDS`] times).
///
/// # Complexity
/// One certified connection per candidate, then per round `O((V + E) log V)` at most (the
/// search stops once no node can lead to a better total) and a certified check per lazy
/// edge on the path.
fn searched_path(
    prep: &Prepared,
    s: &Resolved,
    g: &Resolved,
    stats: &mut PlanStats,
    term: &Termination,
) -> Option<RoadmapPath> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    #[derive(PartialEq)]
    struct Key(f32);
    impl Eq for Key {}
    impl PartialOrd for Key {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Key {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0)
        }
    }
    let connected = |r: &Resolved, stats: &mut PlanStats| -> Vec<Option<Option<Joints>>> {
        r.candidates
            .iter()
            .map(|c| connect(prep, c, r.fixed.is_some(), stats))
            .collect()
    };
    let s_ok = connected(s, stats);
    if term.should_stop() {
        stats.timed_out = true;
        return None;
    }
    let g_ok = connected(g, stats);
    let graph = prep.roadmap.graph();
    let n = graph.n();
    // Per node: the best connected goal candidate ending there.
    let mut goal_at: Vec<(f32, u32)> = vec![(f32::INFINITY, u32::MAX); n];
    let mut least_goal = f32::INFINITY;
    for (j, (c, ok)) in g.candidates.iter().zip(&g_ok).enumerate() {
        let slot = &mut goal_at[c.node as usize];
        if ok.is_some() && c.estimate < slot.0 {
            *slot = (c.estimate, j as u32);
            least_goal = least_goal.min(c.estimate);
        }
    }
    let lazy = prep.roadmap.lazy_edges();
    let mut round = 0;
    let (dist, end, nodes, i, j) = loop {
        round += 1;
        if round > LAZY_ROUNDS || term.should_stop() {
            stats.timed_out |= term.should_stop();
            return None;
        }
        let mut dist = vec![f32::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let mut source = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        for (i, (c, ok)) in s.candidates.iter().zip(&s_ok).enumerate() {
            let u = c.node as usize;
            if ok.is_some() && c.estimate < dist[u] {
                dist[u] = c.estimate;
                source[u] = i as u32;
                heap.push(Reverse((Key(c.estimate), c.node)));
            }
        }
        let mut best: (f32, u32) = (f32::INFINITY, u32::MAX);
        while let Some(Reverse((Key(d), u))) = heap.pop() {
            if d > dist[u as usize] {
                continue;
            }
            if d + least_goal >= best.0 {
                break;
            }
            let (ge, _) = goal_at[u as usize];
            if d + ge < best.0 {
                best = (d + ge, u);
            }
            for (v, w) in graph.neighbors(u) {
                let nd = d + w;
                if nd < dist[v as usize] && !lazy.known_blocked(u, v) {
                    dist[v as usize] = nd;
                    parent[v as usize] = u;
                    source[v as usize] = source[u as usize];
                    heap.push(Reverse((Key(nd), v)));
                }
            }
        }
        stats.pairs_tried += 1;
        let end = best.1;
        if end == u32::MAX {
            return None;
        }
        let mut nodes = vec![end];
        while let Some(&u) = nodes.last() {
            let p = parent[u as usize];
            if p == u32::MAX {
                break;
            }
            nodes.push(p);
        }
        nodes.reverse();
        // Lazy edges on the path are certified now; a blocked one is searched around.
        let mut usable = true;
        for w in nodes.windows(2) {
            let (ok, checked) = lazy.usable(&prep.roadmap, w[0], w[1], |qa, qb| {
                prep.checker.check_motion(qa, qb)
            });
            stats.motion_checks += u32::from(checked);
            if !ok {
                usable = false;
            }
        }
        if usable {
            let (i, j) = (
                source[end as usize] as usize,
                goal_at[end as usize].1 as usize,
            );
            break (dist, end, nodes, i, j);
        }
    };
    let (a, b) = (&s.candidates[i], &g.candidates[j]);
    let (via_a, via_b) = (s_ok[i].flatten(), g_ok[j].flatten());
    let known = f64::from(dist[end as usize] - a.estimate);
    Some(RoadmapPath::through(
        prep,
        (a, via_a),
        &nodes,
        (b, via_b),
        known,
    ))
}

/// Certifies the connection between a candidate configuration and its node: directly, or
/// (for a joint endpoint of the paper's arm family) through the IK solution at the node's
/// point on the endpoint's own approach angle and branch. `Some(via)` when connected.
fn connect(
    prep: &Prepared,
    c: &Candidate,
    own_branch: bool,
    stats: &mut PlanStats,
) -> Option<Option<Joints>> {
    let nq = prep.roadmap.node_config(c.node as usize);
    stats.motion_checks += 1;
    if max_joint_step(&c.config, nq) <= MAX_CONNECTION_STEP
        && prep.checker.check_motion(&c.config, nq)
    {
        return Some(None);
    }
    if !own_branch {
        return None;
    }
    if !prep.solver.keeps_branch() {
        return None;
    }
    let point = Point3::from(prep.roadmap.node_position(c.node as usize));
    let x = prep
        .solver
        .solve_near(point, &Constraints::default(), &c.config)
        .ok()?;
    stats.motion_checks += 2;
    let ok = prep.checker.is_valid(&x)
        && max_joint_step(&c.config, &x) <= MAX_CONNECTION_STEP
        && max_joint_step(&x, nq) <= MAX_CONNECTION_STEP
        && prep.checker.check_motion(&c.config, &x)
        && prep.checker.check_motion(&x, nq);
    ok.then_some(Some(x))
}
