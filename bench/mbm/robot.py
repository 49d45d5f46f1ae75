#!/usr/bin/env python3
"""Sphere-model collision checking for the spherized Panda and UR5 URDFs (robots/).

The model, shared by the scene generator, the OMPL runner and the re-check of armplan's
paths:

- The URDF is parsed with xml.etree: links with their collision spheres, joints with
  origin xyz/rpy (R = Rz(yaw) Ry(pitch) Rx(roll)), axis and limits.
- The chain is the movable joints on the path from the root link to the tip link, base
  to tip (Panda: panda_joint1..7; UR5: the 6 arm joints). Every other joint is held
  fixed (in these files they all are `fixed`).
- Each link hangs rigidly off a *body*: the child link of the last movable joint above
  it, or the root for links before the first one. Spheres are stored in their body's
  frame, so forward kinematics only needs the body frames.
- Obstacles (the armplan wire format): rotated boxes and cylinders, spheres and
  half-spaces, with exact signed point distances.
- A configuration is valid when it is within the joint limits, no sphere (radius +
  margin) reaches into an obstacle, and no two spheres of a checked link pair overlap.
  The margin applies to obstacles only (self-collision uses the plain radii). Link
  pairs that are not checked: links rigidly attached (same body), links joined directly
  by a movable joint, and the SRDF `disable_collisions` pairs. "Joined directly" is taken
  between rigid bodies: a link of the joint's parent body and a link of its child body
  (the links fixed to a link count as that link). Taken between URDF links only, the
  UR5's fts_robotside (fixed to wrist_3_link) would overlap wrist_2_link in every
  configuration (1.3 cm; the SRDF, written for the meshes, does not list that pair).
- Dense re-check of a path: linear joint interpolation with at most `RECHECK_STEP`
  (0.005 rad) per joint between samples; every sample valid.

Two forms: vectorised over many configurations (numpy; sampling, motions, re-checks) and
scalar for one configuration (OMPL's per-state callback, where numpy's per-call overhead
would dominate): plain-float FK, obstacles with a bounding-sphere broad phase, and the
self-collision pairs in a few numpy operations (faster than a Python loop over them).

`python robot.py --selftest` checks the FK against the DH tables of robots/README.md
and the scalar path against the vectorised one.
"""

import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "robots"))
RECHECK_STEP = 0.005  # rad, largest per-joint step of the dense re-check

# Per robot: files, tip link (the frame used for goal regions), the "ready" pose.
ROBOTS = {
    "panda": {
        "urdf": "panda/panda_spherized.urdf",
        "srdf": "panda/panda.srdf",
        "tip": "panda_grasptarget",
        # SRDF group_state "ready".
        "ready": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    },
    "ur5": {
        "urdf": "ur5/ur5_spherized.urdf",
        "srdf": "ur5/ur5.srdf",
        "tip": "tool0",
        # Not the SRDF "home" (arm straight up): a common elbow-up working pose, with
        # the hand pointing down in front of the base (see generate.py).
        # The pan turns it to face +x (the URDF's base yaw is 1.57 + the DH's pi).
        "ready": [-1.87, -1.9, 1.9, -1.57, -1.57, 0.0],
    },
}


# ------------------------------------------------------------------------------ math

def rpy_matrix(roll, pitch, yaw):
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def quat_matrix(q):
    """Rotation matrix of a quaternion [w, x, y, z] (normalised first)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def axis_angle_matrices(axis, theta):
    """Rotations about the unit `axis` by each angle of `theta` (K,): shape (K, 3, 3)."""
    x, y, z = axis
    c, s = np.cos(theta), np.sin(theta)
    t = 1.0 - c
    out = np.empty(theta.shape + (3, 3))
    out[..., 0, 0] = t * x * x + c
    out[..., 0, 1] = t * x * y - s * z
    out[..., 0, 2] = t * x * z + s * y
    out[..., 1, 0] = t * x * y + s * z
    out[..., 1, 1] = t * y * y + c
    out[..., 1, 2] = t * y * z - s * x
    out[..., 2, 0] = t * x * z - s * y
    out[..., 2, 1] = t * y * z + s * x
    out[..., 2, 2] = t * z * z + c
    return out


def _floats(text, default):
    return [float(v) for v in text.split()] if text is not None else list(default)


# ------------------------------------------------------------------------------ URDF

class Urdf:
    """The parsed URDF: links (name -> spheres in the link frame) and joints."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.links = {}
        for link in root.findall("link"):
            spheres = []
            for col in link.findall("collision"):
                geom = col.find("geometry")
                sphere = geom.find("sphere") if geom is not None else None
                if sphere is None:
                    raise ValueError(f"{link.get('name')}: only sphere collisions are supported")
                origin = col.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
                spheres.append((xyz, float(sphere.get("radius"))))
            self.links[link.get("name")] = spheres
        self.joints = []
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
            rpy = _floats(origin.get("rpy") if origin is not None else None, (0, 0, 0))
            axis_el = j.find("axis")
            axis = _floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
            limit = j.find("limit")
            kind = j.get("type")
            lower = upper = 0.0
            if kind == "continuous":
                lower, upper = -math.pi, math.pi
            elif limit is not None:
                lower, upper = float(limit.get("lower", 0)), float(limit.get("upper", 0))
            transform = np.eye(4)
            transform[:3, :3] = rpy_matrix(*rpy)
            transform[:3, 3] = xyz
            self.joints.append({
                "name": j.get("name"), "type": kind,
                "parent": j.find("parent").get("link"), "child": j.find("child").get("link"),
                "origin": transform, "axis": axis, "lower": lower, "upper": upper,
            })
        children = {j["child"] for j in self.joints}
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"expected one root link, got {roots}")
        self.root = roots[0]
        self.parent_joint = {j["child"]: j for j in self.joints}


def parse_srdf_pairs(path):
    """The SRDF's `disable_collisions` link pairs, as frozensets."""
    root = ET.parse(path).getroot()
    return {frozenset((d.get("link1"), d.get("link2"))) for d in root.findall("disable_collisions")}


# ------------------------------------------------------------------------------ obstacles

class Obstacles:
    """The scene's obstacles (armplan wire format), stacked per type for numpy, with a
    bounding sphere per obstacle for the scalar broad phase."""

    def __init__(self, obstacles):
        boxes, cyls, balls, planes = [], [], [], []
        for ob in obstacles:
            t = ob["type"]
            if t == "box":
                rot = quat_matrix(ob.get("rotation", [1, 0, 0, 0]))
                boxes.append((np.array(ob["center"], float), rot, np.array(ob["size"], float) / 2))
            elif t == "cylinder":
                rot = quat_matrix(ob.get("rotation", [1, 0, 0, 0]))
                cyls.append((np.array(ob["center"], float), rot, float(ob["radius"]),
                             float(ob["height"]) / 2))
            elif t == "sphere":
                balls.append((np.array(ob["center"], float), float(ob["radius"])))
            elif t == "halfspace":
                n = np.array(ob["normal"], float)
                planes.append((n / np.linalg.norm(n), float(ob["offset"])))
            else:
                raise ValueError(f"unsupported obstacle type {t!r}")
        self.count = len(obstacles)
        # Vectorised forms: centres (B, 3), rotations (B, 3, 3) (local -> world), extents.
        self.box_c = np.array([b[0] for b in boxes]).reshape(-1, 3)
        self.box_r = np.array([b[1] for b in boxes]).reshape(-1, 3, 3)
        self.box_h = np.array([b[2] for b in boxes]).reshape(-1, 3)
        self.cyl_c = np.array([c[0] for c in cyls]).reshape(-1, 3)
        self.cyl_r = np.array([c[1] for c in cyls]).reshape(-1, 3, 3)
        self.cyl_rad = np.array([c[2] for c in cyls])
        self.cyl_hh = np.array([c[3] for c in cyls])
        self.ball_c = np.array([b[0] for b in balls]).reshape(-1, 3)
        self.ball_rad = np.array([b[1] for b in balls])
        self.plane_n = np.array([p[0] for p in planes]).reshape(-1, 3)
        self.plane_d = np.array([p[1] for p in planes])
        # Scalar forms: (kind, centre tuple, bounding radius, data) per obstacle.
        self.scalar = []
        for c, r, h in boxes:
            self.scalar.append(("box", tuple(c), float(np.linalg.norm(h)),
                                (tuple(map(tuple, r.T)), tuple(h))))
        for c, r, rad, hh in cyls:
            self.scalar.append(("cyl", tuple(c), math.hypot(rad, hh),
                                (tuple(map(tuple, r.T)), rad, hh)))
        for c, rad in balls:
            self.scalar.append(("ball", tuple(c), rad, None))
        self.scalar_planes = [(tuple(n), d) for n, d in planes]

    @staticmethod
    def _local(p, rot, centers):
        """Coordinates of points p (..., 3) in every frame (rot, centers), as three arrays
        (..., B): (R^T (p - c))_i = sum_j R_ji p_j - (R^T c)_i. Per component, since numpy
        reduces slowly over a last axis of length 3."""
        shift = np.einsum("bji,bj->bi", rot, centers)
        px, py, pz = p[..., 0, None], p[..., 1, None], p[..., 2, None]
        return [px * rot[:, 0, i] + py * rot[:, 1, i] + pz * rot[:, 2, i] - shift[:, i]
                for i in range(3)]

    def distance(self, p):
        """Signed distance of points p (..., 3) to the nearest obstacle (inf if none)."""
        p = np.asarray(p, float)
        best = np.full(p.shape[:-1], np.inf)
        if len(self.box_c):
            lx, ly, lz = self._local(p, self.box_r, self.box_c)
            qx = np.abs(lx) - self.box_h[:, 0]
            qy = np.abs(ly) - self.box_h[:, 1]
            qz = np.abs(lz) - self.box_h[:, 2]
            inside = np.minimum(np.maximum(np.maximum(qx, qy), qz), 0.0)
            np.maximum(qx, 0.0, out=qx)
            np.maximum(qy, 0.0, out=qy)
            np.maximum(qz, 0.0, out=qz)
            d = np.sqrt(qx * qx + qy * qy + qz * qz) + inside
            best = np.minimum(best, d.min(axis=-1))
        if len(self.cyl_c):
            lx, ly, lz = self._local(p, self.cyl_r, self.cyl_c)
            dr = np.sqrt(lx * lx + ly * ly) - self.cyl_rad
            dz = np.abs(lz) - self.cyl_hh
            inside = np.minimum(np.maximum(dr, dz), 0.0)
            np.maximum(dr, 0.0, out=dr)
            np.maximum(dz, 0.0, out=dz)
            d = np.sqrt(dr * dr + dz * dz) + inside
            best = np.minimum(best, d.min(axis=-1))
        if len(self.ball_c):
            dx, dy, dz = (p[..., i, None] - self.ball_c[:, i] for i in range(3))
            d = np.sqrt(dx * dx + dy * dy + dz * dz) - self.ball_rad
            best = np.minimum(best, d.min(axis=-1))
        if len(self.plane_n):
            d = p @ self.plane_n.T - self.plane_d
            best = np.minimum(best, d.min(axis=-1))
        return best


def _box_distance_one(px, py, pz, rot_t, h):
    """Signed distance of a point (relative to the box centre) to a box; rot_t holds the
    box's local axes (columns of R) as rows."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rot_t
    qx = abs(a0 * px + a1 * py + a2 * pz) - h[0]
    qy = abs(b0 * px + b1 * py + b2 * pz) - h[1]
    qz = abs(c0 * px + c1 * py + c2 * pz) - h[2]
    if qx <= 0.0 and qy <= 0.0 and qz <= 0.0:
        return max(qx, qy, qz)
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return math.sqrt(ox * ox + oy * oy + oz * oz)


def _cyl_distance_one(px, py, pz, rot_t, rad, hh):
    """Signed distance of a point (relative to the centre) to a cylinder (axis local z)."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rot_t
    lx = a0 * px + a1 * py + a2 * pz
    ly = b0 * px + b1 * py + b2 * pz
    lz = c0 * px + c1 * py + c2 * pz
    dr = math.sqrt(lx * lx + ly * ly) - rad
    dz = abs(lz) - hh
    if dr <= 0.0 and dz <= 0.0:
        return max(dr, dz)
    ox, oz = max(dr, 0.0), max(dz, 0.0)
    return math.sqrt(ox * ox + oz * oz)


# ------------------------------------------------------------------------------ robot

class Robot:
    """The chain, its sphere model and (once set) the scene's obstacles."""

    def __init__(self, name, obstacles=(), margin=0.0):
        spec = ROBOTS[name]
        self.name = name
        self.urdf = Urdf(os.path.join(ROBOTS_DIR, spec["urdf"]))
        self.disabled = parse_srdf_pairs(os.path.join(ROBOTS_DIR, spec["srdf"]))
        self.ready = np.array(spec["ready"], float)
        self.tip_link = spec["tip"]
        self._build_chain()
        self._build_spheres()
        self.set_obstacles(obstacles, margin)

    # -- model construction

    def _path_to(self, link):
        """Joints from the root down to `link`, root first."""
        path = []
        while link != self.urdf.root:
            j = self.urdf.parent_joint[link]
            path.append(j)
            link = j["parent"]
        return path[::-1]

    def _build_chain(self):
        """Movable joints root -> tip, and for every link: its body and the fixed
        transform from the body frame to the link frame."""
        u = self.urdf
        chain = [j for j in self._path_to(self.tip_link) if j["type"] != "fixed"]
        self.joint_names = [j["name"] for j in chain]
        self.dof = len(chain)
        self.lower = np.array([j["lower"] for j in chain])
        self.upper = np.array([j["upper"] for j in chain])
        chain_index = {j["name"]: i for i, j in enumerate(chain)}
        # Body b = 0 is the root; body i + 1 is the child link of chain joint i. For each
        # body i + 1: its parent body and the fixed transform parent body -> joint frame.
        self.body_names = [u.root] + [j["child"] for j in chain]
        self.body_parent = []
        self.body_origin = []
        self.body_axis = []
        self.link_body = {}      # link -> body index
        self.link_offset = {}    # link -> 4x4 body frame -> link frame
        for link in u.links:
            body, offset = 0, np.eye(4)
            for j in self._path_to(link):
                if j["name"] in chain_index:
                    body, offset = chain_index[j["name"]] + 1, np.eye(4)
                else:
                    # Fixed joints (and any movable joint off the chain, held at 0).
                    offset = offset @ j["origin"]
            self.link_body[link] = body
            self.link_offset[link] = offset
        for i, j in enumerate(chain):
            parent_body = self.link_body[j["parent"]]
            self.body_parent.append(parent_body)
            self.body_origin.append(self.link_offset[j["parent"]] @ j["origin"])
            axis = np.array(j["axis"], float)
            self.body_axis.append(axis / np.linalg.norm(axis))
        # Bodies joined directly by a movable joint (its parent's body and its child).
        self.joined_bodies = {frozenset((self.body_parent[i], i + 1)) for i in range(self.dof)}

    def _build_spheres(self):
        """All spheres in body frames, and the checked self-collision sphere pairs."""
        centers, radii, body, owner = [], [], [], []
        for link, spheres in self.urdf.links.items():
            off = self.link_offset[link]
            for xyz, r in spheres:
                centers.append(off[:3, :3] @ np.array(xyz) + off[:3, 3])
                radii.append(r)
                body.append(self.link_body[link])
                owner.append(link)
        self.sphere_local = np.array(centers)
        self.sphere_radius = np.array(radii)
        self.sphere_body = np.array(body)
        self.sphere_link = owner
        links = [l for l in self.urdf.links if self.urdf.links[l]]
        self.checked_link_pairs = []
        for a in range(len(links)):
            for b in range(a + 1, len(links)):
                la, lb = links[a], links[b]
                pair = frozenset((la, lb))
                bodies = frozenset((self.link_body[la], self.link_body[lb]))
                if (len(bodies) == 1 or bodies in self.joined_bodies
                        or pair in self.disabled):
                    continue
                self.checked_link_pairs.append((la, lb))
        checked = {frozenset(p) for p in self.checked_link_pairs}
        ii, jj = [], []
        for i in range(len(owner)):
            for j in range(i + 1, len(owner)):
                if frozenset((owner[i], owner[j])) in checked:
                    ii.append(i)
                    jj.append(j)
        self.self_i = np.array(ii, dtype=int)
        self.self_j = np.array(jj, dtype=int)
        self._self_reach2 = (self.sphere_radius[self.self_i] + self.sphere_radius[self.self_j]) ** 2
        # Scalar forms: per body, its spheres (local centre, radius) and a bounding
        # sphere (centre, radius) in the body frame.
        nb = len(self.body_names)
        self._body_spheres = [[] for _ in range(nb)]
        for c, r, b in zip(self.sphere_local, self.sphere_radius, self.sphere_body):
            self._body_spheres[b].append((float(c[0]), float(c[1]), float(c[2]), float(r)))
        self._body_bound = []
        for b in range(nb):
            sp = self._body_spheres[b]
            if not sp:
                self._body_bound.append(None)
                continue
            cen = np.mean([s[:3] for s in sp], axis=0)
            rad = max(np.linalg.norm(np.array(s[:3]) - cen) + s[3] for s in sp)
            self._body_bound.append((tuple(map(float, cen)), float(rad)))
        # Scalar chain data.
        self._chain = [(p, tuple(map(tuple, o[:3, :3])), tuple(o[:3, 3]), tuple(a))
                       for p, o, a in zip(self.body_parent, self.body_origin, self.body_axis)]
        self._tip_body = self.link_body[self.tip_link]
        self._tip_offset = self.link_offset[self.tip_link]

    def set_obstacles(self, obstacles, margin=0.0):
        self.obstacles = Obstacles(list(obstacles))
        self.margin = float(margin)
        self.evaluated = 0

    # -- vectorised

    def body_frames(self, q):
        """Body rotations (K, NB, 3, 3) and positions (K, NB, 3) in the root frame."""
        q = np.atleast_2d(np.asarray(q, float))
        k = q.shape[0]
        nb = len(self.body_names)
        rot = np.empty((k, nb, 3, 3))
        pos = np.empty((k, nb, 3))
        rot[:, 0] = np.eye(3)
        pos[:, 0] = 0.0
        for i in range(self.dof):
            p = self.body_parent[i]
            o = self.body_origin[i]
            r_joint = rot[:, p] @ o[:3, :3]
            pos[:, i + 1] = pos[:, p] + rot[:, p] @ o[:3, 3]
            rot[:, i + 1] = r_joint @ axis_angle_matrices(self.body_axis[i], q[:, i])
        return rot, pos

    def link_frame(self, q, link):
        """4x4 frames (K, 4, 4) of a link in the root frame."""
        rot, pos = self.body_frames(q)
        b = self.link_body[link]
        off = self.link_offset[link]
        out = np.zeros((rot.shape[0], 4, 4))
        out[:, :3, :3] = rot[:, b] @ off[:3, :3]
        out[:, :3, 3] = pos[:, b] + rot[:, b] @ off[:3, 3]
        out[:, 3, 3] = 1.0
        return out

    def tip(self, q):
        """Tip frames (K, 4, 4) (panda_grasptarget / tool0)."""
        return self.link_frame(q, self.tip_link)

    def spheres(self, q):
        """Sphere centres (K, S, 3) in the root frame."""
        rot, pos = self.body_frames(q)
        b = self.sphere_body
        return (rot[:, b] @ self.sphere_local[:, :, None])[..., 0] + pos[:, b]

    def within_limits(self, q, tolerance=1e-9):
        q = np.atleast_2d(q)
        return ((q >= self.lower - tolerance) & (q <= self.upper + tolerance)).all(axis=1)

    def obstacle_clearance(self, q):
        """Smallest (obstacle distance - radius - margin) over the spheres, per config."""
        c = self.spheres(q)
        d = self.obstacles.distance(c) - self.sphere_radius - self.margin
        return d.min(axis=1)

    def self_clearance(self, q):
        """Smallest (centre distance - radii) over the checked sphere pairs."""
        c = self.spheres(q)
        if not len(self.self_i):
            return np.full(c.shape[0], np.inf)
        d = np.linalg.norm(c[:, self.self_i] - c[:, self.self_j], axis=-1)
        d -= self.sphere_radius[self.self_i] + self.sphere_radius[self.self_j]
        return d.min(axis=1)

    def valid(self, q):
        """Validity per configuration, shape (K,)."""
        q = np.atleast_2d(np.asarray(q, float))
        self.evaluated += q.shape[0]
        c = self.spheres(q)
        ok = self.within_limits(q)
        if self.obstacles.count:
            d = self.obstacles.distance(c) - self.sphere_radius - self.margin
            ok &= (d > 0.0).all(axis=1)
        if len(self.self_i):
            cx, cy, cz = c[..., 0], c[..., 1], c[..., 2]
            dx = cx[:, self.self_i] - cx[:, self.self_j]
            dy = cy[:, self.self_i] - cy[:, self.self_j]
            dz = cz[:, self.self_i] - cz[:, self.self_j]
            ok &= (dx * dx + dy * dy + dz * dz > self._self_reach2).all(axis=1)
        return ok

    def motion_valid(self, qa, qb, resolution, norm="l2", chunk=256):
        """Sampled check of the straight motion qa -> qb: states at j / n, j = 1..n,
        n = ceil(|qb - qa| / resolution) (L2, as OMPL's DiscreteMotionValidator, or
        "max": the largest joint difference). qa is taken as valid. A coarse pass first,
        so most invalid motions are rejected early."""
        qa = np.asarray(qa, float)
        dq = np.asarray(qb, float) - qa
        length = np.linalg.norm(dq) if norm == "l2" else np.max(np.abs(dq))
        n = max(1, math.ceil(length / resolution - 1e-12))
        steps = np.arange(1, n + 1)
        coarse = steps[::16]
        if not self.valid(qa + np.outer(coarse / n, dq)).all():
            return False
        rest = np.setdiff1d(steps, coarse, assume_unique=True)
        for k in range(0, rest.size, chunk):
            part = rest[k:k + chunk]
            if not self.valid(qa + np.outer(part / n, dq)).all():
                return False
        return True

    def path_valid(self, waypoints, step=RECHECK_STEP):
        """Dense re-check: every waypoint valid and every segment sampled with at most
        `step` per joint."""
        w = np.asarray(waypoints, float)
        if w.ndim != 2 or w.shape[1] != self.dof or len(w) < 1:
            return False
        if not self.valid(w).all():
            return False
        return all(self.motion_valid(w[k], w[k + 1], step, norm="max")
                   for k in range(len(w) - 1))

    @staticmethod
    def joint_length(waypoints):
        """Sum of the L2 joint-space distances between consecutive waypoints (rad)."""
        w = np.asarray(waypoints, float)
        return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum()) if len(w) > 1 else 0.0

    # -- scalar

    def is_valid_one(self, q):
        """Scalar validity of one configuration (a sequence of floats): body frames by
        plain-float FK, then per body a bounding-sphere test against each obstacle before
        the exact sphere tests, then the self-collision pairs."""
        self.evaluated += 1
        lower, upper = self.lower, self.upper
        for i in range(self.dof):
            if not (lower[i] - 1e-9 <= q[i] <= upper[i] + 1e-9):
                return False
        # Body frames: rotation as 9 floats (row-major) and position.
        frames = [((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))]
        for i, (parent, o_rot, o_pos, axis) in enumerate(self._chain):
            (r00, r01, r02, r10, r11, r12, r20, r21, r22), (px, py, pz) = frames[parent]
            (o00, o01, o02), (o10, o11, o12), (o20, o21, o22) = o_rot
            ox, oy, oz = o_pos
            px, py, pz = (px + r00 * ox + r01 * oy + r02 * oz,
                          py + r10 * ox + r11 * oy + r12 * oz,
                          pz + r20 * ox + r21 * oy + r22 * oz)
            # m = R_parent @ O_rot
            m00 = r00 * o00 + r01 * o10 + r02 * o20
            m01 = r00 * o01 + r01 * o11 + r02 * o21
            m02 = r00 * o02 + r01 * o12 + r02 * o22
            m10 = r10 * o00 + r11 * o10 + r12 * o20
            m11 = r10 * o01 + r11 * o11 + r12 * o21
            m12 = r10 * o02 + r11 * o12 + r12 * o22
            m20 = r20 * o00 + r21 * o10 + r22 * o20
            m21 = r20 * o01 + r21 * o11 + r22 * o21
            m22 = r20 * o02 + r21 * o12 + r22 * o22
            # joint rotation about the axis (Rodrigues)
            x, y, z = axis
            c, s = math.cos(q[i]), math.sin(q[i])
            t = 1.0 - c
            a00, a01, a02 = t * x * x + c, t * x * y - s * z, t * x * z + s * y
            a10, a11, a12 = t * x * y + s * z, t * y * y + c, t * y * z - s * x
            a20, a21, a22 = t * x * z - s * y, t * y * z + s * x, t * z * z + c
            frames.append(((m00 * a00 + m01 * a10 + m02 * a20, m00 * a01 + m01 * a11 + m02 * a21,
                            m00 * a02 + m01 * a12 + m02 * a22,
                            m10 * a00 + m11 * a10 + m12 * a20, m10 * a01 + m11 * a11 + m12 * a21,
                            m10 * a02 + m11 * a12 + m12 * a22,
                            m20 * a00 + m21 * a10 + m22 * a20, m20 * a01 + m21 * a11 + m22 * a21,
                            m20 * a02 + m21 * a12 + m22 * a22),
                           (px, py, pz)))
        margin = self.margin
        world = [None] * len(frames)  # world sphere centres per body, computed lazily

        def body_world(b):
            if world[b] is None:
                (r00, r01, r02, r10, r11, r12, r20, r21, r22), (px, py, pz) = frames[b]
                world[b] = [(px + r00 * x + r01 * y + r02 * z, py + r10 * x + r11 * y + r12 * z,
                             pz + r20 * x + r21 * y + r22 * z, r)
                            for x, y, z, r in self._body_spheres[b]]
            return world[b]

        bounds = []
        for b, bound in enumerate(self._body_bound):
            if bound is None:
                bounds.append(None)
                continue
            (r00, r01, r02, r10, r11, r12, r20, r21, r22), (px, py, pz) = frames[b]
            (x, y, z), rad = bound
            bounds.append((px + r00 * x + r01 * y + r02 * z, py + r10 * x + r11 * y + r12 * z,
                           pz + r20 * x + r21 * y + r22 * z, rad + margin))
        # Obstacles.
        for b, bb in enumerate(bounds):
            if bb is None:
                continue
            bx, by, bz, brad = bb
            for kind, (cx, cy, cz), orad, data in self.obstacles.scalar:
                dx, dy, dz = bx - cx, by - cy, bz - cz
                reach = brad + orad
                if dx * dx + dy * dy + dz * dz >= reach * reach:
                    continue
                for sx, sy, sz, r in body_world(b):
                    px, py, pz = sx - cx, sy - cy, sz - cz
                    reach = orad + r + margin
                    if px * px + py * py + pz * pz >= reach * reach:
                        continue  # outside the obstacle's bounding sphere
                    if kind == "box":
                        d = _box_distance_one(px, py, pz, data[0], data[1])
                    elif kind == "cyl":
                        d = _cyl_distance_one(px, py, pz, data[0], data[1], data[2])
                    else:
                        d = math.sqrt(px * px + py * py + pz * pz) - orad
                    if d <= r + margin:
                        return False
            for (nx, ny, nz), off in self.obstacles.scalar_planes:
                if nx * bx + ny * by + nz * bz - off >= brad:
                    continue
                for sx, sy, sz, r in body_world(b):
                    if nx * sx + ny * sy + nz * sz - off <= r + margin:
                        return False
        # Self-collision with numpy on the plain-float frames: a few array operations
        # over all checked sphere pairs beat a Python loop over them.
        rot = np.array([f[0] for f in frames]).reshape(-1, 3, 3)[self.sphere_body]
        pos = np.array([f[1] for f in frames])[self.sphere_body]
        c = np.einsum("sij,sj->si", rot, self.sphere_local) + pos
        d = c[self.self_i] - c[self.self_j]
        return bool((np.einsum("pi,pi->p", d, d) > self._self_reach2).all())


# ------------------------------------------------------------------------------ self-test

def _dh_modified(alpha, a, d, theta):
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])


def _dh_standard(alpha, a, d, theta):
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1]])


def _rotz(t):
    m = np.eye(4)
    m[:2, :2] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
    return m


def selftest(n=300, seed=0):
    rng = np.random.default_rng(seed)
    ok = True

    def check(name, cond, detail=""):
        nonlocal ok
        print(f"  {'ok  ' if cond else 'FAIL'} {name} {detail}")
        ok &= bool(cond)

    # Panda: the modified DH table reproduces every panda_link{i} frame.
    panda = Robot("panda")
    check("panda chain", panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)],
          str(panda.joint_names))
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    al = [0, -math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, math.pi / 2]
    q = rng.uniform(panda.lower, panda.upper, size=(n, 7))
    frames = {i: panda.link_frame(q, f"panda_link{i}") for i in range(1, 9)}
    err = 0.0
    for k in range(n):
        t = np.eye(4)
        for i in range(7):
            t = t @ _dh_modified(al[i], a[i], d[i], q[k, i])
            err = max(err, np.abs(t - frames[i + 1][k]).max())
        t = t @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.107], [0, 0, 0, 1]])
        err = max(err, np.abs(t - frames[8][k]).max())
    check("panda FK = modified DH (links 1..8)", err < 1e-9, f"max err {err:.2e}")
    hand = panda.link_frame(q[:5], "panda_hand")
    turned = frames[8][:5] @ _rotz(-math.pi / 4)
    check("panda_hand = flange turned -pi/4", np.abs(hand - turned).max() < 1e-9)
    check("panda spheres", len(panda.sphere_radius) == 59, str(len(panda.sphere_radius)))

    # UR5: the standard DH table reproduces tool0 after the base transform.
    ur5 = Robot("ur5")
    check("ur5 chain", len(ur5.joint_names) == 6, str(ur5.joint_names))
    d = [0.089159, 0, 0, 0.10915, 0.09465, 0.0823]
    a = [0, -0.425, -0.39225, 0, 0, 0]
    al = [math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0]
    q = rng.uniform(ur5.lower, ur5.upper, size=(n, 6))
    tool = ur5.link_frame(q, "tool0")
    base = np.eye(4)
    base[2, 3] = 0.9144
    base = base @ _rotz(1.57) @ _rotz(math.pi)
    err_p = err_r = 0.0
    for k in range(n):
        t = base.copy()
        for i in range(6):
            t = t @ _dh_standard(al[i], a[i], d[i], q[k, i])
        err_p = max(err_p, np.abs(t[:3, 3] - tool[k, :3, 3]).max())
        err_r = max(err_r, np.abs(t[:3, :3] - tool[k, :3, :3]).max())
    # The file writes pi/2 as 1.570796325 (robots/README.md): 1.9e-9 m, 5.4e-9.
    check("ur5 FK tool0 = standard DH", err_p < 1e-8 and err_r < 2e-8,
          f"pos {err_p:.2e} rot {err_r:.2e}")
    check("ur5 spheres", len(ur5.sphere_radius) == 40, str(len(ur5.sphere_radius)))

    # Scalar against vectorised, with obstacles of every kind, and the ready poses.
    scene = [
        {"type": "box", "center": [0.5, 0.1, 0.3], "size": [0.3, 0.2, 0.4],
         "rotation": [0.9238795, 0.0, 0.0, 0.3826834]},
        {"type": "cylinder", "center": [0.3, -0.4, 0.5], "radius": 0.1, "height": 0.5,
         "rotation": [0.9238795, 0.3826834, 0.0, 0.0]},
        {"type": "sphere", "center": [-0.3, 0.3, 0.6], "radius": 0.15},
        {"type": "halfspace", "normal": [0, 0, 1], "offset": -0.3},
    ]
    for robot, lift in ((panda, 0.0), (ur5, 0.9144)):
        check(f"{robot.name} ready pose valid (no obstacles)", robot.valid(robot.ready)[0])
        obs = []
        for ob in scene:
            ob = dict(ob)
            if "center" in ob:
                ob["center"] = [ob["center"][0], ob["center"][1], ob["center"][2] + lift]
            else:
                ob["offset"] += lift
            obs.append(ob)
        for margin in (0.0, 0.02):
            robot.set_obstacles(obs, margin)
            q = rng.uniform(robot.lower, robot.upper, size=(2000, robot.dof))
            vec = robot.valid(q)
            sca = np.array([robot.is_valid_one(list(x)) for x in q])
            check(f"{robot.name} scalar = vectorised (margin {margin})",
                  (vec == sca).all(), f"valid {vec.mean():.2f}, mismatches {(vec != sca).sum()}")
        robot.set_obstacles([])
        free = robot.valid(rng.uniform(robot.lower, robot.upper, size=(2000, robot.dof)))
        print(f"       {robot.name}: {free.mean():.2f} of random configs free of self-collision;"
              f" {len(robot.checked_link_pairs)} link pairs, {len(robot.self_i)} sphere pairs checked")

    # Exact distances: a point against a rotated box and cylinder.
    obs = Obstacles([{"type": "box", "center": [0, 0, 0], "size": [2, 2, 2],
                      "rotation": [math.cos(0.3), 0, 0, math.sin(0.3)]},
                     {"type": "cylinder", "center": [10, 0, 0], "radius": 1, "height": 2}])
    dvals = obs.distance(np.array([[0, 0, 3.0], [0, 0, 0.5], [10, 3, 0], [10, 2, 3]]))
    expect = [2.0, -0.5, 2.0, math.hypot(1, 2)]
    check("point distances", np.allclose(dvals, expect), str(np.round(dvals, 6)))
    return ok


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--selftest", action="store_true", help="run the FK and model checks")
    args = p.parse_args()
    if args.selftest:
        ok = selftest()
        print("selftest:", "passed" if ok else "FAILED")
        sys.exit(0 if ok else 1)
    p.print_help()


if __name__ == "__main__":
    main()
