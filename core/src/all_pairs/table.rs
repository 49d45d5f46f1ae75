//! The all-pairs table: a row-major distance matrix plus a next-hop matrix, and path read-out.

use super::AllPairsError;

/// An entry type of the next-hop matrix (`u16` or `u32`), with its sentinel for "no hop".
pub(crate) trait Hop: Copy + Send + Sync + PartialEq + 'static {
    /// "No next hop": `s == t` or `t` unreachable from `s`.
    const SENTINEL: Self;
    /// The entry naming node `v` (`v` must be below the sentinel).
    fn from_node(v: u32) -> Self;
    /// The node this entry names (the sentinel converts to its own value).
    fn node(self) -> u32;
}

impl Hop for u16 {
    const SENTINEL: Self = u16::MAX;
    #[inline(always)]
    fn from_node(v: u32) -> Self {
        debug_assert!(v < u32::from(u16::MAX));
        v as u16
    }
    #[inline(always)]
    fn node(self) -> u32 {
        u32::from(self)
    }
}

impl Hop for u32 {
    const SENTINEL: Self = u32::MAX;
    #[inline(always)]
    fn from_node(v: u32) -> Self {
        v
    }
    #[inline(always)]
    fn node(self) -> u32 {
        self
    }
}

/// The next-hop matrix, row-major: entry `s * n + t` is the node after `s` on a shortest
/// `s -> t` path (`t` itself when the path is one edge), or the variant's sentinel
/// (all ones) when `s == t` or `t` is unreachable from `s`.
///
/// Tables with at most [`NextHop::U16_MAX_NODES`] nodes use `u16` entries (so a table costs
/// 6 bytes per entry with its `f32` distance), larger ones `u32`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NextHop {
    /// Entries for `n <= 65,535`; sentinel [`NextHop::SENTINEL_U16`].
    U16(Vec<u16>),
    /// Entries for any `n <= u32::MAX`; sentinel [`NextHop::SENTINEL_U32`].
    U32(Vec<u32>),
}

impl NextHop {
    /// The "no hop" value of the `u16` variant.
    pub const SENTINEL_U16: u16 = u16::MAX;
    /// The "no hop" value of the `u32` variant.
    pub const SENTINEL_U32: u32 = u32::MAX;
    /// The largest node count the `u16` variant can hold (ids `0..=65,534`, one value kept
    /// as the sentinel). Engines choose `U16` exactly when `n <= U16_MAX_NODES`.
    pub const U16_MAX_NODES: usize = u16::MAX as usize;

    /// Bytes per entry of the table the engines write for `n` nodes: 2 (`u16`) when
    /// `n <= U16_MAX_NODES`, else 4. The one rule writers and readers of stored tables
    /// share.
    pub const fn entry_bytes(n: usize) -> usize {
        if n <= Self::U16_MAX_NODES { 2 } else { 4 }
    }

    /// The number of entries (`n * n` in a valid table).
    pub fn len(&self) -> usize {
        match self {
            Self::U16(v) => v.len(),
            Self::U32(v) => v.len(),
        }
    }

    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entry `i` as a node id, `None` for the sentinel.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn get(&self, i: usize) -> Option<u32> {
        match self {
            Self::U16(v) => Some(v[i]).filter(|&h| h != u16::SENTINEL).map(u32::from),
            Self::U32(v) => Some(v[i]).filter(|&h| h != u32::SENTINEL),
        }
    }

    /// Heap bytes held (capacity, not length).
    pub fn bytes(&self) -> usize {
        match self {
            Self::U16(v) => v.capacity() * size_of::<u16>(),
            Self::U32(v) => v.capacity() * size_of::<u32>(),
        }
    }
}

/// All-pairs shortest-path distances and next hops of an undirected graph with `n` nodes.
///
/// `dist[s * n + t]` is the length of a shortest `s -> t` path (`0` on the diagonal,
/// `f32::INFINITY` when unreachable); the next-hop matrix ([`NextHop`]) lets any path be
/// read in `O(path length)`. Built by [`super::compute`] or, from persisted arrays, by
/// [`AllPairs::from_raw`].
///
/// ```
/// use armplan_core::all_pairs::{compute, Engine, Graph};
/// use armplan_core::termination::Termination;
/// // 0 -1- 1 -1- 2, plus a long direct edge 0 -5- 2; node 3 is isolated.
/// let g = Graph::from_edges(4, &[(0, 1, 1.0), (1, 2, 1.0), (0, 2, 5.0)]).unwrap();
/// let table = compute(&g, Engine::Auto, &Termination::never()).unwrap();
/// assert_eq!(table.distance(0, 2), Some(2.0));
/// assert_eq!(table.next_hop(0, 2), Some(1));
/// assert_eq!(table.path(0, 2).unwrap().collect::<Vec<_>>(), vec![0, 1, 2]);
/// assert_eq!(table.distance(0, 3), None);
/// assert!(table.path(0, 3).is_none());
/// let mut buf = Vec::new();
/// assert_eq!(table.path_into(2, 0, &mut buf), Ok(true));
/// assert_eq!(buf, vec![2, 1, 0]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct AllPairs {
    n: usize,
    dist: Vec<f32>,
    next: NextHop,
}

impl AllPairs {
    /// Assembles a table from arrays the engines filled (lengths already right).
    pub(crate) fn from_parts(n: usize, dist: Vec<f32>, next: NextHop) -> Self {
        debug_assert_eq!(dist.len(), n * n);
        debug_assert_eq!(next.len(), n * n);
        Self { n, dist, next }
    }

    /// Rebuilds a table from its raw arrays (as returned by [`Self::dist_slice`] and
    /// [`Self::next_hop_raw`], or by [`Self::into_raw`]), e.g. after reading them from disk.
    ///
    /// Only shapes are checked, in `O(1)`: entry values are not, so a corrupt next-hop
    /// array is caught later by [`Self::path_into`] (which never loops or panics on one).
    ///
    /// # Errors
    /// [`AllPairsError::TooLarge`] if `n * n` overflows; [`AllPairsError::RawLength`] if
    /// either array's length is not `n * n`; [`AllPairsError::HopWidth`] if the `U16`
    /// variant is given for `n > NextHop::U16_MAX_NODES` or `n > u32::MAX`.
    ///
    /// ```
    /// use armplan_core::all_pairs::{AllPairs, AllPairsError, NextHop};
    /// let s = NextHop::SENTINEL_U16;
    /// let t = AllPairs::from_raw(2, vec![0.0, 1.5, 1.5, 0.0], NextHop::U16(vec![s, 1, 0, s])).unwrap();
    /// assert_eq!(t.distance(1, 0), Some(1.5));
    /// assert!(matches!(
    ///     AllPairs::from_raw(2, vec![0.0; 3], NextHop::U16(vec![s; 4])),
    ///     Err(AllPairsError::RawLength { .. })
    /// ));
    /// ```
    pub fn from_raw(n: usize, dist: Vec<f32>, next: NextHop) -> Result<Self, AllPairsError> {
        let entries = n.checked_mul(n).ok_or(AllPairsError::TooLarge { n })?;
        if dist.len() != entries {
            return Err(AllPairsError::RawLength {
                array: "dist",
                expected: entries,
                actual: dist.len(),
            });
        }
        if next.len() != entries {
            return Err(AllPairsError::RawLength {
                array: "next",
                expected: entries,
                actual: next.len(),
            });
        }
        let max = match next {
            NextHop::U16(_) => NextHop::U16_MAX_NODES,
            NextHop::U32(_) => u32::MAX as usize,
        };
        if n > max {
            return Err(AllPairsError::HopWidth { n, max });
        }
        Ok(Self { n, dist, next })
    }

    /// Takes the table apart into `(n, dist, next)`, the inverse of [`Self::from_raw`].
    pub fn into_raw(self) -> (usize, Vec<f32>, NextHop) {
        (self.n, self.dist, self.next)
    }

    /// The number of nodes.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The row-major `n * n` distance matrix (`f32::INFINITY` = unreachable).
    pub fn dist_slice(&self) -> &[f32] {
        &self.dist
    }

    /// Row `s` of the distance matrix: the distances from `s` to every node.
    ///
    /// # Panics
    /// If `s >= n`.
    pub fn dist_row(&self, s: u32) -> &[f32] {
        let s = s as usize;
        &self.dist[s * self.n..(s + 1) * self.n]
    }

    /// The raw next-hop matrix.
    pub fn next_hop_raw(&self) -> &NextHop {
        &self.next
    }

    /// Heap bytes held by the two matrices (about `6 n^2` with `u16` hops, `8 n^2` with
    /// `u32`).
    pub fn bytes(&self) -> usize {
        self.dist.capacity() * size_of::<f32>() + self.next.bytes()
    }

    fn index(&self, s: u32, t: u32) -> Option<usize> {
        let (s, t) = (s as usize, t as usize);
        (s < self.n && t < self.n).then(|| s * self.n + t)
    }

    /// The shortest-path distance from `s` to `t`; `None` if `t` is unreachable from `s`
    /// or either id is `>= n`. `Some(0.0)` when `s == t`.
    ///
    /// # Complexity
    /// `O(1)`.
    pub fn distance(&self, s: u32, t: u32) -> Option<f32> {
        let d = self.dist[self.index(s, t)?];
        d.is_finite().then_some(d)
    }

    /// The node after `s` on a shortest `s -> t` path (`t` itself when that path is one
    /// edge); `None` if `s == t`, `t` is unreachable from `s`, or either id is `>= n`.
    ///
    /// # Complexity
    /// `O(1)`.
    pub fn next_hop(&self, s: u32, t: u32) -> Option<u32> {
        self.next.get(self.index(s, t)?)
    }

    /// An iterator over the nodes of a shortest `s -> t` path, `s` first and `t` last
    /// (just `s` when `s == t`); `None` if `t` is unreachable from `s` or either id is
    /// `>= n`.
    ///
    /// On a corrupt table (see [`Self::from_raw`]) the iterator stops after at most `n`
    /// nodes, all `< n`, without reaching `t`; use [`Self::path_into`] to have that reported.
    ///
    /// # Complexity
    /// `O(1)` to create, `O(path length)` to exhaust; no allocation.
    pub fn path(&self, s: u32, t: u32) -> Option<PathIter<'_>> {
        self.distance(s, t)?;
        Some(PathIter {
            table: self,
            cur: Some(s),
            t,
            hops_left: self.n - 1,
        })
    }

    /// Writes the nodes of a shortest `s -> t` path into `out` (cleared first), `s` first
    /// and `t` last. Returns `Ok(true)` when written, `Ok(false)` (with `out` empty) when
    /// `t` is unreachable from `s` or either id is `>= n`.
    ///
    /// # Errors
    /// [`AllPairsError::CorruptPath`] if the next-hop walk does not reach `t` within
    /// `n - 1` hops or meets a sentinel or out-of-range entry (only possible for a table
    /// built by [`Self::from_raw`] from bad data); `out` then holds the walk so far.
    ///
    /// # Complexity
    /// `O(path length)`; allocates only if `out` must grow.
    pub fn path_into(&self, s: u32, t: u32, out: &mut Vec<u32>) -> Result<bool, AllPairsError> {
        out.clear();
        if self.distance(s, t).is_none() {
            return Ok(false);
        }
        let reached = match &self.next {
            NextHop::U16(v) => walk(v, self.n, s, t, out),
            NextHop::U32(v) => walk(v, self.n, s, t, out),
        };
        if reached {
            Ok(true)
        } else {
            Err(AllPairsError::CorruptPath {
                s,
                t,
                hops: out.len() - 1,
            })
        }
    }
}

/// Follows next hops from `s` to `t`, pushing every node; `false` if the walk breaks off.
fn walk<H: Hop>(next: &[H], n: usize, s: u32, t: u32, out: &mut Vec<u32>) -> bool {
    let row_t = t as usize;
    let mut cur = s;
    out.push(cur);
    for _ in 1..n {
        if cur == t {
            return true;
        }
        let h = next[cur as usize * n + row_t];
        if h == H::SENTINEL || h.node() as usize >= n {
            return false;
        }
        cur = h.node();
        out.push(cur);
    }
    cur == t
}

/// The nodes of one shortest path, from [`AllPairs::path`].
#[derive(Clone, Debug)]
pub struct PathIter<'a> {
    table: &'a AllPairs,
    cur: Option<u32>,
    t: u32,
    hops_left: usize,
}

impl Iterator for PathIter<'_> {
    type Item = u32;

    fn next(&mut self) -> Option<u32> {
        let cur = self.cur?;
        self.cur = if cur == self.t || self.hops_left == 0 {
            None
        } else {
            self.hops_left -= 1;
            let n = self.table.n;
            self.table
                .next_hop(cur, self.t)
                .filter(|&h| (h as usize) < n)
        };
        Some(cur)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u16 = NextHop::SENTINEL_U16;

    #[test]
    fn from_raw_checks_shapes() {
        assert!(matches!(
            AllPairs::from_raw(2, vec![0.0; 4], NextHop::U32(vec![0; 3])),
            Err(AllPairsError::RawLength { array: "next", .. })
        ));
        assert!(matches!(
            AllPairs::from_raw(70_000, vec![], NextHop::U16(vec![])),
            Err(AllPairsError::RawLength { array: "dist", .. })
        ));
        assert!(matches!(
            AllPairs::from_raw(usize::MAX, vec![], NextHop::U16(vec![])),
            Err(AllPairsError::TooLarge { .. })
        ));
        let t = AllPairs::from_raw(0, vec![], NextHop::U16(vec![])).unwrap();
        assert_eq!(t.n(), 0);
        assert_eq!(t.distance(0, 0), None);
        assert!(t.path(0, 0).is_none());
    }

    #[test]
    fn corrupt_tables_are_reported_not_looped() {
        // 3 nodes, all "reachable", but next hops form a cycle 0 -> 1 -> 0 towards 2.
        let dist = vec![0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0];
        let next = NextHop::U16(vec![S, 1, 1, 0, S, 0, 1, 1, S]);
        let t = AllPairs::from_raw(3, dist.clone(), next).unwrap();
        let mut out = vec![42];
        assert!(matches!(
            t.path_into(0, 2, &mut out),
            Err(AllPairsError::CorruptPath { s: 0, t: 2, .. })
        ));
        assert!(out.len() <= 3);
        assert!(t.path(0, 2).unwrap().count() <= 3);
        // A sentinel or out-of-range id in the middle of a path.
        let next = NextHop::U32(vec![u32::MAX, 1, 7, 0, u32::MAX, 2, 1, 1, u32::MAX]);
        let t = AllPairs::from_raw(3, dist, next).unwrap();
        assert!(t.path_into(0, 2, &mut out).is_err());
        assert_eq!(t.path(0, 2).unwrap().collect::<Vec<_>>(), vec![0]);
        assert_eq!(t.path_into(1, 2, &mut out), Ok(true));
        assert_eq!(out, vec![1, 2]);
    }

    #[test]
    fn accessors_and_bytes() {
        let t = AllPairs::from_raw(
            2,
            vec![0.0, f32::INFINITY, f32::INFINITY, 0.0],
            NextHop::U16(vec![S; 4]),
        )
        .unwrap();
        assert_eq!(t.bytes(), 4 * 4 + 4 * 2);
        assert_eq!(t.distance(0, 1), None);
        assert_eq!(t.distance(1, 1), Some(0.0));
        assert_eq!(t.next_hop(1, 1), None);
        assert_eq!(t.next_hop(5, 1), None);
        assert_eq!(t.path(1, 1).unwrap().collect::<Vec<_>>(), vec![1]);
        assert_eq!(t.dist_row(1), &[f32::INFINITY, 0.0]);
        let (n, d, h) = t.clone().into_raw();
        assert_eq!(AllPairs::from_raw(n, d, h).unwrap(), t);
    }
}
