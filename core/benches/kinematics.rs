//! FK and IK on the paper's arm (seeded inputs).

use armplan_core::math::{Point3, Real};
use armplan_core::robot::Robot;
use armplan_core::robot::ik::{Branch, DlsParams, PiArm, solve_position};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn configs(robot: &Robot, n: usize) -> Vec<Vec<Real>> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| {
            robot
                .limits()
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = Robot::pi_5dof();
    let qs = configs(&robot, 1024);
    let mut i = 0;
    c.bench_function("fk/pi-5dof/end_effector", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(robot.end_effector(black_box(&qs[i])))
        })
    });
    let ik = PiArm::from_robot(&robot).unwrap();
    let targets: Vec<(Point3, Real, Branch)> = qs
        .iter()
        .map(|q| {
            let (phi, br) = ik.classify(q);
            (robot.end_effector(q), phi, br)
        })
        .collect();
    c.bench_function("ik/pi-5dof/analytic", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let (p, phi, br) = targets[i];
            black_box(ik.solve(black_box(p), phi, br, 0.0, None))
        })
    });
    let mut out = Vec::with_capacity(512);
    c.bench_function("ik/pi-5dof/solution_set_64_phi", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            out.clear();
            ik.solutions(black_box(targets[i].0), 64, 0.0, &mut out);
            black_box(out.len())
        })
    });
    let params = DlsParams::default();
    c.bench_function("ik/pi-5dof/dls_from_0.1rad_seed", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let seed: Vec<Real> = qs[i].iter().map(|v| v + 0.1).collect();
            black_box(solve_position(&robot, targets[i].0, &seed, &params).ok())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
