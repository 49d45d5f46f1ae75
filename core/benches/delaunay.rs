//! Delaunay tetrahedralisation throughput: uniform points in a cube and an integer grid.
//!
//! `cargo bench -p armplan-core --bench delaunay -- --warm-up-time 1 --measurement-time 5`

use armplan_core::delaunay::Tetrahedralization;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn uniform(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
            ]
        })
        .collect()
}

fn grid(side: usize) -> Vec<[f64; 3]> {
    let mut v = Vec::with_capacity(side * side * side);
    for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                v.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    v
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("delaunay");
    g.sample_size(10);
    for n in [10_000usize, 100_000] {
        let pts = uniform(n, 2026);
        g.bench_with_input(BenchmarkId::new("uniform", n), &pts, |b, pts| {
            b.iter(|| Tetrahedralization::new(black_box(pts)).unwrap())
        });
    }
    let pts = grid(20);
    g.bench_with_input(BenchmarkId::new("grid", "20^3"), &pts, |b, pts| {
        b.iter(|| Tetrahedralization::new(black_box(pts)).unwrap())
    });
    let pts = uniform(100_000, 2026);
    let dt = Tetrahedralization::new(&pts).unwrap();
    g.bench_function("edges/100000", |b| b.iter(|| black_box(&dt).edges()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
