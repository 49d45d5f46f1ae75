//! The one maths vocabulary of the core: scalar, point, vector and pose types.
//!
//! Every module speaks these types; only [`crate::collision`] converts them to parry3d's
//! (which, at parry3d 0.25, are the same nalgebra 0.34 types, so the conversion is free).

/// The scalar used for geometry and kinematics.
pub type Real = f64;
/// A point in the robot's base frame (the robot's length unit, e.g. cm for `pi-5dof`).
pub type Point3 = nalgebra::Point3<Real>;
/// A free vector in the robot's base frame.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A rigid pose (rotation + translation).
pub type Isometry3 = nalgebra::Isometry3<Real>;
/// A unit quaternion (rotation).
pub type UnitQuaternion = nalgebra::UnitQuaternion<Real>;
/// A 3x3 matrix.
pub type Matrix3 = nalgebra::Matrix3<Real>;

/// The largest number of joints a chain may have. Configurations are stored inline in
/// fixed arrays of this size on hot paths, so no query allocates per configuration.
pub const MAX_DOF: usize = 12;

/// Wraps an angle to `(-pi, pi]`.
///
/// ```
/// use armplan_core::math::wrap_angle;
/// assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// assert_eq!(wrap_angle(0.5), 0.5);
/// ```
pub fn wrap_angle(a: Real) -> Real {
    use std::f64::consts::{PI, TAU};
    let mut r = a.rem_euclid(TAU);
    if r > PI {
        r -= TAU;
    }
    r
}

/// A number as error messages print it: plain when moderate, in exponent form when very
/// large or very small, so `1e300` prints as `1e300`, not as 301 digits.
///
/// ```
/// use armplan_core::math::Short;
/// assert_eq!(Short(1e300).to_string(), "1e300");
/// assert_eq!(Short(-2.5).to_string(), "-2.5");
/// assert_eq!(Short(1e-9).to_string(), "1e-9");
/// assert_eq!(Short(0.0).to_string(), "0");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub Real);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}
