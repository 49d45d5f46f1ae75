//! Build budgets: the cost estimate that refuses what cannot finish, the lanes that keep
//! small builds out from behind large ones.

use std::time::{Duration, Instant};

use serde_json::json;

use crate::common::*;

/// Regression (issue: no build deadline): `samples: 10000` (within the default limit)
/// cost 136 s and 2.8 GB from one 60-byte request, and a 20,000-triangle mesh scene held
/// the build slot for 223 s. Both are refused before any work, naming the estimate.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_build_estimated_past_the_budget_is_refused_before_any_work() {
    let (app, state) = service(config(None));
    let started = Instant::now();
    let r = call(&app, "POST", "/v1/scenes", Some(&paper(10_000))).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
    assert_eq!(r.code(), "limit_exceeded");
    assert_eq!(r.field(), "roadmap.samples");
    let detail = r.body["detail"].as_str().unwrap();
    assert!(
        detail.contains("estimated at") && detail.contains("120000 ms"),
        "{detail}"
    );
    // The same scene inline in a plan: the field sits under `scene`.
    let r = call(
        &app,
        "POST",
        "/v1/plan",
        Some(&plan_body(&paper(10_000), &paper_start(), &paper_goal())),
    )
    .await;
    assert_eq!(
        (r.status.as_u16(), r.field()),
        (422, "scene.roadmap.samples")
    );
    // A 19,800-triangle mesh: a flat grid of 101 x 100 vertices away from the arm.
    let (nx, ny) = (101usize, 100usize);
    let vertices: Vec<_> = (0..ny)
        .flat_map(|j| {
            (0..nx).map(move |i| json!([-40.0 + 0.1 * i as f64, -40.0 + 0.1 * j as f64, 0.0]))
        })
        .collect();
    let triangles: Vec<_> = (0..ny - 1)
        .flat_map(|j| {
            (0..nx - 1).flat_map(move |i| {
                let v = j * nx + i;
                [
                    json!([v, v + 1, v + nx]),
                    json!([v + 1, v + nx + 1, v + nx]),
                ]
            })
        })
        .collect();
    assert_eq!(triangles.len(), 19_800);
    let mesh = json!({"robot": "pi-5dof",
        "obstacles": [{"type": "mesh", "vertices": vertices, "triangles": triangles}]});
    let r = call(&app, "POST", "/v1/scenes", Some(&mesh)).await;
    assert_eq!(r.status, 422, "{:?}", r.body);
    assert_eq!((r.code(), r.field()), ("limit_exceeded", "obstacles"));
    assert!(started.elapsed() < Duration::from_secs(10));
    assert_eq!(state.scenes().builds_pending(), 0, "no build was started");
    assert_eq!(state.builds_completed(), 0);
}

/// Regression (issue: one large build starves small ones): a small scene posted after a
/// large one waited for the only build slot (past 30 s: `503`). Small builds have a lane
/// of their own: the small scene is ready while the large one still builds.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_small_build_is_not_held_up_by_a_large_one() {
    let (app, state) = service(config(None));
    let large = call(&app, "POST", "/v1/scenes", Some(&paper(3_000))).await;
    assert_eq!(large.status, 202, "{:?}", large.body);
    let large_id = large.body["scene_id"].as_str().unwrap().to_owned();
    let deadline = Instant::now() + Duration::from_secs(30);
    while state.scenes().builds_running() == 0 {
        assert!(Instant::now() < deadline, "the large build never started");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let small = call(&app, "POST", "/v1/scenes", Some(&paper(SMALL))).await;
    assert_eq!(small.status, 202, "{:?}", small.body);
    let small_id = small.body["scene_id"].as_str().unwrap().to_owned();
    let status = |id: &str| {
        let (app, uri) = (app.clone(), format!("/v1/scenes/{id}"));
        async move { call(&app, "GET", &uri, None).await.body["status"].clone() }
    };
    let deadline = Instant::now() + Duration::from_secs(60);
    while status(&small_id).await != "ready" {
        assert!(Instant::now() < deadline, "the small scene never got ready");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(
        status(&large_id).await,
        "building",
        "the small build ran beside the large one, not after it"
    );
    let r = call(&app, "DELETE", &format!("/v1/scenes/{large_id}"), None).await;
    assert_eq!(r.status, 204);
    assert!(state.scenes().flush(Duration::from_secs(60)).await);
}
