//! Faults: the server killed (`kill -9`, a real `armplan` process) while it writes a
//! roadmap, a full disk, a read-only data directory and store writes failing with EROFS
//! and EACCES while the server runs, and a panic inside a build.
//!
//! The tests that mount a tmpfs need root: they are `#[ignore]`d with that reason, so a
//! plain `cargo test` lists them as not run, and `scripts/test.sh` (CI, root) runs them
//! with `--ignored`, where a missing precondition (no root, no `mount`) fails the test.

use std::io::Read;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use armplan::config::{Config, Faults};
use serde_json::{Value, json};

use crate::common::*;

/// A real `armplan serve` process on a free loopback port, its log in a file.
struct Server {
    child: Child,
    addr: SocketAddr,
    log: PathBuf,
}

impl Server {
    fn start(data: &Path, log: &Path, extra: &[&str]) -> Self {
        Self::spawn(Some(data), log, extra, &[])
    }

    /// `armplan serve` over `data` (none: `--no-store`) with `extra` flags and `envs`.
    fn spawn(data: Option<&Path>, log: &Path, extra: &[&str], envs: &[(&str, &str)]) -> Self {
        Self::spawn_with(
            Command::new(env!("CARGO_BIN_EXE_armplan")),
            data,
            log,
            extra,
            envs,
        )
    }

    /// As [`Server::spawn`], running `cmd` (the binary, or a wrapper of it).
    fn spawn_with(
        mut cmd: Command,
        data: Option<&Path>,
        log: &Path,
        extra: &[&str],
        envs: &[(&str, &str)],
    ) -> Self {
        let file = std::fs::File::create(log).unwrap();
        cmd.arg("serve")
            .args(["--listen", "127.0.0.1:0", "--log-format", "json"]);
        match data {
            Some(d) => cmd.arg("--data-dir").arg(d),
            None => cmd.arg("--no-store"),
        };
        let child = cmd
            .args(extra)
            .envs(envs.iter().copied())
            .env_remove("RUST_LOG")
            .stdout(Stdio::null())
            .stderr(Stdio::from(file))
            .spawn()
            .unwrap();
        // Owned at once, so that a failed start still kills and reaps it (`Drop`).
        let mut server = Self {
            child,
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            log: log.to_owned(),
        };
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let text = std::fs::read_to_string(log).unwrap_or_default();
            if let Some(addr) = text
                .lines()
                .filter(|l| l.contains("armplan listening"))
                .find_map(|l| serde_json::from_str::<Value>(l).ok())
                .and_then(|v| v["listen"].as_str().map(str::to_owned))
            {
                server.addr = addr.parse().unwrap();
                return server;
            }
            assert!(
                Instant::now() < deadline,
                "the server did not start: {text}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    async fn call(&self, method: &str, path: &str, body: Option<&Value>) -> (u16, Value) {
        let (status, text) = http(self.addr, method, path, body).await;
        (status, serde_json::from_str(&text).unwrap_or(Value::Null))
    }

    fn log(&self) -> String {
        let mut s = String::new();
        std::fs::File::open(&self.log)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    }

    /// SIGKILL: no shutdown, no flush.
    fn kill(mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }

    /// SIGTERM, and the exit status.
    fn stop(mut self) -> std::process::ExitStatus {
        Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        self.child.wait().unwrap()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Waits until scene `id` is ready with its tables (computed in the background after it
/// is ready, and only then stored).
async fn wait_ready(server: &Server, id: &str) {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let (_, body) = server.call("GET", &format!("/v1/scenes/{id}"), None).await;
        if body["status"] == "ready" && body["stats"]["table_bytes"].as_u64() > Some(0) {
            return;
        }
        assert!(Instant::now() < deadline, "{id} never became ready");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// The id the server gives `scene` (from a `POST /v1/scenes`, which is idempotent).
async fn stored_id(server: &Server, scene: &Value) -> String {
    let (status, body) = server.call("POST", "/v1/scenes", Some(scene)).await;
    assert!(status == 200 || status == 202, "{body}");
    body["scene_id"].as_str().unwrap().to_owned()
}

/// `armplan_store_errors_total` from `/metrics`.
async fn store_errors(server: &Server) -> f64 {
    let (_, metrics) = http(server.addr, "GET", "/metrics", None).await;
    metrics
        .lines()
        .find_map(|l| l.strip_prefix("armplan_store_errors_total "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no armplan_store_errors_total: {metrics}"))
}

/// Waits until the log has a line with every one of `needles`; the line.
async fn wait_log(server: &Server, needles: &[&str]) -> String {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(l) = server
            .log()
            .lines()
            .find(|l| needles.iter().all(|n| l.contains(n)))
        {
            return l.to_owned();
        }
        assert!(
            Instant::now() < deadline,
            "no log line with {needles:?}: {}",
            server.log()
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// A store write that fails while the server runs (`why` the cause the test set up):
/// the plan is answered from memory, the failure is logged with `read_only` and counted,
/// no temporary file is left, and the store stops trying (the next build writes nothing).
async fn a_failing_write_is_served_from_memory(server: &Server, data: &Path, scene: &Value) {
    let before = store_errors(server).await;
    let body = plan_body(scene, &paper_start(), &paper_goal());
    let (status, answer) = server.call("POST", "/v1/plan", Some(&body)).await;
    assert_eq!(
        (status, answer["cache"].as_str()),
        (200, Some("built")),
        "{answer}"
    );
    check_path(scene, &answer["path"]);
    let id = answer["scene_id"].as_str().unwrap().to_owned();
    let line = wait_log(server, &["could not store the roadmap", &id]).await;
    assert!(line.contains("\"read_only\":true"), "{line}");
    assert!(store_errors(server).await > before);
    let left = files(data);
    assert!(
        left.iter()
            .all(|f| !armplan::store::is_temporary(f) && !f.contains(&id)),
        "{left:?}"
    );
    let (_, again) = server.call("POST", "/v1/plan", Some(&body)).await;
    assert_eq!(again["cache"], "hit", "{again}");
    // Marked not writable: a second new scene is not even tried.
    let errors = store_errors(server).await;
    let other = paper(110);
    let (status, answer) = server
        .call(
            "POST",
            "/v1/plan",
            Some(&plan_body(&other, &paper_start(), &paper_goal())),
        )
        .await;
    assert_eq!(status, 200, "{answer}");
    let other_id = answer["scene_id"].as_str().unwrap().to_owned();
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(store_errors(server).await, errors, "no second failed write");
    assert!(!files(data).iter().any(|f| f.contains(&other_id)));
    let (status, _) = server.call("GET", "/healthz", None).await;
    assert_eq!(status, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_during_a_store_write_loses_no_other_roadmap() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let log = dir.path().join("server.log");
    let kept = paper(SMALL);
    // Large tables (1,500 samples x 2 sheets: 54 MB): the write takes a while.
    let big = paper(1500);
    let plan = |s: &Value| plan_body(s, &paper_start(), &paper_goal());
    let server = Server::start(&data, &log, &[]);
    let (status, body) = server.call("POST", "/v1/plan", Some(&plan(&kept))).await;
    assert_eq!(status, 200, "{body}");
    let kept_id = body["scene_id"].as_str().unwrap().to_owned();
    let (status, body) = server.call("POST", "/v1/scenes", Some(&big)).await;
    assert_eq!(status, 202, "{body}");
    let big_id = body["scene_id"].as_str().unwrap().to_owned();
    // Kill it the moment the big roadmap's temporary file appears: mid-write.
    let deadline = Instant::now() + Duration::from_secs(300);
    let tmp = loop {
        if let Some(f) = files(&data)
            .into_iter()
            .find(|f| armplan::store::is_temporary(f) && f.contains(&big_id))
        {
            break f;
        }
        assert!(Instant::now() < deadline, "no store write seen");
        std::thread::sleep(Duration::from_millis(1));
    };
    server.kill();
    let after_kill = files(&data);
    eprintln!("kill -9 during the write of {tmp}: left {after_kill:?}");
    assert!(
        after_kill.iter().any(|f| armplan::store::is_temporary(f)),
        "killed mid-write: {after_kill:?}"
    );
    assert!(
        !after_kill.contains(&format!("{big_id}.scene.json")),
        "the scene file marks a complete entry and is written last"
    );

    // Restart: the interrupted write is cleaned up and never read; the other roadmap
    // loads; the big scene rebuilds (by value) and is stored whole this time.
    let server = Server::start(&data, &log, &[]);
    assert!(
        files(&data)
            .iter()
            .all(|f| !armplan::store::is_temporary(f)),
        "stale temporary files were removed: {:?}",
        files(&data)
    );
    let by_id = json!({"scene_id": kept_id, "start": paper_start(), "goal": paper_goal()});
    let (status, body) = server.call("POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(
        (status, body["cache"].as_str()),
        (200, Some("loaded")),
        "{body}"
    );
    check_path(&kept, &body["path"]);
    let (status, body) = server.call("POST", "/v1/plan", Some(&plan(&big))).await;
    assert_eq!(status, 200, "{body}");
    assert!(
        ["built", "loaded"].contains(&body["cache"].as_str().unwrap()),
        "{body}"
    );
    check_path(&big, &body["path"]);
    wait_ready(&server, &big_id).await;
    assert!(server.stop().success(), "graceful stop");
    let stored = files(&data);
    assert!(
        stored.contains(&format!("{big_id}.scene.json")),
        "{stored:?}"
    );
    assert!(stored.contains(&format!("{kept_id}.roadmap")), "{stored:?}");
    // A third start loads both without a build.
    let server = Server::start(&data, &log, &[]);
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&big))).await;
    assert_eq!(body["cache"], "loaded", "{body}");
    let (_, body) = server.call("POST", "/v1/plan", Some(&by_id)).await;
    assert_eq!(body["cache"], "loaded", "{body}");
    assert!(!server.log().contains("\"level\":\"ERROR\""));
}

/// Why the tmpfs tests are ignored by default, and how they run.
const NEEDS_ROOT: &str = "needs root (mounts a tmpfs); scripts/test.sh runs it with --ignored";

/// A tmpfs of `size` mounted on a fresh directory (unmounted on drop).
///
/// # Panics
/// Where mounting is not allowed (not root, no `mount`): a test that needs it must not
/// pass without it.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: &Path, size: &str) -> Self {
        std::fs::create_dir_all(at).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .output();
        match out {
            Ok(o) if o.status.success() => Self(at.to_owned()),
            Ok(o) => panic!(
                "precondition missing: cannot mount a tmpfs ({NEEDS_ROOT}): {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => panic!("precondition missing: no `mount` ({NEEDS_ROOT}): {e}"),
        }
    }

    fn remount(&self, mode: &str) {
        assert!(
            Command::new("mount")
                .args(["-o", &format!("remount,{mode}")])
                .arg(&self.0)
                .status()
                .unwrap()
                .success(),
            "remount {mode}"
        );
    }

    fn remount_read_only(&self) {
        self.remount("ro");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs root (mounts a tmpfs); scripts/test.sh runs it with --ignored"]
async fn a_full_disk_degrades_to_memory_only() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    // 1 MiB: room for a small roadmap (~0.3 MB), not for the 300-sample one (~2.5 MB).
    let _fs = Tmpfs::mount(&data, "1m");
    let log = dir.path().join("server.log");
    let server = Server::start(&data, &log, &[]);
    let small = paper(100);
    let large = paper(SMALL);
    let plan = |s: &Value| plan_body(s, &paper_start(), &paper_goal());
    for (scene, round) in [(&small, 1), (&large, 1), (&large, 2)] {
        let (status, body) = server.call("POST", "/v1/plan", Some(&plan(scene))).await;
        assert_eq!(status, 200, "round {round}: {body}");
        check_path(scene, &body["path"]);
    }
    // Let the write of the large roadmap fail.
    let id = |s: &Value| {
        armplan::convert::scene(
            &serde_json::from_value(s.clone()).unwrap(),
            "",
            &armplan::config::Limits::default(),
            u64::MAX,
        )
        .unwrap()
        .scene
        .hash()
        .id()
    };
    let (small_id, large_id) = (id(&small), id(&large));
    let deadline = Instant::now() + Duration::from_secs(30);
    while !server.log().contains("could not store the roadmap") {
        assert!(Instant::now() < deadline, "no warning: {}", server.log());
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let (_, metrics) = http(server.addr, "GET", "/metrics", None).await;
    assert!(
        !metrics.contains("armplan_store_errors_total 0"),
        "{metrics}"
    );
    // Served from memory (a hit), the failed write cleaned up.
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&large))).await;
    assert_eq!(body["cache"], "hit");
    let stored = files(&data);
    assert!(
        stored.iter().all(|f| !armplan::store::is_temporary(f)),
        "{stored:?}"
    );
    assert!(
        stored.contains(&format!("{small_id}.roadmap")),
        "{stored:?}"
    );
    assert!(
        !stored.contains(&format!("{large_id}.scene.json")),
        "{stored:?}"
    );
    let (status, _) = server.call("GET", "/healthz", None).await;
    assert_eq!(status, 200);
    assert!(server.stop().success(), "graceful stop with a full disk");
    // Restart on the full disk: the small scene loads, the large one rebuilds.
    let server = Server::start(&data, &log, &[]);
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&small))).await;
    assert_eq!(body["cache"], "loaded", "{body}");
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&large))).await;
    assert_eq!(body["cache"], "built", "{body}");
    drop(server);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs root (mounts a tmpfs); scripts/test.sh runs it with --ignored"]
async fn a_read_only_data_dir_serves_stored_roadmaps_and_keeps_new_ones_in_memory() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let fs = Tmpfs::mount(&data, "16m");
    let log = dir.path().join("server.log");
    let stored = paper(100);
    let fresh = paper(120);
    let plan = |s: &Value| plan_body(s, &paper_start(), &paper_goal());
    {
        let server = Server::start(&data, &log, &[]);
        let (status, _) = server.call("POST", "/v1/plan", Some(&plan(&stored))).await;
        assert_eq!(status, 200);
        // Stored once its background tables are ready (a stop before them stores nothing).
        wait_ready(&server, &stored_id(&server, &stored).await).await;
        assert!(server.stop().success());
    }
    fs.remount_read_only();
    let server = Server::start(&data, &log, &[]);
    assert!(
        server.log().contains("not writable"),
        "a warning at start: {}",
        server.log()
    );
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&stored))).await;
    assert_eq!(body["cache"], "loaded", "{body}");
    let (status, body) = server.call("POST", "/v1/plan", Some(&plan(&fresh))).await;
    assert_eq!(
        (status, body["cache"].as_str()),
        (200, Some("built")),
        "{body}"
    );
    check_path(&fresh, &body["path"]);
    let (_, body) = server.call("POST", "/v1/plan", Some(&plan(&fresh))).await;
    assert_eq!(body["cache"], "hit");
    let fresh_id = body["scene_id"].as_str().unwrap().to_owned();
    // DELETE cannot remove the stored files (EROFS), but evicts from memory and answers;
    // the failure is logged and counted, and nothing is lost from the store.
    let stored_id = stored_id(&server, &stored).await;
    let on_disk = files(&data);
    let (status, body) = server
        .call("DELETE", &format!("/v1/scenes/{stored_id}"), None)
        .await;
    assert_eq!(status, 204, "{body}");
    assert!(
        server.log().contains("could not delete a stored file"),
        "{}",
        server.log()
    );
    assert_eq!(files(&data), on_disk, "a read-only store keeps its files");
    assert!(store_errors(&server).await > 0.0);
    // A memory-only scene is gone for good.
    let (status, _) = server
        .call("DELETE", &format!("/v1/scenes/{fresh_id}"), None)
        .await;
    assert_eq!(status, 204);
    let (status, body) = server
        .call("GET", &format!("/v1/scenes/{fresh_id}"), None)
        .await;
    assert_eq!(status, 404, "{body}");
    let (status, _) = server.call("GET", "/readyz", None).await;
    assert_eq!(status, 200);
    assert!(
        server.stop().success(),
        "graceful stop on a read-only store"
    );
}

/// EROFS on a write: the store was writable at start (so the start-up probe passed) and
/// is remounted read-only under the running server.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs root (mounts a tmpfs); scripts/test.sh runs it with --ignored"]
async fn a_store_write_failing_with_erofs_is_served_from_memory() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let fs = Tmpfs::mount(&data, "16m");
    let log = dir.path().join("server.log");
    let server = Server::start(&data, &log, &[]);
    let first = paper(100);
    let (status, body) = server
        .call(
            "POST",
            "/v1/plan",
            Some(&plan_body(&first, &paper_start(), &paper_goal())),
        )
        .await;
    assert_eq!(status, 200, "{body}");
    let id = body["scene_id"].as_str().unwrap().to_owned();
    wait_ready(&server, &id).await;
    let deadline = Instant::now() + Duration::from_secs(30);
    while !files(&data).contains(&format!("{id}.scene.json")) {
        assert!(Instant::now() < deadline, "the first scene was not stored");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    fs.remount_read_only();
    a_failing_write_is_served_from_memory(&server, &data, &paper(SMALL)).await;
    assert!(
        server.log().contains("Read-only file system"),
        "{}",
        server.log()
    );
    fs.remount("rw");
    assert!(server.stop().success(), "graceful stop");
}

/// EACCES on a write: the data directory loses its write permission under the running
/// server. Permission bits do not bind root, so as root the server runs as `nobody`
/// (`setpriv`, a copy of the binary it may execute); otherwise as the caller.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_store_write_failing_with_eacces_is_served_from_memory() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let dir = tempfile::tempdir().unwrap();
    let mode = |p: &Path, m: u32| {
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).unwrap();
    };
    mode(dir.path(), 0o755);
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    mode(&data, 0o777);
    let log = dir.path().join("server.log");
    let root = std::fs::metadata("/proc/self").unwrap().uid() == 0;
    let cmd = if root {
        let exe = dir.path().join("armplan");
        std::fs::copy(env!("CARGO_BIN_EXE_armplan"), &exe).unwrap();
        mode(&exe, 0o755);
        let setpriv = Command::new("setpriv").arg("--version").output();
        assert!(
            setpriv.is_ok_and(|o| o.status.success()),
            "precondition missing: running as root, this test needs `setpriv` (util-linux) \
             to run the server as an unprivileged user"
        );
        let mut cmd = Command::new("setpriv");
        cmd.args(["--reuid=65534", "--regid=65534", "--clear-groups"])
            .arg(&exe);
        cmd
    } else {
        Command::new(env!("CARGO_BIN_EXE_armplan"))
    };
    let server = Server::spawn_with(cmd, Some(&data), &log, &[], &[]);
    assert!(!server.log().contains("not writable"), "{}", server.log());
    // Writable by no one but root from now on.
    mode(&data, 0o555);
    a_failing_write_is_served_from_memory(&server, &data, &paper(SMALL)).await;
    assert!(
        server.log().contains("Permission denied"),
        "{}",
        server.log()
    );
    assert!(server.stop().success(), "graceful stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panic_inside_a_build_fails_that_build_with_500_and_nothing_else() {
    const SEED: u64 = 0xdead;
    let (app, state) = service(Config {
        faults: Faults {
            panic_on_seed: Some(SEED),
            ..Faults::default()
        },
        ..config(None)
    });
    let doomed = json!({"robot": "pi-5dof", "roadmap": {"samples": 50, "seed": SEED}});
    for _ in 0..2 {
        let r = plan_paper_query(&app, &doomed).await;
        assert_eq!(r.status, 500, "{:?}", r.body);
        assert_eq!(r.code(), "internal");
        assert!(!r.body["detail"].as_str().unwrap().contains("injected"));
    }
    // Not stuck as building; the pool's slot came back; others build and plan.
    let id = call(&app, "POST", "/v1/scenes", Some(&doomed)).await.body["scene_id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(state.scenes().flush(Duration::from_secs(30)).await);
    let r = call(&app, "GET", &format!("/v1/scenes/{id}"), None).await;
    assert_eq!(
        r.status, 404,
        "a panicked build leaves no trace: {:?}",
        r.body
    );
    assert_eq!(state.scenes().builds_pending(), 0);
    assert_eq!(state.scenes().builds_running(), 0);
    let scene = paper(SMALL);
    let r = plan_paper_query(&app, &scene).await;
    assert_eq!(r.status, 200);
    check_path(&scene, &r.body["path"]);
    assert_eq!(call(&app, "GET", "/healthz", None).await.status, 200);
    let metrics = call(&app, "GET", "/metrics", None).await.body;
    assert!(
        metrics
            .as_str()
            .unwrap()
            .contains("armplan_builds_total{outcome=\"error\"} 3"),
        "{metrics}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panic_inside_a_build_is_contained_in_a_real_process() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("server.log");
    let server = Server::spawn(None, &log, &[], &[("ARMPLAN_FAULT_PANIC_SEED", "57005")]);
    let doomed = json!({"robot": "pi-5dof", "roadmap": {"samples": 50, "seed": 57005}});
    let (status, body) = server
        .call(
            "POST",
            "/v1/plan",
            Some(&plan_body(&doomed, &paper_start(), &paper_goal())),
        )
        .await;
    assert_eq!((status, body["code"].as_str()), (500, Some("internal")));
    let (status, _) = server
        .call(
            "POST",
            "/v1/plan",
            Some(&plan_body(&paper(SMALL), &paper_start(), &paper_goal())),
        )
        .await;
    assert_eq!(status, 200);
    assert!(
        server.log().contains("injected fault"),
        "the panic is logged"
    );
    assert!(
        server.stop().success(),
        "the process survived and stops cleanly"
    );
}

/// Issue 13.4 against the real binary: a `kill -9` between the store's two renames (or a
/// failed scene-file write) leaves a `.roadmap` without its `.scene.json`; every inline
/// plan of that scene answered `404` ("deleted while it was being prepared") for ever. A
/// store entry is whole or a miss: after a restart the scene is rebuilt (`built`), its
/// entry completed, and the next restart loads it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_roadmap_left_alone_by_a_crash_is_rebuilt_by_the_real_binary() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let log = dir.path().join("server.log");
    let scene = paper(SMALL);
    let body = plan_body(&scene, &paper_start(), &paper_goal());
    let server = Server::start(&data, &log, &[]);
    let id = stored_id(&server, &scene).await;
    wait_ready(&server, &id).await;
    while !files(&data).contains(&format!("{id}.scene.json")) {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    server.kill();
    std::fs::remove_file(data.join(format!("{id}.scene.json"))).unwrap();
    assert!(files(&data).contains(&format!("{id}.roadmap")));
    let server = Server::start(&data, &log, &[]);
    let (status, answer) = server.call("POST", "/v1/plan", Some(&body)).await;
    assert_eq!(
        (status, answer["cache"].as_str()),
        (200, Some("built")),
        "{answer}"
    );
    check_path(&scene, &answer["path"]);
    while !files(&data).contains(&format!("{id}.scene.json")) {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(server.stop().success());
    let server = Server::start(&data, &log, &[]);
    let (status, answer) = server.call("POST", "/v1/plan", Some(&body)).await;
    assert_eq!(
        (status, answer["cache"].as_str()),
        (200, Some("loaded")),
        "{answer}"
    );
    assert!(server.stop().success());
}
