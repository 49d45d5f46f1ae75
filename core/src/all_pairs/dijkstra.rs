//! Dijkstra from every source: one row of the table per source, parallel over sources.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::AllPairsError;
use super::graph::Graph;
use super::table::Hop;
use crate::termination::Termination;

/// Fills `dist` and `next` (each `n * n`, any prior content) with the all-pairs table of
/// `graph`, one row per source, rows spread over the current rayon pool.
///
/// Each row depends only on the graph, so the result does not depend on the thread count.
/// `term` is checked before every source.
pub(super) fn fill<H: Hop>(
    graph: &Graph,
    term: &Termination,
    dist: &mut [f32],
    next: &mut [H],
) -> Result<(), AllPairsError> {
    let n = graph.n();
    if n == 0 {
        return Ok(());
    }
    dist.par_chunks_mut(n)
        .zip(next.par_chunks_mut(n))
        .enumerate()
        .try_for_each_init(BinaryHeap::new, |heap, (s, (drow, nrow))| {
            if term.should_stop() {
                return Err(AllPairsError::Cancelled);
            }
            single_source(graph, s as u32, drow, nrow, heap);
            Ok(())
        })
}

/// Dijkstra from `s`: `drow[t]` the distance, `nrow[t]` the first hop of the shortest-path
/// tree towards `t` (sentinel for `s` and unreachable nodes).
///
/// Heap entries pack `(distance bits, node)` into one `u64`: non-negative `f32`s order like
/// their bit patterns, so nodes are settled in `(distance, node id)` order, a total order
/// that makes the tree (and so the row) deterministic. Stale entries are skipped on pop.
fn single_source<H: Hop>(
    graph: &Graph,
    s: u32,
    drow: &mut [f32],
    nrow: &mut [H],
    heap: &mut BinaryHeap<Reverse<u64>>,
) {
    drow.fill(f32::INFINITY);
    nrow.fill(H::SENTINEL);
    heap.clear();
    drow[s as usize] = 0.0;
    heap.push(Reverse(u64::from(s)));
    while let Some(Reverse(key)) = heap.pop() {
        let u = key as u32;
        let du = f32::from_bits((key >> 32) as u32);
        if du > drow[u as usize] {
            continue;
        }
        let hop_u = nrow[u as usize];
        for &(v, w) in graph.adjacency(u) {
            let nd = du + w;
            let dv = &mut drow[v as usize];
            if nd < *dv {
                *dv = nd;
                nrow[v as usize] = if u == s { H::from_node(v) } else { hop_u };
                heap.push(Reverse((u64::from(nd.to_bits()) << 32) | u64::from(v)));
            }
        }
    }
}
