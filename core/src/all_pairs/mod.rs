//! All-pairs shortest-path tables over the roadmap graph, with next-hop path read-out.
//!
//! The roadmap's kept edges form an undirected [`Graph`] with positive `f32` weights; from it
//! [`compute`] builds an [`AllPairs`] table: an `n x n` distance matrix and an `n x n`
//! next-hop matrix ([`NextHop`], `u16` entries up to 65,535 nodes, so about 6 bytes per
//! pair), from which any shortest path is read in `O(path length)`.
//!
//! Two engines build the same table (same reachability exactly, distances to float
//! rounding, which may also pick a different one of several equally short paths):
//! - [`Engine::FloydWarshall`]: blocked Floyd-Warshall (the paper's algorithm), `O(n^3)`,
//!   tiles of [`FW_TILE`] nodes, vectorised inner loop, rayon over tiles; nodes are
//!   renumbered internally in a nested-dissection order so that the kernel can skip the
//!   relaxations through still-infinite entries (most of them on sparse graphs).
//! - [`Engine::Dijkstra`]: Dijkstra from every source over the CSR graph with a binary heap,
//!   `O(n (n + m) log n)`, rayon over sources.
//!
//! [`Engine::Auto`] picks Dijkstra for sparse graphs (see [`DENSE_DEGREE_RATIO`]).
//! Every table is identical bit for bit whatever the rayon thread count: rows (Dijkstra)
//! and tiles (Floyd-Warshall) are computed independently in a fixed order with fixed
//! tie-breaks. Both engines check a [`Termination`] regularly and return
//! [`AllPairsError::Cancelled`] when it fires.

mod dijkstra;
mod floyd_warshall;
mod graph;
mod table;

#[cfg(test)]
mod tests;

pub use graph::{Graph, GraphError};
pub use table::{AllPairs, NextHop, PathIter};

use crate::termination::Termination;
use table::Hop;
use thiserror::Error;

/// Tile edge (nodes) of the blocked Floyd-Warshall engine; a tile is `FW_TILE^2` `f32`
/// distances plus as many `u16` hops (24 KiB at 64), so the tiles of one product update
/// stay in L1/L2 (32 and 128 measured no better; see `benches/README.md`).
pub const FW_TILE: usize = floyd_warshall::TILE;

/// [`Engine::Auto`] chooses Dijkstra when `average degree * DENSE_DEGREE_RATIO < n`,
/// Floyd-Warshall otherwise.
///
/// Dijkstra from every source costs about `n^2 (degree * c_e + c_v)` (`c_e` an edge
/// relaxation, `c_v` a heap pop) and Floyd-Warshall at most `n^3 * c_f` (`c_f` one lane of
/// the vectorised min, less on sparse graphs where it skips infinite work), so Dijkstra
/// wins while `degree` is below a fraction of `n`. Measured on random geometric graphs:
/// the engines cross at degree ~220 for n = 2,000 (one thread); at n = 4,000 Dijkstra is
/// still 2x faster at degree 227; at n = 1,000 the two stay within 10% of each other up to
/// degree 69. See `benches/README.md`.
pub const DENSE_DEGREE_RATIO: usize = 8;

/// Which algorithm builds the table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Engine {
    /// Dijkstra on sparse graphs, Floyd-Warshall on dense ones ([`DENSE_DEGREE_RATIO`]).
    #[default]
    Auto,
    /// Blocked, parallel Floyd-Warshall.
    FloydWarshall,
    /// Dijkstra from every source, parallel over sources.
    Dijkstra,
}

impl Engine {
    /// The engine [`compute`] will run for `graph` (`Auto` resolved; the others unchanged).
    ///
    /// ```
    /// use armplan_core::all_pairs::{Engine, Graph};
    /// let path: Vec<_> = (0..99).map(|i| (i, i + 1, 1.0)).collect();
    /// let g = Graph::from_edges(100, &path).unwrap();
    /// assert_eq!(Engine::Auto.resolve(&g), Engine::Dijkstra);
    /// let complete: Vec<_> = (0..10).flat_map(|i| (i + 1..10).map(move |j| (i, j, 1.0))).collect();
    /// let g = Graph::from_edges(10, &complete).unwrap();
    /// assert_eq!(Engine::Auto.resolve(&g), Engine::FloydWarshall);
    /// ```
    pub fn resolve(self, graph: &Graph) -> Engine {
        match self {
            Engine::Auto => {
                // average degree * ratio < n  <=>  2 m * ratio < n^2
                let directed = 2 * graph.edge_count() as u128;
                let n = graph.n() as u128;
                if directed * (DENSE_DEGREE_RATIO as u128) < n * n {
                    Engine::Dijkstra
                } else {
                    Engine::FloydWarshall
                }
            }
            other => other,
        }
    }
}

/// Why a table could not be built or read.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum AllPairsError {
    /// The [`Termination`] fired before the table was complete.
    #[error("all-pairs computation cancelled")]
    Cancelled,
    /// `n * n` entries do not fit in memory addressing.
    #[error("a table of {n} nodes is too large")]
    TooLarge {
        /// The node count.
        n: usize,
    },
    /// A raw array passed to [`AllPairs::from_raw`] has the wrong length.
    #[error("raw table array `{array}` has {actual} entries, expected {expected}")]
    RawLength {
        /// `"dist"` or `"next"`.
        array: &'static str,
        /// `n * n`.
        expected: usize,
        /// What was given.
        actual: usize,
    },
    /// The next-hop variant passed to [`AllPairs::from_raw`] cannot name `n` nodes.
    #[error("next-hop entries cannot name {n} nodes (at most {max})")]
    HopWidth {
        /// The node count.
        n: usize,
        /// The most the given variant can hold.
        max: usize,
    },
    /// Path read-out broke off: the next-hop matrix is corrupt (never the case for a table
    /// built by [`compute`]).
    #[error("corrupt next-hop table: path {s} -> {t} broke off after {hops} hops")]
    CorruptPath {
        /// Source.
        s: u32,
        /// Target.
        t: u32,
        /// Hops walked before giving up.
        hops: usize,
    },
}

/// Builds the all-pairs table of `graph` with `engine`.
///
/// Next hops are `u16` when `n <= NextHop::U16_MAX_NODES`, `u32` otherwise. The result is
/// the same bit for bit whatever the rayon thread count (it runs on the current rayon
/// pool; use `ThreadPool::install` to choose one).
///
/// # Errors
/// [`AllPairsError::Cancelled`] if `term` fires (checked before every Dijkstra source and
/// every Floyd-Warshall k-block, so within a fraction of a second);
/// [`AllPairsError::TooLarge`] if `n * n` overflows `usize`.
///
/// # Complexity
/// Floyd-Warshall `O(n^3)` time; Dijkstra `O(n (n + m) log n)` time; both `O(n^2)` memory
/// (6 or 8 bytes per pair for the result; Floyd-Warshall also holds a tiled working copy
/// of 6 bytes per pair, `n` rounded up to a multiple of [`FW_TILE`], while it runs).
///
/// ```
/// use armplan_core::all_pairs::{compute, Engine, Graph};
/// use armplan_core::termination::Termination;
/// // A square 0-1-2-3-0 with unit sides and one diagonal 0-2 of length 1.5.
/// let g = Graph::from_edges(4, &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 0, 1.0), (0, 2, 1.5)])
///     .unwrap();
/// for engine in [Engine::FloydWarshall, Engine::Dijkstra] {
///     let t = compute(&g, engine, &Termination::never()).unwrap();
///     assert_eq!(t.distance(1, 3), Some(2.0));
///     assert_eq!(t.distance(0, 2), Some(1.5));
///     assert_eq!(t.path(0, 2).unwrap().collect::<Vec<_>>(), vec![0, 2]);
/// }
/// ```
pub fn compute(
    graph: &Graph,
    engine: Engine,
    term: &Termination,
) -> Result<AllPairs, AllPairsError> {
    let width = if NextHop::entry_bytes(graph.n()) == 2 {
        HopWidth::U16
    } else {
        HopWidth::U32
    };
    compute_with_width(graph, engine, term, width)
}

/// The entry width of the next-hop matrix an engine writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum HopWidth {
    U16,
    U32,
}

/// [`compute`] with the hop width forced (`U16` only valid for `n <= U16_MAX_NODES`), so
/// tests cover the `u32` variant on small graphs.
pub(crate) fn compute_with_width(
    graph: &Graph,
    engine: Engine,
    term: &Termination,
    width: HopWidth,
) -> Result<AllPairs, AllPairsError> {
    let n = graph.n();
    let entries = n.checked_mul(n).ok_or(AllPairsError::TooLarge { n })?;
    debug_assert!(width == HopWidth::U32 || n <= NextHop::U16_MAX_NODES);
    let engine = engine.resolve(graph);
    let mut dist = Vec::new();
    let next = match width {
        HopWidth::U16 => NextHop::U16(run::<u16>(graph, engine, term, entries, &mut dist)?),
        HopWidth::U32 => NextHop::U32(run::<u32>(graph, engine, term, entries, &mut dist)?),
    };
    Ok(AllPairs::from_parts(n, dist, next))
}

fn run<H: Hop>(
    graph: &Graph,
    engine: Engine,
    term: &Termination,
    entries: usize,
    dist: &mut Vec<f32>,
) -> Result<Vec<H>, AllPairsError> {
    match engine {
        Engine::Dijkstra => {
            // Zeroed allocations are lazily mapped; each worker fills its own rows.
            *dist = vec![0.0; entries];
            let mut next = vec![H::from_node(0); entries];
            dijkstra::fill(graph, term, dist, &mut next)?;
            Ok(next)
        }
        Engine::FloydWarshall | Engine::Auto => {
            let (d, next) = floyd_warshall::run::<H>(graph, term)?;
            *dist = d;
            Ok(next)
        }
    }
}

impl Engine {
    /// The wire name: `"auto"`, `"floyd_warshall"` or `"dijkstra"`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Auto => "auto",
            Engine::FloydWarshall => "floyd_warshall",
            Engine::Dijkstra => "dijkstra",
        }
    }

    /// The engine of a wire name.
    pub fn from_name(name: &str) -> Option<Engine> {
        [Engine::Auto, Engine::FloydWarshall, Engine::Dijkstra]
            .into_iter()
            .find(|e| e.name() == name)
    }

    /// A stable one-byte code (scene hash, storage format).
    pub fn code(self) -> u8 {
        match self {
            Engine::Auto => 0,
            Engine::FloydWarshall => 1,
            Engine::Dijkstra => 2,
        }
    }

    /// The code of a wire name (0 for unknown names).
    pub fn code_of_name(name: &str) -> u8 {
        Engine::from_name(name).map_or(0, Engine::code)
    }

    /// The wire name of a code (`"auto"` for unknown codes).
    pub fn name_of_code(code: u8) -> &'static str {
        [Engine::Auto, Engine::FloydWarshall, Engine::Dijkstra]
            .into_iter()
            .find(|e| e.code() == code)
            .unwrap_or(Engine::Auto)
            .name()
    }
}
