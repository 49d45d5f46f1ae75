//! The oracle's URDF robots: FK against the DH tables of `robots/README.md`, chain and
//! joint names, self-collision pairs and detection, world collision, dense rejection of
//! a path through a thin obstacle, the shape distances against closed forms, and bad
//! input refused without a panic.

use std::f64::consts::{FRAC_PI_2, PI};

use armplan_testkit::fixtures;
use armplan_testkit::oracle::{M3, Oracle, Robot, Solid, V3, point_distance, quaternion_matrix};
use armplan_testkit::rng::Rng;
use armplan_testkit::urdf::{
    MESH_UNSUPPORTED, PANDA_SRDF, Pose, UrdfArm, convex_distance, rpy_matrix, shape_distance,
};
use serde_json::{Value, json};

fn rx(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}
fn rz(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}
fn trans(p: V3) -> Pose {
    Pose {
        rot: rx(0.0),
        pos: p,
    }
}
fn rot(m: M3) -> Pose {
    Pose {
        rot: m,
        pos: [0.0; 3],
    }
}
/// Largest entry difference of position and rotation.
fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let p = (0..3)
        .map(|i| (a.pos[i] - b.pos[i]).abs())
        .fold(0.0, f64::max);
    let r = (0..9)
        .map(|k| (a.rot[k / 3][k % 3] - b.rot[k / 3][k % 3]).abs())
        .fold(0.0, f64::max);
    (p, r)
}

fn random_q(u: &UrdfArm, rng: &mut Rng) -> Vec<f64> {
    let (lo, hi): (Vec<f64>, Vec<f64>) = u.limits().into_iter().unzip();
    rng.point_in(&lo, &hi)
}

fn panda() -> UrdfArm {
    UrdfArm::panda().expect("the Panda preset reads")
}

/// The `ready` group state of `panda.srdf`, read from the file, in chain order.
fn panda_ready(u: &UrdfArm) -> Vec<f64> {
    let doc = roxmltree::Document::parse(PANDA_SRDF).unwrap();
    let state = doc
        .descendants()
        .find(|n| n.has_tag_name("group_state") && n.attribute("name") == Some("ready"))
        .expect("a ready state");
    u.joint_names()
        .iter()
        .map(|name| {
            state
                .children()
                .find(|j| j.attribute("name") == Some(name.as_str()))
                .and_then(|j| j.attribute("value"))
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("ready has no {name}"))
        })
        .collect()
}

fn panda_scene(obstacles: Value) -> Value {
    json!({"robot": "panda", "obstacles": obstacles})
}

/// A wire path through `qs` with positions from the oracle's own FK.
fn path(arm: &Robot, qs: &[Vec<f64>]) -> Value {
    let waypoints: Vec<Value> = qs
        .iter()
        .map(|q| json!({"joints": q, "position": arm.end_effector(q)}))
        .collect();
    json!({"waypoints": waypoints})
}

#[test]
fn panda_fk_matches_the_modified_dh_table_for_every_link_and_the_flange() {
    let u = panda();
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0, 0.107];
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0,
    ];
    let mut rng = Rng(7);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let q = random_q(&u, &mut rng);
        let poses = u.link_poses(&q);
        let mut t = Pose::IDENTITY;
        for i in 0..8 {
            let theta = q.get(i).copied().unwrap_or(0.0);
            // Modified DH: Rx(alpha) Dx(a) Rz(theta) Dz(d).
            t = t
                .then(&rot(rx(alpha[i])))
                .then(&trans([a[i], 0.0, 0.0]))
                .then(&rot(rz(theta)))
                .then(&trans([0.0, 0.0, d[i]]));
            let name = format!("panda_link{}", i + 1);
            let k = u.link_index(&name).unwrap_or_else(|| panic!("{name}"));
            let (ep, er) = pose_error(&poses[k], &t);
            worst = (worst.0.max(ep), worst.1.max(er));
            assert!(ep < 1e-9 && er < 1e-9, "{name} at {q:?}: {ep:e} m, {er:e}");
        }
    }
    eprintln!("panda worst: {worst:?}");
}

#[test]
fn ur5_tool0_matches_the_standard_dh_table_after_the_base_transform() {
    let u = UrdfArm::ur5().unwrap();
    let base = trans([0.0, 0.0, 0.9144])
        .then(&rot(rz(1.57)))
        .then(&rot(rz(PI)));
    let mut rng = Rng(11);
    for _ in 0..200 {
        let q = random_q(&u, &mut rng);
        let mut t = base;
        for (i, &(alpha, a, d)) in fixtures::UR5_DH.iter().enumerate() {
            // Standard DH: Rz(theta) Dz(d) Dx(a) Rx(alpha).
            t = t
                .then(&rot(rz(q[i])))
                .then(&trans([0.0, 0.0, d]))
                .then(&trans([a, 0.0, 0.0]))
                .then(&rot(rx(alpha)));
        }
        let tool0 = u.link_pose("tool0", &q).expect("tool0 is a robot link");
        let (ep, er) = pose_error(&tool0, &t);
        assert!(ep < 1e-8 && er < 1e-8, "tool0 at {q:?}: {ep:e} m, {er:e}");
    }
}

#[test]
fn chains_joint_names_limits_and_tips() {
    let p = panda();
    let names: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    assert_eq!(p.joint_names(), names);
    assert_eq!(p.links[p.tip].name, "panda_link7");
    assert_eq!(p.links[0].name, "panda_link0");
    // The file's joint 4 bounds, as written (not pi).
    let (lo4, hi4) = p.limits()[3];
    assert_eq!(
        (lo4.to_string(), hi4.to_string()),
        ("-3.1416".into(), "0.0873".into())
    );
    let u = UrdfArm::ur5().unwrap();
    assert_eq!(
        u.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert_eq!(u.links[u.tip].name, "wrist_3_link");
    assert_eq!(u.links[0].name, "offset_link");
    // Through the oracle, for URDF and DH robots alike.
    let o = Oracle::new(&panda_scene(json!([]))).unwrap();
    assert_eq!(o.arm.joint_names(), names);
    assert_eq!(o.arm.limits(), p.limits());
    let dh = Oracle::new(&fixtures::paper(10)).unwrap();
    assert_eq!(dh.arm.limits(), fixtures::pi_5dof_limits());
    assert_eq!(dh.arm.joint_names()[4], "joint5");
    assert!(dh.arm.as_dh().is_some());
    // The tip can be chosen, and the base: joint vectors follow.
    let short = UrdfArm::parse(
        armplan_testkit::urdf::PANDA_URDF,
        None,
        Some("panda_link2"),
        Some("panda_hand"),
    )
    .unwrap();
    assert_eq!(
        short.joint_names(),
        [
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    assert_eq!(short.links[short.tip].name, "panda_hand");
}

#[test]
fn self_collision_pairs_follow_the_rules() {
    let p = panda();
    let has = |a: &str, b: &str| {
        let (i, j) = (p.link_index(a).unwrap(), p.link_index(b).unwrap());
        p.pairs.contains(&(i.min(j), i.max(j)))
    };
    // Rigid (link7 - hand through the fixed link8; hand - fingers), adjacent
    // (link0 - link1), SRDF (link0 - link2, hand - link6): not checked.
    for (a, b) in [
        ("panda_link7", "panda_hand"),
        ("panda_hand", "panda_leftfinger"),
        ("panda_leftfinger", "panda_rightfinger"),
        ("panda_link0", "panda_link1"),
        ("panda_link5", "panda_link6"),
        ("panda_link0", "panda_link2"),
        ("panda_hand", "panda_link6"),
    ] {
        assert!(!has(a, b), "{a} - {b}");
    }
    for (a, b) in [
        ("panda_link0", "panda_hand"),
        ("panda_link1", "panda_hand"),
        ("panda_link2", "panda_leftfinger"),
        ("panda_link0", "panda_link5"),
    ] {
        assert!(has(a, b), "{a} - {b}");
    }
    // Without the SRDF, only rules (a) and (b) apply.
    let bare = UrdfArm::parse(armplan_testkit::urdf::PANDA_URDF, None, None, None).unwrap();
    assert!(bare.pairs.len() > p.pairs.len());
    let i = bare.link_index("panda_link0").unwrap();
    let j = bare.link_index("panda_link2").unwrap();
    assert!(bare.pairs.contains(&(i, j)));
}

#[test]
fn ready_is_free_and_a_folded_panda_collides_with_itself() {
    let scene = panda_scene(json!([]));
    let oracle = Oracle::new(&scene).unwrap();
    let u = oracle.arm.as_urdf().unwrap().clone();
    let ready = panda_ready(&u);
    assert_eq!(ready, [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    assert!(oracle.self_collision(&ready).is_none());
    assert!(oracle.self_clearance(&ready) > 0.0);
    assert!(oracle.config_valid(&ready));
    // Fold: joint 2 forward, joint 4 and 6 swept, until the hand (or link7, or a finger)
    // meets link0..2 (the deepest pair of a sample is the one reported).
    let hand_side = [
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
        "panda_rightfinger",
    ];
    let base_side = ["panda_link0", "panda_link1", "panda_link2"];
    let mut found = None;
    'sweep: for i4 in 0..=30 {
        for i6 in 0..=30 {
            let mut q = ready.clone();
            q[1] = 1.2;
            q[3] = -3.0 + 3.0 * f64::from(i4) / 30.0;
            q[5] = -0.08 + 3.9 * f64::from(i6) / 30.0;
            if let Some(hit) = oracle.self_collision(&q) {
                let plausible = |a: &str, b: &str| {
                    hand_side.contains(&a) && base_side.contains(&b)
                        || hand_side.contains(&b) && base_side.contains(&a)
                };
                if plausible(&hit.link_a, &hit.link_b) {
                    found = Some((q, hit));
                    break 'sweep;
                }
            }
        }
    }
    let (q, hit) = found.expect("some folded configuration self-collides");
    assert!(hit.distance < -1e-9, "{hit:?}");
    assert!(!oracle.config_valid(&q));
    // A path into it fails, naming the two links and the depth.
    let err = oracle
        .verify_joints(&[ready.clone(), q.clone()])
        .unwrap_err();
    assert!(err.contains("self-collision of"), "{err}");
    assert!(err.contains("depth"), "{err}");
    assert!(
        err.contains(&hit.link_a) || err.contains(&hit.link_b),
        "{err} vs {hit:?}"
    );
    // As a wire path too, with the collision at the last waypoint.
    let err = oracle
        .verify(&path(&oracle.arm, &[q.clone(), q.clone()]))
        .unwrap_err();
    assert!(
        err.contains("waypoint") && err.contains("self-collision"),
        "{err}"
    );
    // The pair the service would report as always colliding can be disabled.
    let relaxed = Oracle::new(&scene)
        .unwrap()
        .with_disabled_pairs(vec![(hit.link_b.clone(), hit.link_a.clone())])
        .unwrap();
    assert_ne!(
        relaxed.self_collision(&q).map(|h| (h.link_a, h.link_b)),
        Some((hit.link_a.clone(), hit.link_b.clone()))
    );
    assert!(
        Oracle::new(&scene)
            .unwrap()
            .with_disabled_pairs(vec![("panda_link0".into(), "no_such_link".into())])
            .is_err()
    );
    assert!(
        Oracle::new(&fixtures::paper(10))
            .unwrap()
            .with_disabled_pairs(vec![("a".into(), "b".into())])
            .is_err()
    );
}

#[test]
fn a_box_at_the_hand_collides_and_one_metre_away_does_not() {
    let u = panda();
    let ready = panda_ready(&u);
    let hand = u.link_pose("panda_hand", &ready).unwrap().pos;
    let at = |c: V3| {
        Oracle::new(&panda_scene(
            json!([{"type": "box", "center": c, "size": [0.05, 0.05, 0.05]}]),
        ))
        .unwrap()
    };
    let o = at(hand);
    assert!(o.clearance(&ready) < 0.0);
    assert!(!o.config_valid(&ready));
    let far = at([hand[0], hand[1], hand[2] + 1.0]);
    assert!(far.clearance(&ready) > 0.0);
    assert!(far.config_valid(&ready));
    // The margin inflates the robot: a box 5 cm above the hand's highest sphere is
    // clear without it and not with 10 cm.
    let shapes = u.shapes(&ready);
    let top = shapes
        .iter()
        .flatten()
        .filter_map(|s| match s {
            Solid::Sphere(c, r) => Some(c[2] + r),
            _ => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let lid = json!([{"type": "box", "center": [0.0, 0.0, top + 0.05 + 0.005],
                      "size": [3.0, 3.0, 0.01]}]);
    let clear = Oracle::new(&panda_scene(lid.clone())).unwrap();
    assert!((clear.clearance(&ready) - 0.05).abs() < 1e-9);
    let wide = Oracle::new(&json!({"robot": "panda", "obstacles": lid,
        "roadmap": {"margin": 0.1}}))
    .unwrap();
    assert!(!wide.config_valid(&ready));
    assert!(
        wide.self_collision(&ready).is_none(),
        "the margin is not self-applied"
    );
    // free_config works on URDF scenes.
    let q = fixtures::free_config(&far, &mut Rng(3), 0.01);
    assert!(far.config_valid(&q));
}

#[test]
fn a_path_through_a_thin_obstacle_between_valid_waypoints_is_rejected() {
    let u = panda();
    let ready = panda_ready(&u);
    let hand = u.link_pose("panda_hand", &ready).unwrap().pos;
    // A 1 cm wall in the plane y = 0, in front of the base, swept through by joint 1.
    let scene = panda_scene(json!([{"type": "box", "center": [hand[0], 0.0, hand[2]],
        "size": [0.2, 0.01, 0.2]}]));
    let oracle = Oracle::new(&scene).unwrap();
    let (mut a, mut b) = (ready.clone(), ready.clone());
    a[0] = -0.8;
    b[0] = 0.8;
    assert!(oracle.config_valid(&a) && oracle.config_valid(&b));
    assert!(!oracle.config_valid(&ready));
    let err = oracle.verify_joints(&[a.clone(), b.clone()]).unwrap_err();
    assert!(err.contains("segment 0: collision"), "{err}");
    let err = oracle
        .verify(&path(&oracle.arm, &[a.clone(), b]))
        .unwrap_err();
    assert!(err.contains("collision"), "{err}");
    // Going the other way round is fine.
    let mut c = a.clone();
    c[0] = -2.0;
    let v = oracle.verify(&path(&oracle.arm, &[a, c])).unwrap();
    assert!(v.min_clearance > 0.0 && v.min_self_clearance > 0.0, "{v:?}");
}

/// A random rotation (a normalised random quaternion).
fn random_rotation(rng: &mut Rng) -> M3 {
    quaternion_matrix([
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    ])
}

fn random_point(rng: &mut Rng, r: f64) -> V3 {
    [rng.range(-r, r), rng.range(-r, r), rng.range(-r, r)]
}

#[test]
fn gjk_agrees_with_the_closed_forms() {
    let mut rng = Rng(5);
    let mut apart = 0;
    for _ in 0..2000 {
        let b = Solid::Box(
            random_point(&mut rng, 0.1),
            [
                rng.range(0.01, 0.2),
                rng.range(0.01, 0.2),
                rng.range(0.01, 0.2),
            ],
            random_rotation(&mut rng),
        );
        let c = Solid::Cylinder(
            random_point(&mut rng, 0.1),
            rng.range(0.01, 0.2),
            rng.range(0.01, 0.2),
            random_rotation(&mut rng),
        );
        let centre = random_point(&mut rng, 0.6);
        let r = rng.range(0.01, 0.2);
        let ball = Solid::Sphere(centre, r);
        for s in [&b, &c] {
            let exact = point_distance(s, centre) - r;
            let gjk = convex_distance(s, &ball);
            if exact > 1e-6 {
                apart += 1;
                assert!(
                    gjk <= exact + 1e-12 && gjk >= exact - 2e-11,
                    "{s:?} vs {ball:?}: {gjk} vs {exact}"
                );
            } else if exact < -1e-6 {
                assert!(gjk < 0.0, "{s:?} vs {ball:?}: {gjk} vs {exact}");
            }
            // The closed form is what shape_distance uses with a sphere.
            assert_eq!(shape_distance(s, &ball), exact);
        }
    }
    assert!(apart > 500, "{apart}");
    // Curved against flat: a turned cylinder under a big box equals the halfspace of the
    // box's lower face (exact); two parallel cylinders side by side.
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let c = Solid::Cylinder(
            random_point(&mut rng, 0.1),
            rng.range(0.01, 0.2),
            rng.range(0.01, 0.2),
            random_rotation(&mut rng),
        );
        let gap = rng.range(0.4, 0.8);
        let slab = Solid::Box([0.0, 0.0, gap + 10.0], [10.0, 10.0, 10.0], rx(0.0));
        let exact = convex_distance(&c, &Solid::Plane([0.0, 0.0, -1.0], -gap));
        let gjk = convex_distance(&c, &slab);
        worst = worst.max((gjk - exact).abs());
        assert!(
            gjk <= exact + 1e-12 && gjk >= exact - 1e-10,
            "{c:?}: {gjk} vs {exact}"
        );
        let m = random_rotation(&mut rng);
        let (r1, r2) = (rng.range(0.01, 0.2), rng.range(0.01, 0.2));
        let side = r1 + r2 + rng.range(0.001, 0.3);
        let c1 = Solid::Cylinder([0.0; 3], r1, 0.3, m);
        let c2 = Solid::Cylinder([m[0][0] * side, m[1][0] * side, m[2][0] * side], r2, 0.2, m);
        let d = convex_distance(&c1, &c2);
        worst = worst.max((d - (side - r1 - r2)).abs());
        assert!(
            (d - (side - r1 - r2)).abs() < 1e-10,
            "{d} vs {}",
            side - r1 - r2
        );
    }
    eprintln!("worst cylinder error {worst:e}");
    // Two axis-aligned boxes 3 cm apart along x, one turned 90 degrees about x.
    let a = Solid::Box([0.0; 3], [0.1, 0.1, 0.1], rpy_matrix(0.0, 0.0, 0.0));
    let b = Solid::Box(
        [0.23, 0.05, 0.0],
        [0.1, 0.2, 0.05],
        rpy_matrix(FRAC_PI_2, 0.0, 0.0),
    );
    assert!((convex_distance(&a, &b) - 0.03).abs() < 1e-11);
    // Overlapping by 2 cm: minus a depth estimate of at least 2 cm, found exactly here
    // (the box's face normal is a search direction).
    let c = Solid::Box([0.18, 0.0, 0.0], [0.1, 0.1, 0.1], rpy_matrix(0.0, 0.0, 0.0));
    assert!((convex_distance(&a, &c) + 0.02).abs() < 1e-12);
    // A cylinder against a halfspace: exact, inside or out.
    let cyl = Solid::Cylinder([0.0, 0.0, 0.5], 0.1, 0.2, rpy_matrix(FRAC_PI_2, 0.0, 0.0));
    let floor = Solid::Plane([0.0, 0.0, 1.0], 0.3);
    // The cylinder lies along y: its lowest point is at z = 0.4.
    assert!((convex_distance(&cyl, &floor) - 0.1).abs() < 1e-12);
    let high = Solid::Plane([0.0, 0.0, 1.0], 0.45);
    assert!((convex_distance(&cyl, &high) + 0.05).abs() < 1e-12);
}

/// A two-link robot of a box and a cylinder: revolute about z, then prismatic along x,
/// then a fixed tool; plus a branch behind a movable joint off the chain.
const SMALL: &str = r#"<robot name="small">
  <link name="world"/>
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
    <geometry><cylinder radius="0.05" length="0.5"/></geometry></collision></link>
  <link name="slider"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="tool"/>
  <link name="side"><collision><geometry><mesh filename="package://x.stl"/></geometry></collision></link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 1"/></joint>
  <joint name="turn" type="continuous"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 2"/></joint>
  <joint name="slide" type="prismatic"><parent link="arm"/><child link="slider"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/><limit lower="-0.1" upper="0.2" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="slider"/><child link="tool"/><origin xyz="0 0 -0.1"/></joint>
  <joint name="side_joint" type="revolute"><parent link="base"/><child link="side"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>
</robot>"#;

#[test]
fn a_wire_urdf_with_boxes_cylinders_and_a_prismatic_joint() {
    // The off-chain branch (with its mesh) is not part of the robot: no error.
    let robot = json!({"urdf": SMALL, "tip_link": "tool", "meshes": {"x.stl": "ignored"}});
    let r = Robot::from_wire(&robot).unwrap();
    let u = r.as_urdf().unwrap();
    assert_eq!(u.joint_names(), ["turn", "slide"]);
    assert_eq!(u.limits(), [(-PI, PI), (-0.1, 0.2)]);
    assert!(u.link_index("side").is_none());
    // turn by 90 degrees, slide 0.1: tool at (0, 0.6, 1.0).
    let e = r.end_effector(&[FRAC_PI_2, 0.1]);
    let want = [0.0, 0.6, 1.0];
    assert!((0..3).all(|k| (e[k] - want[k]).abs() < 1e-12), "{e:?}");
    // A box obstacle 10 cm beyond the cylinder's end, with the slider retracted.
    let scene = json!({"robot": robot, "obstacles": [
        {"type": "box", "center": [0.7, 0.0, 1.1], "size": [0.1, 0.4, 0.4]}]});
    let o = Oracle::new(&scene).unwrap();
    // The cylinder's flat end at x = 0.5 faces the box's face at 0.65 (the slider's
    // sphere reaches 0.44).
    assert!(
        (o.clearance(&[0.0, -0.1]) - 0.15).abs() < 1e-9,
        "{}",
        o.clearance(&[0.0, -0.1])
    );
    assert!(!o.config_valid(&[0.0, 0.2]));
    assert!(o.config_valid(&[PI / 2.0, 0.2]));
    // Without a tip the default tip is ambiguous (two chains end below the base).
    let err = Robot::from_wire(&json!({"urdf": SMALL})).unwrap_err();
    assert!(err.contains("several candidate tips"), "{err}");
    // A mesh on a robot link is refused.
    let err = Robot::from_wire(&json!({"urdf": SMALL, "tip_link": "side"})).unwrap_err();
    assert!(err.contains(MESH_UNSUPPORTED), "{err}");
    // Base selection: from `arm` down, one joint.
    let sub = Robot::from_wire(&json!({"urdf": SMALL, "base_link": "arm"})).unwrap();
    assert_eq!(sub.joint_names(), ["slide"]);
}

#[test]
fn bad_urdf_input_is_an_error_not_a_panic() {
    let bad = [
        json!({"urdf": "not xml"}),
        json!({"urdf": "<robot><link/></robot>"}),
        json!({"urdf": 5}),
        json!({"urdf": SMALL, "tip_link": "nowhere"}),
        json!({"urdf": SMALL, "base_link": "slider", "tip_link": "arm"}),
        json!({"urdf": SMALL, "base_link": "tool"}),
        json!({"urdf": SMALL.replace("continuous", "floating"), "tip_link": "tool"}),
        json!({"urdf": SMALL.replace("0.2 0.2 0.1", "0.2 nan 0.1"), "tip_link": "tool"}),
        json!({"urdf": SMALL.replace("radius=\"0.04\"", "radius=\"-1\""), "tip_link": "tool"}),
        json!({"urdf": SMALL.replace("axis xyz=\"0 0 2\"", "axis xyz=\"0 0 0\""), "tip_link": "tool"}),
        json!({"urdf": SMALL, "tip_link": "tool", "srdf": "<robot><disable_collisions link1=\"base\" link2=\"ghost\"/></robot>"}),
        json!({"urdf": "<robot><link name=\"a\"/><link name=\"b\"/>
            <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><limit/></joint>
            <joint name=\"k\" type=\"revolute\"><parent link=\"b\"/><child link=\"a\"/><limit/></joint></robot>"}),
        json!({"urdf": "<robot><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>
            <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><limit/></joint>
            <joint name=\"k\" type=\"revolute\"><parent link=\"c\"/><child link=\"b\"/><limit/></joint></robot>"}),
        json!("kuka"),
    ];
    for robot in bad {
        let scene = json!({"robot": robot});
        assert!(Oracle::new(&scene).is_err(), "{robot}");
    }
    // And the DH forms are untouched.
    assert!(Oracle::new(&json!({"robot": "pi-5dof"})).is_ok());
    assert!(Oracle::new(&json!({"robot": fixtures::ur5_robot(PI, 0.04)})).is_ok());
}
