"""Our planners against OMPL's on the same problems: PRM on Problem 12.7's 2R arm, RRT on Problem
12.8's unicycle (scenarios/planning/p12_7.ini, p12_8.ini), planning time and path length side by
side with their ratios (ours / OMPL's). `make bench` prints these as its plan/ rows.

  robot-bench plan-bench [--build DIR] [--seeds N] [--budget-s S] [--quick]

Both sides get the same workspace, the same collision checker (our numpy one, called by OMPL per
state through its Python validity callback), the same collision-check resolution, the same
neighbour count (PRM) or primitives, Delta, goal bias and goal region (RRT), and stop at the first
path. Ours runs with seeds 1..N within the file's budgets (max_nodes, max_iterations); OMPL
(ompl 2.0.1 from PyPI) within --budget-s per run, seeded once per process with seed 1 (OMPL's
RNG::setSeed takes effect only before its first random number: its runs 1..N draw from that one
seeded stream, in order), so both columns are deterministic but OMPL's run i is not "seed i".
  PRM: og.PRM on SO(2) x SO(2), setMaxNearestNeighbors(max_neighbours), no max_dist (OMPL's
       default connection strategy joins the k nearest); the motion check every resolution_rad
       of OMPL's distance on SO(2) x SO(2) (the sum of the two angle differences, so at least as
       dense as ours). Length: the torus distance of Problem 12.2 summed along the path, ours and
       OMPL's alike.
  RRT: oc.RRT (control-based) on SE(2) with the heading weighted theta_weight_m (OMPL's SE(2)
       distance: planar distance + weight x heading difference, where ours is the Euclidean
       sqrt of the sum of squares), the control an index into the same primitives, each an exact
       arc over Delta, checked every resolution_m (propagation step Delta / m, control duration
       exactly m steps); the goal a region with our distance and goal_tol, sampleable (goal bias
       as ours). OMPL extends by one random primitive (its SimpleDirectedControlSampler with
       k = 1; the Python bindings cannot allocate another), ours by the primitive that ends
       nearest to q_rand. Length: |v| Delta summed.
Medians over the runs that succeeded on both sides. Goals: time ratio <= 2, length ratio <= 1.1;
printed, never asserted. Without the ompl package the rows say so (not measured).
"""
import argparse
import math
import os
import statistics
import time

import numpy as np

from robot_bench import options, plan_prm, plan_rrt
from robot_bench.errors import ToolError
from robot_bench.planning import command, prm, rrt, spaces

try:
    from ompl import base as ob, control as oc, geometric as og, util as ou
except ImportError:  # optional: its rows then say "not measured"
    ob = oc = og = ou = None

NAME = "plan-bench"  # the subcommand (robot_bench/cli.py)
SECTION = "planners vs OMPL 2.0.1 (median over seeds; ratio = ours / OMPL)"
# the repository's workspaces, wherever the command runs from
WORKSPACES = {"prm": os.path.join(options.TOP, "scenarios", "planning", "p12_7.ini"),
              "rrt": os.path.join(options.TOP, "scenarios", "planning", "p12_8.ini")}


def seed_ompl():
    """Seeds OMPL's one random stream with 1 (a no-op after its first random number)."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(1)
    ou.setLogLevel(ou.LOG_WARN)


def load(build):
    """The two problems as the planners read them: {"prm": (arm, p), "rrt": (uc, p)}."""
    out = {}
    for kind, module in (("prm", plan_prm), ("rrt", plan_rrt)):
        a = argparse.Namespace(workspace=WORKSPACES[kind],
                               build=os.path.join(options.TOP, build))
        ws = command.open_workspace(a, kind, module.SCHEMA)
        got = module.problem(ws)
        out[kind] = got[:2]
    return out


def ompl_prm(arm, p, budget_s):
    """OMPL's PRM on the 2R arm: (time_s, length_rad) or None without an exact solution."""
    sp = ob.CompoundStateSpace()
    for _ in range(len(arm.lo) - 2):
        sp.addSubspace(ob.SO2StateSpace(), 1.0)
    ss = og.SimpleSetup(sp)
    base = list(arm.lo[:2])
    ss.setStateValidityChecker(lambda s: bool(arm.free(
        np.array([base + [s[i].value for i in range(len(arm.lo) - 2)]]))[0]))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(p["resolution"] / sp.getMaximumExtent())
    ends = []
    for q in (p["start"], p["goal"]):
        st = sp.allocState()
        for i, v in enumerate(spaces.wrap(q[2:])):
            st[i].value = float(v)
        ends.append(st)
    ss.setStartAndGoalStates(ends[0], ends[1])
    planner = og.PRM(si)
    planner.setMaxNearestNeighbors(p["max_neighbours"])
    ss.setPlanner(planner)
    ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(budget_s),
                                           ob.exactSolnPlannerTerminationCondition(
                                               ss.getProblemDefinition()))
    t0 = time.perf_counter()
    ss.solve(ptc)
    elapsed = time.perf_counter() - t0
    if not ss.haveExactSolutionPath():
        return None
    path = np.array([[s[i].value for i in range(len(arm.lo) - 2)]
                     for s in ss.getSolutionPath().getStates()])
    sub = spaces.Torus(arm.space.wraps[2:])
    return elapsed, float(np.sum(sub.dist(path[:-1], path[1:])))


def _goal_region(si, p):
    goal, w, tol = p["goal"], p["w_m_rad"], p["goal_tol"]

    class Goal(ob.GoalSampleableRegion):
        def __init__(self):
            super().__init__(si)
            self.setThreshold(tol)

        def distanceGoal(self, s):
            return float(spaces.se2_dist([s.getX(), s.getY(), s.getYaw()], goal, w))

        def sampleGoal(self, s):
            s.setX(float(goal[0]))
            s.setY(float(goal[1]))
            s.setYaw(float(goal[2]))

        def maxSampleCount(self):
            return 1

    return Goal()


def ompl_rrt(uc, p, budget_s):
    """OMPL's control-based RRT with the same primitives: (time_s, length_m) or None."""
    b, prims = uc.bounds, p["primitives"]
    sp = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    for i, (lo, hi) in enumerate(((b[0], b[1]), (b[2], b[3]))):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    sp.setBounds(bounds)
    sp.setSubspaceWeight(1, p["w_m_rad"])
    cs = oc.RealVectorControlSpace(sp, 1)
    cb = ob.RealVectorBounds(1)
    cb.setLow(0.0)
    cb.setHigh(float(len(prims)))
    cs.setBounds(cb)
    ss = oc.SimpleSetup(cs)

    def propagate(start, control, duration, result):
        v, w = prims[min(int(control[0]), len(prims) - 1)]
        e = spaces.arc((start.getX(), start.getY(), start.getYaw()), v, w, [duration])[0]
        result.setX(float(e[0]))
        result.setY(float(e[1]))
        result.setYaw(float(spaces.wrap(e[2])))

    ss.setStatePropagator(propagate)
    ss.setStateValidityChecker(lambda s: bool(uc.free_points([s.getX(), s.getY()])[0]))
    si = ss.getSpaceInformation()
    vmax = max(abs(v) for v, _ in prims)
    m = max(1, int(math.ceil(vmax * p["delta_s"] / p["resolution_m"])))
    si.setPropagationStepSize(p["delta_s"] / m)
    si.setMinMaxControlDuration(m, m)
    start = sp.allocState()
    start.setX(float(p["start"][0]))
    start.setY(float(p["start"][1]))
    start.setYaw(float(p["start"][2]))
    ss.setStartState(start)
    ss.setGoal(_goal_region(si, p))
    planner = oc.RRT(si)
    planner.setGoalBias(p["goal_bias"])
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    ss.solve(budget_s)
    elapsed = time.perf_counter() - t0
    if not ss.haveExactSolutionPath():
        return None
    path = ss.getSolutionPath()
    length = sum(abs(prims[min(int(path.getControl(i)[0]), len(prims) - 1)][0]) *
                 path.getControlDuration(i) for i in range(path.getControlCount()))
    return elapsed, float(length)


def ours(kind, problem, seed):
    """Our planner: (time_s, length) or None when it fails within the file's budgets."""
    robot, p = problem
    try:
        r = prm.plan(robot, p, seed) if kind == "prm" else rrt.plan(robot, p, seed)
    except ToolError:
        return None
    return r["time_s"], r["length"]


def compare(kind, problem, seeds, budget_s):
    """The row's values for one problem: medians, ratios, success counts."""
    run_ompl = ompl_prm if kind == "prm" else ompl_rrt
    a = [ours(kind, problem, s) for s in range(1, seeds + 1)]
    b = [run_ompl(*problem, budget_s) for _ in range(seeds)]
    both = [(x, y) for x, y in zip(a, b) if x is not None and y is not None]
    if not both:
        return None, f"no run succeeded on both sides ({sum(x is not None for x in a)} ours, " \
                     f"{sum(y is not None for y in b)} OMPL's of {seeds})"
    med = lambda i, side: statistics.median(r[side][i] for r in both)  # noqa: E731
    v = {"ours_s": med(0, 0), "ompl_s": med(0, 1)}
    v["time_ratio"] = v["ours_s"] / v["ompl_s"]
    v.update(ours_len=med(1, 0), ompl_len=med(1, 1))
    v["len_ratio"] = v["ours_len"] / v["ompl_len"]
    v.update(ours_ok=sum(x is not None for x in a), ompl_ok=sum(y is not None for y in b),
             runs=seeds)
    return v, None


def rows(build="build", quick=False, seeds=None, budget_s=10.0):
    """The plan/ rows of `make bench` (bench.py's row format)."""
    seeds = seeds or (3 if quick else 20)
    problems = load(build)
    if ob is not None:
        seed_ompl()
    out = []
    for kind, rid, unit in (("prm", "plan/12.7_2R/prm", "rad"), ("rrt", "plan/12.8_unicycle/rrt",
                                                                 "m")):
        r = {"id": rid, "section": SECTION, "values": {}, "goal": "time_ratio <= 2, "
             "len_ratio <= 1.1", "not_measured": None, "note": f"length in {unit}"}
        if ob is None:
            r["not_measured"] = "the ompl package is not installed (tools/requirements.txt)"
        else:
            r["values"], r["not_measured"] = compare(kind, problems[kind], seeds, budget_s)
            r["values"] = r["values"] or {}
        out.append(r)
    return out


def table(rs):
    """The rows as text, one line each."""
    lines = [f"{'problem':<24} {'ours s':>8} {'OMPL s':>8} {'ratio':>6}  {'ours len':>8} "
             f"{'OMPL len':>8} {'ratio':>6}  ok ours/OMPL"]
    for r in rs:
        v = r["values"]
        if r["not_measured"]:
            lines.append(f"{r['id']:<24} not measured: {r['not_measured']}")
            continue
        lines.append(f"{r['id']:<24} {v['ours_s']:8.4f} {v['ompl_s']:8.4f} "
                     f"{v['time_ratio']:6.2f}  {v['ours_len']:8.3f} {v['ompl_len']:8.3f} "
                     f"{v['len_ratio']:6.3f}  {v['ours_ok']}/{v['ompl_ok']} of {v['runs']}")
    return "\n".join(lines)


def main(argv=None):
    ap = options.parser(NAME, description=__doc__,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    options.add_build(ap)
    ap.add_argument("--seeds", type=int, help="runs per planner (default 20, --quick 3)")
    ap.add_argument("--budget-s", type=float, default=10.0,
                    help="OMPL's time budget per run, s (default %(default)s)")
    ap.add_argument("--quick", action="store_true", help="3 runs per planner (tests)")
    a = ap.parse_args(argv)
    if a.seeds is not None and a.seeds < 1:
        ap.error("--seeds must be >= 1")
    if not a.budget_s > 0:
        ap.error("--budget-s must be > 0")
    print(SECTION)
    print(table(rows(a.build, a.quick, a.seeds, a.budget_s)))
    return 0
