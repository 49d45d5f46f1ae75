//! The soak client of `scripts/soak.sh`: many concurrent keep-alive clients on loopback
//! against a running `armplan serve`, bounded in time and requests, in two phases:
//!
//! 1. **unloaded**: plan clients only, on prepared scenes (the baseline latency);
//! 2. **loaded**: the same plan clients, plus builder clients that post new scenes (builds),
//!    plan on them, delete most of them (some while they build) and check that they are
//!    gone; the rest fill the cache past its budget (eviction).
//!
//! Every answer must be a documented one: `2xx`, or `503` with `Retry-After` (pool or
//! queue full); anything else is an error. Every returned path is re-verified afterwards
//! by [`DenseChecker`], which shares no code with the service (its own forward
//! kinematics from the DH table, its own capsule-box, capsule-sphere and capsule-plane
//! distances, configurations sampled every 1e-3 rad). The server's resident memory is
//! sampled from `/proc/PID/status`.
//!
//! ```text
//! cargo run --release --example soak -- --url http://127.0.0.1:8080 --pid PID \
//!     --duration-s 60 --max-requests 200000 --plan-clients 8 --build-clients 2 \
//!     --cache-bytes 67108864 --report target/soak-report.json
//! ```
//! Exits non-zero when any check fails (errors, a colliding path, memory over the bound,
//! loaded p99 over 3x the unloaded p99).

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;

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
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    a
}

// ---- a small deterministic RNG (splitmix64) -------------------------------------------

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

// ---- the independent checker ----------------------------------------------------------

/// The paper's arm (`pi-5dof`) as a modified-DH table: `(alpha, a, d, min, max)` per
/// joint, link radius 1 cm. Data, not code, shared with the service's preset.
const PI: f64 = std::f64::consts::PI;
const DH: [(f64, f64, f64, f64, f64); 5] = [
    (0.0, 0.0, 10.3, -PI, PI),
    (PI / 2.0, 0.0, 0.0, 0.0, PI),
    (0.0, 10.3, 0.0, -PI, PI),
    (0.0, 12.7, 0.0, -1.5 * PI, PI / 2.0),
    (-PI / 2.0, 0.0, 11.5, -PI, PI),
];
const LINK_RADIUS: f64 = 1.0;
/// Joint resolution of the dense check (radians).
const RESOLUTION: f64 = 1e-3;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// 3x3 matrices as rows.
type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}
fn apply(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
fn transpose(m: &M3) -> M3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// Origins of the base and of each joint frame: `T_i = RotX(alpha) TransX(a) RotZ(q)
/// TransZ(d)` (Craig's modified convention), the links being the segments between
/// consecutive origins.
fn origins(q: &[f64]) -> [V3; 6] {
    let mut rot: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut pos: V3 = [0.0; 3];
    let mut out = [[0.0; 3]; 6];
    for (i, &(alpha, a, d, _, _)) in DH.iter().enumerate() {
        let (sa, ca) = alpha.sin_cos();
        let rx: M3 = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
        rot = mul(&rot, &rx);
        pos = add(pos, apply(&rot, [a, 0.0, 0.0]));
        let (st, ct) = q[i].sin_cos();
        let rz: M3 = [[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]];
        rot = mul(&rot, &rz);
        pos = add(pos, apply(&rot, [0.0, 0.0, d]));
        out[i + 1] = pos;
    }
    out
}

#[derive(Clone, Debug)]
enum Solid {
    /// Centre, half extents, rotation (world from box) as rows.
    Box(V3, V3, M3),
    Sphere(V3, f64),
    /// `{x : n.x <= offset}`, `n` unit.
    Plane(V3, f64),
}

/// Distance from the point `p` to the solid (0 inside).
fn point_distance(s: &Solid, p: V3) -> f64 {
    match s {
        Solid::Box(c, h, r) => {
            let local = apply(&transpose(r), sub(p, *c));
            let d: V3 = [
                (local[0].abs() - h[0]).max(0.0),
                (local[1].abs() - h[1]).max(0.0),
                (local[2].abs() - h[2]).max(0.0),
            ];
            norm(d)
        }
        Solid::Sphere(c, r) => (norm(sub(p, *c)) - r).max(0.0),
        Solid::Plane(n, o) => (dot(*n, p) - o).max(0.0),
    }
}

/// Distance from the segment `a b` to the solid: the distance to a convex set along a
/// segment is convex in the segment parameter, so a golden-section search finds it.
fn segment_distance(s: &Solid, a: V3, b: V3) -> f64 {
    let at = |t: f64| point_distance(s, add(a, scale(sub(b, a), t)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (at(x1), at(x2));
    for _ in 0..48 {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = at(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = at(x2);
        }
    }
    f1.min(f2).min(at(0.0)).min(at(1.0))
}

struct DenseChecker {
    solids: Vec<Solid>,
    margin: f64,
}

impl DenseChecker {
    /// Box, sphere and halfspace obstacles of a wire scene (the soak uses no others).
    fn new(scene: &Value) -> Self {
        let v3 = |v: &Value| -> V3 {
            let a = v.as_array().unwrap();
            [
                a[0].as_f64().unwrap(),
                a[1].as_f64().unwrap(),
                a[2].as_f64().unwrap(),
            ]
        };
        let solids = scene["obstacles"]
            .as_array()
            .map(|o| o.as_slice())
            .unwrap_or(&[])
            .iter()
            .map(|o| match o["type"].as_str().unwrap() {
                "box" => {
                    let r = match o.get("rotation") {
                        Some(q) => {
                            let q: Vec<f64> = q
                                .as_array()
                                .unwrap()
                                .iter()
                                .map(|x| x.as_f64().unwrap())
                                .collect();
                            let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
                            let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
                            [
                                [
                                    1.0 - 2.0 * (y * y + z * z),
                                    2.0 * (x * y - w * z),
                                    2.0 * (x * z + w * y),
                                ],
                                [
                                    2.0 * (x * y + w * z),
                                    1.0 - 2.0 * (x * x + z * z),
                                    2.0 * (y * z - w * x),
                                ],
                                [
                                    2.0 * (x * z - w * y),
                                    2.0 * (y * z + w * x),
                                    1.0 - 2.0 * (x * x + y * y),
                                ],
                            ]
                        }
                        None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                    };
                    Solid::Box(v3(&o["center"]), scale(v3(&o["size"]), 0.5), r)
                }
                "sphere" => Solid::Sphere(v3(&o["center"]), o["radius"].as_f64().unwrap()),
                "halfspace" => {
                    let n = v3(&o["normal"]);
                    Solid::Plane(scale(n, 1.0 / norm(n)), o["offset"].as_f64().unwrap())
                }
                t => panic!("the soak's checker does not model {t}"),
            })
            .collect();
        Self {
            solids,
            margin: scene["roadmap"]["margin"].as_f64().unwrap_or(0.0),
        }
    }

    /// The smallest distance of any link (a capsule of the link radius) to any obstacle,
    /// less the link radius and the margin: negative means a collision.
    fn clearance(&self, q: &[f64]) -> f64 {
        let p = origins(q);
        let mut best = f64::INFINITY;
        for i in 0..5 {
            for s in &self.solids {
                best = best.min(segment_distance(s, p[i], p[i + 1]));
            }
        }
        best - LINK_RADIUS - self.margin
    }

    fn within_limits(q: &[f64]) -> bool {
        q.len() == 5
            && q.iter()
                .zip(DH)
                .all(|(v, (_, _, _, lo, hi))| *v >= lo - 1e-9 && *v <= hi + 1e-9)
    }

    /// Re-verifies a returned path: waypoints within limits, the reported positions the
    /// waypoints' forward kinematics, every segment sampled every [`RESOLUTION`] radians
    /// (per joint) and each sample collision-free. The number of configurations checked,
    /// or what is wrong.
    fn verify(&self, path: &Value) -> Result<u64, String> {
        let waypoints = path["waypoints"].as_array().ok_or("no waypoints")?;
        if waypoints.len() < 2 {
            return Err("fewer than two waypoints".into());
        }
        let mut qs = Vec::new();
        for w in waypoints {
            let q: Vec<f64> = w["joints"]
                .as_array()
                .ok_or("no joints")?
                .iter()
                .map(|x| x.as_f64().unwrap_or(f64::NAN))
                .collect();
            if !Self::within_limits(&q) {
                return Err(format!("waypoint out of limits: {q:?}"));
            }
            let reported: Vec<f64> = w["position"]
                .as_array()
                .ok_or("no position")?
                .iter()
                .map(|x| x.as_f64().unwrap_or(f64::NAN))
                .collect();
            let e = origins(&q)[5];
            if (0..3).any(|k| (e[k] - reported[k]).abs() > 1e-6) {
                return Err(format!(
                    "reported position {reported:?} is not the FK {e:?} of {q:?}"
                ));
            }
            qs.push(q);
        }
        let mut checked = 0;
        for pair in qs.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let step = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let n = (step / RESOLUTION).ceil().max(1.0) as usize;
            for k in 0..=n {
                let s = k as f64 / n as f64;
                let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
                checked += 1;
                let c = self.clearance(&q);
                if c < -1e-9 {
                    return Err(format!(
                        "collision (clearance {c:.3e}) at {q:?} between {a:?} and {b:?}"
                    ));
                }
            }
        }
        Ok(checked)
    }

    /// A random configuration with at least `clearance` to every obstacle.
    fn free_config(&self, rng: &mut Rng, clearance: f64) -> Vec<f64> {
        for _ in 0..100_000 {
            let q: Vec<f64> = DH
                .iter()
                .map(|&(_, _, _, lo, hi)| rng.range(lo, hi))
                .collect();
            if self.clearance(&q) > clearance {
                return q;
            }
        }
        panic!("no free configuration found");
    }
}

// ---- HTTP/1.1 keep-alive client -------------------------------------------------------

struct Conn {
    addr: SocketAddr,
    stream: Option<BufReader<TcpStream>>,
}

struct Answer {
    status: u16,
    retry_after: bool,
    body: Value,
}

impl Conn {
    fn new(addr: SocketAddr) -> Self {
        Self { addr, stream: None }
    }

    async fn request(&mut self, method: &str, path: &str, body: Option<&Value>) -> Answer {
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        for attempt in 0..2 {
            match self.try_request(method, path, &body).await {
                Ok(a) => return a,
                Err(e) if attempt == 0 => {
                    // A closed keep-alive connection: one retry on a new one.
                    let _ = e;
                    self.stream = None;
                }
                Err(e) => panic!("{method} {path}: {e}"),
            }
        }
        unreachable!()
    }

    /// A `GET` whose body is text (e.g. `/metrics`).
    async fn request_text(&mut self, path: &str) -> String {
        let s = TcpStream::connect(self.addr).await.unwrap();
        let mut s = BufReader::new(s);
        let head = format!("GET {path} HTTP/1.1\r\nHost: soak\r\nConnection: close\r\n\r\n");
        s.get_mut().write_all(head.as_bytes()).await.unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).await.unwrap();
        out.split_once("\r\n\r\n")
            .map_or(String::new(), |(_, b)| b.to_owned())
    }

    async fn try_request(
        &mut self,
        method: &str,
        path: &str,
        body: &str,
    ) -> std::io::Result<Answer> {
        if self.stream.is_none() {
            let s = TcpStream::connect(self.addr).await?;
            s.set_nodelay(true)?;
            self.stream = Some(BufReader::new(s));
        }
        let s = self.stream.as_mut().unwrap();
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: soak\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\n\r\n",
            body.len()
        );
        s.get_mut().write_all(head.as_bytes()).await?;
        s.get_mut().write_all(body.as_bytes()).await?;
        let mut line = String::new();
        if s.read_line(&mut line).await? == 0 {
            return Err(std::io::Error::other("closed"));
        }
        let status: u16 = line
            .split(' ')
            .nth(1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| std::io::Error::other(format!("bad status line {line:?}")))?;
        let (mut length, mut chunked, mut retry_after, mut close) = (0usize, false, false, false);
        loop {
            line.clear();
            s.read_line(&mut line).await?;
            let l = line.trim_end();
            if l.is_empty() {
                break;
            }
            let (k, v) = l.split_once(':').unwrap_or((l, ""));
            let (k, v) = (k.to_ascii_lowercase(), v.trim());
            match k.as_str() {
                "content-length" => length = v.parse().unwrap_or(0),
                "transfer-encoding" => chunked = v.eq_ignore_ascii_case("chunked"),
                "retry-after" => retry_after = true,
                "connection" => close = v.eq_ignore_ascii_case("close"),
                _ => {}
            }
        }
        let mut bytes = Vec::new();
        if chunked {
            loop {
                line.clear();
                s.read_line(&mut line).await?;
                let n = usize::from_str_radix(line.trim(), 16).unwrap_or(0);
                let mut chunk = vec![0; n + 2];
                s.read_exact(&mut chunk).await?;
                if n == 0 {
                    break;
                }
                bytes.extend_from_slice(&chunk[..n]);
            }
        } else {
            bytes.resize(length, 0);
            s.read_exact(&mut bytes).await?;
        }
        if close {
            self.stream = None;
        }
        Ok(Answer {
            status,
            retry_after,
            body: serde_json::from_slice(&bytes).unwrap_or(Value::Null),
        })
    }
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
fn query(rng: &mut Rng, checker: &DenseChecker) -> (Value, Value) {
    let a = checker.free_config(rng, 0.1);
    let b = checker.free_config(rng, 0.1);
    let goal = if rng.below(4) == 0 {
        json!({"position": origins(&b)[5]})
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
        let checker = DenseChecker::new(&scene);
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
        // Gone from memory and the store.
        let g = conn.request("GET", &format!("/v1/scenes/{id}"), None).await;
        if g.status != 404 {
            shared.error(format!("GET {id} after DELETE: {} {}", g.status, g.body));
        }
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
        let checker = DenseChecker::new(&scene);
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
                if let Some(b) = rss_bytes(pid) {
                    peak.fetch_max(b, Ordering::Relaxed);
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
                        match DenseChecker::new(scene).verify(path) {
                            Ok(c) => n += c,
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
    if paths.is_empty() || tally.unloaded_us.is_empty() || tally.loaded_us.is_empty() {
        failed.push("too few plans to judge".into());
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
