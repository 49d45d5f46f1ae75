//! Obstacles converted to collision bodies: parry3d shapes with poses and world AABBs,
//! plus analytic fast paths for balls and half-spaces.

use crate::geometry::Obstacle;
use crate::math::{Isometry3, Point3, Real, Vector3};
use parry3d::bounding_volume::Aabb;
use parry3d::query::{DefaultQueryDispatcher, QueryDispatcher};
use parry3d::shape::{
    Capsule, ConvexPolyhedron, Cuboid, Cylinder, Segment, Shape, SharedShape, TriMesh,
};

/// The geometry of one obstacle.
#[derive(Clone)]
pub(crate) enum Geometry {
    /// A ball: analytic segment-point distance.
    Ball { center: Point3, radius: Real },
    /// `{p : n . p <= offset}`, `n` unit: analytic.
    HalfSpace { normal: Vector3, offset: Real },
    /// A box: analytic segment-box distance in the box frame (`inverse` maps world to
    /// box coordinates).
    Cuboid {
        inverse: Isometry3,
        half: Vector3,
        pose: Isometry3,
    },
    /// A cylinder (axis local z): analytic point-cylinder distance for balls (the common
    /// robot shape), parry3d's GJK for segments. `inverse` maps world to cylinder
    /// coordinates; `pose` and `shape` are the parry3d form (axis local y).
    Cylinder {
        inverse: Isometry3,
        radius: Real,
        half_height: Real,
        pose: Isometry3,
        shape: SharedShape,
    },
    /// A capsule obstacle: analytic segment-segment distance.
    Capsule { a: Point3, b: Point3, radius: Real },
    /// Any other shape, through parry3d's query dispatcher.
    Shape { pose: Isometry3, shape: SharedShape },
}

/// A collision body: geometry plus its world AABB (`None`: unbounded).
#[derive(Clone)]
pub(crate) struct Body {
    pub geometry: Geometry,
    pub aabb: Option<Aabb>,
    /// The body as a parry3d shape with its pose, for queries against solid robot shapes.
    pub solid: (Isometry3, SharedShape),
}

/// Why an obstacle could not be turned into a collision body.
#[derive(Debug)]
pub(crate) enum BodyError {
    Hull,
    Mesh(String),
    /// parry3d answers `Unsupported` for this shape against a segment or a capsule.
    Unsupported(&'static str),
}

impl Body {
    /// Converts a validated obstacle.
    pub fn from_obstacle(o: &Obstacle) -> Result<Body, BodyError> {
        let rot = o.rotation();
        let geometry = match o {
            Obstacle::Box { center, size, .. } => {
                let pose = Isometry3::from_parts(Vector3::from(*center).into(), rot);
                Geometry::Cuboid {
                    inverse: pose.inverse(),
                    half: Vector3::from(*size) * 0.5,
                    pose,
                }
            }
            Obstacle::Sphere { center, radius } => Geometry::Ball {
                center: Point3::from(*center),
                radius: *radius,
            },
            Obstacle::Cylinder {
                center,
                radius,
                height,
                ..
            } => {
                // parry's cylinder runs along local y; ours along local z.
                let to_z = crate::math::UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                );
                let frame = Isometry3::from_parts(Vector3::from(*center).into(), rot);
                Geometry::Cylinder {
                    inverse: frame.inverse(),
                    radius: *radius,
                    half_height: 0.5 * height,
                    pose: frame * Isometry3::from_parts(Vector3::zeros().into(), to_z),
                    shape: SharedShape::new(Cylinder::new(0.5 * height, *radius)),
                }
            }
            Obstacle::Capsule { a, b, radius } => Geometry::Capsule {
                a: Point3::from(*a),
                b: Point3::from(*b),
                radius: *radius,
            },
            Obstacle::Convex { points } => {
                let pts: Vec<Point3> = points.iter().map(|&p| Point3::from(p)).collect();
                let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or(BodyError::Hull)?;
                Geometry::Shape {
                    pose: Isometry3::identity(),
                    shape: SharedShape::new(hull),
                }
            }
            Obstacle::Mesh {
                vertices,
                triangles,
            } => {
                let pts: Vec<Point3> = vertices.iter().map(|&p| Point3::from(p)).collect();
                let mesh = TriMesh::new(pts, triangles.clone())
                    .map_err(|e| BodyError::Mesh(e.to_string()))?;
                Geometry::Shape {
                    pose: Isometry3::identity(),
                    shape: SharedShape::new(mesh),
                }
            }
            Obstacle::HalfSpace { normal, offset } => Geometry::HalfSpace {
                normal: Vector3::from(*normal),
                offset: *offset,
            },
        };
        let aabb = match &geometry {
            Geometry::Ball { center, radius } => Some(Aabb::new(
                center - Vector3::repeat(*radius),
                center + Vector3::repeat(*radius),
            )),
            Geometry::HalfSpace { .. } => None,
            Geometry::Cuboid { half, pose, .. } => Some(Cuboid::new(*half).compute_aabb(pose)),
            Geometry::Capsule { a, b, radius } => Some(segment_aabb(a, b, *radius)),
            Geometry::Shape { pose, shape } | Geometry::Cylinder { pose, shape, .. } => {
                Some(shape.compute_aabb(pose))
            }
        };
        if let Geometry::Shape { pose, shape } | Geometry::Cylinder { pose, shape, .. } = &geometry
        {
            check_supported(pose, shape.as_ref(), o.kind())?;
        }
        let solid = match &geometry {
            Geometry::Ball { center, radius } => (
                Isometry3::translation(center.x, center.y, center.z),
                SharedShape::ball(*radius),
            ),
            Geometry::HalfSpace { normal, offset } => {
                // parry's half-space is {x : n . x <= 0} in its frame: shift by offset.
                let t = normal * *offset;
                (
                    Isometry3::translation(t.x, t.y, t.z),
                    SharedShape::halfspace(nalgebra::Unit::new_normalize(*normal)),
                )
            }
            Geometry::Cuboid { half, pose, .. } => {
                (*pose, SharedShape::cuboid(half.x, half.y, half.z))
            }
            Geometry::Capsule { a, b, radius } => (
                Isometry3::identity(),
                SharedShape::new(Capsule::new(*a, *b, *radius)),
            ),
            Geometry::Shape { pose, shape } | Geometry::Cylinder { pose, shape, .. } => {
                (*pose, shape.clone())
            }
        };
        Ok(Body {
            geometry,
            aabb,
            solid,
        })
    }

    /// A lower bound on the distance from segment `a`-`b` (whose AABB is `seg`) to this
    /// body: zero when the AABBs overlap.
    #[inline]
    pub fn aabb_distance(&self, seg: &Aabb) -> Real {
        match &self.aabb {
            None => 0.0,
            Some(b) => {
                let mut d2 = 0.0;
                for k in 0..3 {
                    let gap = (b.mins[k] - seg.maxs[k]).max(seg.mins[k] - b.maxs[k]);
                    if gap > 0.0 {
                        d2 += gap * gap;
                    }
                }
                d2.sqrt()
            }
        }
    }

    /// A lower bound on the distance from point `c` to this body: its distance to the
    /// body's AABB (zero inside it, and for a body without one).
    #[inline]
    pub fn aabb_point_distance(&self, c: &Point3) -> Real {
        self.aabb_point_distance_sq(c).sqrt()
    }

    /// The square of [`Body::aabb_point_distance`].
    #[inline]
    pub fn aabb_point_distance_sq(&self, c: &Point3) -> Real {
        match &self.aabb {
            None => 0.0,
            Some(b) => {
                let mut d2 = 0.0;
                for k in 0..3 {
                    let gap = (b.mins[k] - c[k]).max(c[k] - b.maxs[k]);
                    if gap > 0.0 {
                        d2 += gap * gap;
                    }
                }
                d2
            }
        }
    }

    /// Exact distance from segment `a`-`b` to the body (0 when they intersect).
    #[inline]
    pub fn distance(&self, a: &Point3, b: &Point3) -> Real {
        match &self.geometry {
            Geometry::Ball { center, radius } => {
                (point_segment_distance(center, a, b) - radius).max(0.0)
            }
            Geometry::HalfSpace { normal, offset } => {
                let da = normal.dot(&a.coords) - offset;
                let db = normal.dot(&b.coords) - offset;
                da.min(db).max(0.0)
            }
            Geometry::Cuboid { inverse, half, .. } => {
                segment_box_distance(&(inverse * a), &(inverse * b), half)
            }
            Geometry::Capsule { a: c, b: d, radius } => {
                (segment_segment_distance(a, b, c, d) - radius).max(0.0)
            }
            Geometry::Cylinder {
                inverse,
                radius,
                half_height,
                ..
            } if a == b => point_cylinder_distance(&(inverse * a), *radius, *half_height),
            Geometry::Shape { pose, shape } | Geometry::Cylinder { pose, shape, .. } => {
                let seg = Segment::new(*a, *b);
                // pos12 = pose of the body in the segment's (world) frame.
                DefaultQueryDispatcher
                    .distance(pose, &seg as &dyn Shape, shape.as_ref())
                    .unwrap_or(0.0)
            }
        }
    }

    /// Exact distance from a solid robot shape at `pose` to the body (0 when they
    /// intersect; 0 too where parry3d has no query for the pair, which is conservative).
    #[inline]
    pub fn solid_distance(&self, pose: &Isometry3, shape: &dyn Shape) -> Real {
        let (bp, bs) = &self.solid;
        parry3d::query::distance(pose, shape, bp, bs.as_ref()).unwrap_or(0.0)
    }

    /// Whether segment `a`-`b` comes within `radius` of the body.
    #[inline]
    pub fn within(&self, a: &Point3, b: &Point3, radius: Real) -> bool {
        match &self.geometry {
            Geometry::Cylinder { .. } if a == b => self.distance(a, b) <= radius,
            Geometry::Shape { pose, shape } | Geometry::Cylinder { pose, shape, .. } => {
                let cap = Capsule::new(*a, *b, radius);
                DefaultQueryDispatcher
                    .intersection_test(pose, &cap as &dyn Shape, shape.as_ref())
                    .unwrap_or(true)
            }
            _ => self.distance(a, b) <= radius,
        }
    }
}

/// Whether parry3d's dispatcher answers both queries a body is asked ([`Body::distance`]
/// against a segment, [`Body::within`] against a capsule) for `shape`. Support depends on
/// the shape types only, so one probe at construction settles it for every later query;
/// the `unwrap_or` fallbacks there are then unreachable.
pub(crate) fn check_supported(
    pose: &Isometry3,
    shape: &dyn Shape,
    kind: &'static str,
) -> Result<(), BodyError> {
    let (a, b) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0));
    let seg = Segment::new(a, b);
    let cap = Capsule::new(a, b, 1.0);
    let d = DefaultQueryDispatcher.distance(pose, &seg as &dyn Shape, shape);
    let i = DefaultQueryDispatcher.intersection_test(pose, &cap as &dyn Shape, shape);
    if d.is_err() || i.is_err() {
        return Err(BodyError::Unsupported(kind));
    }
    Ok(())
}

/// Distance from `p` to segment `a`-`b`.
#[inline]
pub(crate) fn point_segment_distance(p: &Point3, a: &Point3, b: &Point3) -> Real {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Distance from segment `a`-`b` (box coordinates) to the axis-aligned box `[-half,
/// half]`: exact minimisation of the convex piecewise-quadratic squared distance
/// `f(t) = sum_k max(0, |p_k(t)| - half_k)^2` over its at most seven pieces.
pub(crate) fn segment_box_distance(a: &Point3, b: &Point3, half: &Vector3) -> Real {
    let d = b - a;
    // Breakpoints where a coordinate crosses a face plane.
    let mut ts = [0.0; 8];
    let mut n = 1;
    for k in 0..3 {
        if d[k] != 0.0 {
            for face in [-half[k], half[k]] {
                let t = (face - a[k]) / d[k];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    ts[n] = 1.0;
    n += 1;
    ts[..n].sort_unstable_by(Real::total_cmp);
    let mut best = Real::INFINITY;
    for w in ts[..n].windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let tm = 0.5 * (t0 + t1);
        // Quadratic coefficients of f on this piece: sum over active coordinates of
        // (a_k - face_k + t d_k)^2.
        let (mut qa, mut qb, mut qc) = (0.0, 0.0, 0.0);
        for k in 0..3 {
            let pm = a[k] + tm * d[k];
            let face = if pm > half[k] {
                half[k]
            } else if pm < -half[k] {
                -half[k]
            } else {
                continue;
            };
            let e = a[k] - face;
            qa += d[k] * d[k];
            qb += 2.0 * e * d[k];
            qc += e * e;
        }
        let f = |t: Real| (qa * t + qb) * t + qc;
        let t = if qa > 0.0 {
            (-qb / (2.0 * qa)).clamp(t0, t1)
        } else if f(t0) <= f(t1) {
            t0
        } else {
            t1
        };
        best = best.min(f(t));
        if best <= 0.0 {
            return 0.0;
        }
    }
    best.max(0.0).sqrt()
}

/// Distance between segments `p1`-`q1` and `p2`-`q2` (closest points after Ericson,
/// Real-Time Collision Detection 5.1.9).
pub(crate) fn segment_segment_distance(p1: &Point3, q1: &Point3, p2: &Point3, q2: &Point3) -> Real {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let eps = 1e-300;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// The AABB of segment `a`-`b` grown by `r`.
#[inline]
pub(crate) fn segment_aabb(a: &Point3, b: &Point3, r: Real) -> Aabb {
    let mins = a.inf(b) - Vector3::repeat(r);
    let maxs = a.sup(b) + Vector3::repeat(r);
    Aabb::new(mins, maxs)
}

/// Distance from point `p` (cylinder coordinates) to the solid cylinder of `radius` about
/// the z axis, `|z| <= half_height`; 0 inside. Exact: the radial and axial excesses are
/// orthogonal, so outside both it is their hypotenuse (plain square roots: libm's `hypot`
/// guards against overflow that coordinates bounded by `MAX_COORDINATE` cannot reach, at
/// several times the cost).
fn point_cylinder_distance(p: &Point3, radius: Real, half_height: Real) -> Real {
    let dr = (p.x * p.x + p.y * p.y).sqrt() - radius;
    let dz = p.z.abs() - half_height;
    match (dr > 0.0, dz > 0.0) {
        (true, true) => (dr * dr + dz * dz).sqrt(),
        (true, false) => dr,
        (false, true) => dz,
        (false, false) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Issue 13.9: a shape parry3d cannot query against the arm (its dispatcher answers
    /// `Unsupported`) is rejected when the body is made; the query-time fallback would
    /// have taken it as colliding everywhere. Every shape an obstacle maps to passes.
    #[test]
    fn a_shape_parry_cannot_query_is_rejected_not_taken_as_colliding() {
        let voxels = SharedShape::voxels(
            Vector3::repeat(1.0),
            &[parry3d::math::Point::<i32>::new(0, 0, 0)],
        );
        assert!(matches!(
            check_supported(&Isometry3::identity(), voxels.as_ref(), "voxels"),
            Err(BodyError::Unsupported("voxels"))
        ));
        let rot = crate::geometry::IDENTITY_ROTATION;
        for o in [
            Obstacle::Cylinder {
                center: [0.0; 3],
                radius: 1.0,
                height: 2.0,
                rotation: rot,
            },
            Obstacle::Convex {
                points: vec![
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 1.0],
                ],
            },
            Obstacle::Mesh {
                vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                triangles: vec![[0, 1, 2]],
            },
        ] {
            assert!(Body::from_obstacle(&o).is_ok(), "{o:?}");
        }
    }

    fn pt() -> impl Strategy<Value = Point3> {
        (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        /// The analytic segment-box distance agrees with parry3d's GJK.
        #[test]
        fn segment_box_matches_parry(a in pt(), b in pt(), hx in 0.1..3.0f64, hy in 0.1..3.0f64, hz in 0.1..3.0f64) {
            let half = Vector3::new(hx, hy, hz);
            let ours = segment_box_distance(&a, &b, &half);
            let theirs = parry3d::query::distance(
                &Isometry3::identity(), &Segment::new(a, b),
                &Isometry3::identity(), &Cuboid::new(half),
            ).unwrap();
            prop_assert!((ours - theirs).abs() < 1e-7, "{} vs {}", ours, theirs);
        }

        /// The analytic point-cylinder distance of a rotated cylinder obstacle agrees
        /// with parry3d's GJK, and so does `within` for a ball.
        #[test]
        fn point_cylinder_matches_parry(
            p in pt(), c in pt(), r in 0.1..2.0f64, h in 0.1..3.0f64,
            w in -1.0..1.0f64, x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64,
        ) {
            let n = (w * w + x * x + y * y + z * z).sqrt();
            prop_assume!(n > 0.1);
            let o = Obstacle::Cylinder {
                center: [c.x, c.y, c.z], radius: r, height: h,
                rotation: [w / n, x / n, y / n, z / n],
            };
            let body = Body::from_obstacle(&o).unwrap();
            let ours = body.distance(&p, &p);
            let (pose, shape) = &body.solid;
            let theirs = parry3d::query::distance(
                &Isometry3::identity(), &parry3d::shape::Ball::new(0.0),
                &(Isometry3::translation(-p.x, -p.y, -p.z) * pose), shape.as_ref(),
            ).unwrap();
            prop_assert!((ours - theirs).abs() < 1e-7, "{} vs {}", ours, theirs);
            let ball = 0.3;
            prop_assert_eq!(body.within(&p, &p, ball), ours <= ball);
        }

        /// The analytic segment-segment distance agrees with parry3d's.
        #[test]
        fn segment_segment_matches_parry(a in pt(), b in pt(), c in pt(), d in pt()) {
            let ours = segment_segment_distance(&a, &b, &c, &d);
            let theirs = parry3d::query::distance(
                &Isometry3::identity(), &Segment::new(a, b),
                &Isometry3::identity(), &Segment::new(c, d),
            ).unwrap();
            prop_assert!((ours - theirs).abs() < 1e-7, "{} vs {}", ours, theirs);
        }
    }

    #[test]
    fn degenerate_segments() {
        let p = Point3::new(3.0, 0.0, 0.0);
        let half = Vector3::new(1.0, 1.0, 1.0);
        assert!((segment_box_distance(&p, &p, &half) - 2.0).abs() < 1e-12);
        let o = Point3::origin();
        assert!((segment_segment_distance(&p, &p, &o, &o) - 3.0).abs() < 1e-12);
    }
}
