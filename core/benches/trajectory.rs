//! Time-optimal parameterisation of a seeded 20-waypoint 6-dof path.

use armplan_core::math::Real;
use armplan_core::trajectory::{Trajectory, TrajectoryOptions};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let waypoints: Vec<Vec<Real>> = (0..20)
        .map(|_| (0..6).map(|_| rng.random_range(-3.0..3.0)).collect())
        .collect();
    let velocity = [2.0, 2.0, 2.5, 3.0, 3.0, 3.5];
    let acceleration = [5.0, 5.0, 6.0, 8.0, 8.0, 10.0];
    let options = TrajectoryOptions::default();
    let t = Trajectory::new(&waypoints, &velocity, &acceleration, &options).unwrap();
    eprintln!(
        "trajectory/20_waypoints_6dof: duration {:.3} s, {} segments, time scale {:.6}",
        t.duration(),
        t.path_segments().len(),
        t.time_scale()
    );
    c.bench_function("trajectory/20_waypoints_6dof", |b| {
        b.iter(|| {
            black_box(
                Trajectory::new(black_box(&waypoints), &velocity, &acceleration, &options)
                    .unwrap()
                    .duration(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
