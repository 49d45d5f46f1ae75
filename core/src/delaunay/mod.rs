//! Exact, degeneracy-proof 3-D Delaunay tetrahedralisation (incremental Bowyer-Watson).
//!
//! [`Tetrahedralization::new`] builds the Delaunay tetrahedralisation of the convex hull of a
//! point cloud. It is the roadmap's neighbourhood graph: its [`edges`](Tetrahedralization::edges)
//! connect end-effector samples that are Delaunay neighbours.
//!
//! # Algorithm
//! - **Insertion order**: a biased randomised insertion order (BRIO) whose rounds are sorted
//!   along a Hilbert curve, so consecutive points are close.
//! - **Point location**: a visibility walk from a tetrahedron created by the previous
//!   insertion (random starting face, never straight back).
//! - **Insertion**: Bowyer-Watson: the tetrahedra whose circumsphere contains the new point
//!   (a connected cavity, grown across faces from the located one) are replaced by the cone
//!   from the point to the cavity's boundary.
//! - **Convex hull**: the triangulation covers the whole 3-sphere: every hull face carries a
//!   ghost tetrahedron whose fourth vertex is a vertex at infinity. A ghost is in conflict
//!   with a point strictly outside its face; there is no bounding super-tetrahedron to distort
//!   the hull.
//! - **Storage**: flat `Vec<[u32; 4]>` vertex and neighbour arrays, recycled slots and reused
//!   scratch buffers.
//!
//! # Robustness
//! Every predicate is exact (Shewchuk's adaptive `orient3d` / `insphere` from the `robust`
//! crate, all in one private `predicates` module). Cospherical ties are broken by a symbolic
//! perturbation of the paraboloid lifting (each point is lifted by an infinitesimal amount
//! that grows with its insertion rank), and a point on the plane of a hull face is in conflict
//! with that face's ghost exactly when it is in conflict with the finite tetrahedron behind
//! it. The result is the unique Delaunay tetrahedralisation of the perturbed (weighted) points,
//! which is a Delaunay tetrahedralisation of the real ones with **no zero-volume tetrahedron**,
//! whatever the input: integer grids, cospherical points, coplanar sheets inside a cloud.
//! Exact duplicate points are skipped and mapped to the point that represents them
//! ([`Tetrahedralization::representative`]).
//!
//! # Orientation convention
//! `orient3d(a, b, c, d)` is robust's: `det[a - d; b - d; c - d] = -((b - a) x (c - a)) . (d - a)`,
//! positive when `d` is on the side of plane `abc` from which `a, b, c` look clockwise. Every
//! tetrahedron `[a, b, c, d]` returned has `orient3d(a, b, c, d) > 0`, i.e. its signed volume
//! `((b - a) x (c - a)) . (d - a) / 6` is **negative**; its volume is `orient3d / 6`.
//!
//! # Complexity and speed
//! O(n log n) expected time for well-distributed points (O(n^2) worst case, as for any 3-D
//! Delaunay triangulation, whose size can be quadratic); about 6.7 n tetrahedra and O(n)
//! memory (about 300 bytes per point while building) for uniform points. Single-threaded.
//!
//! Measured on the 2-core development machine (release build; see `core/benches/README.md`):
//! uniform points take about 4-8 us each (10k in 0.04-0.08 s, 100k in 0.4-0.8 s, depending on
//! the load from other processes). Exactly degenerate input hits the exact predicates' slower
//! stages: an integer grid costs about 10-20 us per point. Input that is *nearly* cospherical in floating point everywhere (every
//! point sampled on one sphere or cylinder surface) is the slow case, about 50-70 us per
//! point, because almost every in-sphere test needs the fully exact evaluation.

mod build;
mod check;
mod predicates;
mod sort;

use build::{Builder, FACE, NONE};

/// Seed of the insertion-order shuffle: the output is a deterministic function of the input.
const ORDER_SEED: u64 = 0x00de_1a07_2026_1214;

/// The largest number of input points accepted (so that every vertex and tetrahedron index,
/// and the `u32::MAX` "no neighbour" marker, fit in `u32`).
pub const MAX_POINTS: usize = (u32::MAX - 2) as usize;

/// The largest coordinate magnitude accepted, `2^100`: below it no intermediate of the exact
/// predicates (degree 5 in the coordinates) can overflow. Exactness also assumes that no
/// intermediate underflows, which holds when distinct coordinates differ by more than about
/// `1e-50`.
pub const MAX_COORD: f64 = 1.267_650_600_228_229_4e30;

/// Why no tetrahedralisation was built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DelaunayError {
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a non-finite coordinate")]
    NonFinite {
        /// Index of the offending point in the input slice.
        index: usize,
    },
    /// A coordinate's magnitude exceeds [`MAX_COORD`].
    #[error(
        "point {index} has a coordinate beyond +-{MAX_COORD:e}, outside the exact predicates' range"
    )]
    OutOfRange {
        /// Index of the offending point in the input slice.
        index: usize,
    },
    /// The distinct points do not span 3-D space: fewer than four, or all collinear or
    /// coplanar. No tetrahedron exists; callers fall back to, e.g., nearest-neighbour edges.
    #[error("fewer than 4 affinely independent distinct points (all collinear or coplanar)")]
    Flat,
    /// More than [`MAX_POINTS`] points, or more tetrahedra than `u32` indices can address.
    #[error("{len} points exceed what u32 indices can address (at most {max} points)")]
    TooManyPoints {
        /// Number of input points.
        len: usize,
        /// [`MAX_POINTS`].
        max: usize,
    },
}

/// The Delaunay tetrahedralisation of a point cloud's convex hull.
///
/// Vertex indices are indices into the input slice; duplicates of a point are not vertices
/// (see [`representative`](Self::representative)).
///
/// ```
/// use armplan_core::delaunay::Tetrahedralization;
/// // A triangular bipyramid: 5 points, 2 tetrahedra sharing the middle triangle.
/// let pts = [
///     [0.0, 0.0, 0.0],
///     [1.0, 0.0, 0.0],
///     [0.0, 1.0, 0.0],
///     [0.3, 0.3, 1.0],
///     [0.3, 0.3, -1.0],
/// ];
/// let dt = Tetrahedralization::new(&pts).unwrap();
/// assert_eq!(dt.tetrahedra().len(), 2);
/// assert_eq!(dt.edges().len(), 9);
/// assert!(dt.sanity_check().is_ok());
///
/// // The 8 corners of a cube are cospherical and coplanar in many ways; still no flat
/// // tetrahedron, and the tetrahedra fill the cube.
/// let cube: Vec<[f64; 3]> = (0..8)
///     .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64])
///     .collect();
/// let dt = Tetrahedralization::new(&cube).unwrap();
/// assert!(dt.sanity_check().is_ok());
/// assert!((dt.volume() - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Tetrahedralization {
    points: Vec<[f64; 3]>,
    tets: Vec<[u32; 4]>,
    nbrs: Vec<[u32; 4]>,
    rep: Vec<u32>,
    duplicates: usize,
    /// Symbolic-perturbation rank of each vertex (for [`Self::sanity_check`]).
    rank: Vec<u32>,
}

impl Tetrahedralization {
    /// Builds the Delaunay tetrahedralisation of `points`.
    ///
    /// Deterministic: the same input gives the same output. Exact duplicates are skipped
    /// (counted by [`duplicate_count`](Self::duplicate_count)). O(n log n) expected time.
    ///
    /// # Errors
    /// - [`DelaunayError::NonFinite`] / [`DelaunayError::OutOfRange`] for the first point
    ///   with a NaN, infinite or too large coordinate;
    /// - [`DelaunayError::Flat`] when the distinct points are fewer than four, or all
    ///   collinear or coplanar;
    /// - [`DelaunayError::TooManyPoints`] beyond [`MAX_POINTS`].
    pub fn new(points: &[[f64; 3]]) -> Result<Self, DelaunayError> {
        check_len(points.len())?;
        for (index, p) in points.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(DelaunayError::NonFinite { index });
            }
            if !p.iter().all(|c| c.abs() <= MAX_COORD) {
                return Err(DelaunayError::OutOfRange { index });
            }
        }
        if points.len() < 4 {
            return Err(DelaunayError::Flat);
        }
        let order = sort::brio_order(points, ORDER_SEED);
        let built = Builder::run(points, &order)?;
        Ok(Self {
            points: points.to_vec(),
            tets: built.tets,
            nbrs: built.nbrs,
            rep: built.rep,
            duplicates: built.duplicates,
            rank: built.rank,
        })
    }

    /// The input points (all of them, duplicates included), in input order.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The finite tetrahedra, as indices into the input slice. Each is positively oriented:
    /// `robust::orient3d(a, b, c, d) > 0` (see the [module docs](self) for the sign).
    pub fn tetrahedra(&self) -> &[[u32; 4]] {
        &self.tets
    }

    /// `neighbors()[t][i]` is the tetrahedron sharing the face of `t` opposite its vertex `i`,
    /// or `u32::MAX` when that face is on the convex hull.
    pub fn neighbors(&self) -> &[[u32; 4]] {
        &self.nbrs
    }

    /// The unique undirected edges `(i, j)`, `i < j`, of the tetrahedra, sorted.
    ///
    /// O(n + t): the six edges of every tetrahedron are bucketed by their smaller endpoint
    /// (a counting sort), then each small bucket is sorted and deduplicated.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
        let n = self.points.len();
        let mut start = vec![0u32; n + 1];
        for t in &self.tets {
            for (i, j) in PAIRS {
                start[t[i].min(t[j]) as usize + 1] += 1;
            }
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut other = vec![0u32; start[n] as usize];
        for t in &self.tets {
            for (i, j) in PAIRS {
                let (a, b) = (t[i].min(t[j]) as usize, t[i].max(t[j]));
                other[fill[a] as usize] = b;
                fill[a] += 1;
            }
        }
        // Each edge is seen once per incident tetrahedron (about 5 times).
        let mut out = Vec::with_capacity(other.len() / 4);
        for a in 0..n {
            let bucket = &mut other[start[a] as usize..start[a + 1] as usize];
            bucket.sort_unstable();
            let mut last = u32::MAX;
            for &b in bucket.iter() {
                if b != last {
                    out.push((a as u32, b));
                    last = b;
                }
            }
        }
        out
    }

    /// The faces on the convex hull, each `[a, b, c]` counterclockwise seen from outside:
    /// `robust::orient3d(a, b, c, x) >= 0` for every input point `x`.
    pub fn hull_faces(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        for (t, n) in self.nbrs.iter().enumerate() {
            for f in 0..4 {
                if n[f] == NONE {
                    let v = self.tets[t];
                    out.push([v[FACE[f][0]], v[FACE[f][2]], v[FACE[f][1]]]);
                }
            }
        }
        out
    }

    /// The input index of the vertex that represents input point `i`: `i` itself unless it
    /// exactly duplicates an earlier point, then the smallest index of its equal points.
    ///
    /// # Panics
    /// If `i` is not an index of the input.
    pub fn representative(&self, i: u32) -> u32 {
        self.rep[i as usize]
    }

    /// How many input points were skipped as exact duplicates of an earlier point.
    pub fn duplicate_count(&self) -> usize {
        self.duplicates
    }

    /// The number of distinct points (all of them are vertices).
    pub fn vertex_count(&self) -> usize {
        self.points.len() - self.duplicates
    }

    /// The total volume of the tetrahedra (the convex hull's volume), in floating point.
    pub fn volume(&self) -> f64 {
        self.tets
            .iter()
            .map(|t| {
                let p = t.map(|i| self.points[i as usize]);
                let d = |k: usize, c: usize| p[k][c] - p[3][c];
                let det = d(0, 0) * (d(1, 1) * d(2, 2) - d(1, 2) * d(2, 1))
                    - d(0, 1) * (d(1, 0) * d(2, 2) - d(1, 2) * d(2, 0))
                    + d(0, 2) * (d(1, 0) * d(2, 1) - d(1, 1) * d(2, 0));
                det / 6.0
            })
            .sum()
    }

    /// Test aid: verifies the whole structure and returns a description of the first
    /// violation.
    ///
    /// Checks the duplicate map; that every tetrahedron has four distinct representative
    /// vertices and `orient3d > 0`; that every distinct point is a vertex; adjacency symmetry,
    /// shared faces and opposite vertices on opposite sides; that the hull faces form a
    /// closed, locally convex surface; the Euler characteristic of a ball; local Delaunay-ness
    /// of every interior face under the symbolic perturbation; and the empty-sphere property
    /// with exact `insphere` (no point strictly inside any circumsphere), using a uniform
    /// grid so the cost is about O(t) for well-spread points (O(n t) in the worst case, e.g.
    /// all points on one sphere).
    pub fn sanity_check(&self) -> Result<(), String> {
        check::check(self)
    }
}

/// Rejects inputs whose indices would not fit `u32`.
fn check_len(len: usize) -> Result<(), DelaunayError> {
    if len > MAX_POINTS {
        return Err(DelaunayError::TooManyPoints {
            len,
            max: MAX_POINTS,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;
