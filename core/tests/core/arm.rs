//! URDF robots as planning robots: the presets, link geometry of every kind, the
//! per-shape motion bound, certified motion checks with self-collision against dense
//! sampling at 1e-4 rad.

use crate::support::{random_config, sampled_motion_valid};
use armplan_core::collision::{CollisionChecker, always_colliding};
use armplan_core::math::{Point3, Real};
use armplan_core::robot::urdf::UrdfModel;
use armplan_core::robot::{Convention, Joint, Robot, ShapeGeometry, preset};
use armplan_core::scene::{IDENTITY_ROTATION, Obstacle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_1_SQRT_2, TAU};

/// A 4-joint arm (3 revolute, 1 prismatic) carrying a box, a cylinder, a rotated box, a
/// ball and a mesh hull, so every shape kind moves under every joint kind.
const MIXED: &str = r#"<robot name="mixed">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.2 0 0" rpy="0 1.5707963 0.3"/><geometry><box size="0.05 0.06 0.3"/></geometry></collision></link>
  <link name="l3">
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.1 0 0" rpy="0.2 0 0"/><geometry><mesh filename="package://t/hull.stl" scale="1 2 1"/></geometry></collision>
  </link>
  <link name="l4"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/><origin xyz="0.15 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" effort="1" velocity="1"/></joint>
</robot>"#;

fn mixed() -> Robot {
    let chain = UrdfModel::parse(MIXED).unwrap().select(None, None).unwrap();
    let hull = vec![
        Point3::new(0.0, -0.03, -0.03),
        Point3::new(0.08, 0.0, 0.0),
        Point3::new(0.0, 0.03, -0.03),
        Point3::new(0.0, 0.0, 0.04),
    ];
    let meshes = BTreeMap::from([("package://t/hull.stl".to_string(), hull)]);
    Robot::from_urdf(chain, &[], &meshes).unwrap()
}

/// World points standing for each shape (a ball's centre, a box's corners, a cylinder's
/// rim, a hull's points): what the motion bound must cover.
fn shape_points(robot: &Robot, q: &[Real]) -> Vec<Vec<Point3>> {
    let links = robot.link_poses(q);
    robot
        .body()
        .shapes()
        .iter()
        .map(|s| {
            let frame = links[s.link] * s.pose;
            let local: Vec<Point3> = match &s.geometry {
                ShapeGeometry::Capsule { a, b, .. } => vec![*a, *b],
                ShapeGeometry::Cuboid { half } => (0..8)
                    .map(|k| {
                        let sign = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
                        Point3::new(sign(0) * half.x, sign(1) * half.y, sign(2) * half.z)
                    })
                    .collect(),
                ShapeGeometry::Cylinder {
                    radius,
                    half_height,
                } => (0..16)
                    .map(|k| {
                        let t = k as Real * std::f64::consts::TAU / 8.0;
                        let z = if k < 8 { *half_height } else { -half_height };
                        Point3::new(radius * t.cos(), radius * t.sin(), z)
                    })
                    .collect(),
                ShapeGeometry::Hull { points } => points.clone(),
            };
            match &s.geometry {
                ShapeGeometry::Capsule { .. } => local.iter().map(|p| links[s.link] * p).collect(),
                _ => local.iter().map(|p| frame * p).collect(),
            }
        })
        .collect()
}

#[test]
fn the_presets_are_the_real_arms_with_their_hands() {
    let panda = preset("panda").unwrap();
    assert_eq!(panda.dof(), 7);
    assert_eq!(panda.body().shapes().len(), 59);
    assert_eq!(panda.joint_names()[0], "panda_joint1");
    let names = panda.body().link_names();
    assert!(names.iter().any(|n| n == "panda_hand"));
    assert!(names.iter().any(|n| n == "panda_leftfinger"));
    // The SRDF's pairs are not checked; the hand against the base is.
    let link = |n: &str| names.iter().position(|x| x == n).unwrap();
    let pairs = panda.body().link_pairs();
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    assert!(!pairs.contains(&key(link("panda_link0"), link("panda_link1"))));
    assert!(pairs.contains(&key(link("panda_link0"), link("panda_hand"))));
    // The broad phase's grouping: 690 sphere pairs behind 21 link-pair groups.
    assert_eq!(panda.body().pairs().len(), 690);
    assert_eq!(panda.body().groups().len(), pairs.len());
    assert_eq!(pairs.len(), 21);
    let ur5 = preset("ur5").unwrap();
    assert_eq!(ur5.dof(), 6);
    assert_eq!(ur5.body().shapes().len(), 40);
    // The SRDF's "ready" state is free, and the end effector is the tip link's origin.
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let c = CollisionChecker::new(panda.clone(), &[], 0.0).unwrap();
    assert!(c.is_valid(&ready));
    let tip = panda.urdf().unwrap().tip_pose(&ready).unwrap();
    assert!((panda.end_effector(&ready) - Point3::from(tip.translation.vector)).norm() < 1e-12);
    assert!((panda.fk(&ready).end_effector() - panda.end_effector(&ready)).norm() < 1e-12);
}

#[test]
fn the_panda_folded_onto_itself_is_a_self_collision() {
    let panda = preset("panda").unwrap();
    let c = CollisionChecker::new(panda.clone(), &[], 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut free, mut hit) = (0, 0);
    for _ in 0..2000 {
        let q = random_config(&panda, &mut rng);
        if c.is_valid(&q) {
            free += 1;
        } else {
            hit += 1;
        }
    }
    // Uniform samples of the Panda fold into themselves often (no obstacles here).
    assert!(hit > 100 && free > 100, "{hit} self-colliding, {free} free");
}

#[test]
fn the_motion_bound_covers_every_point_of_every_shape() {
    for robot in [mixed(), preset("panda").unwrap()] {
        let body = robot.body().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let a = random_config(&robot, &mut rng);
            let b = random_config(&robot, &mut rng);
            let start = shape_points(&robot, &a);
            for k in 1..=50 {
                let s = k as Real / 50.0;
                let q: Vec<Real> = a.iter().zip(&b).map(|(x, y)| x + s * (y - x)).collect();
                let now = shape_points(&robot, &q);
                for (i, (p0, p1)) in start.iter().zip(&now).enumerate() {
                    let bound: Real = (0..robot.dof())
                        .map(|j| s * (b[j] - a[j]).abs() * body.reach(j, i))
                        .sum();
                    for (x, y) in p0.iter().zip(p1) {
                        assert!(
                            (y - x).norm() <= bound + 1e-9,
                            "shape {i} moved {} > bound {bound}",
                            (y - x).norm()
                        );
                    }
                }
            }
        }
    }
}

/// Thin and thick obstacles of every kind around the mixed arm, self-collision included:
/// whenever the 1e-4 rad brute force finds a collision, the certified check does too.
#[test]
fn certified_motions_never_miss_what_dense_sampling_finds_on_urdf_shapes() {
    let robot = mixed();
    assert!(!robot.body().pairs().is_empty());
    let obstacles = vec![
        Obstacle::Box {
            center: [0.45, 0.0, 0.5],
            size: [0.3, 0.002, 0.4],
            rotation: IDENTITY_ROTATION,
        },
        Obstacle::Sphere {
            center: [-0.3, 0.3, 0.6],
            radius: 0.08,
        },
        Obstacle::Cylinder {
            center: [0.0, -0.45, 0.4],
            radius: 0.03,
            height: 0.8,
            rotation: IDENTITY_ROTATION,
        },
        Obstacle::HalfSpace {
            normal: [0.0, 0.0, 1.0],
            offset: -0.1,
        },
        Obstacle::Box {
            center: [0.0, 0.45, 0.6],
            size: [0.5, 0.002, 0.4],
            rotation: [0.9238795325112867, 0.0, 0.0, 0.3826834323650898],
        },
        Obstacle::Sphere {
            center: [0.3, 0.3, 0.9],
            radius: 0.05,
        },
        Obstacle::Cylinder {
            center: [-0.4, -0.1, 0.7],
            radius: 0.02,
            height: 0.6,
            rotation: [FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2, 0.0],
        },
        Obstacle::Box {
            center: [0.0, -0.3, 1.0],
            size: [0.6, 0.6, 0.003],
            rotation: IDENTITY_ROTATION,
        },
    ];
    let c = CollisionChecker::new(robot.clone(), &obstacles, 0.01).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut tested, mut colliding, mut conservative) = (0, 0, 0);
    let mut draws = 0;
    while tested < 300 {
        draws += 1;
        assert!(draws < 100_000, "too few valid configurations");
        let a = random_config(&robot, &mut rng);
        if !c.is_valid(&a) {
            continue;
        }
        let len = rng.random_range(0.2..1.2);
        let mut b = a.clone();
        for (v, &(lo, hi)) in b.iter_mut().zip(robot.limits()) {
            *v = (*v + rng.random_range(-len..=len)).clamp(lo, hi);
        }
        if !c.is_valid(&b) {
            continue;
        }
        tested += 1;
        let t = std::time::Instant::now();
        let (certified, stats) = c.check_motion_with_stats(&a, &b);
        let spent = t.elapsed();
        let brute = sampled_motion_valid(&c, &a, &b, 1e-4);
        if spent.as_millis() > 50 {
            eprintln!(
                "slow: {spent:?}, {} evaluations, {a:?} -> {b:?}",
                stats.evaluations
            );
        }
        assert!(brute || !certified, "missed collision on {a:?} -> {b:?}");
        colliding += usize::from(!brute);
        conservative += usize::from(brute && !certified);
    }
    eprintln!("{tested} motions, {colliding} colliding, {conservative} conservative");
    assert!(colliding > 15, "only {colliding} colliding motions");
    assert!(conservative * 20 < tested, "{conservative} conservative");
}

/// The Panda against itself and a shelf: certified never passes what 1e-4 rad sampling
/// rejects, self-collisions of the hand with the arm included.
#[test]
fn panda_self_collision_motions_are_certified() {
    let panda = preset("panda").unwrap();
    let shelf = Obstacle::Box {
        center: [0.5, 0.0, 0.4],
        size: [0.3, 0.8, 0.01],
        rotation: IDENTITY_ROTATION,
    };
    let c = CollisionChecker::new(panda.clone(), &[shelf], 0.0).unwrap();
    let colliding = motions_against_dense_sampling(&c, 9, 1.5, 300);
    assert!(colliding > 5, "only {colliding} colliding motions");
}

#[test]
fn pairs_colliding_in_every_sample_are_found() {
    // l2's box reaches back over l1's cylinder axis at every angle of j2 when it is long
    // enough: make one that always overlaps the cylinder of l1 (not adjacent: l1-l3).
    let urdf = MIXED.replace(
        r#"<link name="l3">"#,
        r#"<link name="l3"><collision><geometry><sphere radius="2.0"/></geometry></collision>"#,
    );
    let chain = UrdfModel::parse(&urdf).unwrap().select(None, None).unwrap();
    let hull = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.1, 0.0, 0.0),
        Point3::new(0.0, 0.1, 0.0),
        Point3::new(0.0, 0.0, 0.1),
    ];
    let meshes = BTreeMap::from([("package://t/hull.stl".to_string(), hull)]);
    let robot = Robot::from_urdf(chain, &[], &meshes).unwrap();
    let always = always_colliding(&robot, 200, 1);
    let names = robot.body().link_names();
    let named: Vec<(&str, &str)> = always
        .iter()
        .map(|&(a, b)| (names[a].as_str(), names[b].as_str()))
        .collect();
    assert!(
        named.contains(&("base", "l3")) || named.contains(&("l1", "l3")),
        "{named:?}"
    );
    assert_eq!(always_colliding(&robot, 200, 1), always, "deterministic");
    let pruned = robot.without_pairs(|p| {
        let (a, b) = (
            robot.body().shapes()[p.a].link,
            robot.body().shapes()[p.b].link,
        );
        always.contains(&(a.min(b), a.max(b)))
    });
    assert!(pruned.body().pairs().len() < robot.body().pairs().len());
}

/// DH robots check self-collision too: capsules with a link between them, except those
/// the links in between are too short to keep apart (the paper's arm: the base column and
/// the upper arm meet at the zero-length shoulder row, always).
#[test]
fn dh_capsules_collide_with_each_other_and_motions_are_certified() {
    let arm = Robot::pi_5dof();
    let body = arm.body();
    assert_eq!(
        body.link_pairs(),
        vec![(0, 3), (0, 4), (1, 3), (1, 4), (2, 4)]
    );
    assert_eq!(body.dropped_link_pairs(), &[(0, 2)]);
    // The forearm folded back over the upper arm passes through the shoulder.
    let folded = [0.0, 1.0, 3.1, 0.0, 0.0];
    let c = CollisionChecker::new(arm.clone(), &[], 0.0).unwrap();
    assert!(!c.is_valid(&folded));
    let off = CollisionChecker::new(arm.without_self_collision(), &[], 0.0).unwrap();
    assert!(off.is_valid(&folded));
    assert!(off.robot().body().pairs().is_empty());

    // The paper's arm meets itself only in corners of its limits (a straight motion
    // between two valid configurations seldom crosses one); a UR5-like DH arm with full
    // turns folds into itself inside its limits.
    let joints = armplan_testkit::fixtures::UR5_DH
        .iter()
        .map(|&(alpha, a, d)| Joint::new(alpha, a, d, -TAU, TAU))
        .collect();
    let ur5 = Robot::new(Convention::Standard, joints, &[0.04]).unwrap();
    assert!(!ur5.body().pairs().is_empty());
    let c = CollisionChecker::new(ur5, &[], 0.0).unwrap();
    let colliding = motions_against_dense_sampling(&c, 21, 2.0, 300);
    assert!(colliding > 5, "only {colliding} self-colliding motions");
}

/// `count` motions between valid configurations (a uniform one, and it moved by up to
/// `reach` rad per joint, clamped into the limits), seeded: asserts that the certified
/// check passes none that dense sampling at 1e-4 rad finds colliding, and returns how
/// many collided.
fn motions_against_dense_sampling(
    c: &CollisionChecker,
    seed: u64,
    reach: Real,
    count: usize,
) -> usize {
    let robot = c.robot();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut tested, mut colliding) = (0, 0);
    while tested < count {
        let a = random_config(robot, &mut rng);
        if !c.is_valid(&a) {
            continue;
        }
        let mut b = a.clone();
        for (v, &(lo, hi)) in b.iter_mut().zip(robot.limits()) {
            *v = (*v + rng.random_range(-reach..=reach)).clamp(lo, hi);
        }
        if !c.is_valid(&b) {
            continue;
        }
        tested += 1;
        let brute = sampled_motion_valid(c, &a, &b, 1e-4);
        assert!(brute || !c.check_motion(&a, &b), "missed {a:?} -> {b:?}");
        colliding += usize::from(!brute);
    }
    colliding
}
