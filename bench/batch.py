"""Batch throughput: episodes per minute with 1 and 2 local workers and on a local Ray instance; a soak mode.

Runs the same episodes (a physics scenario, by default the Panda example) three ways in one run and prints
episodes/minute and the speed-up against one worker. Ray is skipped with a message when not installed.

``--soak`` runs many short episodes (1,000 of the no-physics handshake by default) on 2 supervised local
workers and reports the workers' resident memory (RSS) at the start and the end, episodes per minute, and
the crashed or timed-out episodes: the pool must neither grow nor lose work over a long sweep.

Run: ``python bench/batch.py [--scenario FILE] [--episodes N]``
     ``python bench/batch.py --soak [--episodes 1000] [--workers 2]``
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


def _workers_rss_mib() -> dict[int, float]:
    """Resident memory of this process's worker processes (spawned children), by pid, from /proc."""
    rss: dict[int, float] = {}
    for task in os.listdir("/proc/self/task"):
        try:
            children = open(f"/proc/self/task/{task}/children").read().split()
        except OSError:
            continue
        for pid in children:
            try:
                cmdline = open(f"/proc/{pid}/cmdline", "rb").read()
                status = open(f"/proc/{pid}/status").read()
            except OSError:
                continue
            if b"spawn_main" not in cmdline:  # the multiprocessing resource tracker, not a worker
                continue
            kib = next(int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS:"))
            rss[int(pid)] = kib / 1024
    return rss


def soak(scenario: str, episodes: int, workers: int, workdir: str) -> None:
    out = os.path.join(workdir, "soak")
    todo = batch.plan(scenario, range(episodes), [{}], [], out)
    samples: list[dict[int, float]] = []
    outcomes: dict[str, int] = {}

    def on_result(row: dict) -> None:
        outcomes[row["outcome"]] = outcomes.get(row["outcome"], 0) + 1
        done = sum(outcomes.values())
        if done in (workers, episodes) or done % 100 == 0:
            samples.append(_workers_rss_mib())
            if done % 100 == 0:
                print(f"  {done:>5} episodes, workers' RSS (MiB): "
                      + ", ".join(f"{v:.1f}" for v in samples[-1].values()), flush=True)

    started = time.perf_counter()
    rows = batch.execute(todo, out, workers=workers, on_result=on_result)
    elapsed = time.perf_counter() - started
    first, last = samples[0], samples[-1]
    crashed = [r for r in rows if r["outcome"] in ("crashed", "timeout")]
    print(f"soak: {len(rows)} episodes of {os.path.relpath(scenario, ROOT)} on {workers} workers in {elapsed:.1f} s "
          f"= {len(rows) / elapsed * 60:.0f} episodes/min")
    print("workers' RSS at start (MiB): " + ", ".join(f"{v:.1f}" for v in first.values())
          + " | at end: " + ", ".join(f"{v:.1f}" for v in last.values())
          + f" | same processes: {sorted(first) == sorted(last)}")
    print(f"outcomes: {dict(sorted(outcomes.items()))}; crashed or timed out: {len(crashed)}"
          + (f" (seeds {[r['seed'] for r in crashed][:10]})" if crashed else ""))
    lines = sum(1 for _ in open(os.path.join(out, batch.EPISODES_FILE), encoding="utf-8"))
    print(f"{batch.EPISODES_FILE}: {lines} lines, {len(batch.latest_attempts(batch.read_results(out)))} episodes")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=None, help="default: panda_reach, or handshake with --soak")
    parser.add_argument("--episodes", type=int, default=None, help="default: 80, or 1000 with --soak")
    parser.add_argument("--soak", action="store_true", help="the soak run: many short episodes, RSS and crashes")
    parser.add_argument("--workers", type=int, default=2, help="workers of the soak run")
    args = parser.parse_args()
    if args.soak:
        scenario = args.scenario or os.path.join(ROOT, "trees", "examples", "handshake.yaml")
        with tempfile.TemporaryDirectory() as workdir:
            soak(scenario, args.episodes or 1000, args.workers, workdir)
        return
    args.scenario = args.scenario or os.path.join(ROOT, "trees", "examples", "panda_reach.yaml")
    args.episodes = args.episodes or 80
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
