//! URDF/SRDF robot models (`armplan_core::robot::urdf`): FK of the real Panda and UR5
//! files against their published DH tables, chain selection, geometry and SRDF counts,
//! every refused input, and parse robustness.

use armplan_core::math::{Isometry3, Matrix3, Real, UnitQuaternion, Vector3};
use armplan_core::robot::urdf::{
    Geometry, JointType, UrdfError, UrdfLimits, UrdfModel, UrdfRobot, parse_srdf,
};
use armplan_core::robot::{Convention, Joint, JointsError, Robot};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

const PANDA: &str = include_str!("../../../robots/panda/panda_spherized.urdf");
const PANDA_SRDF: &str = include_str!("../../../robots/panda/panda.srdf");
const UR5: &str = include_str!("../../../robots/ur5/ur5_spherized.urdf");
const UR5_SRDF: &str = include_str!("../../../robots/ur5/ur5.srdf");

/// The published modified (Craig) DH table of the Panda: row `i` is
/// `(alpha_{i-1}, a_{i-1}, d_i)`; the flange (panda_link8) is `d = 0.107` along link 7's z.
const PANDA_ALPHA: [Real; 7] = [
    0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
];
const PANDA_A: [Real; 7] = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
const PANDA_D: [Real; 7] = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
const PANDA_FLANGE_D: Real = 0.107;

/// The UR5's base in the file's root frame (offset_link): `Trans(0, 0, 0.9144)
/// RotZ(1.57)` (the file's offset_joint, 1.57 as written) then `RotZ(pi)` (the standard
/// DH base frame is ROS base_link turned half a turn about z).
fn ur5_dh_base() -> Isometry3 {
    Isometry3::from_parts(
        Vector3::new(0.0, 0.0, 0.9144).into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.57)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
    )
}

fn robot(urdf: &str) -> UrdfRobot {
    UrdfModel::parse(urdf).unwrap().select(None, None).unwrap()
}

fn random_q(r: &UrdfRobot, rng: &mut ChaCha8Rng) -> Vec<Real> {
    r.joints()
        .iter()
        .map(|j| rng.random_range(j.lower..=j.upper))
        .collect()
}

/// (position error, largest rotation-matrix entry error).
fn pose_error(p: &Isometry3, pos: &Vector3, rot: &Matrix3) -> (Real, Real) {
    let r = p.rotation.to_rotation_matrix().into_inner();
    ((p.translation.vector - pos).norm(), (r - rot).abs().max())
}

#[test]
fn panda_fk_matches_the_modified_dh_table_at_every_link() {
    let panda = robot(PANDA);
    assert_eq!(
        panda.joint_names(),
        (1..=7)
            .map(|i| format!("panda_joint{i}"))
            .collect::<Vec<_>>()
    );
    let rows = (0..7)
        .map(|i| {
            let j = &panda.joints()[i];
            Joint::new(PANDA_ALPHA[i], PANDA_A[i], PANDA_D[i], j.lower, j.upper)
        })
        .collect();
    let dh = Robot::new(Convention::Modified, rows, &[0.05]).unwrap();
    let index: Vec<usize> = (0..=8)
        .map(|k| panda.link_index(&format!("panda_link{k}")).unwrap())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut max_pos, mut max_rot) = (0.0, 0.0);
    for _ in 0..1000 {
        let q = random_q(&panda, &mut rng);
        let poses = panda.link_poses(&q).unwrap();
        let f = dh.fk(&q);
        for k in 0..=8 {
            let (pos, rot) = if k < 8 {
                (f.origin(k).coords, *f.rotation(k))
            } else {
                let r7 = *f.rotation(7);
                (
                    f.origin(7).coords + r7 * Vector3::new(0.0, 0.0, PANDA_FLANGE_D),
                    r7,
                )
            };
            let (ep, er) = pose_error(&poses[index[k]], &pos, &rot);
            max_pos = Real::max(max_pos, ep);
            max_rot = Real::max(max_rot, er);
        }
        let (ep, er) = pose_error(
            &panda.tip_pose(&q).unwrap(),
            &f.origin(7).coords,
            f.rotation(7),
        );
        assert!(ep < 1e-9 && er < 1e-9);
    }
    eprintln!("panda: max link position error {max_pos:e} m, rotation entry error {max_rot:e}");
    assert!(
        max_pos < 1e-9 && max_rot < 1e-9,
        "{max_pos:e} m, {max_rot:e}"
    );
}

/// UR5 tool0 against the standard DH table over 1,000 configurations; returns the
/// largest position and rotation-entry errors.
fn ur5_tool0_error(urdf: &str) -> (Real, Real) {
    let model = UrdfModel::parse(urdf).unwrap();
    let ur5 = model.select(None, Some("tool0")).unwrap();
    let rows = armplan_testkit::fixtures::UR5_DH
        .iter()
        .zip(ur5.joints())
        .map(|(&(alpha, a, d), j)| Joint::new(alpha, a, d, j.lower, j.upper))
        .collect();
    let dh = Robot::new(Convention::Standard, rows, &[0.05]).unwrap();
    let base = ur5_dh_base();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut max_pos, mut max_rot) = (0.0, 0.0);
    for _ in 0..1000 {
        let q = random_q(&ur5, &mut rng);
        let expected = base * dh.fk(&q).isometry(6);
        let r = expected.rotation.to_rotation_matrix().into_inner();
        let (ep, er) = pose_error(&ur5.tip_pose(&q).unwrap(), &expected.translation.vector, &r);
        let poses = ur5.link_poses(&q).unwrap();
        let (ep2, er2) = pose_error(&poses[ur5.tip()], &expected.translation.vector, &r);
        max_pos = Real::max(max_pos, ep.max(ep2));
        max_rot = Real::max(max_rot, er.max(er2));
    }
    (max_pos, max_rot)
}

/// The file writes pi/2 as 1.570796325 (`DELTA` = 1.8e-9 rad short) in four joint
/// origins, three of them on the way to tool0 (shoulder_lift, wrist_1, tool0's own; the
/// fourth leads to ee_link), so tool0 can differ from the DH table by up to `3 DELTA` in
/// rotation and `DELTA` times the lever arms (at most 1.24 m from shoulder_lift, 0.27 m
/// from wrist_1; none from tool0's own joint) in position: a few 1e-9, not 1e-9. With
/// those written as pi/2 it matches to 1e-12, which shows the residue is the file's
/// rounding, not the FK.
#[test]
fn ur5_tool0_matches_the_standard_dh_table() {
    const DELTA: Real = FRAC_PI_2 - 1.570796325;
    let (pos, rot) = ur5_tool0_error(UR5);
    eprintln!("ur5 tool0 as written: max position error {pos:e} m, rotation entry error {rot:e}");
    assert!(
        pos < 1.51 * DELTA && rot < 3.0 * DELTA,
        "{pos:e} m, {rot:e}"
    );
    assert!(
        pos > 1e-10 && rot > 1e-10,
        "the rounding shows: {pos:e} m, {rot:e}"
    );
    assert_eq!(UR5.matches("1.570796325").count(), 4);
    let exact = UR5.replace("1.570796325", "1.5707963267948966");
    let (pos, rot) = ur5_tool0_error(&exact);
    eprintln!(
        "ur5 tool0 with exact pi/2: max position error {pos:e} m, rotation entry error {rot:e}"
    );
    assert!(pos < 1e-12 && rot < 1e-12, "{pos:e} m, {rot:e}");
}

#[test]
fn default_chains_of_the_panda_and_the_ur5() {
    let panda = robot(PANDA);
    assert_eq!(panda.links()[panda.base()].name, "panda_link0");
    assert_eq!(panda.links()[panda.tip()].name, "panda_link7");
    assert!(panda.joints().iter().all(|j| j.kind == JointType::Revolute));
    assert_eq!(panda.links().len(), 13);
    assert!(panda.excluded().is_empty());
    let ur5 = robot(UR5);
    assert_eq!(ur5.links()[0].name, "offset_link");
    assert_eq!(ur5.links()[ur5.tip()].name, "wrist_3_link");
    assert_eq!(
        ur5.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    // base_link hangs off the root by the fixed offset joint: static.
    let b = ur5.link_index("base_link").unwrap();
    assert_eq!(ur5.links()[b].moved_by, None);
    let poses = ur5.link_poses(&[0.3; 6]).unwrap();
    assert!((poses[b].translation.vector.z - 0.9144).abs() < 1e-15);
}

#[test]
fn explicit_base_and_tip() {
    let model = UrdfModel::parse(PANDA).unwrap();
    let hand = model
        .select(Some("panda_link0"), Some("panda_hand"))
        .unwrap();
    let arm = model.select(None, None).unwrap();
    let q = [0.1, -0.4, 0.3, -2.0, 0.5, 1.5, 0.7];
    let expected = arm.tip_pose(&q).unwrap()
        * Isometry3::from_parts(
            Vector3::new(0.0, 0.0, PANDA_FLANGE_D).into(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -PI / 4.0),
        );
    let got = hand.tip_pose(&q).unwrap();
    assert!((got.translation.vector - expected.translation.vector).norm() < 1e-12);
    assert!(got.rotation.angle_to(&expected.rotation) < 1e-9);

    // A base inside the arm: the chain starts there, the links above are not part of it.
    let wrist = model
        .select(Some("panda_link4"), Some("panda_link8"))
        .unwrap();
    assert_eq!(
        wrist.joint_names(),
        ["panda_joint5", "panda_joint6", "panda_joint7"]
    );
    assert!(wrist.link_index("panda_link3").is_none());
    assert_eq!(wrist.links()[0].name, "panda_link4");
    // A tip inside the arm: the joints below it are left out with their links.
    let short = model.select(None, Some("panda_link3")).unwrap();
    assert_eq!(short.dof(), 3);
    assert_eq!(short.excluded(), ["panda_link4"]);
    assert!(short.link_index("panda_hand").is_none());

    let ur5 = UrdfModel::parse(UR5).unwrap();
    let r = ur5.select(Some("base_link"), Some("tool0")).unwrap();
    assert_eq!(r.dof(), 6);
    assert!(r.link_index("offset_link").is_none());
    // In base_link's frame, with q = 0 the UR5's tool0 is at the DH position
    // (a2 + a3, -(d4 + d6), d1 - d5) turned by RotZ(pi) (a2, a3 negative).
    let p = r.tip_pose(&[0.0; 6]).unwrap().translation.vector;
    let e = Vector3::new(0.425 + 0.39225, 0.10915 + 0.0823, 0.089159 - 0.09465);
    assert!((p - e).norm() < 1e-8, "{p:?}");

    for (base, tip, err) in [
        (Some("nope"), None, "base_link"),
        (None, Some("nope"), "tip_link"),
    ] {
        let e = model.select(base, tip).unwrap_err();
        assert_eq!(
            e,
            UrdfError::LinkNotFound {
                field: err,
                name: "nope".into()
            }
        );
        assert!(e.to_string().contains("\"nope\""), "{e}");
    }
    let e = model
        .select(Some("panda_link5"), Some("panda_link2"))
        .unwrap_err();
    assert!(matches!(e, UrdfError::TipNotBelowBase { .. }), "{e:?}");
    assert!(e.to_string().contains("panda_link2") && e.to_string().contains("panda_link5"));
    let e = model
        .select(Some("panda_link8"), Some("panda_hand"))
        .unwrap_err();
    assert!(matches!(e, UrdfError::NoMovableJoint { .. }), "{e:?}");
    assert!(e.to_string().contains("panda_link8"), "{e}");
    let e = model.select(Some("panda_link7"), None).unwrap_err();
    assert!(
        matches!(e, UrdfError::NoMovableJoint { tip: None, .. }),
        "{e:?}"
    );
}

/// A torso with two arms: two movable branches.
const TWO_ARMS: &str = r#"<robot name="two">
  <link name="torso"/>
  <link name="l1"/><link name="l2"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="r1"/><link name="r2"/><link name="r_hand"/>
  <joint name="lj1" type="revolute"><parent link="torso"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="lj2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/></joint>
  <joint name="rj1" type="revolute"><parent link="torso"/><child link="r1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="rj2" type="prismatic"><parent link="r1"/><child link="r2"/><axis xyz="0 0 2"/><limit lower="0" upper="0.3" velocity="1" effort="1"/></joint>
  <joint name="rfix" type="fixed"><parent link="r2"/><child link="r_hand"/><origin xyz="0 0 0.1"/></joint>
</robot>"#;

#[test]
fn a_tree_with_two_movable_branches_needs_a_tip() {
    let model = UrdfModel::parse(TWO_ARMS).unwrap();
    let e = model.select(None, None).unwrap_err();
    assert_eq!(
        e,
        UrdfError::SeveralTips {
            base: "torso".into(),
            tips: vec!["l2".into(), "r2".into()]
        }
    );
    assert!(
        e.to_string().contains("\"l2\"") && e.to_string().contains("\"r2\""),
        "{e}"
    );
    let right = model.select(None, Some("r_hand")).unwrap();
    assert_eq!(right.joint_names(), ["rj1", "rj2"]);
    assert_eq!(right.excluded(), ["l1"]);
    assert!(right.geometries().is_empty());
    // Prismatic: the (normalised) axis is z, so r_hand is 0.2 + 0.1 up at q = (0, 0.2).
    let p = right.tip_pose(&[0.0, 0.2]).unwrap();
    assert!((p.translation.vector - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-15);
    let left = model.select(None, Some("l2")).unwrap();
    assert_eq!(left.joints()[1].kind, JointType::Continuous);
    assert_eq!((left.joints()[1].lower, left.joints()[1].upper), (-PI, PI));
    assert_eq!(left.geometries().len(), 1);
    assert_eq!(left.geometries()[0].link, left.tip());
    assert!(left.check_joints(&[0.0, PI]).is_ok());
    assert!(matches!(
        left.check_joints(&[0.0, 3.2]),
        Err(JointsError::OutOfLimits { index: 1, .. })
    ));
}

#[test]
fn joint_vectors_are_checked() {
    let panda = robot(PANDA);
    assert_eq!(
        panda.link_poses(&[0.0; 6]),
        Err(JointsError::WrongLength {
            expected: 7,
            got: 6
        })
    );
    let mut q = [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0];
    assert!(panda.link_poses(&q).is_ok());
    q[2] = Real::NAN;
    assert_eq!(panda.tip_pose(&q), Err(JointsError::NotFinite { index: 2 }));
    q[2] = 0.0;
    q[3] = 0.5; // joint 4 is in [-3.1416, 0.0873]
    assert!(matches!(
        panda.tip_pose(&q),
        Err(JointsError::OutOfLimits { index: 3, .. })
    ));
}

#[test]
fn fixed_hand_and_finger_links_move_with_their_spheres() {
    let panda = robot(PANDA);
    let spheres = |r: &UrdfRobot| {
        r.geometries()
            .iter()
            .filter(|g| matches!(g.collision.geometry, Geometry::Sphere { .. }))
            .count()
    };
    assert_eq!(panda.geometries().len(), 59);
    assert_eq!(spheres(&panda), 59);
    for name in ["panda_hand", "panda_leftfinger", "panda_rightfinger"] {
        let i = panda.link_index(name).unwrap();
        assert_eq!(panda.links()[i].moved_by, Some(6), "{name}");
        assert_eq!(panda.links()[i].joint, None, "{name}");
        assert!(panda.geometries().iter().any(|g| g.link == i), "{name}");
    }
    let hand = panda.link_index("panda_hand").unwrap();
    assert_eq!(
        panda.geometries().iter().filter(|g| g.link == hand).count(),
        18
    );
    let l0 = panda.link_index("panda_link0").unwrap();
    assert_eq!(panda.links()[l0].moved_by, None);
    // A hand sphere follows joint 7.
    let g = panda.geometries().iter().find(|g| g.link == hand).unwrap();
    let q0 = [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0];
    let q1 = [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 1.0];
    let at = |q: &[Real]| {
        (panda.link_poses(q).unwrap()[hand] * g.collision.origin)
            .translation
            .vector
    };
    assert!((at(&q0) - at(&q1)).norm() > 1e-3);

    let ur5 = robot(UR5);
    assert_eq!(ur5.geometries().len(), 40);
    assert_eq!(spheres(&ur5), 40);
    // The gripper (fixed joints below wrist_3_link) is part of the robot, moved by wrist_3.
    let finger = ur5.link_index("robotiq_85_left_finger_tip_link").unwrap();
    assert_eq!(ur5.links()[finger].moved_by, Some(5));
    for (i, l) in ur5.links().iter().enumerate() {
        assert!(l.parent.is_none_or(|p| p < i));
    }
}

#[test]
fn srdf_disabled_pairs() {
    let panda = UrdfModel::parse(PANDA).unwrap();
    let pairs = parse_srdf(PANDA_SRDF, &panda).unwrap();
    assert_eq!(pairs.len(), 34);
    assert_eq!(
        pairs[0],
        ("panda_link0".to_string(), "panda_link1".to_string())
    );
    let ur5 = UrdfModel::parse(UR5).unwrap();
    assert_eq!(parse_srdf(UR5_SRDF, &ur5).unwrap().len(), 88);

    let bad = r#"<robot name="panda"><disable_collisions link1="panda_link0" link2="panda_link1" reason="Adjacent"/>
      <disable_collisions link1="panda_link1" link2="panda_lnk2" reason="Adjacent"/></robot>"#;
    let e = parse_srdf(bad, &panda).unwrap_err();
    assert_eq!(
        e,
        UrdfError::UnknownLink {
            field: "disable_collisions[1].link2".into(),
            link: "panda_lnk2".into()
        }
    );
    assert!(e.to_string().contains("panda_lnk2"), "{e}");
    let e = parse_srdf(
        r#"<robot><disable_collisions link1="panda_link0"/></robot>"#,
        &panda,
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("disable_collisions[0].link2"));
    assert!(matches!(
        parse_srdf("<srdf/>", &panda),
        Err(UrdfError::NoRobot { .. })
    ));
    // The Panda's SRDF against the UR5's model: its links are unknown there.
    assert!(matches!(
        parse_srdf(PANDA_SRDF, &ur5),
        Err(UrdfError::UnknownLink { .. })
    ));
}

/// One revolute joint between two links; the tests below break one piece at a time.
const ONE: &str = r#"<robot name="one">
  <link name="a"/>
  <link name="b"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>"#;

fn err(urdf: &str) -> UrdfError {
    match UrdfModel::parse(urdf) {
        Ok(_) => panic!("accepted: {urdf}"),
        Err(e) => e,
    }
}

/// `ONE` with `from` replaced by `to`: the error, checked to name `names` in its message.
fn broken(from: &str, to: &str, names: &[&str]) -> UrdfError {
    assert!(ONE.contains(from), "{from}");
    let e = err(&ONE.replacen(from, to, 1));
    let msg = e.to_string();
    for n in names {
        assert!(msg.contains(n), "{msg:?} does not name {n}");
    }
    e
}

#[test]
fn the_template_is_valid() {
    let r = robot(ONE);
    assert_eq!(r.dof(), 1);
    assert_eq!(r.geometries().len(), 1);
}

#[test]
fn refused_documents() {
    let e = err("<robot name='x'>\n  <link name='a'>");
    assert!(
        matches!(
            e,
            UrdfError::Xml {
                line: 2,
                column: 18,
                ..
            }
        ),
        "{e:?}"
    );
    let e = err("<robot>\n<link name='a'/>\n</robt>");
    assert!(matches!(e, UrdfError::Xml { line: 3, .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("not well-formed XML at line 3, column "),
        "{e}"
    );
    eprintln!("{e}");
    assert!(matches!(err("not xml at all"), UrdfError::Xml { .. }));
    assert!(matches!(err(""), UrdfError::Xml { .. }));
    assert_eq!(
        err("<model><link name='a'/></model>"),
        UrdfError::NoRobot {
            found: "model".into()
        }
    );
    assert_eq!(err("<robot name='x'/>"), UrdfError::NoLinks);
}

#[test]
fn refused_structure() {
    let e = broken(
        r#"<child link="b"/>"#,
        r#"<child link="c"/>"#,
        &["j1", "\"c\""],
    );
    assert_eq!(e.field().as_deref(), Some("joint[j1].child.link"));
    let e = broken(
        r#"<parent link="a"/>"#,
        r#"<parent link="z"/>"#,
        &["j1", "\"z\""],
    );
    assert_eq!(e.field().as_deref(), Some("joint[j1].parent.link"));
    let e = broken(r#"<parent link="a"/>"#, "", &["joint[j1].parent"]);
    assert!(matches!(e, UrdfError::MissingElement { .. }), "{e:?}");
    let e = broken(r#"<link name="a"/>"#, r#"<link name="b"/>"#, &["\"b\""]);
    assert!(matches!(e, UrdfError::DuplicateName { .. }), "{e:?}");
    let e = broken(r#"<link name="a"/>"#, "<link/>", &["link#0.name"]);
    assert!(matches!(e, UrdfError::MissingAttribute { .. }), "{e:?}");
    let e = broken(r#"name="j1""#, "", &["joint#0.name"]);
    assert!(matches!(e, UrdfError::MissingAttribute { .. }), "{e:?}");
    let second =
        r#"</joint><joint name="j2" type="fixed"><parent link="a"/><child link="b"/></joint>"#;
    let e = broken("</joint>", second, &["\"b\"", "\"j1\"", "\"j2\""]);
    assert!(matches!(e, UrdfError::TwoParents { .. }), "{e:?}");
    let dup = r#"</joint><joint name="j1" type="fixed"><parent link="b"/><child link="c"/></joint><link name="c"/>"#;
    let e = broken("</joint>", dup, &["\"j1\""]);
    assert!(matches!(e, UrdfError::DuplicateName { .. }), "{e:?}");
    // Two trees: a and c have no parent.
    let e = broken(
        "</robot>",
        r#"<link name="c"/></robot>"#,
        &["\"a\"", "\"c\""],
    );
    assert!(matches!(e, UrdfError::SeveralRoots { .. }), "{e:?}");
    // A cycle c -> d -> c beside the tree a -> b.
    let cycle = r#"<link name="c"/><link name="d"/>
      <joint name="k1" type="fixed"><parent link="c"/><child link="d"/></joint>
      <joint name="k2" type="fixed"><parent link="d"/><child link="c"/></joint></robot>"#;
    let e = broken("</robot>", cycle, &["\"c\"", "\"d\""]);
    assert_eq!(
        e,
        UrdfError::Cycle {
            links: vec!["c".into(), "d".into()]
        }
    );
    // Everything in a cycle: no root.
    let both = ONE
        .replace(
            r#"<parent link="a"/><child link="b"/>"#,
            r#"<parent link="b"/><child link="a"/>"#,
        )
        .replace(
            "</robot>",
            r#"<joint name="j0" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
        );
    assert_eq!(
        err(&both),
        UrdfError::Cycle {
            links: vec!["a".into(), "b".into()]
        }
    );
}

#[test]
fn refused_joint_types() {
    let e = broken(r#"type="revolute""#, r#"type="hinge""#, &["j1", "hinge"]);
    assert!(matches!(e, UrdfError::UnknownJointType { .. }), "{e:?}");
    assert_eq!(e.field().as_deref(), Some("joint[j1].type"));
    for t in ["floating", "planar"] {
        let e = broken(r#"type="revolute""#, &format!("type=\"{t}\""), &["j1", t]);
        assert!(matches!(e, UrdfError::Unsupported { .. }), "{e:?}");
    }
    let e = broken(r#"type="revolute""#, "", &["joint[j1].type"]);
    assert!(matches!(e, UrdfError::MissingAttribute { .. }), "{e:?}");
    let e = broken(
        "</joint>",
        r#"<mimic joint="j0"/></joint>"#,
        &["j1", "mimic"],
    );
    assert!(matches!(e, UrdfError::Unsupported { .. }), "{e:?}");
    // On a fixed joint a mimic means nothing (the Panda's finger joint has one).
    let fixed = ONE
        .replace(r#"type="revolute""#, r#"type="fixed""#)
        .replace("</joint>", r#"<mimic joint="j0"/></joint>"#);
    assert!(UrdfModel::parse(&fixed).is_ok());
}

#[test]
fn refused_numbers() {
    let e = broken(
        r#"<origin xyz="0 0 1""#,
        r#"<origin xyz="0 1""#,
        &["joint[j1].origin.xyz", "3 numbers"],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 1""#,
        r#"<origin xyz="0 0 1 2""#,
        &["joint[j1].origin.xyz"],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 1" rpy="0 0 0""#,
        r#"<origin xyz="0 0 1" rpy="0 x 0""#,
        &["joint[j1].origin.rpy"],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 1" rpy="0 0 0""#,
        r#"<origin xyz="0 0 1" rpy="0 NaN 0""#,
        &["joint[j1].origin.rpy"],
    );
    assert!(matches!(e, UrdfError::NotFinite { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 1""#,
        r#"<origin xyz="0 0 inf""#,
        &["joint[j1].origin.xyz"],
    );
    assert!(matches!(e, UrdfError::NotFinite { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 1""#,
        r#"<origin xyz="0 0 1e7""#,
        &["joint[j1].origin.xyz"],
    );
    assert!(matches!(e, UrdfError::OutOfRange { .. }), "{e:?}");
    let e = broken(
        r#"upper="1""#,
        r#"upper="one""#,
        &["joint[j1].limit.upper", "a number"],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    let e = broken(r#"upper="1""#, r#"upper="-2""#, &["j1", "-1", "-2"]);
    assert!(matches!(e, UrdfError::LimitsInverted { .. }), "{e:?}");
    assert_eq!(e.field().as_deref(), Some("joint[j1].limit"));
    let e = broken(
        r#"<limit lower="-1" upper="1" velocity="1" effort="1"/>"#,
        "",
        &["joint[j1].limit"],
    );
    assert!(matches!(e, UrdfError::MissingElement { .. }), "{e:?}");
    let e = broken(
        r#"<axis xyz="0 0 1"/>"#,
        r#"<axis xyz="0 0 0"/>"#,
        &["joint[j1].axis"],
    );
    assert_eq!(e, UrdfError::ZeroAxis { joint: "j1".into() });
    // A fixed joint's axis is not read (the Panda's joint8 has xyz="0 0 0").
    let fixed = ONE
        .replace(r#"type="revolute""#, r#"type="fixed""#)
        .replace(r#"xyz="0 0 1"/>"#, r#"xyz="0 0 0"/>"#);
    assert!(UrdfModel::parse(&fixed).is_ok());
    // An axis is normalised.
    let long = ONE.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 5"/>"#);
    assert_eq!(robot(&long).joints()[0].axis, Vector3::z());
}

#[test]
fn refused_geometry() {
    let field = "link[b].collision[0].geometry";
    let e = broken(
        r#"radius="0.05""#,
        r#"radius="0""#,
        &[&format!("{field}.sphere.radius")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"radius="0.05""#,
        r#"radius="-1""#,
        &[&format!("{field}.sphere.radius")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        "<sphere/>",
        &[&format!("{field}.sphere.radius")],
    );
    assert!(matches!(e, UrdfError::MissingAttribute { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<box size="0.1 0 0.1"/>"#,
        &[&format!("{field}.box.size")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<box size="0.1 0.1"/>"#,
        &[&format!("{field}.box.size")],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<cylinder radius="0" length="1"/>"#,
        &[&format!("{field}.cylinder.radius")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<cylinder radius="1" length="-1"/>"#,
        &[&format!("{field}.cylinder.length")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<capsule radius="1" length="1"/>"#,
        &[field, "capsule"],
    );
    assert!(matches!(e, UrdfError::UnknownGeometry { .. }), "{e:?}");
    let e = broken(r#"<sphere radius="0.05"/>"#, "", &[field]);
    assert!(matches!(e, UrdfError::MissingElement { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<mesh/>"#,
        &[&format!("{field}.mesh.filename")],
    );
    assert!(matches!(e, UrdfError::MissingAttribute { .. }), "{e:?}");
    let e = broken(
        r#"<sphere radius="0.05"/>"#,
        r#"<mesh filename="m.stl" scale="1 0 1"/>"#,
        &[&format!("{field}.mesh.scale")],
    );
    assert!(matches!(e, UrdfError::NotPositive { .. }), "{e:?}");
    let e = broken(
        r#"<origin xyz="0 0 0.1""#,
        r#"<origin xyz="0 0 x""#,
        &["link[b].collision[0].origin.xyz"],
    );
    assert!(matches!(e, UrdfError::Malformed { .. }), "{e:?}");
    // Every shape, with its collision origin.
    let shapes = ONE.replace(
        r#"<collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>"#,
        r#"<collision><geometry><box size="1 2 3"/></geometry></collision>
           <collision><origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.1" length="0.5"/></geometry></collision>
           <collision><geometry><mesh filename="package://m/link.stl" scale="0.001 0.001 0.001"/></geometry></collision>
           <visual><geometry><capsule radius="1" length="1"/></geometry></visual>"#,
    );
    let r = robot(&shapes);
    let g: Vec<&Geometry> = r
        .geometries()
        .iter()
        .map(|g| &g.collision.geometry)
        .collect();
    assert_eq!(
        g[0],
        &Geometry::Box {
            size: [1.0, 2.0, 3.0]
        }
    );
    assert_eq!(
        g[1],
        &Geometry::Cylinder {
            radius: 0.1,
            length: 0.5
        }
    );
    assert_eq!(
        g[2],
        &Geometry::Mesh {
            filename: "package://m/link.stl".into(),
            scale: [0.001; 3]
        }
    );
    // The cylinder's z axis is turned onto the link's x axis.
    let z = r.geometries()[1].collision.origin.rotation * Vector3::z();
    assert!((z - Vector3::x()).norm() < 1e-15);
}

#[test]
fn chain_without_movable_joint_and_too_many_joints() {
    let fixed = ONE.replace(r#"type="revolute""#, r#"type="fixed""#);
    let e = UrdfModel::parse(&fixed)
        .unwrap()
        .select(None, None)
        .unwrap_err();
    assert!(matches!(e, UrdfError::NoMovableJoint { .. }), "{e:?}");
    assert!(e.to_string().contains("\"a\""), "{e}");
    // A 13-joint chain: more than MAX_DOF.
    let mut s = String::from(r#"<robot name="long"><link name="l0"/>"#);
    for i in 1..=13 {
        s += &format!(
            r#"<link name="l{i}"/><joint name="j{i}" type="continuous"><parent link="l{}"/><child link="l{i}"/></joint>"#,
            i - 1
        );
    }
    s += "</robot>";
    let e = UrdfModel::parse(&s)
        .unwrap()
        .select(None, None)
        .unwrap_err();
    assert_eq!(e, UrdfError::TooManyJoints { count: 13, max: 12 });
}

#[test]
fn limits_are_enforced() {
    let small = |f: fn(&mut UrdfLimits)| {
        let mut l = UrdfLimits::default();
        f(&mut l);
        UrdfModel::parse_with(PANDA, &l).unwrap_err()
    };
    assert_eq!(
        small(|l| l.max_bytes = 1000),
        UrdfError::TooLarge {
            what: "bytes",
            max: 1000
        }
    );
    assert_eq!(
        small(|l| l.max_links = 10),
        UrdfError::TooLarge {
            what: "links",
            max: 10
        }
    );
    assert_eq!(
        small(|l| l.max_joints = 10),
        UrdfError::TooLarge {
            what: "joints",
            max: 10
        }
    );
    assert_eq!(
        small(|l| l.max_geometries = 58),
        UrdfError::TooLarge {
            what: "collision geometries",
            max: 58
        }
    );
    let l = UrdfLimits {
        max_links: 13,
        max_joints: 12,
        max_geometries: 59,
        ..UrdfLimits::default()
    };
    assert!(UrdfModel::parse_with(PANDA, &l).is_ok());
}

#[test]
fn billion_laughs_is_refused_quickly() {
    let mut doc =
        String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n<!ENTITY lol \"lol\">\n");
    for i in 1..10 {
        let prev = if i == 1 {
            "lol".to_string()
        } else {
            format!("lol{}", i - 1)
        };
        doc += &format!("<!ENTITY lol{i} \"{}\">\n", format!("&{prev};").repeat(10));
    }
    doc += "]>\n<robot name=\"&lol9;\"><link name=\"&lol9;\"/></robot>";
    let start = std::time::Instant::now();
    let e = err(&doc);
    assert_eq!(e, UrdfError::Dtd);
    assert!(e.to_string().contains("DTD"), "{e}");
    assert!(
        start.elapsed() < std::time::Duration::from_millis(100),
        "{:?}",
        start.elapsed()
    );
    // An entity reference without a DTD is simply unknown.
    assert!(matches!(
        err("<robot name=\"&lol;\"/>"),
        UrdfError::Xml { .. }
    ));
}

/// Truncates at a char boundary at or below `at`.
fn truncated(s: &str, at: usize) -> &str {
    let mut i = at.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    &s[..i]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Truncated, spliced and byte-mutated Panda documents, and random bytes: parsing
    /// (and selecting, and FK at zero where it parses) returns, never panics.
    #[test]
    fn parsing_never_panics(
        cut in 0usize..30_000,
        from in 0usize..30_000,
        len in 0usize..200,
        edits in proptest::collection::vec((0usize..30_000, any::<u8>()), 0..8),
        noise in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut inputs = vec![truncated(PANDA, cut).to_string()];
        let a = truncated(PANDA, from);
        let b = &PANDA[truncated(PANDA, from + len).len()..];
        inputs.push(format!("{a}{b}"));
        let mut bytes = PANDA.as_bytes().to_vec();
        for &(at, v) in &edits {
            let i = at % bytes.len();
            bytes[i] = v;
        }
        inputs.push(String::from_utf8_lossy(&bytes).into_owned());
        inputs.push(String::from_utf8_lossy(&noise).into_owned());
        inputs.push(format!("<robot name=\"r\">{}</robot>", String::from_utf8_lossy(&noise)));
        for text in &inputs {
            if let Ok(model) = UrdfModel::parse(text) {
                let _ = parse_srdf(PANDA_SRDF, &model);
                if let Ok(r) = model.select(None, None) {
                    let q: Vec<Real> = r.joints().iter().map(|j| j.lower.max(0.0).min(j.upper)).collect();
                    prop_assert!(r.link_poses(&q).is_ok());
                }
            }
        }
    }
}

/// Deeply nested elements within the byte limit: refused or parsed, without exhausting
/// the stack (roxmltree's tree is an arena; the model walks it iteratively).
#[test]
fn deep_nesting_does_not_overflow_the_stack() {
    let depth = 400_000;
    let doc = format!(
        "<robot name=\"r\"><link name=\"a\">{}{}</link></robot>",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    assert!(doc.len() < UrdfLimits::default().max_bytes);
    let r = UrdfModel::parse(&doc);
    assert!(matches!(&r, Ok(m) if m.links().len() == 1), "{r:?}");
}
