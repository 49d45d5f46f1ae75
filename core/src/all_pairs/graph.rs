//! The input of the all-pairs engines: an undirected weighted graph in CSR form.

use thiserror::Error;

/// Why an edge list was rejected by [`Graph::from_edges`].
#[derive(Clone, Debug, PartialEq, Error)]
pub enum GraphError {
    /// More nodes than `u32` ids can name with one value left over for the next-hop
    /// sentinel (`n` must be at most `u32::MAX`).
    #[error("{n} nodes is more than the {max} that u32 ids allow")]
    TooManyNodes {
        /// The requested node count.
        n: usize,
        /// The largest node count allowed.
        max: usize,
    },
    /// An edge names a node id `>= n`.
    #[error("edge {edge}: node {node} out of range (n = {n})")]
    NodeOutOfRange {
        /// Index of the edge in the input list.
        edge: usize,
        /// The offending node id.
        node: u32,
        /// The node count.
        n: usize,
    },
    /// An edge joins a node to itself.
    #[error("edge {edge}: self-loop at node {node}")]
    SelfLoop {
        /// Index of the edge in the input list.
        edge: usize,
        /// The node.
        node: u32,
    },
    /// An edge weight is NaN, infinite, zero or negative.
    #[error("edge {edge}: weight {weight} is not finite and > 0")]
    InvalidWeight {
        /// Index of the edge in the input list.
        edge: usize,
        /// The offending weight.
        weight: f32,
    },
}

/// An undirected graph with positive finite `f32` edge weights, stored as compressed sparse
/// rows (CSR): the neighbours of node `u` are `adj[offsets[u]..offsets[u + 1]]`, sorted by
/// neighbour id. Every undirected edge is stored once in each direction.
///
/// Node ids are `u32` in `0..n`. Built only through [`Graph::from_edges`], so every stored
/// weight is finite and `> 0`, there are no self-loops and no parallel edges.
#[derive(Clone, Debug, PartialEq)]
pub struct Graph {
    n: usize,
    offsets: Vec<usize>,
    adj: Vec<(u32, f32)>,
}

impl Graph {
    /// The largest node count a graph may have (`u32::MAX`: ids `0..u32::MAX`, the value
    /// `u32::MAX` is kept free as the next-hop sentinel).
    pub const MAX_NODES: usize = u32::MAX as usize;

    /// Builds a graph of `n` nodes from an undirected edge list `(u, v, weight)`.
    ///
    /// Parallel edges (in either orientation) are merged, keeping the minimum weight.
    ///
    /// # Errors
    /// [`GraphError::TooManyNodes`] if `n > Graph::MAX_NODES`; for the first bad edge in
    /// list order, [`GraphError::NodeOutOfRange`] (an id `>= n`), [`GraphError::SelfLoop`]
    /// or [`GraphError::InvalidWeight`] (NaN, infinite, zero or negative).
    ///
    /// # Complexity
    /// `O(n + m log m)` time and `O(n + m)` memory for `m` input edges.
    ///
    /// ```
    /// use armplan_core::all_pairs::{Graph, GraphError};
    /// let g = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 2.0), (1, 0, 0.5)]).unwrap();
    /// assert_eq!(g.edge_count(), 2);
    /// assert_eq!(g.neighbors(1).collect::<Vec<_>>(), vec![(0, 0.5), (2, 2.0)]);
    /// assert!(matches!(Graph::from_edges(2, &[(0, 0, 1.0)]), Err(GraphError::SelfLoop { .. })));
    /// ```
    pub fn from_edges(n: usize, edges: &[(u32, u32, f32)]) -> Result<Self, GraphError> {
        if n > Self::MAX_NODES {
            return Err(GraphError::TooManyNodes {
                n,
                max: Self::MAX_NODES,
            });
        }
        let mut directed: Vec<(u32, u32, f32)> = Vec::with_capacity(edges.len() * 2);
        for (edge, &(u, v, w)) in edges.iter().enumerate() {
            for node in [u, v] {
                if node as usize >= n {
                    return Err(GraphError::NodeOutOfRange { edge, node, n });
                }
            }
            if u == v {
                return Err(GraphError::SelfLoop { edge, node: u });
            }
            if !(w.is_finite() && w > 0.0) {
                return Err(GraphError::InvalidWeight { edge, weight: w });
            }
            directed.push((u, v, w));
            directed.push((v, u, w));
        }
        // Sorting by (source, target, weight) puts the lightest parallel edge first.
        directed.sort_unstable_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
        directed.dedup_by(|later, first| later.0 == first.0 && later.1 == first.1);

        let mut offsets = vec![0usize; n + 1];
        for &(u, _, _) in &directed {
            offsets[u as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let adj = directed.into_iter().map(|(_, v, w)| (v, w)).collect();
        Ok(Self { n, offsets, adj })
    }

    /// The number of nodes.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of distinct undirected edges (after merging parallel edges).
    pub fn edge_count(&self) -> usize {
        self.adj.len() / 2
    }

    /// The degree of node `u`.
    ///
    /// # Panics
    /// If `u >= n`.
    pub fn degree(&self, u: u32) -> usize {
        self.offsets[u as usize + 1] - self.offsets[u as usize]
    }

    /// The neighbours of `u` with edge weights, in increasing neighbour id.
    ///
    /// # Panics
    /// If `u >= n`.
    ///
    /// # Complexity
    /// `O(1)` to create, `O(degree)` to exhaust.
    pub fn neighbors(&self, u: u32) -> impl ExactSizeIterator<Item = (u32, f32)> + '_ {
        self.adjacency(u).iter().copied()
    }

    /// The neighbour slice of `u` (what [`Self::neighbors`] iterates).
    pub(crate) fn adjacency(&self, u: u32) -> &[(u32, f32)] {
        &self.adj[self.offsets[u as usize]..self.offsets[u as usize + 1]]
    }

    /// Connected components: a component id per node and the number of components.
    /// Components are numbered `0..count` in order of their smallest node id.
    ///
    /// # Complexity
    /// `O(n + m)` time, `O(n)` extra memory (iterative, no recursion).
    ///
    /// ```
    /// use armplan_core::all_pairs::Graph;
    /// let g = Graph::from_edges(5, &[(0, 2, 1.0), (3, 4, 1.0)]).unwrap();
    /// assert_eq!(g.components(), (vec![0, 1, 0, 2, 2], 3));
    /// ```
    pub fn components(&self) -> (Vec<u32>, usize) {
        const UNSEEN: u32 = u32::MAX;
        let mut comp = vec![UNSEEN; self.n];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for start in 0..self.n {
            if comp[start] != UNSEEN {
                continue;
            }
            comp[start] = count;
            stack.push(start as u32);
            while let Some(u) = stack.pop() {
                for &(v, _) in self.adjacency(u) {
                    if comp[v as usize] == UNSEEN {
                        comp[v as usize] = count;
                        stack.push(v);
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_reports_first_bad_edge() {
        assert_eq!(
            Graph::from_edges(2, &[(0, 1, 1.0), (0, 2, 1.0)]),
            Err(GraphError::NodeOutOfRange {
                edge: 1,
                node: 2,
                n: 2
            })
        );
        assert_eq!(
            Graph::from_edges(2, &[(1, 1, 1.0)]),
            Err(GraphError::SelfLoop { edge: 0, node: 1 })
        );
        for w in [0.0, -1.0, f32::INFINITY, f32::NAN] {
            assert!(matches!(
                Graph::from_edges(2, &[(0, 1, w)]),
                Err(GraphError::InvalidWeight { edge: 0, .. })
            ));
        }
    }

    #[test]
    fn parallel_edges_keep_minimum_and_csr_is_symmetric() {
        let g =
            Graph::from_edges(4, &[(2, 0, 3.0), (0, 2, 1.5), (0, 1, 1.0), (3, 0, 2.0)]).unwrap();
        assert_eq!(g.n(), 4);
        assert_eq!(g.edge_count(), 3);
        assert_eq!(
            g.neighbors(0).collect::<Vec<_>>(),
            vec![(1, 1.0), (2, 1.5), (3, 2.0)]
        );
        assert_eq!(g.neighbors(2).collect::<Vec<_>>(), vec![(0, 1.5)]);
        assert_eq!(g.degree(0), 3);
        for u in 0..4 {
            for (v, w) in g.neighbors(u) {
                assert!(g.neighbors(v).any(|(x, wx)| x == u && wx == w));
            }
        }
    }

    #[test]
    fn empty_and_isolated() {
        let g = Graph::from_edges(0, &[]).unwrap();
        assert_eq!(g.components(), (vec![], 0));
        let g = Graph::from_edges(3, &[]).unwrap();
        assert_eq!(g.edge_count(), 0);
        assert_eq!(g.components(), (vec![0, 1, 2], 3));
    }
}
