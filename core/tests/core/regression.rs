//! Regression tests of the core: one named test per bug found in it, each failing on the
//! code before its fix (the service's are in `tests/service/regression.rs`).

use crate::planner::{prepared, random_valid, waypoints};
use crate::roadmap::{build, bytes, paper, reseal};
use armplan_core::math::Real;
use armplan_core::planner::{Endpoint, Method, PlanOptions, PlanStatus};
use armplan_core::roadmap::storage;
use armplan_core::scene::{PAPER_GOAL, PAPER_START};
use armplan_core::termination::Termination;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Issue 13.7: a roadmap stored under another collision model is not trusted (its edges
/// were certified by another checker), even with sound checksums.
#[test]
fn a_roadmap_of_another_collision_model_is_rejected() {
    let scene = paper(6, 60);
    let mut b = bytes(&scene, &build(&scene));
    let other = armplan_core::collision::MODEL_VERSION + 1;
    b[64..68].copy_from_slice(&other.to_le_bytes());
    reseal(&mut b);
    assert!(matches!(
        storage::read(&mut b.as_slice(), Some(&scene.hash().0)),
        Err(storage::StorageError::CollisionModel { found }) if found == other
    ));
}

/// Issue 13.6: the writer stores `u16` next hops for up to 65,535 nodes
/// (`NextHop::entry_bytes`); the reader expected them only below 65,535, so a
/// 65,535-node roadmap was written and then refused as corrupt. A header declaring
/// 65,535 nodes with 2-byte hops now passes the width check and stops only at the missing
/// payload.
#[test]
fn the_reader_expects_the_next_hop_width_the_writer_picks() {
    use armplan_core::all_pairs::NextHop;
    use xxhash_rust::xxh3::xxh3_64;
    let nodes = NextHop::U16_MAX_NODES;
    assert_eq!(NextHop::entry_bytes(nodes), 2);
    assert_eq!(NextHop::entry_bytes(nodes + 1), 4);
    let scene = paper(6, 60);
    let mut b = bytes(&scene, &build(&scene));
    b.truncate(96);
    let (dof, points, edges) = (5usize, 1usize, 0usize);
    for (o, v) in [(44, dof), (48, points), (52, nodes), (56, edges), (60, 2)] {
        b[o..o + 4].copy_from_slice(&(v as u32).to_le_bytes());
    }
    let pad8 = |l: usize| (8 - l % 8) % 8;
    let n2 = nodes * nodes;
    let len = 23 * 8
        + points * 24
        + nodes * 4
        + nodes * dof * 8
        + edges * 12
        + nodes
        + pad8(nodes)
        + n2 * 4
        + n2 * 2
        + pad8(n2 * 2);
    b[72..80].copy_from_slice(&(len as u64).to_le_bytes());
    let header = xxh3_64(&b[..88]);
    b[88..96].copy_from_slice(&header.to_le_bytes());
    let Err(got) = storage::read(&mut b.as_slice(), None) else {
        panic!("a header without its payload was accepted");
    };
    assert!(matches!(got, storage::StorageError::Truncated), "{got}");
}

/// Issue 13.12: `start == goal` answers zero motion (it returned a 2.32 rad detour
/// through a roadmap node with `optimize: false`), with and without optimisation.
#[test]
fn the_same_start_and_goal_answer_zero_motion() {
    let prep = prepared(2);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut queries = vec![PAPER_START.to_vec(), PAPER_GOAL.to_vec()];
    queries.extend((0..8).map(|_| random_valid(prep, &mut rng)));
    for q in queries {
        for optimize in [false, true] {
            let options = PlanOptions {
                optimize,
                ..Default::default()
            };
            let e = Endpoint::Joints(q.clone());
            let out = prep.plan(&e, &e, &options, &Termination::never());
            let path = out.path().expect("found");
            assert!(path.len() <= 2, "{} waypoints", path.len());
            assert!(waypoints(path).iter().all(|w| *w == q));
            assert_eq!(path.joint_length, 0.0, "optimize {optimize}");
            assert_eq!(path.cartesian_length, 0.0);
            assert_eq!(out.method(), Some(Method::Direct));
        }
    }
}

/// Issue 13.12: a goal position equal to the start's own end point answers zero motion
/// (it returned 1.34 rad of motion), also under the start's own approach angle and
/// branch, and for a position start and goal that are the same point.
#[test]
fn a_goal_at_the_start_end_point_answers_zero_motion() {
    use armplan_core::robot::ik::PiArm;
    let prep = prepared(2);
    let robot = prep.checker().robot();
    let ik = PiArm::from_robot(robot).unwrap();
    let q = PAPER_START.to_vec();
    let p: [Real; 3] = robot.end_effector(&q).into();
    let (phi, branch) = ik.classify(&q);
    let start = Endpoint::Joints(q.clone());
    let goals = [
        Endpoint::position(p),
        Endpoint::Position {
            point: p,
            phi: Some(phi),
            elbow: Some(branch.elbow),
            shoulder: Some(branch.shoulder),
        },
    ];
    for optimize in [false, true] {
        let options = PlanOptions {
            optimize,
            ..Default::default()
        };
        for goal in &goals {
            for (s, g) in [(&start, goal), (goal, &start)] {
                let out = prep.plan(s, g, &options, &Termination::never());
                let path = out.path().expect("found");
                assert!(path.len() <= 2);
                assert!(waypoints(path).iter().all(|w| *w == q), "{goal:?}");
                assert_eq!(path.joint_length, 0.0);
            }
        }
        let e = Endpoint::position(p);
        let out = prep.plan(&e, &e, &options, &Termination::never());
        let path = out.path().expect("found");
        assert!(path.len() <= 2);
        assert_eq!(path.joint_length, 0.0);
    }
}

/// Issue 13.11: a `no_path` names the last planner tried. With no roadmap candidates
/// (`neighbours: 0`) and the local planner off, only the direct motion was tried (the
/// service answered `method: local`, inferred from the time spent in that stage).
#[test]
fn no_path_names_the_last_planner_tried() {
    let prep = prepared(2);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (a, b) = loop {
        let (a, b) = (random_valid(prep, &mut rng), random_valid(prep, &mut rng));
        if !prep.checker().check_motion(&a, &b) {
            break (a, b);
        }
    };
    let (s, g) = (Endpoint::Joints(a), Endpoint::Joints(b));
    let off = PlanOptions {
        neighbours: 0,
        local_planner: false,
        ..Default::default()
    };
    let out = prep.plan(&s, &g, &off, &Termination::never());
    assert_eq!(
        out.status,
        PlanStatus::NoPath {
            tried: Method::Direct
        }
    );
    // A local planner with no iterations to run tried nothing either.
    let none = PlanOptions {
        local_iterations: 0,
        local_planner: true,
        ..off
    };
    let out = prep.plan(&s, &g, &none, &Termination::never());
    assert_eq!(out.method(), Some(Method::Direct));
}
