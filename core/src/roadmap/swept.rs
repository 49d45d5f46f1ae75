//! The workspace index of a robot layer: a bounding-volume hierarchy over capsules (a
//! ball is a capsule of zero length), each holding what one link of one roadmap item can
//! occupy: a node's link, or a link over one piece of an edge's motion. An obstacle's box
//! query returns the items with a capsule that the box can reach, so a scene checks only
//! those (docs/design.md, "Robot layer and scene layer").
//!
//! Soundness is the caller's: an item's capsules must contain every point its links
//! occupy (margin included). Geometry is stored in `f32`, rounded outward: the radius is
//! grown by `1e-6 (1 + |largest coordinate|)` before rounding, which covers the rounding
//! of the end points and of the radius itself (relative `6e-8` each), so no capsule
//! shrinks; the query adds nothing else.

use crate::collision::segment_box_distance;
use crate::math::{Point3, Real, Vector3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Capsules per leaf.
const LEAF: usize = 8;

/// One capsule: core segment `a`-`b`, radius, and the item it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Capsule {
    a: [f32; 3],
    b: [f32; 3],
    radius: f32,
    item: u32,
}

impl Capsule {
    /// The capsule of segment `a`-`b` and radius `r` of `item`, rounded outward to `f32`.
    pub fn new(a: &Point3, b: &Point3, r: Real, item: u32) -> Self {
        let big = (0..3)
            .map(|k| a[k].abs().max(b[k].abs()))
            .fold(0.0, Real::max);
        let down = |p: &Point3| [p.x as f32, p.y as f32, p.z as f32];
        Self {
            a: down(a),
            b: down(b),
            radius: (r + 1e-6 * (1.0 + big)) as f32,
            item,
        }
    }

    /// Whether the capsule's box, grown by `slack`, meets the box `[qmin, qmax]` (a
    /// cheap first test in `f32`: the caller rounds the query box outward and passes the
    /// slack that covers the sums' rounding, so it never misses a capsule that the exact
    /// test would find).
    fn box_meets(&self, qmin: &[f32; 3], qmax: &[f32; 3], slack: f32) -> bool {
        let r = self.radius * (1.0 + 1e-6) + slack;
        (0..3).all(|k| {
            let (lo, hi) = (self.a[k].min(self.b[k]), self.a[k].max(self.b[k]));
            lo - r <= qmax[k] && hi + r >= qmin[k]
        })
    }

    fn ends(&self) -> (Point3, Point3) {
        let up = |p: &[f32; 3]| Point3::new(p[0].into(), p[1].into(), p[2].into());
        (up(&self.a), up(&self.b))
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: [f32; 3],
    max: [f32; 3],
    /// Leaf: `capsules[start..start + count]`; inner: children at `start` and `start + 1`.
    start: u32,
    count: u32,
}

/// A bounding-volume hierarchy over [`Capsule`]s (median splits on the widest axis).
#[derive(Clone, Debug, Default)]
pub(crate) struct SweptIndex {
    capsules: Vec<Capsule>,
    nodes: Vec<Node>,
    items: usize,
}

impl SweptIndex {
    /// Indexes `capsules` of items `0..items`.
    ///
    /// # Complexity
    /// `O(n log^2 n)` time (a median selection per level), `O(n)` memory.
    pub fn new(mut capsules: Vec<Capsule>, items: usize) -> Self {
        let mut nodes = Vec::with_capacity(2 * capsules.len() / LEAF + 1);
        if !capsules.is_empty() {
            nodes.push(Node {
                min: [0.0; 3],
                max: [0.0; 3],
                start: 0,
                count: 0,
            });
            let n = capsules.len();
            build(&mut capsules, 0, n, 0, &mut nodes);
        }
        Self {
            capsules,
            nodes,
            items,
        }
    }

    /// Items indexed.
    pub fn items(&self) -> usize {
        self.items
    }

    /// Capsules indexed.
    pub fn len(&self) -> usize {
        self.capsules.len()
    }

    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.capsules.len() * std::mem::size_of::<Capsule>()
            + self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The items with a capsule that meets the box `[min, max]` (`None`: unbounded, every
    /// item), sorted, each once.
    ///
    /// # Complexity
    /// `O(log n + k)` for `k` capsules whose boxes meet the query box; each item's
    /// capsules after its first hit cost one bit test.
    pub fn query(&self, bounds: Option<([Real; 3], [Real; 3])>) -> Vec<u32> {
        let Some((qmin, qmax)) = bounds else {
            return (0..self.items as u32).collect();
        };
        let center = Point3::from(std::array::from_fn(|k| 0.5 * (qmin[k] + qmax[k])));
        let half = Vector3::from(std::array::from_fn(|k| 0.5 * (qmax[k] - qmin[k])));
        let misses = |node: &Node| {
            (0..3).any(|k| Real::from(node.max[k]) < qmin[k] || Real::from(node.min[k]) > qmax[k])
        };
        // The query box in f32, rounded outward, and the slack of the f32 pre-test's sums
        // (four f32 epsilons of 1 + the largest query coordinate's magnitude).
        let fmin: [f32; 3] = std::array::from_fn(|k| f32_down(qmin[k]));
        let fmax: [f32; 3] = std::array::from_fn(|k| f32_up(qmax[k]));
        let scale = (0..3)
            .map(|k| qmin[k].abs().max(qmax[k].abs()))
            .fold(0.0, Real::max) as f32;
        let slack = 4.0 * f32::EPSILON * (1.0 + scale);
        // Items found already (by any subtree's search): their other capsules are
        // skipped, so each item is tested to its first hit only.
        let found_bits: Vec<AtomicU64> = (0..self.items.div_ceil(64))
            .map(|_| AtomicU64::new(0))
            .collect();
        let is_found = |item: u32| {
            found_bits[item as usize / 64].load(Ordering::Relaxed) & (1 << (item % 64)) != 0
        };
        // The subtrees below the top levels, searched in parallel.
        let mut frontier = Vec::with_capacity(2 * FRONTIER);
        if !self.nodes.is_empty() {
            frontier.push(0usize);
        }
        while frontier.len() < FRONTIER {
            let Some(at) = frontier.iter().position(|&i| self.nodes[i].count == 0) else {
                break;
            };
            let i = frontier.swap_remove(at);
            if !misses(&self.nodes[i]) {
                frontier.push(self.nodes[i].start as usize);
                frontier.push(self.nodes[i].start as usize + 1);
            }
        }
        let mut found: Vec<u32> = frontier
            .par_iter()
            .flat_map_iter(|&root| {
                let mut out = Vec::new();
                let mut stack = vec![root];
                while let Some(i) = stack.pop() {
                    let node = &self.nodes[i];
                    if misses(node) {
                        continue;
                    }
                    if node.count == 0 {
                        stack.push(node.start as usize);
                        stack.push(node.start as usize + 1);
                        continue;
                    }
                    let range = node.start as usize..(node.start + node.count) as usize;
                    for c in &self.capsules[range] {
                        if is_found(c.item) || !c.box_meets(&fmin, &fmax, slack) {
                            continue;
                        }
                        let (a, b) = c.ends();
                        let d = segment_box_distance(
                            &Point3::from(a - center),
                            &Point3::from(b - center),
                            &half,
                        );
                        if d < Real::from(c.radius) {
                            let bit = 1 << (c.item % 64);
                            // Two searches may find one item at once; only the first
                            // to set its bit reports it.
                            let before =
                                found_bits[c.item as usize / 64].fetch_or(bit, Ordering::Relaxed);
                            if before & bit == 0 {
                                out.push(c.item);
                            }
                        }
                    }
                }
                out
            })
            .collect();
        found.par_sort_unstable();
        found
    }
}

/// The largest `f32` at most `v`.
fn f32_down(v: Real) -> f32 {
    let f = v as f32;
    if Real::from(f) > v { f.next_down() } else { f }
}

/// The smallest `f32` at least `v`.
fn f32_up(v: Real) -> f32 {
    let f = v as f32;
    if Real::from(f) < v { f.next_up() } else { f }
}

/// Subtrees searched in parallel by a query.
const FRONTIER: usize = 16;

/// Fills `nodes[at]` for `capsules[lo..hi]`, splitting below it.
fn build(capsules: &mut [Capsule], lo: usize, hi: usize, at: usize, nodes: &mut Vec<Node>) {
    let (mut min, mut max) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let (mut cmin, mut cmax) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let mid_of = |c: &Capsule, k: usize| 0.5 * (c.a[k] + c.b[k]);
    for c in &capsules[lo..hi] {
        for k in 0..3 {
            // Rounded outward by the radius's own slack (f32 sums of f32 values).
            min[k] = min[k].min(c.a[k].min(c.b[k]) - c.radius * 1.000_001);
            max[k] = max[k].max(c.a[k].max(c.b[k]) + c.radius * 1.000_001);
            cmin[k] = cmin[k].min(mid_of(c, k));
            cmax[k] = cmax[k].max(mid_of(c, k));
        }
    }
    if hi - lo <= LEAF {
        nodes[at] = Node {
            min,
            max,
            start: lo as u32,
            count: (hi - lo) as u32,
        };
        return;
    }
    let axis = (0..3)
        .max_by(|&a, &b| (cmax[a] - cmin[a]).total_cmp(&(cmax[b] - cmin[b])))
        .unwrap_or(0);
    let mid = (lo + hi) / 2;
    capsules[lo..hi]
        .select_nth_unstable_by(mid - lo, |a, b| mid_of(a, axis).total_cmp(&mid_of(b, axis)));
    let left = nodes.len();
    nodes.push(nodes[at]);
    nodes.push(nodes[at]);
    nodes[at] = Node {
        min,
        max,
        start: left as u32,
        count: 0,
    };
    build(capsules, lo, mid, left, nodes);
    build(capsules, mid, hi, left + 1, nodes);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_query_equals_a_scan_of_every_capsule() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let items = 500;
        let capsules: Vec<(Point3, Point3, Real, u32)> = (0..3000)
            .map(|i| {
                let a = Point3::from(std::array::from_fn(|_| rng.random_range(-10.0..10.0)));
                let d = Vector3::from(std::array::from_fn(|_| rng.random_range(-3.0..3.0)));
                let b = if i % 3 == 0 { a } else { a + d };
                (
                    a,
                    b,
                    rng.random_range(0.01..2.0),
                    rng.random_range(0..items as u32),
                )
            })
            .collect();
        let index = SweptIndex::new(
            capsules
                .iter()
                .map(|(a, b, r, i)| Capsule::new(a, b, *r, *i))
                .collect(),
            items,
        );
        let mut total = 0;
        for _ in 0..200 {
            let c: [Real; 3] = std::array::from_fn(|_| rng.random_range(-12.0..12.0));
            let h: [Real; 3] = std::array::from_fn(|_| rng.random_range(0.0..3.0));
            let (min, max) = (
                std::array::from_fn(|k| c[k] - h[k]),
                std::array::from_fn(|k| c[k] + h[k]),
            );
            let got = index.query(Some((min, max)));
            let (center, half) = (Point3::from(c), Vector3::from(h));
            let mut want: Vec<u32> = capsules
                .iter()
                .filter(|(a, b, r, _)| {
                    segment_box_distance(
                        &Point3::from(a - center),
                        &Point3::from(b - center),
                        &half,
                    ) < *r
                })
                .map(|c| c.3)
                .collect();
            want.sort_unstable();
            want.dedup();
            // Everything the exact test finds is found (a few more within the rounding).
            assert!(want.iter().all(|w| got.binary_search(w).is_ok()));
            assert!(
                got.len() <= want.len() + 2,
                "{} vs {}",
                got.len(),
                want.len()
            );
            total += want.len();
        }
        assert!(total > 1000);
        assert_eq!(index.query(None).len(), items);
    }
}
