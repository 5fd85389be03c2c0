"""Batch evaluation: many seeded episodes of a scenario over a parameter grid, locally or on Ray.

Every episode runs in a supervised worker process (pybullet clients do not share), writes its own trace,
and becomes one JSON line in ``OUT/episodes.jsonl`` the moment it ends, so an interrupted batch keeps every
finished episode and ``--resume`` skips them. A worker that dies (segfault, OOM killer, ``kill -9``) or runs
past ``--episode-timeout`` is an episode result (``crashed``/``timeout``), not the end of the batch: the
worker is replaced and the others go on. With ``--ray`` the very same attempts run as Ray tasks, so results
are identical for the same seeds and parameters.

Modules: :mod:`~bt.batch.plan` (seeds, grid, episodes), :mod:`~bt.batch.episode` (one episode, result
lines), :mod:`~bt.batch.worker` (a supervised worker), :mod:`~bt.batch.local` (the local pool),
:mod:`~bt.batch.on_ray` (Ray), :mod:`~bt.batch.results` (the results file), :mod:`~bt.batch.summary`.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable
from typing import Any

from bt.batch.episode import NO_SPACE, failure_reason, run_episode
from bt.batch.on_ray import RayLostError
from bt.batch.plan import (
    CONFIG_FILE,
    Episode,
    batch_config,
    config_mismatch,
    episode_key,
    override_assignments,
    parse_grid,
    parse_seeds,
    plan,
    record_config,
)
from bt.batch.results import (
    EPISODES_FILE,
    ResultsFile,
    ResultsFormatError,
    ResultsWriteError,
    clear_running,
    latest_attempts,
    mark_running,
    read_results,
    repair,
    running_batch,
)
from bt.batch.summary import Progress, SetSummary, format_summary, summarise, summary_json, wilson_interval
from bt.batch.worker import Attempt

__all__ = [
    "CONFIG_FILE", "EPISODES_FILE", "Attempt", "Episode", "Interrupted", "Progress", "RayLostError", "ResultsFile",
    "ResultsFormatError", "ResultsWriteError", "SetSummary", "batch_config", "clear_running", "config_mismatch", "episode_key",
    "execute", "failure_reason", "format_summary", "latest_attempts", "mark_running", "override_assignments", "parse_grid",
    "parse_seeds", "plan", "read_results", "record_config", "repair", "resume_state", "run_episode", "running_batch",
    "summarise", "summary_json", "will_retry", "wilson_interval",
]


class Interrupted(Exception):
    """The batch was stopped by a signal; finished episodes are saved."""


def will_retry(row: dict[str, Any], retry_crashed: int) -> bool:
    """Whether a result line is a crashed attempt that ``--retry-crashed N`` runs again (up to N re-runs)."""
    return row.get("outcome") == "crashed" and row.get("attempt", 1) <= retry_crashed


def resume_state(rows: list[dict[str, Any]], retry_crashed: int) -> tuple[set[str], dict[str, int]]:
    """From the recorded lines: the keys of episodes that are done, and the attempts made of those to re-run."""
    done: set[str] = set()
    attempts: dict[str, int] = {}
    for key, row in latest_attempts(rows).items():
        if will_retry(row, retry_crashed):
            attempts[key] = row.get("attempt", 1)
        else:
            done.add(key)
    return done, attempts


def execute(episodes: list[Episode], out: str, *, workers: int = 1, ray_address: str | None = None,
            on_result: Callable[[dict[str, Any]], None] | None = None,
            should_stop: Callable[[], bool] = lambda: False, episode_timeout: float | None = None,
            retry_crashed: int = 0, attempts_made: dict[str, int] | None = None) -> list[dict[str, Any]]:
    """Run episodes and append each attempt's result line to ``OUT/episodes.jsonl`` as it arrives.

    Args:
        episodes: What to run (already filtered for --resume).
        out: The batch directory.
        workers: Local worker processes (on Ray: tasks at a time).
        ray_address: Run on Ray instead: ``local`` starts a local instance, ``auto`` joins a running
            cluster, anything else is a cluster address.
        on_result: Called with each result line (progress display).
        should_stop: Polled between results; True stops the batch (raises :class:`Interrupted`).
        episode_timeout: Wall seconds an attempt may run before its worker is killed (``timeout``).
        retry_crashed: Re-run a crashed episode up to this many times; every attempt is a line.
        attempts_made: Attempts already recorded per episode key (a resumed batch re-running crashed ones).

    Raises:
        ResultsWriteError: A line or a trace could not be written (disk full); earlier lines are intact.
        Interrupted: See ``should_stop``.
    """
    made = attempts_made or {}
    queue = deque(Attempt(e, made.get(e.key, 0) + 1) for e in episodes)
    results: list[dict[str, Any]] = []
    repair(out)
    with ResultsFile(os.path.join(out, EPISODES_FILE)) as sink:

        def finish(attempt: Attempt, row: dict[str, Any]) -> Attempt | None:
            if row.get("outcome") == NO_SPACE:  # the trace, not the result line, hit the full disk
                raise ResultsWriteError(row["failure"].split(": no space")[0], "no space left on device",
                                        sink.recorded)
            sink.append(row)
            results.append(row)
            if on_result is not None:
                on_result(row)
            return Attempt(attempt.episode, attempt.number + 1) if will_retry(row, retry_crashed) else None

        if ray_address is not None:
            from bt.batch.on_ray import run_ray

            run_ray(queue, ray_address, workers, finish, should_stop, episode_timeout)
        else:
            from bt.batch.local import run_local

            run_local(queue, workers, finish, should_stop, episode_timeout)
    return results
