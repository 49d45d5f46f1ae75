//! Blocked Floyd-Warshall with next-hop maintenance.
//!
//! Nodes are renumbered in a nested-dissection order ([`dissection_order`]) and the matrices
//! copied into a tiled layout: `TILE x TILE` tiles stored contiguously,
//! tile `(I, J)` at `(I * nb + J) * TILE^2`, so a tile row-block (all tiles `(I, *)`) is one
//! contiguous chunk, and `n` is padded up to `nb * TILE` with isolated nodes. For each
//! k-block `K` (the classic three phases of blocked Floyd-Warshall):
//! 1. the diagonal tile `(K, K)` runs plain Floyd-Warshall on itself;
//! 2. the other tiles of row-block `K` relax through it (in parallel): `C = D (x) C`, the
//!    min-plus product with the closed diagonal tile `D` (see [`k_block`]);
//! 3. every other row-block `I` (in parallel) relaxes its tile `(I, K)` through `D`
//!    (`C = C (x) D`), then every other tile `(I, J)` through `(I, K)` and `(K, J)`.
//!
//! Phases 2 and 3 are min-plus tile products computed by one kernel ([`product_tile`]) that
//! keeps `W` distances and hops of one output row in registers over the whole `k` loop;
//! branchless min and select let LLVM vectorise it (SSE2 on the default x86-64 target).
//! It skips every `k` whose `a[i][k]` is infinite or whose `b` row is all infinite, and
//! whole tiles whose `b` is all infinite: with the dissection order, most of the `n^3` work
//! on a sparse graph. Hops inside are `u16` up to 65,535 nodes (`u32` beyond), renumbered back
//! to node ids when the table is copied out.
//!
//! Next-hop rule: when `d[i][k] + d[k][j] < d[i][j]`, `next[i][j] = next[i][k]` (strict, so
//! ties keep the earlier path). Every tile's work is a fixed sequence of operations on
//! inputs that are final when it starts, so the result is independent of scheduling.

use rayon::prelude::*;

use super::AllPairsError;
use super::graph::Graph;
use super::table::{Hop, NextHop};
use crate::termination::Termination;

/// Tile edge in nodes.
pub(super) const TILE: usize = 64;
/// Register block: output-row entries the product kernel keeps in registers.
const W: usize = 16;
const TT: usize = TILE * TILE;

type TileD = [f32; TT];
type TileN<T> = [T; TT];

/// Computes the table of `graph`: row-major `n * n` distances and next hops.
pub(super) fn run<H: Hop>(
    graph: &Graph,
    term: &Termination,
) -> Result<(Vec<f32>, Vec<H>), AllPairsError> {
    // The tiles hold hops as narrow as the graph allows (a u16 select costs fewer
    // instructions per f32 lane than a u32 one), whatever the output width.
    if graph.n() <= NextHop::U16_MAX_NODES {
        run_with::<H, u16>(graph, term)
    } else {
        run_with::<H, u32>(graph, term)
    }
}

/// [`run`] with tile hops of type `T` (new ids, in dissection order).
fn run_with<H: Hop, T: Hop>(
    graph: &Graph,
    term: &Termination,
) -> Result<(Vec<f32>, Vec<H>), AllPairsError> {
    let n = graph.n();
    if n == 0 {
        return Ok((Vec::new(), Vec::new()));
    }
    if term.should_stop() {
        return Err(AllPairsError::Cancelled);
    }
    let nb = n.div_ceil(TILE);
    let order = dissection_order(graph);
    let mut rank = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        rank[old as usize] = new as u32;
    }
    let (mut td, mut tn) = init_tiled::<T>(graph, nb, &rank);
    for kb in 0..nb {
        if term.should_stop() {
            return Err(AllPairsError::Cancelled);
        }
        k_block(&mut td, &mut tn, nb, kb);
    }
    if term.should_stop() {
        return Err(AllPairsError::Cancelled);
    }
    let mut dist = vec![0.0f32; n * n];
    untile(&td, nb, &rank, &mut dist, |x| x);
    drop(td);
    let mut next = vec![H::from_node(0); n * n];
    untile(&tn, nb, &rank, &mut next, |h| {
        if h == T::SENTINEL {
            H::SENTINEL
        } else {
            H::from_node(order[h.node() as usize])
        }
    });
    Ok((dist, next))
}

/// Regions at most this large are not dissected further.
const DISSECT_LEAF: usize = 48;

/// The order (new id -> node) in which Floyd-Warshall numbers the nodes: a nested
/// dissection (George's automatic nested dissection on breadth-first level structures).
///
/// A region is split by the median level `S` of a breadth-first search from a
/// pseudo-peripheral node: no edge joins the levels before `S` to those after it, so the
/// region is ordered as (levels before, dissected), (levels after, dissected), then `S`.
///
/// Why: after Floyd-Warshall has processed a set `P` of nodes, `d[i][j]` is finite only if
/// `i` and `j` touch the same connected piece of `P`. Processing the small pieces of a
/// dissection first keeps most of the matrix infinite until the separators come last, and
/// the product kernel skips infinite work (on the sparse benchmark graphs about 4x less
/// work than the identity order).
fn dissection_order(graph: &Graph) -> Vec<u32> {
    let n = graph.n();
    let mut order = Vec::with_capacity(n);
    // region[v]: the id of the region v currently belongs to; mark[v]: BFS stamp.
    let mut region = vec![0u32; n];
    let mut mark = vec![0u32; n];
    let mut stamp = 0u32;
    let mut next_region = 1u32;
    let mut levels = Vec::new();
    let mut bfs_out = Vec::new();

    enum Task {
        Dissect(Vec<u32>),
        Emit(Vec<u32>),
    }
    let mut tasks = vec![Task::Dissect((0..n as u32).collect())];
    while let Some(task) = tasks.pop() {
        let nodes = match task {
            Task::Emit(nodes) => {
                order.extend(nodes);
                continue;
            }
            Task::Dissect(nodes) => nodes,
        };
        if nodes.len() <= DISSECT_LEAF {
            order.extend(nodes);
            continue;
        }
        let id = next_region;
        next_region += 1;
        for &v in &nodes {
            region[v as usize] = id;
        }
        // Level structure of the region's first component, rooted at a pseudo-peripheral
        // node (the last node reached from the component's first node).
        stamp += 1;
        level_bfs(
            graph,
            nodes[0],
            &region,
            id,
            &mut mark,
            stamp,
            &mut bfs_out,
            &mut levels,
        );
        let far = *bfs_out.last().expect("root");
        stamp += 1;
        level_bfs(
            graph,
            far,
            &region,
            id,
            &mut mark,
            stamp,
            &mut bfs_out,
            &mut levels,
        );
        if bfs_out.len() < nodes.len() {
            // Disconnected region: its first component and the rest are independent.
            let rest: Vec<u32> = nodes
                .iter()
                .copied()
                .filter(|&v| mark[v as usize] != stamp)
                .collect();
            tasks.push(Task::Dissect(rest));
            tasks.push(Task::Dissect(std::mem::take(&mut bfs_out)));
            continue;
        }
        // levels[l] = start of level l in bfs_out; split at the level holding the median.
        let len = bfs_out.len();
        let level_end = |l: usize| levels.get(l + 1).copied().unwrap_or(len);
        let median = levels.partition_point(|&start| start <= len / 2) - 1;
        // The smallest level whose split leaves at least a third on each side, else the
        // median level.
        let l = (0..levels.len())
            .filter(|&l| levels[l] >= len / 3 && len - level_end(l) >= len / 3)
            .min_by_key(|&l| (level_end(l) - levels[l], l))
            .unwrap_or(median);
        let (s_start, s_end) = (levels[l], level_end(l));
        let before = bfs_out[..s_start].to_vec();
        let sep = bfs_out[s_start..s_end].to_vec();
        let after = bfs_out[s_end..].to_vec();
        tasks.push(Task::Emit(sep));
        tasks.push(Task::Dissect(after));
        tasks.push(Task::Dissect(before));
    }
    debug_assert_eq!(order.len(), n);
    order
}

/// Breadth-first search from `root` inside region `id`: `out` gets the nodes in visiting
/// order (neighbours by increasing id), `levels[l]` the index in `out` where level `l`
/// starts. Marks visited nodes with `stamp`.
#[allow(clippy::too_many_arguments)]
fn level_bfs(
    graph: &Graph,
    root: u32,
    region: &[u32],
    id: u32,
    mark: &mut [u32],
    stamp: u32,
    out: &mut Vec<u32>,
    levels: &mut Vec<usize>,
) {
    out.clear();
    levels.clear();
    mark[root as usize] = stamp;
    out.push(root);
    let mut head = 0;
    while head < out.len() {
        levels.push(head);
        let level_end = out.len();
        while head < level_end {
            let u = out[head];
            head += 1;
            for &(v, _) in graph.adjacency(u) {
                let vi = v as usize;
                if region[vi] == id && mark[vi] != stamp {
                    mark[vi] = stamp;
                    out.push(v);
                }
            }
        }
    }
}

#[inline]
fn tiled_index(nb: usize, i: usize, j: usize) -> usize {
    ((i / TILE) * nb + j / TILE) * TT + (i % TILE) * TILE + j % TILE
}

/// Tiled matrices: 0 on the diagonal, edge weights and direct hops, infinity elsewhere.
fn init_tiled<T: Hop>(graph: &Graph, nb: usize, rank: &[u32]) -> (Vec<f32>, Vec<T>) {
    let len = nb * nb * TT;
    let mut td = vec![f32::INFINITY; len];
    let mut tn = vec![T::SENTINEL; len];
    for i in 0..nb * TILE {
        td[tiled_index(nb, i, i)] = 0.0;
    }
    for u in 0..graph.n() as u32 {
        let ru = rank[u as usize] as usize;
        for &(v, w) in graph.adjacency(u) {
            let rv = rank[v as usize];
            let idx = tiled_index(nb, ru, rv as usize);
            td[idx] = w;
            tn[idx] = T::from_node(rv);
        }
    }
    (td, tn)
}

/// Copies the tiled matrix (in dissection order) back to row-major `n * n` in node order,
/// converting entries with `f`.
fn untile<T: Copy + Sync, U: Send>(
    tiled: &[T],
    nb: usize,
    rank: &[u32],
    out: &mut [U],
    f: impl Fn(T) -> U + Sync,
) {
    out.par_chunks_mut(rank.len())
        .zip(rank.par_iter())
        .for_each(|(row, &ri)| {
            let ri = ri as usize;
            let base = (ri / TILE) * nb * TT + (ri % TILE) * TILE;
            for (o, &rj) in row.iter_mut().zip(rank) {
                let rj = rj as usize;
                *o = f(tiled[base + (rj / TILE) * TT + rj % TILE]);
            }
        });
}

fn as_tile(s: &[f32]) -> &TileD {
    s.try_into().expect("tile length")
}
fn as_tile_mut(s: &mut [f32]) -> &mut TileD {
    s.try_into().expect("tile length")
}
fn as_tile_n<T>(s: &[T]) -> &TileN<T> {
    s.try_into().expect("tile length")
}
fn as_tile_n_mut<T>(s: &mut [T]) -> &mut TileN<T> {
    s.try_into().expect("tile length")
}

/// Splits a row-block (`nb` tiles) into the tiles before `kb`, tile `kb`, and those after.
fn split_tile<X>(row: &mut [X], kb: usize) -> (&mut [X], &mut [X], &mut [X]) {
    let (before, rest) = row.split_at_mut(kb * TT);
    let (tile, after) = rest.split_at_mut(TT);
    (before, tile, after)
}

/// One k-block: phases 1, 2 and 3.
///
/// Phase 2 uses the closed diagonal tile `D` (after phase 1, `D` holds the shortest paths
/// inside block `K`): a path leaving block `K` splits at its last (row tiles) or first
/// (column tiles) block-`K` node, so `C = D (x) C` and `C = C (x) D` in the min-plus
/// product, computed from a copy of `C` by the same kernel as phase 3.
fn k_block<T: Hop>(td: &mut [f32], tn: &mut [T], nb: usize, kb: usize) {
    let row_len = nb * TT;
    let (d_before, d_rest) = td.split_at_mut(kb * row_len);
    let (d_krow, d_after) = d_rest.split_at_mut(row_len);
    let (n_before, n_rest) = tn.split_at_mut(kb * row_len);
    let (n_krow, n_after) = n_rest.split_at_mut(row_len);

    // Phases 1 and 2 on row-block K.
    {
        let (dl, dd, dr) = split_tile(d_krow, kb);
        let (nl, nd, nr) = split_tile(n_krow, kb);
        let (dd, nd) = (as_tile_mut(dd), as_tile_n_mut(nd));
        diagonal(dd, nd);
        let (dd, nd) = (&*dd, &*nd);
        dl.par_chunks_exact_mut(TT)
            .chain(dr.par_chunks_exact_mut(TT))
            .zip(
                nl.par_chunks_exact_mut(TT)
                    .chain(nr.par_chunks_exact_mut(TT)),
            )
            .for_each(|(c, cn)| {
                let b = c.to_vec();
                let b = as_tile(&b);
                let live = finite_rows(b);
                product_tile(as_tile_mut(c), as_tile_n_mut(cn), dd, nd, b, live);
            });
    }

    // Phase 2's column tile, then phase 3, on every other row-block.
    let d_krow = &*d_krow;
    let diag = as_tile(&d_krow[kb * TT..(kb + 1) * TT]);
    let live_rows: Vec<u64> = d_krow
        .chunks_exact(TT)
        .map(|t| finite_rows(as_tile(t)))
        .collect();
    d_before
        .par_chunks_exact_mut(row_len)
        .chain(d_after.par_chunks_exact_mut(row_len))
        .zip(
            n_before
                .par_chunks_exact_mut(row_len)
                .chain(n_after.par_chunks_exact_mut(row_len)),
        )
        .for_each(|(drow, nrow)| {
            let (dl, dc, dr) = split_tile(drow, kb);
            let (nl, nc, nr) = split_tile(nrow, kb);
            let (dc, nc) = (as_tile_mut(dc), as_tile_n_mut(nc));
            let (ad, an) = (dc.to_vec(), nc.to_vec());
            product_tile(dc, nc, as_tile(&ad), as_tile_n(&an), diag, live_rows[kb]);
            if finite_rows(dc) == 0 {
                return; // nothing in row-block I reaches block K yet
            }
            let (dc, nc) = (&*dc, &*nc);
            let tiles = dl
                .chunks_exact_mut(TT)
                .zip(nl.chunks_exact_mut(TT))
                .enumerate()
                .chain(
                    dr.chunks_exact_mut(TT)
                        .zip(nr.chunks_exact_mut(TT))
                        .enumerate()
                        .map(|(j, t)| (j + kb + 1, t)),
                );
            for (jb, (c, cn)) in tiles {
                if live_rows[jb] != 0 {
                    let b = as_tile(&d_krow[jb * TT..(jb + 1) * TT]);
                    product_tile(as_tile_mut(c), as_tile_n_mut(cn), dc, nc, b, live_rows[jb]);
                }
            }
        });
}

/// Bit `k` set iff row `k` of the tile has a finite entry.
fn finite_rows(t: &TileD) -> u64 {
    const { assert!(TILE <= 64) };
    rows(t).iter().enumerate().fold(0, |mask, (k, row)| {
        mask | (u64::from(row.iter().any(|&x| x != f32::INFINITY)) << k)
    })
}

/// Phase 1: plain Floyd-Warshall inside the diagonal tile: for each `k` in order,
/// `c[i][j] = min(c[i][j], c[i][k] + c[k][j])`, hop `h[i][k]`. Row `k` and column `k` do
/// not change at step `k` (the diagonal is 0 and the update strict), so row `k` is copied.
fn diagonal<T: Hop>(td: &mut TileD, tn: &mut TileN<T>) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    for k in 0..TILE {
        let ck = c[k];
        for (ci, hi) in c.iter_mut().zip(h.iter_mut()) {
            let (a, hop) = (ci[k], hi[k]);
            if a == f32::INFINITY {
                continue;
            }
            for ((c, h), &b) in ci.iter_mut().zip(hi.iter_mut()).zip(&ck) {
                let cand = a + b;
                let better = cand < *c;
                *c = if better { cand } else { *c };
                *h = if better { hop } else { *h };
            }
        }
    }
}

fn rows_mut(t: &mut TileD) -> &mut [[f32; TILE]; TILE] {
    let (rows, rest) = t.as_chunks_mut::<TILE>();
    debug_assert!(rest.is_empty());
    rows.try_into().expect("tile rows")
}
fn rows_n_mut<T>(t: &mut TileN<T>) -> &mut [[T; TILE]; TILE] {
    let (rows, rest) = t.as_chunks_mut::<TILE>();
    debug_assert!(rest.is_empty());
    rows.try_into().expect("tile rows")
}
fn rows(t: &TileD) -> &[[f32; TILE]; TILE] {
    let (rows, _) = t.as_chunks::<TILE>();
    rows.try_into().expect("tile rows")
}
fn rows_n<T>(t: &TileN<T>) -> &[[T; TILE]; TILE] {
    let (rows, _) = t.as_chunks::<TILE>();
    rows.try_into().expect("tile rows")
}

/// The min-plus product update `c[i][j] = min(c[i][j], a[i][k] + b[k][j])` over `k` in
/// order, hop `a_n[i][k]` where it improves (strictly), for `a`, `b` not aliasing `c`;
/// `b_live` has bit `k` set iff row `k` of `b` has a finite entry. `W` entries of a row of
/// `c` stay in registers for the whole `k` loop.
fn product_tile<T: Hop>(
    td: &mut TileD,
    tn: &mut TileN<T>,
    ad: &TileD,
    an: &TileN<T>,
    bd: &TileD,
    b_live: u64,
) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    let (a, ah, b) = (rows(ad), rows_n(an), rows(bd));
    for ((ci, hi), (ai, ahi)) in c.iter_mut().zip(h.iter_mut()).zip(a.iter().zip(ah)) {
        // The k with a finite a[i][k] and a finite entry in b[k]: others cannot improve
        // anything. Sparse graphs (in dissection order) keep most of the matrix infinite for
        // much of the run, so this skips most of the work, without a mispredicted branch
        // per k.
        let mut ks = [0u8; TILE];
        let mut nk = 0;
        for (k, &aik) in ai.iter().enumerate() {
            ks[nk & (TILE - 1)] = k as u8;
            nk += usize::from(aik != f32::INFINITY && (b_live >> k) & 1 == 1);
        }
        if nk == 0 {
            continue;
        }
        let ks = &ks[..nk];
        for jc in 0..TILE / W {
            let cw: &mut [f32; W] = (&mut ci[jc * W..jc * W + W]).try_into().expect("W");
            let hw: &mut [T; W] = (&mut hi[jc * W..jc * W + W]).try_into().expect("W");
            let mut d = *cw;
            let mut hh = *hw;
            for &k in ks {
                let k = usize::from(k) & (TILE - 1);
                let (aik, hop) = (ai[k], ahi[k]);
                let bw: &[f32; W] = b[k][jc * W..jc * W + W].try_into().expect("W");
                for l in 0..W {
                    let cand = aik + bw[l];
                    let better = cand < d[l];
                    d[l] = if better { cand } else { d[l] };
                    hh[l] = if better { hop } else { hh[l] };
                }
            }
            *cw = d;
            *hw = hh;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::all_pairs::dijkstra;

    /// The `u32` tile hops used above 65,535 nodes, forced on a small graph.
    #[test]
    fn wide_tile_hops_give_the_same_table() {
        let edges: Vec<_> = (0..300u32)
            .flat_map(|i| {
                [
                    (i, (i * 7 + 1) % 300, 1.0 + (i % 5) as f32),
                    (i, (i + 1) % 300, 2.5),
                ]
            })
            .filter(|&(u, v, _)| u != v)
            .collect();
        let g = Graph::from_edges(300, &edges).unwrap();
        let never = Termination::never();
        let narrow = run_with::<u32, u16>(&g, &never).unwrap();
        let wide = run_with::<u32, u32>(&g, &never).unwrap();
        assert_eq!(narrow, wide);
        let mut dist = vec![0.0; 300 * 300];
        let mut next = vec![0u32; 300 * 300];
        dijkstra::fill(&g, &never, &mut dist, &mut next).unwrap();
        for (a, b) in dist.iter().zip(&wide.0) {
            assert!((a - b).abs() <= 1e-5 * a.max(*b));
        }
    }

    #[test]
    fn dissection_order_is_a_permutation() {
        for (n, edges) in [
            (0usize, vec![]),
            (5, vec![]),
            (
                200,
                (0..199u32).map(|i| (i, i + 1, 1.0)).collect::<Vec<_>>(),
            ),
            (
                300,
                (0..150u32)
                    .flat_map(|i| {
                        [
                            (i, (i * 13 + 5) % 150, 1.0),
                            (150 + i, 150 + (i * 7 + 3) % 150, 1.0),
                        ]
                    })
                    .filter(|&(u, v, _)| u != v)
                    .collect(),
            ),
        ] {
            let g = Graph::from_edges(n, &edges).unwrap();
            let mut order = dissection_order(&g);
            order.sort_unstable();
            assert_eq!(order, (0..n as u32).collect::<Vec<_>>());
        }
    }
}
