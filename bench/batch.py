"""Batch throughput: episodes per minute with 1 and 2 local workers and on a local Ray instance.

Runs the same episodes (a physics scenario, by default the Panda example) three ways in one run and prints
episodes/minute and the speed-up against one worker. Ray is skipped with a message when not installed.

Run: ``python bench/batch.py [--scenario FILE] [--episodes N]``
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import tempfile
import time

from bt import batch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def measure(scenario: str, episodes: int, workers: int, ray: str | None, workdir: str) -> tuple[float, int]:
    out = os.path.join(workdir, f"w{workers}-{ray or 'local'}")
    shutil.rmtree(out, ignore_errors=True)
    todo = batch.plan(scenario, range(episodes), [{}], [], out)
    started = time.perf_counter()
    rows = batch.execute(todo, out, workers=workers, ray_address=ray)
    elapsed = time.perf_counter() - started
    return elapsed, sum(r["success"] for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=os.path.join(ROOT, "trees", "examples", "panda_reach.yaml"))
    parser.add_argument("--episodes", type=int, default=80)
    args = parser.parse_args()
    print(
        f"scenario {os.path.relpath(args.scenario, ROOT)}, {args.episodes} episodes, {os.cpu_count()} cores"
    )
    print(f"{'backend':<22}{'seconds':>9}{'episodes/min':>14}{'speed-up':>10}{'successes':>11}")
    with tempfile.TemporaryDirectory() as workdir:
        base = None
        runs = [("local, 1 worker", 1, None), ("local, 2 workers", 2, None)]
        if importlib.util.find_spec("ray") is not None:
            runs.append(("ray local, 2 CPUs", 2, "local"))
        else:
            print("ray: not installed (pip install '.[ray]'), skipped")
        for name, workers, ray in runs:
            elapsed, ok = measure(args.scenario, args.episodes, workers, ray, workdir)
            rate = args.episodes / elapsed * 60
            base = base or rate
            print(f"{name:<22}{elapsed:>9.2f}{rate:>14.1f}{rate / base:>9.2f}x{ok:>11}")
    print("goal: 2 workers >= 1.8x one worker (ray includes starting the local instance)")


if __name__ == "__main__":
    main()
