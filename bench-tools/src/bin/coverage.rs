//! Coverage of the prepared tables: which method answers seeded random valid start/goal
//! pairs on a prepared scene (issue 16's measure), per arm.
//!
//! For each scene named on the command line, builds the roadmap (timed), draws `--pairs`
//! seeded pairs of uniformly random valid configurations, half of them "hard" (their
//! straight joint motion collides), plans each with the default options and with
//! `optimize: false`, and prints one JSON line: the method distribution (`roadmap`,
//! `direct`, `local`, `no_path`), the share answered without the local planner, the
//! build's statistics, the medians and p99 of the table path's core compute and the
//! local planner's time where it ran (`--neighbours 0` sends every query past the roadmap,
//! to measure the local planner alone; `--recheck-iterations N` re-plans every `no_path`
//! with an N-iteration local planner, to tell hard pairs from unsolvable ones;
//! `--table-repeat N` plans each table-path query N times, for profiles of it;
//! `--export-no-path DIR` writes every `no_path` pair of the URDF scenes as a
//! `bench/mbm/` problem file, for `bench/mbm/run_ompl.py --problems DIR --time-limit 5`;
//! `--trajectory` times every optimised path found (1 rad/s, 2 rad/s^2, default blend)
//! with its blends certified, and reports that time, how often a blend had to shrink and
//! how often timing failed).
//!
//! Scenes: `paper` (the paper's arm and box), `ur5-dh` (the UR5 DH example scene of
//! `api/examples/scene-ur5.json`), `ur5` and `panda` (the URDF presets in a seeded
//! table-top workcell of 15 boxes and cylinders, the collision bench's).
//!
//! ```text
//! cargo run --release -p armplan-bench-tools --bin coverage -- paper ur5-dh ur5 panda --pairs 200
//! ```

use armplan_core::collision::CollisionChecker;
use armplan_core::math::Real;
use armplan_core::planner::{Endpoint, Method, PlanOptions, PlanStatus, Prepared, time_path};
use armplan_core::roadmap::RoadmapParams;
use armplan_core::robot::{self, Convention, Joint, Robot};
use armplan_core::sampling;
use armplan_core::scene::{self, Obstacle, Scene};
use armplan_core::termination::Termination;
use armplan_core::trajectory::TrajectoryOptions;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

type Error = Box<dyn std::error::Error>;

const USAGE: &str = "usage: coverage SCENE... [--pairs N] [--seed S] [--recheck-iterations N] [--neighbours K] [--table-repeat N] [--export-no-path DIR] [--trajectory]  (scenes: paper ur5-dh ur5 panda)";

fn main() -> Result<(), Error> {
    let mut names = Vec::new();
    let (mut pairs, mut seed, mut recheck) = (200usize, 11u64, 0usize);
    let mut neighbours = PlanOptions::default().neighbours;
    let mut repeat = 1usize;
    let mut export: Option<std::path::PathBuf> = None;
    let mut timed = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--pairs" => pairs = args.next().ok_or(USAGE)?.parse()?,
            "--seed" => seed = args.next().ok_or(USAGE)?.parse()?,
            "--recheck-iterations" => recheck = args.next().ok_or(USAGE)?.parse()?,
            "--neighbours" => neighbours = args.next().ok_or(USAGE)?.parse()?,
            "--table-repeat" => repeat = args.next().ok_or(USAGE)?.parse()?,
            "--export-no-path" => export = Some(args.next().ok_or(USAGE)?.into()),
            "--trajectory" => timed = true,
            _ if a.starts_with("--") => return Err(USAGE.into()),
            _ => names.push(a),
        }
    }
    if names.is_empty() {
        return Err(USAGE.into());
    }
    for name in names {
        let scene = scene_named(&name)?;
        let t = Instant::now();
        let prep = Prepared::build(scene, &Termination::never())?;
        let build_ms = t.elapsed().as_secs_f64() * 1e3;
        let qs = draw_pairs(prep.checker(), pairs, seed);
        let full = PlanOptions {
            neighbours,
            ..Default::default()
        };
        let raw = PlanOptions {
            optimize: false,
            ..full.clone()
        };
        let mut local_us = Vec::new();
        let (mut traj_us, mut traj_waypoints) = (Vec::new(), Vec::new());
        let (mut traj_reduced, mut traj_failed) = (0usize, 0usize);
        let (mut table_checks, mut table_pairs) = (Vec::new(), Vec::new());
        let (mut table_connect, mut table_table) = (Vec::new(), Vec::new());
        let mut counts = [0usize; 4];
        let mut rechecked = 0;
        let mut hard_counts = [0usize; 4];
        let (mut table_us, mut full_us) = (Vec::new(), Vec::new());
        for (k, (a, b)) in qs.iter().enumerate() {
            let (s, g) = (Endpoint::Joints(a.clone()), Endpoint::Joints(b.clone()));
            let out = prep.plan(&s, &g, &full, &Termination::never());
            let slot = match out.status {
                PlanStatus::Found { method, .. } => match method {
                    Method::Roadmap => 0,
                    Method::Direct => 1,
                    Method::Local => 2,
                },
                _ => 3,
            };
            counts[slot] += 1;
            if let (3, Some(dir)) = (slot, &export) {
                export_problem(dir, &name, k, prep.scene(), a, b)?;
            }
            if slot == 3 && recheck > 0 {
                let long = PlanOptions {
                    local_iterations: recheck,
                    ..full.clone()
                };
                let out = prep.plan(&s, &g, &long, &Termination::never());
                rechecked += usize::from(matches!(out.status, PlanStatus::Found { .. }));
            }
            if k % 2 == 1 {
                hard_counts[slot] += 1;
            }
            full_us.push(out.timing.total);
            if let (true, Some(path)) = (timed, out.path()) {
                let w: Vec<Vec<Real>> =
                    (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect();
                let dof = w[0].len();
                let t = Instant::now();
                let r = time_path(
                    prep.checker(),
                    &w,
                    &vec![1.0; dof],
                    &vec![2.0; dof],
                    &TrajectoryOptions::default(),
                );
                traj_us.push(t.elapsed().as_secs_f64() * 1e6);
                match r {
                    Ok(r) => {
                        traj_waypoints.push(w.len() as f64);
                        traj_reduced += usize::from(
                            r.max_deviation < TrajectoryOptions::default().max_deviation,
                        );
                    }
                    Err(_) => traj_failed += 1,
                }
            }
            if slot >= 2 {
                local_us.push(out.timing.local);
            }
            let mut out = prep.plan(&s, &g, &raw, &Termination::never());
            for _ in 1..repeat {
                out = prep.plan(&s, &g, &raw, &Termination::never());
            }
            if matches!(
                out.status,
                PlanStatus::Found {
                    method: Method::Roadmap | Method::Direct,
                    ..
                }
            ) {
                table_us.push(out.timing.total);
                table_checks.push(f64::from(out.stats.motion_checks));
                table_connect.push(out.timing.connect);
                table_table.push(out.timing.table);
                table_pairs.push(f64::from(out.stats.pairs_tried));
            }
        }
        let found = counts[0] + counts[1] + counts[2];
        let stats = prep.roadmap().stats();
        println!(
            "{}",
            json!({
                "scene": name,
                "pairs": qs.len(),
                "build_ms": build_ms,
                "nodes": stats.nodes,
                "edges": stats.kept_edges,
                "components": stats.components,
                "largest_component": stats.largest_component,
                "table_bytes": stats.table_bytes,
                "stage_ms": {
                    "sampling": stats.timing_ms.sampling,
                    "delaunay": stats.timing_ms.delaunay,
                    "continuation": stats.timing_ms.continuation,
                    "edges": stats.timing_ms.edges,
                    "tables": stats.timing_ms.tables,
                },
                "methods": {"roadmap": counts[0], "direct": counts[1], "local": counts[2], "no_path": counts[3]},
                "hard_methods": {"roadmap": hard_counts[0], "direct": hard_counts[1], "local": hard_counts[2], "no_path": hard_counts[3]},
                "no_path_solved_by_long_local": rechecked,
                "without_local": (counts[0] + counts[1]) as f64 / found.max(1) as f64,
                "table_path_motion_checks": {"median": quantile(&mut table_checks, 0.5), "p99": quantile(&mut table_checks, 0.99)},
                "table_path_pairs_tried": {"median": quantile(&mut table_pairs, 0.5), "p99": quantile(&mut table_pairs, 0.99)},
                "table_path_stage_us": {"connect_median": quantile(&mut table_connect, 0.5), "table_median": quantile(&mut table_table, 0.5)},
                "table_path_us": {"median": quantile(&mut table_us, 0.5), "p99": quantile(&mut table_us, 0.99)},
                "local_planner_us": {"median": quantile(&mut local_us, 0.5), "p99": quantile(&mut local_us, 0.99), "mean": local_us.iter().sum::<f64>() / local_us.len().max(1) as f64},
                "trajectory": {"timed": traj_us.len(), "median_us": quantile(&mut traj_us, 0.5), "p99_us": quantile(&mut traj_us, 0.99), "median_waypoints": quantile(&mut traj_waypoints, 0.5), "deviation_reduced": traj_reduced, "failed": traj_failed},
                "optimised_us": {"median": quantile(&mut full_us, 0.5), "p99": quantile(&mut full_us, 0.99)},
            })
        );
    }
    Ok(())
}

/// Writes a `no_path` pair of a URDF-preset scene as a `bench/mbm/` problem file (the
/// scene in the wire format, boxes and cylinders only). Other scenes are skipped.
fn export_problem(
    dir: &std::path::Path,
    name: &str,
    k: usize,
    scene: &Scene,
    a: &[Real],
    b: &[Real],
) -> Result<(), Error> {
    if name != "ur5" && name != "panda" {
        return Ok(());
    }
    let obstacles: Vec<serde_json::Value> = scene
        .obstacles()
        .iter()
        .filter_map(|o| match o {
            Obstacle::Box {
                center,
                size,
                rotation,
            } => Some(json!({"type": "box", "center": center, "size": size, "rotation": rotation})),
            Obstacle::Cylinder {
                center,
                radius,
                height,
                rotation,
            } => Some(
                json!({"type": "cylinder", "center": center, "radius": radius,
                             "height": height, "rotation": rotation}),
            ),
            _ => None,
        })
        .collect();
    std::fs::create_dir_all(dir)?;
    let problem = json!({
        "scene": {"robot": name, "obstacles": obstacles, "roadmap": {"margin": scene.params().margin}},
        "start": a, "goal": b, "family": "coverage", "robot": name, "index": k,
    });
    std::fs::write(
        dir.join(format!("{name}-{k:04}.json")),
        serde_json::to_string(&problem)?,
    )?;
    Ok(())
}

/// `n` pairs of valid configurations, alternately any pair and a pair whose straight
/// motion collides.
fn draw_pairs(c: &CollisionChecker, n: usize, seed: u64) -> Vec<(Vec<Real>, Vec<Real>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let a = sampling::random_valid(c, &mut rng, 1_000_000).expect("a valid configuration");
        let b = sampling::random_valid(c, &mut rng, 1_000_000).expect("a valid configuration");
        if out.len() % 2 == 0 || !c.check_motion(&a, &b) {
            out.push((a, b));
        }
    }
    out
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn scene_named(name: &str) -> Result<Scene, Error> {
    Ok(match name {
        "paper" => Scene::paper(RoadmapParams::default()),
        "ur5-dh" => {
            let tau = 2.0 * PI;
            let j = |alpha, a, d, lim: Real| Joint::new(alpha, a, d, -lim, lim);
            let robot = Robot::new(
                Convention::Standard,
                vec![
                    j(FRAC_PI_2, 0.0, 0.089159, tau),
                    j(0.0, -0.425, 0.0, tau),
                    j(0.0, -0.39225, 0.0, PI),
                    j(FRAC_PI_2, 0.0, 0.10915, tau),
                    j(-FRAC_PI_2, 0.0, 0.09465, tau),
                    j(0.0, 0.0, 0.0823, tau),
                ],
                &[0.06, 0.05, 0.04, 0.04, 0.04, 0.03],
            )?;
            let yaw = PI / 4.0;
            Scene::new(
                robot,
                vec![
                    Obstacle::HalfSpace {
                        normal: [0.0, 0.0, 1.0],
                        offset: -0.08,
                    },
                    Obstacle::Box {
                        center: [0.35, 0.35, 0.2],
                        size: [0.2, 0.2, 0.4],
                        rotation: [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()],
                    },
                ],
                RoadmapParams {
                    samples: 3000,
                    seed: 7,
                    margin: 0.005,
                    max_edge_step: 0.8,
                    ..Default::default()
                },
            )?
        }
        "ur5" | "panda" => Scene::new(
            robot::preset(name).ok_or("no such preset")?,
            scene::workcell(7),
            RoadmapParams::default(),
        )?,
        _ => return Err(format!("unknown scene {name}\n{USAGE}").into()),
    })
}
