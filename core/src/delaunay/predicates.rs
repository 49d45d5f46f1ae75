//! Every geometric predicate the tetrahedraliser evaluates, in one place.
//!
//! All of them are exact: they wrap Shewchuk's adaptive-precision `orient3d`, `insphere` and
//! `orient2d` from the `robust` crate and only ever look at the *sign* of the result. On top of
//! the exact in-sphere test sits a symbolic perturbation ([`in_sphere_sos`]) that resolves
//! every cospherical tie consistently, so the algorithm never sees a degenerate case.
//!
//! # Sign convention
//! [`orient`]`(a, b, c, d)` is robust's `orient3d`: the determinant
//! `det[a - d; b - d; c - d]`, which equals `-((b - a) x (c - a)) . (d - a)`. It is positive
//! when `d` lies *below* the plane through `a, b, c`, "below" meaning the side from which
//! `a, b, c` appear clockwise. A tetrahedron `[a, b, c, d]` is *positively oriented* when
//! `orient(a, b, c, d) > 0`; every tetrahedron of a
//! [`Tetrahedralization`](super::Tetrahedralization) is.

use robust::{Coord, Coord3D};

#[inline(always)]
fn c3(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact `orient3d(a, b, c, d)` (see the module docs for the sign); only its sign is meaningful.
#[inline]
pub(crate) fn orient(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> f64 {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Exact orientation of four points given as an array (convenience for code that
/// substitutes one vertex of a tetrahedron).
#[inline]
pub(crate) fn orient4(p: [&[f64; 3]; 4]) -> f64 {
    orient(p[0], p[1], p[2], p[3])
}

/// Exact `insphere(a, b, c, d, e)`: positive when `e` is strictly inside the sphere through the
/// positively oriented tetrahedron `a, b, c, d`, negative outside, zero when cospherical.
#[inline]
pub(crate) fn in_sphere(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    d: &[f64; 3],
    e: &[f64; 3],
) -> f64 {
    robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))
}

/// Whether point `q` is inside the circumsphere of the positively oriented tetrahedron `v`,
/// with cospherical ties broken by a symbolic perturbation.
///
/// `rank[i]` is point `i`'s symbolic rank (distinct for distinct points; the tetrahedraliser
/// uses the insertion position). The perturbation lifts every point `i` to
/// `|p_i|^2 + eps^(K - rank[i])` for an infinitesimal `eps`: a point with a larger rank is
/// lifted by an infinitely larger amount. This is the
/// Delaunay triangulation of a set of infinitesimally weighted points, which is unique and
/// contains no flat tetrahedron. Expanding the 5x5 lifted determinant in the perturbed
/// column, the sign of a tie is decided by the highest-index point whose cofactor is not
/// zero:
/// - if that point is `q` itself, raising its lift pushes it outside the sphere;
/// - if it is vertex `v[k]`, raising that vertex's lift raises the sphere's "lid" by
///   `lambda_k(q)` (the barycentric coordinate of `q` for vertex `k`), so `q` is inside
///   exactly when `lambda_k(q) > 0`, i.e. when the tetrahedron with `v[k]` replaced by `q`
///   is positively oriented. When that orientation is zero the next point decides.
///
/// `q`'s own cofactor is the tetrahedron's (non-zero) orientation, so the loop always ends.
/// Ranks must be distinct and `q` must not coincide with a vertex.
#[inline]
pub(crate) fn in_sphere_sos(pts: &[[f64; 3]], rank: &[u32], v: [u32; 4], q: u32) -> bool {
    let p = [
        &pts[v[0] as usize],
        &pts[v[1] as usize],
        &pts[v[2] as usize],
        &pts[v[3] as usize],
    ];
    let e = &pts[q as usize];
    let s = in_sphere(p[0], p[1], p[2], p[3], e);
    if s != 0.0 {
        return s > 0.0;
    }
    in_sphere_tie(p, v.map(|i| rank[i as usize]), e, rank[q as usize])
}

#[cold]
fn in_sphere_tie(p: [&[f64; 3]; 4], r: [u32; 4], e: &[f64; 3], rq: u32) -> bool {
    // (rank, slot): slot 4 is the query point.
    let mut order = [(r[0], 0usize), (r[1], 1), (r[2], 2), (r[3], 3), (rq, 4)];
    order.sort_unstable_by_key(|&(r, _)| std::cmp::Reverse(r));
    for &(_, slot) in &order {
        if slot == 4 {
            return false;
        }
        let mut t = p;
        t[slot] = e;
        let o = orient4(t);
        if o != 0.0 {
            return o > 0.0;
        }
    }
    // Unreachable for a non-flat tetrahedron: q's cofactor is its orientation.
    false
}

/// Whether three points are exactly collinear (all three coordinate-plane projections are).
pub(crate) fn collinear(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    let proj = |p: &[f64; 3], i: usize, j: usize| Coord { x: p[i], y: p[j] };
    [(0, 1), (1, 2), (0, 2)]
        .iter()
        .all(|&(i, j)| robust::orient2d(proj(a, i, j), proj(b, i, j), proj(c, i, j)) == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact integer determinant (Bareiss fraction-free elimination).
    fn det_i128<const N: usize>(mut m: [[i128; N]; N]) -> i128 {
        let mut sign = 1;
        let mut prev = 1i128;
        for k in 0..N {
            if m[k][k] == 0 {
                let Some(r) = (k + 1..N).find(|&r| m[r][k] != 0) else {
                    return 0;
                };
                m.swap(k, r);
                sign = -sign;
            }
            for i in k + 1..N {
                for j in k + 1..N {
                    m[i][j] = (m[i][j] * m[k][k] - m[i][k] * m[k][j]) / prev;
                }
            }
            prev = m[k][k];
        }
        sign * m[N - 1][N - 1]
    }

    fn orient_i(p: [[i64; 3]; 4]) -> i128 {
        // det[a - d; b - d; c - d]
        let d = p[3];
        let mut m = [[0i128; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] = (p[r][c] - d[c]) as i128;
            }
        }
        det_i128(m)
    }

    fn f(p: [i64; 3]) -> [f64; 3] {
        [p[0] as f64, p[1] as f64, p[2] as f64]
    }

    /// Integer points on the sphere x^2 + y^2 + z^2 = 25 (many exact cospherical 5-tuples).
    fn sphere_points() -> Vec<[i64; 3]> {
        let mut v = Vec::new();
        for x in -5i64..=5 {
            for y in -5i64..=5 {
                for z in -5i64..=5 {
                    if x * x + y * y + z * z == 25 {
                        v.push([x, y, z]);
                    }
                }
            }
        }
        v
    }

    #[test]
    fn orient_sign_convention_is_documented_one() {
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let y = [0.0, 1.0, 0.0];
        // d below the plane z = 0 (a, b, c counterclockwise seen from above).
        assert!(orient(&o, &x, &y, &[0.0, 0.0, -1.0]) > 0.0);
        assert!(orient(&o, &x, &y, &[0.0, 0.0, 1.0]) < 0.0);
        assert_eq!(orient(&o, &x, &y, &[3.0, 7.0, 0.0]), 0.0);
    }

    #[test]
    fn robust_predicates_match_exact_integer_arithmetic() {
        let pts = sphere_points();
        let mut rng = 0x9e3779b97f4a7c15u64;
        let mut next = |n: usize| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng % n as u64) as usize
        };
        let mut rel = 0i128;
        for _ in 0..3000 {
            let mut q = [[0i64; 3]; 5];
            for p in q.iter_mut() {
                *p = pts[next(pts.len())];
                // Move some points off the sphere to get both signs.
                if next(3) == 0 {
                    p[next(3)] += next(3) as i64 - 1;
                }
            }
            let oi = orient_i([q[0], q[1], q[2], q[3]]);
            let of = orient(&f(q[0]), &f(q[1]), &f(q[2]), &f(q[3]));
            assert_eq!(oi.signum(), of.signum() as i128 * (of != 0.0) as i128);
            if oi == 0 {
                continue;
            }
            if oi < 0 {
                q.swap(0, 1);
            }
            // 4x4 det of [p - e, |p - e|^2] for p in a..d.
            let e = q[4];
            let mut m = [[0i128; 4]; 4];
            for r in 0..4 {
                let d: [i128; 3] = std::array::from_fn(|c| (q[r][c] - e[c]) as i128);
                m[r] = [d[0], d[1], d[2], d[0] * d[0] + d[1] * d[1] + d[2] * d[2]];
            }
            let si = det_i128(m);
            let sf = in_sphere(&f(q[0]), &f(q[1]), &f(q[2]), &f(q[3]), &f(q[4]));
            let sf = sf.signum() as i128 * (sf != 0.0) as i128;
            // Fix the (convention-dependent) sign relation on the first non-tie seen.
            if si != 0 && rel == 0 {
                rel = si.signum() * sf;
            }
            assert_eq!(si.signum() * rel, sf, "{q:?}");
        }
    }

    /// The tie-break must agree with an explicit lift perturbation evaluated exactly:
    /// lift_i = |p_i|^2 * M^5 + M^rank_i, M large, as a 5x5 integer determinant with columns
    /// `x, y, z, 1, lift` (lift last keeps Bareiss' intermediate products inside i128).
    #[test]
    fn sos_tie_break_matches_explicit_lift_perturbation() {
        let pts = sphere_points();
        let fpts: Vec<[f64; 3]> = pts.iter().map(|&p| f(p)).collect();
        let m_big: i128 = 100_000;
        let lifted = |all: [u32; 5], perturb: bool| {
            let mut m = [[0i128; 5]; 5];
            for r in 0..5 {
                let p = pts[all[r] as usize];
                let rank = all.iter().filter(|&&o| o < all[r]).count() as u32;
                let lift = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) as i128;
                let l = if perturb {
                    lift * m_big.pow(5) + m_big.pow(rank)
                } else {
                    lift
                };
                m[r] = [p[0] as i128, p[1] as i128, p[2] as i128, 1, l];
            }
            det_i128(m)
        };
        // Sign relation between the lifted determinant and robust's insphere, fixed on a
        // non-degenerate example: the inside of a positively oriented tetrahedron.
        let rel = {
            let mut tet = [0u32, 1, 2, 3];
            let o = orient_i(tet.map(|i| pts[i as usize]));
            assert_ne!(o, 0);
            if o < 0 {
                tet.swap(0, 1);
            }
            let centre: Vec<[i64; 3]> = vec![[0, 0, 0]];
            let mut ext = pts.clone();
            ext.extend(centre);
            let fext: Vec<[f64; 3]> = ext.iter().map(|&p| f(p)).collect();
            let c = (ext.len() - 1) as u32;
            let s = in_sphere(
                &fext[tet[0] as usize],
                &fext[tet[1] as usize],
                &fext[tet[2] as usize],
                &fext[tet[3] as usize],
                &fext[c as usize],
            );
            assert!(s > 0.0, "the centre of the sphere is inside");
            let mut m = [[0i128; 5]; 5];
            let all = [tet[0], tet[1], tet[2], tet[3], c];
            for r in 0..5 {
                let p = ext[all[r] as usize];
                m[r] = [
                    p[0] as i128,
                    p[1] as i128,
                    p[2] as i128,
                    1,
                    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) as i128,
                ];
            }
            det_i128(m).signum()
        };
        let mut checked = 0;
        let mut rng = 12345u64;
        let mut next = |n: usize| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng % n as u64) as usize
        };
        for _ in 0..20000 {
            let ids: [u32; 5] = std::array::from_fn(|_| next(pts.len()) as u32);
            let mut s = ids;
            s.sort_unstable();
            if s.windows(2).any(|w| w[0] == w[1]) {
                continue;
            }
            let mut v = [ids[0], ids[1], ids[2], ids[3]];
            let q = ids[4];
            let o = orient_i(v.map(|i| pts[i as usize]));
            if o == 0 {
                continue;
            }
            if o < 0 {
                v.swap(0, 1);
            }
            let all = [v[0], v[1], v[2], v[3], q];
            let exact = in_sphere(
                &fpts[v[0] as usize],
                &fpts[v[1] as usize],
                &fpts[v[2] as usize],
                &fpts[v[3] as usize],
                &fpts[q as usize],
            );
            let d0 = lifted(all, false);
            // All points lie on one sphere, so the unperturbed test is always a tie.
            assert_eq!(d0, 0);
            assert_eq!(exact, 0.0);
            let d = lifted(all, true);
            assert_ne!(d, 0);
            let rank: Vec<u32> = (0..pts.len() as u32).collect();
            assert_eq!(
                in_sphere_sos(&fpts, &rank, v, q),
                d * rel > 0,
                "v {v:?} q {q}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "only {checked} ties checked");
    }

    #[test]
    fn collinear_detects_lines_only() {
        assert!(collinear(
            &[0.0, 0.0, 0.0],
            &[1.0, 1.0, 1.0],
            &[3.0, 3.0, 3.0]
        ));
        assert!(collinear(
            &[0.0, 0.0, 0.0],
            &[0.0, 0.0, 1.0],
            &[0.0, 0.0, -5.0]
        ));
        assert!(!collinear(
            &[0.0, 0.0, 0.0],
            &[1.0, 1.0, 1.0],
            &[3.0, 3.0, 3.1]
        ));
        assert!(!collinear(
            &[0.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0],
            &[0.0, 1.0, 0.0]
        ));
    }
}
