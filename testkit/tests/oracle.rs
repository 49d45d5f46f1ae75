//! The oracle must be able to fail: it rejects known-colliding paths (at a waypoint, and
//! only between waypoints), paths that leave the joint limits, wrong reported positions
//! and paths that miss their query; and its kinematics match hand-computed poses.

use armplan_testkit::fixtures::{self, PAPER_GOAL, PAPER_START};
use armplan_testkit::oracle::{Arm, Oracle, Robot};
use serde_json::{Value, json};

/// A wire path through `qs` with positions from the oracle's own FK (so that only the
/// property under test is wrong).
fn path(arm: &Robot, qs: &[Vec<f64>]) -> Value {
    let waypoints: Vec<Value> = qs
        .iter()
        .map(|q| json!({"joints": q, "position": arm.end_effector(q)}))
        .collect();
    json!({"waypoints": waypoints})
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9)
}

/// `pi-5dof` at zero, by hand: up the column to (0, 0, 10.3), out along x by 10.3 and
/// 12.7 to (23, 0, 10.3), then up by 11.5.
#[test]
fn pi_5dof_kinematics_match_the_hand_computed_pose() {
    let arm = Arm::pi_5dof();
    let o = arm.origins(&[0.0; 5]);
    assert!(close(o[1], [0.0, 0.0, 10.3]), "{o:?}");
    assert!(close(o[3], [10.3, 0.0, 10.3]), "{o:?}");
    assert!(close(o[4], [23.0, 0.0, 10.3]), "{o:?}");
    assert!(close(o[5], [23.0, 0.0, 21.8]), "{o:?}");
    // The paper's start reaches about (5, 10, 20) (the paper's Figure 6).
    let p = arm.end_effector(&PAPER_START);
    assert!((p[0] - 5.0).abs() < 0.05 && (p[1] - 10.0).abs() < 0.05 && (p[2] - 20.0).abs() < 0.05);
}

/// The UR5 at zero is stretched along -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
#[test]
fn ur5_kinematics_match_the_hand_computed_pose() {
    let arm = Arm::from_wire(&fixtures::ur5_robot(std::f64::consts::PI, 0.04)).unwrap();
    let p = arm.end_effector(&[0.0; 6]);
    let want = [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465];
    assert!(close(p, want), "{p:?} vs {want:?}");
}

#[test]
fn a_free_path_passes() {
    let scene = fixtures::paper(100);
    let oracle = Oracle::new(&scene).unwrap();
    let qs = vec![PAPER_START.to_vec(), PAPER_START.to_vec()];
    let v = oracle.verify(&path(&oracle.arm, &qs)).unwrap();
    assert!(v.min_clearance > 0.0, "{v:?}");
}

/// A sphere on link 3 of the zero pose; the base swings from -0.6 to 0.6 rad: both
/// waypoints are clear, the middle of the motion is not.
#[test]
fn a_path_colliding_between_its_waypoints_is_rejected() {
    let scene = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "sphere", "center": [16.0, 0.0, 10.3], "radius": 2.0}]});
    let oracle = Oracle::new(&scene).unwrap();
    let a = vec![-0.6, 0.0, 0.0, 0.0, 0.0];
    let b = vec![0.6, 0.0, 0.0, 0.0, 0.0];
    assert!(oracle.config_valid(&a) && oracle.config_valid(&b));
    assert!(!oracle.config_valid(&[0.0; 5]));
    let err = oracle.verify(&path(&oracle.arm, &[a, b])).unwrap_err();
    assert!(err.contains("collision"), "{err}");
}

/// Every obstacle type rejects the zero pose when placed on link 3 (and the margin
/// counts).
#[test]
fn every_obstacle_type_collides_when_it_touches_a_link() {
    let on_link = [
        json!({"type": "box", "center": [16.0, 0.0, 12.0], "size": [1, 1, 1.6],
               "rotation": [0.9238795325112867, 0.0, 0.0, 0.3826834323650898]}),
        json!({"type": "sphere", "center": [16.0, 0.0, 12.0], "radius": 0.75}),
        json!({"type": "cylinder", "center": [16.0, 0.0, 13.0], "radius": 0.5, "height": 5.6}),
        json!({"type": "capsule", "a": [16.0, -3.0, 11.8], "b": [16.0, 3.0, 11.8], "radius": 0.6}),
        json!({"type": "halfspace", "normal": [-1, 0, 0], "offset": -22.5}),
        json!({"type": "convex", "points": [[15, -1, 11.2], [17, -1, 11.2], [16, 1, 11.2], [16, 0, 13]]}),
        json!({"type": "mesh", "vertices": [[15, -1, 11.2], [17, -1, 11.2], [16, 1, 11.2]],
               "triangles": [[0, 1, 2]]}),
    ];
    for o in on_link {
        let scene = json!({"robot": "pi-5dof", "obstacles": [o]});
        let oracle = Oracle::new(&scene).unwrap();
        assert!(!oracle.config_valid(&[0.0; 5]), "{o}");
        // Moved 3 units away, it is clear ...
        let mut far = o.clone();
        match o["type"].as_str().unwrap() {
            "halfspace" => far["offset"] = json!(-25.5),
            "capsule" => {
                far["a"][2] = json!(14.8);
                far["b"][2] = json!(14.8);
            }
            "convex" => {
                for p in far["points"].as_array_mut().unwrap() {
                    p[2] = json!(p[2].as_f64().unwrap() + 3.0);
                }
            }
            "mesh" => {
                for p in far["vertices"].as_array_mut().unwrap() {
                    p[2] = json!(p[2].as_f64().unwrap() + 3.0);
                }
            }
            _ => far["center"][2] = json!(far["center"][2].as_f64().unwrap() + 3.0),
        }
        let clear = Oracle::new(&json!({"robot": "pi-5dof", "obstacles": [far]})).unwrap();
        assert!(clear.config_valid(&[0.0; 5]), "{far}");
        // ... unless the margin covers the gap.
        let wide = Oracle::new(&json!({"robot": "pi-5dof", "obstacles": [far],
            "roadmap": {"margin": 3.0}}))
        .unwrap();
        assert!(!wide.config_valid(&[0.0; 5]), "{far} with a margin");
    }
}

#[test]
fn a_path_out_of_the_joint_limits_is_rejected() {
    let scene = json!({"robot": "pi-5dof"});
    let oracle = Oracle::new(&scene).unwrap();
    // Joint 2's range is [0, pi].
    let bad = vec![0.0, -0.1, 0.0, 0.0, 0.0];
    let err = oracle
        .verify(&path(&oracle.arm, &[vec![0.0, 0.5, 0.0, 0.0, 0.0], bad]))
        .unwrap_err();
    assert!(err.contains("out of limits"), "{err}");
    // Too few joints, and a non-number.
    let err = oracle
        .verify(
            &json!({"waypoints": [{"joints": [0, 1], "position": [0, 0, 0]},
                                      {"joints": [0, 1], "position": [0, 0, 0]}]}),
        )
        .unwrap_err();
    assert!(err.contains("out of limits"), "{err}");
}

#[test]
fn a_wrong_position_a_short_path_and_a_missed_query_are_rejected() {
    let scene = fixtures::paper(100);
    let oracle = Oracle::new(&scene).unwrap();
    let mut p = path(&oracle.arm, &[PAPER_START.to_vec(), PAPER_GOAL.to_vec()]);
    oracle
        .verify_query(&p, &fixtures::paper_start(), &fixtures::paper_goal(), 1e-6)
        .unwrap_err(); // the paper's straight motion crosses the box
    let free = path(&oracle.arm, &[PAPER_START.to_vec(), PAPER_START.to_vec()]);
    let err = oracle
        .verify_query(
            &free,
            &fixtures::paper_start(),
            &fixtures::paper_goal(),
            1e-6,
        )
        .unwrap_err();
    assert!(err.contains("ends at"), "{err}");
    let goal = json!({"position": oracle.arm.end_effector(&PAPER_START)});
    oracle
        .verify_query(&free, &fixtures::paper_start(), &goal, 1e-6)
        .unwrap();
    p["waypoints"][1]["position"] = json!([0.0, 0.0, 0.0]);
    let err = oracle.verify(&p).unwrap_err();
    assert!(err.contains("not the FK"), "{err}");
    let one = json!({"waypoints": [p["waypoints"][0]]});
    assert!(oracle.verify(&one).is_err());
    assert!(Oracle::new(&json!({"robot": "no-such-arm"})).is_err());
}
