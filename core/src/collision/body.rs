//! Obstacles converted to collision bodies: parry3d shapes with poses and world AABBs,
//! plus analytic fast paths for balls and half-spaces.

use crate::math::{Isometry3, Point3, Real, Vector3};
use crate::scene::Obstacle;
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
    /// Any other shape, through parry3d's query dispatcher.
    Shape { pose: Isometry3, shape: SharedShape },
}

/// A collision body: geometry plus its world AABB (`None`: unbounded).
#[derive(Clone)]
pub(crate) struct Body {
    pub geometry: Geometry,
    pub aabb: Option<Aabb>,
}

/// Why an obstacle could not be turned into a collision body.
#[derive(Debug)]
pub(crate) enum BodyError {
    Hull,
    Mesh(String),
}

impl Body {
    /// Converts a validated obstacle.
    pub fn from_obstacle(o: &Obstacle) -> Result<Body, BodyError> {
        let rot = o.rotation();
        let shaped = |center: &[Real; 3], shape: SharedShape| {
            let pose = Isometry3::from_parts(Vector3::from(*center).into(), rot);
            Geometry::Shape { pose, shape }
        };
        let geometry = match o {
            Obstacle::Box { center, size, .. } => shaped(
                center,
                SharedShape::new(Cuboid::new(Vector3::from(*size) * 0.5)),
            ),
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
                let pose = Isometry3::from_parts(Vector3::from(*center).into(), rot * to_z);
                Geometry::Shape {
                    pose,
                    shape: SharedShape::new(Cylinder::new(0.5 * height, *radius)),
                }
            }
            Obstacle::Capsule { a, b, radius } => Geometry::Shape {
                pose: Isometry3::identity(),
                shape: SharedShape::new(Capsule::new(Point3::from(*a), Point3::from(*b), *radius)),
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
            Geometry::Shape { pose, shape } => Some(shape.compute_aabb(pose)),
        };
        Ok(Body { geometry, aabb })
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
            Geometry::Shape { pose, shape } => {
                let seg = Segment::new(*a, *b);
                // pos12 = pose of the body in the segment's (world) frame.
                DefaultQueryDispatcher
                    .distance(pose, &seg as &dyn Shape, shape.as_ref())
                    .unwrap_or(0.0)
            }
        }
    }

    /// Whether segment `a`-`b` comes within `radius` of the body.
    #[inline]
    pub fn within(&self, a: &Point3, b: &Point3, radius: Real) -> bool {
        match &self.geometry {
            Geometry::Shape { pose, shape } => {
                let cap = Capsule::new(*a, *b, radius);
                DefaultQueryDispatcher
                    .intersection_test(pose, &cap as &dyn Shape, shape.as_ref())
                    .unwrap_or(true)
            }
            _ => self.distance(a, b) <= radius,
        }
    }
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

/// The AABB of segment `a`-`b` grown by `r`.
#[inline]
pub(crate) fn segment_aabb(a: &Point3, b: &Point3, r: Real) -> Aabb {
    let mins = a.inf(b) - Vector3::repeat(r);
    let maxs = a.sup(b) + Vector3::repeat(r);
    Aabb::new(mins, maxs)
}
