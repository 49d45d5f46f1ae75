//! Collision: is a configuration valid, how far is the arm from the obstacles, and is a
//! motion valid, certified. The only module that names parry3d types.
//!
//! The arm is the robot's collision shapes ([`crate::robot::body`]: a DH robot's chain of
//! capsules, a URDF robot's spheres, boxes, cylinders and hulls on its links); obstacles
//! are [`Obstacle`]s of [`crate::geometry`], converted once into parry3d shapes (or
//! analytic balls and half-spaces). A configuration is *valid* when every shape, inflated
//! by the safety `margin`, stays clear of every obstacle, and every self-collision pair of
//! the robot ([`crate::robot::SelfPair`]; none for a DH robot) is apart (no margin: the
//! links' own geometry is the model). Joint limits are the caller's concern
//! ([`crate::robot::Robot::check_joints`]). Capsules and balls take analytic distance
//! paths; solids go through parry3d's queries.
//!
//! # Broad phase
//! Every segment is first tested against each obstacle's world AABB; only overlapping
//! pairs reach the exact query. Clearance queries take a `cap`: obstacles whose AABB lower
//! bound already exceeds it are skipped, so a configuration far from everything costs one
//! FK plus a few AABB tests.

mod body;
pub mod motion;

pub use motion::MotionStats;

use crate::geometry::{Obstacle, ObstacleError};
use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::robot::body::Posture;
use crate::robot::{PairGroup, Robot, SelfPair, Shape, ShapeGeometry};
pub(crate) use body::segment_box_distance;
use body::{Body, segment_aabb, segment_segment_distance};
use parry3d::shape::SharedShape;
use std::cell::RefCell;

/// Version of the collision model: what [`CollisionChecker`] answers for a configuration
/// or motion (the arm's capsules, the obstacle bodies, the distance and certification
/// rules). Bump it with any change that can turn an answer; stored roadmaps record it
/// ([`crate::roadmap::storage`]) and one written under another version is not trusted.
pub const MODEL_VERSION: u32 = 1;

/// Why a collision world could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// An obstacle failed validation.
    #[error("obstacles[{index}]: {source}")]
    Obstacle {
        /// Index in the obstacle list.
        index: usize,
        /// What is wrong with it.
        source: ObstacleError,
    },
    /// parry3d rejected a mesh or hull.
    #[error("obstacles[{index}]: {reason}")]
    Shape {
        /// Index in the obstacle list.
        index: usize,
        /// Why.
        reason: String,
    },
    /// parry3d has no query for this shape against the arm's segments or capsules
    /// (`Unsupported`): rejected up front rather than taken as colliding at query time.
    #[error("obstacles[{index}]: parry3d cannot query this shape against the arm ({shape})")]
    Unsupported {
        /// Index in the obstacle list.
        index: usize,
        /// The shape kind.
        shape: &'static str,
    },
    /// The margin is negative or not finite.
    #[error("margin must be a finite number >= 0, got {}", crate::math::Short(*.0))]
    Margin(Real),
}

/// The state and motion validity checker of one robot in one obstacle world.
///
/// Immutable and `Send + Sync`: the roadmap builder's threads and the query planner share
/// one. Methods take joint vectors of the robot's `dof` (not re-validated).
#[derive(Clone)]
pub struct CollisionChecker {
    robot: Robot,
    bodies: Vec<Body>,
    margin: Real,
    /// Per robot shape: a capsule's radius plus the margin (the margin alone for solids).
    inflated: Vec<Real>,
    /// Per robot shape: its parry3d form (`None` for capsules, which take the analytic
    /// path) and its AABB in its own frame.
    solids: Vec<Option<Solid>>,
    // Per shape: the radius of a ball about its posture point (`Posture::a`) containing
    // it (solids; capsules are bounded on the fly).
    solid_reach: Vec<Real>,
    /// Whether the robot's self-collision pairs are checked (false only for the
    /// one-obstacle checkers of [`Self::obstacle_only`]).
    self_collision: bool,
}

/// A robot shape in parry3d's form: the shape and its pose in the robot shape's frame.
#[derive(Clone)]
struct Solid {
    shape: SharedShape,
    local: Isometry3,
}

impl std::fmt::Debug for CollisionChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionChecker")
            .field("dof", &self.robot.dof())
            .field("shapes", &self.inflated.len())
            .field("self_pairs", &self.robot.body().pairs().len())
            .field("obstacles", &self.bodies.len())
            .field("margin", &self.margin)
            .finish()
    }
}

thread_local! {
    /// A posture reused by the state checks of this thread (no allocation per check).
    static POSTURE: RefCell<Posture> = RefCell::new(Posture::new());
}

/// Runs `f` with this thread's scratch posture (a fresh one if it is in use).
fn with_posture<R>(f: impl FnOnce(&mut Posture) -> R) -> R {
    POSTURE.with(|cell| match cell.try_borrow_mut() {
        Ok(mut p) => f(&mut p),
        Err(_) => f(&mut Posture::new()),
    })
}

impl CollisionChecker {
    /// Validates the obstacles and builds the collision world.
    ///
    /// # Errors
    /// [`CollisionError`] naming the obstacle at fault, or a bad margin.
    ///
    /// ```
    /// use armplan_core::{collision::CollisionChecker, robot::Robot, scene::Obstacle};
    /// // Solid floor below z = -2; the arm's base column starts at z = 0, radius 1.
    /// let floor = Obstacle::HalfSpace { normal: [0.0, 0.0, 1.0], offset: -2.0 };
    /// let c = CollisionChecker::new(Robot::pi_5dof(), &[floor], 0.0).unwrap();
    /// let up = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
    /// assert!(c.is_valid(&up));
    /// assert!((c.clearance(&up) - 1.0).abs() < 1e-9);
    /// assert!(!c.is_valid(&[0.0, 0.2, -2.0, -1.0, 0.0])); // reaching down through the floor
    /// ```
    pub fn new(robot: Robot, obstacles: &[Obstacle], margin: Real) -> Result<Self, CollisionError> {
        let canonical = obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                o.validate()
                    .map_err(|source| CollisionError::Obstacle { index, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_canonical(robot, &canonical, margin)
    }

    /// [`Self::new`] for obstacles already validated into canonical form
    /// ([`Obstacle::validate`]), as a [`crate::scene::Scene`] holds them: not validated
    /// again.
    ///
    /// # Errors
    /// [`CollisionError::Shape`] and [`CollisionError::Unsupported`] naming the obstacle,
    /// or a bad margin.
    pub(crate) fn from_canonical(
        robot: Robot,
        obstacles: &[Obstacle],
        margin: Real,
    ) -> Result<Self, CollisionError> {
        if !margin.is_finite() || margin < 0.0 {
            return Err(CollisionError::Margin(margin));
        }
        let mut bodies = Vec::with_capacity(obstacles.len());
        for (index, o) in obstacles.iter().enumerate() {
            let body = Body::from_obstacle(o).map_err(|e| match e {
                body::BodyError::Hull => CollisionError::Shape {
                    index,
                    reason: "the convex hull could not be computed".into(),
                },
                body::BodyError::Mesh(m) => CollisionError::Shape {
                    index,
                    reason: format!("invalid mesh: {m}"),
                },
                body::BodyError::Unsupported(shape) => CollisionError::Unsupported { index, shape },
            })?;
            bodies.push(body);
        }
        let shapes = robot.body().shapes();
        let inflated = shapes.iter().map(|s| s.radius() + margin).collect();
        let solids = shapes.iter().map(solid_of).collect();
        let solid_reach = shapes
            .iter()
            .map(|s| match &s.geometry {
                ShapeGeometry::Capsule { .. } => 0.0,
                ShapeGeometry::Cuboid { half } => half.norm(),
                ShapeGeometry::Cylinder {
                    radius,
                    half_height,
                } => radius.hypot(*half_height),
                ShapeGeometry::Hull { points } => {
                    points.iter().map(|p| p.coords.norm()).fold(0.0, Real::max)
                }
            })
            .map(|r| r * (1.0 + 1e-12) + 1e-12)
            .collect();
        Ok(Self {
            robot,
            bodies,
            margin,
            inflated,
            solids,
            solid_reach,
            self_collision: true,
        })
    }

    /// The same robot with no obstacles: only self-collision is checked (the robot layer
    /// of a roadmap, [`crate::roadmap::RobotLayer`]).
    pub fn robot_only(&self) -> Self {
        Self {
            bodies: Vec::new(),
            ..self.clone()
        }
    }

    /// The same robot against obstacle `k` alone, self-collision not checked: a motion or
    /// configuration is valid in the whole world exactly when the robot-only checker and
    /// every one-obstacle checker pass it (the scene layer,
    /// [`crate::roadmap::SceneLayer`]).
    ///
    /// # Panics
    /// If `k` is not an obstacle index.
    pub fn obstacle_only(&self, k: usize) -> Self {
        Self {
            bodies: vec![self.bodies[k].clone()],
            self_collision: false,
            ..self.clone()
        }
    }

    /// The box that holds obstacle `k` (`None`: unbounded, a half-space).
    pub(crate) fn obstacle_box(&self, k: usize) -> Option<([Real; 3], [Real; 3])> {
        self.bodies[k].aabb.map(|b| {
            (
                [b.mins.x, b.mins.y, b.mins.z],
                [b.maxs.x, b.maxs.y, b.maxs.z],
            )
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The safety margin.
    pub fn margin(&self) -> Real {
        self.margin
    }

    /// Number of obstacles.
    pub fn obstacle_count(&self) -> usize {
        self.bodies.len()
    }

    /// Whether configuration `q` is collision-free (margin included) and free of
    /// self-collision.
    ///
    /// # Complexity
    /// One FK, then `shapes x obstacles` AABB tests and an exact test per overlapping pair,
    /// then one exact distance per self-collision pair.
    pub fn is_valid(&self, q: &[Real]) -> bool {
        with_posture(|p| {
            self.robot.pose_into(q, p);
            self.is_valid_posture(p)
        })
    }

    /// As [`Self::is_valid`] for a posture already computed ([`Robot::pose_into`]).
    ///
    /// Broad phase first: a link's shapes are tested against an obstacle only when the
    /// link's bounding sphere (margin added) reaches the obstacle's box, and a group of
    /// self-collision pairs only when the two bounding spheres meet.
    pub fn is_valid_posture(&self, p: &Posture) -> bool {
        for (k, bound) in self.robot.body().bounds().iter().enumerate() {
            let reach = bound.radius + self.margin;
            for obstacle in &self.bodies {
                if obstacle.aabb_point_distance_sq(&p.centers[k]) > reach * reach {
                    continue;
                }
                if bound
                    .shapes
                    .clone()
                    .any(|s| self.shape_hits(p, s, obstacle))
                {
                    return false;
                }
            }
        }
        !self.self_collision || self.pairs_apart(p)
    }

    /// Whether shape `s` (inflated by the margin) touches `obstacle` in posture `p`.
    fn shape_hits(&self, p: &Posture, s: usize, obstacle: &Body) -> bool {
        let r = self.inflated[s];
        match &self.solids[s] {
            None => {
                let (a, b) = (p.a[s], p.b[s]);
                obstacle.aabb_distance(&segment_aabb(&a, &b, r)) <= 0.0
                    && obstacle.within(&a, &b, r)
            }
            Some(solid) => {
                let pose = p.pose[s] * solid.local;
                obstacle.aabb_distance(&solid.shape.compute_aabb(&pose)) <= r
                    && obstacle.solid_distance(&pose, solid.shape.as_ref()) <= r
            }
        }
    }

    /// Whether every self-collision pair is apart in posture `p` (groups whose bounding
    /// spheres do not meet are skipped).
    fn pairs_apart(&self, p: &Posture) -> bool {
        let body = self.robot.body();
        let (pairs, bounds) = (body.pairs(), body.bounds());
        let apart = |c: Point3, r: Real, k: usize| {
            let reach = r + bounds[k].radius;
            (c - p.centers[k]).norm_squared() > reach * reach
        };
        body.groups().iter().all(|g| {
            apart(p.centers[g.a], bounds[g.a].radius, g.b)
                || runs(pairs, g).all(|run| {
                    let (c, r) = self.shape_ball(p, pairs[run.start].a);
                    apart(c, r, body.bound_of(pairs[run.start].b))
                        || pairs[run]
                            .iter()
                            .all(|pair| self.pair_distance(p, pair) > 0.0)
                })
        })
    }

    /// A lower bound on the distance between the pairs of `run` (pairs sharing their
    /// first shape, [`runs`]) in posture `p`: the gap between that shape's ball and the
    /// bounding sphere of the other shapes' link (negative when they overlap).
    pub(crate) fn run_gap(&self, p: &Posture, run: &std::ops::Range<usize>) -> Real {
        let body = self.robot.body();
        let first = body.pairs()[run.start];
        let other = body.bound_of(first.b);
        let (c, r) = self.shape_ball(p, first.a);
        (c - p.centers[other]).norm() - r - body.bounds()[other].radius
    }

    /// A ball containing shape `s` in posture `p`: centre and radius.
    fn shape_ball(&self, p: &Posture, s: usize) -> (Point3, Real) {
        match &self.solids[s] {
            None => {
                let (a, b) = (p.a[s], p.b[s]);
                let r = self.robot.body().shapes()[s].radius();
                if a == b {
                    (a, r)
                } else {
                    (
                        Point3::from((a.coords + b.coords) * 0.5),
                        0.5 * (b - a).norm() + r,
                    )
                }
            }
            Some(_) => (p.a[s], self.solid_reach[s]),
        }
    }

    /// A lower bound on the distance between the shapes of group `g` in posture `p`: the
    /// gap between the two bounding spheres (negative when they overlap).
    pub(crate) fn group_gap(&self, p: &Posture, g: &PairGroup) -> Real {
        let bounds = self.robot.body().bounds();
        (p.centers[g.a] - p.centers[g.b]).norm() - bounds[g.a].radius - bounds[g.b].radius
    }

    /// The clearance of configuration `q`: the smallest distance from any robot shape to
    /// any obstacle, minus the margin, and between any self-collision pair. Positive means
    /// valid; `<= 0` means in collision or within the margin. `Real::INFINITY` with no
    /// obstacles and no pairs.
    pub fn clearance(&self, q: &[Real]) -> Real {
        with_posture(|p| {
            self.robot.pose_into(q, p);
            let n = self.inflated.len();
            let mut out = vec![0.0; n];
            let world = self.shape_clearances(p, &vec![Real::INFINITY; n], &mut out);
            let pairs = if self.self_collision {
                self.robot.body().pairs()
            } else {
                &[]
            };
            pairs
                .iter()
                .map(|pair| self.pair_distance(p, pair))
                .fold(world, Real::min)
        })
    }

    /// Per-shape clearances to the obstacles for the posture `p`, each capped at `cap[s]`
    /// (an obstacle that cannot come closer than `cap[s]` is not queried exactly: neither
    /// when the link's bounding sphere is that far from the obstacle's box, nor when the
    /// shape's own box is), written to `out[s]`. Returns the minimum. Stops early
    /// (returning that non-positive value, `out` then partly written) at the first shape
    /// in collision. Self-collision is not included (see [`Self::pair_distance`]).
    pub fn shape_clearances(&self, p: &Posture, cap: &[Real], out: &mut [Real]) -> Real {
        let mut min = Real::INFINITY;
        let mut near: Vec<&Body> = Vec::with_capacity(self.bodies.len());
        for (k, bound) in self.robot.body().bounds().iter().enumerate() {
            let widest = bound
                .shapes
                .clone()
                .map(|s| cap[s])
                .fold(Real::NEG_INFINITY, Real::max);
            near.clear();
            near.extend(self.bodies.iter().filter(|o| {
                o.aabb_point_distance(&p.centers[k]) - bound.radius - self.margin < widest
            }));
            for s in bound.shapes.clone() {
                let c = self.shape_clearance(p, s, &near, cap[s]);
                out[s] = c;
                min = min.min(c);
                if c <= 0.0 {
                    return c;
                }
            }
        }
        min
    }

    /// The clearance of shape `s` to the obstacles `near`, capped at `cap`.
    fn shape_clearance(&self, p: &Posture, s: usize, near: &[&Body], cap: Real) -> Real {
        let r = self.inflated[s];
        let mut best = cap;
        match &self.solids[s] {
            None => {
                let (a, b) = (p.a[s], p.b[s]);
                let seg = segment_aabb(&a, &b, 0.0);
                for obstacle in near {
                    if obstacle.aabb_distance(&seg) - r >= best {
                        continue;
                    }
                    best = best.min(obstacle.distance(&a, &b) - r);
                    if best <= 0.0 {
                        return best;
                    }
                }
            }
            Some(solid) => {
                let pose = p.pose[s] * solid.local;
                let aabb = solid.shape.compute_aabb(&pose);
                for obstacle in near {
                    if obstacle.aabb_distance(&aabb) - r >= best {
                        continue;
                    }
                    best = best.min(obstacle.solid_distance(&pose, solid.shape.as_ref()) - r);
                    if best <= 0.0 {
                        return best;
                    }
                }
            }
        }
        best
    }

    /// The distance between the two shapes of a self-collision pair in posture `p` (no
    /// margin): `<= 0` when they touch.
    pub fn pair_distance(&self, p: &Posture, pair: &SelfPair) -> Real {
        let (a, b) = (pair.a, pair.b);
        match (&self.solids[a], &self.solids[b]) {
            (None, None) => {
                let shapes = self.robot.body().shapes();
                let core = if p.a[a] == p.b[a] && p.a[b] == p.b[b] {
                    (p.a[a] - p.a[b]).norm() // two balls: the common case
                } else {
                    segment_segment_distance(&p.a[a], &p.b[a], &p.a[b], &p.b[b])
                };
                core - shapes[a].radius() - shapes[b].radius()
            }
            _ => {
                let (pa, sa) = self.parry_shape(p, a);
                let (pb, sb) = self.parry_shape(p, b);
                parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref()).unwrap_or(0.0)
            }
        }
    }

    /// Shape `s` of the robot as a parry3d shape with its world pose.
    fn parry_shape(&self, p: &Posture, s: usize) -> (Isometry3, SharedShape) {
        match &self.solids[s] {
            Some(solid) => (p.pose[s] * solid.local, solid.shape.clone()),
            None => {
                let r = self.robot.body().shapes()[s].radius();
                (
                    Isometry3::identity(),
                    SharedShape::new(parry3d::shape::Capsule::new(p.a[s], p.b[s], r)),
                )
            }
        }
    }
}

/// The pairs of group `g` in runs sharing their first shape (pairs are sorted by group,
/// then shape).
pub(crate) fn runs<'a>(
    pairs: &'a [SelfPair],
    g: &'a PairGroup,
) -> impl Iterator<Item = std::ops::Range<usize>> + 'a {
    let mut k = g.pairs.start;
    std::iter::from_fn(move || {
        if k >= g.pairs.end {
            return None;
        }
        let a = pairs[k].a;
        let end = (k..g.pairs.end)
            .find(|&j| pairs[j].a != a)
            .unwrap_or(g.pairs.end);
        let run = k..end;
        k = end;
        Some(run)
    })
}

/// The link pairs of `robot`'s self-collision pairs that collide in every one of
/// `samples` configurations drawn uniformly within the limits (seeded: the same robot
/// gives the same answer): pairs whose geometry overlaps by construction (a housing
/// around the next joint), which the MoveIt Setup Assistant also disables. Link indices,
/// `(low, high)`, sorted. Used for URDF robots given without an SRDF.
///
/// # Complexity
/// `O(samples * (FK + pairs))`.
pub fn always_colliding(robot: &Robot, samples: usize, seed: u64) -> Vec<(usize, usize)> {
    use rand::{RngExt, SeedableRng};
    let body = robot.body();
    let links = body.link_pairs();
    if links.is_empty() || samples == 0 {
        return Vec::new();
    }
    let checker = match CollisionChecker::from_canonical(robot.clone(), &[], 0.0) {
        Ok(c) => c,
        Err(_) => return Vec::new(),
    };
    let mut always = vec![true; links.len()];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut posture = Posture::new();
    let mut q = vec![0.0; robot.dof()];
    for _ in 0..samples {
        for (v, &(lo, hi)) in q.iter_mut().zip(robot.limits()) {
            *v = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
        robot.pose_into(&q, &mut posture);
        let mut hit = vec![false; links.len()];
        for pair in body.pairs() {
            let (a, b) = (body.shapes()[pair.a].link, body.shapes()[pair.b].link);
            let key = (a.min(b), a.max(b));
            if let Ok(k) = links.binary_search(&key)
                && always[k]
                && !hit[k]
                && checker.pair_distance(&posture, pair) <= 0.0
            {
                hit[k] = true;
            }
        }
        for (a, h) in always.iter_mut().zip(&hit) {
            *a &= *h;
        }
        if !always.iter().any(|&a| a) {
            return Vec::new();
        }
    }
    links
        .into_iter()
        .zip(always)
        .filter_map(|(l, a)| a.then_some(l))
        .collect()
}

/// The parry3d form of a solid robot shape (`None` for capsules). A hull that parry3d
/// cannot build (the robot's constructor checks mesh volumes first) becomes its points'
/// bounding box: larger, so still conservative.
fn solid_of(s: &Shape) -> Option<Solid> {
    let plain = |shape| Solid {
        shape,
        local: Isometry3::identity(),
    };
    match &s.geometry {
        ShapeGeometry::Capsule { .. } => None,
        ShapeGeometry::Cuboid { half } => Some(plain(SharedShape::cuboid(half.x, half.y, half.z))),
        ShapeGeometry::Cylinder {
            radius,
            half_height,
        } => {
            // parry's cylinder runs along local y; ours along local z.
            let to_z = crate::math::UnitQuaternion::from_axis_angle(
                &Vector3::x_axis(),
                std::f64::consts::FRAC_PI_2,
            );
            Some(Solid {
                shape: SharedShape::cylinder(*half_height, *radius),
                local: Isometry3::from_parts(Vector3::zeros().into(), to_z),
            })
        }
        ShapeGeometry::Hull { points } => Some(match SharedShape::convex_hull(points) {
            Some(h) => plain(h),
            None => {
                let aabb = parry3d::bounding_volume::Aabb::from_points_ref(points);
                let c = aabb.center();
                let h = aabb.half_extents();
                Solid {
                    shape: SharedShape::cuboid(h.x, h.y, h.z),
                    local: Isometry3::translation(c.x, c.y, c.z),
                }
            }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::IDENTITY_ROTATION;
    use crate::math::Point3;

    fn boxed(center: [Real; 3], size: [Real; 3]) -> Obstacle {
        Obstacle::Box {
            center,
            size,
            rotation: IDENTITY_ROTATION,
        }
    }

    /// The straight-up arm (t2 = pi/2, others 0) is a vertical chain from z = 0 to
    /// z = L1 + L2 + L3 = 33.3 with the last link horizontal (phi = pi/2: r -= L4).
    #[test]
    fn clearance_matches_hand_computation_for_every_shape() {
        let robot = Robot::pi_5dof();
        let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
        // Arm: base column (0,0,0)-(0,0,10.3); upper arm to (0,0,20.6); forearm to
        // (0,0,33.3); last link: phi = pi/2, r -= L4 -> (-11.5, 0, 33.3).
        let f = robot.fk(&q);
        assert!((f.end_effector() - Point3::new(-11.5, 0.0, 33.3)).norm() < 1e-9);
        let cases: Vec<(Obstacle, Real)> = vec![
            (
                Obstacle::Sphere {
                    center: [10.0, 0.0, 5.0],
                    radius: 2.0,
                },
                10.0 - 2.0 - 1.0,
            ),
            (boxed([10.0, 0.0, 5.0], [2.0, 2.0, 2.0]), 9.0 - 1.0),
            (
                Obstacle::Cylinder {
                    center: [10.0, 0.0, 5.0],
                    radius: 2.0,
                    height: 4.0,
                    rotation: IDENTITY_ROTATION,
                },
                8.0 - 1.0,
            ),
            (
                Obstacle::Capsule {
                    a: [10.0, -5.0, 5.0],
                    b: [10.0, 5.0, 5.0],
                    radius: 1.5,
                },
                10.0 - 1.5 - 1.0,
            ),
            (
                Obstacle::Convex {
                    points: vec![
                        [9.0, -1.0, 4.0],
                        [11.0, -1.0, 4.0],
                        [9.0, 1.0, 4.0],
                        [9.0, -1.0, 6.0],
                    ],
                },
                9.0 - 1.0,
            ),
            (
                Obstacle::Mesh {
                    vertices: vec![[9.0, -5.0, -5.0], [9.0, 5.0, -5.0], [9.0, 0.0, 5.0]],
                    triangles: vec![[0, 1, 2]],
                },
                9.0 - 1.0,
            ),
            (
                Obstacle::HalfSpace {
                    normal: [0.0, 0.0, 1.0],
                    offset: -3.0,
                },
                3.0 - 1.0,
            ),
        ];
        for (o, expected) in cases {
            let c = CollisionChecker::new(robot.clone(), std::slice::from_ref(&o), 0.0).unwrap();
            let got = c.clearance(&q);
            assert!((got - expected).abs() < 1e-6, "{o:?}: {got} vs {expected}");
            assert!(c.is_valid(&q));
            // With a margin beyond the clearance it becomes invalid.
            let c = CollisionChecker::new(robot.clone(), std::slice::from_ref(&o), expected + 0.01)
                .unwrap();
            assert!(!c.is_valid(&q), "{o:?} with margin");
            assert!(c.clearance(&q) <= 0.0);
        }
    }

    #[test]
    fn rotated_box_is_rotated() {
        // A bar long in y at x = 5 clears the vertical arm; turned 90 degrees about z it
        // runs along x through the arm's column.
        let robot = Robot::pi_5dof();
        let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
        let plate = |rot: [Real; 4]| Obstacle::Box {
            center: [5.0, 0.0, 5.0],
            size: [0.2, 20.0, 0.2],
            rotation: rot,
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let free = CollisionChecker::new(robot.clone(), &[plate(IDENTITY_ROTATION)], 0.0).unwrap();
        assert!(free.is_valid(&q));
        let hit = CollisionChecker::new(robot, &[plate([s, 0.0, 0.0, s])], 0.0).unwrap();
        assert!(!hit.is_valid(&q));
    }

    #[test]
    fn bad_obstacles_and_margins_are_typed_errors() {
        let robot = Robot::pi_5dof();
        let e = CollisionChecker::new(
            robot.clone(),
            &[
                boxed([0.0; 3], [1.0, 1.0, 1.0]),
                boxed([0.0; 3], [1.0, -1.0, 1.0]),
            ],
            0.0,
        )
        .unwrap_err();
        assert!(matches!(e, CollisionError::Obstacle { index: 1, .. }));
        assert_eq!(
            CollisionChecker::new(robot, &[], -1.0).unwrap_err(),
            CollisionError::Margin(-1.0)
        );
    }
}
