"""Planning and IK benchmark: our RRT-Connect and RRT against OMPL's RRTConnect, and IK success/time.

All planners solve the same Panda wall problem (``skills.planning.problems.panda_wall_problem``) with the
same collision checker (skeleton spheres vs boxes, pinocchio FK) and the same edge-check resolution
(0.02 rad). OMPL is optional (``pip install ompl``); its rows are skipped with a message when absent.

Usage: ``python bench/planning.py [--seeds 20] [--ik-targets 200]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np
import pybullet_data

from skills.control.ik import solve_ik
from skills.control.model import ArmModel
from skills.planning.problems import panda_wall_problem
from skills.planning.rrt import plan_rrt, plan_rrt_connect
from skills.planning.smoothing import path_is_free, shortcut, smooth_path

RESOLUTION = 0.02  # rad


def _ompl_runner(problem, step: float | None):
    """Returns a function seed -> (success, seconds, checks) running OMPL RRTConnect, or None if absent."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        return None
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(1)  # OMPL seeds once per process, before its first sampler exists
    model, checker = problem.model, problem.checker
    n = model.nq
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(model.lower[i]))
        bounds.setHigh(i, float(model.upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    index = range(n)

    def valid(state) -> bool:
        return checker.is_free(np.fromiter((state[i] for i in index), float, n))

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    # OMPL's resolution is a fraction of the space's maximum extent, measured with its L2 metric.
    info.setStateValidityCheckingResolution(RESOLUTION / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(problem.start[i])
        goal[i] = float(problem.goal[i])
    setup.setStartAndGoalStates(start, goal)
    keep = [space, bounds, setup, start, goal]

    def run(seed: int) -> tuple[bool, float, int]:
        planner = og.RRTConnect(info)
        if step is not None:
            planner.setRange(step)
        setup.setPlanner(planner)
        setup.setup()
        checker.calls = 0
        t0 = time.perf_counter()
        status = setup.solve(10.0)
        seconds = time.perf_counter() - t0
        ok = bool(status) and setup.haveExactSolutionPath()
        calls = checker.calls
        setup.clear()
        keep.append(planner)
        return ok, seconds, calls

    return run


def _ours(problem, planner, step: float | None, batch: bool, path_resolution: float | None = None):
    model, checker = problem.model, problem.checker

    def run(seed: int) -> tuple[bool, float, int]:
        kwargs = {} if step is None else {"step": step}
        checker.calls = 0
        result = planner(
            problem.start,
            problem.goal,
            checker.is_free,
            model.lower,
            model.upper,
            np.random.default_rng(seed),
            is_free_batch=checker.is_free_batch if batch else None,
            resolution=RESOLUTION,
            time_limit=10.0,
            path_resolution=path_resolution,
            **kwargs,
        )
        return result.success, result.seconds, checker.calls

    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--ik-targets", type=int, default=200)
    args = parser.parse_args(argv)
    urdf = os.path.join(pybullet_data.getDataPath(), "franka_panda/panda.urdf")
    problem = panda_wall_problem(urdf)
    seeds = range(args.seeds)

    rows: list[tuple[str, object]] = [
        ("ours RRT-Connect (step 1.0)", _ours(problem, plan_rrt_connect, None, False)),
        ("ours RRT-Connect (step 1.0, batch checks)", _ours(problem, plan_rrt_connect, None, True)),
        ("ours RRT-Connect + lazy 0.005 rad path check", _ours(problem, plan_rrt_connect, None, True, 0.005)),
        ("ours RRT (step 2.0, goal bias 0.1)", _ours(problem, plan_rrt, None, False)),
    ]
    ompl_same = _ompl_runner(problem, 1.0)
    ompl_default = _ompl_runner(problem, None)
    if ompl_same is None:
        print("OMPL not installed (pip install ompl): OMPL rows skipped")
    else:
        rows.append(("OMPL RRTConnect (range 1.0)", ompl_same))
        rows.append(("OMPL RRTConnect (default range)", ompl_default))

    results = {}
    for name, run in rows:
        outcomes = [run(seed) for seed in seeds]
        results[name] = outcomes
    baseline_name = "OMPL RRTConnect (range 1.0)" if "OMPL RRTConnect (range 1.0)" in results else None
    baseline = statistics.median(s for _, s, _ in results[baseline_name]) if baseline_name else None

    print(
        f"\nPanda wall problem, {args.seeds} seeds, edge resolution {RESOLUTION} rad, same collision checker"
    )
    print(f"{'planner':44s} {'success':>8s} {'median ms':>10s} {'p90 ms':>8s} {'checks':>8s} {'vs OMPL':>8s}")
    for name, outcomes in results.items():
        times = sorted(s for _, s, _ in outcomes)
        med = statistics.median(times)
        p90 = times[int(0.9 * (len(times) - 1))]
        checks = statistics.median(c for _, _, c in outcomes)
        ratio = f"{med / baseline:8.2f}" if baseline else "     n/a"
        ok = sum(o for o, _, _ in outcomes)
        print(
            f"{name:44s} {ok:>5d}/{len(outcomes):<2d} {med * 1e3:10.1f} {p90 * 1e3:8.1f} {checks:8.0f} {ratio}"
        )

    # Pipeline: RRT-Connect with lazy dense path check, shortcut (dense-verified), smooth, re-check.
    checker = problem.checker
    smoothed = 0
    dense_ok = 0
    post_times = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        res = plan_rrt_connect(
            problem.start,
            problem.goal,
            checker.is_free,
            problem.model.lower,
            problem.model.upper,
            rng,
            is_free_batch=checker.is_free_batch,
            path_resolution=0.005,
        )
        t0 = time.perf_counter()
        short = shortcut(
            res.path, checker.is_free, rng, is_free_batch=checker.is_free_batch, dense_resolution=0.005
        )
        out = smooth_path(short, checker.is_free, is_free_batch=checker.is_free_batch)
        post_times.append(time.perf_counter() - t0)
        smoothed += out.smoothed
        free = path_is_free(out.waypoints, checker.is_free, 0.005, checker.is_free_batch)
        dense_ok += free
        if not free or not res.success:
            print(f"seed {seed}: planned {res.success}, smoothed {out.smoothed}, dense re-check free {free}")
    print(
        f"\nRRT-Connect (lazy 0.005) -> shortcut -> B-spline: smoothed {smoothed}/{args.seeds}, dense re-check (0.005 rad) free "
        f"{dense_ok}/{args.seeds}, median {statistics.median(post_times) * 1e3:.1f} ms"
    )

    # IK over random reachable targets.
    model = ArmModel(urdf)
    rng = np.random.default_rng(123)
    q_start = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])
    targets = [model.transform_ee_to_world(model.random_configuration(rng)) for _ in range(args.ik_targets)]
    print(f"\nIK, {args.ik_targets} random reachable targets (tolerance 0.1 mm / 0.057 deg)")
    print(f"{'method':36s} {'success':>9s} {'median ms':>10s} {'mean restarts':>14s}")
    for name, kwargs in (
        ("damped pseudoinverse, SE(3) log", {"method": "pseudoinverse"}),
        ("Jacobian transpose, SE(3) log", {"method": "transpose", "max_iterations": 300, "max_restarts": 5}),
    ):
        outcomes = [
            solve_ik(model, T, q_start, np.random.default_rng(i), **kwargs) for i, T in enumerate(targets)
        ]
        ok = sum(r.success for r in outcomes)
        med = statistics.median(r.seconds for r in outcomes)
        restarts = statistics.mean(r.restarts for r in outcomes)
        print(f"{name:36s} {ok:>5d}/{len(outcomes):<3d} {med * 1e3:10.2f} {restarts:14.2f}")
    print("\n(timings are wall-clock on a shared 2-core machine; treat them as noisy)")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    code = main()
    # nanobind reports OMPL's interpreter-exit references as leaks; skip that noise.
    os._exit(code)
