//! k-d trees (kiddo's immutable tree) answering k-nearest queries: over 3-D points with
//! caller-chosen ids ([`PointIndex`]), and over joint vectors ([`ConfigIndex`]).

use crate::math::{MAX_DOF, Real};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZero;

/// Nearest-neighbour index over a fixed set of points.
pub struct PointIndex {
    tree: Option<ImmutableKdTree<Real, 3>>,
    ids: Vec<u32>,
}

impl std::fmt::Debug for PointIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PointIndex")
            .field("points", &self.ids.len())
            .finish()
    }
}

impl PointIndex {
    /// Indexes `points`, point `i` answering as `ids[i]`.
    ///
    /// # Complexity
    /// `O(n log n)`.
    ///
    /// ```
    /// use armplan_core::spatial::PointIndex;
    /// let idx = PointIndex::new(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]], vec![10, 11, 12]);
    /// assert_eq!(idx.nearest(&[0.9, 0.0, 0.0], 2), vec![11, 10]);
    /// ```
    pub fn new(points: &[[Real; 3]], ids: Vec<u32>) -> Self {
        assert_eq!(points.len(), ids.len());
        let tree = if points.is_empty() {
            None
        } else {
            ImmutableKdTree::new_from_slice(points).ok()
        };
        Self { tree, ids }
    }

    /// The ids of the (up to) `k` points nearest to `p`, nearest first.
    ///
    /// # Complexity
    /// `O(k log n)` expected.
    pub fn nearest(&self, p: &[Real; 3], k: usize) -> Vec<u32> {
        let (Some(tree), Some(k)) = (&self.tree, NonZero::new(k.min(self.ids.len()))) else {
            return Vec::new();
        };
        tree.query(p)
            .nearest_n::<SquaredEuclidean<Real>>(k)
            .execute()
            .into_iter()
            .map(|r| self.ids[r.item as usize])
            .collect()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// Nearest-neighbour index over joint vectors (joint space, Euclidean: the metric of
/// [`crate::robot::joint_distance`]), for roadmap nodes. Vectors of any length up to
/// [`MAX_DOF`] are padded with zeros, which changes no distance.
pub struct ConfigIndex {
    tree: Option<ImmutableKdTree<Real, MAX_DOF>>,
    len: usize,
}

impl std::fmt::Debug for ConfigIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConfigIndex")
            .field("configs", &self.len)
            .finish()
    }
}

fn padded(q: &[Real]) -> [Real; MAX_DOF] {
    let mut p = [0.0; MAX_DOF];
    p[..q.len()].copy_from_slice(q);
    p
}

impl ConfigIndex {
    /// Indexes `configs` (row-major, `dof` values each); configuration `i` answers as `i`.
    ///
    /// # Panics
    /// If `dof` is 0 or above [`MAX_DOF`], or `configs.len()` is not a multiple of it.
    ///
    /// # Complexity
    /// `O(n log n)`.
    ///
    /// ```
    /// use armplan_core::spatial::ConfigIndex;
    /// let idx = ConfigIndex::new(&[0.0, 0.0, 1.0, 1.0, 3.0, 0.0], 2);
    /// assert_eq!(idx.nearest(&[0.9, 0.8], 2), vec![1, 0]);
    /// ```
    pub fn new(configs: &[Real], dof: usize) -> Self {
        assert!(dof > 0 && dof <= MAX_DOF && configs.len().is_multiple_of(dof));
        let rows: Vec<[Real; MAX_DOF]> = configs.chunks_exact(dof).map(padded).collect();
        let tree = if rows.is_empty() {
            None
        } else {
            ImmutableKdTree::new_from_slice(&rows).ok()
        };
        Self {
            tree,
            len: rows.len(),
        }
    }

    /// The indices of the (up to) `k` configurations nearest to `q`, nearest first (ties
    /// in index order).
    ///
    /// # Complexity
    /// `O(k log n)` expected; worse in high dimension when the configurations are sparse.
    pub fn nearest(&self, q: &[Real], k: usize) -> Vec<u32> {
        let (Some(tree), Some(k)) = (&self.tree, NonZero::new(k.min(self.len))) else {
            return Vec::new();
        };
        let mut found: Vec<(Real, u32)> = tree
            .query(&padded(q))
            .nearest_n::<SquaredEuclidean<Real>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.distance, r.item))
            .collect();
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        found.into_iter().map(|(_, i)| i).collect()
    }

    /// The index and squared distance of the configuration nearest to `q` (`None` when
    /// empty).
    ///
    /// # Complexity
    /// `O(log n)` expected.
    pub fn nearest_one(&self, q: &[Real]) -> Option<(u32, Real)> {
        let tree = self.tree.as_ref()?;
        let r = tree
            .query(&padded(q))
            .nearest_one::<SquaredEuclidean<Real>>()
            .execute();
        Some((r.item, r.distance))
    }

    /// Number of configurations.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}
