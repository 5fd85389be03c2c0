"""Batch evaluation: many seeded episodes of a scenario over a parameter grid, locally or on Ray.

Every episode runs in a worker process of its own (pybullet clients do not share), writes its own trace,
and becomes one JSON line in ``OUT/episodes.jsonl`` the moment it finishes, so an interrupted batch keeps
every finished episode and ``--resume`` skips them. The local process pool is the default; with ``--ray`` the
very same episode function runs as Ray tasks, so results are identical for the same seeds and parameters.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from typing import Any

from bt.errors import Location, SpecError, SpecErrors
from bt.overrides import parse_assignment

EPISODES_FILE = "episodes.jsonl"


@dataclass(frozen=True)
class Episode:
    """One run to do: everything a worker needs, picklable."""

    scenario: str
    seed: int
    params: dict[str, Any]  # the grid values of this parameter set
    fixed: tuple[str, ...]  # --set assignments shared by every episode
    trace: str
    plugins: tuple[str, ...] = ()
    max_sim_time: float | None = None

    @property
    def key(self) -> str:
        return episode_key(self.params, self.seed)

    def assignments(self) -> list[str]:
        return override_assignments(self.fixed, self.params)


def override_assignments(fixed: Sequence[str], params: dict[str, Any]) -> list[str]:
    """The ``--set`` assignments of an episode: the fixed ones, then its grid values."""
    return [*fixed, *(f"{k}={json.dumps(v)}" for k, v in sorted(params.items()))]


def episode_key(params: dict[str, Any], seed: int) -> str:
    """The identity of an episode in a results file."""
    return json.dumps({"params": params, "seed": seed}, sort_keys=True)


def parse_seeds(text: str) -> list[int]:
    """``0:50`` (half-open range), ``3,5,8`` or ``20`` (= 0:20).

    Raises:
        SpecErrors: On anything else.
    """
    where = Location(f"--seeds {text}")
    try:
        if ":" in text:
            start, stop = (int(part) for part in text.split(":", 1))
            seeds = list(range(start, stop))
        elif "," in text:
            seeds = [int(part) for part in text.split(",") if part.strip()]
        else:
            seeds = list(range(int(text)))
    except ValueError:
        raise SpecErrors([SpecError(where, "seeds are A:B, a comma list, or a count")]) from None
    if not seeds:
        raise SpecErrors([SpecError(where, "no seeds in that range")])
    if min(seeds) < 0:
        raise SpecErrors([SpecError(where, "seeds are >= 0")])
    return seeds


def parse_grid(items: Sequence[str]) -> list[dict[str, Any]]:
    """``key=v1,v2`` per item -> the cartesian product as a list of parameter dicts (one empty dict if none).

    Raises:
        SpecErrors: On a malformed item.
    """
    axes: list[tuple[str, list[Any]]] = []
    for item in items:
        where = Location(f"--grid {item}")
        if "=" not in item:
            raise SpecErrors([SpecError(where, "a grid axis is path=v1,v2,... (scalar values)")])
        path, raw_values = item.split("=", 1)
        raws = raw_values.split(",")
        if any(not raw.strip() for raw in raws):
            raise SpecErrors([SpecError(where, "empty value in the grid")])
        axes.append((path.strip(), [parse_assignment(f"{path}={raw}")[1].plain() for raw in raws]))
    if not axes:
        return [{}]
    keys = [k for k, _ in axes]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in axes))]


def _trace_name(params: dict[str, Any], seed: int) -> str:
    if not params:
        return f"seed{seed:05d}.jsonl"
    label = "_".join(f"{k.split('.')[-1]}={v}" for k, v in sorted(params.items()))
    safe = "".join(c if c.isalnum() or c in "=._-" else "-" for c in label)[:80]
    digest = hashlib.sha1(json.dumps(params, sort_keys=True).encode()).hexdigest()[:8]
    return os.path.join(f"{safe}_{digest}", f"seed{seed:05d}.jsonl")


def plan(scenario: str, seeds: Iterable[int], grid: list[dict[str, Any]], fixed: Sequence[str], out: str,
         plugins: Sequence[str] = (), max_sim_time: float | None = None) -> list[Episode]:
    """Every episode of a batch, parameter set by parameter set, seed by seed."""
    episodes = []
    for params in grid:
        for seed in seeds:
            trace = os.path.join(out, "traces", _trace_name(params, seed))
            episodes.append(Episode(os.path.abspath(scenario), seed, params, tuple(fixed), trace,
                                    tuple(plugins), max_sim_time))
    return episodes


def run_episode(episode: Episode) -> dict[str, Any]:
    """Run one episode (in a worker) and return its result line."""
    from bt.registry import default_registry
    from bt.runner import Runner
    from bt.spec import Loader
    from bt.trace import read_trace

    os.makedirs(os.path.dirname(episode.trace), exist_ok=True)
    record: dict[str, Any] = {"seed": episode.seed, "params": episode.params, "set": list(episode.fixed),
                              "trace": episode.trace}
    started = time.perf_counter()
    try:
        loader = Loader(default_registry(episode.plugins))
        scenario = loader.load_scenario(episode.scenario, overrides=episode.assignments())
        result = Runner(scenario, seed=episode.seed, trace_path=episode.trace,
                        max_sim_time=episode.max_sim_time).run()
    except SpecErrors as exc:
        record.update(success=False, exit_code=2, exit_reason="invalid", failure=exc.errors[0].format(),
                      roots={}, criteria={}, sim_time=0.0, ticks=0, wall_time=time.perf_counter() - started)
        return record
    except Exception as exc:  # noqa: BLE001 - one broken episode must not end the batch
        record.update(success=False, exit_code=1, exit_reason="crashed", failure=f"crashed: {type(exc).__name__}",
                      error=f"{type(exc).__name__}: {exc}", roots={}, criteria={}, sim_time=0.0, ticks=0,
                      wall_time=time.perf_counter() - started)
        return record
    success = result.success if result.success is not None else result.exit_code == 0
    record.update(
        success=bool(success and result.exit_code == 0),
        exit_code=result.exit_code,
        exit_reason=result.exit_reason,
        roots=result.roots,
        criteria=result.criteria,
        failed_criteria=result.failed_criteria,
        sim_time=result.sim_time,
        ticks=result.ticks,
        wall_time=time.perf_counter() - started,
    )
    record["failure"] = None if record["success"] else failure_reason(read_trace(episode.trace), record)
    return record


def failure_reason(records: list[dict[str, Any]], result: dict[str, Any]) -> str:
    """A short, groupable reason for a failed episode, from its trace."""
    header = records[0]
    leaves = {n["path"] for nodes in header.get("nodes", {}).values() for n in nodes if n["kind"] == "leaf"}
    first_failed: dict[str, str] = {}  # agent -> the first leaf (else deepest node) that failed
    running: dict[str, str] = {}
    errors: dict[str, str] = {}
    feedback: dict[str, str] = {}
    for record in records:
        if record.get("type") != "tick":
            continue
        for agent, changes in record.get("agents", {}).items():
            failed_now = [p for p, s in changes.items() if s == "FAILURE"]
            if failed_now and agent not in first_failed:
                failed_leaves = [p for p in failed_now if p in leaves]
                first_failed[agent] = failed_leaves[0] if failed_leaves else max(failed_now, key=lambda p: p.count("/"))
            for path, status in changes.items():
                if status == "RUNNING" and path in leaves:
                    running[agent] = path
        for error in record.get("errors", []):
            errors.setdefault(error["path"], error["error"])
        feedback.update(record.get("feedback", {}))
    roots = result.get("roots", {})
    failed = [a for a, s in roots.items() if s == "FAILURE"]
    if failed:
        agent = failed[0]
        path = first_failed.get(agent, agent)
        generic = "/".join(p.split("#")[0] for p in path.split("/")[1:]) or path  # the same for every agent
        if path in errors:
            return f"failed: {generic} ({errors[path].split(':')[0]})"
        detail = feedback.get(path, "")
        if "broken" in detail:
            detail = "barrier broken: " + ("timeout" if "timed out" in detail else detail.split(": ", 2)[-1][:40])
        return f"failed: {generic}" + (f" ({detail})" if detail else "")
    if result.get("exit_reason") == "max_sim_time":
        stuck = [running[a] for a, s in roots.items() if s == "RUNNING" and a in running]
        where = "/".join(stuck[0].split("/")[1:]) if stuck else "?"
        return f"max_sim_time in {where}"
    failed_criteria = result.get("failed_criteria") or []
    if failed_criteria:
        return "criteria: " + ", ".join(sorted(failed_criteria))
    return str(result.get("exit_reason", "unknown"))


CONFIG_FILE = "batch.json"


def batch_config(scenario: str, fixed: Sequence[str], plugins: Sequence[str], max_sim_time: float | None) -> dict:
    """What besides (params, seed) decides an episode's result; --resume requires it unchanged."""
    return {"scenario": os.path.abspath(scenario), "set": list(fixed), "plugins": list(plugins),
            "max_sim_time": max_sim_time}


def config_mismatch(out: str, config: dict[str, Any]) -> str | None:
    """How ``config`` differs from the one recorded in OUT (None when equal or none is recorded)."""
    path = os.path.join(out, CONFIG_FILE)
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as handle:
        recorded = json.load(handle)
    changed = [k for k in sorted(set(recorded) | set(config)) if recorded.get(k) != config.get(k)]
    return ", ".join(f"{k}: {recorded.get(k)!r} then, {config.get(k)!r} now" for k in changed) or None


def record_config(out: str, config: dict[str, Any]) -> None:
    """Record the configuration the results in OUT are made with."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, CONFIG_FILE), "w", encoding="utf-8") as handle:
        json.dump(config, handle, indent=2)


def read_results(out: str) -> list[dict[str, Any]]:
    """The episode lines of a batch directory (a truncated last line is ignored)."""
    path = os.path.join(out, EPISODES_FILE)
    if not os.path.exists(path):
        return []
    rows = []
    with open(path, encoding="utf-8") as handle:
        for line in handle:
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass
class SetSummary:
    """Success statistics of one parameter set."""

    params: dict[str, Any]
    episodes: int
    successes: int
    rate: float
    low: float
    high: float
    median_sim_time_success: float | None
    median_wall_time: float
    failures: dict[str, int] = field(default_factory=dict)


def summarise(rows: list[dict[str, Any]]) -> list[SetSummary]:
    """Group episode lines by parameter set (in first-seen order of sorted keys)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in sorted(rows, key=lambda r: (json.dumps(r["params"], sort_keys=True), r["seed"])):
        groups.setdefault(json.dumps(row["params"], sort_keys=True), []).append(row)
    out = []
    for key, group in groups.items():
        wins = sum(1 for r in group if r["success"])
        low, high = wilson_interval(wins, len(group))
        times = [r["sim_time"] for r in group if r["success"]]
        failures: dict[str, int] = {}
        for r in group:
            if not r["success"]:
                failures[r.get("failure") or "unknown"] = failures.get(r.get("failure") or "unknown", 0) + 1
        out.append(SetSummary(json.loads(key), len(group), wins, wins / len(group), low, high,
                              statistics.median(times) if times else None,
                              statistics.median(r["wall_time"] for r in group), failures))
    return out


def format_summary(summaries: list[SetSummary]) -> str:
    """The summary table ``bt batch`` prints."""
    header = f"{'parameters':<40} {'n':>4} {'ok':>4} {'rate':>6} {'95% CI':>15} {'t_ok(s)':>8} {'wall(s)':>8}"
    lines = [header, "-" * len(header)]
    for s in summaries:
        params = ", ".join(f"{k}={v}" for k, v in s.params.items()) or "(defaults)"
        t_ok = f"{s.median_sim_time_success:.2f}" if s.median_sim_time_success is not None else "-"
        lines.append(f"{params[:40]:<40} {s.episodes:>4} {s.successes:>4} {s.rate:>6.0%} "
                     f"{f'[{s.low:.0%}, {s.high:.0%}]':>15} {t_ok:>8} {s.median_wall_time:>8.2f}")
        for reason, count in sorted(s.failures.items(), key=lambda kv: -kv[1]):
            lines.append(f"    {count:>3} x {reason}")
    return "\n".join(lines)


class Progress:
    """A progress bar with an ETA on a terminal; a line per tenth of the work otherwise."""

    def __init__(self, total: int, stream=sys.stderr, enabled: bool = True) -> None:
        self.total, self.stream, self.enabled = total, stream, enabled
        self.done = self.ok = 0
        self.started = time.perf_counter()
        self.tty = stream.isatty()
        self.last_decile = -1

    def update(self, success: bool) -> None:
        self.done += 1
        self.ok += int(success)
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done)
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        text = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} episodes, "
                f"{self.ok} ok, {elapsed:.0f}s elapsed, ETA {eta:.0f}s")
        if self.tty:
            self.stream.write("\r" + text)
            if self.done == self.total:
                self.stream.write("\n")
        else:
            decile = (10 * self.done) // max(self.total, 1)
            if decile != self.last_decile:
                self.last_decile = decile
                self.stream.write(text + "\n")
        self.stream.flush()


class Interrupted(Exception):
    """The batch was stopped by a signal; finished episodes are saved."""


def execute(episodes: list[Episode], out: str, *, workers: int = 1, ray_address: str | None = None,
            on_result: Callable[[dict[str, Any]], None] | None = None,
            should_stop: Callable[[], bool] = lambda: False) -> list[dict[str, Any]]:
    """Run episodes and append each result line to ``OUT/episodes.jsonl`` as it arrives.

    Args:
        episodes: What to run (already filtered for --resume).
        out: The batch directory.
        workers: Local worker processes.
        ray_address: Run on Ray instead: ``local`` starts a local instance, ``auto`` joins a running
            cluster, anything else is a cluster address.
        on_result: Called with each result line (progress display).
        should_stop: Polled between results; True stops the batch (raises :class:`Interrupted`).
    """
    os.makedirs(out, exist_ok=True)
    results: list[dict[str, Any]] = []
    path = os.path.join(out, EPISODES_FILE)
    if os.path.exists(path) and os.path.getsize(path) > 0:
        with open(path, "rb") as handle:
            handle.seek(-1, os.SEEK_END)
            torn = handle.read(1) != b"\n"
        if torn:  # a hard kill left half a line: end it so the next result starts on its own line
            with open(path, "a", encoding="utf-8") as handle:
                handle.write("\n")
    with open(path, "a", encoding="utf-8") as sink:

        def keep(row: dict[str, Any]) -> None:
            sink.write(json.dumps(row, sort_keys=True) + "\n")
            sink.flush()
            results.append(row)
            if on_result is not None:
                on_result(row)

        if ray_address is not None:
            _execute_ray(episodes, ray_address, workers, keep, should_stop)
        else:
            _execute_local(episodes, workers, keep, should_stop)
    return results


def _ignore_interrupts() -> None:
    """Workers leave Ctrl-C to the parent, which stops the batch and keeps what finished."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _execute_local(episodes: list[Episode], workers: int, keep: Callable[[dict[str, Any]], None],
                   should_stop: Callable[[], bool]) -> None:
    if not episodes:
        return
    pool = ProcessPoolExecutor(max_workers=max(1, workers), mp_context=get_context("spawn"),
                               initializer=_ignore_interrupts)
    pending: set[Future] = set()
    queue = list(episodes)
    try:
        while queue or pending:
            while queue and len(pending) < 2 * max(1, workers):
                pending.add(pool.submit(run_episode, queue.pop(0)))
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in done:
                keep(future.result())
            if should_stop():
                raise Interrupted()
    finally:
        for future in pending:
            future.cancel()
        processes = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            if process.is_alive():
                process.terminate()


def _execute_ray(episodes: list[Episode], address: str, workers: int, keep: Callable[[dict[str, Any]], None],
                 should_stop: Callable[[], bool]) -> None:
    try:
        import ray
    except ImportError:
        raise SpecErrors([SpecError(Location("--ray"), "Ray is not installed", hint="pip install '.[ray]'")]) from None
    started_here = not ray.is_initialized()
    if started_here:
        if address == "local":
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False,
                     runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}})
        else:
            ray.init(address=address, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(run_episode)
    refs = [remote.remote(e) for e in episodes]
    try:
        while refs:
            done, refs = ray.wait(refs, num_returns=1, timeout=0.2)
            for ref in done:
                keep(ray.get(ref))
            if should_stop():
                raise Interrupted()
    finally:
        for ref in refs:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()


def summary_json(summaries: list[SetSummary]) -> list[dict[str, Any]]:
    return [asdict(s) for s in summaries]
