//! Incremental Bowyer-Watson insertion on a triangulation of the whole 3-sphere: the finite
//! tetrahedra plus one "ghost" tetrahedron per convex-hull face, whose fourth vertex is the
//! vertex at infinity [`INF`].
//!
//! Invariant after every insertion: the tetrahedra form the Delaunay triangulation of the
//! inserted points under the symbolic perturbation of [`in_sphere_sos`]; every finite
//! tetrahedron is positively oriented, and every ghost tetrahedron becomes positively
//! oriented when [`INF`] is replaced by any point strictly outside its hull face.
//!
//! Storage is flat: `tets[t].v` holds the vertices and `tets[t].n[i]` the tetrahedron across
//! the face opposite slot `i`, together in one 32-byte aligned record (half a cache line,
//! never split across two). Vertices are numbered by insertion position and their coordinates
//! copied in that order, so spatially close vertices (consecutive along the Hilbert curve) are
//! close in memory too; the insertion position is also the vertex's symbolic-perturbation
//! rank. Freed slots are recycled; scratch buffers live in the builder and are reused by every
//! insertion, so the steady state allocates nothing.

use super::DelaunayError;
use super::predicates::{collinear, in_sphere_sos, orient, orient4};

/// The vertex at infinity.
pub(crate) const INF: u32 = u32::MAX;
/// Marks a freed tetrahedron slot (all four vertices; see [`Builder::is_dead`]).
const DEAD: u32 = u32::MAX - 1;
/// "No tetrahedron".
pub(crate) const NONE: u32 = u32::MAX;

/// `FACE[i]`: the slots of the face opposite slot `i`, ordered so that `[i, FACE[i]..]` is an
/// even permutation of `[0, 1, 2, 3]`. Replacing vertex `i` of a positive tetrahedron by a
/// point `p` on the same side of that face as vertex `i` gives the positive tetrahedron
/// `[p, FACE[i]..]`.
pub(crate) const FACE: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// What the builder hands back.
pub(crate) struct Built {
    /// Finite tetrahedra, positively oriented, vertices as input indices.
    pub tets: Vec<[u32; 4]>,
    /// Finite neighbours, [`NONE`] across hull faces.
    pub nbrs: Vec<[u32; 4]>,
    /// Per input index, the input index that represents it (the smallest among equal points).
    pub rep: Vec<u32>,
    /// Number of input points that are exact duplicates of an earlier one.
    pub duplicates: usize,
    /// Per input index, the symbolic-perturbation rank its representative was built with.
    pub rank: Vec<u32>,
}

/// Open-addressing table from a directed edge `(a, b)` to the new tetrahedron (and slot)
/// whose face through the inserted point contains it. Entries are invalidated in O(1) by
/// bumping a generation counter.
#[derive(Default)]
struct EdgeTable {
    slots: Vec<EdgeSlot>,
    generation: u32,
    shift: u32,
}

#[derive(Clone, Copy, Default)]
struct EdgeSlot {
    generation: u32,
    key: u64,
    tet: u32,
    slot: u8,
}

impl EdgeTable {
    /// Prepares the table for at most `entries` insertions.
    fn reset(&mut self, entries: usize) {
        let want = (entries * 2).next_power_of_two().max(64);
        if self.slots.len() < want || self.generation == u32::MAX {
            self.slots.clear();
            self.slots
                .resize(want.max(self.slots.len()), EdgeSlot::default());
            self.generation = 0;
        }
        self.generation += 1;
        self.shift = 64 - self.slots.len().trailing_zeros();
    }

    #[inline]
    fn home(&self, key: u64) -> usize {
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> self.shift) as usize
    }

    /// Finds the entry for `key`, or inserts `(tet, slot)` under `key` and returns `None`.
    #[inline]
    fn find_or_insert(&mut self, find: u64, key: u64, tet: u32, slot: u8) -> Option<(u32, u8)> {
        let mask = self.slots.len() - 1;
        let mut i = self.home(find);
        loop {
            let s = &self.slots[i];
            if s.generation != self.generation {
                break;
            }
            if s.key == find {
                return Some((s.tet, s.slot));
            }
            i = (i + 1) & mask;
        }
        let mut i = self.home(key);
        while self.slots[i].generation == self.generation {
            i = (i + 1) & mask;
        }
        self.slots[i] = EdgeSlot {
            generation: self.generation,
            key,
            tet,
            slot,
        };
        None
    }
}

#[inline]
fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// A face of the cavity's boundary: its vertices (oriented as `[p, face..]` must be), and the
/// surviving tetrahedron outside it together with the slot of that tetrahedron facing in.
#[derive(Clone, Copy)]
struct BoundaryFace {
    face: [u32; 3],
    outer: u32,
    outer_slot: u8,
}

/// Where a point lands.
enum Located {
    /// A tetrahedron in conflict with the point.
    Conflict(u32),
    /// The point equals this existing vertex.
    Duplicate(u32),
}

/// One tetrahedron: vertices and the neighbour across the face opposite each slot.
#[derive(Clone, Copy)]
#[repr(align(32))]
struct Tet {
    v: [u32; 4],
    n: [u32; 4],
}

pub(crate) struct Builder {
    /// Coordinates in insertion order: vertex `k` is input point `order[k]`.
    pts: Vec<[f64; 3]>,
    /// Identity ranks for [`in_sphere_sos`] (vertex ids are insertion positions).
    rank: Vec<u32>,
    tets: Vec<Tet>,
    /// Per-tetrahedron visit stamp for the cavity search.
    mark: Vec<u32>,
    stamp: u32,
    free: Vec<u32>,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    boundary: Vec<BoundaryFace>,
    edges: EdgeTable,
    /// A live finite tetrahedron near the last inserted point: where the next walk starts.
    hint: u32,
    rng: u32,
}

impl Builder {
    /// Builds the triangulation of `input`, inserting in `order` (a permutation of its
    /// indices).
    pub(crate) fn run(input: &[[f64; 3]], order: &[u32]) -> Result<Built, DelaunayError> {
        let n = input.len();
        let pts: Vec<[f64; 3]> = order.iter().map(|&i| input[i as usize]).collect();
        let (mut b, first) = Builder::new(pts)?;
        // Per vertex id: the vertex id it duplicates (itself if distinct).
        let mut rep: Vec<u32> = (0..n as u32).collect();
        let mut duplicates = 0;
        for i in 0..n as u32 {
            if first.contains(&i) {
                continue;
            }
            match b.locate(i) {
                Located::Duplicate(v) => {
                    rep[i as usize] = v;
                    duplicates += 1;
                }
                Located::Conflict(t) => b.insert(i, t)?,
            }
        }
        Ok(b.finish(order, &rep, duplicates))
    }

    /// A builder holding the first tetrahedron (returned) of `pts`, already in insertion
    /// order.
    fn new(pts: Vec<[f64; 3]>) -> Result<(Self, [u32; 4]), DelaunayError> {
        let n = pts.len();
        let first = initial_simplex(&pts).ok_or(DelaunayError::Flat)?;
        let cap = 7 * n + 64;
        let mut b = Builder {
            pts,
            rank: (0..n as u32).collect(),
            tets: Vec::with_capacity(cap),
            mark: Vec::with_capacity(cap),
            stamp: 0,
            free: Vec::new(),
            stack: Vec::new(),
            cavity: Vec::new(),
            boundary: Vec::new(),
            edges: EdgeTable::default(),
            hint: 0,
            rng: 0x2545_F491,
        };
        b.start(first);
        Ok((b, first))
    }

    /// The first tetrahedron (made positive) and its four ghosts.
    fn start(&mut self, s: [u32; 4]) {
        let [a, b, c, d] = s;
        let p = |i: u32| &self.pts[i as usize];
        let tet = if orient(p(a), p(b), p(c), p(d)) > 0.0 {
            [a, b, c, d]
        } else {
            [b, a, c, d]
        };
        self.tets.push(Tet {
            v: tet,
            n: [1, 2, 3, 4],
        });
        for face in FACE {
            let [x, y, z] = face.map(|k| tet[k]);
            // [v_f, x, y, z] is positive, so with v_f replaced by a point beyond the face
            // [q, x, y, z] is negative and [q, x, z, y] positive.
            self.tets.push(Tet {
                v: [INF, x, z, y],
                n: [0, NONE, NONE, NONE],
            });
        }
        // Link every pair of ghosts across the face they share: the ghost missing vertex w
        // is across the face opposite w.
        for t in 1..5 {
            for u in 1..5 {
                if u == t {
                    continue;
                }
                for k in 1..4 {
                    let missing = self.tets[t].v[k];
                    if !self.tets[u].v.contains(&missing) {
                        self.tets[t].n[k] = u as u32;
                    }
                }
            }
        }
        self.mark = vec![0; 5];
        self.hint = 0;
    }

    #[inline]
    fn next_random(&mut self) -> u32 {
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.rng = x;
        x
    }

    #[inline]
    fn pt(&self, v: u32) -> &[f64; 3] {
        &self.pts[v as usize]
    }

    /// Visibility walk from the hint: crosses any face that has the point strictly on its far
    /// side (starting from a random face, never straight back), until the point lies in the
    /// closed current tetrahedron or the walk leaves the hull into a ghost tetrahedron.
    fn locate(&mut self, q: u32) -> Located {
        let p = *self.pt(q);
        let p = &p;
        let mut t = self.hint;
        let mut prev = NONE;
        let mut steps = 0usize;
        'walk: loop {
            let v = self.tets[t as usize].v;
            if v.contains(&INF) {
                // Entered through a hull face that has the point strictly outside: in conflict.
                return Located::Conflict(t);
            }
            let r = self.next_random() as usize;
            let c = v.map(|i| self.pt(i));
            for j in 0..4 {
                let f = (r + j) & 3;
                let n = self.tets[t as usize].n[f];
                if n == prev {
                    continue;
                }
                let mut cc = c;
                cc[f] = p;
                if orient4(cc) < 0.0 {
                    prev = t;
                    t = n;
                    steps += 1;
                    if steps > 64 + self.tets.len() {
                        return self.locate_brute(q);
                    }
                    continue 'walk;
                }
            }
            return self.in_closed_tet(t, q);
        }
    }

    /// The point lies in the closed finite tetrahedron `t`: a duplicate of one of its
    /// vertices, or strictly inside its circumsphere.
    fn in_closed_tet(&self, t: u32, q: u32) -> Located {
        let p = self.pt(q);
        for &v in &self.tets[t as usize].v {
            if self.pt(v) == p {
                return Located::Duplicate(v);
            }
        }
        Located::Conflict(t)
    }

    /// Fallback point location by scanning every tetrahedron; the walk provably terminates on
    /// Delaunay triangulations, so this is a safety net only.
    #[cold]
    fn locate_brute(&self, q: u32) -> Located {
        let p = self.pt(q);
        for (t, tet) in self.tets.iter().enumerate() {
            let v = &tet.v;
            if self.is_dead(t) {
                continue;
            }
            let cc = v.map(|i| if i == INF { p } else { self.pt(i) });
            if v.contains(&INF) {
                if orient4(cc) > 0.0 {
                    return Located::Conflict(t as u32);
                }
                continue;
            }
            let inside = (0..4).all(|f| {
                let mut c = cc;
                c[f] = p;
                orient4(c) >= 0.0
            });
            if inside {
                return self.in_closed_tet(t as u32, q);
            }
        }
        unreachable!("every point lies in a finite tetrahedron or beyond a hull face")
    }

    #[inline]
    fn is_dead(&self, t: usize) -> bool {
        // Slot 0 of a live tetrahedron never holds DEAD: it is a vertex index (< DEAD) or INF.
        self.tets[t].v[0] == DEAD
    }

    /// Whether tetrahedron `t` is in conflict with point `q`: `q` inside the (perturbed)
    /// circumsphere for a finite one; for a ghost, `q` strictly outside its hull face, or on
    /// the face's plane and in conflict with the finite tetrahedron behind the face (the
    /// limit of the circumsphere as the fourth vertex goes to infinity).
    #[inline]
    fn conflict(&self, t: u32, q: u32) -> bool {
        let v = self.tets[t as usize].v;
        match v.iter().position(|&i| i == INF) {
            None => in_sphere_sos(&self.pts, &self.rank, v, q),
            Some(k) => {
                let p = self.pt(q);
                let cc = v.map(|i| if i == INF { p } else { self.pt(i) });
                let o = orient4(cc);
                if o != 0.0 {
                    return o > 0.0;
                }
                let behind = self.tets[t as usize].n[k];
                in_sphere_sos(&self.pts, &self.rank, self.tets[behind as usize].v, q)
            }
        }
    }

    fn next_stamp(&mut self) -> u32 {
        if self.stamp >= u32::MAX - 4 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 0;
        }
        self.stamp += 2;
        self.stamp
    }

    /// Inserts point `q`, given a tetrahedron `seed` in conflict with it.
    fn insert(&mut self, q: u32, seed: u32) -> Result<(), DelaunayError> {
        let inside = self.next_stamp();
        let outside = inside + 1;
        let mut stack = std::mem::take(&mut self.stack);
        let mut cavity = std::mem::take(&mut self.cavity);
        let mut boundary = std::mem::take(&mut self.boundary);
        stack.clear();
        cavity.clear();
        boundary.clear();

        // 1. The conflict region, grown across faces from the seed (it is connected).
        self.mark[seed as usize] = inside;
        stack.push(seed);
        cavity.push(seed);
        while let Some(t) = stack.pop() {
            for (f, face) in FACE.iter().enumerate() {
                let n = self.tets[t as usize].n[f];
                let m = self.mark[n as usize];
                if m == inside {
                    continue;
                }
                if m != outside {
                    if self.conflict(n, q) {
                        self.mark[n as usize] = inside;
                        stack.push(n);
                        cavity.push(n);
                        continue;
                    }
                    self.mark[n as usize] = outside;
                }
                let v = self.tets[t as usize].v;
                let outer_slot = self.tets[n as usize]
                    .n
                    .iter()
                    .position(|&x| x == t)
                    .expect("adjacency is symmetric") as u8;
                boundary.push(BoundaryFace {
                    face: face.map(|k| v[k]),
                    outer: n,
                    outer_slot,
                });
            }
        }

        // 2. One new tetrahedron per boundary face, joined to q; cavity slots are reused.
        self.edges.reset(3 * boundary.len());
        let mut hint = NONE;
        for (k, bf) in boundary.iter().enumerate() {
            let t = if k < cavity.len() {
                cavity[k]
            } else if let Some(t) = self.free.pop() {
                t
            } else {
                let t = u32::try_from(self.tets.len())
                    .ok()
                    .filter(|&t| t < DEAD)
                    .ok_or(DelaunayError::TooManyPoints {
                        len: self.pts.len(),
                        max: super::MAX_POINTS,
                    })?;
                self.tets.push(Tet {
                    v: [0; 4],
                    n: [NONE; 4],
                });
                self.mark.push(0);
                t
            };
            let [a, b, c] = bf.face;
            self.tets[t as usize].v = [q, a, b, c];
            self.tets[t as usize].n[0] = bf.outer;
            self.tets[bf.outer as usize].n[bf.outer_slot as usize] = t;
            if hint == NONE && a != INF && b != INF && c != INF {
                hint = t;
            }
            // The faces through q: slot 1 holds edge (b, c), slot 2 (c, a), slot 3 (a, b).
            // Neighbouring boundary faces run along a shared edge in opposite directions.
            for (slot, (x, y)) in [(1u8, (b, c)), (2, (c, a)), (3, (a, b))] {
                if let Some((u, us)) =
                    self.edges
                        .find_or_insert(edge_key(y, x), edge_key(x, y), t, slot)
                {
                    self.tets[t as usize].n[slot as usize] = u;
                    self.tets[u as usize].n[us as usize] = t;
                }
            }
        }
        for &t in cavity.iter().skip(boundary.len()) {
            self.tets[t as usize].v = [DEAD; 4];
            self.free.push(t);
        }
        self.hint = hint;
        debug_assert_ne!(hint, NONE, "every insertion creates a finite tetrahedron");

        self.stack = stack;
        self.cavity = cavity;
        self.boundary = boundary;
        Ok(())
    }

    /// Compacts the finite tetrahedra, translates vertex ids back to input indices and
    /// labels each class of equal points by its smallest input index.
    fn finish(self, order: &[u32], rep: &[u32], duplicates: usize) -> Built {
        let n = order.len();
        // Input index -> vertex id of its class, and each class's smallest input index.
        let mut label: Vec<u32> = order.to_vec();
        let mut input_rep = vec![0u32; n];
        for (k, &r) in rep.iter().enumerate() {
            let l = &mut label[r as usize];
            *l = (*l).min(order[k]);
        }
        for (k, &r) in rep.iter().enumerate() {
            input_rep[order[k] as usize] = label[r as usize];
        }
        // Symbolic rank per input index: the insertion position of the vertex it labels.
        let mut rank = vec![0u32; n];
        for (k, &l) in label.iter().enumerate() {
            if rep[k] as usize == k {
                rank[l as usize] = k as u32;
            }
        }
        let mut new_id = vec![NONE; self.tets.len()];
        let mut count = 0u32;
        for (t, tet) in self.tets.iter().enumerate() {
            if tet.v[0] != DEAD && !tet.v.contains(&INF) {
                new_id[t] = count;
                count += 1;
            }
        }
        let mut tets = Vec::with_capacity(count as usize);
        let mut nbrs = Vec::with_capacity(count as usize);
        for (t, tet) in self.tets.iter().enumerate() {
            if new_id[t] != NONE {
                tets.push(tet.v.map(|v| label[v as usize]));
                nbrs.push(tet.n.map(|u| new_id[u as usize]));
            }
        }
        Built {
            tets,
            nbrs,
            rep: input_rep,
            duplicates,
            rank,
        }
    }
}

/// Four affinely independent points, the earliest in insertion order: the first point, the
/// first different one, the first not collinear with them, the first not coplanar with those.
fn initial_simplex(pts: &[[f64; 3]]) -> Option<[u32; 4]> {
    let p = |i: u32| &pts[i as usize];
    let mut ids = 0..pts.len() as u32;
    let a = ids.next()?;
    let b = ids.clone().find(|&i| p(i) != p(a))?;
    let c = ids.clone().find(|&i| !collinear(p(a), p(b), p(i)))?;
    let d = ids.find(|&i| orient(p(a), p(b), p(c), p(i)) != 0.0)?;
    Some([a, b, c, d])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The brute-force fallback of the walk (only reached if a walk ran away) must agree
    /// with the walk: the same duplicate, or some tetrahedron in conflict.
    #[test]
    fn brute_force_location_agrees_with_the_walk() {
        let mut seed = 7;
        // 300 lattice points inserted, then 200 queries: new points (inside and outside
        // the hull, on hull planes) and copies of inserted ones.
        let mut pts: Vec<[f64; 3]> = (0..300)
            .map(|_| [0; 3].map(|_: i32| (lcg(&mut seed) * 6.0).floor()))
            .collect();
        let inserted = pts.len() as u32;
        for k in 0..200 {
            let q = if k % 4 == 0 {
                pts[(lcg(&mut seed) * 300.0) as usize]
            } else {
                [0; 3].map(|_: i32| (lcg(&mut seed) * 9.0).floor() - 1.5)
            };
            pts.push(q);
        }
        let (mut b, first) = Builder::new(pts).unwrap();
        for i in 0..inserted {
            if !first.contains(&i)
                && let Located::Conflict(t) = b.locate(i)
            {
                b.insert(i, t).unwrap();
            }
        }
        let (mut dups, mut conflicts) = (0, 0);
        for q in inserted..inserted + 200 {
            let walked = b.locate(q);
            let brute = b.locate_brute(q);
            match (walked, brute) {
                (Located::Duplicate(a), Located::Duplicate(c)) => {
                    assert_eq!(a, c);
                    dups += 1;
                }
                (Located::Conflict(a), Located::Conflict(c)) => {
                    assert!(b.conflict(a, q) && b.conflict(c, q));
                    conflicts += 1;
                }
                _ => panic!("walk and brute force disagree on point {q}"),
            }
        }
        assert!(dups >= 50 && conflicts >= 50, "{dups} {conflicts}");
    }
}
