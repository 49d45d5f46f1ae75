//! Insertion order: a biased randomised insertion order (BRIO) whose rounds are each sorted
//! along a 3-D Hilbert curve.
//!
//! Randomising the rounds keeps the expected O(n log n) bound of randomised incremental
//! construction; sorting each round along a space-filling curve makes consecutive points
//! close, so the point-location walk from the previous insertion is a few steps long and the
//! working set stays in cache.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Most bits per axis of the Hilbert grid (3 * 21 = 63 bits of key).
const MAX_BITS: u32 = 21;
/// Rounds smaller than this are not split further.
const MIN_ROUND: usize = 64;

/// Spreads the low 21 bits of `v` so that bit `i` lands on bit `3 i`.
fn spread3(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Position of grid cell `x` (each coordinate below `2^bits`) along the Hilbert curve
/// (Skilling's transpose algorithm, "Programming the Hilbert curve", 2004).
pub(crate) fn hilbert_key(mut x: [u32; 3], bits: u32) -> u64 {
    let m = 1u32 << (bits - 1);
    // Inverse undo of excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for xi in &mut x {
        *xi ^= t;
    }
    // The transposed form interleaves as x0 (most significant), x1, x2.
    (spread3(x[0]) << 2) | (spread3(x[1]) << 1) | spread3(x[2])
}

/// The insertion order of `points` (indices), deterministic for a given `seed`.
///
/// Rounds: the last holds the last half of a random permutation, the one before it a
/// quarter, and so on down to [`MIN_ROUND`] points; each round is Hilbert-sorted.
pub(crate) fn brio_order(points: &[[f64; 3]], seed: u64) -> Vec<u32> {
    let n = points.len();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    // About 16 n^(1/3) cells per axis: fine enough that only close points share a cell
    // even in clusters, coarse enough to keep the key computation cheap.
    let bits = ((usize::BITS - n.leading_zeros()).div_ceil(3) + 4).min(MAX_BITS);
    let cells = f64::from((1u32 << bits) - 1);
    let scale = if extent > 0.0 { cells / extent } else { 0.0 };
    let cell = |v: f64, k: usize| -> u32 { ((v - lo[k]) * scale).clamp(0.0, cells) as u32 };

    let mut order: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = hilbert_key([cell(p[0], 0), cell(p[1], 1), cell(p[2], 2)], bits);
            (key, i as u32)
        })
        .collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut end = n;
    while end > 0 {
        let start = if end > MIN_ROUND { end / 2 } else { 0 };
        order[start..end].sort_unstable_by_key(|&(k, _)| k);
        end = start;
    }
    order.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_curve_visits_neighbouring_cells() {
        for bits in 1..=4u32 {
            let side = 1u32 << bits;
            let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
            for x in 0..side {
                for y in 0..side {
                    for z in 0..side {
                        cells.push((hilbert_key([x, y, z], bits), [x, y, z]));
                    }
                }
            }
            cells.sort_unstable();
            for (i, c) in cells.iter().enumerate() {
                assert_eq!(c.0, i as u64, "keys are a bijection onto 0..side^3");
            }
            for w in cells.windows(2) {
                let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
                assert_eq!(d, 1, "bits {bits}: {:?} -> {:?}", w[0].1, w[1].1);
            }
        }
    }

    #[test]
    fn brio_order_is_a_deterministic_permutation() {
        let pts: Vec<[f64; 3]> = (0..1000)
            .map(|i| {
                let f = f64::from(i);
                [(f * 0.37).sin(), (f * 0.11).cos(), (f * 0.73).sin()]
            })
            .collect();
        let a = brio_order(&pts, 7);
        assert_eq!(a, brio_order(&pts, 7));
        let mut s = a.clone();
        s.sort_unstable();
        assert_eq!(s, (0..1000).collect::<Vec<u32>>());
        // Identical points and a single point are fine too.
        assert_eq!(brio_order(&[[1.0; 3]; 3], 1).len(), 3);
        assert_eq!(brio_order(&[], 1).len(), 0);
    }
}
