"""OMPL's RRT-Connect and PRM on the paper scene, as a typical OMPL user would run them:
a RealVectorStateSpace with the joint limits as bounds, a state validity callback, a
motion validator at a fixed resolution, SimpleSetup, solve with a time limit, then the
default path simplifier (SimpleSetup.simplifySolution()).

The collision model is model.Arm (the same capsules-vs-box model as armplan). OMPL's
motion check is *sampled*: states every `resolution` radians (L2 in joint space, as
OMPL's DiscreteMotionValidator) along each straight motion, unlike armplan's certified
check. The motion validator is vectorised with numpy (one call per motion instead of one
Python call per state), which is the fastest way to feed OMPL a Python model; the time
spent in the Python callbacks is recorded so it can be set apart.
"""

import time

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

ou.setLogLevel(ou.LogLevel.LOG_WARN)


class _Callbacks:
    """The state validity and motion callbacks, with time and call counters."""

    def __init__(self, arm, resolution):
        self.arm = arm
        self.resolution = resolution
        self.dof = arm.dof
        self.seconds = 0.0
        self.states = 0
        self.motions = 0

    def is_valid(self, state):
        t = time.perf_counter()
        ok = self.arm.is_valid_one(state[0:self.dof])
        self.seconds += time.perf_counter() - t
        self.states += 1
        return ok

    def check_motion(self, s1, s2):
        t = time.perf_counter()
        ok = self.arm.motion_valid(s1[0:self.dof], s2[0:self.dof], self.resolution)
        self.seconds += time.perf_counter() - t
        self.motions += 1
        return ok


class _MotionValidator(ob.MotionValidator):
    def __init__(self, si, callbacks):
        super().__init__(si)
        self.callbacks = callbacks

    def checkMotion(self, s1, s2, *_):
        return self.callbacks.check_motion(s1, s2)


class Problem:
    """One OMPL problem setup per planner run (or one kept for a multi-query PRM)."""

    def __init__(self, arm, resolution):
        self.arm = arm
        self.dof = arm.dof
        self.callbacks = _Callbacks(arm, resolution)
        self.space = ob.RealVectorStateSpace(arm.dof)
        bounds = ob.RealVectorBounds(arm.dof)
        for i in range(arm.dof):
            bounds.setLow(i, float(arm.lower[i]))
            bounds.setHigh(i, float(arm.upper[i]))
        self.space.setBounds(bounds)
        self.ss = og.SimpleSetup(self.space)
        self.ss.setStateValidityChecker(self.callbacks.is_valid)
        self.si = self.ss.getSpaceInformation()
        self.validator = _MotionValidator(self.si, self.callbacks)
        self.si.setMotionValidator(self.validator)
        self.si.setStateValidityCheckingResolution(resolution / self.space.getMaximumExtent())
        self.planner = None

    def set_planner(self, name):
        if name == "RRTConnect":
            self.planner = og.RRTConnect(self.si)
        elif name == "PRM":
            self.planner = og.PRM(self.si)
        else:
            raise ValueError(name)
        self.ss.setPlanner(self.planner)

    def _state(self, q):
        s = self.space.allocState()
        s[0:self.dof] = [float(v) for v in q]
        return s

    def set_query(self, start, goal):
        self.ss.setStartAndGoalStates(self._state(start), self._state(goal))
        self.ss.getProblemDefinition().clearSolutionPaths()

    def solve(self, start, goal, time_limit, simplify=True):
        """Plans one query; returns a dict with success, times and the waypoints."""
        self.set_query(start, goal)
        check0 = self.callbacks.seconds
        states0 = self.arm.evaluated
        t0 = time.perf_counter()
        self.ss.solve(time_limit)
        t1 = time.perf_counter()
        exact = self.ss.haveExactSolutionPath()
        if exact and simplify:
            self.ss.simplifySolution()
        t2 = time.perf_counter()
        out = {
            "found": bool(exact),
            "solve_s": t1 - t0,
            "simplify_s": t2 - t1,
            "time_s": t2 - t0,
            "check_s": self.callbacks.seconds - check0,
            "checked_states": self.arm.evaluated - states0,
        }
        if exact:
            path = self.ss.getSolutionPath()
            out["waypoints"] = [path.getState(i)[0:self.dof] for i in range(path.getStateCount())]
        return out


def run_fresh(arm, name, start, goal, time_limit, resolution):
    """A new planner (and setup) per query: RRT-Connect's normal use, single-query PRM."""
    problem = Problem(arm, resolution)
    problem.set_planner(name)
    return problem.solve(start, goal, time_limit)


class SharedPRM:
    """PRM used as a multi-query planner: the roadmap grown once for `grow_s` seconds,
    then kept (and extended) across queries; only the query is cleared in between."""

    def __init__(self, arm, resolution, grow_s, first_query):
        self.problem = Problem(arm, resolution)
        self.problem.set_planner("PRM")
        self.problem.set_query(*first_query)
        self.problem.ss.setup()
        t = time.perf_counter()
        self.problem.planner.growRoadmap(grow_s)
        self.build_s = time.perf_counter() - t
        self.milestones = self.problem.planner.milestoneCount()

    def solve(self, start, goal, time_limit):
        self.problem.planner.clearQuery()
        out = self.problem.solve(start, goal, time_limit)
        out["milestones"] = self.problem.planner.milestoneCount()
        return out
