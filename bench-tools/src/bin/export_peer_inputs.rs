//! Inputs and our own timings for the peer comparison in `bench/peers/` (scipy, OMPL).
//!
//! Two subcommands:
//!
//! - `export --out DIR [options]` writes, for the paper scene, everything the peers need to
//!   run on identical inputs, plus our results on them: the Monte-Carlo points (the very
//!   points our roadmap's Delaunay stage gets, and larger clouds from the same sampler),
//!   our tetrahedra, roadmap graphs at several node counts with our distance tables, a
//!   seeded set of start/goal queries with our planner's answers, and random
//!   configurations with our clearance (to check the peer's collision model against ours).
//!   Arrays are NPY files, the rest JSON (`meta.json`, `plans_ours.json`).
//! - `serve --dir DIR` loads those inputs and times ours on demand, one command per line
//!   on stdin, one JSON line per answer on stdout, so the comparison script can interleave
//!   our runs with the peer's in one process run (same load on a shared machine):
//!   `delaunay POINTS THREADS`, `apsp floyd_warshall|dijkstra N THREADS`,
//!   `plan FIRST COUNT`, `validity ROUNDS` (our cost per state check), `quit`.
//!
//! ```text
//! cargo run --release -p armplan-bench-tools --bin export_peer_inputs -- export --out bench/peers/results
//! ```

use armplan_core::all_pairs::{self, Engine, Graph};
use armplan_core::collision::CollisionChecker;
use armplan_core::delaunay::Tetrahedralization;
use armplan_core::math::Real;
use armplan_core::planner::{Endpoint, PlanOptions, PlanOutcome, PlanStatus, Prepared};
use armplan_core::roadmap::{self, Roadmap, RoadmapParams};
use armplan_core::sampling;
use armplan_core::scene::{Obstacle, Scene};
use armplan_core::termination::Termination;
use npyz::WriterBuilder;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(command) = args.first() else {
        return Err(USAGE.into());
    };
    let opts = Options::parse(&args[1..])?;
    match command.as_str() {
        "export" => export(&opts),
        "serve" => serve(&opts),
        _ => Err(USAGE.into()),
    }
}

const USAGE: &str = "usage: export_peer_inputs export --out DIR [--samples N] [--seed S] \
[--delaunay-sizes A,B] [--apsp-sizes A,B] [--queries N] [--query-seed S] [--runs N] \
[--time-limit SECONDS] [--model-checks N]\n       export_peer_inputs serve --dir DIR";

/// Command-line options (both subcommands; `serve` reads the rest from `meta.json`'s
/// neighbours, so it needs only `--dir`).
struct Options {
    dir: PathBuf,
    samples: usize,
    seed: u64,
    delaunay_sizes: Vec<usize>,
    apsp_sizes: Vec<usize>,
    queries: usize,
    query_seed: u64,
    runs: usize,
    time_limit: f64,
    model_checks: usize,
}

impl Options {
    fn parse(args: &[String]) -> Result<Self, Error> {
        let mut o = Options {
            dir: PathBuf::from("bench/peers/results"),
            samples: 2_000,
            seed: 1,
            delaunay_sizes: vec![2_000, 20_000, 100_000],
            apsp_sizes: vec![1_000, 2_000, 4_000],
            queries: 100,
            query_seed: 7,
            runs: 5,
            time_limit: 1.0,
            model_checks: 10_000,
        };
        let list = |v: &str| -> Result<Vec<usize>, Error> {
            v.split(',')
                .filter(|s| !s.is_empty())
                .map(|s| Ok(s.trim().parse()?))
                .collect()
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
            match flag.as_str() {
                "--out" | "--dir" => o.dir = PathBuf::from(value),
                "--samples" => o.samples = value.parse()?,
                "--seed" => o.seed = value.parse()?,
                "--delaunay-sizes" => o.delaunay_sizes = list(value)?,
                "--apsp-sizes" => o.apsp_sizes = list(value)?,
                "--queries" => o.queries = value.parse()?,
                "--query-seed" => o.query_seed = value.parse()?,
                "--runs" => o.runs = value.parse::<usize>()?.max(1),
                "--time-limit" => o.time_limit = value.parse()?,
                "--model-checks" => o.model_checks = value.parse()?,
                _ => return Err(format!("unknown option {flag}\n{USAGE}").into()),
            }
        }
        Ok(o)
    }
}

fn paper_scene(samples: usize, seed: u64) -> Scene {
    Scene::paper(RoadmapParams {
        samples,
        seed,
        ..Default::default()
    })
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Runs `f` `runs` times and returns the wall times in milliseconds.
fn time_runs<T>(runs: usize, mut f: impl FnMut() -> T) -> Vec<f64> {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            ms_since(t)
        })
        .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
}

// ---------------------------------------------------------------------------------------
// NPY files (`npyz`): the element types used here (f64, f32, u32, u8) in their default
// dtypes (native byte order, little-endian on the hosts we run on), C order.

/// Writes `data` (C order) as an NPY array of `shape`.
fn write_npy<T: npyz::AutoSerialize + Copy>(
    path: &Path,
    shape: &[usize],
    data: &[T],
) -> Result<(), Error> {
    assert_eq!(shape.iter().product::<usize>(), data.len(), "{path:?}");
    let shape: Vec<u64> = shape.iter().map(|&d| d as u64).collect();
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&shape)
        .writer(BufWriter::new(File::create(path)?))
        .begin_nd()?;
    writer.extend(data.iter().copied())?;
    writer.finish()?;
    Ok(())
}

/// Reads an NPY file written by [`write_npy`]: returns the shape and the data.
fn read_npy<T: npyz::Deserialize>(path: &Path) -> Result<(Vec<usize>, Vec<T>), Error> {
    let with_path = |e: std::io::Error| format!("{}: {e}", path.display());
    let file = File::open(path).map_err(with_path)?;
    let npy = npyz::NpyFile::new(BufReader::new(file)).map_err(with_path)?;
    let shape = npy.shape().iter().map(|&d| d as usize).collect();
    let data = npy.into_vec::<T>().map_err(with_path)?;
    Ok((shape, data))
}

// ---------------------------------------------------------------------------------------
// Inputs shared by `export` and `serve`.

/// The seeded query set: `count` uniform pairs (two random valid configurations), then
/// `count` hard pairs (the same, kept only when the straight joint motion is invalid).
fn queries(checker: &CollisionChecker, count: usize, seed: u64) -> Vec<(Vec<Real>, Vec<Real>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut random =
        || sampling::random_valid(checker, &mut rng, 1_000_000).expect("a valid configuration");
    let mut out = Vec::with_capacity(2 * count);
    while out.len() < count {
        out.push((random(), random()));
    }
    while out.len() < 2 * count {
        let (a, b) = (random(), random());
        if !checker.check_motion(&a, &b) {
            out.push((a, b));
        }
    }
    out
}

/// A roadmap graph of exactly `n` nodes: a roadmap of the paper scene whose node count
/// reaches `n`, cut to its first `n` nodes (nodes are point-major, so this drops the last
/// few points) and the edges among them.
fn graph_of_size(
    checker: &CollisionChecker,
    obstacles: &[armplan_core::scene::Obstacle],
    n: usize,
    seed: u64,
) -> (usize, Vec<(u32, u32, f32)>) {
    let mut samples = (n / 2 + n / 50 + 8).max(8);
    loop {
        let params = RoadmapParams {
            samples,
            seed,
            ..Default::default()
        };
        let rm =
            roadmap::build(checker, obstacles, &params, &Termination::never()).expect("roadmap");
        if rm.node_count() >= n {
            let edges = rm
                .edges()
                .iter()
                .copied()
                .filter(|&(a, b, _)| (a as usize) < n && (b as usize) < n)
                .collect();
            return (samples, edges);
        }
        samples += samples / 10 + 1;
    }
}

fn outcome_json(i: usize, kind: &str, out: &PlanOutcome, wall_us: f64) -> Value {
    let status = match &out.status {
        PlanStatus::Found { .. } => "found".to_string(),
        PlanStatus::NoPath { .. } => "no_path".to_string(),
        PlanStatus::InvalidStart(e) => format!("invalid_start: {e}"),
        PlanStatus::InvalidGoal(e) => format!("invalid_goal: {e}"),
    };
    let mut v = json!({
        "i": i,
        "kind": kind,
        "status": status,
        "found": out.path().is_some(),
        "method": out.path().and(out.method()).map(|m| m.name()),
        "time_us": out.timing.total,
        "wall_us": wall_us,
        "timed_out": out.stats.timed_out,
    });
    if let Some(p) = out.path() {
        v["cartesian_length"] = json!(p.cartesian_length);
        v["joint_length"] = json!(p.joint_length);
        v["max_joint_step"] = json!(p.max_joint_step);
        let waypoints: Vec<&[Real]> = (0..p.len()).map(|k| p.waypoint(k)).collect();
        v["waypoints"] = json!(waypoints);
    }
    v
}

fn plan_all(
    prep: &Prepared,
    qs: &[(Vec<Real>, Vec<Real>)],
    time_limit: f64,
) -> Vec<(PlanOutcome, f64)> {
    let options = PlanOptions::default();
    qs.iter()
        .map(|(a, b)| {
            let term = Termination::after(Duration::from_secs_f64(time_limit));
            let t = Instant::now();
            let out = prep.plan(
                &Endpoint::Joints(a.clone()),
                &Endpoint::Joints(b.clone()),
                &options,
                &term,
            );
            (out, t.elapsed().as_secs_f64() * 1e6)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// export

fn export(o: &Options) -> Result<(), Error> {
    let t_all = Instant::now();
    std::fs::create_dir_all(&o.dir)?;
    let dir = &o.dir;
    let scene = paper_scene(o.samples, o.seed);
    let checker = scene.checker()?;
    let robot = checker.robot().clone();
    let dof = robot.dof();
    let threads = rayon::current_num_threads();
    eprintln!(
        "export: paper scene, {} samples, seed {}",
        o.samples, o.seed
    );

    // The roadmap and planner first: its sampler call is the one the Delaunay points
    // repeat, and the assertion below proves it.
    let t = Instant::now();
    let prep = Prepared::build(scene.clone(), &Termination::never())?;
    let prepare_ms = ms_since(t);
    let rm: &Roadmap = prep.roadmap();
    let st = rm.stats();
    eprintln!(
        "export: roadmap {} points, {} nodes, {} edges in {prepare_ms:.0} ms",
        st.points, st.nodes, st.kept_edges
    );

    // Monte-Carlo points and our Delaunay on them.
    let mut delaunay = Vec::new();
    let mut sizes = o.delaunay_sizes.clone();
    if !sizes.contains(&o.samples) {
        sizes.insert(0, o.samples);
    }
    for &count in &sizes {
        let max_attempts = (count * armplan_core::defaults::ATTEMPTS_PER_SAMPLE) as u64;
        let s = sampling::sample(&checker, count, o.seed, max_attempts, &Termination::never())?;
        if count == o.samples {
            assert_eq!(s.points, rm.points(), "the roadmap's Delaunay input");
        }
        let flat: Vec<f64> = s.points.iter().flatten().copied().collect();
        let file = format!("points_{count}.npy");
        write_npy(&dir.join(&file), &[count, 3], &flat)?;
        let tet = Tetrahedralization::new(&s.points)?;
        let tets_file = format!("tets_{count}.npy");
        let tets: Vec<u32> = tet.tetrahedra().iter().flatten().copied().collect();
        write_npy(&dir.join(&tets_file), &[tets.len() / 4, 4], &tets)?;
        let runs = time_runs(o.runs, || Tetrahedralization::new(&s.points));
        let single = pool(1).install(|| time_runs(o.runs, || Tetrahedralization::new(&s.points)));
        eprintln!(
            "export: delaunay {count} points: {} tets, median {:.1} ms",
            tet.tetrahedra().len(),
            median(&runs)
        );
        delaunay.push(json!({
            "points": count,
            "file": file,
            "tets_file": tets_file,
            "tets": tet.tetrahedra().len(),
            "duplicates": tet.duplicate_count(),
            "sample_attempts": s.attempts,
            "ms_runs": runs,
            "ms_median": median(&runs),
            "ms_runs_1thread": single,
            "ms_median_1thread": median(&single),
        }));
    }

    // The planner's roadmap graph, for the FK check and the record.
    let n = rm.node_count();
    let configs: Vec<f64> = (0..n).flat_map(|k| rm.node_config(k).to_vec()).collect();
    let positions: Vec<f64> = (0..n).flat_map(|k| rm.node_position(k)).collect();
    write_npy(&dir.join("roadmap_configs.npy"), &[n, dof], &configs)?;
    write_npy(&dir.join("roadmap_positions.npy"), &[n, 3], &positions)?;
    let (e, w) = split_edges(rm.edges());
    write_npy(&dir.join("roadmap_edges.npy"), &[w.len(), 2], &e)?;
    write_npy(&dir.join("roadmap_weights.npy"), &[w.len()], &w)?;

    // All-pairs graphs of exact sizes, our tables and timings.
    let mut apsp = Vec::new();
    for &size in &o.apsp_sizes {
        let (samples, edges) = graph_of_size(&checker, scene.obstacles(), size, o.seed);
        let graph = Graph::from_edges(size, &edges)?;
        let term = Termination::never();
        let fw = all_pairs::compute(&graph, Engine::FloydWarshall, &term)?;
        let dj = all_pairs::compute(&graph, Engine::Dijkstra, &term)?;
        let (mut max_abs, mut reach_mismatch, mut reachable) = (0.0f64, 0usize, 0usize);
        for (&a, &b) in fw.dist_slice().iter().zip(dj.dist_slice()) {
            if a.is_finite() != b.is_finite() {
                reach_mismatch += 1;
            } else if a.is_finite() {
                reachable += 1;
                max_abs = max_abs.max((a as f64 - b as f64).abs());
            }
        }
        let (e, w) = split_edges(&edges);
        let (fe, fw_, fd) = (
            format!("graph_{size}_edges.npy"),
            format!("graph_{size}_weights.npy"),
            format!("graph_{size}_dist.npy"),
        );
        write_npy(&dir.join(&fe), &[w.len(), 2], &e)?;
        write_npy(&dir.join(&fw_), &[w.len()], &w)?;
        write_npy(&dir.join(&fd), &[size, size], dj.dist_slice())?;
        let fw_runs = time_runs(o.runs, || {
            all_pairs::compute(&graph, Engine::FloydWarshall, &term)
        });
        let dj_runs = time_runs(o.runs, || {
            all_pairs::compute(&graph, Engine::Dijkstra, &term)
        });
        eprintln!(
            "export: graph n={size} ({} edges, from {samples} samples): FW {:.1} ms, Dijkstra {:.1} ms",
            graph.edge_count(),
            median(&fw_runs),
            median(&dj_runs)
        );
        apsp.push(json!({
            "n": size,
            "edges": graph.edge_count(),
            "roadmap_samples": samples,
            "edges_file": fe,
            "weights_file": fw_,
            "dist_file": fd,
            "auto_engine": Engine::Auto.resolve(&graph).name(),
            "reachable_pairs": reachable,
            "fw_vs_dijkstra_max_abs": max_abs,
            "fw_vs_dijkstra_reach_mismatch": reach_mismatch,
            "fw_ms_runs": fw_runs,
            "fw_ms_median": median(&fw_runs),
            "dijkstra_ms_runs": dj_runs,
            "dijkstra_ms_median": median(&dj_runs),
        }));
    }

    // Queries and our planner's answers (one warm-up pass, then the recorded pass).
    let qs = queries(&checker, o.queries, o.query_seed);
    let flat: Vec<f64> = qs
        .iter()
        .flat_map(|(a, b)| a.iter().chain(b).copied())
        .collect();
    write_npy(&dir.join("queries.npy"), &[qs.len(), 2, dof], &flat)?;
    let _ = plan_all(&prep, &qs, o.time_limit);
    let results = plan_all(&prep, &qs, o.time_limit);
    // One answer a line.
    let mut plans = BufWriter::new(File::create(dir.join("plans_ours.json"))?);
    plans.write_all(b"[\n")?;
    for (i, (out, wall)) in results.iter().enumerate() {
        let kind = if i < o.queries { "uniform" } else { "hard" };
        serde_json::to_writer(&mut plans, &outcome_json(i, kind, out, *wall))?;
        plans.write_all(if i + 1 < results.len() { b",\n" } else { b"\n" })?;
    }
    plans.write_all(b"]\n")?;
    plans.flush()?;
    let found = results.iter().filter(|(r, _)| r.path().is_some()).count();
    eprintln!("export: {} queries, {found} found", qs.len());

    // The collision model check: random configurations (most far from the box) and
    // configurations along the straight motions of the hard queries (through it).
    let mut rng = ChaCha8Rng::seed_from_u64(o.query_seed ^ 0x5eed);
    let mut model_q: Vec<f64> = Vec::with_capacity(o.model_checks * dof);
    let half = o.model_checks / 2;
    for _ in 0..half {
        for &(lo, hi) in robot.limits() {
            model_q.push(rng.random_range(lo..=hi));
        }
    }
    let hard = &qs[o.queries..];
    let mut k = 0;
    while model_q.len() < o.model_checks * dof && !hard.is_empty() {
        let (a, b) = &hard[k % hard.len()];
        let s: f64 = rng.random_range(0.0..1.0);
        model_q.extend(a.iter().zip(b).map(|(x, y)| x + s * (y - x)));
        k += 1;
    }
    let count = model_q.len() / dof;
    let clearance: Vec<f64> = model_q
        .chunks_exact(dof)
        .map(|q| checker.clearance(q))
        .collect();
    let valid: Vec<u8> = model_q
        .chunks_exact(dof)
        .map(|q| checker.is_valid(q) as u8)
        .collect();
    write_npy(&dir.join("model_configs.npy"), &[count, dof], &model_q)?;
    write_npy(&dir.join("model_clearance.npy"), &[count], &clearance)?;
    write_npy(&dir.join("model_valid.npy"), &[count], &valid)?;

    // meta.json
    let dh = robot.dh().expect("the paper's arm is a DH robot");
    let joints: Vec<Value> = dh
        .joints()
        .iter()
        .map(|j| {
            json!({
                "alpha": j.alpha,
                "a": j.a,
                "d": j.d,
                "theta_offset": j.theta_offset,
                "min": j.min,
                "max": j.max,
            })
        })
        .collect();
    let obstacles: Vec<Value> = scene
        .obstacles()
        .iter()
        .map(|ob| match ob {
            Obstacle::Box {
                center,
                size,
                rotation,
            } => json!({
                "type": "box",
                "center": center,
                "size": size,
                "rotation": rotation,
            }),
            other => json!({ "type": format!("{other:?}") }),
        })
        .collect();
    let t = &st.timing_ms;
    let meta = json!({
        "scene": {
            "name": "paper",
            "samples": o.samples,
            "seed": o.seed,
            "margin": checker.margin(),
            "convention": format!("{:?}", dh.convention()),
            "joints": joints,
            "link_radii": dh.link_radii(),
            "obstacles": obstacles,
            "trace_step": armplan_core::defaults::TRACE_STEP,
        },
        "threads": threads,
        "runs": o.runs,
        "delaunay": delaunay,
        "roadmap": {
            "points": st.points,
            "nodes": st.nodes,
            "edges": st.kept_edges,
            "components": st.components,
            "largest_component": st.largest_component,
            "engine": st.engine,
            "prepare_ms": prepare_ms,
            "stage_ms": {
                "sampling": t.sampling,
                "delaunay": t.delaunay,
                "continuation": t.continuation,
                "edges": t.edges,
                "tables": t.tables,
                "total": t.total,
            },
        },
        "apsp": apsp,
        "queries": {
            "file": "queries.npy",
            "per_kind": o.queries,
            "seed": o.query_seed,
            "time_limit_s": o.time_limit,
            "plans_file": "plans_ours.json",
        },
        "model_check": {
            "configs_file": "model_configs.npy",
            "clearance_file": "model_clearance.npy",
            "valid_file": "model_valid.npy",
        },
        "export_s": t_all.elapsed().as_secs_f64(),
    });
    std::fs::write(dir.join("meta.json"), serde_json::to_string(&meta)? + "\n")?;
    eprintln!(
        "export: wrote {} in {:.1} s",
        dir.display(),
        t_all.elapsed().as_secs_f64()
    );
    Ok(())
}

fn split_edges(edges: &[(u32, u32, f32)]) -> (Vec<u32>, Vec<f32>) {
    let ends = edges.iter().flat_map(|&(a, b, _)| [a, b]).collect();
    let weights = edges.iter().map(|e| e.2).collect();
    (ends, weights)
}

// ---------------------------------------------------------------------------------------
// serve

fn serve(o: &Options) -> Result<(), Error> {
    let dir = &o.dir;
    let meta: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json"))?)?;
    // The few scalars serve needs, read back from our own meta.json.
    let scalar = |section: &str, key: &str| -> Result<&Value, Error> {
        let v = &meta[section][key];
        if v.is_number() {
            Ok(v)
        } else {
            Err(format!("meta.json has no number {section}.{key}").into())
        }
    };
    let samples = scalar("scene", "samples")?
        .as_u64()
        .ok_or("bad scene.samples")? as usize;
    let seed = scalar("scene", "seed")?.as_u64().ok_or("bad scene.seed")?;
    let time_limit = scalar("queries", "time_limit_s")?
        .as_f64()
        .ok_or("bad queries.time_limit_s")?;
    let prep = Prepared::build(paper_scene(samples, seed), &Termination::never())?;
    let (qshape, qflat) = read_npy::<f64>(&dir.join("queries.npy"))?;
    let dof = qshape[2];
    let qs: Vec<(Vec<Real>, Vec<Real>)> = qflat
        .chunks_exact(2 * dof)
        .map(|c| (c[..dof].to_vec(), c[dof..].to_vec()))
        .collect();
    let mut points: HashMap<usize, Vec<[f64; 3]>> = HashMap::new();
    let mut graphs: HashMap<usize, Graph> = HashMap::new();
    let mut pools: HashMap<usize, rayon::ThreadPool> = HashMap::new();

    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "{}", json!({ "ready": true }))?;
    stdout.flush()?;
    for line in stdin.lock().lines() {
        let line = line?;
        let words: Vec<&str> = line.split_whitespace().collect();
        let answer = match words.as_slice() {
            ["quit"] => break,
            ["delaunay", count, threads] => {
                let count: usize = count.parse()?;
                let pts = match points.entry(count) {
                    std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        let (_, flat) = read_npy::<f64>(&dir.join(format!("points_{count}.npy")))?;
                        e.insert(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
                    }
                };
                let pool = pools
                    .entry(threads.parse()?)
                    .or_insert_with_key(|&k| pool(k));
                let t = Instant::now();
                let tet = pool.install(|| Tetrahedralization::new(pts))?;
                let ms = ms_since(t);
                json!({ "ms": ms, "tets": tet.tetrahedra().len() })
            }
            ["apsp", engine, n, threads] => {
                let n: usize = n.parse()?;
                let engine = Engine::from_name(engine).ok_or("unknown engine")?;
                let graph = match graphs.entry(n) {
                    std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        let (_, ends) = read_npy::<u32>(&dir.join(format!("graph_{n}_edges.npy")))?;
                        let (_, w) = read_npy::<f32>(&dir.join(format!("graph_{n}_weights.npy")))?;
                        let edges: Vec<(u32, u32, f32)> = ends
                            .chunks_exact(2)
                            .zip(w)
                            .map(|(e, w)| (e[0], e[1], w))
                            .collect();
                        e.insert(Graph::from_edges(n, &edges)?)
                    }
                };
                let pool = pools
                    .entry(threads.parse()?)
                    .or_insert_with_key(|&k| pool(k));
                let t = Instant::now();
                let table =
                    pool.install(|| all_pairs::compute(graph, engine, &Termination::never()))?;
                let ms = ms_since(t);
                drop(table);
                json!({ "ms": ms })
            }
            ["validity", rounds] => {
                // The cost of one state check of ours (FK + capsules vs box), per state.
                let (_, flat) = read_npy::<f64>(&dir.join("model_configs.npy"))?;
                let checker = prep.checker();
                let runs = time_runs(rounds.parse::<usize>()?.max(1), || {
                    flat.chunks_exact(dof)
                        .filter(|q| checker.is_valid(q))
                        .count()
                });
                let per_state_ns = median(&runs) * 1e6 / (flat.len() / dof) as f64;
                json!({ "ns_per_state": per_state_ns })
            }
            ["plan", first, count] => {
                let first: usize = first.parse()?;
                let end = (first + count.parse::<usize>()?).min(qs.len());
                let results = plan_all(&prep, &qs[first..end], time_limit);
                let us: Vec<f64> = results.iter().map(|(r, _)| r.timing.total).collect();
                let wall: Vec<f64> = results.iter().map(|(_, w)| *w).collect();
                let found: Vec<bool> = results.iter().map(|(r, _)| r.path().is_some()).collect();
                json!({ "time_us": us, "wall_us": wall, "found": found })
            }
            _ => json!({ "error": format!("unknown command: {line}") }),
        };
        writeln!(stdout, "{answer}")?;
        stdout.flush()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<
        T: npyz::AutoSerialize + npyz::Deserialize + Copy + PartialEq + std::fmt::Debug,
    >(
        name: &str,
        descr: &str,
        data: &[T],
    ) {
        let path = std::env::temp_dir().join(format!(
            "export_peer_inputs_{}_{name}.npy",
            std::process::id()
        ));
        let shape = [2, 3, data.len() / 6];
        write_npy(&path, &shape, data).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"), "{name}");
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0, "{name}: header alignment");
        let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
        assert!(header.contains(&format!("'descr': '{descr}'")), "{header}");
        assert!(header.contains("'fortran_order': False"), "{header}");
        let (read_shape, read_data) = read_npy::<T>(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(read_shape, shape);
        assert_eq!(read_data, data);
    }

    #[test]
    fn npy_round_trips_each_dtype() {
        let f: Vec<f64> = (0..12).map(|k| k as f64 * 0.1 - 0.5).collect();
        round_trip("f64", "<f8", &f);
        let f: Vec<f32> = f.iter().map(|&x| x as f32).collect();
        round_trip("f32", "<f4", &f);
        round_trip(
            "u32",
            "<u4",
            &(0..12u32).map(|k| k * 1_000_003).collect::<Vec<_>>(),
        );
        round_trip("u8", "|u1", &(0..12u8).collect::<Vec<_>>());
        // The bytes after the header are the little-endian values.
        let path =
            std::env::temp_dir().join(format!("export_peer_inputs_{}_le.npy", std::process::id()));
        write_npy(&path, &[2], &[1u32, 0x0102_0304]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(&bytes[bytes.len() - 8..], &[1, 0, 0, 0, 4, 3, 2, 1]);
    }

    #[test]
    fn read_npy_rejects_a_wrong_dtype() {
        let path = std::env::temp_dir().join(format!(
            "export_peer_inputs_{}_dtype.npy",
            std::process::id()
        ));
        write_npy(&path, &[3], &[1.0f64, 2.0, 3.0]).unwrap();
        let err = read_npy::<u32>(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(err.contains("export_peer_inputs_"), "{err}");
    }

    #[test]
    fn non_finite_floats_are_null() {
        let v = json!({ "x": f64::NAN, "runs": [1.5, f64::INFINITY], "m": median(&[]) });
        assert_eq!(
            serde_json::to_string(&v).unwrap(),
            r#"{"m":null,"runs":[1.5,null],"x":null}"#
        );
    }
}
