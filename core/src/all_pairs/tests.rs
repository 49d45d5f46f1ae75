//! Cross-engine tests: hand-computed tables, Floyd-Warshall against Dijkstra on random
//! graphs, path validity, cancellation and thread-count determinism.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use proptest::prelude::*;

use super::*;

const ENGINES: [Engine; 2] = [Engine::FloydWarshall, Engine::Dijkstra];

fn table(g: &Graph, engine: Engine) -> AllPairs {
    compute(g, engine, &Termination::never()).unwrap()
}

fn path(t: &AllPairs, s: u32, u: u32) -> Option<Vec<u32>> {
    t.path(s, u).map(Iterator::collect)
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs())
}

#[test]
fn line_graph() {
    let g = Graph::from_edges(4, &[(0, 1, 1.0), (1, 2, 2.0), (2, 3, 3.0)]).unwrap();
    for e in ENGINES {
        let t = table(&g, e);
        assert_eq!(t.distance(0, 3), Some(6.0), "{e:?}");
        assert_eq!(t.distance(3, 1), Some(5.0));
        assert_eq!(path(&t, 0, 3), Some(vec![0, 1, 2, 3]));
        assert_eq!(path(&t, 3, 0), Some(vec![3, 2, 1, 0]));
        assert_eq!(t.next_hop(1, 3), Some(2));
        assert_eq!(t.next_hop(2, 3), Some(3));
        assert_eq!(t.next_hop(2, 2), None);
        assert_eq!(t.distance(2, 2), Some(0.0));
        assert!(matches!(t.next_hop_raw(), NextHop::U16(_)));
        assert_eq!(t.bytes(), 16 * 6);
    }
}

#[test]
fn triangle_prefers_two_short_edges() {
    let g = Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0)]).unwrap();
    for e in ENGINES {
        let t = table(&g, e);
        assert_eq!(t.distance(0, 2), Some(2.0));
        assert_eq!(path(&t, 0, 2), Some(vec![0, 1, 2]));
        assert_eq!(path(&t, 2, 0), Some(vec![2, 1, 0]));
        assert_eq!(path(&t, 0, 1), Some(vec![0, 1]));
    }
}

#[test]
fn disconnected_pairs_are_unreachable() {
    let g = Graph::from_edges(5, &[(0, 1, 1.0), (2, 3, 1.0)]).unwrap();
    for e in ENGINES {
        let t = table(&g, e);
        assert_eq!(t.distance(0, 2), None);
        assert_eq!(t.next_hop(0, 2), None);
        assert!(t.path(1, 3).is_none());
        let mut out = vec![7];
        assert_eq!(t.path_into(4, 0, &mut out), Ok(false));
        assert!(out.is_empty());
        assert_eq!(t.dist_slice()[2], f32::INFINITY);
        assert_eq!(t.distance(2, 3), Some(1.0));
        assert_eq!(path(&t, 4, 4), Some(vec![4]));
        assert_eq!(t.distance(9, 0), None);
    }
}

#[test]
fn empty_and_single_node_graphs() {
    for e in ENGINES {
        let t = table(&Graph::from_edges(0, &[]).unwrap(), e);
        assert_eq!((t.n(), t.dist_slice().len()), (0, 0));
        let t = table(&Graph::from_edges(1, &[]).unwrap(), e);
        assert_eq!(t.distance(0, 0), Some(0.0));
        assert_eq!(path(&t, 0, 0), Some(vec![0]));
    }
}

#[test]
fn grid_spanning_several_tiles() {
    // A 13 x 11 unit grid: 143 nodes, three Floyd-Warshall tiles per side, Manhattan
    // distances, all exact in f32.
    let (w, h) = (13u32, 11u32);
    let mut edges = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let v = y * w + x;
            if x + 1 < w {
                edges.push((v, v + 1, 1.0));
            }
            if y + 1 < h {
                edges.push((v, v + w, 1.0));
            }
        }
    }
    let g = Graph::from_edges((w * h) as usize, &edges).unwrap();
    for e in ENGINES {
        let t = table(&g, e);
        for s in 0..w * h {
            for u in 0..w * h {
                let manhattan = (s % w).abs_diff(u % w) + (s / w).abs_diff(u / w);
                assert_eq!(t.distance(s, u), Some(manhattan as f32));
                assert_eq!(path(&t, s, u).unwrap().len() as u32, manhattan + 1);
            }
        }
    }
}

#[test]
fn engines_agree_on_a_larger_graph_with_components() {
    // Many Floyd-Warshall k-blocks and several dissection levels; two components.
    let a = random_graph(500, 1800, 5);
    let b = random_graph(300, 900, 6);
    let mut edges = Vec::new();
    for (g, offset) in [(&a, 0), (&b, 500)] {
        for u in 0..g.n() as u32 {
            edges.extend(g.neighbors(u).map(|(v, w)| (u + offset, v + offset, w)));
        }
    }
    let g = Graph::from_edges(800, &edges).unwrap();
    let fw = table(&g, Engine::FloydWarshall);
    let dj = table(&g, Engine::Dijkstra);
    for (x, y) in fw.dist_slice().iter().zip(dj.dist_slice()) {
        assert_eq!(x.is_finite(), y.is_finite());
        assert!(!x.is_finite() || close(*x, *y), "{x} {y}");
    }
    assert_eq!(fw.distance(3, 600), None);
    check_paths(&g, &fw);
    check_paths(&g, &dj);
}

#[test]
fn u32_hops_match_u16_hops() {
    let g = random_graph(150, 400, 7);
    for e in ENGINES {
        let small = table(&g, e);
        let wide = compute_with_width(&g, e, &Termination::never(), HopWidth::U32).unwrap();
        assert!(matches!(wide.next_hop_raw(), NextHop::U32(_)));
        assert_eq!(wide.dist_slice(), small.dist_slice());
        assert_eq!(wide.bytes(), 150 * 150 * 8);
        let mut a = Vec::new();
        for s in 0..150 {
            for u in 0..150 {
                assert_eq!(wide.next_hop(s, u), small.next_hop(s, u));
                assert_eq!(wide.path_into(s, u, &mut a), small.path_into(s, u, &mut a));
                assert_eq!(path(&wide, s, u), path(&small, s, u));
            }
        }
        check_paths(&g, &wide);
    }
}

#[test]
fn pre_cancelled_termination_returns_cancelled_quickly() {
    let g = random_graph(3000, 10_000, 3);
    let flag = Arc::new(AtomicBool::new(true));
    let stops = [
        Termination::never().with_cancel(flag),
        Termination::after(Duration::ZERO),
    ];
    for term in &stops {
        for e in ENGINES {
            let start = Instant::now();
            assert_eq!(compute(&g, e, term), Err(AllPairsError::Cancelled));
            assert!(start.elapsed() < Duration::from_millis(500), "{e:?}");
        }
    }
}

#[test]
fn identical_bits_on_one_and_two_threads() {
    let g = random_graph(400, 1400, 11);
    for e in ENGINES {
        let tables: Vec<AllPairs> = [1, 2]
            .iter()
            .map(|&threads| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| table(&g, e))
            })
            .collect();
        let bits = |t: &AllPairs| {
            t.dist_slice()
                .iter()
                .map(|d| d.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&tables[0]), bits(&tables[1]), "{e:?}");
        assert_eq!(tables[0].next_hop_raw(), tables[1].next_hop_raw(), "{e:?}");
    }
}

/// A seeded random graph: `m` random edges (so several components when `m` is small).
fn random_graph(n: u32, m: usize, seed: u64) -> Graph {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let edges: Vec<_> = (0..m)
        .map(|_| {
            let u = rng.random_range(0..n);
            let v = (u + rng.random_range(1..n)) % n;
            (u, v, rng.random_range(0.1f32..10.0))
        })
        .collect();
    Graph::from_edges(n as usize, &edges).unwrap()
}

fn edge_weight(g: &Graph, u: u32, v: u32) -> Option<f32> {
    let adj = g.adjacency(u);
    adj.binary_search_by_key(&v, |&(x, _)| x)
        .ok()
        .map(|i| adj[i].1)
}

/// Every pair: the read-out path is a walk along graph edges from `s` to `t` whose summed
/// weight is the table's distance, and the table is symmetric.
fn check_paths(g: &Graph, t: &AllPairs) {
    let n = g.n() as u32;
    let mut walk = Vec::new();
    for s in 0..n {
        for u in 0..n {
            let d = t.distance(s, u);
            match (d, t.distance(u, s)) {
                (Some(a), Some(b)) => assert!(close(a, b), "asymmetric {s} {u}: {a} {b}"),
                (None, None) => {}
                other => panic!("asymmetric reachability {s} {u}: {other:?}"),
            }
            let found = t.path_into(s, u, &mut walk).unwrap();
            assert_eq!(found, d.is_some());
            let Some(d) = d else { continue };
            assert_eq!((walk[0], *walk.last().unwrap()), (s, u));
            let mut sum = 0.0f64;
            for e in walk.windows(2) {
                sum += f64::from(edge_weight(g, e[0], e[1]).expect("walk along an edge"));
            }
            assert!(close(sum as f32, d), "{s}->{u}: walk {sum}, table {d}");
            assert_eq!(t.next_hop(s, u), walk.get(1).copied());
        }
    }
}

fn graph_strategy() -> impl Strategy<Value = Graph> {
    (1u32..300)
        .prop_flat_map(|n| {
            let edge = (0..n, 0..n, 0.05f32..20.0);
            (Just(n), prop::collection::vec(edge, 0..(2 * n as usize)))
        })
        .prop_map(|(n, edges)| {
            let edges: Vec<_> = edges.into_iter().filter(|&(u, v, _)| u != v).collect();
            Graph::from_edges(n as usize, &edges).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn engines_agree_and_paths_are_valid(g in graph_strategy()) {
        let fw = table(&g, Engine::FloydWarshall);
        let dj = table(&g, Engine::Dijkstra);
        let (comp, _) = g.components();
        for (i, (&a, &b)) in fw.dist_slice().iter().zip(dj.dist_slice()).enumerate() {
            let (s, u) = (i / g.n(), i % g.n());
            prop_assert_eq!(a.is_finite(), b.is_finite(), "reachability {} {}", s, u);
            prop_assert_eq!(a.is_finite(), comp[s] == comp[u]);
            if a.is_finite() {
                prop_assert!(close(a, b), "{} {}: fw {} dijkstra {}", s, u, a, b);
            }
        }
        check_paths(&g, &fw);
        check_paths(&g, &dj);
    }
}
