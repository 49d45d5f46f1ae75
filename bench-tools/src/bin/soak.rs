//! The soak client of `scripts/soak.sh`: many concurrent keep-alive clients on loopback
//! against a running `armplan serve`, bounded in time and requests, in two phases:
//!
//! 1. **unloaded**: plan clients only, on prepared scenes (the baseline latency);
//! 2. **loaded**: the same plan clients, plus builder clients that post new scenes (builds),
//!    plan on them, delete most of them (some while they build) and check that they are
//!    gone; the rest fill the cache past its budget (eviction).
//!
//! Every answer must be a documented one: `2xx`, or `503` with `Retry-After` (pool or
//! queue full); anything else is an error. Every `DELETE` must answer `204` and the `GET`
//! right after it `404`, whether the scene was deleted after use or while it built. Every
//! returned path is re-verified afterwards by the test kit's oracle
//! (`armplan_testkit::oracle`), which shares no code with the service (its own forward
//! kinematics from the DH table, its own distances, configurations sampled every 1e-3
//! rad). The server's resident memory is sampled from `/proc/PID/status`; with `--pid`,
//! a memory that cannot be read fails the soak.
//!
//! ```text
//! cargo run --release -p armplan-bench-tools --bin soak -- --url http://127.0.0.1:8080 --pid PID \
//!     --duration-s 60 --max-requests 200000 --plan-clients 8 --build-clients 2 \
//!     --cache-bytes 67108864 --report target/soak-report.json
//! ```
//! Exits non-zero when any check fails (errors, a colliding path, memory over the bound
//! or unreadable, loaded p99 over 3x the unloaded p99, fewer than `--min-paths` distinct
//! paths verified, a share of `found` plans under `--min-found`).

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use armplan_testkit::fixtures::free_config;
use armplan_testkit::http;
use armplan_testkit::oracle::Oracle;
use armplan_testkit::rng::Rng;
use serde_json::{Value, json};

/// Joint step of the soak's dense re-check (radians): finer than the kit's default.
const RESOLUTION: f64 = 1e-3;
const PI: f64 = std::f64::consts::PI;

/// One answer as the soak tallies it.
struct Answer {
    status: u16,
    /// `Retry-After` present and a whole number of seconds.
    retry_after: bool,
    body: Value,
}

/// A keep-alive client of the test kit; a failed request (after its one reconnect)
/// fails the client that made it.
struct Conn(http::Conn, SocketAddr);

impl Conn {
    fn new(addr: SocketAddr) -> Self {
        Self(http::Conn::new(addr), addr)
    }

    async fn request(&mut self, method: &str, path: &str, body: Option<&Value>) -> Answer {
        let a = self
            .0
            .request(method, path, body)
            .await
            .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        Answer {
            status: a.status,
            retry_after: a.retry_after().is_some(),
            body: a.json(),
        }
    }

    /// A `GET` whose body is text (e.g. `/metrics`).
    async fn request_text(&mut self, path: &str) -> String {
        http::request(self.1, "GET", path, None)
            .await
            .unwrap_or_else(|e| panic!("GET {path}: {e}"))
            .text()
    }
}

// ---- settings -------------------------------------------------------------------------

struct Args {
    url: String,
    pid: Option<u32>,
    duration: Duration,
    max_requests: u64,
    plan_clients: usize,
    build_clients: usize,
    cache_bytes: u64,
    build_concurrency: u64,
    report: Option<String>,
    seed: u64,
    min_paths: usize,
    min_found: f64,
}

fn args() -> Args {
    let mut a = Args {
        url: "http://127.0.0.1:8080".into(),
        pid: None,
        duration: Duration::from_secs(60),
        max_requests: 200_000,
        plan_clients: 8,
        build_clients: 2,
        cache_bytes: 64 << 20,
        build_concurrency: 1,
        report: None,
        seed: 1,
        min_paths: 50,
        min_found: 0.9,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let val = v.get(i + 1).cloned().unwrap_or_default();
        match v[i].as_str() {
            "--url" => a.url = val,
            "--pid" => a.pid = val.parse().ok(),
            "--duration-s" => a.duration = Duration::from_secs_f64(val.parse().unwrap()),
            "--max-requests" => a.max_requests = val.parse().unwrap(),
            "--plan-clients" => a.plan_clients = val.parse().unwrap(),
            "--build-clients" => a.build_clients = val.parse().unwrap(),
            "--cache-bytes" => a.cache_bytes = val.parse().unwrap(),
            "--build-concurrency" => a.build_concurrency = val.parse().unwrap(),
            "--report" => a.report = Some(val),
            "--seed" => a.seed = val.parse().unwrap(),
            "--min-paths" => a.min_paths = val.parse().unwrap(),
            "--min-found" => a.min_found = val.parse().unwrap(),
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    a
}

// ---- shared tallies -------------------------------------------------------------------

#[derive(Default)]
struct Tally {
    /// `(route, status)` counts.
    answers: BTreeMap<(String, u16), u64>,
    /// Undocumented answers, the first few in full.
    errors: Vec<String>,
    error_count: u64,
    /// Plan latencies on prepared scenes (microseconds) by phase.
    unloaded_us: Vec<u64>,
    loaded_us: Vec<u64>,
    /// Paths to verify: (scene, path), deduplicated by their text.
    paths: HashMap<String, (Arc<Value>, Value)>,
    found: u64,
    no_path: u64,
    builds_posted: u64,
    deleted: u64,
    deleted_building: u64,
    kept: u64,
    gets_after_delete: u64,
    /// Memory samples that could not be read.
    rss_unreadable: u64,
}

struct Shared {
    tally: Mutex<Tally>,
    requests: AtomicU64,
    max_requests: u64,
    loaded: AtomicBool,
    stop: AtomicBool,
}

impl Shared {
    fn budget_left(&self) -> bool {
        !self.stop.load(Ordering::Relaxed)
            && self.requests.fetch_add(1, Ordering::Relaxed) < self.max_requests
    }

    /// Records an answer; whether it was a documented one.
    fn record(&self, route: &str, a: &Answer) -> bool {
        let mut t = self.tally.lock().unwrap();
        *t.answers.entry((route.to_owned(), a.status)).or_default() += 1;
        let ok = (200..300).contains(&a.status) || (a.status == 503 && a.retry_after);
        if !ok {
            t.error_count += 1;
            if t.errors.len() < 20 {
                t.errors.push(format!("{route}: {} {}", a.status, a.body));
            }
        }
        ok
    }

    fn error(&self, what: String) {
        let mut t = self.tally.lock().unwrap();
        t.error_count += 1;
        if t.errors.len() < 20 {
            t.errors.push(what);
        }
    }

    /// A `DELETE` answered `204` and the `GET` right after it `404` (gone from memory
    /// and the store); anything else is an error. Counts the checks made.
    async fn gone_after_delete(&self, conn: &mut Conn, id: &str, delete: &Answer) {
        if delete.status != 204 {
            self.error(format!(
                "DELETE {id}: {} {} (want 204)",
                delete.status, delete.body
            ));
        }
        let g = conn.request("GET", &format!("/v1/scenes/{id}"), None).await;
        self.tally.lock().unwrap().gets_after_delete += 1;
        if g.status != 404 {
            self.error(format!("GET {id} after DELETE: {} {}", g.status, g.body));
        }
    }

    fn path(&self, scene: &Arc<Value>, body: &Value) {
        let mut t = self.tally.lock().unwrap();
        match body["status"].as_str() {
            Some("found") => {
                t.found += 1;
                let path = body["path"].clone();
                let key = format!("{}{}", body["scene_id"], path);
                t.paths.entry(key).or_insert_with(|| (scene.clone(), path));
            }
            _ => t.no_path += 1,
        }
    }
}

// ---- scenes and queries ---------------------------------------------------------------

fn random_scene(rng: &mut Rng, samples: usize) -> Value {
    let mut obstacles = Vec::new();
    for _ in 0..1 + rng.below(3) {
        // Around the arm, clear of the base column.
        let r = rng.range(14.0, 28.0);
        let a = rng.range(-PI, PI);
        let c = json!([r * a.cos(), r * a.sin(), rng.range(0.0, 25.0)]);
        if rng.below(2) == 0 {
            let s = json!([
                rng.range(2.0, 8.0),
                rng.range(2.0, 8.0),
                rng.range(2.0, 10.0)
            ]);
            let h = rng.range(-1.0, 1.0) * 0.5;
            obstacles.push(json!({"type": "box", "center": c, "size": s,
                                  "rotation": [h.cos(), 0.0, 0.0, h.sin()]}));
        } else {
            obstacles.push(json!({"type": "sphere", "center": c, "radius": rng.range(1.5, 5.0)}));
        }
    }
    if rng.below(3) == 0 {
        obstacles.push(json!({"type": "halfspace", "normal": [0, 0, 1], "offset": -3.0}));
    }
    let margin = if rng.below(2) == 0 { 0.0 } else { 0.25 };
    json!({"robot": "pi-5dof", "obstacles": obstacles,
           "roadmap": {"samples": samples, "seed": rng.next() % 1_000_000, "margin": margin}})
}

/// A query between free configurations of `scene` (a quarter with a Cartesian goal).
fn query(rng: &mut Rng, checker: &Oracle) -> (Value, Value) {
    let a = free_config(checker, rng, 0.1);
    let b = free_config(checker, rng, 0.1);
    let goal = if rng.below(4) == 0 {
        json!({"position": checker.arm.end_effector(&b)})
    } else {
        json!({"joints": b})
    };
    (json!({"joints": a}), goal)
}

struct Prepared {
    id: String,
    scene: Arc<Value>,
    queries: Vec<(Value, Value)>,
}

// ---- clients --------------------------------------------------------------------------

async fn plan_client(addr: SocketAddr, shared: Arc<Shared>, scenes: Arc<Vec<Prepared>>, seed: u64) {
    let mut conn = Conn::new(addr);
    let mut rng = Rng(seed);
    while shared.budget_left() {
        let p = &scenes[rng.below(scenes.len())];
        let (start, goal) = &p.queries[rng.below(p.queries.len())];
        let body = json!({"scene_id": p.id, "start": start, "goal": goal});
        let loaded = shared.loaded.load(Ordering::Relaxed);
        let t = Instant::now();
        let a = conn.request("POST", "/v1/plan", Some(&body)).await;
        let us = t.elapsed().as_micros() as u64;
        if shared.record("plan(prepared)", &a) && a.status == 200 {
            shared.path(&p.scene, &a.body);
            let mut t = shared.tally.lock().unwrap();
            if loaded {
                t.loaded_us.push(us);
            } else {
                t.unloaded_us.push(us);
            }
        }
        if a.status == 503 {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

async fn builder_client(addr: SocketAddr, shared: Arc<Shared>, seed: u64) {
    let mut conn = Conn::new(addr);
    let mut rng = Rng(seed);
    while shared.budget_left() {
        let samples = 150 + rng.below(250);
        let scene = Arc::new(random_scene(&mut rng, samples));
        let checker = Oracle::new(&scene).expect("the oracle models the soak's scenes");
        let a = conn.request("POST", "/v1/scenes", Some(&scene)).await;
        if !shared.record("scenes(post)", &a) {
            continue;
        }
        if a.status == 503 {
            tokio::time::sleep(Duration::from_millis(200)).await;
            continue;
        }
        shared.tally.lock().unwrap().builds_posted += 1;
        let id = a.body["scene_id"].as_str().unwrap_or_default().to_owned();
        // One in four is deleted while it builds.
        if rng.below(4) == 0 && a.status == 202 {
            let d = conn
                .request("DELETE", &format!("/v1/scenes/{id}"), None)
                .await;
            if shared.record("scenes(delete)", &d) {
                shared.tally.lock().unwrap().deleted_building += 1;
            }
            shared.gone_after_delete(&mut conn, &id, &d).await;
            continue;
        }
        // Plans on it, inline (the first waits for the build) then by id.
        for k in 0..3 {
            if !shared.budget_left() {
                break;
            }
            let (start, goal) = query(&mut rng, &checker);
            let body = if k == 0 {
                json!({"scene": *scene, "start": start, "goal": goal, "options": {"wait_ms": 60000}})
            } else {
                json!({"scene_id": id, "start": start, "goal": goal})
            };
            let a = conn.request("POST", "/v1/plan", Some(&body)).await;
            if shared.record("plan(new)", &a) && a.status == 200 {
                shared.path(&scene, &a.body);
            }
        }
        // One in three is kept: the cache fills past its budget and evicts.
        if rng.below(3) == 0 {
            shared.tally.lock().unwrap().kept += 1;
            continue;
        }
        let d = conn
            .request("DELETE", &format!("/v1/scenes/{id}"), None)
            .await;
        if shared.record("scenes(delete)", &d) {
            shared.tally.lock().unwrap().deleted += 1;
        }
        shared.gone_after_delete(&mut conn, &id, &d).await;
    }
}

// ---- memory ---------------------------------------------------------------------------

fn rss_bytes(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: u64 = s
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb * 1024)
}

fn percentile(v: &mut [u64], p: f64) -> u64 {
    if v.is_empty() {
        return 0;
    }
    v.sort_unstable();
    v[((v.len() as f64 * p).ceil() as usize).clamp(1, v.len()) - 1]
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let args = args();
    let addr: SocketAddr = args
        .url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .parse()
        .expect("--url http://HOST:PORT");
    let started = Instant::now();
    let mut rng = Rng(args.seed);

    // Prepared scenes and their queries (endpoints free by the independent checker).
    let mut conn = Conn::new(addr);
    let mut prepared = Vec::new();
    for k in 0..3 {
        let scene = random_scene(&mut rng, 400 + 50 * k);
        let a = conn.request("POST", "/v1/scenes", Some(&scene)).await;
        assert!(a.status == 200 || a.status == 202, "preparing: {}", a.body);
        let id = a.body["scene_id"].as_str().unwrap().to_owned();
        let checker = Oracle::new(&scene).expect("the oracle models the soak's scenes");
        let queries = (0..40).map(|_| query(&mut rng, &checker)).collect();
        prepared.push(Prepared {
            id,
            scene: Arc::new(scene),
            queries,
        });
    }
    for p in &prepared {
        let deadline = Instant::now() + Duration::from_secs(300);
        loop {
            let a = conn
                .request("GET", &format!("/v1/scenes/{}", p.id), None)
                .await;
            match a.body["status"].as_str() {
                Some("ready") => break,
                Some("failed") => panic!("a prepared scene failed: {}", a.body),
                _ => {}
            }
            assert!(Instant::now() < deadline, "preparation timed out");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    let prepared = Arc::new(prepared);
    let setup = started.elapsed();
    eprintln!(
        "soak: {} prepared scenes ready in {:.1} s",
        prepared.len(),
        setup.as_secs_f64()
    );

    let shared = Arc::new(Shared {
        tally: Mutex::default(),
        requests: AtomicU64::new(0),
        max_requests: args.max_requests,
        loaded: AtomicBool::new(false),
        stop: AtomicBool::new(false),
    });
    // Memory sampler.
    let peak = Arc::new(AtomicU64::new(0));
    let sampler = args.pid.map(|pid| {
        let (peak, shared) = (peak.clone(), shared.clone());
        tokio::spawn(async move {
            while !shared.stop.load(Ordering::Relaxed) {
                match rss_bytes(pid) {
                    Some(b) => {
                        peak.fetch_max(b, Ordering::Relaxed);
                    }
                    None => shared.tally.lock().unwrap().rss_unreadable += 1,
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        })
    });

    // Phase 1: unloaded, a third of the time.
    let load_started = Instant::now();
    let mut tasks = Vec::new();
    for c in 0..args.plan_clients {
        tasks.push(tokio::spawn(plan_client(
            addr,
            shared.clone(),
            prepared.clone(),
            args.seed * 1000 + c as u64,
        )));
    }
    tokio::time::sleep(args.duration / 3).await;
    // Phase 2: loaded.
    shared.loaded.store(true, Ordering::Relaxed);
    for c in 0..args.build_clients {
        tasks.push(tokio::spawn(builder_client(
            addr,
            shared.clone(),
            args.seed * 2000 + c as u64,
        )));
    }
    let end = load_started + args.duration;
    while Instant::now() < end && shared.requests.load(Ordering::Relaxed) < args.max_requests {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    shared.stop.store(true, Ordering::Relaxed);
    for t in tasks {
        if let Err(e) = t.await {
            shared.error(format!("a client failed: {e}"));
        }
    }
    let load_time = load_started.elapsed();
    let metrics = conn.request_text("/metrics").await;
    let metric = |name: &str| -> f64 {
        metrics
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.rsplit(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(-1.0)
    };
    let evictions = metric("armplan_scene_cache_total{outcome=\"eviction\"}");
    let cache_bytes_end = metric("armplan_scene_cache_bytes");
    if let Some(s) = sampler {
        let _ = s.await;
    }

    // Verification of every distinct path, off the load.
    let verify_started = Instant::now();
    let mut tally = std::mem::take(&mut *shared.tally.lock().unwrap());
    let mut colliding = Vec::new();
    let mut configs = 0u64;
    let paths: Vec<_> = tally.paths.drain().map(|(_, v)| v).collect();
    let checked = std::thread::scope(|s| {
        let chunks: Vec<_> = paths.chunks(paths.len().div_ceil(2).max(1)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                s.spawn(move || {
                    let mut bad = Vec::new();
                    let mut n = 0;
                    for (scene, path) in chunk {
                        let oracle = Oracle::new(scene)
                            .expect("the oracle models the soak's scenes")
                            .with_step(RESOLUTION);
                        match oracle.verify(path) {
                            Ok(c) => n += c.samples,
                            Err(e) => bad.push(e),
                        }
                    }
                    (n, bad)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect::<Vec<_>>()
    });
    for (n, bad) in checked {
        configs += n;
        colliding.extend(bad);
    }
    let verify_time = verify_started.elapsed();

    let requests: u64 = tally.answers.values().sum();
    let unavailable: u64 = tally
        .answers
        .iter()
        .filter(|((_, s), _)| *s == 503)
        .map(|(_, n)| n)
        .sum();
    let p99_unloaded = percentile(&mut tally.unloaded_us, 0.99);
    let p99_loaded = percentile(&mut tally.loaded_us, 0.99);
    let p50_unloaded = percentile(&mut tally.unloaded_us, 0.5);
    let p50_loaded = percentile(&mut tally.loaded_us, 0.5);
    let peak_rss = peak.load(Ordering::Relaxed);
    // The bound: the cache budget, plus per concurrent build its working set (the
    // largest soak scene: 400 samples x 2 sheets, 5 MB of tables, counted twice for the
    // build's own copies and buffers) and the process itself (code, runtime, buffers).
    let bound = args.cache_bytes + args.build_concurrency * 2 * (6 * 800 * 800) + (128 << 20);
    let ratio = p99_loaded as f64 / p99_unloaded.max(1) as f64;
    let found_share = tally.found as f64 / (tally.found + tally.no_path).max(1) as f64;
    let report = json!({
        "duration_s": load_time.as_secs_f64(),
        "setup_s": setup.as_secs_f64(),
        "plan_clients": args.plan_clients,
        "build_clients": args.build_clients,
        "requests": requests,
        "answers": tally.answers.iter().map(|((r, s), n)| json!({"route": r, "status": s, "count": n})).collect::<Vec<_>>(),
        "errors": tally.error_count,
        "error_samples": tally.errors,
        "unavailable_503": unavailable,
        "plans_found": tally.found,
        "plans_no_path": tally.no_path,
        "plans_found_share": found_share,
        "gets_after_delete": tally.gets_after_delete,
        "rss_samples_unreadable": tally.rss_unreadable,
        "builds_posted": tally.builds_posted,
        "deleted_after_use": tally.deleted,
        "deleted_while_building": tally.deleted_building,
        "kept": tally.kept,
        "evictions": evictions,
        "cache_bytes_at_end": cache_bytes_end,
        "paths_verified": paths.len(),
        "configs_checked": configs,
        "colliding_paths": colliding.len(),
        "colliding_samples": colliding.iter().take(5).collect::<Vec<_>>(),
        "verify_s": verify_time.as_secs_f64(),
        "peak_rss_bytes": peak_rss,
        "memory_bound_bytes": bound,
        "cache_bytes": args.cache_bytes,
        "plan_prepared_unloaded": {"count": tally.unloaded_us.len(), "p50_us": p50_unloaded, "p99_us": p99_unloaded},
        "plan_prepared_loaded": {"count": tally.loaded_us.len(), "p50_us": p50_loaded, "p99_us": p99_loaded},
        "p99_ratio": ratio,
    });
    let text = serde_json::to_string_pretty(&report).unwrap();
    println!("{text}");
    if let Some(path) = &args.report {
        std::fs::write(path, &text).unwrap();
    }
    let mut failed = Vec::new();
    if tally.error_count > 0 {
        failed.push(format!("{} undocumented answers", tally.error_count));
    }
    if !colliding.is_empty() {
        failed.push(format!("{} colliding paths", colliding.len()));
    }
    if paths.len() < args.min_paths || tally.unloaded_us.is_empty() || tally.loaded_us.is_empty() {
        failed.push(format!(
            "too few plans to judge: {} distinct paths (floor {}), {} unloaded and {} loaded timings",
            paths.len(),
            args.min_paths,
            tally.unloaded_us.len(),
            tally.loaded_us.len()
        ));
    }
    if found_share < args.min_found {
        failed.push(format!(
            "{found_share:.3} of plans found a path (floor {})",
            args.min_found
        ));
    }
    let deletions = tally.deleted + tally.deleted_building;
    if tally.gets_after_delete < deletions {
        failed.push(format!(
            "{} GETs after {deletions} deletions",
            tally.gets_after_delete
        ));
    }
    if args.pid.is_some() && (peak_rss == 0 || tally.rss_unreadable > 0) {
        failed.push(format!(
            "the server's memory could not be read ({} of its samples)",
            tally.rss_unreadable
        ));
    }
    if args.pid.is_some() && peak_rss > bound {
        failed.push(format!("peak RSS {peak_rss} over the bound {bound}"));
    }
    if ratio > 3.0 {
        failed.push(format!(
            "loaded p99 {p99_loaded} us is {ratio:.2}x the unloaded {p99_unloaded} us"
        ));
    }
    if failed.is_empty() {
        eprintln!(
            "soak: passed: {requests} requests in {:.0} s, {} paths verified ({configs} configurations), p99 {p99_unloaded} -> {p99_loaded} us ({ratio:.2}x), peak RSS {} MiB",
            load_time.as_secs_f64(),
            paths.len(),
            peak_rss >> 20
        );
    } else {
        eprintln!("soak: FAILED: {}", failed.join("; "));
        std::process::exit(1);
    }
}
