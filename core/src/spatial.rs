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
/// [`crate::robot::joint_distance`]), for roadmap nodes. The tree has the vectors' own
/// dimension for 1 to 8 joints (a tree padded with constant dimensions spends its splits
/// on them: a 12-D tree over the paper arm's 5-D nodes took a quarter of a table-path
/// query); longer vectors are padded with zeros to [`MAX_DOF`], which changes no distance.
pub struct ConfigIndex {
    tree: Option<Tree>,
    len: usize,
}

/// A k-d tree of the index's dimension.
enum Tree {
    D1(ImmutableKdTree<Real, 1>),
    D2(ImmutableKdTree<Real, 2>),
    D3(ImmutableKdTree<Real, 3>),
    D4(ImmutableKdTree<Real, 4>),
    D5(ImmutableKdTree<Real, 5>),
    D6(ImmutableKdTree<Real, 6>),
    D7(ImmutableKdTree<Real, 7>),
    D8(ImmutableKdTree<Real, 8>),
    Padded(ImmutableKdTree<Real, MAX_DOF>),
}

impl std::fmt::Debug for ConfigIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConfigIndex")
            .field("configs", &self.len)
            .finish()
    }
}

/// `q` zero-padded (or cut) to `K` values.
fn padded<const K: usize>(q: &[Real]) -> [Real; K] {
    let mut p = [0.0; K];
    let n = q.len().min(K);
    p[..n].copy_from_slice(&q[..n]);
    p
}

fn tree_of<const K: usize>(configs: &[Real], dof: usize) -> Option<ImmutableKdTree<Real, K>> {
    let rows: Vec<[Real; K]> = configs.chunks_exact(dof).map(padded::<K>).collect();
    if rows.is_empty() {
        None
    } else {
        ImmutableKdTree::new_from_slice(&rows).ok()
    }
}

fn nearest_n_of<const K: usize>(
    tree: &ImmutableKdTree<Real, K>,
    q: &[Real],
    k: NonZero<usize>,
) -> Vec<(Real, u32)> {
    tree.query(&padded::<K>(q))
        .nearest_n::<SquaredEuclidean<Real>>(k)
        .execute()
        .into_iter()
        .map(|r| (r.distance, r.item))
        .collect()
}

fn nearest_one_of<const K: usize>(tree: &ImmutableKdTree<Real, K>, q: &[Real]) -> (u32, Real) {
    let r = tree
        .query(&padded::<K>(q))
        .nearest_one::<SquaredEuclidean<Real>>()
        .execute();
    (r.item, r.distance)
}

/// Runs `$body` with `$t` bound to the tree of whatever dimension `$tree` has.
macro_rules! with_tree {
    ($tree:expr, $t:ident => $body:expr) => {
        match $tree {
            Tree::D1($t) => $body,
            Tree::D2($t) => $body,
            Tree::D3($t) => $body,
            Tree::D4($t) => $body,
            Tree::D5($t) => $body,
            Tree::D6($t) => $body,
            Tree::D7($t) => $body,
            Tree::D8($t) => $body,
            Tree::Padded($t) => $body,
        }
    };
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
        let tree = match dof {
            1 => tree_of::<1>(configs, dof).map(Tree::D1),
            2 => tree_of::<2>(configs, dof).map(Tree::D2),
            3 => tree_of::<3>(configs, dof).map(Tree::D3),
            4 => tree_of::<4>(configs, dof).map(Tree::D4),
            5 => tree_of::<5>(configs, dof).map(Tree::D5),
            6 => tree_of::<6>(configs, dof).map(Tree::D6),
            7 => tree_of::<7>(configs, dof).map(Tree::D7),
            8 => tree_of::<8>(configs, dof).map(Tree::D8),
            _ => tree_of::<MAX_DOF>(configs, dof).map(Tree::Padded),
        };
        Self {
            tree,
            len: configs.len() / dof,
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
        let mut found = with_tree!(tree, t => nearest_n_of(t, q, k));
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
        Some(with_tree!(tree, t => nearest_one_of(t, q)))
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The per-dimension trees and the padded one answer as a brute-force scan does, for
    /// every dimension a robot may have.
    #[test]
    fn config_nearest_matches_a_scan_in_every_dimension() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for dof in 1..=MAX_DOF {
            let configs: Vec<Real> = (0..300 * dof)
                .map(|_| rng.random_range(-3.0..3.0))
                .collect();
            let index = ConfigIndex::new(&configs, dof);
            assert_eq!(index.len(), 300);
            for _ in 0..20 {
                let q: Vec<Real> = (0..dof).map(|_| rng.random_range(-3.5..3.5)).collect();
                let mut scan: Vec<(Real, u32)> = configs
                    .chunks_exact(dof)
                    .enumerate()
                    .map(|(i, c)| (crate::robot::joint_distance(c, &q), i as u32))
                    .collect();
                scan.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let want: Vec<u32> = scan.iter().take(7).map(|x| x.1).collect();
                assert_eq!(index.nearest(&q, 7), want, "dof {dof}");
                assert_eq!(
                    index.nearest_one(&q).map(|x| x.0),
                    Some(want[0]),
                    "dof {dof}"
                );
            }
        }
        assert!(ConfigIndex::new(&[], 3).nearest(&[0.0; 3], 2).is_empty());
    }
}
