"""Pick-and-place benchmark: success over perturbed seeds, tracking RMSE, speed, evasions; RRT-Connect vs OMPL.

1. ``bt.batch`` runs ``trees/pick_and_place.yaml`` over N seeds (each seed perturbs the banana pose, the
   sphere paths and the depth noise) and reports the success rate with its 95 % Wilson interval, the
   tracking RMSE (the scene's ``tracking_rmse_m`` criterion: camera estimates against ground truth), the
   sim/wall ratio, and from the traces how often Evade ran and how often the tree planned again.
2. Rendering, the dominant cost of a tick: the median time of one 160x120 tiny-renderer frame with the
   arm's visual meshes and with its collision-mesh stand-in (``camera_stand_in``), interleaved in one
   process; then ``--render-ab N`` seeds run with the stand-in on and off, the two runs of a seed side by
   side on the two workers (same load), for the sim/wall ratio of whole episodes.
3. Planning on the scene's own problem (retract pose over the table to the pose over the tray, the
   cell's static boxes plus a sphere sitting on the straight route, a held-object ball at the hand): our
   RRT-Connect against OMPL's RRTConnect with the same collision checker and edge resolution, reusing
   ``bench/planning.py``'s runners. OMPL rows are skipped with a message when ``ompl`` is absent.

Usage: ``python bench/pick_and_place.py [--seeds 20] [--workers 2] [--render-ab 6] [--plan-seeds 20] [--out DIR]``
Figures measured while other jobs load the machine are noisy, the sim/wall ratio most of all.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import sys
import tempfile
import time

import numpy as np
import pybullet_data
import yaml

from behaviours.pick_place.collision import boxes_from_world
from bt import batch
from bt.sim import World
from skills.control.ik import solve_ik
from skills.control.model import ArmModel
from skills.planning.goal import pose_down
from skills.planning.problems import PlanningProblem
from skills.planning.rrt import plan_rrt_connect
from skills.planning.workcell import HeldObject, WorkcellChecker

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "trees", "pick_and_place.yaml")
GOALS = {"success": 0.90, "rmse_m": 0.01, "realtime": 1.5, "vs_ompl": 1.3}


def _planning_bench_module():
    """``bench/planning.py`` as a module (its OMPL and our-planner runners are reused, not rewritten)."""
    spec = importlib.util.spec_from_file_location(
        "bench_planning", os.path.join(ROOT, "bench", "planning.py")
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------------------- episodes
def _count_runs(trace_path: str) -> tuple[int, int]:
    """(Evade starts, successful replans) in one episode's trace."""
    evades = replans = 0
    with open(trace_path, encoding="utf-8") as handle:
        for line in handle:
            record = json.loads(line)
            if record.get("type") != "tick":
                continue
            for changes in record.get("agents", {}).values():
                for path, status in changes.items():
                    leaf = path.split("/")[-1].split("#")[0]
                    if leaf == "Evade" and status == "RUNNING":
                        evades += 1
                    elif leaf == "replan" and status == "SUCCESS":
                        replans += 1
    return evades, replans


def bench_episodes(seeds: int, workers: int, out: str) -> dict[str, float]:
    episodes = batch.plan(SCENARIO, range(seeds), [{}], [], out)
    rows = batch.execute(episodes, out, workers=workers)
    summary = batch.summarise(rows)[0]
    print(f"\nEpisodes: {os.path.relpath(SCENARIO, ROOT)}, seeds 0..{seeds - 1}, {workers} worker(s)")
    print(
        f"{'seed':>4} {'ok':>3} {'sim s':>6} {'wall s':>7} {'sim/wall':>8} {'evades':>6} {'replans':>7} "
        f"{'rmse mm':>7} {'min dist cm':>11}  failure"
    )
    ratios, rmses, evade_counts, replan_counts = [], [], [], []
    sim_total = wall_total = 0.0
    for row in sorted(rows, key=lambda r: r["seed"]):
        criteria = row.get("criteria", {})
        evades, replans = _count_runs(row["trace"]) if os.path.exists(row["trace"]) else (0, 0)
        ratio = row["sim_time"] / row["wall_time"] if row["wall_time"] > 0 else float("nan")
        rmse = criteria.get("tracking_rmse_m")
        sim_total += row["sim_time"]
        wall_total += row["wall_time"]
        ratios.append(ratio)
        evade_counts.append(evades)
        replan_counts.append(replans)
        if isinstance(rmse, (int, float)) and rmse >= 0:
            rmses.append(float(rmse))
        rmse_text = f"{rmse * 1000:7.1f}" if isinstance(rmse, (int, float)) and rmse >= 0 else "    n/a"
        print(
            f"{row['seed']:>4} {'yes' if row['success'] else 'no':>3} {row['sim_time']:6.1f} {row['wall_time']:7.1f} "
            f"{ratio:8.2f} {evades:6d} {replans:7d} {rmse_text} "
            f"{criteria.get('min_arm_sphere_distance_m', float('nan')) * 100:11.1f}  {row.get('failure') or ''}"
        )
    with_evasion = sum(1 for e in evade_counts if e > 0)
    with_replan = sum(1 for r in replan_counts if r > 0)
    rmse_all = float(np.sqrt(np.mean(np.square(rmses)))) if rmses else float("nan")
    print(
        f"\nsuccess {summary.successes}/{summary.episodes} = {summary.rate:.0%} "
        f"(95 % Wilson [{summary.low:.0%}, {summary.high:.0%}]); goal >= {GOALS['success']:.0%}"
    )
    print(
        f"tracking RMSE over episodes {rmse_all * 1000:.1f} mm (worst episode "
        f"{max(rmses, default=float('nan')) * 1000:.1f} mm); goal <= {GOALS['rmse_m'] * 1000:.0f} mm"
    )
    print(
        f"sim/wall: total {sim_total / wall_total:.2f}x, median episode {statistics.median(ratios):.2f}x; "
        f"goal >= {GOALS['realtime']}x"
    )
    print(
        f"Evade ran in {with_evasion}/{len(rows)} episodes ({sum(evade_counts)} evasions); "
        f"replanning in {with_replan}/{len(rows)} ({sum(replan_counts)} replans)"
    )
    return {"success": summary.rate, "rmse": rmse_all, "realtime": sim_total / wall_total}


# ----------------------------------------------------------------------------------------- rendering
def bench_frame_cost(frames: int = 40) -> None:
    """Median capture time (ms) of the scene cameras with and without the arm's stand-in, interleaved."""
    worlds = {}
    for stand_in in (False, True):
        world = World(
            scene="pick_and_place", seed=1, options={"camera_size": [160, 120], "camera_stand_in": stand_in}
        )
        world.add_robot("arm", {"model": "panda"})
        world.ready()
        worlds[stand_in] = world
    times: dict[bool, list[float]] = {False: [], True: []}
    try:
        for k in range(frames):
            for stand_in, world in worlds.items():
                world.step(12)
                camera = world.camera(("scene", "side")[k % 2])
                started = time.perf_counter()
                camera.capture(segmentation=False)
                times[stand_in].append(time.perf_counter() - started)
    finally:
        for world in worlds.values():
            world.close()
    visual, stand_in = (statistics.median(times[flag]) * 1e3 for flag in (False, True))
    print(f"\nRendering: one 160x120 frame (tiny renderer, RGB + depth), {frames} frames each, interleaved")
    print(f"{'arm rendered with':28s} {'median ms':>10s}")
    print(f"{'visual meshes (~100k tris)':28s} {visual:10.1f}")
    print(f"{'collision stand-in (~3.5k)':28s} {stand_in:10.1f}")
    print(f"stand-in / visual: {stand_in / visual:.2f}")


def bench_stand_in_episodes(seeds: int, workers: int, out: str) -> None:
    """sim/wall of whole episodes with the stand-in on and off, the two runs of a seed side by side."""
    grid = [{}, {"world.options.camera_stand_in": False}]
    episodes = batch.plan(SCENARIO, range(seeds), grid, [], out)
    episodes.sort(key=lambda e: (e.seed, json.dumps(e.params, sort_keys=True)))  # pairs run together
    rows = batch.execute(episodes, out, workers=workers)
    print(f"\nEpisodes with and without the stand-in, seeds 0..{seeds - 1}, pairs side by side")
    print(f"{'arm rendered with':28s} {'success':>8s} {'sim s':>7s} {'wall s':>7s} {'sim/wall':>8s}")
    totals = {}
    for label, params in (("collision stand-in", {}), ("visual meshes", grid[1])):
        chosen = [r for r in rows if r["params"] == params]
        sim, wall = sum(r["sim_time"] for r in chosen), sum(r["wall_time"] for r in chosen)
        totals[label] = sim / wall
        ok = sum(bool(r["success"]) for r in chosen)
        print(f"{label:28s} {ok:>5d}/{len(chosen):<2d} {sim:7.1f} {wall:7.1f} {sim / wall:7.2f}x")
    print(f"speed-up of the stand-in: {totals['collision stand-in'] / totals['visual meshes']:.2f}x")


# ----------------------------------------------------------------------------------------- planning
def scene_planning_problem() -> PlanningProblem:
    """The carry of the pick-and-place tree as a fixed planning problem (sphere on the straight route)."""
    with open(SCENARIO, encoding="utf-8") as handle:
        scenario = yaml.safe_load(handle)
    blackboard = scenario["agents"]["arm"]["blackboard"]
    model = ArmModel(os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf"))
    world = World(scene=scenario["world"]["scene"], seed=0)
    try:
        boxes = boxes_from_world(world)  # the cell as the tree's Plan sees it
    finally:
        world.close()
    start_position = np.array([0.55, -0.30, 0.30])  # where Retract leaves the hand over the table
    goal_position = np.array(blackboard["over_tray"], float)
    sphere = (start_position + goal_position) / 2.0  # the red sphere right on the straight route
    checker = WorkcellChecker(model, boxes, sphere[None, :], np.array([0.08 + 0.04]), held=HeldObject())
    rng = np.random.default_rng(0)
    home = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    configurations = []
    for position in (start_position, goal_position):
        seed = home.copy()
        seed[0] = np.arctan2(position[1], position[0])
        result = solve_ik(model, pose_down(position), seed, rng)
        if not result.success or not checker.is_free(result.q):
            raise RuntimeError(f"no free IK solution at {position.tolist()}")
        configurations.append(result.q)
    checker.calls = 0
    return PlanningProblem(model, checker, configurations[0], configurations[1], boxes)


def bench_planning(seeds: int) -> float | None:
    planning = _planning_bench_module()
    problem = scene_planning_problem()
    rows = [
        ("ours RRT-Connect (step 1.0)", planning._ours(problem, plan_rrt_connect, None, False)),
        ("ours RRT-Connect (step 1.0, batch checks)", planning._ours(problem, plan_rrt_connect, None, True)),
    ]
    ompl = planning._ompl_runner(problem, 1.0)
    if ompl is None:
        print("\nOMPL not installed (pip install ompl): OMPL row skipped")
    else:
        rows.append(("OMPL RRTConnect (range 1.0)", ompl))
    # Seed by seed, every planner in turn: a change of machine load hits all rows alike.
    results: dict[str, list] = {name: [] for name, _ in rows}
    for seed in range(seeds):
        for name, run in rows:
            results[name].append(run(seed))
    baseline = statistics.median(s for _, s, _ in results[rows[-1][0]]) if ompl is not None else None
    print(
        f"\nPlanning: the tree's carry (table -> tray, sphere on the route, held object), {seeds} seeds, "
        f"edge resolution {planning.RESOLUTION} rad, same checker"
    )
    print(f"{'planner':44s} {'success':>8s} {'median ms':>10s} {'p90 ms':>8s} {'checks':>8s} {'vs OMPL':>8s}")
    best_ratio = None
    for name, outcomes in results.items():
        times = sorted(s for _, s, _ in outcomes)
        median = statistics.median(times)
        p90 = times[int(0.9 * (len(times) - 1))]
        checks = statistics.median(c for _, _, c in outcomes)
        ratio = median / baseline if baseline else None
        if ratio is not None and name.startswith("ours"):
            best_ratio = ratio if best_ratio is None else min(best_ratio, ratio)
        ok = sum(o for o, _, _ in outcomes)
        ratio_text = f"{ratio:8.2f}" if ratio is not None else "     n/a"
        print(
            f"{name:44s} {ok:>5d}/{len(outcomes):<2d} {median * 1e3:10.1f} {p90 * 1e3:8.1f} {checks:8.0f} {ratio_text}"
        )
    if best_ratio is not None:
        print(f"best of ours / OMPL median time: {best_ratio:.2f}; goal <= {GOALS['vs_ompl']}")
    return best_ratio


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="episodes (seeds 0..N-1)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--plan-seeds", type=int, default=20)
    parser.add_argument(
        "--render-ab", type=int, default=6, help="seeds run with the stand-in on and off (0: skip)"
    )
    parser.add_argument("--out", default=None, help="batch directory (default: a temporary one)")
    parser.add_argument("--skip-episodes", action="store_true", help="only the planning comparison")
    args = parser.parse_args(argv)
    print(f"{os.cpu_count()} cores; timings are noisy when other jobs share the machine")
    if not args.skip_episodes:
        with tempfile.TemporaryDirectory() as scratch:
            out = args.out or scratch
            bench_episodes(args.seeds, args.workers, os.path.join(out, "episodes"))
            bench_frame_cost()
            if args.render_ab > 0:
                bench_stand_in_episodes(args.render_ab, args.workers, os.path.join(out, "stand_in"))
    bench_planning(args.plan_seeds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
