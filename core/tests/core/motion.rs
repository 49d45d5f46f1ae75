//! Certified motion checks against brute force, and the thin-plate case that fixed-step
//! checking misses.

use crate::support::{random_config, sampled_motion_valid};
use armplan_core::collision::CollisionChecker;
use armplan_core::math::Real;
use armplan_core::robot::{Joint, Robot};
use armplan_core::scene::{self, IDENTITY_ROTATION, Obstacle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A cluttered version of the paper's scene: the box plus a ball, a cylinder and a thin
/// plate, so that random motions often graze something.
fn cluttered() -> CollisionChecker {
    let obstacles = vec![
        scene::paper_box(),
        Obstacle::Sphere {
            center: [-12.0, 5.0, 20.0],
            radius: 3.0,
        },
        Obstacle::Cylinder {
            center: [5.0, -15.0, 10.0],
            radius: 2.0,
            height: 20.0,
            rotation: IDENTITY_ROTATION,
        },
        Obstacle::Box {
            center: [-10.0, -10.0, 25.0],
            size: [12.0, 0.05, 12.0],
            rotation: IDENTITY_ROTATION,
        },
    ];
    CollisionChecker::new(Robot::pi_5dof(), &obstacles, 0.0).unwrap()
}

#[test]
fn paper_start_and_goal_are_valid_and_the_box_blocks_the_straight_line() {
    let c = CollisionChecker::new(Robot::pi_5dof(), &[scene::paper_box()], 0.0).unwrap();
    assert!(c.is_valid(&scene::PAPER_START));
    assert!(c.is_valid(&scene::PAPER_GOAL));
    // The straight end-effector line passes through the box (x in [1.5, 11.5], y in
    // [9, 22], z in [4, 14]) around s = 0.5.
    let p = |s: Real| [5.0 - 5.0 * s, 10.0 + 10.0 * s, 20.0 - 20.0 * s];
    let inside = |p: [Real; 3]| {
        (1.5..=11.5).contains(&p[0]) && (9.0..=22.0).contains(&p[1]) && (4.0..=14.0).contains(&p[2])
    };
    assert!(inside(p(0.5)));
    // And the straight joint motion collides.
    assert!(!c.check_motion(&scene::PAPER_START, &scene::PAPER_GOAL));
}

/// Thousands of random motions near obstacles: whenever the 1e-4 rad brute force finds a
/// collision, the certified check must too (zero misses).
#[test]
fn certified_check_never_misses_what_brute_force_finds() {
    let c = cluttered();
    let robot = c.robot().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut tested, mut colliding, mut conservative) = (0, 0, 0);
    while tested < 3000 {
        let a = random_config(&robot, &mut rng);
        if !c.is_valid(&a) || c.clearance(&a) > 1.5 {
            continue; // only motions that start near something
        }
        let len = rng.random_range(0.1..1.2);
        let mut b = a.clone();
        for (v, &(lo, hi)) in b.iter_mut().zip(robot.limits()) {
            *v = (*v + rng.random_range(-len..=len)).clamp(lo, hi);
        }
        if !c.is_valid(&b) {
            continue;
        }
        tested += 1;
        let brute = sampled_motion_valid(&c, &a, &b, 1e-4);
        let certified = c.check_motion(&a, &b);
        assert!(brute || !certified, "missed collision on {a:?} -> {b:?}");
        if !brute {
            colliding += 1;
        }
        if brute && !certified {
            conservative += 1;
        }
    }
    // The test is only meaningful if many motions collide, and the certified check must
    // not reject much that brute force passes (it may, near tangency).
    eprintln!("{tested} motions, {colliding} colliding, {conservative} conservative");
    assert!(colliding > 300, "only {colliding} colliding motions");
    assert!(
        conservative * 50 < tested,
        "{conservative} conservative rejections"
    );
}

/// A thin-linked arm swinging across a 0.2 mm plate: the 0.05 rad fixed-step check
/// steps over the plate, the certified check catches it.
#[test]
fn thin_plate_missed_by_fixed_steps_is_caught() {
    let joints: Vec<Joint> = Robot::pi_5dof().dh().unwrap().joints().to_vec();
    let thin = Robot::new(armplan_core::robot::Convention::Modified, joints, &[0.05]).unwrap();
    let plate = Obstacle::Box {
        center: [30.0, 0.0, 11.0],
        size: [20.0, 0.02, 10.0],
        rotation: IDENTITY_ROTATION,
    };
    let c = CollisionChecker::new(thin, &[plate], 0.0).unwrap();
    let h = std::f64::consts::FRAC_PI_2;
    let a = [-0.31, 0.05, 0.0, -h, 0.0];
    let b = [0.29, 0.05, 0.0, -h, 0.0];
    assert!(c.is_valid(&a) && c.is_valid(&b));
    assert!(
        sampled_motion_valid(&c, &a, &b, 0.05),
        "the fixed 0.05 rad step should miss the plate"
    );
    assert!(!sampled_motion_valid(&c, &a, &b, 1e-4));
    assert!(!c.check_motion(&a, &b));
}
