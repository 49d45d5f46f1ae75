//! The robot model: a serial chain of movable joints with collision geometry on its links,
//! given by a Denavit-Hartenberg table or by a URDF document.
//!
//! A [`Robot`] is validated on construction ([`Robot::new`], [`Robot::from_urdf`]) and
//! immutable afterwards, so every other module may assume finite parameters, `min <= max`
//! limits and a sane size. Kinematics live in [`fk`] (forward) and [`ik`] (inverse); URDF
//! and SRDF documents are read by [`urdf`]; the built-in robots are in [`preset`](mod@preset).
//!
//! # Collision geometry ([`body`])
//! - A DH robot is a chain of capsules: segment `i` (for `i` in `0..dof`) joins the
//!   origin of frame `i` to the origin of frame `i + 1`, frame `0` being the world (base)
//!   frame; so the first segment is the base column. Segment `i` has radius
//!   [`Dh::link_radius`]`(i)`. A segment of zero length is a sphere. The end effector is
//!   the origin of the last frame.
//! - A URDF robot's shapes are its links' `<collision>` elements (spheres, boxes,
//!   cylinders, convex hulls of meshes), on every link of the chain and on the links fixed
//!   to them (flange, hand, fingers). The end effector is the tip link's origin.

pub mod body;
pub mod fk;
pub mod ik;
pub mod preset;
mod tree;
pub mod urdf;

pub use body::{Body, LinkBound, PairGroup, SelfPair, Shape, ShapeGeometry};
pub use preset::preset;
pub(crate) use tree::Tree;

use crate::math::{MAX_DOF, Point3, Real, Short};
use std::f64::consts::PI;
use std::sync::Arc;

/// Which Denavit-Hartenberg convention a table is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Convention {
    /// Modified (Craig): row `i` is `(alpha_{i-1}, a_{i-1}, d_i, theta_i)` and
    /// `T_i = Rx(alpha) Dx(a) Rz(theta) Dz(d)`; joint `i` turns about `z` of frame `i`.
    Modified,
    /// Standard (classic): `T_i = Rz(theta) Dz(d) Dx(a) Rx(alpha)`; joint `i` turns about
    /// `z` of frame `i - 1`.
    Standard,
}

/// One revolute joint: its row of the DH table and its limits (radians).
///
/// The joint angle `theta = q + theta_offset`, `q` being the configuration value, which
/// must lie in `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Twist angle (radians).
    pub alpha: Real,
    /// Link length.
    pub a: Real,
    /// Link offset.
    pub d: Real,
    /// Constant added to the configuration value to give the DH angle.
    pub theta_offset: Real,
    /// Lower joint limit (radians).
    pub min: Real,
    /// Upper joint limit (radians).
    pub max: Real,
}

impl Joint {
    /// A joint with zero offset.
    pub const fn new(alpha: Real, a: Real, d: Real, min: Real, max: Real) -> Self {
        Self {
            alpha,
            a,
            d,
            theta_offset: 0.0,
            min,
            max,
        }
    }
}

/// The most collision shapes a robot may have (all links together).
pub const MAX_SHAPES: usize = 1024;

/// The largest absolute length (a, d, radius) accepted, in the robot's unit.
pub const MAX_LENGTH: Real = 1.0e6;
/// The largest absolute joint limit accepted (radians).
pub const MAX_LIMIT: Real = 8.0 * PI;
/// Tolerance (radians) when checking a configuration against the limits.
pub const LIMIT_TOLERANCE: Real = 1e-9;

/// Why a DH table was rejected. `field` names the offending field as it appears on the
/// wire, e.g. `joints[2].min`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// The chain has no joints.
    #[error("the robot has no joints")]
    NoJoints,
    /// More joints than [`MAX_DOF`].
    #[error("the robot has {count} joints; at most {max} are supported")]
    TooManyJoints {
        /// Joints given.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A NaN or infinite number.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// The field at fault.
        field: String,
    },
    /// A number outside the accepted range.
    #[error("{field} = {} is outside the accepted range [{}, {}]", Short(*value), Short(*low), Short(*high))]
    OutOfRange {
        /// The field at fault.
        field: String,
        /// The value given.
        value: Real,
        /// Lowest accepted value.
        low: Real,
        /// Highest accepted value.
        high: Real,
    },
    /// `min > max`.
    #[error("joints[{joint}]: min {} is greater than max {}", Short(*min), Short(*max))]
    LimitsInverted {
        /// Joint index.
        joint: usize,
        /// Lower limit given.
        min: Real,
        /// Upper limit given.
        max: Real,
    },
    /// Per-link radii given, but not one per link.
    #[error("link_radius has {got} entries; expected 1 or {expected} (one per link)")]
    RadiusCount {
        /// Links of the chain.
        expected: usize,
        /// Radii given.
        got: usize,
    },
    /// A `<mesh>` whose file the request did not carry.
    #[error("link {link}: mesh file {filename:?} was not given (send it in \"meshes\")")]
    MissingMesh {
        /// The link.
        link: String,
        /// The filename as written in the URDF.
        filename: String,
    },
    /// More collision shapes than [`MAX_SHAPES`].
    #[error("the robot has {count} collision shapes; at most {max} are supported")]
    TooManyShapes {
        /// Shapes of the robot.
        count: usize,
        /// The limit.
        max: usize,
    },
}

/// Why a joint vector was rejected for a robot.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JointsError {
    /// Wrong number of entries.
    #[error("expected {expected} joint values, got {got}")]
    WrongLength {
        /// The robot's degrees of freedom.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A NaN or infinite entry.
    #[error("joint {index} is not a finite number")]
    NotFinite {
        /// Index of the entry.
        index: usize,
    },
    /// An entry outside the joint limits.
    #[error("joint {index} = {} is outside its limits [{}, {}]", Short(*value), Short(*min), Short(*max))]
    OutOfLimits {
        /// Index of the entry.
        index: usize,
        /// Value given.
        value: Real,
        /// Lower limit.
        min: Real,
        /// Upper limit.
        max: Real,
    },
}

/// A joint configuration stored inline (no heap allocation), `dof` entries long.
///
/// Dereferences to `[Real]`.
///
/// ```
/// use armplan_core::robot::Joints;
/// let q = Joints::from_slice(&[1.0, 2.0, 3.0]);
/// assert_eq!(q.len(), 3);
/// assert_eq!(&q[..], &[1.0, 2.0, 3.0]);
/// ```
#[derive(Clone, Copy, PartialEq)]
pub struct Joints {
    len: u8,
    q: [Real; MAX_DOF],
}

impl Joints {
    /// Copies a slice of at most [`MAX_DOF`] values.
    ///
    /// # Panics
    /// If `q.len() > MAX_DOF` (callers hold validated robots, whose dof never exceeds it).
    pub fn from_slice(q: &[Real]) -> Self {
        assert!(q.len() <= MAX_DOF, "at most {MAX_DOF} joints");
        let mut out = [0.0; MAX_DOF];
        out[..q.len()].copy_from_slice(q);
        Self {
            len: q.len() as u8,
            q: out,
        }
    }

    /// `dof` zeros.
    pub fn zeros(dof: usize) -> Self {
        Self::from_slice(&[0.0; MAX_DOF][..dof])
    }

    /// The values as a mutable slice.
    pub fn as_mut_slice(&mut self) -> &mut [Real] {
        &mut self.q[..self.len as usize]
    }

    /// The values as a `Vec`.
    pub fn to_vec(&self) -> Vec<Real> {
        self.values().to_vec()
    }

    fn values(&self) -> &[Real] {
        &self.q[..self.len as usize]
    }
}

impl std::ops::Deref for Joints {
    type Target = [Real];
    fn deref(&self) -> &[Real] {
        self.values()
    }
}

impl std::ops::DerefMut for Joints {
    fn deref_mut(&mut self) -> &mut [Real] {
        self.as_mut_slice()
    }
}

impl std::fmt::Debug for Joints {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// Distances along a joint-space line: the L2 norm of `b - a`.
pub fn joint_distance(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<Real>()
        .sqrt()
}

/// The largest absolute per-joint difference `max_j |b_j - a_j|`.
pub fn max_joint_step(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, Real::max)
}

/// A validated robot: a serial chain of movable joints with collision geometry on its
/// links. Built from a DH table ([`Robot::new`], links as capsules between frame origins)
/// or from a URDF chain ([`Robot::from_urdf`], links with their own geometry, a hand,
/// self-collision pairs).
///
/// Cheap to clone: the collision geometry is shared.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    model: Model,
    limits: Vec<(Real, Real)>,
    body: Arc<Body>,
}

/// How the chain's poses are computed.
#[derive(Clone, Debug, PartialEq)]
enum Model {
    Dh(Dh),
    Tree(Arc<Tree>),
}

/// A validated Denavit-Hartenberg table with its link radii: the model of a DH robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Dh {
    convention: Convention,
    joints: Vec<Joint>,
    radius: Vec<Real>,
    // Precomputed cos/sin of each alpha.
    cos_alpha: Vec<Real>,
    sin_alpha: Vec<Real>,
}

impl Dh {
    /// The DH convention.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// The DH rows.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Radius of collision segment `i`.
    pub fn link_radius(&self, i: usize) -> Real {
        self.radius[i]
    }

    /// All segment radii.
    pub fn link_radii(&self) -> &[Real] {
        &self.radius
    }

    pub(crate) fn cos_sin_alpha(&self, i: usize) -> (Real, Real) {
        (self.cos_alpha[i], self.sin_alpha[i])
    }

    /// Length of the fixed offset from frame `k` to frame `k + 1` (`sqrt(a^2 + d^2)` of the
    /// row that carries it); independent of the configuration.
    fn offset_length(&self, k: usize) -> Real {
        let j = &self.joints[k];
        (j.a * j.a + j.d * j.d).sqrt()
    }

    /// `reach[j * dof + i]`: see [`Robot::reach`]; segment `i` is shape `i`.
    fn compute_reach(&self) -> Vec<Real> {
        let n = self.joints.len();
        let mut reach = vec![0.0; n * n];
        for j in 0..n {
            // The frame whose origin lies on joint j's axis, and the first frame it moves.
            // Modified: joint j turns about z of frame j + 1 (1-based frames; frame 0 =
            // world), whose origin is frame j + 1's; it moves origins j + 2 .. n.
            // Standard: joint j turns about z of frame j, origin frame j; it moves origins
            // j + 1 .. n.
            let (axis_frame, first_moved) = match self.convention {
                Convention::Modified => (j + 1, j + 2),
                Convention::Standard => (j, j + 1),
            };
            // dist[f] bounds |origin_f - origin_axis| for f >= axis_frame.
            let mut dist = vec![0.0; n + 1];
            for f in axis_frame + 1..=n {
                dist[f] = dist[f - 1] + self.offset_length(f - 1);
            }
            for i in 0..n {
                // Segment i joins origins i and i + 1. It moves if origin i + 1 moves.
                if i + 1 < first_moved {
                    continue;
                }
                // Moving segments start at or after the axis frame, so dist covers both
                // ends; distance to a point is convex along the segment.
                reach[j * n + i] = dist[i].max(dist[i + 1]);
            }
        }
        reach
    }
}

impl Robot {
    /// Builds and validates a chain.
    ///
    /// `link_radius` holds one radius for every link, or `dof` radii (segment `i` gets
    /// `link_radius[i]`). Self-collision is checked between capsules with at least one
    /// link between them, except pairs the links in between are too short to keep apart
    /// (they touch in every configuration; reported as dropped); see
    /// [`Robot::without_self_collision`] to turn it off.
    ///
    /// # Errors
    /// [`RobotError`] naming the field at fault: no joints, more than [`MAX_DOF`] joints,
    /// NaN/inf anywhere, lengths or radii beyond [`MAX_LENGTH`] (radii must be `>= 0`),
    /// limits beyond [`MAX_LIMIT`], `min > max`, or a radius list of the wrong length.
    ///
    /// ```
    /// use armplan_core::robot::{Convention, Joint, Robot, RobotError};
    /// let j = Joint::new(0.0, 1.0, 0.0, -1.0, 1.0);
    /// assert!(Robot::new(Convention::Standard, vec![j, j], &[0.1]).is_ok());
    /// let bad = Joint { min: 2.0, ..j };
    /// assert!(matches!(
    ///     Robot::new(Convention::Standard, vec![bad], &[0.1]),
    ///     Err(RobotError::LimitsInverted { joint: 0, .. })
    /// ));
    /// ```
    pub fn new(
        convention: Convention,
        joints: Vec<Joint>,
        link_radius: &[Real],
    ) -> Result<Self, RobotError> {
        if joints.is_empty() {
            return Err(RobotError::NoJoints);
        }
        if joints.len() > MAX_DOF {
            return Err(RobotError::TooManyJoints {
                count: joints.len(),
                max: MAX_DOF,
            });
        }
        let check = |field: String, v: Real, low: Real, high: Real| {
            if !v.is_finite() {
                Err(RobotError::NotFinite { field })
            } else if v < low || v > high {
                Err(RobotError::OutOfRange {
                    field,
                    value: v,
                    low,
                    high,
                })
            } else {
                Ok(())
            }
        };
        for (i, j) in joints.iter().enumerate() {
            check(format!("joints[{i}].alpha"), j.alpha, -MAX_LIMIT, MAX_LIMIT)?;
            check(format!("joints[{i}].a"), j.a, -MAX_LENGTH, MAX_LENGTH)?;
            check(format!("joints[{i}].d"), j.d, -MAX_LENGTH, MAX_LENGTH)?;
            check(
                format!("joints[{i}].theta_offset"),
                j.theta_offset,
                -MAX_LIMIT,
                MAX_LIMIT,
            )?;
            check(format!("joints[{i}].min"), j.min, -MAX_LIMIT, MAX_LIMIT)?;
            check(format!("joints[{i}].max"), j.max, -MAX_LIMIT, MAX_LIMIT)?;
            if j.min > j.max {
                return Err(RobotError::LimitsInverted {
                    joint: i,
                    min: j.min,
                    max: j.max,
                });
            }
        }
        let dof = joints.len();
        let radius = match link_radius.len() {
            1 => vec![link_radius[0]; dof],
            n if n == dof => link_radius.to_vec(),
            n => {
                return Err(RobotError::RadiusCount {
                    expected: dof,
                    got: n,
                });
            }
        };
        for (i, &r) in radius.iter().enumerate() {
            let field = if link_radius.len() == 1 {
                "link_radius".to_string()
            } else {
                format!("link_radius[{i}]")
            };
            check(field, r, 0.0, MAX_LENGTH)?;
        }
        let cos_alpha = joints.iter().map(|j| j.alpha.cos()).collect();
        let sin_alpha = joints.iter().map(|j| j.alpha.sin()).collect();
        let limits = joints.iter().map(|j| (j.min, j.max)).collect();
        let dh = Dh {
            convention,
            joints,
            radius,
            cos_alpha,
            sin_alpha,
        };
        let body = Body::of_dh(&dh, dh.compute_reach());
        Ok(Self {
            model: Model::Dh(dh),
            limits,
            body: Arc::new(body),
        })
    }

    /// A planning robot from a URDF chain ([`urdf::UrdfModel::select`]): its movable
    /// joints are the joint vector (base to tip), its links' collision geometry the
    /// collision model (meshes resolved through `meshes`: filename to the convex hull's
    /// points, in the mesh's own unscaled coordinates), and every link pair is checked for
    /// self-collision except rigidly attached links, links joined directly by a joint, and
    /// the `disabled` pairs (an SRDF's `disable_collisions`, by link name).
    ///
    /// # Errors
    /// [`RobotError::MissingMesh`] for a mesh not in `meshes`,
    /// [`RobotError::TooManyShapes`] beyond [`MAX_SHAPES`].
    ///
    /// # Complexity
    /// `O(links^2 + shapes^2)` (the pair table).
    pub fn from_urdf(
        chain: urdf::UrdfRobot,
        disabled: &[(String, String)],
        meshes: &std::collections::BTreeMap<String, Vec<Point3>>,
    ) -> Result<Self, RobotError> {
        let limits = chain.joints().iter().map(|j| (j.lower, j.upper)).collect();
        let tree = Tree::new(chain);
        let body = Body::of_tree(&tree, disabled, meshes)?;
        Ok(Self {
            model: Model::Tree(Arc::new(tree)),
            limits,
            body: Arc::new(body),
        })
    }

    /// The same robot without self-collision checks (a DH robot's `self_collision: false`:
    /// for arms whose limits keep the links apart, or to reproduce answers of the DH model
    /// before self-collision was checked).
    pub fn without_self_collision(&self) -> Self {
        let mut body = (*self.body).clone();
        body.clear_pairs();
        Self {
            body: Arc::new(body),
            ..self.clone()
        }
    }

    /// The same robot with fewer self-collision pairs: those for which `drop(pair)` is
    /// true are no longer checked (the pairs found always in collision by sampling; see
    /// [`crate::collision::always_colliding`]).
    pub fn without_pairs(&self, drop: impl Fn(&SelfPair) -> bool) -> Self {
        let mut body = (*self.body).clone();
        body.retain_pairs(|p| !drop(p));
        Self {
            body: Arc::new(body),
            ..self.clone()
        }
    }

    /// The paper's 5-DOF arm (Pi, Zhang, Zhang, Li and Yu, "Research on robot manipulator path planning based
    /// on Delaunay map", Tables 1 and 2; cm): modified DH
    /// `1:(0,0,L1) 2:(pi/2,0,0) 3:(0,L2,0) 4:(0,L3,0) 5:(-pi/2,0,L4)` with
    /// `L1 = 10.3, L2 = 10.3, L3 = 12.7, L4 = 11.5`, link radius 1.0 cm, and limits
    /// `t1 [-pi,pi], t2 [0,pi], t3 [-pi,pi], t4 [-3pi/2, pi/2], t5 [-pi,pi]`.
    pub fn pi_5dof() -> Self {
        let (l1, l2, l3, l4) = PI_5DOF_LENGTHS;
        let h = PI / 2.0;
        let joints = vec![
            Joint::new(0.0, 0.0, l1, -PI, PI),
            Joint::new(h, 0.0, 0.0, 0.0, PI),
            Joint::new(0.0, l2, 0.0, -PI, PI),
            Joint::new(0.0, l3, 0.0, -1.5 * PI, h),
            Joint::new(-h, 0.0, l4, -PI, PI),
        ];
        Self::new(Convention::Modified, joints, &[1.0]).expect("the preset is valid")
    }

    /// A built-in robot by name ([`preset::NAMES`]: `"pi-5dof"`, `"panda"`, `"ur5"`), or
    /// `None`; the same as [`preset()`].
    pub fn preset(name: &str) -> Option<Self> {
        preset::preset(name)
    }

    /// Degrees of freedom (joints).
    pub fn dof(&self) -> usize {
        self.limits.len()
    }

    /// The DH table, for a DH robot.
    pub fn dh(&self) -> Option<&Dh> {
        match &self.model {
            Model::Dh(dh) => Some(dh),
            Model::Tree(_) => None,
        }
    }

    /// The URDF chain, for a URDF robot.
    pub fn urdf(&self) -> Option<&urdf::UrdfRobot> {
        match &self.model {
            Model::Dh(_) => None,
            Model::Tree(t) => Some(t.chain()),
        }
    }

    pub(crate) fn tree(&self) -> Option<&Tree> {
        match &self.model {
            Model::Dh(_) => None,
            Model::Tree(t) => Some(t),
        }
    }

    /// The joint names, base to tip: the URDF's, or `joint1`.. `jointN` for a DH table.
    pub fn joint_names(&self) -> Vec<String> {
        match &self.model {
            Model::Dh(_) => (1..=self.dof()).map(|i| format!("joint{i}")).collect(),
            Model::Tree(t) => t.chain().joints().iter().map(|j| j.name.clone()).collect(),
        }
    }

    /// Whether joint `j` is prismatic (a translation; its values are lengths).
    pub fn is_prismatic(&self, j: usize) -> bool {
        match &self.model {
            Model::Dh(_) => false,
            Model::Tree(t) => t.chain().joints()[j].kind == urdf::JointType::Prismatic,
        }
    }

    /// The collision geometry, its motion bounds and self-collision pairs.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// `(min, max)` of every joint, base to tip.
    pub fn limits(&self) -> &[(Real, Real)] {
        &self.limits
    }

    /// Lower limits.
    pub fn min_limits(&self) -> impl Iterator<Item = Real> + '_ {
        self.limits.iter().map(|l| l.0)
    }

    /// Upper limits.
    pub fn max_limits(&self) -> impl Iterator<Item = Real> + '_ {
        self.limits.iter().map(|l| l.1)
    }

    /// The arm's length scale: the sum of its fixed link offsets (DH `sqrt(a^2 + d^2)`
    /// per row; URDF link origins and prismatic travels), for scale-aware tolerances.
    pub fn scale(&self) -> Real {
        match &self.model {
            Model::Dh(dh) => (0..dh.joints.len()).map(|k| dh.offset_length(k)).sum(),
            Model::Tree(t) => {
                let chain = t.chain();
                let links: Real = chain
                    .links()
                    .iter()
                    .map(|l| l.origin.translation.vector.norm())
                    .sum();
                let travel: Real = chain
                    .joints()
                    .iter()
                    .filter(|j| j.kind == urdf::JointType::Prismatic)
                    .map(|j| j.lower.abs().max(j.upper.abs()))
                    .sum();
                links + travel
            }
        }
    }

    /// The middle of the limits.
    pub fn mid_limits(&self) -> Joints {
        let mid: Vec<Real> = self.limits.iter().map(|l| 0.5 * (l.0 + l.1)).collect();
        Joints::from_slice(&mid)
    }

    /// Checks a joint vector: length, finiteness and limits (with [`LIMIT_TOLERANCE`]).
    ///
    /// # Errors
    /// [`JointsError`] naming the first offending entry.
    pub fn check_joints(&self, q: &[Real]) -> Result<(), JointsError> {
        check_within(q, self.limits.iter().copied())
    }

    /// Whether `q` lies within the limits (length assumed right).
    pub fn within_limits(&self, q: &[Real]) -> bool {
        q.iter().zip(&self.limits).all(|(&v, &(min, max))| {
            v >= min - LIMIT_TOLERANCE && v <= max + LIMIT_TOLERANCE && v.is_finite()
        })
    }

    /// Clamps `q` into the limits in place.
    pub fn clamp(&self, q: &mut [Real]) {
        for (v, &(min, max)) in q.iter_mut().zip(&self.limits) {
            *v = v.clamp(min, max);
        }
    }

    /// Brings an angle into joint `i`'s limits by adding a multiple of `2 pi`, choosing the
    /// representative closest to `near` when several fit. `None` if none fits.
    pub fn fit_angle(&self, i: usize, angle: Real, near: Real) -> Option<Real> {
        let (min, max) = self.limits[i];
        let tau = 2.0 * PI;
        let k_lo = ((min - LIMIT_TOLERANCE - angle) / tau).ceil();
        let k_hi = ((max + LIMIT_TOLERANCE - angle) / tau).floor();
        if k_lo > k_hi {
            return None;
        }
        let k_near = ((near - angle) / tau).round().clamp(k_lo, k_hi);
        Some((angle + k_near * tau).clamp(min, max))
    }

    /// A bound, valid for every configuration, on the distance from joint `j`'s axis to
    /// any point of collision shape `s`'s core (a capsule's segment, a solid's every
    /// point); zero when joint `j` does not move shape `s`; 1 for a prismatic joint that
    /// moves it (its points move by exactly the joint's change).
    ///
    /// A linear joint motion by `dq` moves a point of shape `s` by at most
    /// `sum_j |dq_j| * reach(j, s)` (its speed is `|sum_j w_j x (p - o_j)|`), so the shape
    /// stays within that Hausdorff distance of where it started. For a DH robot shape `i`
    /// is segment `i`.
    pub fn reach(&self, joint: usize, shape: usize) -> Real {
        self.body.reach(joint, shape)
    }
}

/// Name of the paper's arm preset.
pub const PI_5DOF: &str = "pi-5dof";
/// `(L1, L2, L3, L4)` of the paper's arm, in cm.
pub const PI_5DOF_LENGTHS: (Real, Real, Real, Real) = (10.3, 10.3, 12.7, 11.5);

/// Checks a joint vector against per-joint `(min, max)` limits: its length, finiteness
/// and bounds (with [`LIMIT_TOLERANCE`]). Shared by every chain type. O(dof).
///
/// # Errors
/// [`JointsError`] naming the first offending entry.
pub(crate) fn check_within(
    q: &[Real],
    limits: impl ExactSizeIterator<Item = (Real, Real)>,
) -> Result<(), JointsError> {
    if q.len() != limits.len() {
        return Err(JointsError::WrongLength {
            expected: limits.len(),
            got: q.len(),
        });
    }
    for (index, (&value, (min, max))) in q.iter().zip(limits).enumerate() {
        if !value.is_finite() {
            return Err(JointsError::NotFinite { index });
        }
        if value < min - LIMIT_TOLERANCE || value > max + LIMIT_TOLERANCE {
            return Err(JointsError::OutOfLimits {
                index,
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_is_valid_and_admits_paper_angles() {
        let r = Robot::pi_5dof();
        assert_eq!(r.dof(), 5);
        r.check_joints(&[1.11, 1.23, -0.13, -4.07, 0.0]).unwrap();
        r.check_joints(&[1.57, 1.02, -1.82, -1.82, 0.0]).unwrap();
        r.check_joints(&[1.17, 0.96, -0.03, -4.47, 0.0]).unwrap();
    }

    #[test]
    fn validation_names_the_field() {
        let j = Joint::new(0.0, 1.0, 0.0, -1.0, 1.0);
        let nan = Joint { d: Real::NAN, ..j };
        assert_eq!(
            Robot::new(Convention::Modified, vec![j, nan], &[0.1]),
            Err(RobotError::NotFinite {
                field: "joints[1].d".into()
            })
        );
        let huge = Joint { a: 1e9, ..j };
        assert!(matches!(
            Robot::new(Convention::Modified, vec![huge], &[0.1]),
            Err(RobotError::OutOfRange { field, .. }) if field == "joints[0].a"
        ));
        assert_eq!(
            Robot::new(Convention::Modified, vec![], &[0.1]),
            Err(RobotError::NoJoints)
        );
        assert!(matches!(
            Robot::new(Convention::Modified, vec![j; MAX_DOF + 1], &[0.1]),
            Err(RobotError::TooManyJoints { .. })
        ));
        assert!(matches!(
            Robot::new(Convention::Modified, vec![j; 3], &[0.1, 0.2]),
            Err(RobotError::RadiusCount {
                expected: 3,
                got: 2
            })
        ));
        assert!(matches!(
            Robot::new(Convention::Modified, vec![j; 2], &[0.1, -0.2]),
            Err(RobotError::OutOfRange { field, .. }) if field == "link_radius[1]"
        ));
        let inf = Joint {
            max: Real::INFINITY,
            ..j
        };
        assert!(matches!(
            Robot::new(Convention::Modified, vec![inf], &[0.1]),
            Err(RobotError::NotFinite { field }) if field == "joints[0].max"
        ));
    }

    #[test]
    fn joint_vectors_are_checked() {
        let r = Robot::pi_5dof();
        assert_eq!(
            r.check_joints(&[0.0; 4]),
            Err(JointsError::WrongLength {
                expected: 5,
                got: 4
            })
        );
        assert_eq!(
            r.check_joints(&[0.0, Real::NAN, 0.0, 0.0, 0.0]),
            Err(JointsError::NotFinite { index: 1 })
        );
        assert!(matches!(
            r.check_joints(&[0.0, -0.5, 0.0, 0.0, 0.0]),
            Err(JointsError::OutOfLimits { index: 1, .. })
        ));
    }

    #[test]
    fn fit_angle_wraps_into_limits() {
        let r = Robot::pi_5dof();
        // t4 in [-3pi/2, pi/2]: 2.0 is out, 2.0 - 2pi is in.
        let v = r.fit_angle(3, 2.0, 0.0).unwrap();
        assert!((v - (2.0 - 2.0 * PI)).abs() < 1e-12);
        // t2 in [0, pi]: -1.0 + 2pi = 5.28 is out too.
        assert!(r.fit_angle(1, -1.0, 0.0).is_none());
    }

    #[test]
    fn reach_is_zero_for_unmoved_segments_dh() {
        let r = Robot::pi_5dof();
        // Joint 0 (t1, modified) turns about the base column: it does not move segment 0.
        assert_eq!(r.reach(0, 0), 0.0);
        assert!(r.reach(0, 4) > 0.0);
        // t5 moves no origin.
        for i in 0..5 {
            assert_eq!(r.reach(4, i), 0.0);
        }
    }
}
