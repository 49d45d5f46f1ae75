//! Queries on the paper scene: the paper's query on seeds 1..5, two seeded sets of random
//! queries (uniform: independent uniformly drawn valid configurations, whatever their
//! straight motion; hard: such pairs whose straight joint motion collides), invalid
//! endpoints, null motions and deadlines. Every returned path is re-checked densely by the
//! test kit's independent oracle (its own FK and distances, nothing of the core).

use crate::roadmap::paper;
use armplan_core::math::Real;
use armplan_core::planner::{Endpoint, EndpointError, Method, PlanOptions, PlanStatus, Prepared};
use armplan_core::robot::JointsError;
use armplan_core::sampling;
use armplan_core::scene::{self, PAPER_GOAL, PAPER_START};
use armplan_core::termination::Termination;
use armplan_testkit::{fixtures, oracle::Oracle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;
use std::time::Instant;

/// The dense re-check resolution (radians per joint between samples).
const DENSE: Real = 1e-3;

pub(crate) fn prepared(seed: u64) -> &'static Prepared {
    static CELLS: [OnceLock<Prepared>; 5] = [const { OnceLock::new() }; 5];
    CELLS[(seed - 1) as usize]
        .get_or_init(|| Prepared::build(paper(seed, 2000), &Termination::never()).unwrap())
}

/// The oracle of `prep`, which must be a paper scene (its wire form is the test kit's
/// fixture; the margin is the scene's).
fn dense(prep: &Prepared) -> Dense {
    assert_eq!(
        prep.scene().obstacles(),
        [scene::paper_box()],
        "a paper scene"
    );
    let mut oracle = Oracle::new(&fixtures::paper(2000))
        .expect("the oracle reads the paper scene")
        .with_step(DENSE);
    oracle.margin = prep.checker().margin();
    Dense(oracle)
}

struct Dense(Oracle);

impl Dense {
    /// Whether the motion through `waypoints` passes the oracle's dense check (a failure
    /// is printed with where it failed).
    fn path_valid(&self, waypoints: &[Vec<Real>]) -> bool {
        self.0
            .verify_joints(waypoints)
            .map_err(|e| eprintln!("oracle: {e}"))
            .is_ok()
    }
}

pub(crate) fn waypoints(path: &armplan_core::planner::Path) -> Vec<Vec<Real>> {
    (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect()
}

#[test]
fn paper_query_is_found_on_seeds_1_to_5_and_passes_the_dense_check() {
    for seed in 1..=5 {
        let prep = prepared(seed);
        let oracle = dense(prep);
        for optimize in [false, true] {
            let options = PlanOptions {
                optimize,
                ..Default::default()
            };
            let out = prep.plan(
                &Endpoint::Joints(PAPER_START.to_vec()),
                &Endpoint::Joints(PAPER_GOAL.to_vec()),
                &options,
                &Termination::never(),
            );
            assert!(out.status.is_found(), "seed {seed}");
            let path = out.path().unwrap().clone();
            let w = waypoints(&path);
            assert_eq!(w[0], PAPER_START.to_vec());
            assert_eq!(w[w.len() - 1], PAPER_GOAL.to_vec());
            assert!(oracle.path_valid(&w), "seed {seed} optimize {optimize}");
            if optimize {
                assert!(path.max_joint_step <= 0.8 + 1e-12);
            }
            eprintln!(
                "paper query seed {seed} optimize {optimize}: {:?}, {} waypoints, {:.1} cm, {:.2} rad, {:.0} us",
                out.method(),
                path.len(),
                path.cartesian_length,
                path.joint_length,
                out.timing.total
            );
        }
    }
}

pub(crate) fn random_valid(prep: &Prepared, rng: &mut ChaCha8Rng) -> Vec<Real> {
    sampling::random_valid(prep.checker(), rng, 1_000_000).expect("a valid configuration")
}

struct SetReport {
    solved: usize,
    total: usize,
    raw_len: f64,
    opt_len: f64,
    raw_joint: f64,
    opt_joint: f64,
    post_us: Vec<f64>,
}

/// A seeded set of random queries, named for what it holds.
#[derive(Clone, Copy, PartialEq)]
enum Set {
    /// Independent uniformly drawn valid configurations (rejection sampling over the joint
    /// box), no filter: what a client asking at random sends.
    Uniform,
    /// Uniform pairs whose straight joint motion collides: the roadmap must do the work.
    Hard,
}

fn run_set(prep: &Prepared, set: Set, n: usize, seed: u64) -> SetReport {
    let hard = set == Set::Hard;
    let oracle = dense(prep);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut r = SetReport {
        solved: 0,
        total: 0,
        raw_len: 0.0,
        opt_len: 0.0,
        raw_joint: 0.0,
        opt_joint: 0.0,
        post_us: Vec::new(),
    };
    let (mut both, mut raw_found) = (0usize, 0usize);
    while r.total < n {
        let a = random_valid(prep, &mut rng);
        let b = random_valid(prep, &mut rng);
        if hard && prep.checker().check_motion(&a, &b) {
            continue;
        }
        r.total += 1;
        let (sa, sb) = (Endpoint::Joints(a.clone()), Endpoint::Joints(b.clone()));
        let raw = prep.plan(
            &sa,
            &sb,
            &PlanOptions {
                optimize: false,
                ..Default::default()
            },
            &Termination::never(),
        );
        let t = Instant::now();
        let opt = prep.plan(&sa, &sb, &PlanOptions::default(), &Termination::never());
        let elapsed = t.elapsed().as_secs_f64() * 1e6;
        if let Some(p) = opt.path() {
            r.solved += 1;
            let w = waypoints(p);
            assert_eq!(w[0], a);
            assert_eq!(w[w.len() - 1], b);
            assert!(
                oracle.path_valid(&w),
                "optimised path collides: {a:?} -> {b:?}"
            );
            r.post_us
                .push(elapsed - opt.timing.table - opt.timing.connect);
        }
        if let Some(p) = raw.path() {
            raw_found += 1;
            assert!(oracle.path_valid(&waypoints(p)), "raw path collides");
        }
        if let (Some(p), Some(q)) = (raw.path(), opt.path()) {
            both += 1;
            r.raw_len += p.cartesian_length;
            r.opt_len += q.cartesian_length;
            r.raw_joint += p.joint_length;
            r.opt_joint += q.joint_length;
        }
    }
    let b = both.max(1) as f64;
    r.raw_len /= b;
    r.opt_len /= b;
    r.raw_joint /= b;
    r.opt_joint /= b;
    r.post_us.sort_by(f64::total_cmp);
    eprintln!(
        "{} set: solved {}/{} (raw table path {}), mean cartesian {:.1} -> {:.1} cm, mean joint {:.2} -> {:.2} rad, median query {:.0} us",
        if hard { "hard" } else { "uniform" },
        r.solved,
        r.total,
        raw_found,
        r.raw_len,
        r.opt_len,
        r.raw_joint,
        r.opt_joint,
        r.post_us.get(r.post_us.len() / 2).copied().unwrap_or(0.0)
    );
    r
}

/// Measured (seed 1 roadmap, query seed 11): 200 of 200 uniform pairs solved, every one
/// by the table path, mean Cartesian length 75.4 -> 59.1 cm after post-processing. The
/// assertion is what the planner achieves, so a single lost query fails it.
#[test]
fn uniform_random_queries_are_all_solved_and_never_collide() {
    let r = run_set(prepared(1), Set::Uniform, 200, 11);
    assert_eq!(r.solved, r.total, "{}/{}", r.solved, r.total);
    assert!(r.opt_len <= r.raw_len);
}

/// Measured (seed 1 roadmap, query seed 12): 200 of 200 hard pairs solved, mean
/// Cartesian length 106.1 -> 81.2 cm.
#[test]
fn hard_random_queries_are_all_solved_and_never_collide() {
    let r = run_set(prepared(1), Set::Hard, 200, 12);
    assert_eq!(r.solved, r.total, "{}/{}", r.solved, r.total);
    assert!(r.opt_len <= r.raw_len);
}

#[test]
fn invalid_endpoints_are_typed_outcomes() {
    let prep = prepared(2);
    let plan = |s: Endpoint, g: Endpoint| {
        prep.plan(&s, &g, &PlanOptions::default(), &Termination::never())
            .status
    };
    let goal = Endpoint::Joints(PAPER_GOAL.to_vec());
    // Inside the box: the forearm through it.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let colliding = loop {
        let q: Vec<Real> = prep
            .checker()
            .robot()
            .limits()
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        if !prep.checker().is_valid(&q) {
            break q;
        }
    };
    assert_eq!(
        plan(Endpoint::Joints(colliding), goal.clone()),
        PlanStatus::InvalidStart(EndpointError::InCollision)
    );
    assert!(matches!(
        plan(
            Endpoint::Joints(vec![0.0, -1.0, 0.0, 0.0, 0.0]),
            goal.clone()
        ),
        PlanStatus::InvalidStart(EndpointError::Joints(JointsError::OutOfLimits {
            index: 1,
            ..
        }))
    ));
    assert!(matches!(
        plan(goal.clone(), Endpoint::Joints(vec![0.0; 3])),
        PlanStatus::InvalidGoal(EndpointError::Joints(JointsError::WrongLength { .. }))
    ));
    assert!(matches!(
        plan(goal.clone(), Endpoint::position([100.0, 0.0, 0.0])),
        PlanStatus::InvalidGoal(EndpointError::Unreachable(_))
    ));
    // The centre of the box is reachable but every configuration there collides.
    assert_eq!(
        plan(goal.clone(), Endpoint::position(scene::PAPER_BOX_CENTER)),
        PlanStatus::InvalidGoal(EndpointError::InCollision)
    );
    assert_eq!(
        plan(goal, Endpoint::position([Real::NAN, 0.0, 0.0])),
        PlanStatus::InvalidGoal(EndpointError::NotFinite)
    );
}

#[test]
fn cartesian_goal_ends_exactly_at_the_chosen_ik_solution() {
    let prep = prepared(3);
    let out = prep.plan(
        &Endpoint::Joints(PAPER_START.to_vec()),
        &Endpoint::position([0.0, 20.0, 0.0]),
        &PlanOptions::default(),
        &Termination::never(),
    );
    assert!(out.status.is_found());
    let path = out.path().unwrap();
    let last = path.positions[path.len() - 1];
    let err = ((last[0] - 0.0).powi(2) + (last[1] - 20.0).powi(2) + last[2].powi(2)).sqrt();
    assert!(err < 1e-9, "{last:?}");
    assert!(dense(prep).path_valid(&waypoints(path)));
}

#[test]
fn an_expired_deadline_gives_no_path_promptly() {
    let prep = prepared(4);
    let out = prep.plan(
        &Endpoint::Joints(PAPER_START.to_vec()),
        &Endpoint::Joints(PAPER_GOAL.to_vec()),
        &PlanOptions::default(),
        &Termination::after(std::time::Duration::ZERO),
    );
    // The deadline passed in the roadmap stage: that is the last planner tried.
    assert_eq!(
        out.status,
        PlanStatus::NoPath {
            tried: Method::Roadmap
        }
    );
    assert!(out.stats.timed_out);
    // Promptly, in work rather than in time (a timed assert would be noise on a shared
    // machine): no roadmap pair and no local-planner iteration ran after the deadline;
    // at most the direct motion was checked.
    assert_eq!(out.stats.pairs_tried, 0, "{:?}", out.stats);
    assert_eq!(out.stats.local_iterations, 0, "{:?}", out.stats);
    assert!(out.stats.motion_checks <= 1, "{:?}", out.stats);
}

/// `plan_first` + `PlanRest::finish` (how the service splits a plan between its runtime
/// and its pool) answers exactly as `plan`: same status, method, path and counters, with
/// and without optimisation, for joint and Cartesian endpoints; a spent budget answers
/// `OverBudget` and nothing else.
#[test]
fn the_first_part_and_its_rest_answer_as_plan_does() {
    use armplan_core::planner::FirstPart;
    let prep = prepared(2);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let never = Termination::never();
    let mut queries: Vec<(Endpoint, Endpoint)> = (0..40)
        .map(|_| {
            (
                Endpoint::Joints(random_valid(prep, &mut rng)),
                Endpoint::Joints(random_valid(prep, &mut rng)),
            )
        })
        .collect();
    queries.push((
        Endpoint::Joints(PAPER_START.to_vec()),
        Endpoint::position([0.0, 20.0, 0.0]),
    ));
    queries.push((
        Endpoint::Joints(PAPER_START.to_vec()),
        Endpoint::Joints(vec![9.0; 5]),
    ));
    let (mut done, mut local, mut post) = (0, 0, 0);
    // Without neighbours the roadmap has no candidates: hard pairs reach the local planner.
    for (optimize, neighbours) in [(false, 8), (true, 8), (true, 0)] {
        let options = PlanOptions {
            optimize,
            neighbours,
            ..PlanOptions::default()
        };
        for (start, goal) in &queries {
            let whole = prep.plan(start, goal, &options, &never);
            let split = match prep.plan_first(start, goal, &options, &never, &never) {
                FirstPart::Done(o) => {
                    done += 1;
                    o
                }
                FirstPart::Rest(rest) => {
                    if rest.needs_local_planner() {
                        local += 1;
                    } else {
                        post += 1;
                    }
                    rest.finish(prep, &options, &never)
                }
                FirstPart::OverBudget => panic!("no budget to run out"),
            };
            assert_eq!(split.status, whole.status);
            assert_eq!(split.stats, whole.stats);
        }
    }
    assert!(done > 0 && local > 0 && post > 0, "{done} {local} {post}");
    // A spent budget stops the roadmap stage; the plan's own termination has not stopped.
    let spent = Termination::after(std::time::Duration::ZERO);
    let hard = queries
        .iter()
        .find(|(s, g)| {
            matches!(
                prep.plan_first(s, g, &PlanOptions::default(), &never, &never),
                FirstPart::Rest(_)
            )
        })
        .expect("a query that needs more than its first part");
    assert!(matches!(
        prep.plan_first(&hard.0, &hard.1, &PlanOptions::default(), &never, &spent),
        FirstPart::OverBudget
    ));
}

/// A table path's Cartesian length takes its roadmap part from the table (the sum of the
/// edges' build-time trace lengths) instead of integrating it again: it must equal the
/// integrated trace of its waypoints (to the table's f32 precision).
#[test]
fn a_table_paths_length_is_its_integrated_trace() {
    let prep = prepared(2);
    let robot = prep.checker().robot();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let options = PlanOptions {
        optimize: false,
        ..PlanOptions::default()
    };
    let mut roadmap = 0;
    for _ in 0..30 {
        let (a, b) = (random_valid(prep, &mut rng), random_valid(prep, &mut rng));
        let out = prep.plan(
            &Endpoint::Joints(a),
            &Endpoint::Joints(b),
            &options,
            &Termination::never(),
        );
        let Some(path) = out.path() else { continue };
        roadmap += usize::from(out.method() == Some(Method::Roadmap));
        let w: Vec<Vec<Real>> = (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect();
        let integrated: Real = w
            .windows(2)
            .map(|s| armplan_core::roadmap::trace_length(robot, &s[0], &s[1]))
            .sum();
        let err = (path.cartesian_length - integrated).abs();
        assert!(
            err <= 1e-5 * integrated.max(1.0),
            "{} vs {integrated}",
            path.cartesian_length
        );
    }
    assert!(roadmap >= 20, "{roadmap} roadmap answers of 30");
}
