//! The independent dense oracle for returned paths.
//!
//! [`Oracle::new`] reads a wire scene (`serde_json::Value`, the body of `POST /v1/scenes`)
//! and [`Oracle::verify`] re-checks a wire path (`{"waypoints": [{"joints", "position"}]}`):
//!
//! - at least two waypoints, each with one finite value per joint, within the joint
//!   limits (tolerance [`LIMIT_TOLERANCE`]);
//! - each reported `position` is this module's forward kinematics of the waypoint
//!   (tolerance [`POSITION_TOLERANCE`] per unit of reach);
//! - every segment is interpolated linearly in joint space so that no joint moves more
//!   than the oracle's step (default [`DEFAULT_STEP`] rad) between samples, and every
//!   sample (waypoints included) is within limits, keeps each link shape (radius plus
//!   the scene's margin) clear of every obstacle (tolerance [`CLEARANCE_TOLERANCE`]) and
//!   free of self-collision (a checked link pair closer than `-CLEARANCE_TOLERANCE`; the
//!   message names the two links, the segment or waypoint and the depth). DH arms check
//!   capsule pairs with a link between them ([`Arm::self_pairs`]), URDF arms the pairs of
//!   [`crate::urdf`].
//!
//! [`Oracle::verify_query`] also checks that the path starts at the query's start and ends
//! at its goal (joints, an end-effector position, or a pose).
//!
//! Nothing here calls `armplan-core`.
//!
//! # Robots ([`Robot`])
//! - DH arms (`"pi-5dof"` or a table): the forward kinematics is written from the DH
//!   conventions the API documents (modified: `Rx(alpha) Dx(a) Rz(theta) Dz(d)`;
//!   standard: `Rz(theta) Dz(d) Dx(a) Rx(alpha)`; link `i` is the capsule between the
//!   origins of frames `i` and `i + 1`, frame 0 the world origin). Self-collision is not
//!   modelled for them (nor is it by the service).
//! - URDF arms (`"panda"`, `"ur5"`, or `{"urdf", "srdf"?, "base_link"?, "tip_link"?}`):
//!   [`crate::urdf`] reads the documents itself, selects the chain as the service
//!   does, and places every robot link's spheres, boxes and cylinders (metres; the base
//!   frame is the world frame; the end effector is the tip link's origin). Every shape of
//!   every robot link, static ones included, is checked against every obstacle, inflated
//!   by the margin; the link pairs of [`crate::urdf::UrdfArm::pairs`] (neither rigidly
//!   attached, nor parent and child, nor disabled by the SRDF or
//!   [`Oracle::with_disabled_pairs`]) are checked against each other without the margin.
//!
//! # Distances
//! Plain point distances to each solid; a DH link's is minimised along the link by
//! golden-section search (the distance from a point moving along a segment to a convex
//! set is convex in the segment parameter). A URDF sphere is its centre's point
//! distance minus its radius (exact while the centre is outside the solid); a box or
//! cylinder shape goes through GJK ([`crate::urdf::shape_distance`] says what is exact).
//! Obstacle types: box, sphere, cylinder, capsule, halfspace, convex (its hull found by
//! brute force over point triples), mesh (a surface: each triangle on its own).
//!
//! # Complexity
//! [`Oracle::verify`] costs `O(S * L * T * 100)` point distances for `S` samples, `L`
//! DH links and `T` solids (a mesh counts one solid per triangle); for a URDF robot,
//! `O(S * (G * T + P))` shape distances for `G` collision shapes and `P` checked shape
//! pairs. [`Oracle::new`] costs `O(n^4)` for a convex obstacle of `n` points (the service
//! bounds `n`).

use serde_json::Value;

use crate::urdf::{UrdfArm, shape_distance};

/// Default joint step of the dense interpolation (radians, per joint).
pub const DEFAULT_STEP: f64 = 0.005;
/// A sample collides when its clearance is below `-CLEARANCE_TOLERANCE`.
pub const CLEARANCE_TOLERANCE: f64 = 1e-9;
/// Joint values may exceed their limits by this much (radians).
pub const LIMIT_TOLERANCE: f64 = 1e-9;
/// Reported positions may differ from the oracle's FK by this much per unit of reach.
pub const POSITION_TOLERANCE: f64 = 1e-9;

/// A point or vector.
pub type V3 = [f64; 3];
/// A 3x3 matrix as rows.
pub type M3 = [[f64; 3]; 3];

pub(crate) const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub(crate) fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}
pub(crate) fn apply(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
pub(crate) fn transpose(m: &M3) -> M3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}
pub(crate) fn rot_x(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}
pub(crate) fn rot_z(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// The rotation (world from local) of a unit quaternion `[w, x, y, z]` (normalised first).
pub fn quaternion_matrix(q: [f64; 4]) -> M3 {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

// ---- the arm ---------------------------------------------------------------------------

/// How a DH table is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// Craig: `T_i = Rx(alpha) Dx(a) Rz(theta) Dz(d)`.
    Modified,
    /// Classic: `T_i = Rz(theta) Dz(d) Dx(a) Rx(alpha)`.
    Standard,
}

/// One revolute joint: DH row, `theta = q + theta_offset`, limits `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    pub alpha: f64,
    pub a: f64,
    pub d: f64,
    pub theta_offset: f64,
    pub min: f64,
    pub max: f64,
}

/// A serial arm of capsule links, read from the wire robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    pub convention: Convention,
    pub joints: Vec<Joint>,
    /// One radius per link.
    pub radii: Vec<f64>,
    /// Whether link pairs are checked against each other (the wire's `self_collision`,
    /// default true).
    pub self_collision: bool,
}

/// The paper's arm (`pi-5dof`): modified DH `(alpha, a, d, min, max)` per joint, cm, link
/// radius 1. Written here from the paper's table (Pi et al.), not read from the core.
pub const PI_5DOF: [(f64, f64, f64, f64, f64); 5] = {
    const PI: f64 = std::f64::consts::PI;
    [
        (0.0, 0.0, 10.3, -PI, PI),
        (PI / 2.0, 0.0, 0.0, 0.0, PI),
        (0.0, 10.3, 0.0, -PI, PI),
        (0.0, 12.7, 0.0, -1.5 * PI, PI / 2.0),
        (-PI / 2.0, 0.0, 11.5, -PI, PI),
    ]
};

impl Arm {
    /// The `pi-5dof` preset.
    pub fn pi_5dof() -> Self {
        Self {
            convention: Convention::Modified,
            joints: PI_5DOF
                .iter()
                .map(|&(alpha, a, d, min, max)| Joint {
                    alpha,
                    a,
                    d,
                    theta_offset: 0.0,
                    min,
                    max,
                })
                .collect(),
            radii: vec![1.0; 5],
            self_collision: true,
        }
    }

    /// The wire robot: a preset name or a DH table object.
    ///
    /// # Errors
    /// A message for an unknown preset or a malformed table.
    pub fn from_wire(robot: &Value) -> Result<Self, String> {
        if let Some(name) = robot.as_str() {
            return match name {
                "pi-5dof" => Ok(Self::pi_5dof()),
                other => Err(format!("the oracle does not know the preset {other:?}")),
            };
        }
        let convention = match robot["convention"].as_str() {
            Some("modified") => Convention::Modified,
            Some("standard") => Convention::Standard,
            other => return Err(format!("unknown convention {other:?}")),
        };
        let num = |v: &Value, what: &str| v.as_f64().ok_or_else(|| format!("{what}: {v}"));
        let joints = robot["joints"]
            .as_array()
            .ok_or("no joints")?
            .iter()
            .map(|j| {
                Ok(Joint {
                    alpha: num(&j["alpha"], "alpha")?,
                    a: num(&j["a"], "a")?,
                    d: num(&j["d"], "d")?,
                    theta_offset: j["theta_offset"].as_f64().unwrap_or(0.0),
                    min: num(&j["min"], "min")?,
                    max: num(&j["max"], "max")?,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let radii = match &robot["link_radius"] {
            Value::Array(r) => r
                .iter()
                .map(|x| num(x, "link_radius"))
                .collect::<Result<Vec<_>, String>>()?,
            r => vec![num(r, "link_radius")?; joints.len()],
        };
        if radii.len() != joints.len() {
            return Err("one link radius per joint".into());
        }
        Ok(Self {
            convention,
            joints,
            radii,
            self_collision: robot["self_collision"].as_bool().unwrap_or(true),
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The link pairs checked for self-collision: links `i < k` with a link between them
    /// (`k >= i + 2`), except those that touch in every configuration because the links
    /// between them are shorter in all than `r_i + r_k` (lengths measured as the distances
    /// between consecutive frame origins at the zero configuration, which DH keeps fixed).
    pub fn self_pairs(&self) -> Vec<(usize, usize)> {
        if !self.self_collision {
            return Vec::new();
        }
        let o = self.origins(&vec![0.0; self.dof()]);
        let len: Vec<f64> = o.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
        let mut out = Vec::new();
        for i in 0..self.dof() {
            for k in i + 2..self.dof() {
                let between: f64 = len[i + 1..k].iter().sum();
                if between > self.radii[i] + self.radii[k] + 1e-12 {
                    out.push((i, k));
                }
            }
        }
        out
    }

    /// The smallest surface distance between the links of a checked pair at `q`, with
    /// the pair; `None` without pairs.
    pub fn self_distance(&self, q: &[f64]) -> Option<(f64, usize, usize)> {
        let p = self.origins(q);
        self.self_pairs()
            .into_iter()
            .map(|(i, k)| {
                let capsule = Solid::Capsule(p[i], p[i + 1], self.radii[i]);
                (
                    segment_distance(&capsule, p[k], p[k + 1]) - self.radii[k],
                    i,
                    k,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// The origins of frames `0..=dof` (frame 0 the world origin) for `q`.
    pub fn origins(&self, q: &[f64]) -> Vec<V3> {
        self.frames(q).into_iter().map(|(_, p)| p).collect()
    }

    /// The rotation of the last frame for `q`.
    pub fn tip_rotation(&self, q: &[f64]) -> M3 {
        self.frames(q).last().expect("frame 0 is always there").0
    }

    /// The frames `0..=dof` (rotation, origin) for `q`.
    fn frames(&self, q: &[f64]) -> Vec<(M3, V3)> {
        let mut rot = I3;
        let mut pos: V3 = [0.0; 3];
        let mut out = vec![(rot, pos)];
        for (j, &qi) in self.joints.iter().zip(q) {
            let theta = qi + j.theta_offset;
            match self.convention {
                Convention::Modified => {
                    rot = mul(&rot, &rot_x(j.alpha));
                    pos = add(pos, apply(&rot, [j.a, 0.0, 0.0]));
                    rot = mul(&rot, &rot_z(theta));
                    pos = add(pos, apply(&rot, [0.0, 0.0, j.d]));
                }
                Convention::Standard => {
                    rot = mul(&rot, &rot_z(theta));
                    pos = add(pos, apply(&rot, [0.0, 0.0, j.d]));
                    pos = add(pos, apply(&rot, [j.a, 0.0, 0.0]));
                    rot = mul(&rot, &rot_x(j.alpha));
                }
            }
            out.push((rot, pos));
        }
        out
    }

    /// The end-effector point (origin of the last frame).
    pub fn end_effector(&self, q: &[f64]) -> V3 {
        *self.origins(q).last().expect("frame 0 is always there")
    }

    /// Whether `q` has one finite value per joint within its limits (`tol` radians).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.joints)
                .all(|(v, j)| v.is_finite() && *v >= j.min - tol && *v <= j.max + tol)
    }

    /// An upper bound of the arm's reach (sum of `|a| + |d|`), at least 1.
    pub fn reach(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| j.a.abs() + j.d.abs())
            .sum::<f64>()
            .max(1.0)
    }
}

/// The oracle's robot: a DH arm of capsule links, or a URDF arm of collision shapes.
#[derive(Clone, Debug, PartialEq)]
pub enum Robot {
    Dh(Arm),
    Urdf(Box<UrdfArm>),
}

impl Robot {
    /// The wire robot: `"pi-5dof"` or a DH table ([`Arm::from_wire`]); `"panda"`, `"ur5"`
    /// or an object with `"urdf"` ([`UrdfArm::from_wire`]).
    ///
    /// # Errors
    /// What the reader finds.
    pub fn from_wire(robot: &Value) -> Result<Self, String> {
        let urdf = match robot {
            Value::String(s) => s == "panda" || s == "ur5",
            Value::Object(o) => o.contains_key("urdf"),
            _ => false,
        };
        if urdf {
            Ok(Robot::Urdf(Box::new(UrdfArm::from_wire(robot)?)))
        } else {
            Arm::from_wire(robot).map(Robot::Dh)
        }
    }

    /// The DH arm, if it is one.
    pub fn as_dh(&self) -> Option<&Arm> {
        match self {
            Robot::Dh(a) => Some(a),
            Robot::Urdf(_) => None,
        }
    }

    /// The URDF arm, if it is one.
    pub fn as_urdf(&self) -> Option<&UrdfArm> {
        match self {
            Robot::Dh(_) => None,
            Robot::Urdf(u) => Some(u),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Robot::Dh(a) => a.dof(),
            Robot::Urdf(u) => u.dof(),
        }
    }

    /// Joint names: the URDF chain's, or `joint1..jointN` for a DH arm.
    pub fn joint_names(&self) -> Vec<String> {
        match self {
            Robot::Dh(a) => (1..=a.dof()).map(|i| format!("joint{i}")).collect(),
            Robot::Urdf(u) => u.joint_names(),
        }
    }

    /// Joint limits `(min, max)`, in joint order.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Robot::Dh(a) => a.joints.iter().map(|j| (j.min, j.max)).collect(),
            Robot::Urdf(u) => u.limits(),
        }
    }

    /// Whether `q` has one finite value per joint within its limits (`tol`).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        match self {
            Robot::Dh(a) => a.within_limits(q, tol),
            Robot::Urdf(u) => u.within_limits(q, tol),
        }
    }

    /// The end-effector point: the last DH frame's origin, or the URDF tip link's.
    pub fn end_effector(&self, q: &[f64]) -> V3 {
        match self {
            Robot::Dh(a) => a.end_effector(q),
            Robot::Urdf(u) => u.end_effector(q),
        }
    }

    /// The end effector's rotation: the last DH frame's, or the URDF tip link's.
    pub fn tip_rotation(&self, q: &[f64]) -> M3 {
        match self {
            Robot::Dh(a) => a.tip_rotation(q),
            Robot::Urdf(u) => u.link_poses(q)[u.tip].rot,
        }
    }

    /// An upper bound of the reach, at least 1.
    pub fn reach(&self) -> f64 {
        match self {
            Robot::Dh(a) => a.reach(),
            Robot::Urdf(u) => u.reach(),
        }
    }
}

// ---- obstacles ---------------------------------------------------------------------------

/// One convex solid (a mesh is one [`Solid::Triangle`] per triangle).
#[derive(Clone, Debug)]
pub enum Solid {
    /// Centre, half extents, rotation (world from box).
    Box(V3, V3, M3),
    Sphere(V3, f64),
    /// Centre, radius, half height, rotation (world from cylinder; axis local z).
    Cylinder(V3, f64, f64, M3),
    /// Core segment and radius.
    Capsule(V3, V3, f64),
    /// `{x : n.x <= offset}`, `n` unit.
    Plane(V3, f64),
    Triangle(V3, V3, V3),
    /// A convex hull: its boundary triangles and its face planes `(n, offset)`.
    Hull(Vec<[V3; 3]>, Vec<(V3, f64)>),
}

fn point_segment(p: V3, a: V3, b: V3) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(p, add(a, scale(ab, t))))
}

/// Distance from `p` to triangle `abc` (Ericson, "Real-Time Collision Detection" 5.1.5).
fn point_triangle(p: V3, a: V3, b: V3, c: V3) -> f64 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let n = cross(ab, ac);
    if dot(n, n) <= 1e-300 {
        // Degenerate: the closest of its edges.
        return point_segment(p, a, b)
            .min(point_segment(p, b, c))
            .min(point_segment(p, a, c));
    }
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return norm(ap);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return norm(bp);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return norm(sub(p, add(a, scale(ab, d1 / (d1 - d3)))));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return norm(cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return norm(sub(p, add(a, scale(ac, d2 / (d2 - d6)))));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return norm(sub(p, add(b, scale(sub(c, b), w))));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    norm(sub(p, add(a, add(scale(ab, v), scale(ac, w)))))
}

/// The boundary triangles and face planes of the convex hull of `points`: every triple
/// whose plane has all points on one side (`O(n^4)`).
fn hull(points: &[V3]) -> (Vec<[V3; 3]>, Vec<(V3, f64)>) {
    let size = points
        .iter()
        .flat_map(|p| p.iter().map(|x| x.abs()))
        .fold(1.0, f64::max);
    let eps = 1e-9 * size;
    let (mut tris, mut planes) = (Vec::new(), Vec::new());
    let n = points.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (a, b, c) = (points[i], points[j], points[k]);
                let nrm = cross(sub(b, a), sub(c, a));
                let len = norm(nrm);
                if len <= 1e-12 * size * size {
                    continue;
                }
                let nrm = scale(nrm, 1.0 / len);
                let off = dot(nrm, a);
                let (mut above, mut below) = (false, false);
                for p in points {
                    let s = dot(nrm, *p) - off;
                    above |= s > eps;
                    below |= s < -eps;
                }
                match (above, below) {
                    (false, _) => {
                        tris.push([a, b, c]);
                        planes.push((nrm, off));
                    }
                    (true, false) => {
                        tris.push([a, b, c]);
                        planes.push((scale(nrm, -1.0), -off));
                    }
                    _ => {}
                }
            }
        }
    }
    (tris, planes)
}

/// Distance from the point `p` to the solid (0 inside).
pub fn point_distance(s: &Solid, p: V3) -> f64 {
    match s {
        Solid::Box(c, h, r) => {
            let local = apply(&transpose(r), sub(p, *c));
            norm([
                (local[0].abs() - h[0]).max(0.0),
                (local[1].abs() - h[1]).max(0.0),
                (local[2].abs() - h[2]).max(0.0),
            ])
        }
        Solid::Sphere(c, r) => (norm(sub(p, *c)) - r).max(0.0),
        Solid::Cylinder(c, r, hh, m) => {
            let local = apply(&transpose(m), sub(p, *c));
            let radial = (local[0] * local[0] + local[1] * local[1]).sqrt();
            let dr = (radial - r).max(0.0);
            let dz = (local[2].abs() - hh).max(0.0);
            (dr * dr + dz * dz).sqrt()
        }
        Solid::Capsule(a, b, r) => (point_segment(p, *a, *b) - r).max(0.0),
        Solid::Plane(n, o) => (dot(*n, p) - o).max(0.0),
        Solid::Triangle(a, b, c) => point_triangle(p, *a, *b, *c),
        Solid::Hull(tris, planes) => {
            if planes.iter().all(|(n, o)| dot(*n, p) <= *o) {
                0.0
            } else {
                tris.iter()
                    .map(|t| point_triangle(p, t[0], t[1], t[2]))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }
}

/// Distance from the segment `a b` to the solid: golden-section search of the convex
/// function `t -> point_distance(a + t (b - a))` on `[0, 1]` (48 steps: `t` to 1e-10, then
/// the ends).
pub fn segment_distance(s: &Solid, a: V3, b: V3) -> f64 {
    let at = |t: f64| point_distance(s, add(a, scale(sub(b, a), t)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (at(x1), at(x2));
    for _ in 0..48 {
        if f1 == 0.0 || f2 == 0.0 {
            return 0.0;
        }
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = at(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = at(x2);
        }
    }
    f1.min(f2).min(at(0.0)).min(at(1.0))
}

fn v3(v: &Value, what: &str) -> Result<V3, String> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("{what}: not an array"))?;
    if a.len() != 3 {
        return Err(format!("{what}: not three numbers"));
    }
    let x = |i: usize| a[i].as_f64().ok_or_else(|| format!("{what}: not numbers"));
    Ok([x(0)?, x(1)?, x(2)?])
}

fn rotation(o: &Value) -> Result<M3, String> {
    match o.get("rotation") {
        None | Some(Value::Null) => Ok(I3),
        Some(q) => {
            let q: Vec<f64> = q
                .as_array()
                .ok_or("rotation: not an array")?
                .iter()
                .map(|x| x.as_f64().ok_or("rotation: not numbers"))
                .collect::<Result<_, _>>()?;
            if q.len() != 4 {
                return Err("rotation: not four numbers".into());
            }
            Ok(quaternion_matrix([q[0], q[1], q[2], q[3]]))
        }
    }
}

/// The solids of one wire obstacle.
///
/// # Errors
/// A message for an unknown type or a malformed obstacle.
pub fn solids(o: &Value) -> Result<Vec<Solid>, String> {
    let num = |k: &str| o[k].as_f64().ok_or_else(|| format!("{k}: not a number"));
    Ok(match o["type"].as_str() {
        Some("box") => vec![Solid::Box(
            v3(&o["center"], "center")?,
            scale(v3(&o["size"], "size")?, 0.5),
            rotation(o)?,
        )],
        Some("sphere") => vec![Solid::Sphere(v3(&o["center"], "center")?, num("radius")?)],
        Some("cylinder") => vec![Solid::Cylinder(
            v3(&o["center"], "center")?,
            num("radius")?,
            num("height")? / 2.0,
            rotation(o)?,
        )],
        Some("capsule") => vec![Solid::Capsule(
            v3(&o["a"], "a")?,
            v3(&o["b"], "b")?,
            num("radius")?,
        )],
        Some("halfspace") => {
            let n = v3(&o["normal"], "normal")?;
            vec![Solid::Plane(scale(n, 1.0 / norm(n)), num("offset")?)]
        }
        Some("convex") => {
            let points = o["points"]
                .as_array()
                .ok_or("points")?
                .iter()
                .map(|p| v3(p, "points"))
                .collect::<Result<Vec<_>, _>>()?;
            let (tris, planes) = hull(&points);
            vec![Solid::Hull(tris, planes)]
        }
        Some("mesh") => {
            let vertices = o["vertices"]
                .as_array()
                .ok_or("vertices")?
                .iter()
                .map(|p| v3(p, "vertices"))
                .collect::<Result<Vec<_>, _>>()?;
            let vertex = |v: &Value| {
                v.as_u64()
                    .and_then(|i| vertices.get(i as usize).copied())
                    .ok_or_else(|| format!("triangle index {v}"))
            };
            o["triangles"]
                .as_array()
                .ok_or("triangles")?
                .iter()
                .map(|t| {
                    let t = t.as_array().ok_or("triangle")?;
                    if t.len() != 3 {
                        return Err("a triangle has three indices".to_owned());
                    }
                    Ok(Solid::Triangle(
                        vertex(&t[0])?,
                        vertex(&t[1])?,
                        vertex(&t[2])?,
                    ))
                })
                .collect::<Result<Vec<_>, _>>()?
        }
        other => return Err(format!("the oracle does not model obstacle type {other:?}")),
    })
}

// ---- the oracle --------------------------------------------------------------------------

/// What a verified path came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verified {
    /// Configurations checked (waypoints and interpolated samples).
    pub samples: u64,
    /// The smallest clearance seen (link surface to obstacle, margin subtracted).
    pub min_clearance: f64,
    /// The smallest self-collision distance seen (URDF robots; `INFINITY` for DH arms
    /// and robots without checked pairs).
    pub min_self_clearance: f64,
}

/// A self-collision found by [`Oracle::self_collision`].
#[derive(Clone, Debug, PartialEq)]
pub struct SelfCollision {
    pub link_a: String,
    pub link_b: String,
    /// Signed distance (negative: `-distance` is the depth).
    pub distance: f64,
}

/// The independent dense path checker of one scene.
#[derive(Clone, Debug)]
pub struct Oracle {
    /// The robot (named `arm` since DH arms were the only kind).
    pub arm: Robot,
    pub solids: Vec<Solid>,
    pub margin: f64,
    /// Joint step of the dense interpolation (radians).
    pub step: f64,
}

impl Oracle {
    /// The oracle of a wire scene, with the [`DEFAULT_STEP`].
    ///
    /// # Errors
    /// A message for a robot or obstacle this oracle cannot read.
    pub fn new(scene: &Value) -> Result<Self, String> {
        let arm = Robot::from_wire(&scene["robot"])?;
        let mut all = Vec::new();
        for (i, o) in scene["obstacles"]
            .as_array()
            .map(Vec::as_slice)
            .unwrap_or(&[])
            .iter()
            .enumerate()
        {
            all.extend(solids(o).map_err(|e| format!("obstacles[{i}]: {e}"))?);
        }
        Ok(Self {
            arm,
            solids: all,
            margin: scene["roadmap"]["margin"].as_f64().unwrap_or(0.0),
            step: DEFAULT_STEP,
        })
    }

    /// The same oracle with another interpolation step (radians, `> 0`).
    pub fn with_step(mut self, step: f64) -> Self {
        assert!(step > 0.0, "a positive step");
        self.step = step;
        self
    }

    /// The same oracle with more self-collision pairs left unchecked (either order): the
    /// pairs the service reports it disabled. `O(pairs * links)`.
    ///
    /// # Errors
    /// A name that is not a link of the URDF robot, or any pair for a DH arm.
    pub fn with_disabled_pairs(mut self, pairs: Vec<(String, String)>) -> Result<Self, String> {
        match &mut self.arm {
            Robot::Urdf(u) => u.disable_pairs(&pairs)?,
            Robot::Dh(_) if pairs.is_empty() => {}
            Robot::Dh(_) => return Err("a DH arm has no self-collision pairs".into()),
        }
        Ok(self)
    }

    /// The smallest distance of any link shape (a DH link's capsule or a URDF collision
    /// shape, inflated by the margin) to any obstacle: negative means a collision;
    /// `INFINITY` without obstacles. Self-collision is not part of it (see
    /// [`Oracle::self_collision`]).
    pub fn clearance(&self, q: &[f64]) -> f64 {
        match &self.arm {
            Robot::Dh(arm) => {
                let p = arm.origins(q);
                let mut best = f64::INFINITY;
                for (i, r) in arm.radii.iter().enumerate() {
                    let reach = r + self.margin;
                    for s in &self.solids {
                        best = best.min(segment_distance(s, p[i], p[i + 1]) - reach);
                    }
                }
                best
            }
            Robot::Urdf(u) => self.world_clearance(&u.shapes(q)),
        }
    }

    fn world_clearance(&self, shapes: &[Vec<Solid>]) -> f64 {
        let mut best = f64::INFINITY;
        for link in shapes {
            for a in link {
                for s in &self.solids {
                    best = best.min(shape_distance(a, s) - self.margin);
                }
            }
        }
        best
    }

    /// The smallest distance between two links of a checked pair (no margin); `INFINITY`
    /// without pairs.
    pub fn self_clearance(&self, q: &[f64]) -> f64 {
        match &self.arm {
            Robot::Dh(a) => a.self_distance(q).map_or(f64::INFINITY, |d| d.0),
            Robot::Urdf(u) => u.self_distance(&u.shapes(q)).map_or(f64::INFINITY, |d| d.0),
        }
    }

    /// The deepest self-collision of `q` (distance below `-CLEARANCE_TOLERANCE`), if any.
    pub fn self_collision(&self, q: &[f64]) -> Option<SelfCollision> {
        match &self.arm {
            Robot::Dh(a) => {
                let (d, i, k) = a.self_distance(q)?;
                (d < -CLEARANCE_TOLERANCE).then(|| SelfCollision {
                    link_a: format!("link{i}"),
                    link_b: format!("link{k}"),
                    distance: d,
                })
            }
            Robot::Urdf(u) => self_hit(u, &u.shapes(q)),
        }
    }

    /// Whether `q` is within limits, clear of every obstacle and of itself.
    pub fn config_valid(&self, q: &[f64]) -> bool {
        if !self.arm.within_limits(q, LIMIT_TOLERANCE) {
            return false;
        }
        match &self.arm {
            Robot::Dh(_) => {
                self.clearance(q) >= -CLEARANCE_TOLERANCE && self.self_collision(q).is_none()
            }
            Robot::Urdf(u) => {
                let shapes = u.shapes(q);
                self.world_clearance(&shapes) >= -CLEARANCE_TOLERANCE
                    && self_hit(u, &shapes).is_none()
            }
        }
    }

    /// World clearance and self distance (with its pair) of one sample.
    fn distances(&self, q: &[f64]) -> (f64, Option<(f64, String, String)>) {
        match &self.arm {
            Robot::Dh(a) => {
                let own = a
                    .self_distance(q)
                    .map(|(d, i, k)| (d, format!("link{i}"), format!("link{k}")));
                (self.clearance(q), own)
            }
            Robot::Urdf(u) => {
                let shapes = u.shapes(q);
                let own = u
                    .self_distance(&shapes)
                    .map(|(d, i, j)| (d, u.links[i].name.clone(), u.links[j].name.clone()));
                (self.world_clearance(&shapes), own)
            }
        }
    }

    /// Re-verifies a wire path (see the module doc).
    ///
    /// # Errors
    /// What is wrong, naming the waypoint or segment.
    pub fn verify(&self, path: &Value) -> Result<Verified, String> {
        let qs = self.waypoints(path)?;
        self.verify_joints(&qs)
    }

    /// Whether configuration `q` puts the end effector at the wire pose `pose` within the
    /// wire `tolerance` (defaults 0.001 and 0.01 rad), with `slack` added to the position
    /// tolerance for rounding.
    ///
    /// # Errors
    /// How far the pose is off.
    pub fn verify_pose(
        &self,
        q: &[f64],
        pose: &Value,
        tolerance: &Value,
        slack: f64,
    ) -> Result<(), String> {
        let p = v3(&pose["position"], "pose.position")?;
        let o: Vec<f64> = pose["orientation"]
            .as_array()
            .ok_or("pose.orientation: not an array")?
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        let o: [f64; 4] = o
            .try_into()
            .map_err(|_| "pose.orientation: not four numbers")?;
        let tol_p = tolerance["position"].as_f64().unwrap_or(0.001);
        let tol_a = tolerance["angle"].as_f64().unwrap_or(0.01);
        let e = self.arm.end_effector(q);
        let dp = norm(sub(e, p));
        if dp > tol_p + slack {
            return Err(format!(
                "the pose's origin is {dp} from the target (> {tol_p})"
            ));
        }
        // The angle of R_target^T R: acos((trace - 1) / 2).
        let r = mul(&transpose(&quaternion_matrix(o)), &self.arm.tip_rotation(q));
        let c = ((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0).clamp(-1.0, 1.0);
        let angle = c.acos();
        if angle > tol_a + 1e-7 {
            return Err(format!(
                "the pose's orientation is {angle} rad from the target (> {tol_a})"
            ));
        }
        Ok(())
    }

    /// As [`Oracle::verify`], and the path starts at `start` (`{"joints"}`) and ends at
    /// `goal` (`{"joints"}`, `{"position"}` within `position_tolerance`, or `{"pose"}`
    /// within its tolerance, [`Oracle::verify_pose`]).
    ///
    /// # Errors
    /// What is wrong.
    pub fn verify_query(
        &self,
        path: &Value,
        start: &Value,
        goal: &Value,
        position_tolerance: f64,
    ) -> Result<Verified, String> {
        let qs = self.waypoints(path)?;
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9)
        };
        let first = &qs[0];
        let last = qs.last().expect("two waypoints");
        let start_q = joints_of(&start["joints"]).ok_or("the start has no joints")?;
        if !close(first, &start_q) {
            return Err(format!("the path starts at {first:?}, not {start_q:?}"));
        }
        if let Some(goal_q) = joints_of(&goal["joints"]) {
            if !close(last, &goal_q) {
                return Err(format!("the path ends at {last:?}, not {goal_q:?}"));
            }
        } else if let Some(pose) = goal.get("pose") {
            self.verify_pose(last, pose, &goal["tolerance"], position_tolerance)?;
        } else {
            let p = v3(&goal["position"], "goal.position")?;
            let e = self.arm.end_effector(last);
            if norm(sub(e, p)) > position_tolerance {
                return Err(format!("the path ends at {e:?}, not the goal {p:?}"));
            }
        }
        self.verify_joints(&qs)
    }

    /// The joint vectors of a wire path, with their reported positions checked.
    fn waypoints(&self, path: &Value) -> Result<Vec<Vec<f64>>, String> {
        let waypoints = path["waypoints"].as_array().ok_or("no waypoints")?;
        if waypoints.len() < 2 {
            return Err(format!("{} waypoints, fewer than two", waypoints.len()));
        }
        let tol = POSITION_TOLERANCE * self.arm.reach();
        waypoints
            .iter()
            .enumerate()
            .map(|(i, w)| {
                let q = joints_of(&w["joints"]).ok_or_else(|| format!("waypoint {i}: joints"))?;
                if !self.arm.within_limits(&q, LIMIT_TOLERANCE) {
                    return Err(format!("waypoint {i} out of limits: {q:?}"));
                }
                let p = v3(&w["position"], "position").map_err(|e| format!("waypoint {i}: {e}"))?;
                let e = self.arm.end_effector(&q);
                if norm(sub(e, p)) > tol {
                    return Err(format!(
                        "waypoint {i}: reported position {p:?} is not the FK {e:?} of {q:?}"
                    ));
                }
                Ok(q)
            })
            .collect()
    }

    /// Dense check of the motion through `qs` (joint vectors).
    ///
    /// # Errors
    /// The first sample out of limits or in collision.
    pub fn verify_joints(&self, qs: &[Vec<f64>]) -> Result<Verified, String> {
        if qs.len() < 2 {
            return Err("fewer than two waypoints".into());
        }
        let mut out = Verified {
            samples: 0,
            min_clearance: f64::INFINITY,
            min_self_clearance: f64::INFINITY,
        };
        for (i, pair) in qs.windows(2).enumerate() {
            let (a, b) = (&pair[0], &pair[1]);
            if a.len() != self.arm.dof() || b.len() != self.arm.dof() {
                return Err(format!("segment {i}: not {} joints", self.arm.dof()));
            }
            let step = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let n = (step / self.step).ceil().max(1.0) as usize;
            // The segment's start was the previous segment's end.
            let from = usize::from(i > 0);
            for k in from..=n {
                let s = k as f64 / n as f64;
                let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
                out.samples += 1;
                if !self.arm.within_limits(&q, LIMIT_TOLERANCE) {
                    return Err(format!("segment {i}: {q:?} out of limits"));
                }
                let at = if k == 0 {
                    format!(" (waypoint {i})")
                } else if k == n {
                    format!(" (waypoint {})", i + 1)
                } else {
                    String::new()
                };
                let (c, own) = self.distances(&q);
                out.min_clearance = out.min_clearance.min(c);
                if c < -CLEARANCE_TOLERANCE {
                    return Err(format!(
                        "segment {i}{at}: collision (clearance {c:.3e}) at {q:?} between {a:?} and {b:?}"
                    ));
                }
                if let Some((d, la, lb)) = own {
                    out.min_self_clearance = out.min_self_clearance.min(d);
                    if d < -CLEARANCE_TOLERANCE {
                        return Err(format!(
                            "segment {i}{at}: self-collision of {la} and {lb} (depth {:.3e}) at {q:?} between {a:?} and {b:?}",
                            -d
                        ));
                    }
                }
            }
        }
        Ok(out)
    }
}

fn self_hit(u: &UrdfArm, shapes: &[Vec<Solid>]) -> Option<SelfCollision> {
    let (d, i, j) = u.self_distance(shapes)?;
    (d < -CLEARANCE_TOLERANCE).then(|| SelfCollision {
        link_a: u.links[i].name.clone(),
        link_b: u.links[j].name.clone(),
        distance: d,
    })
}

/// A joint vector from a JSON array of numbers.
pub fn joints_of(v: &Value) -> Option<Vec<f64>> {
    v.as_array()?.iter().map(Value::as_f64).collect()
}

/// Panics with the oracle's finding unless `path` is a valid path of `scene`: what the
/// tests call after every returned path.
pub fn assert_path(scene: &Value, path: &Value) -> Verified {
    let oracle =
        Oracle::new(scene).unwrap_or_else(|e| panic!("the oracle cannot read {scene}: {e}"));
    oracle
        .verify(path)
        .unwrap_or_else(|e| panic!("the oracle rejects the path: {e}\npath: {path}"))
}
