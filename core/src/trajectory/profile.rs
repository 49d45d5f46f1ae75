//! Phase-plane integration (Kunz & Stilman, RSS 2012, as in their reference
//! implementation) of one C1 path from rest to rest, and the certification of the result.
//!
//! The state is the path position `s` and speed `sd = ds/dt`. Between knots the path
//! acceleration `u` is constant, so `x = sd^2` is linear in `s` (`dx/ds = 2u`); every
//! interpolation below (clipping at joins, bisection, the meeting of the forward and
//! backward curves) is done in `x`, so each knot lies exactly on the constant-`u` piece it
//! ends. Departures from the reference implementation, each documented where it is made:
//! straight pieces are integrated exactly (one step: the dynamics are constant there),
//! steps on arcs are limited in angle and corrected at their end, backward steps stop at
//! joins as forward steps do, and every loop has a cap.

// Negated comparisons (`!(x > 0.0)`) are deliberate here: they also catch NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::path::{Local, Path};
use super::{ARC_STEP_ANGLE, INTEGRATION_STEP};
use crate::math::Real;

/// Finite-difference and bisection resolution in path position (the reference's `eps`).
const EPS: Real = 1e-6;
/// Scan step (path length) of the velocity-limit-curve switching point search on arcs.
const VEL_SCAN_STEP: Real = 1e-3;
/// Bisection accuracy of a velocity-limit-curve switching point.
const VEL_ACCURACY: Real = 1e-6;
/// The most scan positions per arc.
const MAX_SCAN_PER_ARC: Real = 4096.0;

/// A knot of the phase-plane curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Step {
    pub s: Real,
    pub sd: Real,
}

/// Why the integration failed, and where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Failure {
    pub position: Real,
    pub reason: &'static str,
}

struct SwitchPoint {
    at: Step,
    before: Real,
    after: Real,
    /// For velocity switching points: above the acceleration limit curve just before or
    /// just after (the reference skips those lying before the next acceleration one).
    above_alc: bool,
}

struct Integrator<'a> {
    path: &'a Path,
    vmax: &'a [Real],
    amax: &'a [Real],
    n: usize,
    budget: &'a mut usize,
    acc_points: Vec<SwitchPoint>,
    vel_points: Vec<SwitchPoint>,
}

fn fail<T>(position: Real, reason: &'static str) -> Result<T, Failure> {
    Err(Failure { position, reason })
}

impl<'a> Integrator<'a> {
    fn at(&self, s: Real) -> Local {
        self.path.local(self.path.right(s), s)
    }

    fn at_left(&self, s: Real) -> Local {
        self.path.local(self.path.left(s), s)
    }

    fn tick(&mut self, s: Real) -> Result<(), Failure> {
        if *self.budget == 0 {
            return fail(
                s,
                "the integration ran past its step budget (the trajectory is too long for the integration step)",
            );
        }
        *self.budget -= 1;
        Ok(())
    }

    /// Largest (`max`) or smallest path acceleration at `(s, sd)`: the reference's
    /// `getMinMaxPathAcceleration`.
    fn path_acc(&self, l: &Local, sd: Real, max: bool) -> Real {
        let f = if max { 1.0 } else { -1.0 };
        let x = sd * sd;
        let mut m = Real::MAX;
        for i in 0..self.n {
            if l.t[i] != 0.0 {
                m = m.min(self.amax[i] / l.t[i].abs() - f * l.k[i] * x / l.t[i]);
            }
        }
        f * m
    }

    fn phase_slope(&self, l: &Local, sd: Real, max: bool) -> Real {
        self.path_acc(l, sd, max) / sd
    }

    /// The acceleration limit curve: the largest `sd` with a feasible path acceleration.
    fn alc(&self, l: &Local) -> Real {
        if l.radius.is_infinite() {
            return Real::INFINITY;
        }
        let (t, k, a) = (&l.t, &l.k, self.amax);
        let mut m = Real::INFINITY;
        for i in 0..self.n {
            if t[i] != 0.0 {
                for j in i + 1..self.n {
                    if t[j] != 0.0 {
                        let aij = k[i] / t[i] - k[j] / t[j];
                        if aij != 0.0 {
                            m = m.min(((a[i] / t[i].abs() + a[j] / t[j].abs()) / aij.abs()).sqrt());
                        }
                    }
                }
            } else if k[i] != 0.0 {
                m = m.min((a[i] / k[i].abs()).sqrt());
            }
        }
        m
    }

    fn alc_at(&self, s: Real) -> Real {
        self.alc(&self.at(s))
    }

    fn alc_deriv(&self, s: Real) -> Real {
        (self.alc_at(s + EPS) - self.alc_at(s - EPS)) / (2.0 * EPS)
    }

    /// The velocity limit curve: the largest `sd` within the joint velocity limits.
    fn vlc(&self, l: &Local) -> Real {
        let mut m = Real::MAX;
        for i in 0..self.n {
            m = m.min(self.vmax[i] / l.t[i].abs());
        }
        m
    }

    fn vlc_deriv(&self, l: &Local) -> Real {
        let mut m = Real::MAX;
        let mut c = 0;
        for i in 0..self.n {
            let v = self.vmax[i] / l.t[i].abs();
            if v < m {
                m = v;
                c = i;
            }
        }
        -(self.vmax[c] * l.k[c]) / (l.t[c] * l.t[c].abs())
    }

    /// Time step on segment `seg` at speed `sd`: [`INTEGRATION_STEP`], shortened on arcs so
    /// one step turns at most [`ARC_STEP_ANGLE`].
    /// The corrector of an Euler step from `from = (s, sd)` with path acceleration `u`
    /// (not in the reference): keeps `u` within the feasible interval at both ends of the
    /// step, re-stepping with the clamped value (the state at the end moves with `u`:
    /// twice at most). `inside` keeps an end position within the segment, `euler` makes
    /// the step. Returns the end state and the `u` it used. Forward and backward
    /// integration share it.
    fn correct(
        &self,
        seg: usize,
        from: (Real, Real),
        mut u: Real,
        inside: impl Fn(Real) -> Real,
        euler: impl Fn(Real) -> (Real, Real),
    ) -> (Real, Real, Real) {
        let (mut s, mut sd) = euler(u);
        let l0 = self.path.local(seg, from.0);
        let (lo0, hi0) = (
            self.path_acc(&l0, from.1, false),
            self.path_acc(&l0, from.1, true),
        );
        for _ in 0..2 {
            if !(sd >= 0.0) {
                break;
            }
            let l2 = self.path.local(seg, inside(s));
            let lo = lo0.max(self.path_acc(&l2, sd, false));
            let hi = hi0.min(self.path_acc(&l2, sd, true));
            if !(lo <= hi) {
                break;
            }
            // lo <= hi here, so this is the clamp either integration direction needs.
            let c = u.min(hi).max(lo);
            if c == u {
                break;
            }
            u = c;
            (s, sd) = euler(u);
        }
        (s, sd, u)
    }

    fn time_step(&self, seg: usize, sd: Real) -> Real {
        let l = self.path.local(seg, self.path.starts[seg]);
        if l.radius.is_finite() && sd > 0.0 {
            INTEGRATION_STEP.min(ARC_STEP_ANGLE * l.radius / sd)
        } else {
            INTEGRATION_STEP
        }
    }

    /// The switching points of the path, which depend on the path and limits only (the
    /// reference searches them anew after every forward integration; computing them once
    /// finds the same points).
    fn precompute(&mut self) -> Result<(), Failure> {
        let length = self.path.length();
        let mut acc_points = Vec::new();
        for &(sp, disc) in &self.path.switching {
            self.tick(sp)?;
            if sp > length - EPS {
                break;
            }
            let point = if disc {
                let bl = self.at(sp - EPS);
                let al = self.at(sp + EPS);
                let bv = self.alc(&bl);
                let av = self.alc(&al);
                let v = bv.min(av);
                let before = self.path_acc(&bl, v, false);
                let after = self.path_acc(&al, v, true);
                let ok = (bv > av
                    || self.phase_slope(&bl, v, false) > self.alc_deriv(sp - 2.0 * EPS))
                    && (bv < av || self.phase_slope(&al, v, true) < self.alc_deriv(sp + 2.0 * EPS));
                ok.then_some(SwitchPoint {
                    at: Step { s: sp, sd: v },
                    before,
                    after,
                    above_alc: false,
                })
            } else {
                let v = self.alc_at(sp);
                (self.alc_deriv(sp - EPS) < 0.0 && self.alc_deriv(sp + EPS) > 0.0).then_some(
                    SwitchPoint {
                        at: Step { s: sp, sd: v },
                        before: 0.0,
                        after: 0.0,
                        above_alc: false,
                    },
                )
            };
            // The reference skips acceleration switching points above the velocity limit.
            if let Some(p) = point
                && p.at.sd <= self.vlc(&self.at(sp))
            {
                acc_points.push(p);
            }
        }
        self.acc_points = acc_points;

        // Velocity switching points: where following the velocity limit curve becomes
        // possible again (the minimum phase slope falls to the curve's slope). Straight
        // pieces never block following (curvature 0), so they are probed at their start
        // only; arcs are scanned in steps of VEL_SCAN_STEP (finer on short arcs).
        let mut scan = Vec::new();
        for i in 0..self.path.segments.len() {
            let (a, b) = (self.path.starts[i], self.path.starts[i + 1]);
            scan.push(a);
            if self.path.is_arc(i) {
                let len = b - a;
                let h = VEL_SCAN_STEP.min(len / 8.0).max(len / MAX_SCAN_PER_ARC);
                let mut j = 1.0;
                while a + j * h < b {
                    scan.push(a + j * h);
                    j += 1.0;
                }
            }
        }
        let infeasible = |me: &Self, p: Real| {
            let l = me.at(p);
            me.phase_slope(&l, me.vlc(&l), false) - me.vlc_deriv(&l)
        };
        let mut vel_points = Vec::new();
        let mut started = false;
        let mut prev: Option<Real> = None;
        for &p in &scan {
            self.tick(p)?;
            let g = infeasible(self, p);
            if !started && g >= 0.0 {
                started = true;
            }
            if started && !(g > 0.0) {
                let (mut lo, mut hi) = (prev.unwrap_or(p), p);
                while hi - lo > VEL_ACCURACY {
                    let mid = 0.5 * (lo + hi);
                    if infeasible(self, mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let ll = self.at(lo);
                let lh = self.at(hi);
                let sd = self.vlc(&lh);
                let before = self.path_acc(&ll, self.vlc(&ll), false);
                let after = self.path_acc(&lh, sd, true);
                let above_alc = sd > self.alc_at(hi - EPS) || sd > self.alc_at(hi + EPS);
                if hi > 0.0 && hi < length {
                    vel_points.push(SwitchPoint {
                        at: Step { s: hi, sd },
                        before,
                        after,
                        above_alc,
                    });
                }
                started = false;
            }
            prev = Some(p);
        }
        self.vel_points = vel_points;
        Ok(())
    }

    /// The next switching point after `s` (the reference's `getNextSwitchingPoint`), with
    /// the path accelerations before and after it; `None` at the end of the path.
    fn next_switching_point(&self, s: Real) -> Option<(Step, Real, Real)> {
        let ia = self.acc_points.partition_point(|p| p.at.s <= s);
        let a = self.acc_points.get(ia);
        let a_pos = a.map_or(s, |p| p.at.s);
        let iv = self.vel_points.partition_point(|p| p.at.s <= s);
        let v = self.vel_points[iv..]
            .iter()
            .find(|p| !(p.at.s <= a_pos && p.above_alc));
        let pick = match (a, v) {
            (None, None) => return None,
            (Some(a), None) => a,
            (None, Some(v)) => v,
            (Some(a), Some(v)) => {
                if a.at.s <= v.at.s {
                    a
                } else {
                    v
                }
            }
        };
        Some((pick.at, pick.before, pick.after))
    }

    /// Integrates forward from the last knot with the largest path acceleration until the
    /// end of the path (`Ok(true)`) or a limit curve that cannot be followed (`Ok(false)`).
    fn forward(&mut self, traj: &mut Vec<Step>, mut acc: Real) -> Result<bool, Failure> {
        let length = self.path.length();
        let Step { mut s, mut sd } = *traj.last().expect("non-empty");
        loop {
            self.tick(s)?;
            let (old_s, old_sd) = (s, sd);
            let seg = self.path.right(s);
            let end = self.path.starts[seg + 1];
            let x0 = old_sd * old_sd;
            if !self.path.is_arc(seg) {
                // Straight piece: constant acceleration bound and velocity limit, so the
                // max-acceleration curve is integrated exactly, to the velocity limit or to
                // the end of the piece.
                let l = self.path.local(seg, s);
                let u = self.path_acc(&l, sd, true);
                let v = self.vlc(&l);
                if sd < v && u > 0.0 {
                    let hit = s + (v * v - x0) / (2.0 * u);
                    if hit < end {
                        s = hit;
                        sd = v;
                    } else {
                        s = end;
                        sd = (x0 + 2.0 * u * (end - old_s)).max(0.0).sqrt();
                    }
                } else {
                    s = end;
                    sd = sd.min(v);
                }
            } else {
                let h = self.time_step(seg, old_sd);
                let mut u = acc;
                let euler = |u: Real| {
                    let nsd = old_sd + h * u;
                    (old_s + h * 0.5 * (old_sd + nsd), nsd)
                };
                (s, sd, u) = self.correct(seg, (old_s, old_sd), u, |s| s.min(end), euler);
                if s > end {
                    sd = (x0 + 2.0 * u * (end - old_s)).max(0.0).sqrt();
                    s = end;
                }
            }
            if s >= length {
                traj.push(Step { s: length, sd });
                return Ok(true);
            }
            if !(sd >= 0.0) || !(s > old_s) {
                return fail(
                    s,
                    "the forward integration stalled (negative path velocity)",
                );
            }
            let ln = self.at(s);
            let vn = self.vlc(&ln);
            if sd > vn {
                let lo = self.path.local(seg, old_s);
                if self.phase_slope(&lo, self.vlc(&lo), false) <= self.vlc_deriv(&lo) {
                    sd = vn;
                }
            }
            traj.push(Step { s, sd });
            acc = self.path_acc(&ln, sd, true);
            if sd > self.alc(&ln) || sd > vn {
                // Find the crossing of the limit curve more accurately by bisection.
                let mut after = traj.pop().expect("just pushed");
                let mut before = *traj.last().expect("non-empty");
                let start = before;
                while after.s - before.s > EPS {
                    let mid = 0.5 * (before.s + after.s);
                    let mut msd = (0.5 * (before.sd * before.sd + after.sd * after.sd)).sqrt();
                    let lm = self.at(mid);
                    let vm = self.vlc(&lm);
                    if msd > vm {
                        let lb = self.at(before.s);
                        if self.phase_slope(&lb, self.vlc(&lb), false) <= self.vlc_deriv(&lb) {
                            msd = vm;
                        }
                    }
                    let m = Step { s: mid, sd: msd };
                    if msd > self.alc(&lm) || msd > vm {
                        after = m;
                    } else {
                        before = m;
                    }
                }
                if before.s > start.s {
                    traj.push(before);
                } else {
                    // No progress (a step shorter than the bisection resolution): keep the
                    // crossing, clamped onto the limit curves (the reference goes on from
                    // the overshoot itself).
                    let la = self.at(after.s);
                    before = Step {
                        s: after.s,
                        sd: after.sd.min(self.alc(&la)).min(self.vlc(&la)),
                    };
                    traj.push(before);
                }
                s = before.s;
                sd = before.sd;
                let lb = self.at(s);
                acc = self.path_acc(&lb, sd, true);
                let la = self.at(after.s);
                let next_join = self.path.joins.iter().find(|&&d| d >= old_s);
                if self.alc(&la) < self.vlc(&la) {
                    if next_join.is_some_and(|&d| after.s > d) {
                        return Ok(false);
                    }
                    if self.phase_slope(&lb, sd, true) > self.alc_deriv(s) {
                        return Ok(false);
                    }
                } else if self.phase_slope(&lb, sd, false) > self.vlc_deriv(&lb) {
                    return Ok(false);
                }
            }
        }
    }

    /// Integrates backward from `(s, sd)` with the smallest path acceleration until the
    /// curve meets the forward trajectory `start`, and splices it in there.
    fn backward(
        &mut self,
        start: &mut Vec<Step>,
        mut s: Real,
        mut sd: Real,
        mut acc: Real,
    ) -> Result<(), Failure> {
        if start.len() < 2 {
            return fail(
                s,
                "the backward integration has no forward trajectory to meet",
            );
        }
        let mut i2 = start.len() - 1;
        let mut i1 = i2 - 1;
        if start[i1].s > s {
            return fail(
                s,
                "the backward integration starts behind the forward trajectory",
            );
        }
        let mut back: Vec<Step> = Vec::new();
        let mut slope = 0.0;
        loop {
            self.tick(s)?;
            if i1 == 0 && s < 0.0 {
                break;
            }
            if start[i1].s <= s {
                back.push(Step { s, sd });
                let (fs, fsd) = (s, sd);
                let fx = fsd * fsd;
                let seg = self.path.left(fs);
                let seg_start = self.path.starts[seg];
                let mut u;
                if !self.path.is_arc(seg) {
                    // Straight piece: exact, to its start in one step.
                    let l = self.path.local(seg, fs);
                    u = self.path_acc(&l, fsd, false);
                    s = seg_start;
                    sd = (fx - 2.0 * u * (fs - seg_start)).max(0.0).sqrt();
                } else {
                    let h = self.time_step(seg, fsd);
                    u = acc;
                    let euler = |u: Real| {
                        let nsd = fsd - h * u;
                        (fs - h * 0.5 * (nsd + fsd), nsd)
                    };
                    (s, sd, u) = self.correct(seg, (fs, fsd), u, |s| s.max(seg_start), euler);
                    if s < seg_start && fs > seg_start {
                        sd = (fx - 2.0 * u * (fs - seg_start)).max(0.0).sqrt();
                        s = seg_start;
                    }
                }
                if !(sd >= 0.0) || !(s < fs) {
                    return fail(
                        s,
                        "the backward integration stalled (negative path velocity)",
                    );
                }
                slope = (fx - sd * sd) / (fs - s);
                acc = self.path_acc(&self.at_left(s), sd, false);
            } else {
                if i1 == 0 {
                    break;
                }
                i1 -= 1;
                i2 -= 1;
            }
            // Does the current backward piece meet the forward piece [i1, i2]?
            let (a, b) = (start[i1], start[i2]);
            let (xa, xb) = (a.sd * a.sd, b.sd * b.sd);
            let m = (xb - xa) / (b.s - a.s);
            let x = sd * sd;
            let p = (xa - x + slope * s - m * a.s) / (slope - m);
            let front = back.last().expect("pushed").s;
            if a.s.max(s) - EPS <= p && p <= EPS + b.s.min(front) {
                // The meeting point, on the forward piece where it lies on it (else on the
                // backward piece); knots on either side past it are dropped, so positions
                // stay strictly increasing.
                let xp = if b.s > a.s && p >= a.s && p <= b.s {
                    xa + m * (p - a.s)
                } else {
                    x + slope * (p - s)
                };
                start.truncate(i2);
                while start.len() > 1 && start.last().is_some_and(|k| k.s >= p) {
                    start.pop();
                }
                back.retain(|k| k.s > p);
                start.push(Step {
                    s: p,
                    sd: xp.max(0.0).sqrt(),
                });
                start.extend(back.into_iter().rev());
                return Ok(());
            }
        }
        fail(
            s,
            "the backward integration did not meet the forward trajectory",
        )
    }
}

/// Integrates `path` from rest to rest. `budget` is decremented once per step, probe and
/// bisection; the integration fails when it runs out.
pub(crate) fn integrate(
    path: &Path,
    vmax: &[Real],
    amax: &[Real],
    budget: &mut usize,
) -> Result<Vec<Step>, Failure> {
    let mut it = Integrator {
        path,
        vmax,
        amax,
        n: path.dof,
        budget,
        acc_points: Vec::new(),
        vel_points: Vec::new(),
    };
    it.precompute()?;
    let mut traj = vec![Step { s: 0.0, sd: 0.0 }];
    let mut after = it.path_acc(&it.at(0.0), 0.0, true);
    let max_rounds = 16 + 4 * (it.acc_points.len() + it.vel_points.len());
    let mut rounds = 0;
    loop {
        rounds += 1;
        if rounds > max_rounds {
            return fail(
                traj.last().map_or(0.0, |p| p.s),
                "the integration did not advance past a switching point",
            );
        }
        if it.forward(&mut traj, after)? {
            break;
        }
        let from = traj.last().expect("non-empty").s;
        match it.next_switching_point(from) {
            None => break,
            Some((sp, before, aft)) => {
                it.backward(&mut traj, sp.s, sp.sd, before)?;
                after = aft;
            }
        }
    }
    let length = path.length();
    let before = it.path_acc(&it.at_left(length), 0.0, false);
    it.backward(&mut traj, length, 0.0, before)?;
    Ok(traj)
}

/// A knot of the timed profile: from `t` on, until the next knot, the path position is
/// `s + sd (t' - t) + u (t' - t)^2 / 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Knot {
    pub t: Real,
    pub s: Real,
    pub sd: Real,
    pub u: Real,
}

/// Times the phase-plane knots (strictly increasing `s`, from `(0, 0)` to `(length, 0)`),
/// certifies the joint limits on every interval and slows the profile uniformly by the
/// factor the certificate needs. Returns the knots and that factor (>= 1).
pub(crate) fn time_and_certify(
    path: &Path,
    steps: &[Step],
    vmax: &[Real],
    amax: &[Real],
) -> Result<(Vec<Knot>, Real), Failure> {
    let length = path.length();
    // Clean: strictly increasing positions, exact ends.
    let mut clean: Vec<Step> = Vec::with_capacity(steps.len());
    clean.push(Step { s: 0.0, sd: 0.0 });
    for st in steps {
        if st.s > clean.last().expect("non-empty").s && st.s < length {
            clean.push(Step {
                s: st.s,
                sd: st.sd.max(0.0),
            });
        }
    }
    clean.push(Step { s: length, sd: 0.0 });

    let mut knots = Vec::with_capacity(clean.len());
    let mut t = 0.0;
    for w in clean.windows(2) {
        let (a, b) = (w[0], w[1]);
        let ds = b.s - a.s;
        let vs = a.sd + b.sd;
        if !(vs > 0.0) {
            return fail(a.s, "the profile stops inside the path");
        }
        let u = (b.sd * b.sd - a.sd * a.sd) / (2.0 * ds);
        knots.push(Knot {
            t,
            s: a.s,
            sd: a.sd,
            u,
        });
        t += 2.0 * ds / vs;
    }
    knots.push(Knot {
        t,
        s: length,
        sd: 0.0,
        u: 0.0,
    });
    if !t.is_finite() {
        return fail(length, "the profile's duration is not finite");
    }

    // Certificate: on each interval piece within one segment, bound |v_j| and |a_j|.
    let n = path.dof;
    let mut k: Real = 1.0;
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        let u = a.u;
        let xa = a.sd * a.sd;
        let mut seg = path.right(a.s);
        while seg < path.segments.len() && path.starts[seg] < b.s {
            let lo = a.s.max(path.starts[seg]);
            let hi = b.s.min(path.starts[seg + 1]);
            let x_lo = (xa + 2.0 * u * (lo - a.s)).max(0.0);
            let x_hi = (xa + 2.0 * u * (hi - a.s)).max(0.0);
            let l_lo = path.local(seg, lo);
            let l_hi = path.local(seg, hi);
            let hh = hi - lo;
            let xm = x_lo.max(x_hi);
            for j in 0..n {
                let acc_lo = (u * l_lo.t[j] + x_lo * l_lo.k[j]).abs();
                let acc_hi = (u * l_hi.t[j] + x_hi * l_hi.k[j]).abs();
                let v2_lo = l_lo.t[j] * l_lo.t[j] * x_lo;
                let v2_hi = l_hi.t[j] * l_hi.t[j] * x_hi;
                let mut acc = acc_lo.max(acc_hi);
                let mut v2 = v2_lo.max(v2_hi);
                if let super::path::PathSegment::Arc(arc) = &path.segments[seg] {
                    // Second-derivative bounds on the arc (see the module docs):
                    // |a''| <= (5|u| A + x A / r) / r^2, |(v^2)''| <= 2 x A^2 / r^2 + 8 |u| A^2 / r,
                    // and f <= max(f(lo), f(hi)) + max|f''| h^2 / 8.
                    let r = arc.radius;
                    let amp = arc.x[j].hypot(arc.y[j]);
                    acc += (5.0 * u.abs() * amp + xm * amp / r) / (r * r) * hh * hh / 8.0;
                    v2 +=
                        (2.0 * xm * amp * amp / (r * r) + 8.0 * u.abs() * amp * amp / r) * hh * hh
                            / 8.0;
                }
                k = k.max(v2.sqrt() / vmax[j]).max((acc / amax[j]).sqrt());
            }
            seg += 1;
        }
    }
    if !k.is_finite() {
        return fail(0.0, "the profile's limit certificate is not finite");
    }
    if k > 1.0 {
        for kn in &mut knots {
            kn.t *= k;
            kn.sd /= k;
            kn.u /= k * k;
        }
    }
    Ok((knots, k))
}
