//! The wire contract: every example body deserializes into its type and serializes back to
//! the same JSON, request types reject typos, and the untagged shapes report useful errors.

use std::path::{Path, PathBuf};

use armplan_api::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

fn read(name: &str) -> Value {
    let path = examples_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name} is not JSON: {e}"))
}

/// JSON equality where numbers compare by value (`10` equals `10.0`: a `f64` field
/// re-serializes an integer literal with a fraction).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_u64(), y.as_u64()) {
            (Some(x), Some(y)) => x == y,
            _ => x.as_f64() == y.as_f64(),
        },
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

/// Deserializes `name` as `T`, serializes it back and checks nothing was lost or added.
fn round_trip<T: DeserializeOwned + Serialize + PartialEq + std::fmt::Debug>(name: &str) -> T {
    let original = read(name);
    // Parse the text, as the service does, not the `Value`.
    let text = std::fs::read_to_string(examples_dir().join(name)).unwrap();
    let parsed: T =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name} does not deserialize: {e}"));
    let back = serde_json::to_value(&parsed).unwrap();
    assert!(
        same(&original, &back),
        "{name} changed in the round trip:\n{original:#}\n---\n{back:#}"
    );
    let again: T = serde_json::from_value(back).unwrap();
    assert_eq!(
        parsed, again,
        "{name}: the re-serialized body parses differently"
    );
    parsed
}

/// [`round_trip`] for the `EXAMPLES` table.
fn check<T: DeserializeOwned + Serialize + PartialEq + std::fmt::Debug>(name: &str) {
    round_trip::<T>(name);
}

/// Every example file and the type it is a body of.
/// Checks one example file.
type Check = fn(&str);

const EXAMPLES: &[(&str, Check)] = &[
    ("paper-scene.json", check::<Scene>),
    ("scene-ur5.json", check::<Scene>),
    ("scene-patch.json", check::<Vec<PatchOp>>),
    ("plan-joints-to-position.json", |n| {
        drop(round_trip::<PlanRequest>(n))
    }),
    ("plan-paper.json", check::<PlanRequest>),
    ("plan-no-path.json", check::<PlanRequest>),
    ("batch.json", check::<BatchRequest>),
    ("fk.json", check::<FkRequest>),
    ("ik.json", check::<IkRequest>),
    ("response-scene-building.json", |n| {
        drop(round_trip::<SceneStatus>(n))
    }),
    ("response-scene-ready.json", |n| {
        drop(round_trip::<SceneStatus>(n))
    }),
    ("response-scene-get-building.json", |n| {
        drop(round_trip::<SceneStatus>(n))
    }),
    ("response-scene-get-ready.json", |n| {
        drop(round_trip::<SceneStatus>(n))
    }),
    ("response-scene-get-failed.json", |n| {
        drop(round_trip::<SceneStatus>(n))
    }),
    ("response-roadmap.json", |n| {
        drop(round_trip::<RoadmapExport>(n))
    }),
    ("response-plan.json", |n| {
        drop(round_trip::<PlanResponse>(n))
    }),
    ("response-plan-no-path.json", |n| {
        drop(round_trip::<PlanResponse>(n))
    }),
    ("response-batch.json", |n| {
        drop(round_trip::<BatchResponse>(n))
    }),
    ("response-fk.json", check::<FkResponse>),
    ("response-ik.json", check::<IkResponse>),
    ("response-problem.json", check::<Problem>),
    ("response-problem-build-timeout.json", |n| {
        drop(round_trip::<Problem>(n))
    }),
    ("response-healthz.json", check::<Health>),
    ("response-readyz.json", check::<Readiness>),
];

mod examples {
    use super::*;

    #[test]
    fn every_example_round_trips_through_its_type() {
        for (name, check) in EXAMPLES {
            check(name);
        }
    }

    #[test]
    fn every_example_file_is_checked() {
        let mut files: Vec<String> = std::fs::read_dir(examples_dir())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with(".json"))
            .collect();
        files.sort();
        let mut listed: Vec<String> = EXAMPLES.iter().map(|(n, _)| n.to_string()).collect();
        listed.sort();
        assert_eq!(
            files, listed,
            "api/examples and the EXAMPLES table disagree"
        );
    }

    #[test]
    fn the_paper_scene_is_what_the_design_says() {
        let scene: Scene = round_trip("paper-scene.json");
        assert_eq!(scene.robot, Robot::Preset(PI_5DOF.to_owned()));
        assert_eq!(
            scene.obstacles,
            vec![Obstacle::Box {
                center: [6.5, 15.5, 9.0],
                size: [10.0, 13.0, 10.0],
                rotation: None,
                name: None,
            }]
        );
        assert_eq!(scene.roadmap.samples, Some(2000));
        assert_eq!(scene.roadmap.seed, Some(1));
        for name in ["plan-joints-to-position.json", "plan-paper.json"] {
            let plan: PlanRequest = round_trip(name);
            assert_eq!(plan.scene.as_ref(), Some(&scene), "{name}");
            assert_eq!(plan.scene_id, None, "{name}");
            assert_eq!(
                plan.start,
                Endpoint::Joints {
                    joints: vec![1.11, 1.23, -0.13, -4.07, 0.0]
                }
            );
        }
        let batch: BatchRequest = round_trip("batch.json");
        assert_eq!(batch.scene.as_ref(), Some(&scene));
        assert_eq!(batch.queries.len(), 3);
    }

    #[test]
    fn the_ur5_scene_is_a_standard_six_joint_table_with_a_floor() {
        let scene: Scene = round_trip("scene-ur5.json");
        let Robot::Dh(dh) = &scene.robot else {
            panic!("not a DH table")
        };
        assert_eq!(dh.convention, Convention::Standard);
        assert_eq!(dh.joints.len(), 6);
        assert!(matches!(&dh.link_radius, LinkRadius::PerLink(r) if r.len() == 6));
        assert!(
            scene
                .obstacles
                .iter()
                .any(|o| matches!(o, Obstacle::HalfSpace { normal, offset, .. } if *normal == [0.0, 0.0, 1.0] && *offset < 0.0))
        );
    }

    #[test]
    fn get_answers_carry_the_scene_definition_and_post_answers_do_not() {
        for name in ["response-scene-building.json", "response-scene-ready.json"] {
            let status: SceneStatus = round_trip(name);
            assert_eq!(status.scene, None, "{name} is a POST answer");
        }
        // The ready one is the paper scene with every roadmap default written out.
        let paper: Scene = round_trip("paper-scene.json");
        let ready: SceneStatus = round_trip("response-scene-get-ready.json");
        let scene = ready.scene.expect("a definition");
        assert_eq!(
            (&scene.robot, &scene.obstacles),
            (&paper.robot, &paper.obstacles)
        );
        assert_eq!(
            scene.roadmap,
            RoadmapParams {
                samples: Some(2000),
                seed: Some(1),
                margin: Some(0.0),
                sheets: Some(2),
                phi_grid: Some(32),
                max_edge_step: Some(1.0),
                engine: Some(Engine::Auto),
            }
        );
        for name in [
            "response-scene-get-building.json",
            "response-scene-get-failed.json",
        ] {
            let status: SceneStatus = round_trip(name);
            let r = status.scene.expect("a definition").roadmap;
            assert!(
                r.samples.is_some()
                    && r.seed.is_some()
                    && r.margin.is_some()
                    && r.sheets.is_some()
                    && r.phi_grid.is_some()
                    && r.max_edge_step.is_some()
                    && r.engine.is_some(),
                "{name}: every roadmap default written out"
            );
        }
    }

    #[test]
    fn batch_items_are_told_apart_by_status() {
        let batch: BatchResponse = round_trip("response-batch.json");
        let kinds: Vec<&str> = batch
            .results
            .iter()
            .map(|item| match item {
                BatchItem::Plan(r) if r.status == PlanStatus::Found => "found",
                BatchItem::Plan(_) => "no_path",
                BatchItem::Invalid(_) => "invalid",
            })
            .collect();
        assert_eq!(kinds, ["found", "found", "invalid"]);
    }
}

mod strictness {
    use super::*;

    fn scene_error(body: Value) -> String {
        serde_json::from_value::<Scene>(body)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn typos_in_request_bodies_are_rejected() {
        let cases: Vec<(Value, &str)> = vec![
            (
                serde_json::json!({"robot": "pi-5dof", "obstacle": []}),
                "obstacle",
            ),
            (
                serde_json::json!({"robot": "pi-5dof", "roadmap": {"smaples": 10}}),
                "smaples",
            ),
            (
                serde_json::json!({"robot": "pi-5dof", "obstacles": [
                    {"type": "sphere", "center": [0, 0, 0], "radus": 1}]}),
                "radus",
            ),
            (
                serde_json::json!({"robot": {"convention": "modified", "link_radius": 1,
                    "joints": [{"alpha": 0, "a": 0, "d": 1, "min": -1, "max": 1, "offset": 0}]}}),
                "offset",
            ),
            (
                serde_json::json!({"robot": {"convention": "modified", "link_radius": 1,
                    "joints": [], "units": "cm"}}),
                "units",
            ),
        ];
        for (body, word) in cases {
            let e = scene_error(body);
            assert!(
                e.contains("unknown field") && e.contains(word),
                "{word}: {e}"
            );
        }
        let plan = serde_json::json!({"scene_id": "x", "start": {"joints": [0]},
            "goal": {"joints": [0]}, "options": {"timeout": 5}});
        let e = serde_json::from_value::<PlanRequest>(plan)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `timeout`"), "{e}");
        let fk = serde_json::json!({"robot": "pi-5dof", "joint": [0]});
        assert!(serde_json::from_value::<FkRequest>(fk).is_err());
        let ik = serde_json::json!({"robot": "pi-5dof", "position": [0, 0, 1], "elbows": "up"});
        assert!(serde_json::from_value::<IkRequest>(ik).is_err());
        let batch = serde_json::json!({"scene_id": "x", "queries": [
            {"start": {"joints": [0]}, "goal": {"joints": [0]}, "options": {}}]});
        assert!(serde_json::from_value::<BatchRequest>(batch).is_err());
    }

    #[test]
    fn an_unknown_obstacle_type_names_the_known_ones() {
        let e = scene_error(serde_json::json!({"robot": "pi-5dof", "obstacles": [
            {"type": "cone", "center": [0, 0, 0]}]}));
        assert!(e.contains("cone") && e.contains("halfspace"), "{e}");
    }

    #[test]
    fn points_and_quaternions_have_fixed_lengths() {
        let e = scene_error(serde_json::json!({"robot": "pi-5dof", "obstacles": [
            {"type": "box", "center": [0, 0], "size": [1, 1, 1]}]}));
        assert!(e.contains("length 2"), "{e}");
        let e = scene_error(serde_json::json!({"robot": "pi-5dof", "obstacles": [
            {"type": "box", "center": [0, 0, 0], "size": [1, 1, 1], "rotation": [1, 0, 0]}]}));
        assert!(e.contains("length 3"), "{e}");
    }

    #[test]
    fn endpoints_are_joints_position_or_pose_never_two() {
        let parse = |v: Value| serde_json::from_value::<Endpoint>(v).map_err(|e| e.to_string());
        assert_eq!(
            parse(serde_json::json!({"joints": [0.5, 1]})),
            Ok(Endpoint::Joints {
                joints: vec![0.5, 1.0]
            })
        );
        assert_eq!(
            parse(serde_json::json!({"position": [1, 2, 3], "elbow": "down"})),
            Ok(Endpoint::Position {
                position: [1.0, 2.0, 3.0],
                phi: None,
                elbow: Some(Elbow::Down),
                shoulder: None
            })
        );
        let both = parse(serde_json::json!({"joints": [0], "position": [1, 2, 3]})).unwrap_err();
        assert!(both.contains("more than one"), "{both}");
        let pose = serde_json::json!({"position": [1, 2, 3], "orientation": [1, 0, 0, 0]});
        let both = parse(serde_json::json!({"joints": [0], "pose": pose})).unwrap_err();
        assert!(both.contains("more than one"), "{both}");
        let neither = parse(serde_json::json!({})).unwrap_err();
        assert!(neither.contains("none of"), "{neither}");
        let hint = parse(serde_json::json!({"joints": [0], "phi": 1})).unwrap_err();
        assert!(hint.contains("apply to a `position`"), "{hint}");
        let hint = parse(serde_json::json!({"pose": pose, "elbow": "up"})).unwrap_err();
        assert!(hint.contains("apply to a `position`"), "{hint}");
        let loose = parse(serde_json::json!({"joints": [0], "tolerance": {}})).unwrap_err();
        assert!(loose.contains("applies to a `pose`"), "{loose}");
        assert_eq!(
            parse(serde_json::json!({"pose": pose, "tolerance": {"angle": 0.1}})),
            Ok(Endpoint::Pose {
                pose: armplan_api::Pose {
                    position: [1.0, 2.0, 3.0],
                    orientation: [1.0, 0.0, 0.0, 0.0]
                },
                tolerance: Some(armplan_api::PoseTolerance {
                    position: None,
                    angle: Some(0.1)
                })
            })
        );
        let typo = parse(serde_json::json!({"postion": [1, 2, 3]})).unwrap_err();
        assert!(typo.contains("unknown field `postion`"), "{typo}");
        let branch =
            parse(serde_json::json!({"position": [1, 2, 3], "elbow": "left"})).unwrap_err();
        assert!(branch.contains("up") && branch.contains("down"), "{branch}");
    }

    #[test]
    fn a_robot_is_a_preset_name_or_a_table_and_errors_come_from_the_table() {
        let robot = |v: Value| serde_json::from_value::<Robot>(v).map_err(|e| e.to_string());
        assert_eq!(
            robot(serde_json::json!("pi-5dof")),
            Ok(Robot::Preset("pi-5dof".into()))
        );
        let table = serde_json::json!({"convention": "standard", "link_radius": [0.1, 0.2],
            "joints": [{"alpha": 0, "a": 1, "d": 0, "min": -1, "max": 1},
                       {"alpha": 0, "a": 1, "d": 0, "theta_offset": 0.5, "min": -1, "max": 1}]});
        let Ok(Robot::Dh(dh)) = robot(table) else {
            panic!("not parsed as a table")
        };
        assert_eq!(dh.joints[0].theta_offset, None);
        assert_eq!(dh.joints[1].theta_offset, Some(0.5));
        assert_eq!(dh.link_radius, LinkRadius::PerLink(vec![0.1, 0.2]));
        let e = robot(serde_json::json!({"convention": "craig", "joints": [], "link_radius": 1}))
            .unwrap_err();
        assert!(e.contains("craig") && e.contains("modified"), "{e}");
        let e = robot(serde_json::json!({"convention": "modified", "joints": []})).unwrap_err();
        assert!(e.contains("missing field `link_radius`"), "{e}");
        let e = robot(serde_json::json!(5)).unwrap_err();
        assert!(e.contains("preset name"), "{e}");
    }

    #[test]
    fn a_link_radius_is_a_number_or_a_list() {
        let radius = |v: Value| serde_json::from_value::<LinkRadius>(v).map_err(|e| e.to_string());
        assert_eq!(radius(serde_json::json!(1)), Ok(LinkRadius::Uniform(1.0)));
        assert_eq!(radius(serde_json::json!(0.5)), Ok(LinkRadius::Uniform(0.5)));
        assert_eq!(
            radius(serde_json::json!([1, 0.5])),
            Ok(LinkRadius::PerLink(vec![1.0, 0.5]))
        );
        let e = radius(serde_json::json!("1")).unwrap_err();
        assert!(e.contains("one per link"), "{e}");
        let e = radius(serde_json::json!([1, "x"])).unwrap_err();
        assert!(e.contains("f64"), "{e}");
    }

    #[test]
    fn engines_and_branches_use_snake_case_names() {
        let engine: Engine = serde_json::from_value(serde_json::json!("floyd_warshall")).unwrap();
        assert_eq!(engine, Engine::FloydWarshall);
        assert_eq!(serde_json::to_value(PlanMethod::Direct).unwrap(), "direct");
        assert_eq!(serde_json::to_value(PlanStatus::NoPath).unwrap(), "no_path");
        assert_eq!(
            serde_json::to_value(ReadyStatus::NotReady).unwrap(),
            "not_ready"
        );
        assert_eq!(serde_json::to_value(Shoulder::Back).unwrap(), "back");
    }
}

mod defaults {
    use super::*;

    #[test]
    fn omitted_optional_parts_parse_to_empty_values_and_stay_omitted() {
        let scene: Scene = serde_json::from_value(serde_json::json!({"robot": "pi-5dof"})).unwrap();
        assert!(scene.obstacles.is_empty());
        assert!(scene.roadmap.is_empty());
        assert_eq!(
            serde_json::to_value(&scene).unwrap(),
            serde_json::json!({"robot": "pi-5dof"})
        );
        // Written-out empties are the same scene, and serialize as if left out.
        let explicit: Scene = serde_json::from_value(
            serde_json::json!({"robot": "pi-5dof", "obstacles": [], "roadmap": {}}),
        )
        .unwrap();
        assert_eq!(scene, explicit);

        let plan: PlanRequest = serde_json::from_value(serde_json::json!({
            "scene_id": "abc", "start": {"joints": [0]}, "goal": {"position": [1, 2, 3]}}))
        .unwrap();
        assert!(plan.options.is_empty());
        assert_eq!(
            serde_json::to_value(&plan).unwrap(),
            serde_json::json!({"scene_id": "abc", "start": {"joints": [0.0]},
                "goal": {"position": [1.0, 2.0, 3.0]}})
        );
    }

    #[test]
    fn scene_id_and_scene_are_both_optional_for_serde() {
        // The exactly-one rule is the service's; serde accepts both and neither.
        let neither = serde_json::json!({"start": {"joints": [0]}, "goal": {"joints": [0]}});
        let plan: PlanRequest = serde_json::from_value(neither).unwrap();
        assert!(plan.scene_id.is_none() && plan.scene.is_none());
    }
}

mod problems {
    use super::*;

    #[test]
    fn codes_serialize_as_their_names() {
        for code in ProblemCode::ALL {
            assert_eq!(serde_json::to_value(code).unwrap(), code.as_str());
            let back: ProblemCode = serde_json::from_value(code.as_str().into()).unwrap();
            assert_eq!(back, code);
            assert_eq!(code.to_string(), code.as_str());
            assert!(
                code.as_str()
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '_')
            );
            assert_eq!(code.type_uri(), format!("urn:armplan:problem:{code}"));
        }
        let mut names: Vec<&str> = ProblemCode::ALL.iter().map(|c| c.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ProblemCode::ALL.len());
    }

    #[test]
    fn the_required_codes_exist_with_their_statuses() {
        let expected = [
            ("malformed_json", 400),
            ("unsupported_media_type", 415),
            ("body_too_large", 413),
            ("request_timeout", 408),
            ("invalid_scene", 422),
            ("invalid_robot", 422),
            ("invalid_obstacle", 422),
            ("invalid_params", 422),
            ("invalid_joints", 422),
            ("invalid_position", 422),
            ("start_invalid", 422),
            ("goal_invalid", 422),
            ("unreachable", 422),
            ("unknown_scene", 404),
            ("scene_failed", 422),
            ("limit_exceeded", 422),
            ("overloaded", 503),
            ("build_timeout", 503),
            ("not_found", 404),
            ("method_not_allowed", 405),
            ("internal", 500),
        ];
        for (name, status) in expected {
            let code: ProblemCode = serde_json::from_value(name.into()).unwrap();
            assert_eq!(code.http_status(), status, "{name}");
        }
    }

    #[test]
    fn a_problem_serializes_type_first_and_skips_absent_fields() {
        let p = Problem::new(ProblemCode::Overloaded, "busy").with_retry_after(3);
        assert_eq!(
            serde_json::to_string(&p).unwrap(),
            r#"{"type":"urn:armplan:problem:overloaded","title":"Overloaded","status":503,"detail":"busy","code":"overloaded","retry_after_s":3}"#
        );
    }
}
