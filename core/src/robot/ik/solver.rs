//! The one IK seam: [`Solver`] answers "every solution for a point under constraints" and
//! "the solution near a seed" for any robot, analytically for the paper's arm family
//! ([`PiArm`]) and by damped least squares otherwise. Every caller (endpoint resolution,
//! connection, the roadmap's continuation, the service's `/v1/ik`) goes through it, so the
//! analytic-or-numeric choice and the approach-angle grid ([`phi_grid`]) are each written
//! once.

use super::IkError;
use super::analytic::{Branch, Elbow, PiArm, Shoulder};
use super::numeric::{DlsParams, solve_position, solve_position_near_posture};
use crate::math::{Point3, Real};
use crate::robot::{Joints, Robot};
use std::f64::consts::{PI, TAU};

/// The approach-angle grid of `n` angles: `phi_k = -pi + 2 pi k / n`, `k = 0..n`, in that
/// order. The one grid of the crate (roadmap continuation, endpoint resolution, path point
/// optimisation, the service's IK).
///
/// ```
/// let g: Vec<f64> = armplan_core::robot::ik::phi_grid(4).collect();
/// assert_eq!(g, [-std::f64::consts::PI, -std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::FRAC_PI_2]);
/// ```
pub fn phi_grid(n: usize) -> impl Iterator<Item = Real> + Clone {
    (0..n).map(move |k| -PI + TAU * k as Real / n as Real)
}

/// What a Cartesian solution must satisfy besides its point: an approach angle and a
/// branch, each optional (the analytic family only).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Constraints {
    /// Approach angle `t2 + t3 + t4`.
    pub phi: Option<Real>,
    /// Elbow branch.
    pub elbow: Option<Elbow>,
    /// Shoulder branch.
    pub shoulder: Option<Shoulder>,
}

impl Constraints {
    /// Whether nothing is constrained.
    pub fn is_empty(&self) -> bool {
        self.phi.is_none() && self.elbow.is_none() && self.shoulder.is_none()
    }

    /// Whether `branch` satisfies the branch constraints.
    pub fn admits(&self, branch: Branch) -> bool {
        self.elbow.is_none_or(|e| e == branch.elbow)
            && self.shoulder.is_none_or(|s| s == branch.shoulder)
    }
}

/// One IK solution, with its approach angle and branch when the solver is analytic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// The joint vector (within limits).
    pub q: Joints,
    /// Its approach angle (analytic solver only).
    pub phi: Option<Real>,
    /// Its branch (analytic solver only).
    pub branch: Option<Branch>,
}

/// Why constraints cannot be honoured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("phi, elbow and shoulder apply only to robots of the paper's arm family")]
pub struct ConstraintsUnsupported;

/// The IK of one robot: analytic where the arm has a closed form, numerical otherwise.
#[derive(Clone, Debug)]
pub struct Solver {
    robot: Robot,
    analytic: Option<PiArm>,
    roll: Real,
}

impl Solver {
    /// The solver of `robot`: [`PiArm`] when the robot is of the paper's family, damped
    /// least squares otherwise.
    ///
    /// # Complexity
    /// `O(dof)`.
    pub fn new(robot: &Robot) -> Self {
        let analytic = PiArm::from_robot(robot);
        let roll = match &analytic {
            Some(_) => {
                let (lo, hi) = robot.limits()[4];
                0.0f64.clamp(lo, hi)
            }
            None => 0.0,
        };
        Self {
            robot: robot.clone(),
            analytic,
            roll,
        }
    }

    /// The analytic solver, for the algorithms that exist only for the paper's family
    /// (path point optimisation, straightening).
    pub fn analytic(&self) -> Option<&PiArm> {
        self.analytic.as_ref()
    }

    /// Whether [`Self::solve_near`] keeps the seed's own approach angle and branch (the
    /// analytic family), so a solution near a seed lies on the seed's own sheet.
    pub fn keeps_branch(&self) -> bool {
        self.analytic.is_some()
    }

    /// The wrist roll given to analytic solutions made without a seed: 0, brought into
    /// the last joint's limits.
    pub fn default_roll(&self) -> Real {
        self.roll
    }

    /// Checks that `c` can be honoured by this solver.
    ///
    /// # Errors
    /// [`ConstraintsUnsupported`] for a constraint on a robot without the analytic family.
    pub fn check(&self, c: &Constraints) -> Result<(), ConstraintsUnsupported> {
        if self.analytic.is_none() && !c.is_empty() {
            return Err(ConstraintsUnsupported);
        }
        Ok(())
    }

    /// Every solution for `point` under `c`, appended to `out`. Analytic: the given approach
    /// angle, else the [`phi_grid`] of `grid` angles, times the admitted branches
    /// (grid-major, branch-minor), with [`Self::default_roll`]; `seeds` are not used.
    /// Numerical: one damped-least-squares solve from each seed, in order (`grid` is not
    /// used). Duplicates are not removed.
    ///
    /// # Errors
    /// When no solution was found, the last attempt's [`IkError`] ([`IkError::Unreachable`]
    /// when nothing was attempted). Constraints a numerical solver cannot honour are the
    /// caller's to refuse ([`Self::check`]); here they are ignored.
    ///
    /// # Complexity
    /// Analytic `O(grid)`; numerical `O(seeds x DLS iterations x dof^2)`.
    pub fn solutions(
        &self,
        point: Point3,
        c: &Constraints,
        grid: usize,
        seeds: impl IntoIterator<Item = Joints>,
        out: &mut Vec<Solution>,
    ) -> Result<(), IkError> {
        let before = out.len();
        let mut last = IkError::Unreachable;
        match &self.analytic {
            Some(ik) => {
                let single = c.phi.map(|f| vec![f]);
                let phis: Box<dyn Iterator<Item = Real>> = match single {
                    Some(v) => Box::new(v.into_iter()),
                    None => Box::new(phi_grid(grid)),
                };
                for phi in phis {
                    for branch in Branch::ALL.into_iter().filter(|b| c.admits(*b)) {
                        match ik.solve(point, phi, branch, self.roll, None) {
                            Ok(q) => out.push(Solution {
                                q,
                                phi: Some(phi),
                                branch: Some(branch),
                            }),
                            Err(e) => last = e,
                        }
                    }
                }
            }
            None => {
                for seed in seeds {
                    match solve_position(&self.robot, point, &seed, &DlsParams::default()) {
                        Ok(q) => out.push(Solution {
                            q,
                            phi: None,
                            branch: None,
                        }),
                        Err(e) => last = e,
                    }
                }
            }
        }
        if out.len() > before {
            Ok(())
        } else {
            Err(last)
        }
    }

    /// The solution for `point` near `seed`. Analytic: on the seed's own approach angle and
    /// branch (each replaced by `c`'s where given), the seed's wrist roll, each joint the
    /// turn closest to the seed's. Numerical: damped least squares from the seed (`c` is
    /// ignored; see [`Self::check`]).
    ///
    /// # Errors
    /// [`IkError`] when the point is out of reach, a joint out of limits, or the numerical
    /// solver does not converge.
    ///
    /// # Complexity
    /// Analytic `O(1)`; numerical `O(DLS iterations x dof^2)`.
    pub fn solve_near(
        &self,
        point: Point3,
        c: &Constraints,
        seed: &[Real],
    ) -> Result<Joints, IkError> {
        match &self.analytic {
            Some(ik) => {
                let (phi, own) = ik.classify(seed);
                let branch = Branch {
                    elbow: c.elbow.unwrap_or(own.elbow),
                    shoulder: c.shoulder.unwrap_or(own.shoulder),
                };
                ik.solve(point, c.phi.unwrap_or(phi), branch, seed[4], Some(seed))
            }
            None => solve_position(&self.robot, point, seed, &DlsParams::default()),
        }
    }

    /// Damped least squares from `seed`, then along the self-motion manifold towards
    /// `posture` (any robot; the roadmap's continuation for arms without the analytic
    /// family).
    ///
    /// # Errors
    /// [`IkError`] as [`Self::solve_near`].
    pub fn solve_near_posture(
        &self,
        point: Point3,
        seed: &[Real],
        posture: &[Real],
    ) -> Result<Joints, IkError> {
        solve_position_near_posture(&self.robot, point, seed, posture, &DlsParams::default())
    }
}
