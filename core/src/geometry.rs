//! Obstacle geometry: what a scene says about its obstacles, validated into canonical
//! form, as plain data (no parry types). A leaf module (it depends on [`crate::math`]
//! only), so both [`crate::collision`] (which turns obstacles into parry shapes) and
//! [`crate::scene`] (which holds them) build on it, as parry's `shape/` sits under
//! `query/`.

use crate::math::{Point3, Real, Short, UnitQuaternion, Vector3};

/// The largest absolute coordinate or size accepted (robot units).
pub const MAX_COORDINATE: Real = 1.0e6;
/// The most points a convex obstacle or vertices a mesh may have (a hard ceiling; the
/// service configures lower limits).
pub const MAX_MESH_VERTICES: usize = 1_000_000;
/// The most triangles a mesh may have (hard ceiling).
pub const MAX_MESH_TRIANGLES: usize = 2_000_000;
/// How far from 1 a rotation quaternion's norm may be before it is rejected (it is
/// normalised otherwise).
pub const QUATERNION_NORM_TOLERANCE: Real = 1e-3;

/// One obstacle. Rotations are unit quaternions `[w, x, y, z]` (normalised on validation).
#[derive(Clone, Debug, PartialEq)]
pub enum Obstacle {
    /// A box with full side lengths `size` about `center`, rotated by `rotation`.
    Box {
        /// Centre.
        center: [Real; 3],
        /// Full side lengths (x, y, z before rotation), each > 0.
        size: [Real; 3],
        /// Orientation `[w, x, y, z]`.
        rotation: [Real; 4],
    },
    /// A ball.
    Sphere {
        /// Centre.
        center: [Real; 3],
        /// Radius, > 0.
        radius: Real,
    },
    /// A solid cylinder whose axis is the local `z` axis, `height` long, centred on
    /// `center`.
    Cylinder {
        /// Centre.
        center: [Real; 3],
        /// Radius, > 0.
        radius: Real,
        /// Full height, > 0.
        height: Real,
        /// Orientation `[w, x, y, z]`.
        rotation: [Real; 4],
    },
    /// A capsule: the segment `a`-`b` swept by a ball.
    Capsule {
        /// One end of the core segment.
        a: [Real; 3],
        /// The other end.
        b: [Real; 3],
        /// Radius, > 0.
        radius: Real,
    },
    /// The convex hull of `points` (at least 4, not all coplanar).
    Convex {
        /// The points.
        points: Vec<[Real; 3]>,
    },
    /// A triangle mesh, treated as a surface: an arm link fully inside a closed mesh does
    /// not touch it (use `Convex` or boxes for solids).
    Mesh {
        /// Vertices.
        vertices: Vec<[Real; 3]>,
        /// Triangles as vertex indices.
        triangles: Vec<[u32; 3]>,
    },
    /// The solid half-space `{p : normal . p <= offset}` (normal normalised), e.g. a floor
    /// with `normal = [0, 0, 1]`, `offset = 0` fills everything below `z = 0`.
    HalfSpace {
        /// Outward normal (non-zero).
        normal: [Real; 3],
        /// Offset along the unit normal.
        offset: Real,
    },
}

/// Why an obstacle was rejected; `field` is relative to the obstacle (`center`,
/// `size[1]`, `triangles[3][0]`, ...).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    /// NaN or infinity.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// The field.
        field: String,
    },
    /// Outside `[-MAX_COORDINATE, MAX_COORDINATE]`.
    #[error("{field} = {} is beyond the accepted magnitude {}", Short(*value), Short(MAX_COORDINATE))]
    TooLarge {
        /// The field.
        field: String,
        /// The value.
        value: Real,
    },
    /// A size, radius or height that must be positive is not.
    #[error("{field} must be positive, got {}", Short(*value))]
    NotPositive {
        /// The field.
        field: String,
        /// The value.
        value: Real,
    },
    /// A rotation quaternion whose norm is far from 1.
    #[error("rotation must be a unit quaternion [w, x, y, z]; its norm is {}", Short(*norm))]
    NotUnitQuaternion {
        /// Its norm.
        norm: Real,
    },
    /// A zero normal.
    #[error("normal must be a non-zero vector")]
    ZeroNormal,
    /// Too few points, or all coplanar: no solid hull.
    #[error("points do not span a solid (need at least 4 points not all in one plane)")]
    FlatHull,
    /// A mesh index out of range, or a triangle repeating a vertex.
    #[error(
        "{field} = {index} is not a valid vertex index (mesh has {vertices} vertices, triangles need 3 distinct ones)"
    )]
    BadIndex {
        /// The field.
        field: String,
        /// The index.
        index: u32,
        /// The number of vertices.
        vertices: usize,
    },
    /// Empty or oversized lists.
    #[error("{field} has {count} entries; accepted: {min}..={max}")]
    Count {
        /// The field.
        field: String,
        /// Entries given.
        count: usize,
        /// Least accepted.
        min: usize,
        /// Most accepted.
        max: usize,
    },
}

fn finite(field: &str, v: Real) -> Result<(), ObstacleError> {
    if !v.is_finite() {
        Err(ObstacleError::NotFinite {
            field: field.to_string(),
        })
    } else if v.abs() > MAX_COORDINATE {
        Err(ObstacleError::TooLarge {
            field: field.to_string(),
            value: v,
        })
    } else {
        Ok(())
    }
}

fn point(field: &str, p: &[Real; 3]) -> Result<(), ObstacleError> {
    for (i, &v) in p.iter().enumerate() {
        finite(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

fn positive(field: &str, v: Real) -> Result<(), ObstacleError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ObstacleError::NotPositive {
            field: field.to_string(),
            value: v,
        })
    }
}

fn unit_quaternion(q: &[Real; 4]) -> Result<[Real; 4], ObstacleError> {
    for (i, &v) in q.iter().enumerate() {
        if !v.is_finite() {
            return Err(ObstacleError::NotFinite {
                field: format!("rotation[{i}]"),
            });
        }
    }
    let norm = q.iter().map(|v| v * v).sum::<Real>().sqrt();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(ObstacleError::NotUnitQuaternion { norm });
    }
    Ok(q.map(|v| v / norm))
}

fn count(field: &str, n: usize, min: usize, max: usize) -> Result<(), ObstacleError> {
    if n < min || n > max {
        Err(ObstacleError::Count {
            field: field.to_string(),
            count: n,
            min,
            max,
        })
    } else {
        Ok(())
    }
}

/// Whether `points` contain four affinely independent ones (relative tolerance).
fn spans_solid(points: &[[Real; 3]]) -> bool {
    let p: Vec<Point3> = points.iter().map(|&p| Point3::from(p)).collect();
    let scale = p
        .iter()
        .map(|q| (q - p[0]).norm())
        .fold(0.0, Real::max)
        .max(Real::MIN_POSITIVE);
    let eps = 1e-9 * scale;
    let Some(i) = (1..p.len()).find(|&i| (p[i] - p[0]).norm() > eps) else {
        return false;
    };
    let u = p[i] - p[0];
    let Some(j) = (1..p.len()).find(|&j| u.cross(&(p[j] - p[0])).norm() > eps * u.norm()) else {
        return false;
    };
    let n = u.cross(&(p[j] - p[0]));
    p.iter().any(|q| n.dot(&(q - p[0])).abs() > eps * n.norm())
}

impl Obstacle {
    /// Checks the numbers and returns the obstacle in canonical form (unit quaternions
    /// and normals).
    ///
    /// # Errors
    /// [`ObstacleError`] naming the field at fault.
    ///
    /// ```
    /// use armplan_core::scene::Obstacle;
    /// let b = Obstacle::Box { center: [0.0; 3], size: [1.0, 2.0, 0.0], rotation: [1.0, 0.0, 0.0, 0.0] };
    /// assert!(b.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<Obstacle, ObstacleError> {
        Ok(match self {
            Obstacle::Box {
                center,
                size,
                rotation,
            } => {
                point("center", center)?;
                for (i, &s) in size.iter().enumerate() {
                    positive(&format!("size[{i}]"), s)?;
                }
                Obstacle::Box {
                    center: *center,
                    size: *size,
                    rotation: unit_quaternion(rotation)?,
                }
            }
            Obstacle::Sphere { center, radius } => {
                point("center", center)?;
                positive("radius", *radius)?;
                self.clone()
            }
            Obstacle::Cylinder {
                center,
                radius,
                height,
                rotation,
            } => {
                point("center", center)?;
                positive("radius", *radius)?;
                positive("height", *height)?;
                Obstacle::Cylinder {
                    center: *center,
                    radius: *radius,
                    height: *height,
                    rotation: unit_quaternion(rotation)?,
                }
            }
            Obstacle::Capsule { a, b, radius } => {
                point("a", a)?;
                point("b", b)?;
                positive("radius", *radius)?;
                self.clone()
            }
            Obstacle::Convex { points } => {
                count("points", points.len(), 4, MAX_MESH_VERTICES)?;
                for (i, p) in points.iter().enumerate() {
                    point(&format!("points[{i}]"), p)?;
                }
                if !spans_solid(points) {
                    return Err(ObstacleError::FlatHull);
                }
                self.clone()
            }
            Obstacle::Mesh {
                vertices,
                triangles,
            } => {
                count("vertices", vertices.len(), 3, MAX_MESH_VERTICES)?;
                count("triangles", triangles.len(), 1, MAX_MESH_TRIANGLES)?;
                for (i, p) in vertices.iter().enumerate() {
                    point(&format!("vertices[{i}]"), p)?;
                }
                let n = vertices.len();
                for (t, tri) in triangles.iter().enumerate() {
                    for (k, &idx) in tri.iter().enumerate() {
                        let repeated = tri[..k].contains(&idx);
                        if idx as usize >= n || repeated {
                            return Err(ObstacleError::BadIndex {
                                field: format!("triangles[{t}][{k}]"),
                                index: idx,
                                vertices: n,
                            });
                        }
                    }
                }
                self.clone()
            }
            Obstacle::HalfSpace { normal, offset } => {
                point("normal", normal)?;
                finite("offset", *offset)?;
                let n = Vector3::from(*normal);
                let len = n.norm();
                if len < 1e-12 {
                    return Err(ObstacleError::ZeroNormal);
                }
                Obstacle::HalfSpace {
                    normal: (n / len).into(),
                    offset: *offset,
                }
            }
        })
    }

    /// The rotation of a box or cylinder as a unit quaternion (identity for others).
    pub fn rotation(&self) -> UnitQuaternion {
        match self {
            Obstacle::Box { rotation: r, .. } | Obstacle::Cylinder { rotation: r, .. } => {
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r[0], r[1], r[2], r[3]))
            }
            _ => UnitQuaternion::identity(),
        }
    }

    /// The shape kind, as the wire names it (`box`, `sphere`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Box { .. } => "box",
            Obstacle::Sphere { .. } => "sphere",
            Obstacle::Cylinder { .. } => "cylinder",
            Obstacle::Capsule { .. } => "capsule",
            Obstacle::Convex { .. } => "convex",
            Obstacle::Mesh { .. } => "mesh",
            Obstacle::HalfSpace { .. } => "halfspace",
        }
    }

    /// The triangle count (meshes) or point count (convex): the size measure limits apply to.
    pub fn complexity(&self) -> usize {
        match self {
            Obstacle::Convex { points } => points.len(),
            Obstacle::Mesh { triangles, .. } => triangles.len(),
            _ => 1,
        }
    }
}

/// The identity rotation `[w, x, y, z]`.
pub const IDENTITY_ROTATION: [Real; 4] = [1.0, 0.0, 0.0, 0.0];

/// The paper's obstacle: a 10 x 13 x 10 cm box, placed (the paper gives no position) so
/// that it blocks the straight end-effector line from the paper's start (5, 10, 20) to its
/// goal (0, 20, 0) while the start and goal configurations
/// `(1.11, 1.23, -0.13, -4.07, 0)` and `(1.57, 1.02, -1.82, -1.82, 0)` stay clear of it.
pub fn paper_box() -> Obstacle {
    Obstacle::Box {
        center: PAPER_BOX_CENTER,
        size: [10.0, 13.0, 10.0],
        rotation: IDENTITY_ROTATION,
    }
}

/// Centre of [`paper_box`]: the box spans x in [1.5, 11.5], y in [9, 22], z in [4, 14].
pub const PAPER_BOX_CENTER: [Real; 3] = [6.5, 15.5, 9.0];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_degenerate_shapes_naming_the_field() {
        let e = Obstacle::Sphere {
            center: [0.0, Real::NAN, 0.0],
            radius: 1.0,
        }
        .validate();
        assert_eq!(
            e,
            Err(ObstacleError::NotFinite {
                field: "center[1]".into()
            })
        );
        let e = Obstacle::Cylinder {
            center: [0.0; 3],
            radius: 1.0,
            height: -2.0,
            rotation: IDENTITY_ROTATION,
        }
        .validate();
        assert!(matches!(e, Err(ObstacleError::NotPositive { field, .. }) if field == "height"));
        let e = Obstacle::Box {
            center: [0.0; 3],
            size: [1.0; 3],
            rotation: [0.0; 4],
        }
        .validate();
        assert!(matches!(e, Err(ObstacleError::NotUnitQuaternion { .. })));
        let flat = Obstacle::Convex {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
        };
        assert_eq!(flat.validate(), Err(ObstacleError::FlatHull));
        let mesh = Obstacle::Mesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 3]],
        };
        assert!(
            matches!(mesh.validate(), Err(ObstacleError::BadIndex { field, .. }) if field == "triangles[0][2]")
        );
        let mesh = Obstacle::Mesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 1]],
        };
        assert!(mesh.validate().is_err());
        assert_eq!(
            Obstacle::HalfSpace {
                normal: [0.0; 3],
                offset: 0.0
            }
            .validate(),
            Err(ObstacleError::ZeroNormal)
        );
    }

    #[test]
    fn canonicalises_rotations_and_normals() {
        let h = Obstacle::HalfSpace {
            normal: [0.0, 0.0, 2.0],
            offset: 1.0,
        }
        .validate()
        .unwrap();
        assert_eq!(
            h,
            Obstacle::HalfSpace {
                normal: [0.0, 0.0, 1.0],
                offset: 1.0
            }
        );
    }
}
