//! Time-optimal path parameterisation: a joint-space path through waypoints, timed to
//! the joints' velocity and acceleration limits, from rest to rest.
//!
//! The method of Kunz and Stilman, "Time-Optimal Trajectory Generation for Path Following
//! with Bounded Acceleration and Velocity" (RSS 2012), as in their reference
//! implementation (github.com/tobiaskunz/trajectories; MoveIt's
//! `time_optimal_trajectory_generation.cpp` is a port):
//!
//! 1. **Path.** The waypoints are joined by straight segments, and each interior corner is
//!    replaced by a circular arc tangent to both segments (a *blend*): its tangent length
//!    is at most half of each adjacent segment, and its distance from the corner at most
//!    `max_deviation`. The path is arc-length parameterised and C1 (continuous
//!    direction). Collinear corners need no blend; a corner that cannot be blended (a
//!    reversal, `max_deviation = 0`, or a blend shorter than [`MIN_BLEND_LENGTH`]) is a
//!    *stop*: the trajectory comes to rest there, and the pieces between stops are
//!    parameterised independently.
//! 2. **Phase plane.** On each piece, the path speed `sd(s)` is integrated forward with
//!    the largest feasible path acceleration and backward, from the switching points
//!    (where the acceleration-derived limit curve or the velocity limit curve must be
//!    left and rejoined, and the joins between segments) and finally from the end, with
//!    the smallest; the curves are spliced where they meet. Time step
//!    [`INTEGRATION_STEP`].
//! 3. **Certificate.** Between knots the path acceleration is constant; the joint
//!    velocities and accelerations are bounded on every interval (exactly on straight
//!    segments; by a second-derivative bound on arcs), and if any bound exceeds a limit
//!    the piece is slowed uniformly (time scaled) by the smallest factor that fixes it
//!    ([`Trajectory::time_scale`], typically within 1e-4 of 1).
//!
//! Guarantees of a returned [`Trajectory`] (rounding aside): at every instant
//! `|v_j| <= velocity[j]` and `|a_j| <= acceleration[j]`; it starts at rest at the first
//! waypoint and ends at rest exactly at the last; every position lies on the blended
//! path ([`Trajectory::path_segments`]), which is within `max_deviation` of the waypoint
//! polyline. It is time-optimal for that path up to the integration's discretisation
//! (and the certificate's slowing). Departures from the reference implementation are
//! listed in the `profile` module's source.
//!
//! ```
//! use armplan_core::trajectory::{Trajectory, TrajectoryOptions};
//! // One joint moving 2 rad, at most 1 rad/s and 1 rad/s^2: accelerate for 1 s, cruise
//! // for 1 s, brake for 1 s.
//! let t = Trajectory::new(&[vec![0.0], vec![2.0]], &[1.0], &[1.0],
//!                         &TrajectoryOptions::default()).unwrap();
//! assert!((t.duration() - 3.0).abs() < 1e-9);
//! assert!((t.position(1.5)[0] - 1.0).abs() < 1e-9);
//! let samples = t.samples();
//! let last = samples.last().unwrap();
//! assert_eq!(last.time, t.duration());
//! assert_eq!(last.positions, vec![2.0]);
//! assert_eq!(last.velocities, vec![0.0]);
//! ```

// Negated comparisons (`!(x > 0.0)`) are deliberate here: they also catch NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod path;
mod profile;

pub use path::{Arc, Line, PathSegment};

use crate::defaults;
use crate::math::{MAX_DOF, Real, Short};
use path::Path;
use profile::Knot;

/// Internal integration time step (seconds) of the phase-plane integration. Smaller
/// comes closer to the time-optimal profile on arcs (straight segments are integrated
/// exactly), at proportionally more steps.
pub const INTEGRATION_STEP: Real = 1e-3;
/// Largest angle (radians) one integration step may turn on an arc: bounds the
/// certificate's slowing (about `0.75 * ARC_STEP_ANGLE^2` relative) and the step count
/// on arcs (about `angle / ARC_STEP_ANGLE` per arc).
pub const ARC_STEP_ANGLE: Real = 0.01;
/// The most output samples (`duration / dt`) a trajectory may have.
pub const MAX_SAMPLES: usize = 1_000_000;
/// The most integration steps (forward, backward, probes and bisections, all pieces
/// together) before the integration fails.
pub const MAX_INTEGRATION_STEPS: usize = 4_000_000;
/// Consecutive waypoints closer than this (L2, radians) are one waypoint (the earlier
/// one is kept, except that the last waypoint is always kept exactly).
pub const DUPLICATE_TOLERANCE: Real = 1e-6;
/// Corners whose unit directions differ by at most this (L2) are straight: no blend.
pub const COLLINEAR_TOLERANCE: Real = 1e-12;
/// A blend shorter than this (arc length, radians) is not made: the trajectory stops at
/// the corner instead. Keeps arcs longer than the integration's finite-difference
/// resolution (1e-6).
pub const MIN_BLEND_LENGTH: Real = 1e-3;
/// The largest accepted velocity or acceleration limit.
pub const MAX_LIMIT: Real = 1e6;
/// The largest accepted absolute waypoint coordinate (radians).
pub const MAX_JOINT_VALUE: Real = 1e4;
/// Smallest accepted sampling step (seconds).
pub const MIN_DT: Real = 1e-4;
/// Largest accepted sampling step (seconds).
pub const MAX_DT: Real = 1.0;

/// Why a trajectory could not be made. `field` names the offending input as it appears
/// on the wire (`velocity[2]`, `waypoints[3][1]`, `dt`, ...); [`TrajectoryError::field`]
/// gives it for every variant that has one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// No waypoints.
    #[error("waypoints is empty; at least one waypoint is needed")]
    NoWaypoints,
    /// The first waypoint has no joints, or more than [`MAX_DOF`].
    #[error("waypoints[0] has {count} joints; between 1 and {max} are supported")]
    Dof {
        /// Joints given.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A waypoint with another number of joints than the first.
    #[error("waypoints[{index}] has {got} joints; expected {expected} (as waypoints[0])")]
    DofMismatch {
        /// Index of the waypoint.
        index: usize,
        /// Joints of the first waypoint.
        expected: usize,
        /// Joints given.
        got: usize,
    },
    /// `velocity` or `acceleration` with another length than the waypoints' joints.
    #[error("{field} has {got} entries; expected {expected} (one per joint)")]
    WrongLength {
        /// `velocity` or `acceleration`.
        field: &'static str,
        /// The waypoints' joints.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A NaN or infinite number.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// The field at fault.
        field: String,
    },
    /// A limit that is zero or negative.
    #[error("{field} = {} must be greater than 0", Short(*value))]
    NotPositive {
        /// The field at fault.
        field: String,
        /// The value given.
        value: Real,
    },
    /// A number outside its accepted range.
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
    /// `duration / dt` above [`MAX_SAMPLES`] (checked on a lower bound of the duration
    /// before integrating, and on the duration after).
    #[error("the trajectory would have {} samples (duration / dt); at most {max} are allowed", Short(*samples))]
    TooManySamples {
        /// `duration / dt` (or its lower bound).
        samples: Real,
        /// The limit.
        max: usize,
    },
    /// The phase-plane integration failed (it never panics or loops without end: every
    /// loop is capped).
    #[error("the time parameterisation failed at path position {} of piece {piece}: {reason}", Short(*position))]
    Integration {
        /// Index of the piece between stops.
        piece: usize,
        /// Arc length along that piece.
        position: Real,
        /// What went wrong.
        reason: &'static str,
    },
}

impl TrajectoryError {
    /// The wire field at fault, where there is one: `waypoints`, `waypoints[i]`,
    /// `waypoints[i][j]`, `velocity`, `velocity[i]`, `acceleration`, `acceleration[i]`,
    /// `dt`, `max_deviation`.
    pub fn field(&self) -> Option<String> {
        match self {
            TrajectoryError::NoWaypoints => Some("waypoints".into()),
            TrajectoryError::Dof { .. } => Some("waypoints[0]".into()),
            TrajectoryError::DofMismatch { index, .. } => Some(format!("waypoints[{index}]")),
            TrajectoryError::WrongLength { field, .. } => Some((*field).into()),
            TrajectoryError::NotFinite { field }
            | TrajectoryError::NotPositive { field, .. }
            | TrajectoryError::OutOfRange { field, .. } => Some(field.clone()),
            TrajectoryError::TooManySamples { .. } => Some("dt".into()),
            TrajectoryError::Integration { .. } => None,
        }
    }
}

/// Options of [`Trajectory::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryOptions {
    /// Largest distance (L2, joint space, radians) of a blend from its corner, finite and
    /// `>= 0`; `0` stops at every corner that is not straight.
    pub max_deviation: Real,
    /// Sampling step (seconds) of [`Trajectory::samples`], in `[MIN_DT, MAX_DT]`.
    pub dt: Real,
}

impl Default for TrajectoryOptions {
    /// [`defaults::TRAJECTORY_MAX_DEVIATION`] and [`defaults::TRAJECTORY_DT`].
    fn default() -> Self {
        TrajectoryOptions {
            max_deviation: defaults::TRAJECTORY_MAX_DEVIATION,
            dt: defaults::TRAJECTORY_DT,
        }
    }
}

/// One sample of a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Seconds from the start.
    pub time: Real,
    /// Joint positions (radians).
    pub positions: Vec<Real>,
    /// Joint velocities (radians per second).
    pub velocities: Vec<Real>,
    /// Joint accelerations (radians per second squared).
    pub accelerations: Vec<Real>,
}

/// A piece between stops: its path and its timed profile (times from the piece's start).
#[derive(Clone, Debug)]
struct Piece {
    path: Path,
    t0: Real,
    knots: Vec<Knot>,
}

/// A time-parameterised path: see the module documentation for what is guaranteed.
#[derive(Clone, Debug)]
pub struct Trajectory {
    dof: usize,
    first: Vec<Real>,
    last: Vec<Real>,
    pieces: Vec<Piece>,
    duration: Real,
    dt: Real,
    time_scale: Real,
    fallbacks: usize,
}

fn check_finite(field: impl FnOnce() -> String, v: Real) -> Result<(), TrajectoryError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(TrajectoryError::NotFinite { field: field() })
    }
}

fn check_limits(field: &'static str, v: &[Real], dof: usize) -> Result<(), TrajectoryError> {
    if v.len() != dof {
        return Err(TrajectoryError::WrongLength {
            field,
            expected: dof,
            got: v.len(),
        });
    }
    for (i, &x) in v.iter().enumerate() {
        check_finite(|| format!("{field}[{i}]"), x)?;
        if x <= 0.0 {
            return Err(TrajectoryError::NotPositive {
                field: format!("{field}[{i}]"),
                value: x,
            });
        }
        if x > MAX_LIMIT {
            return Err(TrajectoryError::OutOfRange {
                field: format!("{field}[{i}]"),
                value: x,
                low: 0.0,
                high: MAX_LIMIT,
            });
        }
    }
    Ok(())
}

fn check_dt(dt: Real) -> Result<(), TrajectoryError> {
    check_finite(|| "dt".into(), dt)?;
    if !(MIN_DT..=MAX_DT).contains(&dt) {
        return Err(TrajectoryError::OutOfRange {
            field: "dt".into(),
            value: dt,
            low: MIN_DT,
            high: MAX_DT,
        });
    }
    Ok(())
}

fn check_samples(duration: Real, dt: Real) -> Result<(), TrajectoryError> {
    let samples = duration / dt;
    if !(samples <= MAX_SAMPLES as Real) {
        return Err(TrajectoryError::TooManySamples {
            samples,
            max: MAX_SAMPLES,
        });
    }
    Ok(())
}

impl Trajectory {
    /// Parameterises the path through `waypoints` (each a joint vector, 1 to [`MAX_DOF`]
    /// joints, all of the same length; at least one) to the per-joint `velocity` and
    /// `acceleration` limits (each in `(0, MAX_LIMIT]`), blended with
    /// `options.max_deviation`, from rest at the first waypoint to rest at the last.
    ///
    /// Consecutive waypoints within [`DUPLICATE_TOLERANCE`] are merged; a single
    /// (merged) waypoint gives a trajectory of duration 0.
    ///
    /// # Errors
    /// [`TrajectoryError`]: an input out of its range (checked in the order waypoints,
    /// limits, `dt`, `max_deviation`), `duration / dt > MAX_SAMPLES`, or a failed
    /// integration (including one needing more than [`MAX_INTEGRATION_STEPS`]).
    ///
    /// # Complexity
    /// O(waypoints * dof) for the path, plus one step per [`INTEGRATION_STEP`] (or
    /// [`ARC_STEP_ANGLE`]) spent on arcs, times O(dof^2); straight segments cost O(dof)
    /// each. A 20-waypoint 6-dof path takes well under a millisecond
    /// (`benches/trajectory.rs`).
    ///
    /// ```
    /// use armplan_core::trajectory::{Trajectory, TrajectoryError, TrajectoryOptions};
    /// let wp = [vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
    /// let opts = TrajectoryOptions { max_deviation: 0.05, dt: 0.01 };
    /// let t = Trajectory::new(&wp, &[1.0, 1.0], &[2.0, 2.0], &opts).unwrap();
    /// // A blended corner is faster than stopping there (2 x (1 s + 0.5 s)).
    /// assert!(t.duration() < 3.0);
    /// let err = Trajectory::new(&wp, &[1.0, 0.0], &[2.0, 2.0], &opts).unwrap_err();
    /// assert_eq!(err.field().as_deref(), Some("velocity[1]"));
    /// assert!(matches!(err, TrajectoryError::NotPositive { .. }));
    /// ```
    pub fn new<W: AsRef<[Real]>>(
        waypoints: &[W],
        velocity: &[Real],
        acceleration: &[Real],
        options: &TrajectoryOptions,
    ) -> Result<Trajectory, TrajectoryError> {
        let first = waypoints
            .first()
            .ok_or(TrajectoryError::NoWaypoints)?
            .as_ref();
        let dof = first.len();
        if dof == 0 || dof > MAX_DOF {
            return Err(TrajectoryError::Dof {
                count: dof,
                max: MAX_DOF,
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            let w = w.as_ref();
            if w.len() != dof {
                return Err(TrajectoryError::DofMismatch {
                    index: i,
                    expected: dof,
                    got: w.len(),
                });
            }
            for (j, &v) in w.iter().enumerate() {
                check_finite(|| format!("waypoints[{i}][{j}]"), v)?;
                if v.abs() > MAX_JOINT_VALUE {
                    return Err(TrajectoryError::OutOfRange {
                        field: format!("waypoints[{i}][{j}]"),
                        value: v,
                        low: -MAX_JOINT_VALUE,
                        high: MAX_JOINT_VALUE,
                    });
                }
            }
        }
        check_limits("velocity", velocity, dof)?;
        check_limits("acceleration", acceleration, dof)?;
        check_dt(options.dt)?;
        check_finite(|| "max_deviation".into(), options.max_deviation)?;
        if options.max_deviation < 0.0 {
            return Err(TrajectoryError::OutOfRange {
                field: "max_deviation".into(),
                value: options.max_deviation,
                low: 0.0,
                high: Real::MAX,
            });
        }

        // Merge consecutive duplicates, keeping the last waypoint exactly.
        let mut clean: Vec<Vec<Real>> = vec![first.to_vec()];
        for w in waypoints[1..].iter().map(|w| w.as_ref()) {
            if path::dist(clean.last().expect("non-empty"), w) >= DUPLICATE_TOLERANCE {
                clean.push(w.to_vec());
            }
        }
        let last = waypoints[waypoints.len() - 1].as_ref().to_vec();
        if clean.len() > 1 {
            *clean.last_mut().expect("non-empty") = last.clone();
        } else if path::dist(&clean[0], &last) > 0.0 {
            clean.push(last.clone());
        }

        let paths = if clean.len() > 1 {
            path::build(
                &clean,
                options.max_deviation,
                COLLINEAR_TOLERANCE,
                MIN_BLEND_LENGTH,
            )
        } else {
            Vec::new()
        };

        // A lower bound of the duration (each joint's net travel per piece at its speed
        // limit) refuses hopeless sample counts before integrating.
        let lower: Real = paths
            .iter()
            .map(|(p, _, _)| {
                let a = segment_start(&p.segments[0]);
                let b = segment_end(&p.segments[p.segments.len() - 1]);
                (0..dof)
                    .map(|j| (b[j] - a[j]).abs() / velocity[j])
                    .fold(0.0, Real::max)
            })
            .sum();
        check_samples(lower, options.dt)?;

        let mut budget = MAX_INTEGRATION_STEPS;
        let mut pieces = Vec::with_capacity(paths.len());
        let mut t0 = 0.0;
        let mut time_scale: Real = 1.0;
        let mut fallbacks = 0;
        for (p, from, to) in paths {
            let index = pieces.len();
            match time_piece(&p, velocity, acceleration, &mut budget) {
                Ok((knots, k)) => {
                    time_scale = time_scale.max(k);
                    let d = knots.last().map_or(0.0, |kn| kn.t);
                    pieces.push(Piece { path: p, t0, knots });
                    t0 += d;
                }
                Err(f) if p.segments.len() > 1 => {
                    // Fallback: this piece's corners become stops (straight pieces are
                    // integrated exactly, so this does not fail for want of accuracy).
                    fallbacks += 1;
                    let straight = path::build(
                        &clean[from..=to],
                        0.0,
                        COLLINEAR_TOLERANCE,
                        MIN_BLEND_LENGTH,
                    );
                    for (q, _, _) in straight {
                        let index = pieces.len();
                        let (knots, k) = time_piece(&q, velocity, acceleration, &mut budget)
                            .map_err(|g| integration_error(index, g))?;
                        time_scale = time_scale.max(k);
                        let d = knots.last().map_or(0.0, |kn| kn.t);
                        pieces.push(Piece { path: q, t0, knots });
                        t0 += d;
                    }
                    let _ = f;
                }
                Err(f) => return Err(integration_error(index, f)),
            }
        }
        check_samples(t0, options.dt)?;
        Ok(Trajectory {
            dof,
            first: first.to_vec(),
            last,
            pieces,
            duration: t0,
            dt: options.dt,
            time_scale,
            fallbacks,
        })
    }

    /// Total time (seconds) from the first waypoint to the last.
    pub fn duration(&self) -> Real {
        self.duration
    }

    /// Joints per waypoint.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The sampling step given in the options.
    pub fn dt(&self) -> Real {
        self.dt
    }

    /// The largest factor (>= 1) by which the limit certificate slowed a piece of the
    /// integrated profile (1: not slowed, or by rounding only).
    pub fn time_scale(&self) -> Real {
        self.time_scale
    }

    /// How many pieces between stops failed to integrate with their blends and were
    /// parameterised stopping at each of their corners instead (0 normally; the path
    /// [`Trajectory::path_segments`] gives is the one followed either way).
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// Position, velocity and acceleration at time `t` into the three buffers (each at
    /// least `dof` long). `t` is clamped to `[0, duration]` (NaN is taken as 0); after the
    /// end, and before the start, the trajectory is at rest (zero velocity and
    /// acceleration); at `t = duration` too. Accelerations are right-continuous in `t`.
    fn state(&self, t: Real, q: &mut [Real], v: &mut [Real], a: &mut [Real]) {
        let n = self.dof;
        let t = if t.is_nan() { 0.0 } else { t };
        let rest = |q: &mut [Real], v: &mut [Real], a: &mut [Real], at: &[Real]| {
            q[..n].copy_from_slice(at);
            v[..n].iter_mut().for_each(|x| *x = 0.0);
            a[..n].iter_mut().for_each(|x| *x = 0.0);
        };
        if self.pieces.is_empty() || t < 0.0 {
            return rest(q, v, a, &self.first);
        }
        if t >= self.duration {
            return rest(q, v, a, &self.last);
        }
        let pi = self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1);
        let piece = &self.pieces[pi];
        let tau = t - piece.t0;
        let ks = &piece.knots;
        let i = ks
            .partition_point(|k| k.t <= tau)
            .saturating_sub(1)
            .min(ks.len() - 2);
        let (k0, k1) = (ks[i], ks[i + 1]);
        let dt = (tau - k0.t).max(0.0);
        let s = (k0.s + k0.sd * dt + 0.5 * k0.u * dt * dt).clamp(k0.s, k1.s);
        let sd = (k0.sd + k0.u * dt).max(0.0);
        let path = &piece.path;
        let mut seg = path.right(s);
        if seg > 0 && path.starts[seg] >= k1.s {
            seg -= 1;
        }
        path.config(seg, s, q);
        let l = path.local(seg, s);
        for j in 0..n {
            v[j] = l.t[j] * sd;
            a[j] = l.t[j] * k0.u + l.k[j] * sd * sd;
        }
    }

    /// The joint positions at time `t` (clamped to `[0, duration]`). O(log knots + dof).
    pub fn position(&self, t: Real) -> Vec<Real> {
        let p = self.point(t);
        p.positions
    }

    /// The joint velocities at time `t` (zero outside `(0, duration)`). O(log knots + dof).
    pub fn velocity(&self, t: Real) -> Vec<Real> {
        self.point(t).velocities
    }

    /// The joint accelerations at time `t` (right-continuous; zero before 0 and from
    /// `duration` on). O(log knots + dof).
    pub fn acceleration(&self, t: Real) -> Vec<Real> {
        self.point(t).accelerations
    }

    /// Position, velocity and acceleration at time `t`, as one [`Point`].
    pub fn point(&self, t: Real) -> Point {
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        let mut a = [0.0; MAX_DOF];
        self.state(t, &mut q, &mut v, &mut a);
        let n = self.dof;
        Point {
            time: t,
            positions: q[..n].to_vec(),
            velocities: v[..n].to_vec(),
            accelerations: a[..n].to_vec(),
        }
    }

    /// Samples every `dt` seconds: times `0, dt, 2 dt, ...` below `duration`, then one
    /// point exactly at `duration` (the last waypoint, at rest, zero acceleration). The
    /// first point is the first waypoint at rest. A zero-duration trajectory gives one
    /// point.
    ///
    /// # Errors
    /// `dt` not finite or outside `[MIN_DT, MAX_DT]`, or `duration / dt > MAX_SAMPLES`.
    ///
    /// # Complexity
    /// O(samples * (dof + log knots)).
    ///
    /// ```
    /// use armplan_core::trajectory::{Trajectory, TrajectoryOptions};
    /// let t = Trajectory::new(&[[0.0], [1.0]], &[1.0], &[1.0], &TrajectoryOptions::default()).unwrap();
    /// let s = t.sample(0.5).unwrap();
    /// assert_eq!(s.len(), 5); // 0, 0.5, 1, 1.5 and the end at 2 s.
    /// assert!(t.sample(0.0).is_err());
    /// ```
    pub fn sample(&self, dt: Real) -> Result<Vec<Point>, TrajectoryError> {
        check_dt(dt)?;
        check_samples(self.duration, dt)?;
        Ok(self.sample_unchecked(dt))
    }

    /// [`Trajectory::sample`] with the `dt` of the options (already checked, so it cannot
    /// fail).
    pub fn samples(&self) -> Vec<Point> {
        self.sample_unchecked(self.dt)
    }

    fn sample_unchecked(&self, dt: Real) -> Vec<Point> {
        let steps = (self.duration / dt).floor() as usize;
        let mut out = Vec::with_capacity(steps + 2);
        for i in 0..=steps {
            let t = i as Real * dt;
            // Leave the end to the exact last point (a sample within 1e-9 s of it too).
            if t >= self.duration - 1e-9 * dt.min(1.0) && i > 0 {
                break;
            }
            out.push(self.point(t));
        }
        let mut end = self.point(self.duration);
        end.time = self.duration;
        if out.is_empty() || self.duration > 0.0 {
            out.push(end);
        }
        out
    }

    /// The blended path the trajectory follows, from the first waypoint to the last:
    /// straight [`Line`]s and circular [`Arc`]s in order, each starting where the previous
    /// one ends (to rounding). Empty for a zero-duration trajectory. O(segments * dof).
    pub fn path_segments(&self) -> Vec<PathSegment> {
        self.pieces
            .iter()
            .flat_map(|p| p.path.segments.iter().cloned())
            .collect()
    }

    /// For each arc of [`Trajectory::path_segments`], in order, the largest distance
    /// between the arc and its chord polyline of `pieces` equal pieces
    /// ([`Arc::chord_deviation`]): a collision checker that certifies that polyline with
    /// this extra clearance certifies the arc. O(arcs).
    ///
    /// ```
    /// use armplan_core::trajectory::{PathSegment, Trajectory, TrajectoryOptions};
    /// let wp = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    /// let t = Trajectory::new(&wp, &[1.0; 2], &[1.0; 2], &TrajectoryOptions::default()).unwrap();
    /// let dev = t.arc_chord_deviations(4);
    /// assert_eq!(dev.len(), 1);
    /// let PathSegment::Arc(arc) = &t.path_segments()[1] else { panic!() };
    /// assert_eq!(dev[0], arc.chord_deviation(4));
    /// assert!(dev[0] < 0.01);
    /// ```
    pub fn arc_chord_deviations(&self, pieces: usize) -> Vec<Real> {
        self.pieces
            .iter()
            .flat_map(|p| p.path.segments.iter())
            .filter_map(|s| match s {
                PathSegment::Arc(a) => Some(a.chord_deviation(pieces)),
                PathSegment::Line(_) => None,
            })
            .collect()
    }
}

fn integration_error(piece: usize, f: profile::Failure) -> TrajectoryError {
    TrajectoryError::Integration {
        piece,
        position: f.position,
        reason: f.reason,
    }
}

fn time_piece(
    p: &Path,
    velocity: &[Real],
    acceleration: &[Real],
    budget: &mut usize,
) -> Result<(Vec<Knot>, Real), profile::Failure> {
    let steps = profile::integrate(p, velocity, acceleration, budget)?;
    profile::time_and_certify(p, &steps, velocity, acceleration)
}

fn segment_start(s: &PathSegment) -> Vec<Real> {
    match s {
        PathSegment::Line(l) => l.start.clone(),
        PathSegment::Arc(a) => a.point(0.0),
    }
}

fn segment_end(s: &PathSegment) -> Vec<Real> {
    match s {
        PathSegment::Line(l) => l.end.clone(),
        PathSegment::Arc(a) => a.point(a.angle),
    }
}

#[cfg(test)]
mod tests;
