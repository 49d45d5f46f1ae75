//! Sampling, the roadmap build stages and the full paper-scene build (seeded).

use armplan_core::roadmap::{self, RoadmapParams};
use armplan_core::sampling;
use armplan_core::scene::Scene;
use armplan_core::termination::Termination;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn paper(samples: usize) -> Scene {
    Scene::paper(RoadmapParams {
        samples,
        ..Default::default()
    })
}

fn bench(c: &mut Criterion) {
    let scene = paper(2000);
    let checker = scene.checker().unwrap();
    let mut g = c.benchmark_group("roadmap");
    g.sample_size(10);
    g.bench_function("sampling/paper/2000", |b| {
        b.iter(|| {
            black_box(sampling::sample(&checker, 2000, 1, 400_000, &Termination::never()).unwrap())
        })
    });
    g.bench_function("build/paper/2000", |b| {
        b.iter(|| {
            black_box(
                roadmap::build(
                    &checker,
                    scene.obstacles(),
                    scene.params(),
                    &Termination::never(),
                )
                .unwrap(),
            )
        })
    });
    g.finish();
    // Per-stage medians over a few builds (criterion times the whole).
    let runs: Vec<_> = (0..5)
        .map(|_| {
            roadmap::build(
                &checker,
                scene.obstacles(),
                scene.params(),
                &Termination::never(),
            )
            .unwrap()
            .stats()
            .clone()
        })
        .collect();
    let median = |f: &dyn Fn(&roadmap::BuildStats) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let s = &runs[0];
    println!(
        "paper 2000: points {} nodes {} candidate edges {} kept {} (self-motion {}) components {} largest {} tables {} MB engine {}",
        s.points,
        s.nodes,
        s.candidate_edges,
        s.kept_edges,
        s.self_motion_edges,
        s.components,
        s.largest_component,
        s.table_bytes / 1_000_000,
        s.engine
    );
    println!(
        "stage medians (ms): sampling {:.1} delaunay {:.1} continuation {:.1} edges {:.1} tables {:.1} total {:.1}",
        median(&|s| s.timing_ms.sampling),
        median(&|s| s.timing_ms.delaunay),
        median(&|s| s.timing_ms.continuation),
        median(&|s| s.timing_ms.edges),
        median(&|s| s.timing_ms.tables),
        median(&|s| s.timing_ms.total),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
