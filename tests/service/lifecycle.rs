//! Over a real socket: a smoke test, and graceful shutdown finishing a request in flight.

use std::net::SocketAddr;
use std::time::Duration;

use serde_json::Value;

use crate::common::*;

async fn start(
    state: armplan::AppState,
) -> (
    SocketAddr,
    tokio::sync::oneshot::Sender<()>,
    tokio::task::JoinHandle<std::io::Result<()>>,
) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(armplan::serve(listener, state, async {
        let _ = rx.await;
    }));
    (addr, tx, server)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn smoke_over_a_real_socket() {
    let dir = tempfile::tempdir().unwrap();
    let (addr, stop, server) = start(armplan::AppState::new(config(Some(dir.path())))).await;
    let (status, body) = http(addr, "GET", "/healthz", None).await;
    assert_eq!((status, body.as_str()), (200, r#"{"status":"ok"}"#));
    let scene = paper(SMALL);
    let (status, body) = http(
        addr,
        "POST",
        "/v1/plan",
        Some(&plan_body(&scene, &paper_start(), &paper_goal())),
    )
    .await;
    assert_eq!(status, 200, "{body}");
    let answer: Value = serde_json::from_str(&body).unwrap();
    check_path(&scene, &answer["path"]);
    let (status, body) = http(addr, "GET", "/metrics", None).await;
    assert_eq!(status, 200);
    assert!(body.contains("armplan_plans_total{status=\"found\""));
    stop.send(()).unwrap();
    tokio::time::timeout(Duration::from_secs(30), server)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_finishes_the_request_in_flight() {
    let state = armplan::AppState::new(config(None));
    let (addr, stop, server) = start(state.clone()).await;
    // A plan whose scene must be built first: in flight for a while.
    let scene = paper(1000);
    let body = plan_body(&scene, &paper_start(), &paper_goal());
    let client = tokio::spawn(async move { http(addr, "POST", "/v1/plan", Some(&body)).await });
    // Shut down once the build is under way.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    while state.scenes().builds_running() == 0 {
        assert!(
            tokio::time::Instant::now() < deadline,
            "the build never started"
        );
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    stop.send(()).unwrap();
    let (status, body) = tokio::time::timeout(Duration::from_secs(60), client)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(status, 200, "{body}");
    let answer: Value = serde_json::from_str(&body).unwrap();
    assert_eq!(answer["status"], "found");
    check_path(&scene, &answer["path"]);
    tokio::time::timeout(Duration::from_secs(30), server)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
    assert!(state.shutting_down());
    // The listener is closed.
    assert!(tokio::net::TcpStream::connect(addr).await.is_err());
}
