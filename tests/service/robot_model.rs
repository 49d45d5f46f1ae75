//! `GET /v1/scenes/{scene_id}/robot`: forward kinematics computed here from the answered
//! model (parent * origin * joint motion) puts every link where `POST /v1/fk` does, for
//! the Panda, an inline URDF with every joint and shape kind, and DH robots of both
//! conventions; the shapes are the robot's; answers validate against `openapi.yaml`; an
//! unknown scene is a 404.

use base64::Engine;
use serde_json::{Value, json};

use crate::common::*;
use crate::contract::{spec, validator};

/// A pose: origin and unit quaternion `[w, x, y, z]`.
type Pose = ([f64; 3], [f64; 4]);

const IDENTITY: Pose = ([0.0; 3], [1.0, 0.0, 0.0, 0.0]);

fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let r = qmul(
        qmul(q, [0.0, v[0], v[1], v[2]]),
        [q[0], -q[1], -q[2], -q[3]],
    );
    [r[1], r[2], r[3]]
}

fn compose(p: &Pose, c: &Pose) -> Pose {
    let t = rotate(p.1, c.0);
    (
        [p.0[0] + t[0], p.0[1] + t[1], p.0[2] + t[2]],
        qmul(p.1, c.1),
    )
}

fn numbers<const N: usize>(v: &Value) -> [f64; N] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

/// Every link's pose in the base frame: link = parent * origin * motion(q[joint]).
fn fk(model: &Value, q: &[f64]) -> Vec<Pose> {
    let mut out: Vec<Pose> = Vec::new();
    for l in model["links"].as_array().unwrap() {
        let parent = l["parent"].as_u64().map_or(IDENTITY, |p| out[p as usize]);
        let mut local = (numbers(&l["origin"]), numbers(&l["rotation"]));
        if let Some(k) = l["joint"].as_u64() {
            let (axis, v): ([f64; 3], f64) = (numbers(&l["axis"]), q[k as usize]);
            let motion = match l["joint_type"].as_str().unwrap() {
                "prismatic" => (axis.map(|x| x * v), IDENTITY.1),
                _ => {
                    let (s, c) = (0.5 * v).sin_cos();
                    ([0.0; 3], [c, axis[0] * s, axis[1] * s, axis[2] * s])
                }
            };
            local = compose(&local, &motion);
        }
        out.push(compose(&parent, &local));
    }
    out
}

fn assert_pose(got: &Pose, want: &Value, what: &str) {
    let (o, r): ([f64; 3], [f64; 4]) = (numbers(&want["origin"]), numbers(&want["rotation"]));
    for i in 0..3 {
        assert!(
            (got.0[i] - o[i]).abs() < 1e-9,
            "{what}: origin {:?} vs {o:?}",
            got.0
        );
    }
    // q and -q are the same rotation.
    let sign = if (0..4).map(|i| got.1[i] * r[i]).sum::<f64>() < 0.0 {
        -1.0
    } else {
        1.0
    };
    for i in 0..4 {
        assert!(
            (sign * got.1[i] - r[i]).abs() < 1e-9,
            "{what}: rotation {:?} vs {r:?}",
            got.1
        );
    }
}

/// Posts `robot` as a scene (a small roadmap, not waited for) and answers its model,
/// checked against the spec's schema.
async fn model_of(app: &axum::Router, robot: &Value) -> Value {
    let scene = json!({"robot": robot, "roadmap": {"samples": 100}});
    let created = call(app, "POST", "/v1/scenes", Some(&scene)).await;
    assert!(created.status.is_success(), "{:?}", created.body);
    let id = created.body["scene_id"].as_str().unwrap();
    let r = call(app, "GET", &format!("/v1/scenes/{id}/robot"), None).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["scene_id"], id);
    let spec = spec();
    let schema = &spec["paths"]["/v1/scenes/{scene_id}/robot"]["get"]["responses"]["200"]["content"]
        ["application/json"]["schema"];
    let errors: Vec<String> = validator(&spec, schema)
        .iter_errors(&r.body)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "the answer against the spec: {errors:?}");
    assert_eq!(
        r.body["shapes"].as_array().unwrap().len() as u64,
        created.body["robot"]["collision_shapes"].as_u64().unwrap()
    );
    r.body
}

async fn fk_answer(app: &axum::Router, robot: &Value, q: &[f64]) -> Value {
    let r = call(
        app,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": robot, "joints": q})),
    )
    .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    r.body
}

/// The model's FK against `/v1/fk`'s `links` (by name and order) and end effector.
async fn check_urdf_fk(app: &axum::Router, robot: &Value, model: &Value, configs: &[Vec<f64>]) {
    for q in configs {
        let answer = fk_answer(app, robot, q).await;
        let poses = fk(model, q);
        let links = answer["links"].as_array().unwrap();
        assert_eq!(poses.len(), links.len());
        for (k, (p, l)) in poses.iter().zip(links).enumerate() {
            assert_eq!(model["links"][k]["name"], l["name"]);
            assert_pose(p, l, &format!("q {q:?} link {}", l["name"]));
        }
        let tip = poses[model["tip"].as_u64().unwrap() as usize].0;
        let want: [f64; 3] = numbers(&answer["position"]);
        assert!(
            (0..3).all(|i| (tip[i] - want[i]).abs() < 1e-9),
            "tip {tip:?} vs {want:?}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_panda_model_moves_as_its_fk() {
    let (app, _state) = service(config(None));
    let robot = json!("panda");
    let model = model_of(&app, &robot).await;
    assert_eq!(model["joint_names"].as_array().unwrap().len(), 7);
    assert_eq!(model["limits"].as_array().unwrap().len(), 7);
    let shapes = model["shapes"].as_array().unwrap();
    assert_eq!(shapes.len(), 59);
    assert!(
        shapes
            .iter()
            .all(|s| s["type"] == "sphere" && s["radius"].as_f64().unwrap() > 0.0)
    );
    assert_eq!(model["links"][0]["parent"], Value::Null);
    assert_eq!(
        model["links"][model["tip"].as_u64().unwrap() as usize]["name"],
        "panda_link7"
    );
    check_urdf_fk(
        &app,
        &robot,
        &model,
        &[
            vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
            vec![0.0, 0.0, 0.0, -0.1, 0.0, 0.0, 0.0],
            vec![1.2, 0.6, -1.5, -1.0, 2.0, 3.0, -2.5],
        ],
    )
    .await;
}

/// Every joint kind (revolute, prismatic, continuous, fixed), rotated joint origins and
/// every shape kind (box, cylinder, sphere off the origin, mesh hull, scaled).
const MIXED: &str = r#"<robot name="mixed">
  <link name="base"><collision><geometry><cylinder radius="0.1" length="0.2"/></geometry></collision></link>
  <link name="arm">
    <collision><origin xyz="0.2 0 0" rpy="0 0.3 0"/><geometry><box size="0.4 0.05 0.06"/></geometry></collision>
  </link>
  <link name="slider"><collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="wrist">
    <collision><origin xyz="0 0 0.05" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="0.1"/></geometry></collision>
  </link>
  <link name="tool"><collision><origin xyz="0 0 0.02" rpy="0.1 0.2 0.3"/><geometry><mesh filename="tet.obj" scale="2 1 1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="arm"/><child link="slider"/>
    <origin xyz="0.4 0 0" rpy="0.2 -0.1 0"/><axis xyz="1 0 1"/><limit lower="0" upper="0.2" velocity="1" effort="1"/></joint>
  <joint name="j3" type="continuous"><parent link="slider"/><child link="wrist"/>
    <origin xyz="0 0 0.15" rpy="-1.5707963267948966 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="flange" type="fixed"><parent link="wrist"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0.4 0"/></joint>
</robot>"#;

const TETRAHEDRON: &str = "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 2 3\n";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_inline_urdf_model_has_every_joint_and_shape_kind() {
    let (app, _state) = service(config(None));
    let tet = base64::engine::general_purpose::STANDARD.encode(TETRAHEDRON);
    let robot = json!({"urdf": MIXED, "tip_link": "tool", "meshes": {"tet.obj": tet}});
    let model = model_of(&app, &robot).await;
    let links = model["links"].as_array().unwrap();
    let kinds: Vec<&str> = links
        .iter()
        .map(|l| l["joint_type"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        ["fixed", "revolute", "prismatic", "continuous", "fixed"]
    );
    assert!(links[4].get("axis").is_none() && links[4]["joint"] == Value::Null);
    let axis: [f64; 3] = numbers(&links[2]["axis"]);
    assert!(
        (axis[0] - 0.5f64.sqrt()).abs() < 1e-12 && axis[1] == 0.0,
        "{axis:?}"
    );
    assert_eq!(model["tip"], 4);
    let shapes = model["shapes"].as_array().unwrap();
    let types: Vec<&str> = shapes.iter().map(|s| s["type"].as_str().unwrap()).collect();
    assert_eq!(types, ["cylinder", "box", "sphere", "cylinder", "hull"]);
    assert_eq!(shapes[0]["length"], 0.2);
    assert_eq!(shapes[1]["size"], json!([0.4, 0.05, 0.06]));
    assert_eq!(shapes[1]["origin"], json!([0.2, 0.0, 0.0]));
    assert_eq!(shapes[2]["origin"], json!([0.0, 0.0, 0.1]));
    assert_eq!(shapes[2]["rotation"], json!([1.0, 0.0, 0.0, 0.0]));
    let links_of: Vec<u64> = shapes.iter().map(|s| s["link"].as_u64().unwrap()).collect();
    assert_eq!(links_of, [0, 1, 2, 3, 4]);
    // The hull's vertices are scaled by the mesh's scale (x by 2).
    let hull = shapes[4]["points"].as_array().unwrap();
    assert_eq!(hull.len(), 4);
    assert!(
        hull.iter().any(|p| p == &json!([0.1, 0.0, 0.0])),
        "{hull:?}"
    );
    check_urdf_fk(
        &app,
        &robot,
        &model,
        &[
            vec![0.0, 0.0, 0.0],
            vec![0.7, 0.15, -2.0],
            vec![-1.9, 0.05, 3.1],
        ],
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dh_models_put_their_frames_where_fk_does() {
    let (app, _state) = service(config(None));
    let standard = json!({"convention": "standard", "link_radius": [0.1, 0.2, 0.05],
        "joints": [
            {"alpha": std::f64::consts::FRAC_PI_2, "a": 0.1, "d": 0.4, "theta_offset": 0.3, "min": -3, "max": 3},
            {"alpha": 0.0, "a": 0.5, "d": 0.0, "min": -3, "max": 3},
            {"alpha": -0.7, "a": 0.0, "d": 0.2, "theta_offset": -1.0, "min": -3, "max": 3}]});
    for (robot, q, frame_link) in [
        (json!("pi-5dof"), vec![1.11, 1.23, -0.13, -4.07, 0.3], 1),
        (standard, vec![0.4, -1.2, 2.5], 2),
    ] {
        let model = model_of(&app, &robot).await;
        let dof = q.len();
        assert_eq!(model["shapes"].as_array().unwrap().len(), dof);
        let answer = fk_answer(&app, &robot, &q).await;
        let poses = fk(&model, &q);
        let frames = answer["frames"].as_array().unwrap();
        assert_eq!(poses.len(), frame_link * dof + 1);
        for (k, f) in frames.iter().enumerate() {
            assert_pose(&poses[frame_link * k], f, &format!("{robot} frame {k}"));
            assert_eq!(model["links"][frame_link * k]["name"], format!("frame{k}"));
        }
        assert_eq!(model["tip"].as_u64().unwrap() as usize, frame_link * dof);
        // Each segment's capsule ends at the next frame's origin.
        for (i, s) in model["shapes"].as_array().unwrap().iter().enumerate() {
            let on = &poses[s["link"].as_u64().unwrap() as usize];
            let end = if s["type"] == "sphere" {
                json!([0.0, 0.0, 0.0])
            } else {
                s["b"].clone()
            };
            let world = compose(on, &(numbers(&end), IDENTITY.1));
            assert_pose(
                &world,
                &json!({"origin": frames[i + 1]["origin"], "rotation": on.1}),
                "segment end",
            );
        }
    }
}

#[tokio::test]
async fn an_unknown_scene_has_no_robot() {
    let (app, _state) = service(config(None));
    let r = call(
        &app,
        "GET",
        "/v1/scenes/0123456789abcdef0123456789abcdef/robot",
        None,
    )
    .await;
    assert_eq!(r.status, 404, "{:?}", r.body);
    assert_eq!(r.code(), "unknown_scene");
    assert_eq!(r.field(), "scene_id");
}
