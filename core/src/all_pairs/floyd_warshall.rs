//! Blocked Floyd-Warshall with next-hop maintenance.
//!
//! The matrices are copied into a tiled layout: `TILE x TILE` tiles stored contiguously,
//! tile `(I, J)` at `(I * nb + J) * TILE^2`, so a tile row-block (all tiles `(I, *)`) is one
//! contiguous chunk, and `n` is padded up to `nb * TILE` with isolated nodes. For each
//! k-block `K` (the classic three phases of blocked Floyd-Warshall):
//! 1. the diagonal tile `(K, K)` runs plain Floyd-Warshall on itself;
//! 2. the other tiles of row-block `K` relax through it (in parallel);
//! 3. every other row-block `I` (in parallel) relaxes its tile `(I, K)` through the diagonal
//!    tile, then every other tile `(I, J)` through `(I, K)` and `(K, J)`.
//!
//! The hot phase-3 kernel keeps `W` distances and hops of one output row in registers over
//! the whole `k` loop; branchless min and select let LLVM vectorise it. Hops are `u32`
//! inside (same lane width as `f32`, so one compare mask serves both selects) and narrowed
//! to the output type at the end.
//!
//! Next-hop rule: when `d[i][k] + d[k][j] < d[i][j]`, `next[i][j] = next[i][k]` (strict, so
//! ties keep the earlier path). Every tile's work is a fixed sequence of operations on
//! inputs that are final when it starts, so the result is independent of scheduling.

use rayon::prelude::*;

use super::AllPairsError;
use super::graph::Graph;
use super::table::Hop;
use crate::termination::Termination;

/// Tile edge in nodes.
pub(super) const TILE: usize = 64;
/// Register block: output-row entries the phase-3 kernel keeps in registers.
const W: usize = 16;
const TT: usize = TILE * TILE;
const NO_HOP: u32 = u32::MAX;

type TileD = [f32; TT];
type TileN = [u32; TT];

/// Computes the table of `graph`: row-major `n * n` distances and next hops.
pub(super) fn run<H: Hop>(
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
    let (mut td, mut tn) = init_tiled(graph, nb);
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
    untile(&td, n, nb, &mut dist, |x| x);
    drop(td);
    let mut next = vec![H::from_node(0); n * n];
    untile(&tn, n, nb, &mut next, |h| {
        if h == NO_HOP {
            H::SENTINEL
        } else {
            H::from_node(h)
        }
    });
    Ok((dist, next))
}

#[inline]
fn tiled_index(nb: usize, i: usize, j: usize) -> usize {
    ((i / TILE) * nb + j / TILE) * TT + (i % TILE) * TILE + j % TILE
}

/// Tiled matrices: 0 on the diagonal, edge weights and direct hops, infinity elsewhere.
fn init_tiled(graph: &Graph, nb: usize) -> (Vec<f32>, Vec<u32>) {
    let len = nb * nb * TT;
    let mut td = vec![f32::INFINITY; len];
    let mut tn = vec![NO_HOP; len];
    for i in 0..nb * TILE {
        td[tiled_index(nb, i, i)] = 0.0;
    }
    for u in 0..graph.n() as u32 {
        for &(v, w) in graph.adjacency(u) {
            let idx = tiled_index(nb, u as usize, v as usize);
            td[idx] = w;
            tn[idx] = v;
        }
    }
    (td, tn)
}

/// Copies the tiled matrix back to row-major `n * n`, converting entries with `f`.
fn untile<T: Copy + Sync, U: Send>(
    tiled: &[T],
    n: usize,
    nb: usize,
    out: &mut [U],
    f: impl Fn(T) -> U + Sync,
) {
    out.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
        for (jb, chunk) in row.chunks_mut(TILE).enumerate() {
            let start = tiled_index(nb, i, jb * TILE);
            for (o, &x) in chunk.iter_mut().zip(&tiled[start..start + TILE]) {
                *o = f(x);
            }
        }
    });
}

fn as_tile(s: &[f32]) -> &TileD {
    s.try_into().expect("tile length")
}
fn as_tile_mut(s: &mut [f32]) -> &mut TileD {
    s.try_into().expect("tile length")
}
fn as_tile_n_mut(s: &mut [u32]) -> &mut TileN {
    s.try_into().expect("tile length")
}

/// Splits a row-block (`nb` tiles) into the tiles before `kb`, tile `kb`, and those after.
fn split_tile<T>(row: &mut [T], kb: usize) -> (&mut [T], &mut [T], &mut [T]) {
    let (before, rest) = row.split_at_mut(kb * TT);
    let (tile, after) = rest.split_at_mut(TT);
    (before, tile, after)
}

/// One k-block: phases 1, 2 and 3.
fn k_block(td: &mut [f32], tn: &mut [u32], nb: usize, kb: usize) {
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
            .for_each(|(c, cn)| row_tile(as_tile_mut(c), as_tile_n_mut(cn), dd, nd));
    }

    // Phase 3 (with phase 2's column tile first) on every other row-block.
    let d_krow = &*d_krow;
    let diag = as_tile(&d_krow[kb * TT..(kb + 1) * TT]);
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
            column_tile(dc, nc, diag);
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
                let b = as_tile(&d_krow[jb * TT..(jb + 1) * TT]);
                outer_tile(as_tile_mut(c), as_tile_n_mut(cn), dc, nc, b);
            }
        });
}

/// `c[j] = min(c[j], a + b[j])`, `h[j] = hop` where it improved: the vectorised line kernel.
#[inline(always)]
fn relax_line(c: &mut [f32; TILE], h: &mut [u32; TILE], a: f32, hop: u32, b: &[f32; TILE]) {
    for ((c, h), &b) in c.iter_mut().zip(h.iter_mut()).zip(b) {
        let cand = a + b;
        let better = cand < *c;
        *c = if better { cand } else { *c };
        *h = if better { hop } else { *h };
    }
}

fn rows_mut(t: &mut TileD) -> &mut [[f32; TILE]; TILE] {
    let (rows, rest) = t.as_chunks_mut::<TILE>();
    debug_assert!(rest.is_empty());
    rows.try_into().expect("tile rows")
}
fn rows_n_mut(t: &mut TileN) -> &mut [[u32; TILE]; TILE] {
    let (rows, rest) = t.as_chunks_mut::<TILE>();
    debug_assert!(rest.is_empty());
    rows.try_into().expect("tile rows")
}
fn rows(t: &TileD) -> &[[f32; TILE]; TILE] {
    let (rows, _) = t.as_chunks::<TILE>();
    rows.try_into().expect("tile rows")
}
fn rows_n(t: &TileN) -> &[[u32; TILE]; TILE] {
    let (rows, _) = t.as_chunks::<TILE>();
    rows.try_into().expect("tile rows")
}

/// Phase 1: plain Floyd-Warshall inside the diagonal tile. Row `k` and column `k` do not
/// change at step `k` (the diagonal is 0 and the update strict), so row `k` is copied once.
fn diagonal(td: &mut TileD, tn: &mut TileN) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    for k in 0..TILE {
        let ck = c[k];
        for i in 0..TILE {
            let (a, hop) = (c[i][k], h[i][k]);
            if a != f32::INFINITY {
                relax_line(&mut c[i], &mut h[i], a, hop, &ck);
            }
        }
    }
}

/// Phase 2, row-block `K`: `c[i][j] = min(c[i][j], diag[i][k] + c[k][j])`, hop from the
/// diagonal tile. Row `k` of `c` does not change at step `k`.
fn row_tile(td: &mut TileD, tn: &mut TileN, diag: &TileD, diag_n: &TileN) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    let (a, ah) = (rows(diag), rows_n(diag_n));
    for k in 0..TILE {
        let ck = c[k];
        for i in 0..TILE {
            if a[i][k] != f32::INFINITY {
                relax_line(&mut c[i], &mut h[i], a[i][k], ah[i][k], &ck);
            }
        }
    }
}

/// Phase 2, column-block `K`: `c[i][j] = min(c[i][j], c[i][k] + diag[k][j])`, hop from `c`
/// itself. Rows are independent, so each runs its whole `k` loop in turn; `c[i][k]` does
/// not change at step `k`.
fn column_tile(td: &mut TileD, tn: &mut TileN, diag: &TileD) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    let b = rows(diag);
    for (ci, hi) in c.iter_mut().zip(h.iter_mut()) {
        for (k, bk) in b.iter().enumerate() {
            let (a, hop) = (ci[k], hi[k]);
            if a != f32::INFINITY {
                relax_line(ci, hi, a, hop, bk);
            }
        }
    }
}

/// Phase 3: `c[i][j] = min(c[i][j], a[i][k] + b[k][j])`, hop `a_n[i][k]`, with `a` and `b`
/// final. `W` entries of a row of `c` stay in registers for the whole `k` loop.
fn outer_tile(td: &mut TileD, tn: &mut TileN, ad: &TileD, an: &TileN, bd: &TileD) {
    let (c, h) = (rows_mut(td), rows_n_mut(tn));
    let (a, ah, b) = (rows(ad), rows_n(an), rows(bd));
    for ((ci, hi), (ai, ahi)) in c.iter_mut().zip(h.iter_mut()).zip(a.iter().zip(ah)) {
        for jc in 0..TILE / W {
            let cw: &mut [f32; W] = (&mut ci[jc * W..jc * W + W]).try_into().expect("W");
            let hw: &mut [u32; W] = (&mut hi[jc * W..jc * W + W]).try_into().expect("W");
            let mut d = *cw;
            let mut hh = *hw;
            for ((bk, &aik), &hop) in b.iter().zip(ai).zip(ahi) {
                let bw: &[f32; W] = bk[jc * W..jc * W + W].try_into().expect("W");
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
