//! Query time on the prepared paper roadmap (2,000 points): the table part and the whole
//! query with and without post-processing, over three seeded sets of start/goal pairs,
//! each named for what it holds: `uniform` (independent uniformly drawn valid
//! configurations, no filter), `straight-free` (such pairs whose straight joint motion is
//! free) and `hard` (such pairs whose straight joint motion collides).

use armplan_core::planner::{Endpoint, PlanOptions, Prepared};
use armplan_core::roadmap::RoadmapParams;
use armplan_core::sampling;
use armplan_core::scene::Scene;
use armplan_core::termination::Termination;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Which pairs a set keeps: every pair (`None`), or those whose straight motion is free
/// (`Some(true)`) or collides (`Some(false)`).
fn pairs(prep: &Prepared, straight_free: Option<bool>, n: usize) -> Vec<(Endpoint, Endpoint)> {
    let c = prep.checker();
    let seed = match straight_free {
        None => 23,
        Some(true) => 21,
        Some(false) => 22,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut random =
        || sampling::random_valid(c, &mut rng, 1_000_000).expect("a valid configuration");
    let mut out = Vec::new();
    while out.len() < n {
        let (a, b) = (random(), random());
        if straight_free.is_none_or(|free| free == c.check_motion(&a, &b)) {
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
    for (name, straight_free) in [
        ("uniform", None),
        ("straight-free", Some(true)),
        ("hard", Some(false)),
    ] {
        let qs = pairs(&prep, straight_free, 256);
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
