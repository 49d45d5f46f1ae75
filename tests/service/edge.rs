//! The HTTP edge against the real `armplan` binary and real sockets: connection timeouts
//! and the connection cap under a 256-descriptor limit, the data directory's lock,
//! boolean environment variables, host names for `--listen`, and the log lines (one per
//! request; the data-directory warning before "listening"). And, in process: a handler's
//! panic answered inside the request middleware, the body's `Content-Length` refused
//! from the header, and the body-read deadline.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use armplan::config::{Config, HttpLimits, Limits};
use axum::Router;
use axum::routing::get;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::common::*;

/// A real `armplan serve` process, its stderr in a file.
struct Proc {
    child: Child,
    addr: SocketAddr,
    log: PathBuf,
}

impl Proc {
    /// `armplan serve --listen 127.0.0.1:0 ARGS` (under `prlimit --nofile=N` when given),
    /// waiting for its "listening" line.
    fn start(log: &Path, args: &[&str], envs: &[(&str, &str)], nofile: Option<u32>) -> Self {
        let mut child = spawn(log, args, envs, nofile);
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let text = std::fs::read_to_string(log).unwrap_or_default();
            if let Some(addr) = listening_addr(&text) {
                return Self {
                    child,
                    addr,
                    log: log.to_owned(),
                };
            }
            if let Ok(Some(status)) = child.try_wait() {
                panic!("the server exited ({status}) instead of starting: {text}");
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!("the server did not start: {text}");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Descriptors the process has open.
    fn fds(&self) -> usize {
        std::fs::read_dir(format!("/proc/{}/fd", self.child.id()))
            .unwrap()
            .count()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn spawn(log: &Path, args: &[&str], envs: &[(&str, &str)], nofile: Option<u32>) -> Child {
    let file = std::fs::File::create(log).unwrap();
    let bin = env!("CARGO_BIN_EXE_armplan");
    let mut cmd = match nofile {
        Some(n) => {
            let mut c = Command::new("prlimit");
            c.arg(format!("--nofile={n}")).arg("--").arg(bin);
            c
        }
        None => Command::new(bin),
    };
    cmd.arg("serve")
        .args(["--listen", "127.0.0.1:0"])
        .args(args)
        .env_remove("RUST_LOG")
        .env_remove("ARMPLAN_NO_STORE")
        .envs(envs.iter().copied())
        .stdout(Stdio::null())
        .stderr(Stdio::from(file))
        .spawn()
        .unwrap()
}

/// The address of the "armplan listening" line, JSON (`"listen"`) or text (`listen=`).
fn listening_addr(log: &str) -> Option<SocketAddr> {
    let line = log.lines().find(|l| l.contains("armplan listening"))?;
    if let Ok(v) = serde_json::from_str::<Value>(line) {
        return v["listen"].as_str()?.parse().ok();
    }
    line.split_whitespace()
        .find_map(|w| w.strip_prefix("listen="))?
        .parse()
        .ok()
}

/// The JSON log lines of `log`.
fn json_lines(log: &str) -> Vec<Value> {
    log.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// Reads until the peer closes (or `within` passes: `None`); what was read.
async fn read_until_closed(
    stream: &mut (impl AsyncReadExt + Unpin),
    within: Duration,
) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    match tokio::time::timeout(within, stream.read_to_end(&mut out)).await {
        Ok(_) => Some(out),
        Err(_) => None,
    }
}

/// `GET /healthz` on a fresh connection: the status and how long it took.
async fn healthz(addr: SocketAddr) -> (u16, Duration) {
    let started = Instant::now();
    let (status, _) =
        tokio::time::timeout(Duration::from_secs(5), http(addr, "GET", "/healthz", None))
            .await
            .expect("/healthz answers");
    (status, started.elapsed())
}

/// 50 slow-header connections (a header byte every 100 ms, never done), then 300 idle
/// ones, against a server limited to 256 descriptors with `flags`; the handles.
async fn flood(addr: SocketAddr) -> (Vec<tokio::task::JoinHandle<()>>, Vec<TcpStream>) {
    let mut slow = Vec::new();
    for _ in 0..50 {
        let stream = TcpStream::connect(addr).await.unwrap();
        slow.push(tokio::spawn(async move {
            let (mut read, mut write) = stream.into_split();
            let trickle = async {
                if write
                    .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
                    .await
                    .is_err()
                {
                    return;
                }
                loop {
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    if write.write_all(b"X").await.is_err() {
                        return;
                    }
                }
            };
            tokio::select! {
                () = trickle => {}
                _ = read_until_closed(&mut read, Duration::from_secs(60)) => {}
            }
        }));
    }
    let mut idle = Vec::new();
    for _ in 0..300 {
        idle.push(TcpStream::connect(addr).await.unwrap());
    }
    (slow, idle)
}

/// Every idle socket is closed by the server (after its `503`, for those refused) within
/// `within`; the number that got a `503 overloaded` problem.
async fn all_closed(idle: Vec<TcpStream>, within: Duration) -> usize {
    let reads = idle
        .into_iter()
        .map(|mut s| tokio::spawn(async move { read_until_closed(&mut s, within).await }));
    let mut refused = 0;
    for r in reads {
        let bytes = r
            .await
            .unwrap()
            .expect("the server closed the idle connection");
        if !bytes.is_empty() {
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.starts_with("HTTP/1.1 503 "), "{text}");
            assert!(text.contains("\"code\":\"overloaded\""), "{text}");
            refused += 1;
        }
    }
    refused
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_and_slow_header_connections_time_out_under_a_descriptor_limit() {
    let dir = tempfile::tempdir().unwrap();
    let timeouts = ["--header-timeout-ms", "1000", "--keep-alive-ms", "2000"];
    // 1. With a cap under the descriptor limit: the excess is refused at once (503),
    //    the rest time out; nothing is left open.
    let log = dir.path().join("capped.log");
    let mut args = vec![
        "--no-store",
        "--log-format",
        "json",
        "--max-connections",
        "200",
    ];
    args.extend(timeouts);
    let server = Proc::start(&log, &args, &[], Some(256));
    assert_eq!(healthz(server.addr).await.0, 200);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let baseline = server.fds();
    let started = Instant::now();
    let (slow, idle) = flood(server.addr).await;
    // The cap is full: a new connection is refused cleanly, at once.
    let (status, took) = healthz(server.addr).await;
    assert_eq!(status, 503, "over the cap");
    assert!(took < Duration::from_secs(1), "{took:?}");
    let refused = all_closed(idle, Duration::from_secs(10)).await;
    for s in slow {
        tokio::time::timeout(Duration::from_secs(10), s)
            .await
            .expect("a slow header is cut off by the header timeout")
            .unwrap();
    }
    eprintln!(
        "capped: {refused} of 300 idle refused; all closed after {:?}",
        started.elapsed()
    );
    assert!((150..=300).contains(&refused), "{refused}");
    let (status, took) = healthz(server.addr).await;
    assert_eq!(status, 200);
    assert!(took < Duration::from_millis(100), "/healthz took {took:?}");
    tokio::time::sleep(Duration::from_millis(200)).await;
    let after = server.fds();
    assert!(
        after <= baseline + 2,
        "descriptors: {baseline} before, {after} after"
    );
    drop(server);

    // 2. With the default cap (1024) over the descriptor limit: accepts fail (EMFILE),
    //    back off without flooding the log, and recover once the timeouts free
    //    descriptors.
    let log = dir.path().join("uncapped.log");
    let mut args = vec!["--no-store", "--log-format", "json"];
    args.extend(timeouts);
    let server = Proc::start(&log, &args, &[], Some(256));
    assert_eq!(healthz(server.addr).await.0, 200);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let baseline = server.fds();
    let started = Instant::now();
    let (slow, idle) = flood(server.addr).await;
    let refused = all_closed(idle, Duration::from_secs(20)).await;
    assert_eq!(refused, 0, "under the cap nothing is refused");
    for s in slow {
        tokio::time::timeout(Duration::from_secs(20), s)
            .await
            .expect("a slow header is cut off")
            .unwrap();
    }
    eprintln!("uncapped: all closed after {:?}", started.elapsed());
    let (status, took) = healthz(server.addr).await;
    assert_eq!(status, 200);
    assert!(took < Duration::from_millis(100), "/healthz took {took:?}");
    tokio::time::sleep(Duration::from_millis(200)).await;
    let after = server.fds();
    assert!(
        after <= baseline + 2,
        "descriptors: {baseline} before, {after} after"
    );
    let log = server.log();
    let accept_errors = log.matches("cannot accept connections").count();
    eprintln!("uncapped: {accept_errors} accept-error log lines");
    assert!(
        accept_errors <= 2,
        "the accept errors are rate-limited: {log}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_server_on_the_same_data_directory_exits_and_deletes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let data_arg = data.to_str().unwrap();
    let first = Proc::start(
        &dir.path().join("first.log"),
        &["--data-dir", data_arg],
        &[],
        None,
    );
    // A write of the first server's in progress (a temporary file as the store names it).
    let tmp = data.join(".0123456789abcdef0123456789abcdef.roadmap.tmp-1-1");
    assert!(armplan::store::is_temporary(
        tmp.file_name().unwrap().to_str().unwrap()
    ));
    std::fs::write(&tmp, b"half a roadmap").unwrap();
    let log = dir.path().join("second.log");
    let mut second = spawn(&log, &["--data-dir", data_arg], &[], None);
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(status) = second.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = second.kill();
            let _ = second.wait();
            panic!(
                "the second server did not exit: {}",
                std::fs::read_to_string(&log).unwrap()
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(!status.success(), "{text}");
    assert!(
        text.contains("another armplan process is serving the data directory"),
        "{text}"
    );
    assert!(!text.contains("armplan listening"), "{text}");
    assert!(
        tmp.exists(),
        "the first server's temporary file is still there"
    );
    // The first one serves on.
    assert_eq!(healthz(first.addr).await.0, 200);
    drop(first);
    // Its lock is gone with it: a new server starts (and cleans the stale file up).
    let third = Proc::start(
        &dir.path().join("third.log"),
        &["--data-dir", data_arg],
        &[],
        None,
    );
    assert!(!tmp.exists());
    drop(third);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn boolean_variables_take_the_usual_spellings() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (value, memory_only)) in [
        ("1", true),
        ("yes", true),
        ("TRUE", true),
        ("on", true),
        ("0", false),
        ("no", false),
        ("False", false),
        ("OFF", false),
    ]
    .into_iter()
    .enumerate()
    {
        let data = dir.path().join(format!("data-{i}"));
        let log = dir.path().join(format!("{i}.log"));
        let server = Proc::start(
            &log,
            &["--log-format", "json", "--data-dir", data.to_str().unwrap()],
            &[("ARMPLAN_NO_STORE", value)],
            None,
        );
        let lines = json_lines(&server.log());
        let up = lines
            .iter()
            .find(|l| {
                l["fields"]["message"] == "armplan listening" || l["message"] == "armplan listening"
            })
            .unwrap();
        let expected = if memory_only {
            "none (memory only)".to_owned()
        } else {
            data.display().to_string()
        };
        assert_eq!(up["data_dir"], expected, "ARMPLAN_NO_STORE={value}");
        assert_eq!(data.exists(), !memory_only, "ARMPLAN_NO_STORE={value}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn listen_takes_a_host_name() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("server.log");
    let file = std::fs::File::create(&log).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_armplan"))
        .args([
            "serve",
            "--listen",
            "localhost:0",
            "--no-store",
            "--log-format",
            "json",
        ])
        .env_remove("RUST_LOG")
        .stderr(Stdio::from(file))
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let addr = loop {
        if let Some(a) = listening_addr(&std::fs::read_to_string(&log).unwrap()) {
            break a;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "exited: {}",
            std::fs::read_to_string(&log).unwrap()
        );
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(addr.ip().is_loopback(), "{addr}");
    assert_eq!(healthz(addr).await.0, 200);
    let _ = child.kill();
    let _ = child.wait();
    // A malformed address is refused when the flags are read, naming the form.
    let out = Command::new(env!("CARGO_BIN_EXE_armplan"))
        .args(["serve", "--listen", "localhost"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("HOST:PORT"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_plain_log_line_per_request_and_warnings_before_listening() {
    let dir = tempfile::tempdir().unwrap();
    // A data directory that cannot be created (under a regular file): a warning at start.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"").unwrap();
    let data = blocker.join("data");
    let log = dir.path().join("text.log");
    let server = Proc::start(&log, &["--data-dir", data.to_str().unwrap()], &[], None);
    let (status, _) = http(server.addr, "GET", "/healthz", None).await;
    assert_eq!(status, 200);
    let id = "0123456789abcdef0123456789abcdef";
    let (status, _) = http(server.addr, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(status, 404);
    let deadline = Instant::now() + Duration::from_secs(5);
    let text = loop {
        let text = server.log();
        if text.matches(" request ").count() >= 2 || Instant::now() > deadline {
            break text;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    let warning = text
        .find("cannot create the data directory")
        .unwrap_or_else(|| panic!("{text}"));
    let listening = text.find("armplan listening").unwrap();
    assert!(warning < listening, "the warning comes first: {text}");
    assert!(!text.contains("Some("), "plain values: {text}");
    let requests: Vec<&str> = text.lines().filter(|l| l.contains(" request ")).collect();
    assert_eq!(requests.len(), 2, "{text}");
    assert!(requests[0].contains(" INFO "), "{text}");
    assert!(
        requests[0].contains("method=GET route=/healthz status=200 duration_ms="),
        "{text}"
    );
    assert!(requests[0].contains("request_id="), "{text}");
    assert!(
        requests[1].contains("method=GET route=/v1/scenes/{scene_id} status=404"),
        "{text}"
    );
    assert!(
        !requests[1].contains(id),
        "the route pattern, not the path: {text}"
    );
    drop(server);

    // JSON lines carry the same fields, flat.
    let log = dir.path().join("json.log");
    let server = Proc::start(&log, &["--no-store", "--log-format", "json"], &[], None);
    let mut stream = TcpStream::connect(server.addr).await.unwrap();
    stream
        .write_all(b"GET /readyz HTTP/1.1\r\nHost: x\r\nx-request-id: edge-42\r\nConnection: close\r\n\r\n")
        .await
        .unwrap();
    read_until_closed(&mut stream, Duration::from_secs(5))
        .await
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    let line = loop {
        if let Some(l) = json_lines(&server.log())
            .into_iter()
            .find(|l| l["request_id"] == "edge-42")
        {
            break l;
        }
        assert!(Instant::now() < deadline, "{}", server.log());
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    assert_eq!(line["level"], "INFO", "{line}");
    assert_eq!(line["method"], "GET", "{line}");
    assert_eq!(line["route"], "/readyz", "{line}");
    assert_eq!(line["status"], 200, "{line}");
    assert!(line["duration_ms"].as_f64().unwrap() >= 0.0, "{line}");
    let up = json_lines(&server.log())
        .into_iter()
        .find(|l| l["message"] == "armplan listening")
        .unwrap();
    assert_eq!(up["data_dir"], "none (memory only)");
}

/// A log writer into memory.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl std::io::Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[tokio::test]
async fn a_handler_panic_is_answered_inside_the_request_middleware() {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .json()
        .flatten_event(true)
        .with_writer(move || writer.clone())
        .finish();
    // This test's thread (a current-thread runtime) logs to `captured`.
    let _guard = tracing::subscriber::set_default(subscriber);
    let state = armplan::AppState::new(config(None));
    let routes = Router::<armplan::AppState>::new().route(
        "/boom",
        get(|| async {
            if std::hint::black_box(true) {
                panic!("boom for the test");
            }
            "unreachable"
        }),
    );
    let app = armplan::routes::layered(routes, state.clone());
    let req = axum::http::Request::get("/boom")
        .header("x-request-id", "panic-1")
        .body(axum::body::Body::empty())
        .unwrap();
    let r = send(&app, req).await;
    assert_eq!(r.status, 500);
    assert_eq!(r.code(), "internal");
    assert_eq!(r.headers["content-type"], "application/problem+json");
    assert_eq!(r.headers["x-request-id"], "panic-1", "the id is echoed");
    assert!(
        !r.body["detail"].as_str().unwrap().contains("boom"),
        "not sent"
    );
    assert!(
        state.metrics().render().contains(
            "armplan_http_requests_total{route=\"/boom\",method=\"GET\",status=\"500\"} 1"
        ),
        "counted"
    );
    let log = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    let lines = json_lines(&log);
    let error = lines
        .iter()
        .find(|l| l["level"] == "ERROR")
        .unwrap_or_else(|| panic!("{log}"));
    assert!(
        error["cause"]
            .as_str()
            .unwrap()
            .contains("boom for the test"),
        "{log}"
    );
    assert_eq!(
        error["span"]["id"], "panic-1",
        "logged in the request's span: {log}"
    );
    let request = lines
        .iter()
        .find(|l| l["message"] == "request")
        .unwrap_or_else(|| panic!("{log}"));
    assert_eq!(request["status"], 500, "{log}");
    assert_eq!(request["request_id"], "panic-1", "{log}");
}

/// The service in process on a loopback socket with `config`; its address.
async fn serve(config: Config) -> SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let state = armplan::AppState::new(config);
    tokio::spawn(armplan::serve(listener, state, std::future::pending()));
    addr
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_content_length_over_the_limit_is_refused_before_the_body() {
    let addr = serve(Config {
        limits: Limits {
            body_bytes: 1024,
            ..Limits::default()
        },
        ..config(None)
    })
    .await;
    let mut stream = TcpStream::connect(addr).await.unwrap();
    // Only the head: the body never comes.
    stream
        .write_all(
            b"POST /v1/fk HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\
              Content-Length: 100000000\r\n\r\n",
        )
        .await
        .unwrap();
    let answer = read_until_closed(&mut stream, Duration::from_secs(5))
        .await
        .expect("answered and closed without waiting for the body");
    let text = String::from_utf8_lossy(&answer);
    assert!(text.starts_with("HTTP/1.1 413 "), "{text}");
    assert!(text.contains("\"code\":\"body_too_large\""), "{text}");
    assert!(text.contains("1024 bytes"), "{text}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_that_does_not_arrive_in_time_is_408_and_the_connection_closes() {
    let addr = serve(Config {
        http: HttpLimits {
            body_read: Duration::from_millis(300),
            ..HttpLimits::default()
        },
        ..config(None)
    })
    .await;
    let mut stream = TcpStream::connect(addr).await.unwrap();
    let started = Instant::now();
    stream
        .write_all(
            b"POST /v1/fk HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\
              Content-Length: 100\r\n\r\n{\"robot\":",
        )
        .await
        .unwrap();
    let answer = read_until_closed(&mut stream, Duration::from_secs(5))
        .await
        .expect("answered and closed");
    let took = started.elapsed();
    let text = String::from_utf8_lossy(&answer);
    assert!(text.starts_with("HTTP/1.1 408 "), "{text}");
    assert!(text.contains("\"code\":\"request_timeout\""), "{text}");
    assert!(took >= Duration::from_millis(250), "{took:?}");
    // A body that arrives in time is answered as usual.
    let (status, body) = http(
        addr,
        "POST",
        "/v1/fk",
        Some(&json!({"robot": "pi-5dof", "joints": [0, 1, 0, 0, 0]})),
    )
    .await;
    assert_eq!(status, 200, "{body}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keep_alive_idle_and_header_timeouts_in_process() {
    let addr = serve(Config {
        http: HttpLimits {
            header_read: Duration::from_millis(300),
            keep_alive: Duration::from_millis(600),
            ..HttpLimits::default()
        },
        ..config(None)
    })
    .await;
    // Idle from the accept: closed after the keep-alive timeout, not the header one.
    let started = Instant::now();
    let mut idle = TcpStream::connect(addr).await.unwrap();
    let out = read_until_closed(&mut idle, Duration::from_secs(5))
        .await
        .unwrap();
    assert!(out.is_empty());
    let took = started.elapsed();
    assert!(
        (Duration::from_millis(550)..Duration::from_secs(3)).contains(&took),
        "{took:?}"
    );
    // A keep-alive connection answers, then idles out the same way.
    let mut kept = TcpStream::connect(addr).await.unwrap();
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        .await
        .unwrap();
    let started = Instant::now();
    let out = read_until_closed(&mut kept, Duration::from_secs(5))
        .await
        .unwrap();
    assert!(String::from_utf8_lossy(&out).starts_with("HTTP/1.1 200 "));
    assert!(started.elapsed() >= Duration::from_millis(500));
    // A trickled head is cut off by the header timeout, counted from its first byte.
    let mut slow = TcpStream::connect(addr).await.unwrap();
    let started = Instant::now();
    slow.write_all(b"GET /healthz HTTP/1.1\r\n").await.unwrap();
    let mut cut = false;
    for _ in 0..40 {
        tokio::time::sleep(Duration::from_millis(50)).await;
        if slow.write_all(b"X").await.is_err() {
            cut = true;
            break;
        }
    }
    let took = started.elapsed();
    let _ = read_until_closed(&mut slow, Duration::from_secs(2)).await;
    assert!(cut, "the trickled head was cut off");
    assert!(took < Duration::from_millis(1500), "{took:?}");
    // A request in progress is not cut off by either.
    let (status, body) = http(
        addr,
        "POST",
        "/v1/plan",
        Some(&plan_body(&paper(SMALL), &paper_start(), &paper_goal())),
    )
    .await;
    assert_eq!(status, 200, "{body}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_over_the_cap_get_503_and_the_others_are_served() {
    let addr = serve(Config {
        http: HttpLimits {
            max_connections: 2,
            ..HttpLimits::default()
        },
        ..config(None)
    })
    .await;
    let mut first = TcpStream::connect(addr).await.unwrap();
    let _second = TcpStream::connect(addr).await.unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    let (status, body) = http(addr, "GET", "/healthz", None).await;
    assert_eq!(status, 503, "{body}");
    let problem: Value = serde_json::from_str(&body).unwrap();
    assert_eq!(problem["code"], "overloaded");
    assert!(problem["retry_after_s"].is_u64());
    // The open ones are served.
    first
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        .await
        .unwrap();
    let out = read_until_closed(&mut first, Duration::from_secs(5))
        .await
        .unwrap();
    assert!(String::from_utf8_lossy(&out).starts_with("HTTP/1.1 200 "));
    // Its slot is free again.
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(http(addr, "GET", "/healthz", None).await.0, 200);
}

/// Issue 13 follow-up: a client that asks and never reads held its connection for ever
/// (the write blocks, the connection is busy, no deadline applied). A write that makes
/// no progress for `write_stall` now closes the connection.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_never_reads_is_disconnected_after_the_write_stall_timeout() {
    let addr = serve(Config {
        http: HttpLimits {
            write_stall: Duration::from_millis(500),
            ..HttpLimits::default()
        },
        ..config(None)
    })
    .await;
    // The viewer's script: the largest answer the service has without a build.
    let (_, page) = http(addr, "GET", "/", None).await;
    let asset = page
        .split('"')
        .find(|s| s.starts_with("/assets/") && s.ends_with(".js"))
        .expect("the page names its script")
        .to_owned();
    let (status, script) = http(addr, "GET", &asset, None).await;
    assert_eq!(status, 200);
    const ASKED: usize = 40;
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    let mut stream = socket.connect(addr).await.unwrap();
    let request = format!("GET {asset} HTTP/1.1\r\nHost: x\r\n\r\n");
    stream
        .write_all(request.repeat(ASKED).as_bytes())
        .await
        .unwrap();
    // Not reading: the server's write stalls once the socket buffers are full.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let started = Instant::now();
    let got = read_until_closed(&mut stream, Duration::from_secs(20)).await;
    let got = got.expect("the server closed the connection");
    assert!(
        got.len() < ASKED * script.len() / 2,
        "{} of {} bytes sent: the server waited for the reader",
        got.len(),
        ASKED * script.len()
    );
    assert!(started.elapsed() < Duration::from_secs(10));
    assert_eq!(healthz(addr).await.0, 200);
}
