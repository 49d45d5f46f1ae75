//! The arm's collision geometry: shapes attached to links ([`Shape`]), a bound on how far
//! each can move per joint ([`Body::reach`], what certified motion checks divide
//! clearances by), the link pairs checked for self-collision ([`SelfPair`]), and the world
//! placement of every shape for a configuration ([`Posture`]).
//!
//! # Self-collision pairs
//! A URDF robot checks every pair of shapes on different links except: links rigidly
//! attached to each other (no movable joint between them: they never move relative to
//! each other), adjacent links (exactly one movable joint between them: a link and the
//! next one along the chain, counting the links fixed to either as part of it, as the
//! MoveIt Setup Assistant does; they touch at the joint by design: the UR5 model's
//! force-torque sensor, fixed to `wrist_3_link`, overlaps `wrist_2_link` in every pose),
//! and the pairs the caller disables (an SRDF's `disable_collisions`, or pairs found in
//! collision in every sampled configuration, [`crate::collision::always_colliding`]).
//! Pairs never seen in collision over a sample are *not* disabled (the MoveIt Setup
//! Assistant does disable them): a sample cannot prove that a pair never collides, and a
//! certified planner must not return a path through its own links. A DH robot checks its
//! capsules with at least one link between them (see [`Robot::new`]).
//!
//! # Broad phase
//! Every run of shapes on one link has a bounding sphere ([`LinkBound`], radii included),
//! and the self-collision pairs are sorted and grouped by the bounds of their two shapes
//! ([`PairGroup`]): a collision check first tests the bounding spheres against each other
//! and against the obstacles' boxes, and only the groups and links whose spheres come
//! close reach the exact shape tests (the Panda's 690 sphere pairs are 21 groups).

use super::tree::Tree;
use super::urdf::{Geometry, JointType};
use super::{Dh, MAX_SHAPES, Robot, RobotError};
use crate::math::{Isometry3, MAX_DOF, Point3, Real, Vector3};
use std::collections::BTreeMap;

/// The geometry of one collision shape, in its frame (see [`Shape::pose`]).
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeGeometry {
    /// The points within `radius` of the segment `a`-`b` (a ball when `a == b`). For a DH
    /// robot segment `i` joins the origins of frames `i` and `i + 1`, recomputed for every
    /// configuration; `a` and `b` are then unused.
    Capsule {
        /// One end of the core segment.
        a: Point3,
        /// The other end.
        b: Point3,
        /// Radius, `>= 0`.
        radius: Real,
    },
    /// A box centred on the frame's origin with half side lengths `half`.
    Cuboid {
        /// Half extents along x, y, z.
        half: Vector3,
    },
    /// A solid cylinder about the frame's `z` axis, centred on the origin.
    Cylinder {
        /// Radius.
        radius: Real,
        /// Half the length along `z`.
        half_height: Real,
    },
    /// The convex hull of `points` (a mesh's vertices, scaled).
    Hull {
        /// The hull's points.
        points: Vec<Point3>,
    },
}

/// One collision shape on a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// The link it belongs to ([`Body::link_names`] index).
    pub link: usize,
    /// Its frame in the link frame (identity for capsules, whose ends are link-frame
    /// points).
    pub pose: Isometry3,
    /// The shape.
    pub geometry: ShapeGeometry,
    /// The last movable joint that moves it (`None`: static, fixed to the base). Shapes
    /// with the same group are rigidly attached to each other.
    pub group: Option<usize>,
    /// A bound on the distance of any point of the shape's core (a capsule's segment, a
    /// solid's every point) from its link frame's origin.
    pub extent: Real,
}

impl Shape {
    /// Whether the shape is a capsule (or ball): the fast analytic path.
    pub fn is_capsule(&self) -> bool {
        matches!(self.geometry, ShapeGeometry::Capsule { .. })
    }

    /// The capsule radius (0 for solids, whose clearance is to their surface).
    pub fn radius(&self) -> Real {
        match self.geometry {
            ShapeGeometry::Capsule { radius, .. } => radius,
            _ => 0.0,
        }
    }
}

/// A pair of shapes checked for self-collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelfPair {
    /// One shape ([`Body::shapes`] index), the one nearer the base.
    pub a: usize,
    /// The other, further along the chain: joints `first..last` (exclusive) move it
    /// relative to `a`, so over a joint motion `dq` their distance shrinks by at most
    /// `sum_{j in first..last} |dq_j| reach(j, b)`.
    pub b: usize,
    /// First joint between them.
    pub first: usize,
    /// One past the last joint between them.
    pub last: usize,
}

/// A sphere containing every shape of a run of consecutive shapes on one link (their
/// radii included): the broad phase of the collision checks.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkBound {
    /// The link.
    pub link: usize,
    /// Centre in the link frame (URDF robots; a DH capsule's bound is centred on the
    /// midpoint of its segment, recomputed per configuration).
    pub center: Point3,
    /// Radius: no point of the shapes is further from the centre.
    pub radius: Real,
    /// The shapes it bounds ([`Body::shapes`] indices).
    pub shapes: std::ops::Range<usize>,
}

/// The self-collision pairs between the shapes of two bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct PairGroup {
    /// One bound ([`Body::bounds`] index).
    pub a: usize,
    /// The other.
    pub b: usize,
    /// The pairs ([`Body::pairs`] indices).
    pub pairs: std::ops::Range<usize>,
}

/// The collision geometry of a robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    shapes: Vec<Shape>,
    link_names: Vec<String>,
    // reach[j * shapes + s]
    reach: Vec<Real>,
    pairs: Vec<SelfPair>,
    // Link pairs removed by `retain_pairs` (all their shape pairs), sorted.
    dropped: Vec<(usize, usize)>,
    dof: usize,
    bounds: Vec<LinkBound>,
    // bound_of[s]: the bound of shape s.
    bound_of: Vec<usize>,
    groups: Vec<PairGroup>,
}

impl Body {
    /// The capsules of a DH table, with its reach table (`reach[j * dof + i]`).
    pub(super) fn of_dh(dh: &Dh, reach: Vec<Real>) -> Self {
        let n = dh.joints().len();
        let shapes = (0..n)
            .map(|i| Shape {
                link: i,
                pose: Isometry3::identity(),
                geometry: ShapeGeometry::Capsule {
                    a: Point3::origin(),
                    b: Point3::origin(),
                    radius: dh.link_radius(i),
                },
                group: match dh.convention() {
                    super::Convention::Modified => i.checked_sub(1),
                    super::Convention::Standard => Some(i),
                },
                extent: 0.0,
            })
            .collect();
        // One bound per capsule: centred on its segment's midpoint, half its length plus
        // its radius.
        let bounds = (0..n)
            .map(|i| LinkBound {
                link: i,
                center: Point3::origin(),
                radius: 0.5 * dh.offset_length(i) + dh.link_radius(i),
                shapes: i..i + 1,
            })
            .collect();
        let mut body = Self {
            shapes,
            link_names: (0..n).map(|i| format!("link{i}")).collect(),
            reach,
            pairs: Vec::new(),
            dropped: Vec::new(),
            dof: n,
            bounds,
            bound_of: (0..n).collect(),
            groups: Vec::new(),
        };
        // Self-collision: capsules `i < k` with at least one link between them (`k >= i +
        // 2`; consecutive capsules share a joint and always touch). Capsule `i` ends at
        // origin `i + 1`, capsule `k` starts at origin `k`, and the links between have
        // fixed lengths, so when those lengths sum to at most `r_i + r_k` the two touch in
        // every configuration: such pairs are not checked and are reported as dropped
        // (proven, not sampled). The paper's arm: its zero-length second row makes
        // capsules 0 and 2 meet at the shoulder.
        let rank = |s: &Shape| s.group.map_or(0, |g| g + 1);
        for i in 0..n {
            for k in i + 2..n {
                let between: Real = (i + 1..k).map(|m| dh.offset_length(m)).sum();
                if between <= dh.link_radius(i) + dh.link_radius(k) {
                    body.dropped.push((i, k));
                    continue;
                }
                body.pairs.push(SelfPair {
                    a: i,
                    b: k,
                    first: rank(&body.shapes[i]),
                    last: rank(&body.shapes[k]),
                });
            }
        }
        body.group_pairs();
        body
    }

    /// No self-collision pairs at all (a DH robot with `self_collision: false`).
    pub(super) fn clear_pairs(&mut self) {
        self.pairs.clear();
        self.dropped.clear();
        self.groups.clear();
    }

    /// Sorts the pairs by the bounds of their shapes and groups them ([`PairGroup`]).
    fn group_pairs(&mut self) {
        let key = |p: &SelfPair| {
            let (x, y) = (self.bound_of[p.a], self.bound_of[p.b]);
            (x.min(y), x.max(y), p.a, p.b)
        };
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.sort_by_key(key);
        self.groups.clear();
        let mut start = 0;
        for k in 1..=pairs.len() {
            let (a, b, ..) = key(&pairs[start]);
            if k == pairs.len() || key(&pairs[k]).0 != a || key(&pairs[k]).1 != b {
                self.groups.push(PairGroup {
                    a,
                    b,
                    pairs: start..k,
                });
                start = k;
            }
        }
        self.pairs = pairs;
    }

    /// The bounds of runs of shapes on one link (URDF robots): centre the mean of the
    /// shapes' centres, radius the largest distance to a point of a shape.
    fn link_bounds(shapes: &[Shape]) -> (Vec<LinkBound>, Vec<usize>) {
        let mut bounds = Vec::new();
        let mut bound_of = vec![0; shapes.len()];
        let mut start = 0;
        for k in 1..=shapes.len() {
            if k < shapes.len() && shapes[k].link == shapes[start].link {
                continue;
            }
            let run = &shapes[start..k];
            let centre_of = |s: &Shape| match &s.geometry {
                ShapeGeometry::Capsule { a, b, .. } => Point3::from((a.coords + b.coords) * 0.5),
                _ => Point3::from(s.pose.translation.vector),
            };
            let sum = run
                .iter()
                .fold(Vector3::zeros(), |acc, s| acc + centre_of(s).coords);
            let center = Point3::from(sum / run.len() as Real);
            let radius = run
                .iter()
                .map(|s| match &s.geometry {
                    ShapeGeometry::Capsule { a, b, radius } => {
                        (a - center).norm().max((b - center).norm()) + radius
                    }
                    ShapeGeometry::Cuboid { half } => (centre_of(s) - center).norm() + half.norm(),
                    ShapeGeometry::Cylinder {
                        radius,
                        half_height,
                    } => (centre_of(s) - center).norm() + radius.hypot(*half_height),
                    ShapeGeometry::Hull { points } => points
                        .iter()
                        .map(|p| (s.pose * p - center).norm())
                        .fold(0.0, Real::max),
                })
                .fold(0.0, Real::max);
            // Rounding: the bound must contain the shapes, so grow it by a hair.
            let radius = radius * (1.0 + 1e-12) + 1e-12;
            for b in &mut bound_of[start..k] {
                *b = bounds.len();
            }
            bounds.push(LinkBound {
                link: shapes[start].link,
                center,
                radius,
                shapes: start..k,
            });
            start = k;
        }
        (bounds, bound_of)
    }

    /// The shapes of a URDF chain (see [`Robot::from_urdf`]).
    pub(super) fn of_tree(
        tree: &Tree,
        disabled: &[(String, String)],
        meshes: &BTreeMap<String, Vec<Point3>>,
    ) -> Result<Self, RobotError> {
        let chain = tree.chain();
        let links = chain.links();
        let count = chain.geometries().len();
        if count > MAX_SHAPES {
            return Err(RobotError::TooManyShapes {
                count,
                max: MAX_SHAPES,
            });
        }
        let mut shapes = Vec::with_capacity(count);
        for g in chain.geometries() {
            let pose = g.collision.origin;
            let (geometry, pose) = match &g.collision.geometry {
                Geometry::Sphere { radius } => {
                    let c = Point3::from(pose.translation.vector);
                    (
                        ShapeGeometry::Capsule {
                            a: c,
                            b: c,
                            radius: *radius,
                        },
                        Isometry3::identity(),
                    )
                }
                Geometry::Box { size } => (
                    ShapeGeometry::Cuboid {
                        half: Vector3::from(*size) * 0.5,
                    },
                    pose,
                ),
                Geometry::Cylinder { radius, length } => (
                    ShapeGeometry::Cylinder {
                        radius: *radius,
                        half_height: 0.5 * length,
                    },
                    pose,
                ),
                Geometry::Mesh { filename, scale } => {
                    let points = meshes
                        .get(filename)
                        .ok_or_else(|| RobotError::MissingMesh {
                            link: links[g.link].name.clone(),
                            filename: filename.clone(),
                        })?;
                    let s = Vector3::from(*scale);
                    let points = points
                        .iter()
                        .map(|p| Point3::from(p.coords.component_mul(&s)))
                        .collect();
                    (ShapeGeometry::Hull { points }, pose)
                }
            };
            let extent = match &geometry {
                ShapeGeometry::Capsule { a, b, .. } => a.coords.norm().max(b.coords.norm()),
                ShapeGeometry::Cuboid { half } => pose.translation.vector.norm() + half.norm(),
                ShapeGeometry::Cylinder {
                    radius,
                    half_height,
                } => pose.translation.vector.norm() + radius.hypot(*half_height),
                ShapeGeometry::Hull { points } => points
                    .iter()
                    .map(|p| (pose * p).coords.norm())
                    .fold(0.0, Real::max),
            };
            shapes.push(Shape {
                link: g.link,
                pose,
                geometry,
                group: links[g.link].moved_by,
                extent,
            });
        }
        let dof = chain.dof();
        let reach = tree_reach(tree, &shapes);
        let link_names: Vec<String> = links.iter().map(|l| l.name.clone()).collect();
        let disabled_link = |a: usize, b: usize| {
            let (na, nb) = (&link_names[a], &link_names[b]);
            disabled
                .iter()
                .any(|(x, y)| (x == na && y == nb) || (x == nb && y == na))
        };
        let mut pairs = Vec::new();
        // Rank of a rigid group: 0 for the base's, k + 1 for joint k's. In a serial chain
        // the movable joints between two links are exactly those of ranks in between.
        let rank = |g: Option<usize>| g.map_or(0, |g| g + 1);
        for (i, si) in shapes.iter().enumerate() {
            for (k, sk) in shapes.iter().enumerate().skip(i + 1) {
                let (la, lb) = (si.link, sk.link);
                if rank(si.group).abs_diff(rank(sk.group)) < 2 || disabled_link(la, lb) {
                    continue;
                }
                let (a, b) = if rank(si.group) < rank(sk.group) {
                    (i, k)
                } else {
                    (k, i)
                };
                pairs.push(SelfPair {
                    a,
                    b,
                    first: rank(shapes[a].group),
                    last: rank(shapes[b].group),
                });
            }
        }
        let (bounds, bound_of) = Self::link_bounds(&shapes);
        let mut body = Self {
            shapes,
            link_names,
            reach,
            pairs,
            dropped: Vec::new(),
            dof,
            bounds,
            bound_of,
            groups: Vec::new(),
        };
        body.group_pairs();
        Ok(body)
    }

    /// The shapes, grouped by link in link order.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Link names: the URDF's, or `link0`.. for a DH robot's segments.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// The self-collision pairs checked, sorted by [`PairGroup`].
    pub fn pairs(&self) -> &[SelfPair] {
        &self.pairs
    }

    /// The bounding spheres of the links' shapes (broad phase).
    pub fn bounds(&self) -> &[LinkBound] {
        &self.bounds
    }

    /// The bound ([`Body::bounds`] index) of shape `s`.
    pub fn bound_of(&self, s: usize) -> usize {
        self.bound_of[s]
    }

    /// The self-collision pairs grouped by the bounds of their shapes.
    pub fn groups(&self) -> &[PairGroup] {
        &self.groups
    }

    /// The distinct link pairs among [`Body::pairs`], by link index.
    pub fn link_pairs(&self) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = self
            .pairs
            .iter()
            .map(|p| {
                let (a, b) = (self.shapes[p.a].link, self.shapes[p.b].link);
                (a.min(b), a.max(b))
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    pub(super) fn retain_pairs(&mut self, keep: impl Fn(&SelfPair) -> bool) {
        let before = self.link_pairs();
        self.pairs.retain(|p| keep(p));
        self.group_pairs();
        let after = self.link_pairs();
        self.dropped.extend(
            before
                .into_iter()
                .filter(|p| after.binary_search(p).is_err()),
        );
        self.dropped.sort_unstable();
        self.dropped.dedup();
    }

    /// The link pairs no longer checked after [`Robot::without_pairs`], by link index.
    pub fn dropped_link_pairs(&self) -> &[(usize, usize)] {
        &self.dropped
    }

    /// See [`Robot::reach`].
    #[inline]
    pub fn reach(&self, joint: usize, shape: usize) -> Real {
        self.reach[joint * self.shapes.len() + shape]
    }

    /// Degrees of freedom of the robot it belongs to.
    pub fn dof(&self) -> usize {
        self.dof
    }
}

/// `reach[j * shapes + s]` of a URDF tree: for a revolute joint moving shape `s`, the
/// length of the tree path from the joint's frame origin (on its axis) to the shape's
/// link origin (each link's origin offset, plus the full travel of every prismatic joint
/// on the way) plus the shape's extent; 1 for a prismatic joint moving it; 0 otherwise.
fn tree_reach(tree: &Tree, shapes: &[Shape]) -> Vec<Real> {
    let chain = tree.chain();
    let links = chain.links();
    let joints = chain.joints();
    let n = shapes.len();
    let mut reach = vec![0.0; joints.len() * n];
    // Per link: per movable joint above it, the path length from that joint's frame.
    let mut along = vec![[None::<Real>; MAX_DOF]; links.len()];
    for (l, row) in along.iter_mut().enumerate() {
        let mut acc = 0.0;
        let mut cur = l;
        loop {
            let link = &links[cur];
            if let Some(k) = link.joint {
                row[k] = Some(acc);
                acc += match joints[k].kind {
                    JointType::Prismatic => joints[k].lower.abs().max(joints[k].upper.abs()),
                    _ => 0.0,
                };
            }
            acc += link.origin.translation.vector.norm();
            match link.parent {
                Some(p) => cur = p,
                None => break,
            }
        }
    }
    for (s, shape) in shapes.iter().enumerate() {
        for (k, d) in along[shape.link].iter().enumerate().take(joints.len()) {
            if let Some(d) = d {
                reach[k * n + s] = match joints[k].kind {
                    JointType::Prismatic => 1.0,
                    _ => d + shape.extent,
                };
            }
        }
    }
    reach
}

/// Where every shape of a robot is for one configuration, in the base (world) frame.
///
/// Reused between configurations: [`Robot::pose_into`] overwrites it without allocating
/// once it has grown to the robot's size.
#[derive(Clone, Debug, Default)]
pub struct Posture {
    /// Per shape: a capsule's core segment ends; a solid's centre (twice).
    pub a: Vec<Point3>,
    /// See [`Posture::a`].
    pub b: Vec<Point3>,
    /// Per shape: a solid's pose (identity for capsules).
    pub pose: Vec<Isometry3>,
    /// Per [`LinkBound`]: its centre.
    pub centers: Vec<Point3>,
    /// The end-effector point.
    pub tip: Point3,
    links: Vec<Isometry3>,
}

impl Posture {
    /// An empty posture.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Robot {
    /// Places every collision shape for configuration `q` (see [`Posture`]).
    ///
    /// # Complexity
    /// One FK plus one transform per shape.
    pub fn pose_into(&self, q: &[Real], out: &mut Posture) {
        let n = self.body.shapes.len();
        out.a.clear();
        out.b.clear();
        out.pose.clear();
        out.centers.clear();
        if let Some(tree) = self.tree() {
            tree.link_poses_into(q, &mut out.links);
            for s in &self.body.shapes {
                let link = &out.links[s.link];
                match &s.geometry {
                    ShapeGeometry::Capsule { a, b, .. } => {
                        let wa = link * a;
                        out.a.push(wa);
                        out.b.push(if a == b { wa } else { link * b });
                        out.pose.push(Isometry3::identity());
                    }
                    _ => {
                        let pose = link * s.pose;
                        let c = Point3::from(pose.translation.vector);
                        out.a.push(c);
                        out.b.push(c);
                        out.pose.push(pose);
                    }
                }
            }
            for b in &self.body.bounds {
                out.centers.push(out.links[b.link] * b.center);
            }
            out.tip = Point3::from(out.links[tree.chain().tip()].translation.vector);
        } else {
            let o = self.origins(q);
            for i in 0..n {
                let (a, b) = (o.origin(i), o.origin(i + 1));
                out.a.push(a);
                out.b.push(b);
                out.pose.push(Isometry3::identity());
                out.centers.push(Point3::from((a.coords + b.coords) * 0.5));
            }
            out.tip = o.end_effector();
        }
    }

    /// As [`Robot::pose_into`], into a new [`Posture`].
    pub fn pose(&self, q: &[Real]) -> Posture {
        let mut p = Posture::new();
        self.pose_into(q, &mut p);
        p
    }

    /// Every link's pose for `q`, in the base frame (DH robots: the frames `1..=dof`
    /// as links `0..dof`).
    pub fn link_poses(&self, q: &[Real]) -> Vec<Isometry3> {
        match self.tree() {
            Some(tree) => {
                let mut out = Vec::new();
                tree.link_poses_into(q, &mut out);
                out
            }
            None => {
                let f = self.fk(q);
                (1..f.len()).map(|k| f.isometry(k)).collect()
            }
        }
    }
}
