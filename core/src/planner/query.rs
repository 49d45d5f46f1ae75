//! Endpoint resolution, roadmap connection, table read-out and the fallbacks.

use super::status::*;
use super::{Endpoint, PlanOptions, Prepared, optimise, refine, rrt};
use crate::math::{Point3, Real};
use crate::roadmap::trace_length;
use crate::robot::ik::{Branch, DlsParams, IkError, solve_position};
use crate::robot::{Joints, joint_distance, max_joint_step};
use crate::termination::Termination;
use std::time::Instant;

/// Largest per-joint difference of a connection motion between an endpoint and a node.
const MAX_CONNECTION_STEP: Real = std::f64::consts::PI;
/// Node pairs whose connections are validated before the roadmap gives up.
const MAX_PAIRS: usize = 48;
/// Approach angles tried when a Cartesian endpoint needs configurations of its own.
const ENDPOINT_PHI_GRID: usize = 64;

fn us(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

/// A configuration an endpoint may take, with the roadmap node it is meant to connect to.
#[derive(Clone, Copy)]
struct Candidate {
    config: Joints,
    node: u32,
    /// Lower bound of the connection's trace length: the chord.
    estimate: f32,
}

/// A resolved endpoint.
struct Resolved {
    /// The joint vector, for joint endpoints.
    fixed: Option<Joints>,
    /// Candidates near the roadmap.
    candidates: Vec<Candidate>,
    /// Valid configurations without a roadmap node (for the fallbacks).
    free: Vec<Joints>,
}

impl Resolved {
    fn any_config(&self) -> Option<Joints> {
        self.fixed
            .or_else(|| self.candidates.first().map(|c| c.config))
            .or_else(|| self.free.first().copied())
    }
}

pub(super) fn plan(
    prep: &Prepared,
    start: &Endpoint,
    goal: &Endpoint,
    options: &PlanOptions,
    term: &Termination,
) -> PlanOutcome {
    let t_all = Instant::now();
    let mut timing = Timing::default();
    let mut stats = PlanStats::default();
    let done = |status, method, path, mut timing: Timing, stats| {
        timing.total = us(t_all);
        PlanOutcome {
            status,
            method,
            path,
            timing,
            stats,
        }
    };

    let t = Instant::now();
    let s = match resolve(prep, start, options.neighbours) {
        Ok(s) => s,
        Err(e) => return done(PlanStatus::InvalidStart(e), None, None, timing, stats),
    };
    let g = match resolve(prep, goal, options.neighbours) {
        Ok(g) => g,
        Err(e) => return done(PlanStatus::InvalidGoal(e), None, None, timing, stats),
    };
    timing.connect = us(t);

    let t = Instant::now();
    let mut found = roadmap_path(prep, &s, &g, &mut stats, term);
    timing.table = us(t);
    let mut method = Method::Roadmap;

    if found.is_none() && !term.should_stop() {
        let t = Instant::now();
        let (Some(a), Some(b)) = (pick_free(&s, &g), pick_free(&g, &s)) else {
            return done(PlanStatus::NoPath, None, None, timing, stats);
        };
        stats.motion_checks += 1;
        if prep.checker.check_motion(&a, &b) {
            found = Some(vec![a, b]);
            method = Method::Direct;
        } else if options.local_planner {
            let r = rrt::connect(prep, &a, &b, options.local_iterations, options.seed, term);
            stats.local_iterations = r.iterations;
            stats.motion_checks += r.motion_checks;
            if let Some(p) = r.path {
                found = Some(p);
                method = Method::Local;
            }
        }
        timing.local = us(t);
    }
    let Some(raw) = found else {
        stats.timed_out = term.should_stop();
        return done(PlanStatus::NoPath, None, None, timing, stats);
    };

    let mut path = raw.clone();
    if options.optimize {
        let t = Instant::now();
        if method == Method::Roadmap {
            optimise::resolve_path_points(prep, &mut path, options, &mut stats);
        }
        timing.optimize = us(t);
        let t = Instant::now();
        if !term.should_stop() {
            // Shortcuts may start and end between the original waypoints.
            refine::subdivide(&mut path, refine::SHORTCUT_DENSITY);
            refine::shortcut(prep, &mut path, options.seed, &mut stats, term);
            refine::straighten(prep, &mut path, &mut stats, term);
        }
        timing.shortcut = us(t);
        let t = Instant::now();
        refine::subdivide(&mut path, options.step);
        timing.refine = us(t);
    }
    let t = Instant::now();
    // A post-processed path is re-verified segment by segment. Post-processing only ever
    // accepts certified motions, so this cannot fail unless a stage is wrong; if it does,
    // the raw path is returned instead. The raw path needs no re-check: each of its motions
    // was certified when it was made (roadmap edges at build time, under the scene hash the
    // checksummed store verifies; connections, the direct motion and local-planner
    // extensions during this query).
    if options.optimize {
        stats.motion_checks += path.len() as u32;
    }
    if options.optimize && !verify(prep, &path) {
        debug_assert!(false, "post-processed path failed re-verification");
        path = raw;
        stats.motion_checks += path.len() as u32;
        if !verify(prep, &path) {
            return done(PlanStatus::NoPath, None, None, timing, stats);
        }
    }
    timing.verify = us(t);
    let path = make_path(prep, &path);
    done(PlanStatus::Found, Some(method), Some(path), timing, stats)
}

fn verify(prep: &Prepared, path: &[Joints]) -> bool {
    path.windows(2)
        .all(|w| prep.checker.check_motion(&w[0], &w[1]))
        && path.iter().all(|q| prep.checker.robot().within_limits(q))
}

/// Lengths and positions of a waypoint list.
pub(super) fn make_path(prep: &Prepared, path: &[Joints]) -> Path {
    let robot = prep.checker.robot();
    let dof = robot.dof();
    let mut joints = Vec::with_capacity(path.len() * dof);
    let mut positions = Vec::with_capacity(path.len());
    for q in path {
        joints.extend_from_slice(q);
        positions.push(robot.end_effector(q).into());
    }
    let (mut cart, mut jl, mut step) = (0.0, 0.0, 0.0f64);
    for w in path.windows(2) {
        cart += trace_length(robot, &w[0], &w[1]);
        jl += joint_distance(&w[0], &w[1]);
        step = step.max(max_joint_step(&w[0], &w[1]));
    }
    Path {
        dof,
        joints,
        positions,
        cartesian_length: cart,
        joint_length: jl,
        max_joint_step: step,
    }
}

/// The valid configuration of `e` to use without the roadmap: its fixed joints, else
/// the candidate or free solution closest to the other end's configuration.
fn pick_free(e: &Resolved, other: &Resolved) -> Option<Joints> {
    if let Some(q) = e.fixed {
        return Some(q);
    }
    let target = other.any_config();
    e.candidates
        .iter()
        .map(|c| c.config)
        .chain(e.free.iter().copied())
        .min_by(|a, b| {
            let da = target.map_or(0.0, |t| joint_distance(a, &t));
            let db = target.map_or(0.0, |t| joint_distance(b, &t));
            da.total_cmp(&db)
        })
}

/// The roadmap points nearest to `p`, nearest first.
fn nearby_points(prep: &Prepared, p: &Point3, k: usize) -> Vec<usize> {
    prep.index
        .nearest(&[p.x, p.y, p.z], k)
        .into_iter()
        .map(|i| i as usize)
        .collect()
}

fn resolve(prep: &Prepared, e: &Endpoint, k: usize) -> Result<Resolved, EndpointError> {
    let checker = &prep.checker;
    let robot = checker.robot();
    match e {
        Endpoint::Joints(q) => {
            robot.check_joints(q)?;
            let q = Joints::from_slice(q);
            if !checker.is_valid(&q) {
                return Err(EndpointError::InCollision);
            }
            let p = robot.end_effector(&q);
            let mut candidates = Vec::new();
            for point in nearby_points(prep, &p, k) {
                let pos = Point3::from(prep.roadmap.points()[point]);
                for n in prep.nodes_of_point(point) {
                    candidates.push(Candidate {
                        config: q,
                        node: n as u32,
                        estimate: (pos - p).norm() as f32,
                    });
                }
            }
            Ok(Resolved {
                fixed: Some(q),
                candidates,
                free: Vec::new(),
            })
        }
        Endpoint::Position {
            point,
            phi,
            elbow,
            shoulder,
        } => {
            if point.iter().any(|v| !v.is_finite()) {
                return Err(EndpointError::NotFinite);
            }
            let constrained = phi.is_some() || elbow.is_some() || shoulder.is_some();
            if constrained && prep.pi.is_none() {
                return Err(EndpointError::BranchUnsupported);
            }
            let p = Point3::from(*point);
            let matches = |b: Branch| {
                elbow.is_none_or(|e| e == b.elbow) && shoulder.is_none_or(|s| s == b.shoulder)
            };
            let mut candidates = Vec::new();
            // Continue IK from every nearby node: the candidate configuration is the one
            // closest to the node's, so the connection motion is short.
            for pt in nearby_points(prep, &p, k) {
                let pos = Point3::from(prep.roadmap.points()[pt]);
                for n in prep.nodes_of_point(pt) {
                    let nq = prep.roadmap.node_config(n);
                    let q = match &prep.pi {
                        Some(ik) => {
                            let (nphi, nb) = ik.classify(nq);
                            let branch = Branch {
                                elbow: elbow.unwrap_or(nb.elbow),
                                shoulder: shoulder.unwrap_or(nb.shoulder),
                            };
                            ik.solve(p, phi.unwrap_or(nphi), branch, nq[4], Some(nq))
                                .ok()
                        }
                        None => solve_position(robot, p, nq, &DlsParams::default()).ok(),
                    };
                    if let Some(q) = q.filter(|q| checker.is_valid(q)) {
                        candidates.push(Candidate {
                            config: q,
                            node: n as u32,
                            estimate: (pos - p).norm() as f32,
                        });
                    }
                }
            }
            // Configurations of the endpoint's own, for the fallbacks and to tell
            // "unreachable" from "in collision".
            let mut free = Vec::new();
            let mut reachable = !candidates.is_empty();
            let mut last_error = IkError::Unreachable;
            match &prep.pi {
                Some(ik) => {
                    let q5 = robot.joints()[4].min.max(0.0f64.min(robot.joints()[4].max));
                    let phis: Vec<Real> = match phi {
                        Some(f) => vec![*f],
                        None => (0..ENDPOINT_PHI_GRID)
                            .map(|i| {
                                -std::f64::consts::PI
                                    + std::f64::consts::TAU * i as Real / ENDPOINT_PHI_GRID as Real
                            })
                            .collect(),
                    };
                    for f in phis {
                        for b in Branch::ALL.into_iter().filter(|b| matches(*b)) {
                            match ik.solve(p, f, b, q5, None) {
                                Ok(q) => {
                                    reachable = true;
                                    if checker.is_valid(&q) {
                                        free.push(q);
                                    }
                                }
                                Err(e) => last_error = e,
                            }
                        }
                    }
                }
                None => {
                    // Numerical IK from a few seeds: the nearest nodes' and the middle of
                    // the limits.
                    let mid: Vec<Real> = robot
                        .joints()
                        .iter()
                        .map(|j| 0.5 * (j.min + j.max))
                        .collect();
                    let seeds = nearby_points(prep, &p, 4)
                        .into_iter()
                        .flat_map(|pt| prep.nodes_of_point(pt))
                        .map(|n| Joints::from_slice(prep.roadmap.node_config(n)))
                        .chain(std::iter::once(Joints::from_slice(&mid)));
                    for seed in seeds {
                        match solve_position(robot, p, &seed, &DlsParams::default()) {
                            Ok(q) => {
                                reachable = true;
                                if checker.is_valid(&q) {
                                    free.push(q);
                                }
                            }
                            Err(e) => last_error = e,
                        }
                    }
                }
            }
            if candidates.is_empty() && free.is_empty() {
                return Err(if reachable {
                    EndpointError::InCollision
                } else {
                    EndpointError::Unreachable(last_error)
                });
            }
            Ok(Resolved {
                fixed: None,
                candidates,
                free,
            })
        }
    }
}

/// The best start/goal node pair by table look-up whose connections are certified, and
/// the waypoints of the path through the roadmap.
fn roadmap_path(
    prep: &Prepared,
    s: &Resolved,
    g: &Resolved,
    stats: &mut PlanStats,
    term: &Termination,
) -> Option<Vec<Joints>> {
    let tables = prep.roadmap.tables();
    let mut pairs: Vec<(f32, u32, u32)> =
        Vec::with_capacity(s.candidates.len() * g.candidates.len());
    for (i, a) in s.candidates.iter().enumerate() {
        let row = tables.dist_row(a.node);
        for (j, b) in g.candidates.iter().enumerate() {
            let d = row[b.node as usize];
            if d.is_finite() {
                pairs.push((a.estimate + d + b.estimate, i as u32, j as u32));
            }
        }
    }
    pairs.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut s_ok: Vec<Option<Option<Option<Joints>>>> = vec![None; s.candidates.len()];
    let mut g_ok: Vec<Option<Option<Option<Joints>>>> = vec![None; g.candidates.len()];
    for &(_, i, j) in pairs.iter().take(MAX_PAIRS) {
        if term.should_stop() {
            stats.timed_out = true;
            return None;
        }
        stats.pairs_tried += 1;
        let (a, b) = (&s.candidates[i as usize], &g.candidates[j as usize]);
        let sa =
            *s_ok[i as usize].get_or_insert_with(|| connect(prep, a, s.fixed.is_some(), stats));
        let Some(via_a) = sa else { continue };
        let gb =
            *g_ok[j as usize].get_or_insert_with(|| connect(prep, b, g.fixed.is_some(), stats));
        let Some(via_b) = gb else { continue };
        let mut nodes = Vec::new();
        if !tables
            .path_into(a.node, b.node, &mut nodes)
            .unwrap_or(false)
        {
            continue;
        }
        let mut path = Vec::with_capacity(nodes.len() + 4);
        path.push(a.config);
        path.extend(via_a);
        path.extend(
            nodes
                .iter()
                .map(|&n| Joints::from_slice(prep.roadmap.node_config(n as usize))),
        );
        path.extend(via_b);
        path.push(b.config);
        return Some(path);
    }
    None
}

/// Certifies the connection between a candidate configuration and its node: directly, or
/// (for a joint endpoint of the paper's arm family) through the IK solution at the node's
/// point on the endpoint's own approach angle and branch. `Some(via)` when connected.
fn connect(
    prep: &Prepared,
    c: &Candidate,
    own_branch: bool,
    stats: &mut PlanStats,
) -> Option<Option<Joints>> {
    let nq = prep.roadmap.node_config(c.node as usize);
    stats.motion_checks += 1;
    if max_joint_step(&c.config, nq) <= MAX_CONNECTION_STEP
        && prep.checker.check_motion(&c.config, nq)
    {
        return Some(None);
    }
    if !own_branch {
        return None;
    }
    let ik = prep.pi.as_ref()?;
    let (phi, branch) = ik.classify(&c.config);
    let point = Point3::from(prep.roadmap.node_position(c.node as usize));
    let x = ik
        .solve(point, phi, branch, c.config[4], Some(&c.config))
        .ok()?;
    stats.motion_checks += 2;
    let ok = prep.checker.is_valid(&x)
        && max_joint_step(&c.config, &x) <= MAX_CONNECTION_STEP
        && max_joint_step(&x, nq) <= MAX_CONNECTION_STEP
        && prep.checker.check_motion(&c.config, &x)
        && prep.checker.check_motion(&x, nq);
    ok.then_some(Some(x))
}
