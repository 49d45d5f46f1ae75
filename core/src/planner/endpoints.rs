//! Endpoint resolution: a start or goal (joints, a Cartesian point with optional approach
//! angle and branch, or an end-effector pose) becomes the configurations it may take, each paired with the
//! roadmap node it is meant to connect to, plus configurations of its own for the
//! fallbacks. Rejections are typed ([`EndpointError`]).

use super::outcome::EndpointError;
use super::{Endpoint, Prepared};
use crate::defaults::{
    ENDPOINT_PHI_GRID, FREE_SOLUTION_SEEDS, NULL_MOTION_TOLERANCE, POSE_RESTARTS, POSE_SOLUTIONS,
};
use crate::geometry::MAX_COORDINATE;
use crate::math::{Point3, wrap_angle};
use crate::robot::ik::{Constraints, IkError, PoseTarget, solve_pose, solve_pose_restarts};
use crate::robot::{Joints, joint_distance};

/// A configuration an endpoint may take, with the roadmap node it is meant to connect to.
#[derive(Clone, Copy)]
pub(super) struct Candidate {
    pub config: Joints,
    pub node: u32,
    /// Estimate of the connection's trace length: see [`candidate`].
    pub estimate: f32,
}

/// The candidate connecting `config` (end-effector point `p`) to `node`. Its estimate is
/// the bound `sum_j |dq_j| R_j` on the end-effector's travel (`R_j` the largest reach of
/// joint `j`, [`Prepared::reach`]), at least the chord: an upper bound on the
/// connection's trace, which ranks the pairs by how long (and how likely to fail) their
/// connections are. The chord alone, a lower bound, ranked nodes near in the workspace but
/// far in joint space first, and those seldom connect (measured on the paper scene: 11
/// motion checks per table-path query with the chord).
fn candidate(prep: &Prepared, config: Joints, p: Point3, node: u32) -> Candidate {
    let nq = prep.roadmap.node_config(node as usize);
    let chord = (Point3::from(prep.roadmap.node_position(node as usize)) - p).norm();
    let travel: crate::math::Real = config
        .iter()
        .zip(nq)
        .zip(&prep.reach)
        .map(|((a, b), r)| (a - b).abs() * r)
        .sum();
    Candidate {
        config,
        node,
        estimate: travel.max(chord) as f32,
    }
}

/// A resolved endpoint.
pub(super) struct Resolved {
    /// The joint vector, for joint endpoints.
    pub fixed: Option<Joints>,
    /// Candidates near the roadmap.
    pub candidates: Vec<Candidate>,
    /// Valid configurations without a roadmap node (for the fallbacks).
    pub free: Vec<Joints>,
}

impl Resolved {
    pub fn any_config(&self) -> Option<Joints> {
        self.fixed
            .or_else(|| self.candidates.first().map(|c| c.config))
            .or_else(|| self.free.first().copied())
    }
}

/// The valid configuration of `e` to use without the roadmap: its fixed joints, else
/// the candidate or free solution closest to the other end's configuration.
pub(super) fn pick_free(e: &Resolved, other: &Resolved) -> Option<Joints> {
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

/// Adds the `k` roadmap nodes nearest to `q` in joint space as candidates of `q` (those
/// not already among `candidates` for `q`): the nodes a straight motion most likely
/// reaches, whichever point they sit on.
///
/// # Complexity
/// One k-d tree query, `O(k x candidates)` comparisons.
fn add_joint_neighbours(
    prep: &Prepared,
    q: &Joints,
    p: Point3,
    k: usize,
    candidates: &mut Vec<Candidate>,
) {
    for n in prep.configs.nearest(q, k) {
        if candidates.iter().any(|c| c.node == n && c.config == *q) {
            continue;
        }
        candidates.push(candidate(prep, *q, p, n));
    }
}

/// Adds the joint-space neighbours ([`add_joint_neighbours`]) of a Cartesian endpoint's
/// own solutions as candidates: the [`FREE_SOLUTION_SEEDS`] solutions nearest to `near`
/// (the other end's joints; without it, the first ones found), so a goal the start's own
/// branch reaches connects to the roadmap from that solution.
fn add_free_neighbours(
    prep: &Prepared,
    free: &[Joints],
    near: Option<&Joints>,
    p: Point3,
    k: usize,
    candidates: &mut Vec<Candidate>,
) {
    let mut order: Vec<&Joints> = free.iter().collect();
    if let Some(t) = near {
        order.sort_by(|a, b| joint_distance(a, t).total_cmp(&joint_distance(b, t)));
    }
    for q in order.into_iter().take(FREE_SOLUTION_SEEDS) {
        add_joint_neighbours(prep, q, p, k, candidates);
    }
}

/// Resolves endpoint `e` against the roadmap's `k` nearest points. `near`: the other
/// end's joint vector when it has one; numerical IK (a point on an arm without the
/// analytic family, or a pose) tries it as its first seed of its own, so a Cartesian goal
/// gets the solution on the start's own branch when there is one (the one the straight
/// motion or a short local plan reaches).
pub(super) fn resolve(
    prep: &Prepared,
    e: &Endpoint,
    k: usize,
    near: Option<&Joints>,
) -> Result<Resolved, EndpointError> {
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
                for n in prep.nodes_of_point(point) {
                    candidates.push(candidate(prep, q, p, n as u32));
                }
            }
            add_joint_neighbours(prep, &q, p, k, &mut candidates);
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
            if let Some(index) = point.iter().position(|v| v.abs() > MAX_COORDINATE) {
                let value = point[index];
                return Err(EndpointError::TooLarge { index, value });
            }
            let c = Constraints {
                phi: *phi,
                elbow: *elbow,
                shoulder: *shoulder,
            };
            prep.solver
                .check(&c)
                .map_err(|_| EndpointError::BranchUnsupported)?;
            let p = Point3::from(*point);
            let mut candidates = Vec::new();
            // Continue IK from every nearby node: the candidate configuration is the one
            // closest to the node's, so the connection motion is short.
            for pt in nearby_points(prep, &p, k) {
                for n in prep.nodes_of_point(pt) {
                    let nq = prep.roadmap.node_config(n);
                    let q = prep.solver.solve_near(p, &c, nq).ok();
                    if let Some(q) = q.filter(|q| checker.is_valid(q)) {
                        candidates.push(candidate(prep, q, p, n as u32));
                    }
                }
            }
            // Configurations of the endpoint's own, for the fallbacks and to tell
            // "unreachable" from "in collision". Numerical seeds (unused by the analytic
            // solver, so made only when asked for): the nearest nodes' configurations and
            // the middle of the limits.
            let seeds = std::iter::once(()).flat_map(|()| {
                let mid = robot.mid_limits();
                near.copied()
                    .into_iter()
                    .chain(
                        nearby_points(prep, &p, 4)
                            .into_iter()
                            .flat_map(|pt| prep.nodes_of_point(pt))
                            .map(|n| Joints::from_slice(prep.roadmap.node_config(n))),
                    )
                    .chain(std::iter::once(Joints::from_slice(&mid)))
            });
            let mut solutions = Vec::new();
            let solved = prep
                .solver
                .solutions(p, &c, ENDPOINT_PHI_GRID, seeds, &mut solutions);
            let reachable = !candidates.is_empty() || solved.is_ok();
            let last_error = solved.err().unwrap_or(IkError::Unreachable);
            let free: Vec<Joints> = solutions
                .into_iter()
                .map(|s| s.q)
                .filter(|q| checker.is_valid(q))
                .collect();
            if candidates.is_empty() && free.is_empty() {
                return Err(if reachable {
                    EndpointError::InCollision
                } else {
                    EndpointError::Unreachable(last_error)
                });
            }
            add_free_neighbours(prep, &free, near, p, k, &mut candidates);
            Ok(Resolved {
                fixed: None,
                candidates,
                free,
            })
        }
        Endpoint::Pose {
            position,
            orientation,
            tolerance,
        } => {
            let target = PoseTarget::new(*position, *orientation, *tolerance)?;
            resolve_pose(prep, &target, k, near)
        }
    }
}

/// A pose endpoint: pose IK from every nearby node's configuration (each valid solution a
/// candidate for that node), then from `near` (the other end's joints), the middle of the
/// limits and random restarts for
/// configurations of its own, until [`POSE_SOLUTIONS`] collision-free ones are found or
/// [`POSE_RESTARTS`] restarts are spent.
///
/// # Errors
/// [`EndpointError::PoseUnreachable`] when no solve met the tolerance, else
/// [`EndpointError::InCollision`] when every solution collides.
///
/// # Complexity
/// `O((k x sheets + restarts) x pose IK)`; restarts stop at the wanted count.
fn resolve_pose(
    prep: &Prepared,
    target: &PoseTarget,
    k: usize,
    near: Option<&Joints>,
) -> Result<Resolved, EndpointError> {
    let checker = &prep.checker;
    let robot = checker.robot();
    let p = target.position;
    let mut candidates = Vec::new();
    let mut reachable = false;
    let mut last = IkError::Unreachable;
    for pt in nearby_points(prep, &p, k) {
        for n in prep.nodes_of_point(pt) {
            match solve_pose(robot, target, prep.roadmap.node_config(n)) {
                Ok(q) => {
                    reachable = true;
                    if checker.is_valid(&q) {
                        candidates.push(candidate(prep, q, p, n as u32));
                    }
                }
                Err(e) => last = e,
            }
        }
    }
    let mut free = Vec::new();
    let seeds = near.copied().into_iter().chain([robot.mid_limits()]);
    let solved = solve_pose_restarts(
        robot,
        target,
        seeds,
        POSE_RESTARTS,
        POSE_SOLUTIONS,
        |q| checker.is_valid(q),
        &mut free,
    );
    match solved {
        Ok(()) => reachable = true,
        Err(e) if !reachable => last = e,
        Err(_) => {}
    }
    if candidates.is_empty() && free.is_empty() {
        return Err(if reachable {
            EndpointError::InCollision
        } else {
            EndpointError::PoseUnreachable(last)
        });
    }
    add_free_neighbours(prep, &free, near, p, k, &mut candidates);
    Ok(Resolved {
        fixed: None,
        candidates,
        free,
    })
}

/// The configuration to stay at when the query is a null motion: start and goal the same
/// joint vector, or one a joint vector and the other a point within
/// [`NULL_MOTION_TOLERANCE`] of its end-effector point (under the point's approach angle
/// and branch, when given), or both the same point under the same constraints.
///
/// # Complexity
/// One FK and at most one branch classification.
pub(super) fn null_motion(
    prep: &Prepared,
    s: &Resolved,
    start: &Endpoint,
    g: &Resolved,
    goal: &Endpoint,
) -> Option<Joints> {
    match (s.fixed, g.fixed) {
        (Some(a), Some(b)) => (a == b).then_some(a),
        (Some(a), None) => reaches(prep, &a, goal).then_some(a),
        (None, Some(b)) => reaches(prep, &b, start).then_some(b),
        (None, None) => match (start, goal) {
            (
                Endpoint::Position {
                    point: p,
                    phi: pp,
                    elbow: pe,
                    shoulder: ps,
                },
                Endpoint::Position {
                    point: q,
                    phi: qp,
                    elbow: qe,
                    shoulder: qs,
                },
            ) if (pp, pe, ps) == (qp, qe, qs)
                && (Point3::from(*p) - Point3::from(*q)).norm() <= NULL_MOTION_TOLERANCE =>
            {
                s.any_config()
            }
            // A pose against a point or a pose: stay when the start's configuration
            // already reaches the goal.
            (Endpoint::Pose { .. }, _) | (_, Endpoint::Pose { .. }) => {
                s.any_config().filter(|q| reaches(prep, q, goal))
            }
            _ => None,
        },
    }
}

/// Whether configuration `q` is a solution of the Cartesian endpoint `e`: a point within
/// [`NULL_MOTION_TOLERANCE`] (its approach angle and branch when given), or a pose within
/// its own tolerance.
fn reaches(prep: &Prepared, q: &Joints, e: &Endpoint) -> bool {
    let (point, phi, elbow, shoulder) = match e {
        Endpoint::Joints(_) => return false,
        Endpoint::Pose {
            position,
            orientation,
            tolerance,
        } => {
            return PoseTarget::new(*position, *orientation, *tolerance)
                .is_ok_and(|t| t.reached_by(prep.checker.robot(), q));
        }
        Endpoint::Position {
            point,
            phi,
            elbow,
            shoulder,
        } => (point, phi, elbow, shoulder),
    };
    let robot = prep.checker.robot();
    if (robot.end_effector(q) - Point3::from(*point)).norm() > NULL_MOTION_TOLERANCE {
        return false;
    }
    let c = Constraints {
        phi: *phi,
        elbow: *elbow,
        shoulder: *shoulder,
    };
    if c.is_empty() {
        return true;
    }
    let Some(ik) = prep.solver.analytic() else {
        return false;
    };
    let (qphi, branch) = ik.classify(q);
    c.admits(branch) && phi.is_none_or(|f| wrap_angle(qphi - f).abs() <= NULL_MOTION_TOLERANCE)
}
