//! Request bodies for the load test (`bench/loadtest.sh`): a seeded set of distinct
//! start/goal pairs on the paper scene, half of them *hard* (the straight joint motion
//! between start and goal collides, as our certified `check_motion` says) and half
//! *uniform* (two random valid configurations, whatever the straight motion does),
//! interleaved so that any run of consecutive bodies is half hard.
//!
//! ```text
//! cargo run --release -p armplan-bench-tools --bin loadtest_pairs -- \
//!     --scene-id ID --pairs 2000 --seed 7 --batch 16 --out DIR
//! ```
//!
//! Writes, one JSON body per line (so a load generator can cycle through them):
//! - `plan-table.jsonl`: `POST /v1/plan` bodies with `"optimize": false` (the table path);
//! - `plan-opt.jsonl`: the same pairs with the default (optimised) options;
//! - `batch.jsonl`: `POST /v1/plan/batch` bodies of `--batch` consecutive pairs each,
//!   default options (every pair in exactly one batch);
//! - `pairs.json`: `{"scene_id", "seed", "pairs", "hard", "uniform_straight_free"}`.
//!
//! `--scene-id` is the id the server gave the paper scene (`api/examples/paper-scene.json`);
//! the example checks that it is the hash of the scene it generates the pairs on, so the
//! hard/uniform split is computed on the very scene the server plans in.

use armplan_core::math::Real;
use armplan_core::roadmap::RoadmapParams;
use armplan_core::sampling;
use armplan_core::scene::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::PathBuf;

type Error = Box<dyn std::error::Error>;

const USAGE: &str = "usage: loadtest_pairs --scene-id ID --out DIR [--pairs N] [--seed S] \
[--batch B] [--samples N]";

struct Options {
    scene_id: String,
    out: PathBuf,
    pairs: usize,
    seed: u64,
    batch: usize,
    samples: usize,
}

impl Options {
    fn parse(args: &[String]) -> Result<Self, Error> {
        let mut o = Options {
            scene_id: String::new(),
            out: PathBuf::new(),
            pairs: 2_000,
            seed: 7,
            batch: 16,
            samples: 2_000,
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let value = it.next().ok_or(USAGE)?;
            match flag.as_str() {
                "--scene-id" => o.scene_id = value.clone(),
                "--out" => o.out = PathBuf::from(value),
                "--pairs" => o.pairs = value.parse()?,
                "--seed" => o.seed = value.parse()?,
                "--batch" => o.batch = value.parse()?,
                "--samples" => o.samples = value.parse()?,
                _ => return Err(USAGE.into()),
            }
        }
        if o.scene_id.is_empty() || o.out.as_os_str().is_empty() || o.pairs < 2 || o.batch == 0 {
            return Err(USAGE.into());
        }
        Ok(o)
    }
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let o = Options::parse(&args)?;
    let scene = Scene::paper(RoadmapParams {
        samples: o.samples,
        seed: 1,
        ..Default::default()
    });
    let id = scene.hash().id();
    if id != o.scene_id {
        return Err(format!(
            "the server's scene id {} is not the paper scene's ({id}) at {} samples",
            o.scene_id, o.samples
        )
        .into());
    }
    let checker = scene.checker()?;
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let mut random =
        || sampling::random_valid(&checker, &mut rng, 1_000_000).expect("a valid configuration");
    // Alternate uniform and hard pairs; keep only distinct (start, goal) pairs.
    let mut seen = HashSet::new();
    let mut pairs: Vec<(Vec<Real>, Vec<Real>)> = Vec::with_capacity(o.pairs);
    let (mut hard, mut uniform_free) = (0usize, 0usize);
    while pairs.len() < o.pairs {
        let want_hard = pairs.len() % 2 == 1;
        let (a, b) = (random(), random());
        let free = checker.check_motion(&a, &b);
        if want_hard && free {
            continue;
        }
        let key: Vec<u64> = a.iter().chain(&b).map(|v| v.to_bits()).collect();
        if !seen.insert(key) {
            continue;
        }
        if want_hard {
            hard += 1;
        } else if free {
            uniform_free += 1;
        }
        pairs.push((a, b));
    }

    std::fs::create_dir_all(&o.out)?;
    // serde_json writes each f64 in its shortest round-trip form: the server reads back
    // exactly these values.
    let query =
        |(a, b): &(Vec<Real>, Vec<Real>)| json!({"start": {"joints": a}, "goal": {"joints": b}});
    let (mut table, mut opt) = (String::new(), String::new());
    for p in &pairs {
        let q = query(p);
        let body = json!({"scene_id": id, "start": q["start"], "goal": q["goal"],
                          "options": {"optimize": false}});
        writeln!(table, "{body}")?;
        writeln!(
            opt,
            "{}",
            json!({"scene_id": id, "start": q["start"], "goal": q["goal"]})
        )?;
    }
    let mut batch = String::new();
    for chunk in pairs.chunks(o.batch) {
        let qs: Vec<Value> = chunk.iter().map(query).collect();
        writeln!(batch, "{}", json!({"scene_id": id, "queries": qs}))?;
    }
    std::fs::write(o.out.join("plan-table.jsonl"), table)?;
    std::fs::write(o.out.join("plan-opt.jsonl"), opt)?;
    std::fs::write(o.out.join("batch.jsonl"), batch)?;
    let summary = json!({"scene_id": id, "seed": o.seed, "pairs": pairs.len(), "hard": hard,
                         "uniform_straight_free": uniform_free, "batch": o.batch});
    std::fs::write(o.out.join("pairs.json"), format!("{summary}\n"))?;
    eprintln!(
        "{} distinct pairs ({hard} hard; {uniform_free} of the uniform ones straight-free), \
         written to {}",
        pairs.len(),
        o.out.display()
    );
    Ok(())
}
