//! All-pairs table construction: both engines on seeded random geometric graphs.
//!
//! Graph: `n` uniform random points in the unit cube (ChaCha8, seed 7), each joined to its
//! `K` nearest neighbours by Euclidean length (union of the k-NN relations, average degree
//! about 7.2, like a sparse roadmap). Run with `cargo bench -p armplan-core --bench all_pairs`.

use std::hint::black_box;
use std::time::Duration;

use armplan_core::all_pairs::{Engine, Graph, compute};
use armplan_core::termination::Termination;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};

/// Nearest neighbours per point; the union of the relations has average degree about 7.
const K: usize = 6;

fn geometric_graph(n: usize, seed: u64) -> Graph {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|_| [rng.random(), rng.random(), rng.random()])
        .collect();
    let dist = |a: &[f32; 3], b: &[f32; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mut edges = Vec::with_capacity(n * K);
    let mut near: Vec<(f32, u32)> = Vec::with_capacity(n);
    for (i, p) in pts.iter().enumerate() {
        near.clear();
        near.extend(
            pts.iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(j, q)| (dist(p, q), j as u32)),
        );
        near.select_nth_unstable_by(K - 1, |a, b| a.0.total_cmp(&b.0));
        for &(d, j) in &near[..K] {
            edges.push((i as u32, j, d));
        }
    }
    Graph::from_edges(n, &edges).expect("valid graph")
}

fn bench_all_pairs(c: &mut Criterion) {
    let mut group = c.benchmark_group("all_pairs");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    for n in [1000, 2000, 4000] {
        let g = geometric_graph(n, 7);
        eprintln!(
            "n = {n}: {} edges, average degree {:.2}, {} components",
            g.edge_count(),
            2.0 * g.edge_count() as f64 / n as f64,
            g.components().1
        );
        for (name, engine) in [
            ("dijkstra", Engine::Dijkstra),
            ("floyd_warshall", Engine::FloydWarshall),
        ] {
            group.bench_with_input(BenchmarkId::new(name, n), &g, |b, g| {
                b.iter(|| compute(black_box(g), engine, &Termination::never()).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_all_pairs);
criterion_main!(benches);
