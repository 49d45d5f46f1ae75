"""The paper scene's collision model in Python, for the OMPL runs.

The same model as armplan's core: forward kinematics from the exported DH table
(modified convention), the links as capsules between consecutive frame origins (the
first from the world origin), each with its link radius plus the margin, against
axis-aligned boxes. A configuration is valid when every capsule's axis segment stays
farther than its radius from every box. Distances are exact (segment-box distance by
minimising a convex piecewise quadratic), so clearances match the core's to rounding.

Two forms of everything: vectorised over many configurations (numpy; motions, path
checks, lengths) and scalar (plain floats; OMPL's per-state validity callback, where
numpy's per-call overhead would dominate).
"""

import math

import numpy as np


class Arm:
    """The robot and its obstacles, as exported in meta.json's "scene"."""

    def __init__(self, scene):
        if scene["convention"].lower() != "modified":
            raise ValueError("only the modified DH convention is implemented here")
        joints = scene["joints"]
        self.dof = len(joints)
        self.alpha = np.array([j["alpha"] for j in joints])
        self.a = np.array([j["a"] for j in joints])
        self.d = np.array([j["d"] for j in joints])
        self.offset = np.array([j["theta_offset"] for j in joints])
        self.lower = np.array([j["min"] for j in joints])
        self.upper = np.array([j["max"] for j in joints])
        self.ca = np.cos(self.alpha)
        self.sa = np.sin(self.alpha)
        # Per-joint local translation (a, -sin(alpha) d, cos(alpha) d) of frame i+1 in frame i.
        self.local = np.stack([self.a, -self.sa * self.d, self.ca * self.d], axis=1)
        self.inflated = np.array(scene["link_radii"]) + scene["margin"]
        self.boxes = []
        for ob in scene["obstacles"]:
            if ob["type"] != "box" or ob["rotation"] != [1, 0, 0, 0]:
                raise ValueError(f"unsupported obstacle {ob}")
            self.boxes.append((np.array(ob["center"]), np.array(ob["size"]) / 2.0))
        self.trace_step = scene["trace_step"]
        # Plain-float copies for the scalar path.
        self._rows = [
            (float(self.ca[i]), float(self.sa[i]), float(self.a[i]), float(self.d[i]),
             float(self.offset[i]), float(self.inflated[i]))
            for i in range(self.dof)
        ]
        self._boxes = [(tuple(map(float, c)), tuple(map(float, h))) for c, h in self.boxes]
        # Configurations evaluated by valid() and is_valid_one(), for cost accounting.
        self.evaluated = 0

    # ---------------------------------------------------------------- vectorised

    def origins(self, q):
        """Frame origins, shape (K, dof + 1, 3), for configurations q of shape (K, dof)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        k = q.shape[0]
        rot = np.broadcast_to(np.eye(3), (k, 3, 3)).copy()
        pos = np.zeros((k, 3))
        out = np.zeros((k, self.dof + 1, 3))
        local_rot = np.zeros((k, 3, 3))
        for i in range(self.dof):
            theta = q[:, i] + self.offset[i]
            ct, st = np.cos(theta), np.sin(theta)
            ca, sa = self.ca[i], self.sa[i]
            pos = pos + rot @ self.local[i]
            # Rx(alpha) Rz(theta)
            local_rot[:, 0, 0] = ct
            local_rot[:, 0, 1] = -st
            local_rot[:, 1, 0] = ca * st
            local_rot[:, 1, 1] = ca * ct
            local_rot[:, 1, 2] = -sa
            local_rot[:, 2, 0] = sa * st
            local_rot[:, 2, 1] = sa * ct
            local_rot[:, 2, 2] = ca
            rot = rot @ local_rot
            out[:, i + 1] = pos
        return out

    def end_effector(self, q):
        return self.origins(q)[:, -1]

    def clearance(self, q):
        """Smallest (segment-box distance minus inflated radius) per configuration."""
        frames = self.origins(q)
        best = np.full(frames.shape[0], np.inf)
        for i in range(self.dof):
            a, b = frames[:, i], frames[:, i + 1]
            for center, half in self.boxes:
                dist = segment_box_distance(a - center, b - center, half)
                best = np.minimum(best, dist - self.inflated[i])
        return best

    def valid(self, q):
        """Validity per configuration (clearance > 0), with a broad phase: only segments
        whose bounding box grown by the radius meets a box get the exact distance."""
        frames = self.origins(q)
        self.evaluated += frames.shape[0]
        ok = np.ones(frames.shape[0], dtype=bool)
        for i in range(self.dof):
            a, b = frames[:, i], frames[:, i + 1]
            r = self.inflated[i]
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            for center, half in self.boxes:
                near = ok & (lo - center <= half + r).all(axis=1) & (hi - center >= -half - r).all(axis=1)
                if near.any():
                    idx = np.nonzero(near)[0]
                    dist = segment_box_distance(a[idx] - center, b[idx] - center, half)
                    ok[idx[dist <= r]] = False
        return ok

    def motion_valid(self, qa, qb, resolution, norm="l2"):
        """Sampled check of the straight joint motion qa -> qb: the states at
        j / n, j = 1..n, n = ceil(|qb - qa| / resolution) (OMPL's DiscreteMotionValidator
        samples the same states; qa is taken as valid). A coarse pass first, so most
        invalid motions are rejected early."""
        qa = np.asarray(qa, dtype=float)
        dq = np.asarray(qb, dtype=float) - qa
        length = np.linalg.norm(dq) if norm == "l2" else np.max(np.abs(dq))
        n = max(1, math.ceil(length / resolution))
        steps = np.arange(1, n + 1)
        coarse = steps[::16]
        if not self.valid(qa + np.outer(coarse / n, dq)).all():
            return False
        rest = np.setdiff1d(steps, coarse, assume_unique=True)
        return bool(rest.size == 0 or self.valid(qa + np.outer(rest / n, dq)).all())

    def path_valid(self, waypoints, resolution):
        """Dense re-check of a whole path: every waypoint and every segment sampled at
        `resolution` in the largest joint difference."""
        w = np.asarray(waypoints, dtype=float)
        if not self.valid(w).all() or not self.within_limits(w).all():
            return False
        return all(self.motion_valid(w[k], w[k + 1], resolution, norm="max")
                   for k in range(len(w) - 1))

    def within_limits(self, q, tolerance=1e-9):
        q = np.atleast_2d(q)
        return ((q >= self.lower - tolerance) & (q <= self.upper + tolerance)).all(axis=1)

    def path_metrics(self, waypoints):
        """(Cartesian length, joint length, largest joint step) of a waypoint list, with
        the core's definitions: the end-effector trace integrated by chords at joint steps
        of at most trace_step per segment, the sum of L2 joint distances, the largest
        per-joint difference."""
        w = np.asarray(waypoints, dtype=float)
        cart = joint = step = 0.0
        for qa, qb in zip(w[:-1], w[1:]):
            dq = qb - qa
            big = float(np.max(np.abs(dq)))
            n = max(1, math.ceil(big / self.trace_step))
            trace = self.end_effector(qa + np.outer(np.arange(n + 1) / n, dq))
            cart += float(np.linalg.norm(np.diff(trace, axis=0), axis=1).sum())
            joint += float(np.linalg.norm(dq))
            step = max(step, big)
        return cart, joint, step

    # ---------------------------------------------------------------- scalar

    def is_valid_one(self, q):
        """Scalar validity of one configuration (a sequence of floats)."""
        self.evaluated += 1
        # Rotation rows r0..r2 and position p of the current frame, plain floats.
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        px = py = pz = 0.0
        boxes = self._boxes
        for i, (ca, sa, a, d, off, r) in enumerate(self._rows):
            lx, ly, lz = a, -sa * d, ca * d
            nx = px + r00 * lx + r01 * ly + r02 * lz
            ny = py + r10 * lx + r11 * ly + r12 * lz
            nz = pz + r20 * lx + r21 * ly + r22 * lz
            for (cx, cy, cz), (hx, hy, hz) in boxes:
                ax, ay, az = px - cx, py - cy, pz - cz
                bx, by, bz = nx - cx, ny - cy, nz - cz
                # Broad phase: the segment's box grown by r misses the obstacle.
                if (min(ax, bx) > hx + r or max(ax, bx) < -hx - r
                        or min(ay, by) > hy + r or max(ay, by) < -hy - r
                        or min(az, bz) > hz + r or max(az, bz) < -hz - r):
                    continue
                if _segment_box_distance_one(ax, ay, az, bx, by, bz, hx, hy, hz) <= r:
                    return False
            px, py, pz = nx, ny, nz
            if i + 1 < self.dof:
                st, ct = math.sin(q[i] + off), math.cos(q[i] + off)
                # rot = rot @ Rx(alpha) Rz(theta)
                m00, m01, m02 = ct, -st, 0.0
                m10, m11, m12 = ca * st, ca * ct, -sa
                m20, m21, m22 = sa * st, sa * ct, ca
                r00, r01, r02 = (r00 * m00 + r01 * m10 + r02 * m20,
                                 r00 * m01 + r01 * m11 + r02 * m21,
                                 r00 * m02 + r01 * m12 + r02 * m22)
                r10, r11, r12 = (r10 * m00 + r11 * m10 + r12 * m20,
                                 r10 * m01 + r11 * m11 + r12 * m21,
                                 r10 * m02 + r11 * m12 + r12 * m22)
                r20, r21, r22 = (r20 * m00 + r21 * m10 + r22 * m20,
                                 r20 * m01 + r21 * m11 + r22 * m21,
                                 r20 * m02 + r21 * m12 + r22 * m22)
        return True


def segment_box_distance(a, b, half):
    """Exact distances from segments a[k]-b[k] (box coordinates, shape (K, 3)) to the
    box [-half, half]. The squared distance along the segment, sum over axes of
    max(0, |x(t)| - h)^2, is a convex piecewise quadratic in t; its pieces end where a
    coordinate crosses a face plane. On each piece the minimum is the clipped stationary
    point of one quadratic."""
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.concatenate([(-half - a) / d, (half - a) / d], axis=1)
    cross = np.where(np.isfinite(cross), np.clip(cross, 0.0, 1.0), 0.0)
    k = a.shape[0]
    ts = np.sort(np.concatenate([np.zeros((k, 1)), cross, np.ones((k, 1))], axis=1), axis=1)
    t0, t1 = ts[:, :-1], ts[:, 1:]                      # (K, 7) pieces
    mid = 0.5 * (t0 + t1)
    x_mid = a[:, None, :] + mid[..., None] * d[:, None, :]  # (K, 7, 3)
    below = x_mid < -half
    above = x_mid > half
    # On a piece, the excess along an axis is c + e t (zero where inside).
    c = np.where(below, -half - a[:, None, :], np.where(above, a[:, None, :] - half, 0.0))
    e = np.where(below, -d[:, None, :], np.where(above, d[:, None, :], 0.0))
    ee = (e * e).sum(axis=2)
    ce = (c * e).sum(axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(ee > 0.0, -ce / ee, t0)
    t_star = np.clip(t_star, t0, t1)
    g = c + e * t_star[..., None]
    return np.sqrt((g * g).sum(axis=2).min(axis=1))


def _segment_box_distance_one(ax, ay, az, bx, by, bz, hx, hy, hz):
    """Scalar form of segment_box_distance."""
    a = (ax, ay, az)
    dv = (bx - ax, by - ay, bz - az)
    h = (hx, hy, hz)
    ts = [0.0, 1.0]
    for i in range(3):
        if dv[i] != 0.0:
            for face in (-h[i], h[i]):
                t = (face - a[i]) / dv[i]
                if 0.0 < t < 1.0:
                    ts.append(t)
    ts.sort()
    best = math.inf
    for t0, t1 in zip(ts[:-1], ts[1:]):
        m = 0.5 * (t0 + t1)
        cs, es = [], []
        for i in range(3):
            x = a[i] + m * dv[i]
            if x < -h[i]:
                cs.append(-h[i] - a[i])
                es.append(-dv[i])
            elif x > h[i]:
                cs.append(a[i] - h[i])
                es.append(dv[i])
        ee = sum(v * v for v in es)
        t = t0 if ee == 0.0 else min(max(-sum(p * v for p, v in zip(cs, es)) / ee, t0), t1)
        best = min(best, sum((p + v * t) ** 2 for p, v in zip(cs, es)))
    return math.sqrt(best)
