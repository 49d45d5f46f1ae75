//! The blended path: straight pieces joined by circular arcs, arc-length parameterised.
//!
//! The public types ([`PathSegment`], [`Line`], [`Arc`]) describe the geometry a
//! [`super::Trajectory`] follows, so a caller (a collision checker) can certify it. The
//! crate-internal [`Path`] evaluates positions, tangents and curvatures by arc length for
//! the phase-plane integration.

// Negated comparisons (`!(x > 0.0)`) are deliberate here: they also catch NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::math::{MAX_DOF, Real};

/// A straight piece of the blended path, from `start` to `end` (joint space).
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// The joint vector where the piece begins.
    pub start: Vec<Real>,
    /// The joint vector where the piece ends.
    pub end: Vec<Real>,
}

impl Line {
    /// The piece's length (L2 norm of `end - start`, radians).
    pub fn length(&self) -> Real {
        dist(&self.start, &self.end)
    }
}

/// A circular arc of the blended path: the points
/// `centre + radius * (x * cos(theta) + y * sin(theta))` for `theta` in `[0, angle]`.
///
/// `x` and `y` are orthonormal: `x` points from the centre to the arc's first point and
/// `y` is the direction of travel there (the incoming straight piece's direction). The
/// arc is tangent to both adjacent straight pieces, so the path is C1 (continuous
/// direction); its curvature jumps from 0 to `1 / radius` at the joins.
#[derive(Clone, Debug, PartialEq)]
pub struct Arc {
    /// The circle's centre (joint space).
    pub centre: Vec<Real>,
    /// Unit vector from the centre to the arc's first point.
    pub x: Vec<Real>,
    /// Unit vector orthogonal to `x`: the direction of travel at the first point.
    pub y: Vec<Real>,
    /// The radius (radians of joint space), > 0.
    pub radius: Real,
    /// The angle swept (radians), in `(0, pi)`: the turn between the adjacent straight pieces.
    pub angle: Real,
}

impl Arc {
    /// Arc length (`radius * angle`).
    pub fn length(&self) -> Real {
        self.radius * self.angle
    }

    /// The point at angle `theta` (clamped to `[0, angle]`).
    pub fn point(&self, theta: Real) -> Vec<Real> {
        let th = theta.clamp(0.0, self.angle);
        let (sn, cs) = th.sin_cos();
        (0..self.centre.len())
            .map(|j| self.centre[j] + self.radius * (self.x[j] * cs + self.y[j] * sn))
            .collect()
    }

    /// The largest distance between this arc and the chord polyline of `pieces` equal
    /// pieces (through the `pieces + 1` points [`Arc::chord_points`] gives):
    /// `radius * (1 - cos(angle / (2 * pieces)))`, the sagitta of one piece. Exact: every
    /// point of the arc is within this distance (L2, joint space) of the polyline and
    /// every point of the polyline within it of the arc, and the bound is attained at the
    /// middle of each piece. `pieces = 0` is taken as 1. O(1).
    ///
    /// ```
    /// use armplan_core::trajectory::Arc;
    /// let arc = Arc { centre: vec![0.0, 0.0], x: vec![1.0, 0.0], y: vec![0.0, 1.0],
    ///                 radius: 2.0, angle: std::f64::consts::FRAC_PI_2 };
    /// // One chord across a quarter circle of radius 2: sagitta 2 (1 - cos(pi/4)).
    /// assert!((arc.chord_deviation(1) - 2.0 * (1.0 - (0.25f64 * std::f64::consts::PI).cos())).abs() < 1e-12);
    /// assert!(arc.chord_deviation(8) < arc.chord_deviation(4));
    /// ```
    pub fn chord_deviation(&self, pieces: usize) -> Real {
        let n = pieces.max(1) as Real;
        // 1 - cos(a) = 2 sin^2(a / 2), without cancellation for small angles.
        let h = (self.angle / (4.0 * n)).sin();
        2.0 * self.radius * h * h
    }

    /// The `pieces + 1` points of the chord polyline [`Arc::chord_deviation`] bounds: the
    /// arc's points at angles `k * angle / pieces`, `k = 0..=pieces` (`pieces = 0` is taken
    /// as 1). The first and last are the arc's ends. O(pieces * dof).
    pub fn chord_points(&self, pieces: usize) -> Vec<Vec<Real>> {
        let n = pieces.max(1);
        (0..=n)
            .map(|k| self.point(self.angle * k as Real / n as Real))
            .collect()
    }

    /// The fewest chord pieces whose [`Arc::chord_deviation`] is at most `tolerance`
    /// (capped at 1,000,000; a non-positive or NaN tolerance gives the cap). O(1).
    pub fn pieces_for(&self, tolerance: Real) -> usize {
        const CAP: usize = 1_000_000;
        if tolerance.is_nan() || tolerance <= 0.0 {
            return CAP;
        }
        if tolerance >= self.radius {
            return 1;
        }
        // 2 r sin^2(angle / (4n)) <= tol  <=>  n >= angle / (4 asin(sqrt(tol / (2r)))).
        let q = (tolerance / (2.0 * self.radius)).sqrt().min(1.0).asin();
        let mut n = ((self.angle / (4.0 * q)).ceil() as usize).clamp(1, CAP);
        // Guard the rounding of the closed form.
        while n < CAP && self.chord_deviation(n) > tolerance {
            n += 1;
        }
        n
    }
}

/// One piece of the blended path, in the order the trajectory follows them.
#[derive(Clone, Debug, PartialEq)]
pub enum PathSegment {
    /// A straight piece.
    Line(Line),
    /// A circular blend.
    Arc(Arc),
}

impl PathSegment {
    /// The piece's arc length.
    pub fn length(&self) -> Real {
        match self {
            PathSegment::Line(l) => l.length(),
            PathSegment::Arc(a) => a.length(),
        }
    }
}

pub(crate) fn dist(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<Real>()
        .sqrt()
}

/// Tangent and curvature at a path position (the first `dof` entries are used).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Local {
    /// `dq/ds` (unit length).
    pub t: [Real; MAX_DOF],
    /// `d2q/ds2`.
    pub k: [Real; MAX_DOF],
    /// Radius of the arc, infinite on a straight piece.
    pub radius: Real,
}

/// A C1 path without stops: segments with their start positions, and the switching
/// points of the phase-plane method.
#[derive(Clone, Debug)]
pub(crate) struct Path {
    pub dof: usize,
    pub segments: Vec<PathSegment>,
    /// `starts[i]` is the arc length where segment `i` begins; `starts[len]` is the length.
    pub starts: Vec<Real>,
    /// Positions where a joint's tangent component crosses zero inside an arc (`false`)
    /// and the joins between segments (`true`), ascending, the path end excluded.
    pub switching: Vec<(Real, bool)>,
    /// The joins (interior segment boundaries), ascending.
    pub joins: Vec<Real>,
}

impl Path {
    /// Builds the path from its segments (non-empty, each of positive length).
    pub fn new(dof: usize, segments: Vec<PathSegment>) -> Path {
        let mut starts = Vec::with_capacity(segments.len() + 1);
        let mut switching = Vec::new();
        let mut joins = Vec::new();
        let mut len = 0.0;
        for seg in &segments {
            starts.push(len);
            if let PathSegment::Arc(a) = seg {
                let mut local: Vec<Real> = (0..dof)
                    .filter(|&j| a.x[j] != 0.0 || a.y[j] != 0.0)
                    .map(|j| {
                        let mut th = a.y[j].atan2(a.x[j]);
                        if th < 0.0 {
                            th += std::f64::consts::PI;
                        }
                        th * a.radius
                    })
                    .filter(|&p| p < a.length())
                    .collect();
                local.sort_by(Real::total_cmp);
                switching.extend(local.into_iter().map(|p| (len + p, false)));
            }
            len += seg.length();
            while switching.last().is_some_and(|&(p, _)| p >= len) {
                switching.pop();
            }
            switching.push((len, true));
            joins.push(len);
        }
        starts.push(len);
        switching.pop();
        joins.pop();
        Path {
            dof,
            segments,
            starts,
            switching,
            joins,
        }
    }

    /// Total arc length.
    pub fn length(&self) -> Real {
        *self.starts.last().unwrap_or(&0.0)
    }

    /// The segment at `s`, a join belonging to the segment it starts (right-continuous).
    pub fn right(&self, s: Real) -> usize {
        let n = self.segments.len();
        let i = self.starts[..n].partition_point(|&p| p <= s);
        i.saturating_sub(1).min(n - 1)
    }

    /// The segment at `s`, a join belonging to the segment it ends (left-continuous).
    pub fn left(&self, s: Real) -> usize {
        let n = self.segments.len();
        let i = self.starts[..n].partition_point(|&p| p < s);
        i.saturating_sub(1).min(n - 1)
    }

    /// Whether segment `i` is an arc.
    pub fn is_arc(&self, i: usize) -> bool {
        matches!(self.segments[i], PathSegment::Arc(_))
    }

    /// Tangent and curvature of segment `i` at path position `s`.
    pub fn local(&self, i: usize, s: Real) -> Local {
        let mut l = Local {
            t: [0.0; MAX_DOF],
            k: [0.0; MAX_DOF],
            radius: Real::INFINITY,
        };
        match &self.segments[i] {
            PathSegment::Line(line) => {
                let len = line.length();
                for j in 0..self.dof {
                    l.t[j] = (line.end[j] - line.start[j]) / len;
                }
            }
            PathSegment::Arc(a) => {
                let th = ((s - self.starts[i]) / a.radius).clamp(0.0, a.angle);
                let (sn, cs) = th.sin_cos();
                for j in 0..self.dof {
                    l.t[j] = -a.x[j] * sn + a.y[j] * cs;
                    l.k[j] = -(a.x[j] * cs + a.y[j] * sn) / a.radius;
                }
                l.radius = a.radius;
            }
        }
        l
    }

    /// The joint vector of segment `i` at path position `s` (clamped to the segment).
    pub fn config(&self, i: usize, s: Real, out: &mut [Real]) {
        let u = (s - self.starts[i]).max(0.0);
        match &self.segments[i] {
            PathSegment::Line(line) => {
                let len = line.length();
                if u >= len {
                    out[..self.dof].copy_from_slice(&line.end);
                } else {
                    let f = u / len;
                    for (o, (a, b)) in out.iter_mut().zip(line.start.iter().zip(&line.end)) {
                        *o = a + f * (b - a);
                    }
                }
            }
            PathSegment::Arc(a) => {
                let th = (u / a.radius).min(a.angle);
                let (sn, cs) = th.sin_cos();
                for (j, o) in out.iter_mut().enumerate().take(self.dof) {
                    *o = a.centre[j] + a.radius * (a.x[j] * cs + a.y[j] * sn);
                }
            }
        }
    }
}

/// Why a corner cannot be blended: the trajectory stops there instead.
fn blend(
    a: &[Real],
    b: &[Real],
    c: &[Real],
    max_deviation: Real,
    min_arc_length: Real,
) -> Option<Arc> {
    let n = b.len();
    let l1 = dist(a, b);
    let l2 = dist(b, c);
    let d1: Vec<Real> = (0..n).map(|j| (b[j] - a[j]) / l1).collect();
    let d2: Vec<Real> = (0..n).map(|j| (c[j] - b[j]) / l2).collect();
    let diff: Vec<Real> = (0..n).map(|j| d2[j] - d1[j]).collect();
    let sum: Vec<Real> = (0..n).map(|j| d2[j] + d1[j]).collect();
    let nd = diff.iter().map(|v| v * v).sum::<Real>().sqrt();
    let ns = sum.iter().map(|v| v * v).sum::<Real>().sqrt();
    // The turn angle between the directions, accurate near 0 and near pi.
    let angle = 2.0 * nd.atan2(ns);
    if !(angle > 0.0) || angle >= std::f64::consts::PI || max_deviation <= 0.0 {
        return None;
    }
    // Tangent length: at most half of each adjacent segment, and small enough that the
    // arc's distance from the corner, d * tan(angle / 4), is at most max_deviation.
    let d = (0.5 * l1)
        .min(0.5 * l2)
        .min(max_deviation / (0.25 * angle).tan());
    let radius = d / (0.5 * angle).tan();
    if !(radius.is_finite() && radius > 0.0) || radius * angle < min_arc_length {
        return None;
    }
    let dc = d / (0.5 * angle).sin();
    let centre: Vec<Real> = (0..n).map(|j| b[j] + diff[j] / nd * dc).collect();
    let start: Vec<Real> = (0..n).map(|j| b[j] - d * d1[j]).collect();
    let mut x: Vec<Real> = (0..n).map(|j| start[j] - centre[j]).collect();
    let nx = x.iter().map(|v| v * v).sum::<Real>().sqrt();
    if !(nx > 0.0) {
        return None;
    }
    x.iter_mut().for_each(|v| *v /= nx);
    Some(Arc {
        centre,
        x,
        y: d1,
        radius,
        angle,
    })
}

/// Splits cleaned waypoints (at least two, consecutive ones distinct) into C1 paths,
/// separated by the corners that stop (no blend possible, or `max_deviation = 0`).
/// Collinear corners (directions equal to within `collinear`) are passed straight.
/// Each path comes with the indices of its first and last waypoint in `w`.
pub(crate) fn build(
    w: &[Vec<Real>],
    max_deviation: Real,
    collinear: Real,
    min_arc_length: Real,
) -> Vec<(Path, usize, usize)> {
    let dof = w[0].len();
    let m = w.len();
    let mut paths = Vec::new();
    let mut segs: Vec<PathSegment> = Vec::new();
    let mut cur = w[0].clone();
    let mut from = 0;
    // Interior straight pieces shorter than MIN_LINE are left out (their direction would be
    // rounding noise); the path then jumps by at most that much. The last one is kept
    // whenever it has length, so the path ends exactly at the last waypoint.
    const MIN_LINE: Real = 1e-9;
    let push_line = |segs: &mut Vec<PathSegment>, from: &[Real], to: &[Real], min: Real| {
        if dist(from, to) > min {
            segs.push(PathSegment::Line(Line {
                start: from.to_vec(),
                end: to.to_vec(),
            }));
        }
    };
    for i in 1..m - 1 {
        let (a, b, c) = (&w[i - 1], &w[i], &w[i + 1]);
        let l1 = dist(a, b);
        let l2 = dist(b, c);
        let dd = (0..dof)
            .map(|j| {
                let v = (c[j] - b[j]) / l2 - (b[j] - a[j]) / l1;
                v * v
            })
            .sum::<Real>()
            .sqrt();
        if dd <= collinear {
            continue;
        }
        match blend(a, b, c, max_deviation, min_arc_length) {
            Some(arc) => {
                let first = arc.point(0.0);
                push_line(&mut segs, &cur, &first, MIN_LINE);
                cur = arc.point(arc.angle);
                segs.push(PathSegment::Arc(arc));
            }
            None => {
                push_line(&mut segs, &cur, b, 0.0);
                if !segs.is_empty() {
                    paths.push((Path::new(dof, std::mem::take(&mut segs)), from, i));
                }
                from = i;
                cur = b.clone();
            }
        }
    }
    push_line(&mut segs, &cur, &w[m - 1], 0.0);
    if !segs.is_empty() {
        paths.push((Path::new(dof, segs), from, m - 1));
    }
    paths
}
