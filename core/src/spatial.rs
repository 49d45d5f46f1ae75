//! A k-d tree over 3-D points (kiddo's immutable tree) answering k-nearest queries with
//! caller-chosen ids.

use crate::math::Real;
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
