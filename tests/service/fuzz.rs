//! Bad input at volume: scene, plan, batch, FK and IK bodies through the router, the same
//! extractor ([`armplan::extract::Json`]), conversion (`convert`) and handlers the server
//! runs. Inputs come from structured generators (scenes and requests with interesting
//! numbers, shapes and lengths) and from byte-level mutations of the example bodies
//! (`api/examples/*.json`): flipped, inserted, deleted and duplicated bytes, numbers
//! replaced by `1e400`, `NaN`, huge integers, deep nesting, truncation; with the right, a
//! wrong or no `Content-Type`.
//!
//! Every answer must be one of the documented statuses: `200`/`202`, or a typed problem
//! (`application/problem+json`, `status` and `code` agreeing) of `400`, `404`, `413`,
//! `415` or `422`, or `503` with `Retry-After` (the bounded build pool); never `500`, never
//! a panic, never longer than [`HANG`], and the process never past [`RSS_LIMIT`] of
//! resident memory. The count of executions is printed.
//!
//! `ARMPLAN_FUZZ_CASES` sets the number of generated requests (default [`CASES`]);
//! `ARMPLAN_FUZZ_LOG=FILE` writes each case to `FILE` before it runs. The long run is
//! `ARMPLAN_FUZZ_CASES=2000000 cargo test --test service fuzz_every -- --nocapture`.

use std::collections::BTreeMap;
use std::f64::consts::FRAC_1_SQRT_2;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use armplan::config::{Config, Limits};
use armplan_api::ProblemCode;
use axum::Router;
use axum::body::Body;
use axum::http::Request;
use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, TestCaseError, TestRunner};
use serde_json::{Value, json};

use crate::common::*;

/// Generated requests per run by default (CI).
const CASES: u32 = 100_000;
/// The longest any one answer may take.
const HANG: Duration = Duration::from_secs(10);
/// The most resident memory the test process may reach: past it an input allocates
/// without bound (the service's own bounds keep every request far below it).
const RSS_LIMIT: u64 = 2 << 30;
/// Samples of the fuzz service's prepared scene (also its `--max-samples`).
const FUZZ_SAMPLES: usize = 48;

const ROUTES: [&str; 5] = [
    "/v1/scenes",
    "/v1/plan",
    "/v1/plan/batch",
    "/v1/fk",
    "/v1/ik",
];

/// Small bounds, so that a generated scene that is valid builds in milliseconds and a
/// generated plan cannot compute for long.
fn fuzz_config(dir: &std::path::Path) -> Config {
    Config {
        limits: Limits {
            body_bytes: 64 << 10,
            samples: FUZZ_SAMPLES,
            obstacles: 8,
            mesh_triangles: 48,
            batch: 4,
            wait_ms: 50,
            timeout_ms: 20,
            export_points: 100,
            build_ms: 10_000,
            ..Limits::default()
        },
        build_concurrency: 1,
        build_queue: 2,
        cache_bytes: 64 << 20,
        ..config(Some(dir))
    }
}

/// The prepared scene of the fuzz service (the example bodies are rewritten to it, so
/// that their mutations reach endpoint validation and planning).
fn fuzz_scene() -> Value {
    paper(FUZZ_SAMPLES)
}

/// The example request bodies, with their scenes replaced by [`fuzz_scene`].
fn corpus() -> Vec<(usize, Vec<u8>)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("api/examples");
    let route_of = |name: &str| match name {
        "paper-scene.json" | "scene-ur5.json" => Some(0),
        "plan-paper.json" | "plan-joints-to-position.json" => Some(1),
        "batch.json" => Some(2),
        "fk.json" => Some(3),
        "ik.json" => Some(4),
        _ => None,
    };
    let mut out = Vec::new();
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    for name in names {
        let Some(route) = route_of(&name) else {
            continue;
        };
        let mut v: Value =
            serde_json::from_slice(&std::fs::read(dir.join(&name)).unwrap()).unwrap();
        if route == 0 && name == "paper-scene.json" {
            v = fuzz_scene();
        } else if route == 0 {
            v["roadmap"] = json!({"samples": FUZZ_SAMPLES});
        }
        if v.get("scene").is_some() {
            v["scene"] = fuzz_scene();
        }
        if let Some(o) = v.get_mut("options").and_then(Value::as_object_mut) {
            o.insert("wait_ms".into(), json!(50));
            o.insert("timeout_ms".into(), json!(20));
        }
        out.push((route, serde_json::to_vec(&v).unwrap()));
    }
    assert!(out.len() >= 7, "the example bodies were not found");
    out
}

// ---- structured generators ----------------------------------------------------------

/// Numbers worth trying: ordinary ones, zeros, signs, extremes, the bounds of the
/// service (coordinates up to 1e6) and just past them.
fn number() -> BoxedStrategy<Value> {
    prop_oneof![
        4 => (-40.0f64..40.0).prop_map(|x| json!(x)),
        1 => (-8i64..8).prop_map(|x| json!(x)),
        1 => prop::sample::select(vec![
            0.0, -0.0, 1e-320, -1e-320, 1e-9, 0.5, 1.0, -1.0, 3.15, -3.15, 6.3, 1e6,
            1.000_001e6, -1e6, 1e12, 1e300, -1e300, f64::MAX, f64::MIN, f64::EPSILON,
        ])
        .prop_map(|x| json!(x)),
        1 => prop::sample::select(vec![u64::MAX, 1 << 53, 4_294_967_296, 65_536, 10_001])
            .prop_map(|x| json!(x)),
    ]
    .boxed()
}

/// A small natural number, sometimes huge.
fn count() -> BoxedStrategy<Value> {
    prop_oneof![
        4 => (0u64..80).prop_map(|x| json!(x)),
        1 => prop::sample::select(vec![u64::MAX, 1 << 32, 10_000, 1_000_000]).prop_map(|x| json!(x)),
        1 => number(),
    ]
    .boxed()
}

fn vec3() -> BoxedStrategy<Value> {
    prop_oneof![
        8 => prop::collection::vec(number(), 3).prop_map(Value::from),
        1 => prop::collection::vec(number(), 0..6).prop_map(Value::from),
    ]
    .boxed()
}

fn quat() -> BoxedStrategy<Value> {
    prop_oneof![
        Just(json!([1, 0, 0, 0])),
        Just(json!([FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0, 0])),
        Just(json!([0, 0, 0, 0])),
        Just(json!([-1, 0, 0, 0])),
        prop::collection::vec(number(), 0..6).prop_map(Value::from),
    ]
    .boxed()
}

/// Every obstacle type, with degenerate, inverted (negative sizes), flat and
/// out-of-range-index variants among the generated ones.
fn obstacle() -> BoxedStrategy<Value> {
    let index = prop_oneof![8 => 0u64..6, 1 => Just(u64::MAX), 1 => Just(1 << 32)];
    let triangle = prop::collection::vec(index, 3).prop_map(Value::from);
    prop_oneof![
        4 => (vec3(), vec3(), prop::option::of(quat())).prop_map(|(c, s, r)| {
            let mut o = json!({"type": "box", "center": c, "size": s});
            if let Some(r) = r {
                o["rotation"] = r;
            }
            o
        }),
        4 => (vec3(), number()).prop_map(|(c, r)| json!({"type": "sphere", "center": c, "radius": r})),
        4 => (vec3(), number(), number(), prop::option::of(quat())).prop_map(|(c, r, h, q)| {
            let mut o = json!({"type": "cylinder", "center": c, "radius": r, "height": h});
            if let Some(q) = q {
                o["rotation"] = q;
            }
            o
        }),
        4 => (vec3(), vec3(), number())
            .prop_map(|(a, b, r)| json!({"type": "capsule", "a": a, "b": b, "radius": r})),
        4 => prop::collection::vec(vec3(), 0..60).prop_map(|p| json!({"type": "convex", "points": p})),
        4 => (
            prop::collection::vec(vec3(), 0..60),
            prop::collection::vec(triangle, 0..60)
        )
            .prop_map(|(v, t)| json!({"type": "mesh", "vertices": v, "triangles": t})),
        4 => (vec3(), number())
            .prop_map(|(n, o)| json!({"type": "halfspace", "normal": n, "offset": o})),
        1 => Just(json!({"type": "torus", "radius": 1})),
        1 => Just(json!({"center": [0, 0, 0]})),
    ]
    .boxed()
}

fn joint() -> BoxedStrategy<Value> {
    (
        number(),
        number(),
        number(),
        number(),
        number(),
        prop::option::of(number()),
    )
        .prop_map(|(alpha, a, d, min, max, off)| {
            let mut j = json!({"alpha": alpha, "a": a, "d": d, "min": min, "max": max});
            if let Some(off) = off {
                j["theta_offset"] = off;
            }
            j
        })
        .boxed()
}

/// Presets (known and not), and DH tables of every length (none, wrong, too many),
/// limits min > max, radii of every count.
fn robot() -> BoxedStrategy<Value> {
    prop_oneof![
        6 => Just(json!("pi-5dof")),
        1 => Just(json!("ur5")),
        1 => Just(json!("ur10")),
        1 => Just(json!("")),
        3 => (
            prop::sample::select(vec!["modified", "standard", "other"]),
            prop::collection::vec(joint(), 0..10),
            prop_oneof![
                number(),
                prop::collection::vec(number(), 0..10).prop_map(Value::from)
            ]
        )
            .prop_map(|(c, j, r)| json!({"convention": c, "joints": j, "link_radius": r})),
    ]
    .boxed()
}

fn roadmap() -> BoxedStrategy<Value> {
    (
        prop::option::of(count()),
        prop::option::of(count()),
        prop::option::of(number()),
        prop::option::of(count()),
        prop::option::of(count()),
        prop::option::of(number()),
        prop::option::of(prop::sample::select(vec![
            "auto",
            "floyd_warshall",
            "dijkstra",
            "bellman",
        ])),
    )
        .prop_map(|(samples, seed, margin, sheets, phi_grid, step, engine)| {
            let mut o = serde_json::Map::new();
            for (k, v) in [
                ("samples", samples),
                ("seed", seed),
                ("margin", margin),
                ("sheets", sheets),
                ("phi_grid", phi_grid),
                ("max_edge_step", step),
                ("engine", engine.map(Value::from)),
            ] {
                if let Some(v) = v {
                    o.insert(k.into(), v);
                }
            }
            Value::Object(o)
        })
        .boxed()
}

fn scene() -> BoxedStrategy<Value> {
    prop_oneof![
        // Mostly the prepared scene: the request goes on to its endpoints and options.
        3 => Just(fuzz_scene()),
        4 => (
            robot(),
            prop::collection::vec(obstacle(), 0..4),
            prop::option::of(roadmap())
        )
            .prop_map(|(r, o, p)| {
                let mut s = json!({"robot": r, "obstacles": o});
                if let Some(p) = p {
                    s["roadmap"] = p;
                }
                s
            }),
        1 => (prop::collection::vec(obstacle(), 0..20))
            .prop_map(|o| json!({"robot": "pi-5dof", "obstacles": o, "roadmap": {"samples": 16}})),
    ]
    .boxed()
}

fn joints() -> BoxedStrategy<Value> {
    prop_oneof![
        6 => prop::collection::vec(-3.2f64..3.2, 5).prop_map(|j| json!(j)),
        2 => prop::collection::vec(number(), 0..12).prop_map(Value::from),
        1 => Just(json!([1.11, 1.23, -0.13, -4.07, 0.0])),
    ]
    .boxed()
}

fn endpoint() -> BoxedStrategy<Value> {
    prop_oneof![
        4 => joints().prop_map(|j| json!({"joints": j})),
        3 => (
            vec3(),
            prop::option::of(number()),
            prop::option::of(prop::sample::select(vec!["up", "down", "left"])),
            prop::option::of(prop::sample::select(vec!["front", "back"]))
        )
            .prop_map(|(p, phi, e, s)| {
                let mut o = json!({"position": p});
                if let Some(phi) = phi {
                    o["phi"] = phi;
                }
                if let Some(e) = e {
                    o["elbow"] = json!(e);
                }
                if let Some(s) = s {
                    o["shoulder"] = json!(s);
                }
                o
            }),
        1 => (joints(), vec3()).prop_map(|(j, p)| json!({"joints": j, "position": p})),
        1 => Just(json!({})),
        1 => Just(json!([0, 0, 0])),
    ]
    .boxed()
}

fn options() -> BoxedStrategy<Value> {
    (
        prop::option::of(prop_oneof![(0u64..60).prop_map(Value::from), count()]),
        prop::option::of(any::<bool>()),
        prop::option::of(prop_oneof![(0u64..25).prop_map(Value::from), count()]),
        prop::option::of(number()),
        prop::option::of(count()),
    )
        .prop_map(|(wait, optimize, timeout, step, seed)| {
            let mut o = serde_json::Map::new();
            for (k, v) in [
                ("wait_ms", wait),
                ("optimize", optimize.map(Value::from)),
                ("timeout_ms", timeout),
                ("step", step),
                ("seed", seed),
            ] {
                if let Some(v) = v {
                    o.insert(k.into(), v);
                }
            }
            Value::Object(o)
        })
        .boxed()
}

fn scene_ref() -> BoxedStrategy<(Option<Value>, Option<Value>)> {
    prop_oneof![
        6 => scene().prop_map(|s| (None, Some(s))),
        1 => prop::sample::select(vec![
            "0123456789abcdef0123456789abcdef", "../../etc/passwd", "", "x"
        ])
        .prop_map(|id| (Some(json!(id)), None)),
        1 => scene().prop_map(|s| (Some(json!("x")), Some(s))),
        1 => Just((None, None)),
    ]
    .boxed()
}

/// A structured request: `(route index, body)`.
fn structured() -> BoxedStrategy<(usize, Vec<u8>)> {
    let plan = (
        scene_ref(),
        endpoint(),
        endpoint(),
        prop::option::of(options()),
    )
        .prop_map(|((id, s), a, b, o)| {
            let mut v = json!({"start": a, "goal": b});
            if let Some(id) = id {
                v["scene_id"] = id;
            }
            if let Some(s) = s {
                v["scene"] = s;
            }
            if let Some(o) = o {
                v["options"] = o;
            }
            (1, v)
        });
    let batch = (
        scene_ref(),
        prop::collection::vec((endpoint(), endpoint()), 0..7),
        prop::option::of(options()),
    )
        .prop_map(|((id, s), q, o)| {
            let queries: Vec<Value> = q
                .into_iter()
                .map(|(a, b)| json!({"start": a, "goal": b}))
                .collect();
            let mut v = json!({"queries": queries});
            if let Some(id) = id {
                v["scene_id"] = id;
            }
            if let Some(s) = s {
                v["scene"] = s;
            }
            if let Some(o) = o {
                v["options"] = o;
            }
            (2, v)
        });
    let fk = (robot(), joints()).prop_map(|(r, j)| (3, json!({"robot": r, "joints": j})));
    let ik = (
        robot(),
        vec3(),
        prop::option::of(number()),
        prop::option::of(count()),
        prop::option::of(joints()),
    )
        .prop_map(|(r, p, phi, grid, seed)| {
            let mut v = json!({"robot": r, "position": p});
            if let Some(phi) = phi {
                v["phi"] = phi;
            }
            if let Some(g) = grid {
                v["phi_grid"] = g;
            }
            if let Some(s) = seed {
                v["seed"] = s;
            }
            (4, v)
        });
    prop_oneof![
        3 => scene().prop_map(|s| (0, s)),
        4 => plan,
        2 => batch,
        1 => fk,
        1 => ik,
    ]
    .prop_map(|(route, v)| (route, serde_json::to_vec(&v).unwrap()))
    .boxed()
}

// ---- byte-level mutations -----------------------------------------------------------

/// Tokens JSON text can carry that a `serde_json::Value` cannot (or that sit at the edge
/// of a type): infinities, NaN, integers past `u64`, negative counts.
const TOKENS: &[&str] = &[
    "1e400",
    "-1e400",
    "1e-400",
    "NaN",
    "Infinity",
    "-Infinity",
    "18446744073709551616",
    "-1",
    "-0",
    "0.0",
    "1e308",
    "123456789012345678901234567890",
    "null",
    "true",
    "\"\"",
    "[]",
    "{}",
    "\"\\ud800\"",
    "\"\u{0}\"",
];

#[derive(Clone, Debug)]
enum Mutation {
    FlipByte(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Duplicate(usize, usize),
    /// Replaces the `n`th number of the text by a token.
    Token(usize, usize),
    /// Wraps the body in `n` levels of arrays or objects.
    Nest(usize, bool),
    Truncate(usize),
}

fn mutation() -> BoxedStrategy<Mutation> {
    prop_oneof![
        2 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::FlipByte(i, b)),
        1 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        1 => (any::<usize>(), prop::sample::select(TOKENS.to_vec()))
            .prop_map(|(i, t)| Mutation::Insert(i, t.as_bytes().to_vec())),
        1 => (any::<usize>(), 1usize..16).prop_map(|(i, n)| Mutation::Delete(i, n)),
        1 => (any::<usize>(), 1usize..64).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
        4 => (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::Token(i, t)),
        1 => (prop_oneof![1usize..200, 100_000usize..200_000], any::<bool>())
            .prop_map(|(n, a)| Mutation::Nest(n, a)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
    .boxed()
}

fn apply(body: &mut Vec<u8>, m: &Mutation) {
    let len = body.len().max(1);
    match m {
        Mutation::FlipByte(i, b) => {
            if !body.is_empty() {
                let i = i % body.len();
                body[i] ^= b | 1;
            }
        }
        Mutation::Insert(i, bytes) => {
            let i = i % (body.len() + 1);
            body.splice(i..i, bytes.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let i = i % len;
            let end = (i + n).min(body.len());
            if i < end {
                body.drain(i..end);
            }
        }
        Mutation::Duplicate(i, n) => {
            let i = i % len;
            let end = (i + n).min(body.len());
            if i < end {
                let copy = body[i..end].to_vec();
                body.splice(end..end, copy);
            }
        }
        Mutation::Token(n, t) => {
            let starts: Vec<usize> = (0..body.len())
                .filter(|&k| {
                    (body[k].is_ascii_digit() || body[k] == b'-')
                        && (k == 0 || !(body[k - 1].is_ascii_digit() || body[k - 1] == b'.'))
                })
                .collect();
            if !starts.is_empty() {
                let s = starts[n % starts.len()];
                let mut e = s + 1;
                while e < body.len() && b"0123456789.eE+-".contains(&body[e]) {
                    e += 1;
                }
                body.splice(s..e, TOKENS[*t].bytes());
            }
        }
        Mutation::Nest(n, arrays) => {
            let (open, close): (&[u8], &[u8]) = if *arrays {
                (b"[", b"]")
            } else {
                (b"{\"scene\":", b"}")
            };
            let mut out = open.repeat(*n);
            out.extend_from_slice(body);
            out.extend_from_slice(&close.repeat(*n));
            *body = out;
        }
        Mutation::Truncate(i) => body.truncate(i % len),
    }
}

/// A mutated example or structured body.
fn mutated() -> BoxedStrategy<(usize, Vec<u8>)> {
    let seeds = corpus();
    let base = prop_oneof![
        3 => prop::sample::select(seeds),
        1 => structured(),
    ];
    (base, prop::collection::vec(mutation(), 1..5))
        .prop_map(|((route, mut body), ms)| {
            for m in &ms {
                apply(&mut body, m);
            }
            (route, body)
        })
        .boxed()
}

#[derive(Clone, Debug)]
enum ContentType {
    Json,
    Other(&'static str),
    None,
}

fn content_type() -> BoxedStrategy<ContentType> {
    prop_oneof![
        30 => Just(ContentType::Json),
        1 => prop::sample::select(vec![
            "text/plain",
            "application/x-www-form-urlencoded",
            "application/json-patch",
            "application/problem+json",
            "APPLICATION/JSON; charset=latin1",
            "application/jsonx",
            "",
            "multipart/form-data; boundary=x",
        ])
        .prop_map(ContentType::Other),
        1 => Just(ContentType::None),
    ]
    .boxed()
}

/// One fuzz case: a route, a content type and a body.
fn case() -> BoxedStrategy<(usize, ContentType, Vec<u8>)> {
    (
        prop_oneof![1 => structured(), 1 => mutated()],
        content_type(),
        prop_oneof![12 => Just(None), 1 => (0..ROUTES.len()).prop_map(Some)],
    )
        .prop_map(|((route, body), ct, other)| (other.unwrap_or(route), ct, body))
        .boxed()
}

// ---- the oracle ---------------------------------------------------------------------

/// Checks one answer; the problem code (or `"ok"`) for the coverage table.
async fn request(app: &Router, route: &str, ct: &ContentType, body: Vec<u8>) -> String {
    let mut req = Request::builder().method("POST").uri(route);
    match ct {
        ContentType::Json => req = req.header("content-type", "application/json"),
        ContentType::Other(t) => req = req.header("content-type", *t),
        ContentType::None => {}
    }
    let started = Instant::now();
    let r = tokio::time::timeout(HANG, send(app, req.body(Body::from(body)).unwrap()))
        .await
        .unwrap_or_else(|_| panic!("no answer within {HANG:?}: a hang"));
    let elapsed = started.elapsed();
    assert!(elapsed < HANG, "took {elapsed:?}");
    let rss = rss_bytes();
    assert!(
        rss < RSS_LIMIT,
        "the process grew to {rss} bytes: unbounded allocation"
    );
    let status = r.status.as_u16();
    match status {
        200 | 202 => {
            assert!(r.body.is_object(), "a success answer is a JSON object");
            "ok".to_owned()
        }
        400 | 404 | 413 | 415 | 422 | 503 => {
            assert_eq!(
                r.headers["content-type"], "application/problem+json",
                "{:?}",
                r.body
            );
            let problem: armplan_api::Problem = serde_json::from_value(r.body.clone())
                .unwrap_or_else(|e| panic!("not a problem body ({e}): {:?}", r.body));
            assert_eq!(problem.status, status);
            assert_eq!(problem.code.http_status(), status, "{:?}", r.body);
            if status == 503 {
                assert!(r.headers.contains_key("retry-after"));
                assert!(matches!(
                    problem.code,
                    ProblemCode::Overloaded | ProblemCode::BuildTimeout
                ));
            }
            problem.code.as_str().to_owned()
        }
        _ => panic!("status {status} is not a documented answer: {:?}", r.body),
    }
}

/// This process's resident memory (Linux; 0 elsewhere).
fn rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

struct Fuzz {
    rt: tokio::runtime::Runtime,
    app: Router,
    _dir: tempfile::TempDir,
}

impl Fuzz {
    fn new() -> Self {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (app, state) = service(fuzz_config(dir.path()));
        rt.block_on(async {
            let r = call(&app, "POST", "/v1/scenes", Some(&fuzz_scene())).await;
            assert!(r.status == 200 || r.status == 202, "{:?}", r.body);
            assert!(state.scenes().flush(Duration::from_secs(60)).await);
            assert_eq!(state.scenes().ready_count(), 1);
        });
        Self { rt, app, _dir: dir }
    }
}

fn cases() -> u32 {
    std::env::var("ARMPLAN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES)
}

#[test]
fn fuzz_every_body_gets_a_documented_answer() {
    let fuzz = Fuzz::new();
    let codes: Mutex<BTreeMap<String, u64>> = Mutex::default();
    let cases = cases();
    let mut runner = TestRunner::new(RunnerConfig {
        cases,
        failure_persistence: None,
        max_shrink_iters: 200,
        ..RunnerConfig::default()
    });
    let started = Instant::now();
    let result = runner.run(&case(), |(route, ct, body)| {
        // The case about to run, for a crash that takes the process down.
        if let Ok(p) = std::env::var("ARMPLAN_FUZZ_LOG") {
            std::fs::write(
                &p,
                format!("{route} {ct:?} {}", String::from_utf8_lossy(&body)),
            )
            .ok();
        }
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            fuzz.rt
                .block_on(request(&fuzz.app, ROUTES[route], &ct, body.clone()))
        }));
        match outcome {
            Ok(code) => {
                *codes.lock().unwrap().entry(code).or_default() += 1;
                Ok(())
            }
            Err(p) => Err(TestCaseError::fail(format!(
                "{} with {:?} {}: {}",
                ROUTES[route],
                ct,
                String::from_utf8_lossy(&body[..body.len().min(2000)]),
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_default()
            ))),
        }
    });
    let codes = codes.into_inner().unwrap();
    let executions: u64 = codes.values().sum();
    eprintln!(
        "fuzz: {executions} executions in {:.1} s; answers by code: {codes:?}",
        started.elapsed().as_secs_f64()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    // The generators reach deep: every kind of rejection, and successes, were seen.
    if cases >= 5_000 {
        for code in [
            "ok",
            "malformed_json",
            "invalid_request",
            "unsupported_media_type",
            "invalid_robot",
            "invalid_obstacle",
            "invalid_params",
            "invalid_joints",
            "invalid_position",
            "start_invalid",
            "unreachable",
            "limit_exceeded",
            "unknown_scene",
        ] {
            assert!(codes.contains_key(code), "no {code} answer in {codes:?}");
        }
    }
}

// ---- named edge cases ---------------------------------------------------------------

async fn post(app: &Router, route: &str, ct: Option<&str>, body: Vec<u8>) -> Reply {
    let mut req = Request::builder().method("POST").uri(route);
    if let Some(ct) = ct {
        req = req.header("content-type", ct);
    }
    send(app, req.body(Body::from(body)).unwrap()).await
}

#[tokio::test]
async fn fuzz_deeply_nested_json_is_malformed_not_a_stack_overflow() {
    let (app, _) = service(config(None));
    for depth in [200, 10_000, 1_000_000] {
        for (open, close) in [("[", "]"), ("{\"a\":", "}")] {
            let body = format!("{}{}", open.repeat(depth), close.repeat(depth));
            for route in ROUTES {
                let r = post(&app, route, Some("application/json"), body.clone().into()).await;
                assert!(
                    [400, 413, 422].contains(&r.status.as_u16()),
                    "{route} depth {depth}: {}",
                    r.status
                );
            }
        }
    }
    // Nesting inside a scene field.
    let body = format!(
        "{{\"robot\": \"pi-5dof\", \"obstacles\": {}{}}}",
        "[".repeat(5000),
        "]".repeat(5000)
    );
    let r = post(&app, "/v1/scenes", Some("application/json"), body.into()).await;
    assert!([400, 422].contains(&r.status.as_u16()), "{:?}", r.body);
}

#[tokio::test]
async fn fuzz_giant_bodies_and_arrays_are_refused_by_size_or_limit() {
    let (app, state) = service(config(None));
    let limit = state.config().limits.body_bytes;
    // Over the body limit: 413 whatever the content (well-formed or not).
    let over = vec![b' '; limit + 1];
    let r = post(&app, "/v1/scenes", Some("application/json"), over).await;
    assert_eq!(r.code(), "body_too_large");
    // Under it, but with a huge array: the mesh bound, before any geometry.
    let n = 150_000;
    let verts = vec!["[0,0,0]"; n].join(",");
    let tris = vec!["[0,1,2]"; n].join(",");
    let body = format!(
        "{{\"robot\":\"pi-5dof\",\"obstacles\":[{{\"type\":\"mesh\",\"vertices\":[{verts}],\"triangles\":[{tris}]}}]}}"
    );
    assert!(body.len() < limit);
    let started = Instant::now();
    let r = post(&app, "/v1/scenes", Some("application/json"), body.into()).await;
    assert_eq!(r.code(), "limit_exceeded", "{:?}", r.body);
    assert_eq!(r.field(), "obstacles[0].vertices");
    assert!(started.elapsed() < Duration::from_secs(5));
    // Too many obstacles.
    let many = vec![r#"{"type":"sphere","center":[30,30,30],"radius":1}"#; 300].join(",");
    let body = format!("{{\"robot\":\"pi-5dof\",\"obstacles\":[{many}]}}");
    let r = post(&app, "/v1/scenes", Some("application/json"), body.into()).await;
    assert_eq!(r.code(), "limit_exceeded");
    assert_eq!(r.field(), "obstacles");
    // A joint vector of 500,000 entries: wrong DoF, a typed 422.
    let joints = vec!["0.1"; 500_000].join(",");
    let body = format!("{{\"robot\":\"pi-5dof\",\"joints\":[{joints}]}}");
    let r = post(&app, "/v1/fk", Some("application/json"), body.into()).await;
    assert_eq!(r.code(), "invalid_joints");
    // An empty body, an empty object and empty arrays.
    for (route, body) in [
        ("/v1/scenes", ""),
        ("/v1/scenes", "{}"),
        ("/v1/scenes", r#"{"robot": "pi-5dof", "obstacles": []}"#),
        ("/v1/plan/batch", r#"{"scene_id": "x", "queries": []}"#),
        ("/v1/fk", r#"{"robot": "pi-5dof", "joints": []}"#),
        (
            "/v1/scenes",
            r#"{"robot": {"convention": "modified", "joints": [], "link_radius": 1}}"#,
        ),
    ] {
        let r = post(&app, route, Some("application/json"), body.into()).await;
        assert!(
            [200, 202, 400, 422].contains(&r.status.as_u16()),
            "{route} {body}: {:?}",
            r.body
        );
    }
    state.scenes().cancel_builds();
}

#[tokio::test]
async fn fuzz_numbers_json_cannot_carry_are_typed_rejections() {
    let (app, _) = service(config(None));
    let scene = |x: &str| {
        format!(
            r#"{{"robot":"pi-5dof","obstacles":[{{"type":"box","center":[{x},0,0],"size":[1,1,1]}}]}}"#
        )
    };
    for (x, code) in [
        ("1e400", "malformed_json"),
        ("-1e400", "malformed_json"),
        ("NaN", "malformed_json"),
        ("Infinity", "malformed_json"),
        ("1e7", "invalid_obstacle"),
        ("1.7976931348623157e308", "invalid_obstacle"),
    ] {
        let r = post(
            &app,
            "/v1/scenes",
            Some("application/json"),
            scene(x).into(),
        )
        .await;
        assert_eq!(r.code(), code, "{x}: {:?}", r.body);
    }
    // min > max, inverted and degenerate shapes.
    for (body, code, field) in [
        (
            r#"{"robot":{"convention":"modified","joints":[{"alpha":0,"a":0,"d":1,"min":1,"max":-1}],"link_radius":0.5}}"#,
            "invalid_robot",
            "robot.joints[0].min",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"box","center":[0,0,0],"size":[-1,1,1]}]}"#,
            "invalid_obstacle",
            "obstacles[0].size[0]",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"sphere","center":[0,0,0],"radius":0}]}"#,
            "invalid_obstacle",
            "obstacles[0].radius",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"convex","points":[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]}]}"#,
            "invalid_obstacle",
            "obstacles[0].points",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"mesh","vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,3]]}]}"#,
            "invalid_obstacle",
            "obstacles[0].triangles[0][2]",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"mesh","vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,4294967296]]}]}"#,
            // Past u32: a shape error; inside the tagged obstacle, serde's path stops at
            // the obstacle.
            "invalid_request",
            "obstacles[0]",
        ),
        (
            r#"{"robot":"pi-5dof","obstacles":[{"type":"halfspace","normal":[0,0,0],"offset":1}]}"#,
            "invalid_obstacle",
            "obstacles[0].normal",
        ),
    ] {
        let r = post(&app, "/v1/scenes", Some("application/json"), body.into()).await;
        assert_eq!((r.code(), r.field()), (code, field), "{body}: {:?}", r.body);
    }
}
