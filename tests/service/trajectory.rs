//! Timed trajectories (`options.trajectory`): limits honoured at every sample, rest at
//! both ends, every sample and the motion between samples re-checked by the test kit's
//! oracle, and typed refusals of bad settings.

use serde_json::{Value, json};

use crate::common::*;
use armplan_testkit::oracle::Oracle;

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Checks a returned trajectory against its own limits, its path's ends and the oracle.
fn check_trajectory(scene: &Value, answer: &Value) {
    let t = &answer["trajectory"];
    let path = &answer["path"]["waypoints"];
    let first = vec_of(&path[0]["joints"]);
    let last = vec_of(&path[path.as_array().unwrap().len() - 1]["joints"]);
    let (vmax, amax) = (
        vec_of(&t["velocity_limits"]),
        vec_of(&t["acceleration_limits"]),
    );
    let dt = t["dt"].as_f64().unwrap();
    let points = t["points"].as_array().unwrap();
    assert!(points.len() >= 2, "{t}");
    let positions: Vec<Vec<f64>> = points.iter().map(|p| vec_of(&p["positions"])).collect();
    let p0 = &points[0];
    assert_eq!(p0["time_from_start"].as_f64(), Some(0.0));
    assert_eq!(vec_of(&p0["positions"]), first);
    assert!(vec_of(&p0["velocities"]).iter().all(|v| *v == 0.0));
    let end = points.last().unwrap();
    assert_eq!(end["time_from_start"].as_f64(), t["duration"].as_f64());
    let end_q = vec_of(&end["positions"]);
    assert!(
        end_q.iter().zip(&last).all(|(a, b)| (a - b).abs() < 1e-9),
        "{end_q:?} vs {last:?}"
    );
    assert!(vec_of(&end["velocities"]).iter().all(|v| v.abs() < 1e-9));
    for (k, p) in points.iter().enumerate() {
        let (v, a) = (vec_of(&p["velocities"]), vec_of(&p["accelerations"]));
        for j in 0..vmax.len() {
            assert!(
                v[j].abs() <= vmax[j] * (1.0 + 1e-6),
                "point {k} joint {j}: v {}",
                v[j]
            );
            assert!(
                a[j].abs() <= amax[j] * (1.0 + 1e-6),
                "point {k} joint {j}: a {}",
                a[j]
            );
        }
        if k > 0 {
            let gap = p["time_from_start"].as_f64().unwrap()
                - points[k - 1]["time_from_start"].as_f64().unwrap();
            assert!(gap > 0.0 && gap <= dt * (1.0 + 1e-9), "gap {gap} at {k}");
            // Continuous to the sampling: no joint moves faster than its limit.
            for j in 0..vmax.len() {
                let dq = (positions[k][j] - positions[k - 1][j]).abs();
                assert!(
                    dq <= vmax[j] * gap * (1.0 + 1e-6) + 1e-12,
                    "jump {dq} at {k}"
                );
            }
        }
    }
    // Every sample and the motion between consecutive samples, densely, by the oracle.
    let oracle = Oracle::new(scene).unwrap();
    if let Err(e) = oracle.verify_joints(&positions) {
        panic!("the oracle rejects the trajectory: {e}");
    }
}

/// The paper query with a trajectory: limits (the DH defaults, then scaled overrides) hold
/// at every sample, it rests at both ends, and it is collision-free by the oracle; the
/// trajectory's time is its own stage of `timing_us`.
#[tokio::test]
async fn plans_with_trajectories_honour_their_limits_and_are_certified() {
    let (app, _state) = service(config(None));
    let scene = paper(SMALL);
    let mut body = plan_body(&scene, &paper_start(), &paper_goal());
    body["options"] = json!({"trajectory": true});
    let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(got.status, 200, "{}", got.body);
    let t = &got.body["trajectory"];
    assert_eq!(vec_of(&t["velocity_limits"]), vec![1.0; 5]);
    assert_eq!(vec_of(&t["acceleration_limits"]), vec![2.0; 5]);
    assert_eq!(t["joint_names"].as_array().unwrap().len(), 5);
    assert!(got.body["timing_us"]["trajectory"].as_u64().unwrap() > 0);
    check_path(&scene, &got.body["path"]);
    check_trajectory(&scene, &got.body);
    let fast = t["duration"].as_f64().unwrap();

    body["options"] = json!({"trajectory": {
        "dt": 0.02, "max_deviation": 0.05,
        "limits": {"velocity": [0.5, 0.5, 0.5, 0.5, 0.5], "acceleration": [1.0, 1.0, 1.0, 1.0, 1.0]},
        "velocity_scale": 0.5, "acceleration_scale": 0.5}});
    let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(got.status, 200, "{}", got.body);
    let t = &got.body["trajectory"];
    assert_eq!(vec_of(&t["velocity_limits"]), vec![0.25; 5]);
    assert_eq!(vec_of(&t["acceleration_limits"]), vec![0.5; 5]);
    assert_eq!(t["dt"].as_f64(), Some(0.02));
    check_trajectory(&scene, &got.body);
    assert!(
        t["duration"].as_f64().unwrap() > 3.0 * fast,
        "{} vs {fast}",
        t["duration"]
    );

    // Without the option, nothing changes.
    body["options"] = json!({"trajectory": false});
    let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert!(got.body.get("trajectory").is_none());
    assert_eq!(got.body["timing_us"]["trajectory"].as_u64(), Some(0));

    // A batch times every path it finds.
    let batch = json!({"scene": scene, "options": {"trajectory": {"dt": 0.05}},
                       "queries": [{"start": paper_start(), "goal": paper_goal()},
                                   {"start": paper_goal(), "goal": paper_start()}]});
    let got = call(&app, "POST", "/v1/plan/batch", Some(&batch)).await;
    assert_eq!(got.status, 200, "{}", got.body);
    for r in got.body["results"].as_array().unwrap() {
        check_trajectory(&scene, r);
    }
}

/// Bad trajectory settings are 422 `invalid_params` naming the field.
#[tokio::test]
async fn bad_trajectory_settings_are_typed_errors() {
    let (app, _state) = service(config(None));
    let scene = paper(SMALL);
    let cases = [
        (json!({"dt": 0.0}), "options.trajectory.dt"),
        (json!({"dt": 5}), "options.trajectory.dt"),
        (
            json!({"max_deviation": -1}),
            "options.trajectory.max_deviation",
        ),
        (
            json!({"velocity_scale": 0}),
            "options.trajectory.velocity_scale",
        ),
        (
            json!({"acceleration_scale": 1.5}),
            "options.trajectory.acceleration_scale",
        ),
        (
            json!({"limits": {"jerk": [1, 1, 1, 1, 1]}}),
            "options.trajectory.limits.jerk",
        ),
        (
            json!({"limits": {"velocity": [1, 1]}}),
            "options.trajectory.limits.velocity",
        ),
        (
            json!({"limits": {"velocity": [1, 1, -1, 1, 1]}}),
            "options.trajectory.limits.velocity[2]",
        ),
        (
            json!({"limits": {"acceleration": [1, 1, 1, 1, 0]}}),
            "options.trajectory.limits.acceleration[4]",
        ),
    ];
    for (settings, field) in cases {
        let mut body = plan_body(&scene, &paper_start(), &paper_goal());
        body["options"] = json!({"trajectory": settings});
        let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(got.status, 422, "{settings}: {}", got.body);
        assert_eq!(got.field(), field, "{settings}: {}", got.body);
        assert_eq!(got.code(), "invalid_params", "{settings}: {}", got.body);
    }
    // More points than the service answers: limit_exceeded, naming dt, before any
    // integration (the net joint change alone takes longer than 100,000 points).
    for v in [0.1, 0.001] {
        let mut body = plan_body(&scene, &paper_start(), &paper_goal());
        body["options"] = json!({"trajectory": {"dt": 0.0001, "limits": {"velocity": vec![v; 5]}}});
        let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
        assert_eq!(got.status, 422, "{}", got.body);
        assert_eq!(
            (got.code(), got.field()),
            ("limit_exceeded", "options.trajectory.dt"),
            "{}",
            got.body
        );
    }
    // An unknown setting is the request's own error.
    let mut body = plan_body(&scene, &paper_start(), &paper_goal());
    body["options"] = json!({"trajectory": {"dtt": 0.1}});
    let got = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(got.status, 422, "{}", got.body);
}

/// `POST /v1/trajectory` times a path given by the client: the path a plan returned
/// gives a trajectory that honours its limits and passes the oracle; a path through the
/// box, a waypoint out of limits or in collision, and a wrong length are typed refusals
/// naming the waypoint.
#[tokio::test]
async fn given_paths_are_timed_and_certified_or_refused_by_waypoint() {
    let (app, _state) = service(config(None));
    let scene = paper(SMALL);
    let planned = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&plan_body(&scene, &paper_start(), &paper_goal())),
    )
    .await;
    assert_eq!(planned.status, 200, "{}", planned.body);
    let waypoints: Vec<Value> = planned.body["path"]["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["joints"].clone())
        .collect();
    let id = planned.body["scene_id"].clone();
    let body = json!({"scene_id": id, "waypoints": waypoints,
                      "trajectory": {"limits": {"acceleration": [1, 1, 1, 1, 1]}}});
    let got = call(&app, "POST", "/v1/trajectory", Some(&body)).await;
    assert_eq!(got.status, 200, "{}", got.body);
    assert_eq!(got.body["cache"], "hit");
    assert_eq!(
        vec_of(&got.body["trajectory"]["acceleration_limits"]),
        vec![1.0; 5]
    );
    let answer = json!({"path": planned.body["path"], "trajectory": got.body["trajectory"]});
    check_trajectory(&scene, &answer);
    // One waypoint: at rest, zero duration.
    let one = json!({"scene_id": id, "waypoints": [paper_start()["joints"]]});
    let got = call(&app, "POST", "/v1/trajectory", Some(&one)).await;
    assert_eq!(got.status, 200, "{}", got.body);
    assert_eq!(got.body["trajectory"]["duration"].as_f64(), Some(0.0));

    // The straight motion from the paper's start to its goal passes through the box.
    let through = json!({"scene_id": id,
                         "waypoints": [paper_start()["joints"], paper_goal()["joints"]]});
    let got = call(&app, "POST", "/v1/trajectory", Some(&through)).await;
    assert_eq!(got.status, 422, "{}", got.body);
    assert_eq!(
        (got.code(), got.field()),
        ("path_invalid", "waypoints[0]"),
        "{}",
        got.body
    );
    let cases = [
        (
            json!([paper_start()["joints"], [0.0, 9.0, 0.0, 0.0, 0.0]]),
            "path_invalid",
            "waypoints[1][1]",
        ),
        (
            json!([paper_start()["joints"], [0.0, 1.0]]),
            "invalid_joints",
            "waypoints[1]",
        ),
        (json!([]), "invalid_request", "waypoints"),
        // A configuration within the limits that the oracle finds in collision.
        (
            json!([paper_start()["joints"], colliding(&scene)]),
            "path_invalid",
            "waypoints[1]",
        ),
    ];
    for (w, code, field) in cases {
        let body = json!({"scene_id": id, "waypoints": w});
        let got = call(&app, "POST", "/v1/trajectory", Some(&body)).await;
        assert_eq!(got.status, 422, "{w}: {}", got.body);
        assert_eq!(
            (got.code(), got.field()),
            (code, field),
            "{w}: {}",
            got.body
        );
    }
    let bad = json!({"scene_id": id, "waypoints": waypoints, "trajectory": {"dt": 2}});
    let got = call(&app, "POST", "/v1/trajectory", Some(&bad)).await;
    assert_eq!(
        (got.code(), got.field()),
        ("invalid_params", "trajectory.dt"),
        "{}",
        got.body
    );
}

/// A configuration of the paper arm within its limits that the oracle finds in collision
/// (a seeded scan of the base and shoulder joints).
fn colliding(scene: &Value) -> Vec<f64> {
    let oracle = Oracle::new(scene).unwrap();
    for i in 0..64 {
        for j in 0..16 {
            let q = vec![-3.0 + 0.1 * i as f64, 0.2 * j as f64, -1.5, -1.0, 0.0];
            if !oracle.config_valid(&q) {
                return q;
            }
        }
    }
    panic!("no colliding configuration found");
}
