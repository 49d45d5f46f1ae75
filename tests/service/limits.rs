//! Resource limits: requests past a bound are refused before any work, the build and plan
//! pools are bounded and answer `503` + `Retry-After` at once when full, and work whose
//! client went away stops (deadlines and cancellation inside the core).

use std::time::{Duration, Instant};

use armplan::config::{Config, Limits};
use serde_json::{Value, json};

use crate::common::*;

/// A gauge or counter of `/metrics` (the sum over its label sets when `name` has none).
pub async fn metric(app: &axum::Router, name: &str) -> f64 {
    let text = call(app, "GET", "/metrics", None).await.body;
    text.as_str()
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.rsplit_once(' '))
        .filter(|(k, _)| *k == name || k.starts_with(&format!("{name}{{")))
        .map(|(_, v)| v.parse::<f64>().unwrap())
        .sum()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_are_refused_before_any_work() {
    let (app, state) = service(Config {
        limits: Limits {
            samples: 500,
            obstacles: 4,
            mesh_triangles: 10,
            ..Limits::default()
        },
        cache_bytes: 16 << 20,
        ..config(None)
    });
    let sphere = json!({"type": "sphere", "center": [30, 30, 30], "radius": 1});
    let mesh = |n: usize| {
        let vertices: Vec<Value> = (0..n + 2).map(|i| json!([i, i * i, 1])).collect();
        let triangles: Vec<Value> = (0..n).map(|i| json!([i, i + 1, i + 2])).collect();
        json!({"type": "mesh", "vertices": vertices, "triangles": triangles})
    };
    let cases = [
        (paper(501), "roadmap.samples"),
        (
            json!({"robot": "pi-5dof", "obstacles": vec![sphere.clone(); 5]}),
            "obstacles",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [mesh(11)]}),
            "obstacles[0].vertices",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [mesh(8), {"type": "mesh",
                "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                "triangles": vec![json!([0, 1, 2]); 11]}]}),
            "obstacles[1].triangles",
        ),
        (
            json!({"robot": "pi-5dof", "obstacles": [{"type": "convex",
                "points": (0..11).map(|i| json!([i, i % 3, i % 5])).collect::<Vec<_>>()}]}),
            "obstacles[0].points",
        ),
        // 500 samples x 4 sheets: 24 MB of tables, over the 16 MiB budget.
        (
            json!({"robot": "pi-5dof", "roadmap": {"samples": 500, "sheets": 4}}),
            "roadmap.samples",
        ),
    ];
    for (scene, field) in cases {
        for (route, body, prefix) in [
            ("/v1/scenes", scene.clone(), ""),
            (
                "/v1/plan",
                plan_body(&scene, &paper_start(), &paper_goal()),
                "scene.",
            ),
        ] {
            let started = Instant::now();
            let r = call(&app, "POST", route, Some(&body)).await;
            assert_eq!(r.status, 422, "{route} {field}: {:?}", r.body);
            assert_eq!(r.code(), "limit_exceeded");
            assert_eq!(r.field(), format!("{prefix}{field}"));
            assert!(
                r.body["detail"].as_str().unwrap().contains("at most")
                    || r.body["detail"].as_str().unwrap().contains("budget"),
                "a clear message: {:?}",
                r.body["detail"]
            );
            assert!(started.elapsed() < Duration::from_secs(1));
        }
    }
    // No work was started: no build, no cache entry, no miss even.
    assert_eq!(state.scenes().builds_pending(), 0);
    assert_eq!(state.builds_completed(), 0);
    assert_eq!(metric(&app, "armplan_scene_cache_total").await, 0.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn builds_are_bounded_and_overload_is_503_at_once() {
    let (app, state) = service(Config {
        build_concurrency: 1,
        build_queue: 2,
        ..config(None)
    });
    let mut accepted = 0;
    let mut refused = 0;
    for k in 0..8 {
        let started = Instant::now();
        let r = call(&app, "POST", "/v1/scenes", Some(&paper(900 + k))).await;
        assert!(started.elapsed() < Duration::from_millis(500));
        match r.status.as_u16() {
            202 => accepted += 1,
            503 => {
                assert_eq!(r.code(), "overloaded");
                assert_eq!(r.headers["retry-after"], "2");
                refused += 1;
            }
            s => panic!("status {s}: {:?}", r.body),
        }
        assert!(state.scenes().builds_running() <= 1);
        assert!(state.scenes().builds_pending() <= 3);
    }
    assert_eq!((accepted, refused), (3, 5));
    // A plan on a new scene is refused the same way, without waiting.
    let started = Instant::now();
    let r = plan_paper_query(&app, &paper(950)).await;
    assert_eq!(r.code(), "overloaded");
    assert!(started.elapsed() < Duration::from_millis(500));
    // The pending builds stop when deleted; the pool admits again.
    for k in 0..3 {
        let id = call(&app, "POST", "/v1/scenes", Some(&paper(900 + k)))
            .await
            .body["scene_id"]
            .as_str()
            .unwrap()
            .to_owned();
        call(&app, "DELETE", &format!("/v1/scenes/{id}"), None).await;
    }
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let r = call(&app, "POST", "/v1/scenes", Some(&paper(SMALL))).await;
    assert_eq!(r.status, 202);
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
}

/// Walls in the planes `x = 0` and `y = 0` (leaving room for the base link only): no
/// configuration with the base turned to a multiple of 90 degrees is free, so the four
/// quadrants of the first joint are disconnected and a query across them runs the local
/// planner to the end of its iteration budget, then answers `no_path`.
fn walled_scene() -> Value {
    let mut walls = Vec::new();
    for (along, across) in [(0, 1), (1, 0)] {
        for (c, s, z, h) in [
            (51.5, 97.0, 0.0, 200.0),
            (-51.5, 97.0, 0.0, 200.0),
            (0.0, 6.0, 57.0, 86.0),
        ] {
            let mut center = [0.0, 0.0, z];
            let mut size = [0.0, 0.0, h];
            center[along] = c;
            size[along] = s;
            size[across] = 1.0;
            walls.push(json!({"type": "box", "center": center, "size": size}));
        }
    }
    json!({"robot": "pi-5dof", "obstacles": walls, "roadmap": {"samples": 32, "seed": 3}})
}

/// Collision-free configurations of [`walled_scene`] with the arm over the quadrant of
/// azimuth `azimuth` (radians), found by the service's IK.
async fn free_configs(app: &axum::Router, scene_id: &str, azimuth: f64) -> Vec<Value> {
    let mut out = Vec::new();
    for r in [12.0, 15.0, 18.0, 21.0] {
        for z in [2.0, 6.0, 10.0, 14.0] {
            let p = json!([r * azimuth.cos(), r * azimuth.sin(), z]);
            let body = json!({"scene_id": scene_id, "start": {"position": p},
                              "goal": {"position": p}, "options": {"optimize": false}});
            let r = call(app, "POST", "/v1/plan", Some(&body)).await;
            if r.status == 200 && r.body["status"] == "found" {
                out.push(r.body["path"]["waypoints"][0]["joints"].clone());
            }
        }
    }
    assert!(out.len() >= 4, "too few free configurations: {out:?}");
    out
}

/// Queries across the walls: `n` of them, each from quadrant 1 to quadrant 3.
async fn hard_queries(app: &axum::Router, scene_id: &str, n: usize) -> Vec<Value> {
    let a = free_configs(app, scene_id, std::f64::consts::FRAC_PI_4).await;
    let b = free_configs(app, scene_id, -3.0 * std::f64::consts::FRAC_PI_4).await;
    (0..n)
        .map(|i| json!({"start": {"joints": a[i % a.len()]}, "goal": {"joints": b[(i * 7 + 3) % b.len()]}}))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_plan_pool_answers_503_at_once() {
    let (app, state) = service(Config {
        plan_concurrency: 1,
        plan_queue: 1,
        ..config(None)
    });
    let scene = walled_scene();
    let id = call(&app, "POST", "/v1/scenes", Some(&scene)).await.body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
    let queries = hard_queries(&app, &id, 256).await;
    let batch = json!({"scene_id": id, "queries": queries, "options": {"timeout_ms": 10000}});
    // Two slow batches fill the slot and the queue.
    let mut busy = Vec::new();
    for _ in 0..2 {
        let (app, batch) = (app.clone(), batch.clone());
        busy.push(tokio::spawn(async move {
            call(&app, "POST", "/v1/plan/batch", Some(&batch)).await
        }));
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while state.plans().in_flight() < 2 {
        assert!(Instant::now() < deadline);
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    for _ in 0..20 {
        let started = Instant::now();
        let r = call(
            &app,
            "POST",
            "/v1/plan",
            Some(
                &json!({"scene_id": id, "start": queries[0]["start"], "goal": queries[0]["goal"]}),
            ),
        )
        .await;
        assert!(
            state.plans().in_flight() == 2,
            "the batches finished too soon to show the refusal"
        );
        assert_eq!(r.code(), "overloaded", "{:?}", r.body);
        assert_eq!(r.headers["retry-after"], "2");
        assert!(started.elapsed() < Duration::from_millis(100));
    }
    for b in busy {
        b.abort();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_request_stops_its_work() {
    const N: usize = 2048;
    let (app, state) = service(Config {
        limits: Limits {
            batch: N,
            ..Limits::default()
        },
        ..config(None)
    });
    let id = call(&app, "POST", "/v1/scenes", Some(&walled_scene()))
        .await
        .body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
    let queries = hard_queries(&app, &id, N).await;
    // What one of the queries costs, undisturbed: the local planner's whole budget.
    let options = json!({"timeout_ms": 10000});
    let single = json!({"scene_id": id, "start": queries[0]["start"],
                        "goal": queries[0]["goal"], "options": options});
    let checks_before = metric(&app, "armplan_plan_motion_checks_total").await;
    let started = Instant::now();
    let r = call(&app, "POST", "/v1/plan", Some(&single)).await;
    assert_eq!(r.body["status"], "no_path", "{:?}", r.body);
    let per_query = started.elapsed();
    let checks_per_query = metric(&app, "armplan_plan_motion_checks_total").await - checks_before;
    eprintln!(
        "a_dropped_request_stops_its_work: {per_query:?} and {checks_per_query} motion checks per query"
    );
    assert!(
        per_query * N as u32 > Duration::from_secs(5),
        "the batch is long enough to show the stop ({per_query:?} per query)"
    );

    // A batch of N such queries (seconds of local planning), dropped by its client after
    // 200 ms, in the middle of a query.
    let batch = json!({"scene_id": id, "queries": queries, "options": options});
    let plans_before = metric(&app, "armplan_plans_total").await;
    let checks_before = metric(&app, "armplan_plan_motion_checks_total").await;
    let client = {
        let app = app.clone();
        tokio::spawn(async move { call(&app, "POST", "/v1/plan/batch", Some(&batch)).await })
    };
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(state.plans().in_flight(), 1, "the batch is computing");
    let dropped = Instant::now();
    client.abort();
    while state.plans().in_flight() > 0 {
        assert!(
            dropped.elapsed() < Duration::from_secs(1),
            "the abandoned requests are still computing"
        );
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    let stopped_after = dropped.elapsed();
    assert_eq!(metric(&app, "armplan_pool_in_flight").await, 0.0);
    let ran = metric(&app, "armplan_plans_total").await - plans_before;
    let checks = metric(&app, "armplan_plan_motion_checks_total").await - checks_before;
    eprintln!(
        "a_dropped_request_stops_its_work: stopped {stopped_after:?} after the drop; {ran} of {N} \
         queries ran ({checks} motion checks; undisturbed: {} of them)",
        checks_per_query * N as f64
    );
    assert!(
        ran < (N / 4) as f64,
        "{ran} of {N} queries ran: the batch went on after its client had gone"
    );
    // Nothing more is computed later.
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(
        metric(&app, "armplan_plan_motion_checks_total").await - checks_before,
        checks
    );
}

/// Issue 13.11: a `no_path` answer and `/metrics` name the same method, the outcome's
/// (the metrics said `method="none"` for every `no_path`, whatever the answer said).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_no_path_answer_and_the_metrics_name_the_same_method() {
    let (app, state) = service(config(None));
    let id = call(&app, "POST", "/v1/scenes", Some(&walled_scene()))
        .await
        .body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
    let q = hard_queries(&app, &id, 1).await;
    let body = json!({"scene_id": id, "start": q[0]["start"], "goal": q[0]["goal"],
                      "options": {"timeout_ms": 10000}});
    let r = call(&app, "POST", "/v1/plan", Some(&body)).await;
    assert_eq!(r.body["status"], "no_path", "{:?}", r.body);
    assert_eq!(r.body["method"], "local", "{:?}", r.body);
    let label = "armplan_plans_total{status=\"no_path\",method=\"local\"}";
    assert_eq!(metric(&app, label).await, 1.0);
}

/// The URDF bounds are flags (`--max-urdf-bytes`, `--max-robot-links`,
/// `--max-robot-shapes`, `--max-robot-mesh-triangles`): past them a robot is
/// `422 limit_exceeded` naming the document or the mesh, wherever a robot is accepted.
#[tokio::test]
async fn urdf_robots_past_the_limits_are_refused() {
    use armplan_testkit::urdf::PANDA_URDF;
    use base64::Engine as _;
    let small = |limits: Limits| {
        service(Config {
            limits,
            ..config(None)
        })
        .0
    };
    let panda = json!({"robot": {"urdf": PANDA_URDF}});
    let cases = [
        (
            Limits {
                robot_links: 5,
                ..Limits::default()
            },
            "links",
        ),
        (
            Limits {
                robot_shapes: 10,
                ..Limits::default()
            },
            "collision geometries",
        ),
        (
            Limits {
                urdf_bytes: 1000,
                ..Limits::default()
            },
            "bytes",
        ),
    ];
    for (limits, what) in cases {
        let app = small(limits);
        let r = call(&app, "POST", "/v1/scenes", Some(&panda)).await;
        assert_eq!(r.status, 422, "{what}: {:?}", r.body);
        assert_eq!(r.code(), "limit_exceeded", "{what}: {:?}", r.body);
        assert_eq!(r.field(), "robot.urdf", "{what}: {:?}", r.body);
        assert!(
            r.body["detail"].as_str().unwrap().contains(what),
            "{:?}",
            r.body
        );
        let fk = json!({"robot": panda["robot"], "joints": vec![0.0; 7]});
        let r = call(&app, "POST", "/v1/fk", Some(&fk)).await;
        assert_eq!(r.code(), "limit_exceeded", "{what}: {:?}", r.body);
        // The preset is the same document, embedded: not a request's, not limited.
        let r = call(
            &app,
            "POST",
            "/v1/fk",
            Some(&json!({"robot": "panda", "joints": vec![0.0; 7]})),
        )
        .await;
        assert_eq!(r.status, 200, "{:?}", r.body);
    }
    // A mesh file with more triangles than allowed.
    let obj: String = (0..6)
        .map(|i| format!("v {i} {} 1\n", i * i))
        .collect::<String>()
        + "f 1 2 3\nf 2 3 4\nf 3 4 5\nf 4 5 6\n";
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"><collision><geometry><mesh filename="m.obj"/></geometry></collision></link>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let robot = json!({"urdf": urdf, "meshes": {"m.obj": base64::engine::general_purpose::STANDARD.encode(obj)}});
    let app = small(Limits {
        robot_mesh_triangles: 3,
        ..Limits::default()
    });
    let r = call(&app, "POST", "/v1/scenes", Some(&json!({"robot": robot}))).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
    assert_eq!(r.code(), "limit_exceeded", "{:?}", r.body);
    assert_eq!(r.field(), "robot.meshes[\"m.obj\"]", "{:?}", r.body);
}
