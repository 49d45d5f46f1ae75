//! Staging of a query: the first part (endpoints, roadmap, direct motion; bounded, cheap
//! enough to run where the caller is) and the rest (the local planner, post-processing),
//! which may move to another thread ([`PlanRest`]); then re-verification and measuring.

use super::connection::roadmap_path;
use super::endpoints::{null_motion, pick_free, resolve};
use super::outcome::*;
use super::{Endpoint, PlanOptions, Prepared, optimise, refine, rrt};
use crate::roadmap::trace_length_from;
use crate::robot::{Joints, joint_distance, max_joint_step};
use crate::termination::Termination;
use std::time::Instant;

fn us(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

pub(super) fn plan(
    prep: &Prepared,
    start: &Endpoint,
    goal: &Endpoint,
    options: &PlanOptions,
    term: &Termination,
) -> PlanOutcome {
    match first(prep, start, goal, options, term, None) {
        FirstPart::Done(outcome) => outcome,
        FirstPart::Rest(rest) => rest.finish(prep, options, term),
        // Not without a budget (see `first`); answered as a deadline stop would be.
        FirstPart::OverBudget => PlanOutcome {
            status: PlanStatus::NoPath {
                tried: Method::Roadmap,
            },
            timing: Timing::default(),
            stats: PlanStats {
                timed_out: true,
                ..PlanStats::default()
            },
        },
    }
}

/// Where a plan stands after its first part (see [`Prepared::plan_first`]).
#[derive(Debug)]
pub enum FirstPart {
    /// The plan is complete.
    Done(PlanOutcome),
    /// The rest of the plan, for [`PlanRest::finish`]: the local planner, or the
    /// post-processing of the path found.
    Rest(PlanRest),
    /// The budget ran out before the first part was done (while the plan's own
    /// termination had not): nothing is kept; plan again with [`Prepared::plan`].
    OverBudget,
}

/// A plan whose first part is done (see [`Prepared::plan_first`]). It owns what the rest
/// needs (two configurations, or a raw path), so it can move to another thread.
#[derive(Debug)]
pub struct PlanRest {
    timing: Timing,
    stats: PlanStats,
    /// Compute time of the first part (us); `timing.total` adds the rest's.
    elapsed: f64,
    next: Next,
}

#[derive(Debug)]
enum Next {
    /// The roadmap and the direct motion gave nothing: the local planner from `a` to `b`.
    Local { a: Joints, b: Joints },
    /// Post-processing of a raw path.
    Post { raw: Vec<Joints>, method: Method },
}

impl PlanRest {
    /// Whether the rest is the local planner (unbounded but for its iteration budget and
    /// the deadline), rather than the post-processing of a path found.
    pub fn needs_local_planner(&self) -> bool {
        matches!(self.next, Next::Local { .. })
    }

    /// Runs the rest of the plan on `prep` (the scene of the first part) with the same
    /// `options`, under `term`.
    pub fn finish(self, prep: &Prepared, options: &PlanOptions, term: &Termination) -> PlanOutcome {
        let t_rest = Instant::now();
        let PlanRest {
            mut timing,
            mut stats,
            elapsed,
            next,
        } = self;
        let done = |status, mut timing: Timing, stats| {
            timing.total = elapsed + us(t_rest);
            PlanOutcome {
                status,
                timing,
                stats,
            }
        };
        let (raw, method) = match next {
            Next::Post { raw, method } => (raw, method),
            Next::Local { a, b } => {
                let t = Instant::now();
                let r = rrt::connect(prep, &a, &b, options.local_iterations, options.seed, term);
                stats.local_iterations = r.iterations;
                stats.motion_checks += r.motion_checks;
                timing.local += us(t);
                match r.path {
                    Some(p) => (p, Method::Local),
                    None => {
                        stats.timed_out = term.should_stop();
                        // A local planner stopped before its first iteration (the
                        // deadline) was not tried: the direct motion was the last.
                        let tried = if r.iterations > 0 {
                            Method::Local
                        } else {
                            Method::Direct
                        };
                        return done(PlanStatus::NoPath { tried }, timing, stats);
                    }
                }
            }
        };
        let status = post_process(prep, raw, method, options, term, &mut timing, &mut stats);
        done(status, timing, stats)
    }
}

/// The first part of a plan: endpoints, the roadmap, the direct motion, and (without
/// `optimize`) the read-out of the path. With `budget`, stops with
/// [`FirstPart::OverBudget`] when the budget runs out before `term` does.
pub(super) fn first(
    prep: &Prepared,
    start: &Endpoint,
    goal: &Endpoint,
    options: &PlanOptions,
    term: &Termination,
    budget: Option<&Termination>,
) -> FirstPart {
    let t_all = Instant::now();
    let mut timing = Timing::default();
    let mut stats = PlanStats::default();
    let done = |status, mut timing: Timing, stats| {
        timing.total = us(t_all);
        FirstPart::Done(PlanOutcome {
            status,
            timing,
            stats,
        })
    };

    let t = Instant::now();
    let given = |e: &Endpoint| match e {
        Endpoint::Joints(q) if q.len() == prep.checker.robot().dof() => Some(Joints::from_slice(q)),
        _ => None,
    };
    let (start_q, goal_q) = (given(start), given(goal));
    let s = match resolve(prep, start, options.neighbours, goal_q.as_ref()) {
        Ok(s) => s,
        Err(e) => return done(PlanStatus::InvalidStart(e), timing, stats),
    };
    let g = match resolve(prep, goal, options.neighbours, start_q.as_ref()) {
        Ok(g) => g,
        Err(e) => return done(PlanStatus::InvalidGoal(e), timing, stats),
    };
    timing.connect = us(t);

    // A null motion (the same configuration, or a point that is the other end's own
    // end-effector point) is answered by staying put: two identical waypoints.
    if let Some(q) = null_motion(prep, &s, start, &g, goal) {
        let path = make_path(prep, &[q, q]);
        let method = Method::Direct;
        return done(PlanStatus::Found { method, path }, timing, stats);
    }

    let t = Instant::now();
    let read = roadmap_path(prep, &s, &g, &mut stats, budget.unwrap_or(term));
    let known = read.as_ref().map(|r| r.nodes);
    let mut found = read.map(|r| r.waypoints);
    timing.table = us(t);
    let mut method = Method::Roadmap;

    if found.is_none() && budget.is_some_and(|b| b.should_stop()) && !term.should_stop() {
        return FirstPart::OverBudget;
    }
    if found.is_none() && !term.should_stop() {
        let t = Instant::now();
        let (Some(a), Some(b)) = (pick_free(&s, &g), pick_free(&g, &s)) else {
            let tried = Method::Roadmap;
            return done(PlanStatus::NoPath { tried }, timing, stats);
        };
        stats.motion_checks += 1;
        method = Method::Direct;
        if prep.checker.check_motion(&a, &b) {
            found = Some(vec![a, b]);
        } else if options.local_planner {
            timing.local = us(t);
            return FirstPart::Rest(PlanRest {
                timing,
                stats,
                elapsed: us(t_all),
                next: Next::Local { a, b },
            });
        }
        timing.local = us(t);
    }
    let Some(raw) = found else {
        stats.timed_out = term.should_stop();
        return done(PlanStatus::NoPath { tried: method }, timing, stats);
    };
    if options.optimize {
        return FirstPart::Rest(PlanRest {
            timing,
            stats,
            elapsed: us(t_all),
            next: Next::Post { raw, method },
        });
    }
    // Without optimisation the raw path is the answer: its roadmap part's length is known
    // (`known` is set only when the roadmap gave the path).
    let path = make_path_known(prep, &raw, known);
    done(PlanStatus::Found { method, path }, timing, stats)
}

/// Optimises (with `options.optimize`), re-verifies and measures a raw path made by
/// `method`: [`PlanStatus::Found`], or [`PlanStatus::NoPath`] when neither the
/// post-processed nor the raw path passes re-verification.
fn post_process(
    prep: &Prepared,
    raw: Vec<Joints>,
    method: Method,
    options: &PlanOptions,
    term: &Termination,
    timing: &mut Timing,
    stats: &mut PlanStats,
) -> PlanStatus {
    if !options.optimize {
        // The raw path needs no re-check (see below).
        let path = make_path(prep, &raw);
        return PlanStatus::Found { method, path };
    }
    let mut path = raw.clone();
    let t = Instant::now();
    if method == Method::Roadmap {
        optimise::resolve_path_points(prep, &mut path, options, stats);
    }
    timing.optimize = us(t);
    let t = Instant::now();
    if !term.should_stop() {
        // Shortcuts may start and end between the original waypoints.
        refine::subdivide(&mut path, refine::SHORTCUT_DENSITY);
        refine::shortcut(prep, &mut path, options.seed, stats, term);
        refine::straighten(prep, &mut path, stats, term);
    }
    timing.shortcut = us(t);
    let t = Instant::now();
    refine::subdivide(&mut path, options.step);
    timing.refine = us(t);
    let t = Instant::now();
    // A post-processed path is re-verified segment by segment. Post-processing only ever
    // accepts certified motions, so this cannot fail unless a stage is wrong; if it does,
    // the raw path is returned instead. The raw path needs no re-check: each of its motions
    // was certified when it was made (roadmap edges at build time, under the scene hash the
    // checksummed store verifies; connections, the direct motion and local-planner
    // extensions during this query).
    stats.motion_checks += path.len() as u32;
    if !verify(prep, &path) {
        debug_assert!(false, "post-processed path failed re-verification");
        path = raw;
        stats.motion_checks += path.len() as u32;
        if !verify(prep, &path) {
            timing.verify = us(t);
            return PlanStatus::NoPath { tried: method };
        }
    }
    timing.verify = us(t);
    let path = make_path(prep, &path);
    PlanStatus::Found { method, path }
}

fn verify(prep: &Prepared, path: &[Joints]) -> bool {
    path.windows(2)
        .all(|w| prep.checker.check_motion(&w[0], &w[1]))
        && path.iter().all(|q| prep.checker.robot().within_limits(q))
}

/// Lengths and positions of a waypoint list.
pub(super) fn make_path(prep: &Prepared, path: &[Joints]) -> Path {
    make_path_known(prep, path, None)
}

/// [`make_path`], with the end-effector trace length of waypoints `known.0..=known.1`
/// given as `known.2` instead of integrated (a roadmap part, whose length the table
/// holds: one look-up instead of an FK every 0.1 rad).
fn make_path_known(prep: &Prepared, path: &[Joints], known: Option<(usize, usize, f64)>) -> Path {
    let robot = prep.checker.robot();
    let dof = robot.dof();
    let mut joints = Vec::with_capacity(path.len() * dof);
    let mut points = Vec::with_capacity(path.len());
    for q in path {
        joints.extend_from_slice(q);
        points.push(robot.end_effector(q));
    }
    let (mut cart, mut jl, mut step) = (0.0, 0.0, 0.0f64);
    if let Some((_, _, len)) = known {
        cart += len;
    }
    for (k, w) in path.windows(2).enumerate() {
        // The trace starts at the waypoint's point, already computed: one FK fewer.
        if !known.is_some_and(|(first, last, _)| first <= k && k < last) {
            cart += trace_length_from(robot, &w[0], points[k], &w[1]);
        }
        jl += joint_distance(&w[0], &w[1]);
        step = step.max(max_joint_step(&w[0], &w[1]));
    }
    Path {
        dof,
        joints,
        positions: points.iter().map(|p| (*p).into()).collect(),
        cartesian_length: cart,
        joint_length: jl,
        max_joint_step: step,
    }
}
