//! URDF robots through the service: the Panda and UR5 presets and inline URDF documents
//! (SRDF, meshes), every returned path re-checked by the test kit's independent URDF
//! oracle (its own FK, sphere distances and self-collision pairs); bad documents are typed
//! 422s naming the element.

use armplan_testkit::oracle::Oracle;
use armplan_testkit::urdf::{PANDA_SRDF, PANDA_URDF};
use serde_json::{Value, json};

use crate::common::*;

/// The Panda at a table with a box and a post on it, in metres.
fn panda_table(samples: usize) -> Value {
    json!({
        "robot": "panda",
        "obstacles": [
            {"type": "box", "center": [0.6, 0.0, -0.02], "size": [0.8, 1.2, 0.04]},
            {"type": "box", "center": [0.55, 0.25, 0.15], "size": [0.1, 0.1, 0.3],
             "rotation": [0.9238795325112867, 0.0, 0.0, 0.3826834323650898]},
            {"type": "cylinder", "center": [0.45, -0.3, 0.2], "radius": 0.03, "height": 0.4}
        ],
        "roadmap": {"samples": samples, "seed": 3, "margin": 0.005}
    })
}

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn panda_plans_are_certified_against_its_own_links() {
    let (app, _state) = service(config(None));
    let scene = panda_table(300);
    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert!(
        created.status == 202 || created.status == 200,
        "{:?}",
        created.body
    );
    let robot = &created.body["robot"];
    assert_eq!(robot["joint_names"][0], "panda_joint1");
    assert_eq!(robot["joint_names"].as_array().unwrap().len(), 7);
    assert_eq!(robot["tip_link"], "panda_link7");
    assert_eq!(robot["collision_shapes"], 59);
    assert!(robot["self_collision_pairs"].as_u64().unwrap() > 10);
    let id = created.body["scene_id"].as_str().unwrap().to_owned();

    let oracle = Oracle::new(&scene).expect("the oracle reads the panda scene");
    assert!(oracle.config_valid(&READY));
    let mut rng = armplan_testkit::rng::Rng(17);
    let (mut found, mut asked) = (0, 0);
    while asked < 6 {
        let goal = armplan_testkit::fixtures::free_config(&oracle, &mut rng, 0.02);
        asked += 1;
        let body = json!({"scene_id": id, "start": {"joints": READY}, "goal": {"joints": goal}});
        let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(r.status, 200, "{:?}", r.body);
        if r.body["status"] != "found" {
            continue;
        }
        found += 1;
        if let Err(e) = oracle.verify_query(
            &r.body["path"],
            &json!({"joints": READY}),
            &json!({"joints": goal}),
            1e-9,
        ) {
            panic!("the URDF oracle rejects the path: {e}\n{}", r.body["path"]);
        }
    }
    assert!(found >= 3, "only {found} of {asked} found");

    // A self-colliding goal is refused as a goal in collision, not planned to.
    let folded = [0.0, 1.2, 0.0, -3.0, 0.0, 0.31, 0.785];
    assert!(!oracle.config_valid(&folded));
    let body = json!({"scene_id": id, "start": {"joints": READY}, "goal": {"joints": folded}});
    let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_ne!(r.body["status"], "found", "{:?}", r.body);

    let status = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status.body["robot"]["joint_names"][6], "panda_joint7");
    assert_eq!(status.body["scene"]["robot"], "panda");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_inline_urdf_is_the_same_robot_as_the_preset() {
    let (app, _state) = service(config(None));
    let inline = json!({"urdf": PANDA_URDF, "srdf": PANDA_SRDF});
    let fk_preset = call(
        &app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "panda", "joints": READY})),
    )
    .await;
    assert_eq!(fk_preset.status, 200, "{:?}", fk_preset.body);
    let fk_inline = call(
        &app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": inline, "joints": READY})),
    )
    .await;
    assert_eq!(fk_inline.status, 200, "{:?}", fk_inline.body);
    assert_eq!(fk_preset.body["position"], fk_inline.body["position"]);
    let oracle = Oracle::new(&json!({"robot": "panda"})).unwrap();
    let p = oracle.arm.end_effector(&READY);
    let got: Vec<f64> = fk_inline.body["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for k in 0..3 {
        assert!((got[k] - p[k]).abs() < 1e-9, "{got:?} vs {p:?}");
    }
    // Without the SRDF the robot is still planned for: pairs always in collision over
    // the seeded sample are reported and left unchecked.
    let scene = json!({"robot": {"urdf": PANDA_URDF}, "roadmap": {"samples": 100}});
    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert!(created.status.is_success(), "{:?}", created.body);
    let with_srdf = call(
        &app,
        "POST",
        "/v1/scenes",
        Some(&json!({"robot": inline, "roadmap": {"samples": 100}})),
    )
    .await;
    assert_ne!(created.body["scene_id"], with_srdf.body["scene_id"]);
    assert!(
        created.body["robot"]["self_collision_pairs"].as_u64()
            > with_srdf.body["robot"]["self_collision_pairs"].as_u64()
    );
}

#[tokio::test]
async fn bad_urdf_documents_are_typed_errors_naming_the_element() {
    let (app, _state) = service(config(None));
    let bad = |urdf: &str| json!({"robot": {"urdf": urdf}});
    let joint = |body: &str| {
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"><collision><geometry>{body}</geometry></collision></link>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#
        )
    };
    let cases: Vec<(Value, &str)> = vec![
        (bad("not xml <"), "robot.urdf"),
        (
            bad(r#"<robot name="r"><link name="a"/></robot>"#),
            "robot.urdf",
        ),
        (
            bad(r#"<robot name="r"><link name="a"/><link name="b"/>
                <joint name="j" type="revolute"><parent link="a"/><child link="c"/><limit/></joint></robot>"#),
            "robot.urdf",
        ),
        (bad(&joint(r#"<box size="0 1 1"/>"#)), "robot.urdf"),
        (
            bad(&joint(r#"<mesh filename="package://x/hand.stl"/>"#)),
            "robot.meshes[\"package://x/hand.stl\"]",
        ),
        (
            json!({"robot": {"urdf": joint(r#"<mesh filename="m.stl"/>"#), "meshes": {"m.stl": "!!!"}}}),
            "robot.meshes[\"m.stl\"]",
        ),
        (
            bad(r#"<!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="r"><link name="a"/></robot>"#),
            "robot.urdf",
        ),
        (
            json!({"robot": {"urdf": PANDA_URDF, "tip_link": "nowhere"}}),
            "robot.tip_link",
        ),
    ];
    for (scene, field) in cases {
        let r = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
        assert_eq!(r.status, 422, "{scene}: {:?}", r.body);
        assert_eq!(r.code(), "invalid_robot", "{:?}", r.body);
        assert!(
            r.field().starts_with(field),
            "field {:?} for {field:?}: {:?}",
            r.field(),
            r.body
        );
    }
    // A DH member on a URDF robot is refused by the reader.
    let mixed = json!({"robot": {"urdf": PANDA_URDF, "convention": "standard"}});
    let r = call(&app, "POST", "/v1/scenes", Some(&mixed)).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
}

/// The wire pose of the Panda's tip at `q`, as `/v1/fk` reports it.
async fn tip_pose(app: &axum::Router, q: &[f64]) -> Value {
    let fk = call(
        app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "panda", "joints": q})),
    )
    .await;
    assert_eq!(fk.status, 200, "{:?}", fk.body);
    let tip = fk.body["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"] == "panda_link7")
        .expect("the tip link is reported")
        .clone();
    json!({"position": tip["origin"], "orientation": tip["rotation"]})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn panda_pose_goals_end_at_the_pose_and_are_certified() {
    let (app, _state) = service(config(None));
    let scene = panda_table(300);
    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert!(created.status.is_success(), "{:?}", created.body);
    let id = created.body["scene_id"].as_str().unwrap().to_owned();
    let oracle = Oracle::new(&scene).unwrap();
    let mut rng = armplan_testkit::rng::Rng(29);
    let mut found = 0;
    for i in 0..5 {
        let q = armplan_testkit::fixtures::free_config(&oracle, &mut rng, 0.02);
        let mut goal = json!({"pose": tip_pose(&app, &q).await});
        if i % 2 == 1 {
            goal["tolerance"] = json!({"position": 0.002, "angle": 0.02});
        }
        let body = json!({"scene_id": id, "start": {"joints": READY}, "goal": goal});
        let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(r.status, 200, "{:?}", r.body);
        if r.body["status"] != "found" {
            continue;
        }
        found += 1;
        if let Err(e) = oracle.verify_query(&r.body["path"], &json!({"joints": READY}), &goal, 1e-9)
        {
            panic!("pose goal {i}: {e}\n{}", r.body["path"]);
        }
    }
    assert!(found >= 3, "only {found} of 5 pose goals found");

    // Pose IK on /v1/ik: every solution reaches the pose (by the oracle's own FK).
    let pose = tip_pose(&app, &READY).await;
    let ik =
        json!({"robot": "panda", "position": pose["position"], "orientation": pose["orientation"]});
    let r = call(&app, "POST", "/v1/ik", Some(&ik)).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    let solutions = r.body["solutions"].as_array().unwrap();
    assert!(solutions.len() >= 2, "{:?}", r.body);
    for s in solutions {
        let q: Vec<f64> = serde_json::from_value(s["joints"].clone()).unwrap();
        oracle.verify_pose(&q, &pose, &Value::Null, 1e-9).unwrap();
    }

    // Far out of reach: unreachable, naming the pose; malformed poses name the member.
    let far = json!({"position": [3.0, 0.0, 0.5], "orientation": [1.0, 0.0, 0.0, 0.0]});
    let cases = [
        (json!({"pose": far}), 422, "unreachable", "goal.pose"),
        (
            json!({"pose": {"position": [0.5, 0.0, 0.5], "orientation": [0.0, 0.0, 0.0, 0.0]}}),
            422,
            "invalid_position",
            "goal.pose.orientation",
        ),
        (
            json!({"pose": pose, "tolerance": {"angle": 4.0}}),
            422,
            "invalid_params",
            "goal.tolerance.angle",
        ),
        (
            json!({"position": [0.5, 0.0, 0.5], "tolerance": {"angle": 0.1}}),
            422,
            "invalid_request",
            "goal",
        ),
    ];
    for (goal, status, code, field) in cases {
        let body = json!({"scene_id": id, "start": {"joints": READY}, "goal": goal});
        let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(r.status, status, "{goal}: {:?}", r.body);
        assert_eq!(r.code(), code, "{goal}: {:?}", r.body);
        assert!(r.field().starts_with(field), "{goal}: {:?}", r.body);
    }
}

/// A Cartesian goal (position, and the full pose) of a configuration a short free motion
/// away from the start is found, and the path certified, on the UR5: the coverage issue's
/// "a position goal must not answer no_path when the start reaches it", for near goals.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cartesian_goals_near_the_start_are_found_and_certified() {
    let (app, _state) = service(config(None));
    let scene = json!({
        "robot": "ur5",
        "obstacles": [{"type": "box", "center": [0.6, 0.0, 0.5], "size": [0.2, 0.2, 0.2]}],
        "roadmap": {"samples": 200, "seed": 5}
    });
    let created = call(&app, "POST", "/v1/scenes", Some(&scene)).await;
    assert!(created.status.is_success(), "{:?}", created.body);
    let id = created.body["scene_id"].as_str().unwrap().to_owned();
    let oracle = Oracle::new(&scene).unwrap();
    let mut rng = armplan_testkit::rng::Rng(41);
    let (mut tried, mut drawn) = (0, 0);
    while tried < 4 {
        drawn += 1;
        assert!(
            drawn < 200,
            "only {tried} usable start/goal pairs in {drawn} draws"
        );
        let start = armplan_testkit::fixtures::free_config(&oracle, &mut rng, 0.0);
        let goal_q: Vec<f64> = start
            .iter()
            .enumerate()
            .map(|(j, v)| v + if j % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        if !oracle.config_valid(&goal_q)
            || oracle
                .verify_joints(&[start.clone(), goal_q.clone()])
                .is_err()
        {
            continue;
        }
        tried += 1;
        let fk = call(
            &app,
            "POST",
            "/v1/fk",
            Some(&json!({"robot": "ur5", "joints": goal_q})),
        )
        .await;
        let tip_link = &created.body["robot"]["tip_link"];
        let tip = fk.body["links"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| &l["name"] == tip_link)
            .unwrap();
        let goals = [
            json!({"position": fk.body["position"]}),
            json!({"pose": {"position": tip["origin"], "orientation": tip["rotation"]}}),
        ];
        for goal in goals {
            let body = json!({"scene_id": id, "start": {"joints": start}, "goal": goal});
            let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
            assert_eq!(r.status, 200, "{:?}", r.body);
            assert_eq!(
                r.body["status"], "found",
                "{goal} from {start:?}: {:?}",
                r.body
            );
            oracle
                .verify_query(&r.body["path"], &json!({"joints": start}), &goal, 1e-6)
                .unwrap();
        }
    }
}
