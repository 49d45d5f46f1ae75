//! Query time on the prepared paper roadmap (2,000 points): the table part and the whole
//! query with and without post-processing, over seeded uniform and hard start/goal pairs.

use armplan_core::planner::{Endpoint, PlanOptions, Prepared};
use armplan_core::roadmap::RoadmapParams;
use armplan_core::sampling;
use armplan_core::scene::Scene;
use armplan_core::termination::Termination;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn pairs(prep: &Prepared, hard: bool, n: usize) -> Vec<(Endpoint, Endpoint)> {
    let c = prep.checker();
    let mut rng = ChaCha8Rng::seed_from_u64(if hard { 22 } else { 21 });
    let mut random =
        || sampling::random_valid(c, &mut rng, 1_000_000).expect("a valid configuration");
    let mut out = Vec::new();
    while out.len() < n {
        let (a, b) = (random(), random());
        if hard != c.check_motion(&a, &b) {
            out.push((Endpoint::Joints(a), Endpoint::Joints(b)));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let prep = Prepared::build(
        Scene::paper(RoadmapParams::default()),
        &Termination::never(),
    )
    .unwrap();
    let raw = PlanOptions {
        optimize: false,
        ..Default::default()
    };
    let full = PlanOptions::default();
    let mut g = c.benchmark_group("plan/paper/2000");
    for (name, hard) in [("uniform", false), ("hard", true)] {
        let qs = pairs(&prep, hard, 256);
        let mut i = 0;
        g.bench_function(format!("{name}/table_path"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(prep.plan(&qs[i].0, &qs[i].1, &raw, &Termination::never()))
            })
        });
        g.bench_function(format!("{name}/optimised"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(prep.plan(&qs[i].0, &qs[i].1, &full, &Termination::never()))
            })
        });
        // Medians of the stage timings the planner reports.
        let mut table = Vec::new();
        let mut post = Vec::new();
        for (s, t) in &qs {
            let out = prep.plan(s, t, &full, &Termination::never());
            table.push(out.timing.connect + out.timing.table);
            post.push(
                out.timing.optimize + out.timing.shortcut + out.timing.refine + out.timing.verify,
            );
        }
        table.sort_by(f64::total_cmp);
        post.sort_by(f64::total_cmp);
        println!(
            "{name}: median connect+table {:.1} us, median post-processing {:.1} us",
            table[table.len() / 2],
            post[post.len() / 2]
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
