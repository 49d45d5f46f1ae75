//! What a scene change costs, stage by stage, in the core (issue 17's profile).
//!
//! Builds the robot layer of each arm once (timed), then prepares `--changes` seeded
//! scene changes from it and prints one JSON line per arm with the medians and p99 of:
//! the scene layer computed fresh from the robot layer (`scene_layer_ms`), the same
//! repaired from the parent scene's layer (`repair_ms`), the whole preparation without
//! tables (`prepare_ms`: scene layer repaired, graph, indexes), the first plan on it
//! (searched, `first_plan_ms`, default options), the background tables
//! (`tables_ms`), the first plan with tables (`plan_with_tables_ms`) and, for reference,
//! one full build from scratch (`full_build_ms`, robot layer included).
//!
//! Changes: `paper` moves the paper's box by 1-5 cm or adds a second box of 3-8 cm;
//! `panda` and `ur5` prepare a new seeded table-top workcell (15 boxes and cylinders)
//! each time, so every obstacle but the table is new.
//!
//! ```text
//! cargo run --release -p armplan-bench-tools --bin scene_change -- paper panda --changes 50
//! ```

use armplan_core::planner::{Endpoint, PlanOptions, Prepared};
use armplan_core::roadmap::{RoadmapParams, RobotLayer, SceneLayer};
use armplan_core::robot::{self, Robot};
use armplan_core::sampling;
use armplan_core::scene::{self, IDENTITY_ROTATION, Obstacle, Scene};
use armplan_core::termination::Termination;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use std::sync::Arc;
use std::time::Instant;

type Error = Box<dyn std::error::Error>;

const USAGE: &str = "usage: scene_change ARM... [--changes N] [--seed S]  (arms: paper panda ur5)";

fn main() -> Result<(), Error> {
    let (mut arms, mut changes, mut seed) = (Vec::new(), 50usize, 3u64);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--changes" => changes = args.next().ok_or(USAGE)?.parse()?,
            "--seed" => seed = args.next().ok_or(USAGE)?.parse()?,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            arm => arms.push(arm.to_owned()),
        }
    }
    if arms.is_empty() {
        return Err(USAGE.into());
    }
    for arm in &arms {
        run(arm, changes, seed)?;
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn summary(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    json!({"median": at(0.5), "p99": at(0.99), "max": at(1.0)})
}

fn run(arm: &str, changes: usize, seed: u64) -> Result<(), Error> {
    let term = Termination::never();
    let robot: Robot = match arm {
        "paper" => Robot::pi_5dof(),
        "panda" | "ur5" => robot::preset(arm).ok_or("no such preset")?,
        _ => return Err(format!("unknown arm {arm}\n{USAGE}").into()),
    };
    let params = RoadmapParams::default();
    let base: Vec<Obstacle> = if arm == "paper" {
        vec![scene::paper_box()]
    } else {
        scene::workcell(seed)
    };
    let first = Scene::new(robot.clone(), base.clone(), params)?;
    let t = Instant::now();
    let full = Prepared::build(first.clone(), &term)?;
    let full_build_ms = ms(t);
    let t = Instant::now();
    let layer = Arc::new(RobotLayer::build(
        &first.checker()?.robot_only(),
        &params,
        &term,
    )?);
    let layer_ms = ms(t);
    let parent = Prepared::from_layer(first.clone(), layer.clone(), None, &term)?;
    let parent_layer = parent.scene_layer().ok_or("no scene layer")?.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut fresh, mut repair, mut prepare, mut plan, mut tables, mut planned) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut found, mut found_tables, mut checked_edges) = (0, 0, 0);
    for c in 0..changes {
        let obstacles = if arm == "paper" {
            change_paper(&mut rng, c)
        } else {
            scene::workcell(seed + 1 + c as u64)
        };
        let s = Scene::new(robot.clone(), obstacles.clone(), params)?;
        let checker = s.checker()?;
        let t = Instant::now();
        SceneLayer::new(&layer, &checker, s.obstacles(), &term)?;
        fresh.push(ms(t));
        let t = Instant::now();
        let repaired = SceneLayer::repair(&parent_layer, &layer, &checker, s.obstacles(), &term)?;
        repair.push(ms(t));
        checked_edges += repaired.stats().edge_checks;
        let t = Instant::now();
        let p = Prepared::from_layer(s.clone(), layer.clone(), Some(&parent_layer), &term)?;
        prepare.push(ms(t));
        let (a, b) = loop {
            let a = sampling::random_valid(&checker, &mut rng, 100_000).ok_or("no valid")?;
            let b = sampling::random_valid(&checker, &mut rng, 100_000).ok_or("no valid")?;
            if !checker.check_motion(&a, &b) || c.is_multiple_of(2) {
                break (a, b);
            }
        };
        let (start, goal) = (Endpoint::Joints(a), Endpoint::Joints(b));
        let t = Instant::now();
        let out = p.plan(&start, &goal, &PlanOptions::default(), &term);
        plan.push(ms(t));
        found += usize::from(out.status.is_found());
        let t = Instant::now();
        let ready = p.with_tables(&term)?;
        tables.push(ms(t));
        let t = Instant::now();
        let out = ready.plan(&start, &goal, &PlanOptions::default(), &term);
        planned.push(ms(t));
        found_tables += usize::from(out.status.is_found());
    }
    let s = layer.stats();
    println!(
        "{}",
        json!({
            "arm": arm,
            "changes": changes,
            "robot_layer": {
                "ms": layer_ms,
                "nodes": layer.node_count(),
                "edges": layer.edge_count(),
                "capsules": s.capsules,
                "index_ms": s.index_ms,
                "bytes": layer.bytes(),
            },
            "full_build_ms": full_build_ms,
            "full_build_nodes": full.roadmap().node_count(),
            "scene_layer_ms": summary(fresh),
            "repair_ms": summary(repair),
            "repair_edge_checks_mean": checked_edges as f64 / changes as f64,
            "prepare_ms": summary(prepare),
            "first_plan_ms": summary(plan),
            "first_plans_found": found,
            "tables_ms": summary(tables),
            "plan_with_tables_ms": summary(planned),
            "plans_with_tables_found": found_tables,
        })
    );
    Ok(())
}

/// The paper's box moved by 1-5 cm (even changes) or a second box of 3-8 cm added
/// (odd), within the arm's reach and clear of its base column.
fn change_paper(rng: &mut ChaCha8Rng, c: usize) -> Vec<Obstacle> {
    let Obstacle::Box {
        center,
        size,
        rotation,
    } = scene::paper_box()
    else {
        unreachable!("the paper's obstacle is a box")
    };
    if c.is_multiple_of(2) {
        let dir: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let norm = dir.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
        let d = rng.random_range(1.0..5.0);
        vec![Obstacle::Box {
            center: std::array::from_fn(|k| center[k] + dir[k] / norm * d),
            size,
            rotation,
        }]
    } else {
        let r = rng.random_range(12.0..28.0);
        let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let side = rng.random_range(3.0..8.0);
        vec![
            scene::paper_box(),
            Obstacle::Box {
                center: [r * a.cos(), r * a.sin(), rng.random_range(3.0..25.0)],
                size: [side; 3],
                rotation: IDENTITY_ROTATION,
            },
        ]
    }
}
