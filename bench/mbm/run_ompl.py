#!/usr/bin/env python3
"""OMPL's RRT-Connect on the generated problems, as bench/peers runs it.

    python run_ompl.py --problems DIR --out results.json [--time-limit 1.0] [--seed 1]

Per problem: a RealVectorStateSpace bounded by the joint limits, the state validity
callback robot.Robot.is_valid_one (scalar), a motion validator vectorised with numpy
(robot.Robot.motion_valid: states every --resolution rad, L2, as OMPL's
DiscreteMotionValidator), SimpleSetup with RRTConnect, solve(time limit), then
simplifySolution(). Every exact solution is re-checked densely (robot.path_valid: at most
0.005 rad per joint between samples) and measured (joint-space length, the sum of L2
distances between waypoints). Time = solve + simplify (wall clock, this process).
"""

import argparse
import glob
import json
import os
import platform
import sys
import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from robot import Robot

ou.setLogLevel(ou.LogLevel.LOG_WARN)


class MotionValidator(ob.MotionValidator):
    """OMPL's motion check through the vectorised model (one Python call per motion)."""

    def __init__(self, si, robot, resolution):
        super().__init__(si)
        self.robot = robot
        self.resolution = resolution
        self.dof = robot.dof

    def checkMotion(self, s1, s2, *_):
        return self.robot.motion_valid(s1[0:self.dof], s2[0:self.dof], self.resolution)


def solve(robot, start, goal, time_limit, resolution):
    """One RRT-Connect run; returns found, timings and waypoints."""
    dof = robot.dof
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(robot.lower[i]))
        bounds.setHigh(i, float(robot.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: robot.is_valid_one(s[0:dof]))
    si = ss.getSpaceInformation()
    validator = MotionValidator(si, robot, resolution)
    si.setMotionValidator(validator)
    si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
    ss.setPlanner(og.RRTConnect(si))

    def state(q):
        s = space.allocState()
        s[0:dof] = [float(v) for v in q]
        return s

    ss.setStartAndGoalStates(state(start), state(goal))
    states0 = robot.evaluated
    t0 = time.perf_counter()
    ss.solve(time_limit)
    t1 = time.perf_counter()
    exact = ss.haveExactSolutionPath()
    if exact:
        ss.simplifySolution()
    t2 = time.perf_counter()
    out = {"found": bool(exact), "solve_s": t1 - t0, "simplify_s": t2 - t1,
           "time_s": t2 - t0, "checked_states": robot.evaluated - states0}
    if exact:
        path = ss.getSolutionPath()
        out["waypoints"] = [list(path.getState(i)[0:dof]) for i in range(path.getStateCount())]
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--problems", required=True, help="directory of generate.py's JSON files")
    p.add_argument("--out", required=True, help="results JSON to write")
    p.add_argument("--time-limit", type=float, default=1.0, help="seconds per solve")
    p.add_argument("--resolution", type=float, default=0.01,
                   help="motion check resolution (rad, L2), as bench/peers")
    p.add_argument("--seed", type=int, default=1, help="OMPL's RNG seed (set once)")
    args = p.parse_args()
    # OMPL's RNGs are seeded from this when created: the run is repeatable given the
    # same problems, apart from what the time limit cuts short.
    ou.RNG.setSeed(args.seed)
    files = sorted(glob.glob(os.path.join(args.problems, "*.json")))
    robots = {}
    rows = []
    for path in files:
        prob = json.load(open(path))
        name = prob["robot"]
        robot = robots.setdefault(name, Robot(name))
        robot.set_obstacles(prob["scene"]["obstacles"], prob["scene"].get("roadmap", {}).get("margin", 0.0))
        res = solve(robot, prob["start"], prob["goal"], args.time_limit, args.resolution)
        row = {"problem": os.path.basename(path), "robot": name, "family": prob["family"],
               "found": res["found"], "time_s": res["time_s"], "solve_s": res["solve_s"],
               "simplify_s": res["simplify_s"], "checked_states": res["checked_states"]}
        if res["found"]:
            w = np.array(res["waypoints"])
            ends_ok = (np.abs(w[0] - prob["start"]).max() < 1e-9
                       and np.abs(w[-1] - prob["goal"]).max() < 1e-9)
            row["verified"] = bool(ends_ok and robot.path_valid(w))
            row["joint_length"] = Robot.joint_length(w)
            row["waypoints"] = len(w)
        rows.append(row)
        print(f"{row['problem']}: found={row['found']} verified={row.get('verified')} "
              f"time={row['time_s'] * 1e3:.1f} ms length={row.get('joint_length', float('nan')):.3f}",
              file=sys.stderr, flush=True)
    meta = {"planner": "RRTConnect + simplifySolution", "time_limit_s": args.time_limit,
            "resolution": args.resolution, "seed": args.seed, "python": platform.python_version(),
            "machine": platform.machine(), "cpus": os.cpu_count()}
    with open(args.out, "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
