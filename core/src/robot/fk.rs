//! Forward kinematics: joint vector to joint frames and the end effector, for DH tables
//! and URDF chains.
//!
//! Frame `0` is the world (base) frame. For a DH robot frame `k` (`1..=dof`) is the pose
//! after the first `k` link transforms; for a URDF robot it is the frame of the link that
//! movable joint `k - 1` drives (its axis passes through that frame's origin). The end
//! effector is the last DH frame, or the URDF tip link (which may hang below the last
//! joint's link by fixed joints). Everything here is allocation-free: [`Frames`] lives on
//! the stack.

use super::{Convention, Dh, Model, Robot};
use crate::math::{MAX_DOF, Matrix3, Point3, Real, Vector3};

/// The joint frames of one configuration: `dof + 1` rotations and origins, and the end
/// effector's pose.
#[derive(Clone, Copy, Debug)]
pub struct Frames {
    len: usize,
    rot: [Matrix3; MAX_DOF + 1],
    pos: [Vector3; MAX_DOF + 1],
    tip_rot: Matrix3,
    tip_pos: Vector3,
}

impl Frames {
    fn new() -> Self {
        Self {
            len: 1,
            rot: [Matrix3::identity(); MAX_DOF + 1],
            pos: [Vector3::zeros(); MAX_DOF + 1],
            tip_rot: Matrix3::identity(),
            tip_pos: Vector3::zeros(),
        }
    }

    /// The end effector's rotation (columns are its axes in world coordinates).
    pub fn tip_rotation(&self) -> &Matrix3 {
        &self.tip_rot
    }

    /// Number of frames (`dof + 1`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: the world frame is always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Origin of frame `k` in world coordinates.
    pub fn origin(&self, k: usize) -> Point3 {
        Point3::from(self.pos[k])
    }

    /// Rotation of frame `k` (columns are its axes in world coordinates).
    pub fn rotation(&self, k: usize) -> &Matrix3 {
        &self.rot[k]
    }

    /// The end-effector point: the origin of the last DH frame, or of the URDF tip link.
    pub fn end_effector(&self) -> Point3 {
        Point3::from(self.tip_pos)
    }

    /// The pose of frame `k` as an isometry.
    pub fn isometry(&self, k: usize) -> crate::math::Isometry3 {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.rot[k]);
        crate::math::Isometry3::from_parts(
            nalgebra::Translation3::from(self.pos[k]),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        )
    }
}

/// The frame origins of one configuration (`dof + 1` points): what collision checks and
/// the end effector need, computed without storing rotations.
#[derive(Clone, Copy, Debug)]
pub struct Origins {
    len: usize,
    p: [Point3; MAX_DOF + 1],
}

impl Origins {
    /// Number of origins (`dof + 1`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: the world origin is always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Origin of frame `k`.
    #[inline]
    pub fn origin(&self, k: usize) -> Point3 {
        self.p[k]
    }

    /// The end-effector point.
    pub fn end_effector(&self) -> Point3 {
        self.p[self.len - 1]
    }
}

impl Dh {
    /// The local transform of joint `i` at joint value `qi`: rotation and translation of
    /// frame `i + 1` in frame `i`.
    #[inline]
    fn local_transform(&self, i: usize, qi: Real) -> (Matrix3, Vector3) {
        let j = &self.joints[i];
        let (st, ct) = (qi + j.theta_offset).sin_cos();
        let (ca, sa) = self.cos_sin_alpha(i);
        match self.convention {
            Convention::Modified => (
                Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
                Vector3::new(j.a, -sa * j.d, ca * j.d),
            ),
            Convention::Standard => (
                Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
                Vector3::new(j.a * ct, j.a * st, j.d),
            ),
        }
    }

    /// The translation of frame `i + 1` in frame `i` (no trigonometry in the modified
    /// convention, where it does not depend on the joint angle).
    #[inline]
    fn local_translation(&self, i: usize, qi: Real) -> Vector3 {
        let j = &self.joints[i];
        match self.convention {
            Convention::Modified => {
                let (ca, sa) = self.cos_sin_alpha(i);
                Vector3::new(j.a, -sa * j.d, ca * j.d)
            }
            Convention::Standard => {
                let (st, ct) = (qi + j.theta_offset).sin_cos();
                Vector3::new(j.a * ct, j.a * st, j.d)
            }
        }
    }

    /// The frame origins for `q` (what the collision model needs).
    ///
    /// # Complexity
    /// `O(dof)`, like [`Robot::fk`], without storing rotations.
    pub fn origins(&self, q: &[Real]) -> Origins {
        let n = self.joints.len();
        debug_assert_eq!(q.len(), n);
        let mut out = Origins {
            len: n + 1,
            p: [Point3::origin(); MAX_DOF + 1],
        };
        let mut rot = Matrix3::identity();
        let mut pos = Vector3::zeros();
        for (i, &qi) in q.iter().enumerate().take(n - 1) {
            let (lr, lp) = self.local_transform(i, qi);
            pos += rot * lp;
            rot *= lr;
            out.p[i + 1] = Point3::from(pos);
        }
        // The last frame's rotation is not needed: only its origin.
        pos += rot * self.local_translation(n - 1, q[n - 1]);
        out.p[n] = Point3::from(pos);
        out
    }

    fn fk_into(&self, q: &[Real], out: &mut Frames) {
        let n = self.joints.len();
        debug_assert_eq!(q.len(), n);
        out.len = n + 1;
        out.rot[0] = Matrix3::identity();
        out.pos[0] = Vector3::zeros();
        for (i, &qi) in q.iter().enumerate().take(n) {
            let (local_rot, local_pos) = self.local_transform(i, qi);
            let prev_rot = out.rot[i];
            out.pos[i + 1] = out.pos[i] + prev_rot * local_pos;
            out.rot[i + 1] = prev_rot * local_rot;
        }
        out.tip_rot = out.rot[n];
        out.tip_pos = out.pos[n];
    }
}

impl Robot {
    /// The frame origins for `q`: a DH robot's `dof + 1` frame origins; for a URDF robot
    /// the base, the origins of the links the movable joints drive, and last the tip link's
    /// origin in place of the last joint's link.
    ///
    /// # Complexity
    /// `O(dof)` for a DH robot, `O(links)` for a URDF robot.
    pub fn origins(&self, q: &[Real]) -> Origins {
        match &self.model {
            Model::Dh(dh) => dh.origins(q),
            Model::Tree(_) => {
                let f = self.fk(q);
                let mut out = Origins {
                    len: f.len,
                    p: [Point3::origin(); MAX_DOF + 1],
                };
                for k in 0..f.len {
                    out.p[k] = f.origin(k);
                }
                out.p[f.len - 1] = f.end_effector();
                out
            }
        }
    }

    /// The joint frames for configuration `q` (see the [module documentation](self)).
    ///
    /// `q` must have `dof` entries (not checked against limits: FK is defined everywhere).
    ///
    /// # Complexity
    /// `O(dof)` for a DH robot (one `sin_cos` and one 3x3 product per joint), `O(links)`
    /// for a URDF robot.
    ///
    /// ```
    /// use armplan_core::robot::Robot;
    /// let arm = Robot::pi_5dof();
    /// let f = arm.fk(&[1.11, 1.23, -0.13, -4.07, 0.0]);
    /// let p = f.end_effector();
    /// assert!((p.x - 5.0).abs() < 0.05 && (p.y - 10.0).abs() < 0.05 && (p.z - 20.0).abs() < 0.05);
    /// ```
    pub fn fk(&self, q: &[Real]) -> Frames {
        let mut f = Frames::new();
        self.fk_into(q, &mut f);
        f
    }

    /// As [`Robot::fk`], writing into `out`.
    pub fn fk_into(&self, q: &[Real], out: &mut Frames) {
        match &self.model {
            Model::Dh(dh) => dh.fk_into(q, out),
            Model::Tree(tree) => {
                let n = self.dof();
                let mut poses = Vec::with_capacity(tree.link_count());
                tree.link_poses_into(q, &mut poses);
                out.len = n + 1;
                out.rot[0] = Matrix3::identity();
                out.pos[0] = Vector3::zeros();
                for (k, j) in tree.chain().joints().iter().enumerate() {
                    let p = &poses[j.link];
                    out.rot[k + 1] = p.rotation.to_rotation_matrix().into_inner();
                    out.pos[k + 1] = p.translation.vector;
                }
                let tip = &poses[tree.chain().tip()];
                out.tip_rot = tip.rotation.to_rotation_matrix().into_inner();
                out.tip_pos = tip.translation.vector;
            }
        }
    }

    /// The end-effector point for `q`.
    pub fn end_effector(&self, q: &[Real]) -> Point3 {
        match &self.model {
            Model::Dh(dh) => dh.origins(q).end_effector(),
            Model::Tree(tree) => Point3::from(tree.tip_pose(q).translation.vector),
        }
    }

    /// The world point on joint `j`'s axis and the axis direction, from `frames`.
    pub fn joint_axis(&self, frames: &Frames, j: usize) -> (Point3, Vector3) {
        match &self.model {
            Model::Dh(dh) => {
                let k = match dh.convention {
                    Convention::Modified => j + 1,
                    Convention::Standard => j,
                };
                (frames.origin(k), frames.rotation(k).column(2).into_owned())
            }
            Model::Tree(tree) => {
                let axis = tree.chain().joints()[j].axis;
                (frames.origin(j + 1), frames.rotation(j + 1) * axis)
            }
        }
    }

    /// The 3 x dof positional Jacobian of the end effector at `frames`, column `j` being
    /// `z_j x (p - o_j)` for a revolute joint and `z_j` for a prismatic one; written into
    /// `out[j]`.
    pub fn position_jacobian(&self, frames: &Frames, out: &mut [Vector3]) {
        let p = frames.end_effector();
        for (j, col) in out.iter_mut().enumerate().take(self.dof()) {
            let (o, z) = self.joint_axis(frames, j);
            *col = if self.is_prismatic(j) {
                z
            } else {
                z.cross(&(p - o))
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Joint, ik::PiArm};
    use rand::{RngExt, SeedableRng};
    use std::f64::consts::PI;

    fn near(a: Point3, b: [Real; 3], tol: Real) -> bool {
        (a - Point3::from(b)).norm() <= tol
    }

    #[test]
    fn paper_start_and_goal() {
        let arm = Robot::pi_5dof();
        let s = arm.end_effector(&[1.11, 1.23, -0.13, -4.07, 0.0]);
        let g = arm.end_effector(&[1.57, 1.02, -1.82, -1.82, 0.0]);
        assert!(near(s, [5.0, 10.0, 20.0], 0.05), "{s:?}");
        assert!(near(g, [0.0, 20.0, 0.0], 0.05), "{g:?}");
    }

    #[test]
    fn origins_and_end_effector_match_frames() {
        let arm = Robot::pi_5dof();
        let q = [0.3, 1.0, -0.5, -1.0, 0.7];
        let (f, o) = (arm.fk(&q), arm.origins(&q));
        for k in 0..f.len() {
            assert!((f.origin(k) - o.origin(k)).norm() < 1e-12);
        }
        assert!((arm.end_effector(&q) - f.end_effector()).norm() < 1e-12);
    }

    #[test]
    fn t5_moves_no_origin() {
        let arm = Robot::pi_5dof();
        let a = arm.fk(&[0.3, 1.0, -0.5, -1.0, 0.0]);
        let b = arm.fk(&[0.3, 1.0, -0.5, -1.0, 2.5]);
        for k in 0..a.len() {
            assert!((a.origin(k) - b.origin(k)).norm() < 1e-12);
        }
    }

    #[test]
    fn closed_form_agrees_with_generic_product() {
        let arm = Robot::pi_5dof();
        let pi = PiArm::from_robot(&arm).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..10_000 {
            let q: Vec<Real> = arm
                .limits()
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                .collect();
            let a = arm.end_effector(&q);
            let b = pi.forward(&q);
            assert!((a - b).norm() < 1e-9, "{q:?}: {a:?} vs {b:?}");
        }
    }

    /// A UR5-like standard-DH arm against a pose computed independently by hand: with all
    /// joints zero the UR5 is stretched out along -x (a2, a3 negative) with the wrist
    /// offsets d4, d5, d6 stacked.
    #[test]
    fn standard_convention_ur5_against_hand_computed_pose() {
        let h = PI / 2.0;
        let rows = armplan_testkit::fixtures::UR5_DH;
        let (d1, a2, a3, d4, d5, d6) = (
            rows[0].2, rows[1].1, rows[2].1, rows[3].2, rows[4].2, rows[5].2,
        );
        let joints = rows
            .iter()
            .map(|&(alpha, a, d)| Joint::new(alpha, a, d, -2.0 * PI, 2.0 * PI))
            .collect();
        let ur5 = Robot::new(Convention::Standard, joints, &[0.05]).unwrap();
        // q = 0. Frame 1: Rx(pi/2) at height d1. Frames 2, 3 extend along x by a2, a3.
        // Frame 4: up d4 along frame 3's z (= world -y after Rx(pi/2)), then Rx(pi/2).
        // Frame 5: d5 along frame 4's z (= world z). Frame 6: d6 along frame 5's z (= -y).
        let p = ur5.end_effector(&[0.0; 6]);
        let expected = [a2 + a3, -d4 - d6, d1 - d5];
        assert!(near(p, expected, 1e-12), "{p:?} vs {expected:?}");
        // q1 = pi/2 turns the whole arm about world z: (x, y) -> (-y, x).
        let p = ur5.end_effector(&[h, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let expected = [d4 + d6, a2 + a3, d1 - d5];
        assert!(near(p, expected, 1e-12), "{p:?} vs {expected:?}");
        // q2 = -pi/2 turns frame 2's x axis (about frame 1's z = world -y) from world +x to
        // world -z, so the negative link lengths a2, a3 stack upwards.
        let expected_z = d1 - (a2 + a3);
        let f = ur5.fk(&[0.0, -h, 0.0, 0.0, 0.0, 0.0]);
        assert!(
            near(f.origin(3), [0.0, 0.0, expected_z], 1e-12),
            "{:?}",
            f.origin(3)
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let arm = Robot::pi_5dof();
        let q = [0.4, 1.1, -0.7, -1.3, 0.2];
        let f = arm.fk(&q);
        let mut jac = [Vector3::zeros(); 5];
        arm.position_jacobian(&f, &mut jac);
        for j in 0..5 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += 1e-6;
            qm[j] -= 1e-6;
            let num = (arm.end_effector(&qp) - arm.end_effector(&qm)) / 2e-6;
            assert!(
                (num - jac[j]).norm() < 1e-6,
                "joint {j}: {num:?} vs {:?}",
                jac[j]
            );
        }
    }
}
