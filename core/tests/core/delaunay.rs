//! `armplan_core::delaunay`: random clouds, degenerate inputs, errors.

use armplan_core::delaunay::{DelaunayError, MAX_COORD, Tetrahedralization};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robust::Coord3D;

fn c3(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn orient(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

fn uniform(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
            ]
        })
        .collect()
}

fn grid(side: usize) -> Vec<[f64; 3]> {
    let mut v = Vec::with_capacity(side * side * side);
    for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                v.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    v
}

/// Every checker we have, including ones independent of the crate's own sanity check.
fn check_all(pts: &[[f64; 3]], dt: &Tetrahedralization, queries: usize) {
    dt.sanity_check().unwrap();
    let tets = dt.tetrahedra();
    for t in tets {
        let p = t.map(|i| pts[i as usize]);
        assert!(
            orient(p[0], p[1], p[2], p[3]) > 0.0,
            "zero-volume or inverted tet {t:?}"
        );
    }
    // The hull faces are convex and contain every point.
    let hull = dt.hull_faces();
    for f in &hull {
        let [a, b, c] = f.map(|i| pts[i as usize]);
        for (i, &q) in pts.iter().enumerate() {
            assert!(
                orient(a, b, c, q) >= 0.0,
                "point {i} is outside hull face {f:?}"
            );
        }
    }
    // Tiling: the tets' volume equals the volume enclosed by the hull faces...
    let o = pts[0];
    let hull_volume: f64 = hull
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| {
                let p = pts[i as usize];
                [p[0] - o[0], p[1] - o[1], p[2] - o[2]]
            });
            // Outward faces (counterclockwise from outside): divergence theorem.
            let cr = [
                b[1] * c[2] - b[2] * c[1],
                b[2] * c[0] - b[0] * c[2],
                b[0] * c[1] - b[1] * c[0],
            ];
            (a[0] * cr[0] + a[1] * cr[1] + a[2] * cr[2]) / 6.0
        })
        .sum();
    let vol = dt.volume();
    assert!(vol > 0.0);
    assert!(
        (vol - hull_volume).abs() <= 1e-9 * vol.abs().max(1.0),
        "volume {vol} vs hull {hull_volume}"
    );
    // ...and random points strictly inside the hull lie in exactly one tetrahedron (none
    // overlap: at most one contains a point in its interior).
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pts {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..queries {
        let q: [f64; 3] = std::array::from_fn(|k| lo[k] + (hi[k] - lo[k]) * rng.random::<f64>());
        let strictly_in_hull = hull.iter().all(|f| {
            let [a, b, c] = f.map(|i| pts[i as usize]);
            orient(a, b, c, q) > 0.0
        });
        let (mut closed, mut open) = (0, 0);
        for t in tets {
            let p = t.map(|i| pts[i as usize]);
            let s: [f64; 4] = std::array::from_fn(|k| {
                let mut c = p;
                c[k] = q;
                orient(c[0], c[1], c[2], c[3])
            });
            if s.iter().all(|&x| x >= 0.0) {
                closed += 1;
                if s.iter().all(|&x| x > 0.0) {
                    open += 1;
                }
            }
        }
        assert!(open <= 1, "{q:?} is inside {open} tetrahedra");
        if strictly_in_hull {
            assert!(
                closed >= 1,
                "{q:?} is inside the hull but in no tetrahedron"
            );
        } else {
            assert_eq!(
                open, 0,
                "{q:?} is outside the hull but inside a tetrahedron"
            );
        }
    }
}

#[test]
fn random_clouds_are_valid() {
    for (n, seed) in [(5, 1), (10, 2), (50, 3), (200, 4), (1000, 5), (5000, 6)] {
        let pts = uniform(n, seed);
        let dt = Tetrahedralization::new(&pts).unwrap();
        assert_eq!(dt.duplicate_count(), 0);
        assert_eq!(dt.vertex_count(), n);
        let queries = if n > 1000 { 30 } else { 200 };
        check_all(&pts, &dt, queries);
        if n >= 1000 {
            // About 6.5 n tetrahedra for uniform points.
            let ratio = dt.tetrahedra().len() as f64 / n as f64;
            assert!((5.5..7.5).contains(&ratio), "{ratio}");
        }
    }
}

#[test]
fn output_is_deterministic() {
    let pts = uniform(2000, 11);
    let a = Tetrahedralization::new(&pts).unwrap();
    let b = Tetrahedralization::new(&pts).unwrap();
    assert_eq!(a.tetrahedra(), b.tetrahedra());
    assert_eq!(a.neighbors(), b.neighbors());
}

#[test]
fn integer_grids_have_no_flat_tetrahedra() {
    for side in [2, 3, 10, 20] {
        let pts = grid(side);
        let dt = Tetrahedralization::new(&pts).unwrap();
        let queries = if side > 10 { 20 } else { 100 };
        check_all(&pts, &dt, queries);
        let cube = ((side - 1) as f64).powi(3);
        assert!((dt.volume() - cube).abs() < 1e-9 * cube, "{}", dt.volume());
    }
}

/// Integer points exactly on the sphere x^2 + y^2 + z^2 = r2: every tetrahedron's
/// circumsphere is the same sphere, the most degenerate input there is.
#[test]
fn exactly_cospherical_points() {
    for r2 in [25i64, 50, 325] {
        let r = (r2 as f64).sqrt() as i64 + 1;
        let mut pts = Vec::new();
        for x in -r..=r {
            for y in -r..=r {
                for z in -r..=r {
                    if x * x + y * y + z * z == r2 {
                        pts.push([x as f64, y as f64, z as f64]);
                    }
                }
            }
        }
        assert!(pts.len() >= 30, "{}", pts.len());
        let dt = Tetrahedralization::new(&pts).unwrap();
        check_all(&pts, &dt, 100);
        // With a centre point added, the centre is in every tet's sphere at once.
        pts.push([0.0; 3]);
        let dt = Tetrahedralization::new(&pts).unwrap();
        check_all(&pts, &dt, 50);
    }
}

/// Floating-point points on a unit sphere: nearly cospherical, exercises the exact fallback.
#[test]
fn nearly_cospherical_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let pts: Vec<[f64; 3]> = (0..600)
        .map(|_| {
            loop {
                let v: [f64; 3] = std::array::from_fn(|_| 2.0 * rng.random::<f64>() - 1.0);
                let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if l > 0.1 && l <= 1.0 {
                    break v.map(|c| c / l);
                }
            }
        })
        .collect();
    let dt = Tetrahedralization::new(&pts).unwrap();
    check_all(&pts, &dt, 50);
}

#[test]
fn flat_plate_with_points_off_the_plane() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    // 500 points exactly on z = 0.25, many on a small integer lattice (collinear rows).
    let mut pts: Vec<[f64; 3]> = (0..500)
        .map(|i| {
            if i % 2 == 0 {
                [rng.random::<f64>(), rng.random::<f64>(), 0.25]
            } else {
                [
                    f64::from(rng.random_range(0..8u32)) / 8.0,
                    f64::from(rng.random_range(0..8u32)) / 8.0,
                    0.25,
                ]
            }
        })
        .collect();
    for k in 0..5 {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        pts.push([rng.random::<f64>(), rng.random::<f64>(), 0.25 + s * 0.5]);
    }
    let dt = Tetrahedralization::new(&pts).unwrap();
    assert!(dt.duplicate_count() > 0, "the lattice half repeats points");
    check_all(&pts, &dt, 200);
    // A single point off the plane: a cone over the plate.
    let mut one = pts[..500].to_vec();
    one.push([0.5, 0.5, 1.0]);
    let dt = Tetrahedralization::new(&one).unwrap();
    check_all(&one, &dt, 200);
}

#[test]
fn plane_of_points_inside_a_cloud() {
    let mut pts = uniform(2000, 41);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for _ in 0..400 {
        pts.push([rng.random::<f64>(), 0.5, rng.random::<f64>()]);
    }
    // And a line of points along the cloud's diagonal.
    for i in 0..50 {
        let t = f64::from(i) / 50.0;
        pts.push([t, t, t]);
    }
    let dt = Tetrahedralization::new(&pts).unwrap();
    check_all(&pts, &dt, 30);
}

#[test]
fn exact_duplicates_are_skipped_and_mapped() {
    let base = uniform(300, 51);
    let n = base.len();
    let mut pts = base.clone();
    pts.extend_from_slice(&base);
    pts.extend_from_slice(&base);
    let dt = Tetrahedralization::new(&pts).unwrap();
    assert_eq!(dt.duplicate_count(), 2 * n);
    assert_eq!(dt.vertex_count(), n);
    for i in 0..3 * n {
        assert_eq!(dt.representative(i as u32), (i % n) as u32);
    }
    assert!(dt.edges().iter().all(|&(a, b)| (b as usize) < n && a < b));
    check_all(&pts, &dt, 50);
    // Same triangulation as without the copies.
    let single = Tetrahedralization::new(&base).unwrap();
    assert_eq!(single.edges(), dt.edges());

    // Duplicates of grid points, interleaved (-0.0 equals 0.0).
    let mut g = grid(4);
    let copies: Vec<[f64; 3]> = g
        .iter()
        .rev()
        .map(|p| p.map(|c| if c == 0.0 { -0.0 } else { c }))
        .collect();
    g.extend(copies);
    let dt = Tetrahedralization::new(&g).unwrap();
    assert_eq!(dt.duplicate_count(), 64);
    for i in 64..128u32 {
        assert_eq!(dt.representative(i), 127 - i);
    }
    check_all(&g, &dt, 50);
}

#[test]
fn four_points_make_one_tetrahedron() {
    let pts = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
    ];
    let dt = Tetrahedralization::new(&pts).unwrap();
    assert_eq!(dt.tetrahedra().len(), 1);
    assert_eq!(dt.edges().len(), 6);
    check_all(&pts, &dt, 50);
}

#[test]
fn flat_inputs_are_rejected() {
    assert_eq!(
        Tetrahedralization::new(&[]).unwrap_err(),
        DelaunayError::Flat
    );
    let three = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_eq!(
        Tetrahedralization::new(&three).unwrap_err(),
        DelaunayError::Flat
    );
    // Five points, but only three distinct.
    let dup = [three[0], three[1], three[2], three[1], three[0]];
    assert_eq!(
        Tetrahedralization::new(&dup).unwrap_err(),
        DelaunayError::Flat
    );
    let line: Vec<[f64; 3]> = (0..100)
        .map(|i| [f64::from(i), 2.0 * f64::from(i), 0.5])
        .collect();
    assert_eq!(
        Tetrahedralization::new(&line).unwrap_err(),
        DelaunayError::Flat
    );
    // Coplanar on a tilted plane x + y + z = 1 (exact on these dyadic values).
    let mut rng = ChaCha8Rng::seed_from_u64(61);
    let plane: Vec<[f64; 3]> = (0..1000)
        .map(|_| {
            let x = f64::from(rng.random_range(0..1024u32)) / 1024.0;
            let y = f64::from(rng.random_range(0..1024u32)) / 1024.0;
            [x, y, 1.0 - x - y]
        })
        .collect();
    assert_eq!(
        Tetrahedralization::new(&plane).unwrap_err(),
        DelaunayError::Flat
    );
    // One point off that plane makes it valid.
    let mut cone = plane.clone();
    cone.push([0.3, 0.3, 0.3]);
    let dt = Tetrahedralization::new(&cone).unwrap();
    check_all(&cone, &dt, 100);
}

#[test]
fn bad_coordinates_are_rejected_by_index() {
    let mut pts = uniform(10, 71);
    pts[7][1] = f64::NAN;
    assert_eq!(
        Tetrahedralization::new(&pts).unwrap_err(),
        DelaunayError::NonFinite { index: 7 }
    );
    pts[7][1] = 0.5;
    pts[3][2] = f64::NEG_INFINITY;
    assert_eq!(
        Tetrahedralization::new(&pts).unwrap_err(),
        DelaunayError::NonFinite { index: 3 }
    );
    pts[3][2] = 2.0 * MAX_COORD;
    assert_eq!(
        Tetrahedralization::new(&pts).unwrap_err(),
        DelaunayError::OutOfRange { index: 3 }
    );
    let msg = Tetrahedralization::new(&pts).unwrap_err().to_string();
    assert!(msg.contains("point 3"), "{msg}");
}

#[test]
fn large_and_translated_coordinates() {
    // Far from the origin, where floating-point predicates go wrong: an exact lattice
    // (2^30 + k 2^-10 is representable) and a rounded one (1e9 + k 1e-3 is not).
    for (offset, step) in [(2f64.powi(30), 2f64.powi(-10)), (1e9, 1e-3)] {
        let pts: Vec<[f64; 3]> = grid(6)
            .into_iter()
            .map(|p| p.map(|c| offset + c * step))
            .collect();
        let dt = Tetrahedralization::new(&pts).unwrap();
        check_all(&pts, &dt, 50);
    }
}

fn coplanar_all(pts: &[[f64; 3]]) -> bool {
    // Brute force: no four points span 3-D.
    let n = pts.len();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    if orient(pts[a], pts[b], pts[c], pts[d]) != 0.0 {
                        return false;
                    }
                }
            }
        }
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Small clouds, often snapped to a coarse lattice so that duplicates, collinear,
    /// coplanar and cospherical subsets are common.
    #[test]
    fn small_clouds_with_degeneracies(
        raw in prop::collection::vec(prop::array::uniform3(0.0f64..1.0), 4..60),
        snap in prop_oneof![Just(0u32), Just(2), Just(3), Just(4), Just(8)],
        flatten in any::<bool>(),
    ) {
        let pts: Vec<[f64; 3]> = raw
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut q = if snap == 0 {
                    *p
                } else {
                    p.map(|c| (c * f64::from(snap)).floor())
                };
                if flatten && i % 3 != 0 {
                    q[2] = 0.0;
                }
                q
            })
            .collect();
        match Tetrahedralization::new(&pts) {
            Ok(dt) => {
                check_all(&pts, &dt, 20);
            }
            Err(DelaunayError::Flat) => prop_assert!(coplanar_all(&pts)),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}
