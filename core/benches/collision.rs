//! `is_valid`, `clearance` and `check_motion` on the paper's scene, and for the Panda and
//! UR5 sphere models in a 15-obstacle table-top workcell (seeded inputs).

use armplan_core::collision::CollisionChecker;
use armplan_core::math::Real;
use armplan_core::robot::{self, Robot};
use armplan_core::scene;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// One configuration drawn uniformly within the limits.
fn uniform(robot: &Robot, rng: &mut ChaCha8Rng) -> Vec<Real> {
    robot
        .limits()
        .iter()
        .map(|&(lo, hi)| rng.random_range(lo..=hi))
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = Robot::pi_5dof();
    let checker = CollisionChecker::new(robot.clone(), &[scene::paper_box()], 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut random = || uniform(&robot, &mut rng);
    let qs: Vec<Vec<Real>> = (0..1024).map(|_| random()).collect();
    // Typical roadmap edges: valid ends 0.3 rad apart (max joint difference).
    let mut edges = Vec::new();
    while edges.len() < 1024 {
        let a = random();
        let b: Vec<Real> = a
            .iter()
            .zip(robot.limits())
            .enumerate()
            .map(|(k, (v, &(lo, hi)))| {
                let d = if k == 0 { 0.3 } else { 0.15 };
                (v + d).clamp(lo, hi)
            })
            .collect();
        if checker.is_valid(&a) && checker.is_valid(&b) {
            edges.push((a, b));
        }
    }
    let mut i = 0;
    c.bench_function("collision/paper/is_valid", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(checker.is_valid(black_box(&qs[i])))
        })
    });
    c.bench_function("collision/paper/clearance", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(checker.clearance(black_box(&qs[i])))
        })
    });
    c.bench_function("collision/paper/check_motion_0.3rad", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let (qa, qb) = &edges[i];
            black_box(checker.check_motion(black_box(qa), black_box(qb)))
        })
    });
    let evals: u32 = edges
        .iter()
        .map(|(a, b)| checker.check_motion_with_stats(a, b).1.evaluations)
        .sum();
    println!(
        "check_motion_0.3rad: mean evaluations per motion {:.2}",
        evals as f64 / edges.len() as f64
    );
}

/// `is_valid` and `check_motion` (valid ends 0.3 rad apart in every joint) for the URDF
/// presets in [`scene::workcell`], self-collision included.
fn urdf_arms(c: &mut Criterion) {
    for name in ["panda", "ur5"] {
        let robot = robot::preset(name).unwrap();
        let checker = CollisionChecker::new(robot.clone(), &scene::workcell(7), 0.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut random = || uniform(&robot, &mut rng);
        let qs: Vec<Vec<Real>> = (0..1024).map(|_| random()).collect();
        let mut edges = Vec::new();
        while edges.len() < 256 {
            let a = random();
            let b: Vec<Real> = a
                .iter()
                .zip(robot.limits())
                .map(|(v, &(lo, hi))| {
                    if v + 0.3 <= hi {
                        v + 0.3
                    } else {
                        (v - 0.3).max(lo)
                    }
                })
                .collect();
            if checker.is_valid(&a) && checker.is_valid(&b) {
                edges.push((a, b));
            }
        }
        let valid = qs.iter().filter(|q| checker.is_valid(q)).count();
        let mut i = 0;
        c.bench_function(&format!("collision/{name}/is_valid"), |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                black_box(checker.is_valid(black_box(&qs[i])))
            })
        });
        let free: Vec<&Vec<Real>> = qs.iter().filter(|q| checker.is_valid(q)).collect();
        c.bench_function(&format!("collision/{name}/is_valid_free"), |b| {
            b.iter(|| {
                i = (i + 1) % free.len();
                black_box(checker.is_valid(black_box(free[i])))
            })
        });
        c.bench_function(&format!("collision/{name}/check_motion_0.3rad"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                let (qa, qb) = &edges[i];
                black_box(checker.check_motion(black_box(qa), black_box(qb)))
            })
        });
        let evals: u32 = edges
            .iter()
            .map(|(a, b)| checker.check_motion_with_stats(a, b).1.evaluations)
            .sum();
        println!(
            "{name}: {} shapes, {} self pairs, {} obstacles; {valid} of 1024 uniform samples valid; \
             check_motion_0.3rad: mean evaluations per motion {:.2}",
            robot.body().shapes().len(),
            robot.body().pairs().len(),
            scene::workcell(7).len(),
            evals as f64 / edges.len() as f64
        );
    }
}

criterion_group!(benches, bench, urdf_arms);
criterion_main!(benches);
