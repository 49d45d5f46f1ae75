#!/usr/bin/env python3
"""Seeded MotionBenchMaker-style problems for the spherized Panda and UR5.

    python generate.py --robot panda --family table_pick --count 10 --seed 1 --out DIR

writes DIR/<robot>_<family>_<NN>.json, one problem each:

    {"scene": <armplan scene JSON>, "start": [...], "goal": [...], "family": ...,
     "robot": ..., "seed": ..., "index": ..., "direct_valid": bool, "goal_tip": [...]}

Every problem is its own scene: the family's fixed structure (table, box, shelf, cage)
perturbed in position (a few cm) and yaw, plus randomly sized boxes and cylinders (3-15
cm, random yaw), 7-21 obstacles in all. Coordinates are in the robot's root frame: the
Panda's panda_link0, the UR5's offset_link, whose base_link is at z = 0.9144 (scenes are
placed relative to that base). x is "in front of the arm".

Start: the robot's ready pose (robots: Panda SRDF "ready"; UR5 an elbow-up pose facing
+x) with Gaussian noise (0.1 rad per joint), valid in the scene. Goal: uniform joint
samples kept when the tip (panda_grasptarget / tool0) lies in the family's target
region, the tip's approach axis (its z) is within 60 degrees of the family's approach
direction, and the configuration is valid. All deterministic in (seed, robot, family,
index). Families and choices: README.md.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

from robot import Robot

FAMILIES = ["table_pick", "table_under_pick", "box", "bookshelf_small", "bookshelf_tall",
            "bookshelf_thin", "cage"]
BASE_Z = {"panda": 0.0, "ur5": 0.9144}  # the arm's base in the scene frame
DOWN, FORWARD = (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)


def yaw_quat(yaw):
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


class Scene:
    """Obstacles being placed, in the arm's base frame (z lifted to the root frame when
    written), with a structure transform (x, y, yaw) for composite objects."""

    def __init__(self, base_z):
        self.base_z = base_z
        self.obstacles = []

    def _place(self, frame, local):
        x0, y0, yaw = frame
        c, s = math.cos(yaw), math.sin(yaw)
        return [x0 + c * local[0] - s * local[1], y0 + s * local[0] + c * local[1],
                local[2] + self.base_z]

    def box(self, frame, center, size, yaw=0.0):
        self.obstacles.append({"type": "box", "center": self._place(frame, center),
                               "size": [float(v) for v in size],
                               "rotation": yaw_quat(frame[2] + yaw)})

    def cylinder(self, frame, center, radius, height, yaw=0.0):
        self.obstacles.append({"type": "cylinder", "center": self._place(frame, center),
                               "radius": float(radius), "height": float(height),
                               "rotation": yaw_quat(frame[2] + yaw)})


def scatter(rng, scene, frame, count, x_range, y_range, z_surface, max_height=0.15,
            gap=0.02, tries=200):
    """`count` boxes and cylinders (sizes 3-15 cm, random yaw) standing on the plane
    z = z_surface (structure frame), their footprints apart by `gap`."""
    placed = []
    for _ in range(count):
        for _ in range(tries):
            if rng.random() < 0.5:
                sx, sy = rng.uniform(0.03, 0.15, size=2)
                foot = 0.5 * math.hypot(sx, sy)
                kind = ("box", sx, sy)
            else:
                radius = rng.uniform(0.015, 0.05)
                foot = radius
                kind = ("cyl", radius)
            x = rng.uniform(x_range[0] + foot, x_range[1] - foot)
            y = rng.uniform(y_range[0] + foot, y_range[1] - foot)
            if all(math.hypot(x - px, y - py) > foot + pf + gap for px, py, pf in placed):
                break
        else:
            continue  # no room: fewer objects
        h = rng.uniform(0.05, max_height)
        yaw = rng.uniform(-math.pi, math.pi)
        if kind[0] == "box":
            scene.box(frame, [x, y, z_surface + h / 2], [kind[1], kind[2], h], yaw)
        else:
            scene.cylinder(frame, [x, y, z_surface + h / 2], kind[1], h, yaw)
        placed.append((x, y, foot))


def jitter(rng, x, y, yaw_amp=0.15, pos_amp=0.03):
    return (x + rng.uniform(-pos_amp, pos_amp), y + rng.uniform(-pos_amp, pos_amp),
            rng.uniform(-yaw_amp, yaw_amp))


# ------------------------------------------------------------------------------ families
# Each returns (scene, region) where region = (frame, lo, hi, approach): the target box
# [lo, hi] in the structure frame (base-relative z) and the approach direction.

def table(rng, scene, frame, top_z, size=(0.5, 0.9), leg=0.5):
    """A table top whose upper surface is at top_z, with four legs."""
    t = 0.04
    scene.box(frame, [0.0, 0.0, top_z - t / 2], [size[0], size[1], t])
    for sx in (-1, 1):
        for sy in (-1, 1):
            scene.box(frame, [sx * (size[0] / 2 - 0.03), sy * (size[1] / 2 - 0.03),
                              top_z - t - leg / 2], [0.04, 0.04, leg])


def family_table_pick(rng, scene):
    frame = jitter(rng, 0.6, 0.0)
    top = rng.uniform(0.0, 0.05)
    table(rng, scene, frame, top)
    scatter(rng, scene, frame, int(rng.integers(5, 11)), (-0.2, 0.2), (-0.4, 0.4), top)
    return frame, (-0.15, -0.3, top + 0.05), (0.12, 0.3, top + 0.25), DOWN


def family_table_under_pick(rng, scene):
    frame = jitter(rng, 0.6, 0.0)
    top = rng.uniform(0.30, 0.36)
    table(rng, scene, frame, top, leg=0.7)
    scatter(rng, scene, frame, int(rng.integers(5, 11)), (-0.2, 0.2), (-0.4, 0.4), top)
    return frame, (-0.2, -0.3, top - 0.30), (0.05, 0.3, top - 0.10), FORWARD


def family_box(rng, scene):
    frame = jitter(rng, 0.55, 0.0)
    ix, iy, h = rng.uniform(0.30, 0.36), rng.uniform(0.40, 0.46), rng.uniform(0.20, 0.25)
    t = 0.02
    bottom = rng.uniform(-0.05, 0.05)
    scene.box(frame, [0, 0, bottom - t / 2], [ix + 2 * t, iy + 2 * t, t])
    for s in (-1, 1):
        scene.box(frame, [s * (ix + t) / 2, 0, bottom + h / 2], [t, iy + 2 * t, h])
        scene.box(frame, [0, s * (iy + t) / 2, bottom + h / 2], [ix, t, h])
    # A support under the box, and a few small objects in it.
    scene.box(frame, [0, 0, bottom - t - 0.2], [ix, iy, 0.4])
    scatter(rng, scene, frame, int(rng.integers(2, 5)), (-ix / 2, ix / 2), (-iy / 2, iy / 2),
            bottom, max_height=0.08)
    return frame, (-ix / 2 + 0.06, -iy / 2 + 0.06, bottom + 0.10), \
        (ix / 2 - 0.06, iy / 2 - 0.06, bottom + h), DOWN


def shelf(rng, scene, frame, width, depth, boards, board_t=0.02, dividers=0):
    """A bookshelf open towards -x (the arm): boards at the given z (structure frame),
    two sides, a back and `dividers` vertical dividers; the front edge at x = 0."""
    z0, z1 = boards[0], boards[-1]
    for z in boards:
        scene.box(frame, [depth / 2, 0, z], [depth, width, board_t])
    for s in (-1, 1):
        scene.box(frame, [depth / 2, s * (width / 2 + 0.01), (z0 + z1) / 2],
                  [depth, 0.02, z1 - z0 + board_t])
    scene.box(frame, [depth + 0.01, 0, (z0 + z1) / 2], [0.02, width + 0.04, z1 - z0 + board_t])
    for k in range(dividers):
        y = -width / 2 + width * (k + 1) / (dividers + 1)
        scene.box(frame, [depth / 2, y, (z0 + z1) / 2], [depth, 0.01, z1 - z0])


def shelf_goal(rng, scene, frame, width, depth, boards, objects, cells_y=1):
    """Objects on the boards and a target cell: a compartment reachable in height, and
    (with dividers) one of its cells."""
    for z in boards[:-1]:
        scatter(rng, scene, frame, objects, (0.05, depth - 0.02), (-width / 2, width / 2),
                z + 0.01, max_height=0.12, gap=0.04)
    # Compartments whose middle is within 0.05..0.75 m above the base.
    cells = [(lo, hi) for lo, hi in zip(boards[:-1], boards[1:]) if 0.05 <= (lo + hi) / 2 <= 0.75]
    lo, hi = cells[int(rng.integers(len(cells)))]
    cw = width / cells_y
    k = int(rng.integers(cells_y))
    y0 = -width / 2 + k * cw
    return frame, (0.06, y0 + 0.07, lo + 0.07), (depth - 0.06, y0 + cw - 0.07, hi - 0.05), FORWARD


def family_bookshelf_small(rng, scene):
    frame = jitter(rng, 0.55, 0.0, yaw_amp=0.1)
    base = rng.uniform(-0.25, -0.15)
    boards = [base + 0.32 * k for k in range(4)]
    shelf(rng, scene, frame, 0.8, 0.35, boards)
    return shelf_goal(rng, scene, frame, 0.8, 0.35, boards, int(rng.integers(1, 3)))


def family_bookshelf_tall(rng, scene):
    frame = jitter(rng, 0.55, 0.0, yaw_amp=0.1)
    base = rng.uniform(-0.45, -0.35)
    boards = [base + 0.30 * k for k in range(6)]
    shelf(rng, scene, frame, 0.6, 0.35, boards)
    return shelf_goal(rng, scene, frame, 0.6, 0.35, boards, 1)


def family_bookshelf_thin(rng, scene):
    frame = jitter(rng, 0.55, 0.0, yaw_amp=0.1)
    base = rng.uniform(-0.25, -0.15)
    boards = [base + 0.32 * k for k in range(4)]
    shelf(rng, scene, frame, 0.9, 0.28, boards, board_t=0.01, dividers=2)
    return shelf_goal(rng, scene, frame, 0.9, 0.28, boards, 1, cells_y=3)


def family_cage(rng, scene):
    frame = jitter(rng, 0.62, 0.0, yaw_amp=0.1)
    dx, dy, dz = rng.uniform(0.42, 0.48), rng.uniform(0.6, 0.7), rng.uniform(0.45, 0.5)
    bottom = rng.uniform(-0.05, 0.05)
    b = 0.025  # bar thickness
    zc = bottom + dz / 2
    # The 12 edges of the cage.
    for sx in (-1, 1):
        for sy in (-1, 1):
            scene.box(frame, [sx * dx / 2, sy * dy / 2, zc], [b, b, dz])          # verticals
        for sz in (bottom, bottom + dz):
            scene.box(frame, [sx * dx / 2, 0, sz], [b, dy, b])                    # along y
    for sy in (-1, 1):
        for sz in (bottom, bottom + dz):
            scene.box(frame, [0, sy * dy / 2, sz], [dx, b, b])                    # along x
    # A middle bar on the front face and across the top, round bars on the sides.
    scene.box(frame, [-dx / 2, rng.uniform(-0.05, 0.05), zc], [b, b, dz])
    scene.box(frame, [rng.uniform(-0.05, 0.05), 0, bottom + dz], [b, dy, b])
    for sy in (-1, 1):
        scene.cylinder(frame, [0, sy * dy / 2, zc], 0.015, dz)
    # A floor plate and objects in the cage.
    scene.box(frame, [0, 0, bottom - 0.01], [dx, dy, 0.02])
    scatter(rng, scene, frame, int(rng.integers(1, 4)), (-dx / 2 + 0.1, dx / 2), (-dy / 2, dy / 2),
            bottom, max_height=0.12)
    return frame, (-dx / 2 + 0.08, -dy / 2 + 0.1, bottom + 0.12), \
        (dx / 2 - 0.1, dy / 2 - 0.1, bottom + dz - 0.08), FORWARD


# ------------------------------------------------------------------------------ problems

def in_region(robot, q, base_z, region, cos_max=0.5):
    """Mask of configurations whose tip lies in the region (structure frame) and whose
    approach axis is within acos(cos_max) of the region's direction."""
    (x0, y0, yaw), lo, hi, approach = region
    t = robot.tip(q)
    p = t[:, :3, 3] - [x0, y0, base_z]
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1], p[:, 2]], axis=1)
    inside = ((local >= lo) & (local <= hi)).all(axis=1)
    ax, ay, az = approach
    world = (c * ax - s * ay, s * ax + c * ay, az)
    return inside & (t[:, :3, 2] @ np.array(world) >= cos_max)


def sample_goal(robot, rng, base_z, region, start, batches=40, batch=20000, direct_tries=20):
    """A valid goal configuration in the region. Goals the straight motion from the
    start reaches already are passed over (up to `direct_tries` of them, then taken), so
    that few problems are solved by the direct motion."""
    trivial = None
    for _ in range(batches):
        q = rng.uniform(robot.lower, robot.upper, size=(batch, robot.dof))
        q = q[in_region(robot, q, base_z, region)]
        if len(q):
            q = q[robot.valid(q)]
        for goal in q:
            if not robot.path_valid([start, goal]):
                return goal
            trivial = goal if trivial is None else trivial
            direct_tries -= 1
            if direct_tries <= 0:
                return trivial
    return trivial


def sample_start(robot, rng, noise=0.1, tries=200):
    for _ in range(tries):
        q = np.clip(robot.ready + rng.normal(0.0, noise, robot.dof), robot.lower, robot.upper)
        if robot.valid(q)[0]:
            return q
    return None


def make_problem(robot_name, family, seed, index, robot):
    """One problem; a new scene draw whenever start or goal cannot be found."""
    family_index = FAMILIES.index(family)
    robot_index = ["panda", "ur5"].index(robot_name)
    for attempt in range(20):
        rng = np.random.default_rng([seed, robot_index, family_index, index, attempt])
        scene = Scene(BASE_Z[robot_name])
        region = globals()[f"family_{family}"](rng, scene)
        n = len(scene.obstacles)
        assert 7 <= n <= 21, (family, n)
        robot.set_obstacles(scene.obstacles)
        start = sample_start(robot, rng)
        if start is None:
            continue
        goal = sample_goal(robot, rng, BASE_Z[robot_name], region, start)
        if goal is None:
            continue
        return {
            "robot": robot_name, "family": family, "seed": seed, "index": index,
            "attempt": attempt,
            "scene": {"robot": robot_name, "obstacles": scene.obstacles,
                      "roadmap": {"margin": 0.0}},
            "start": [float(v) for v in start],
            "goal": [float(v) for v in goal],
            "goal_tip": [float(v) for v in robot.tip(goal)[0, :3, 3]],
            # Whether the straight joint motion already solves it (dense re-check).
            "direct_valid": bool(robot.path_valid([start, goal])),
        }
    raise RuntimeError(f"no problem for {robot_name} {family} {index} after 20 scene draws")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--robot", required=True, choices=["panda", "ur5"])
    p.add_argument("--family", required=True, choices=FAMILIES + ["all"])
    p.add_argument("--count", type=int, default=10, help="problems per family")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="output directory")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    robot = Robot(args.robot)
    families = FAMILIES if args.family == "all" else [args.family]
    for family in families:
        for i in range(args.count):
            prob = make_problem(args.robot, family, args.seed, i, robot)
            path = os.path.join(args.out, f"{args.robot}_{family}_{i:02d}.json")
            with open(path, "w") as f:
                json.dump(prob, f, indent=1)
            print(f"{path}: {len(prob['scene']['obstacles'])} obstacles, "
                  f"scene draw {prob['attempt']}, direct motion valid: {prob['direct_valid']}",
                  file=sys.stderr)


if __name__ == "__main__":
    main()
