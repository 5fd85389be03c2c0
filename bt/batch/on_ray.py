"""The Ray backend: the same attempts as the local pool, as Ray tasks, each in a supervised worker slot.

A task does not run the episode in the Ray worker itself: it hands it to a :class:`WorkerSlot` that the Ray
worker keeps between tasks. So a segfaulting episode or one past ``--episode-timeout`` gives the same
``crashed``/``timeout`` line (signal included) as locally, and the Ray worker survives it. When a Ray worker
dies all the same (OOM killer, ``kill -9`` of the Ray worker), Ray reports ``WorkerCrashedError``; that
attempt is recorded as ``crashed`` ("worker lost"). Re-runs of crashed attempts (``--retry-crashed``) are
new tasks submitted by this driver rather than Ray's silent ``max_retries``, so every attempt is recorded,
as locally, and the results equal the local pool's for the same seeds.
"""

from __future__ import annotations

import os
import sys
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from bt.batch.episode import killed_row
from bt.batch.worker import Attempt, WorkerSlot
from bt.errors import Location, SpecError, SpecErrors

POLL_S = 0.2
_SLOT: WorkerSlot | None = None  # one per Ray worker process, kept between tasks


class RayLostError(Exception):
    """The Ray instance went away mid-batch (stopped, or its head node died)."""


def run_attempt(episode: Any, number: int, timeout: float | None) -> dict[str, Any]:
    """The Ray task: run one attempt in this Ray worker's slot and return its result line."""
    global _SLOT
    if _SLOT is None or _SLOT.timeout != timeout:
        if _SLOT is not None:
            _SLOT.close()
        _SLOT = WorkerSlot(timeout)
    return _SLOT.run(Attempt(episode, number))


def _connect(address: str, workers: int) -> bool:
    """Start or join Ray; True when this call started it (and should shut it down)."""
    try:
        import ray
    except ImportError:
        raise SpecErrors([SpecError(Location("--ray"), "Ray is not installed", hint="pip install '.[ray]'")]) from None
    if ray.is_initialized():
        return False
    try:
        if address == "local":
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False,
                     runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}})
        else:
            ray.init(address=address, log_to_driver=False,
                     runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}})
    except ConnectionError as exc:
        raise SpecErrors([SpecError(Location(f"--ray {address}"), f"cannot reach a Ray instance: {exc}")]) from None
    return True


def run_ray(queue: deque[Attempt], address: str, workers: int,
            finish: Callable[[Attempt, dict[str, Any]], Attempt | None], should_stop: Callable[[], bool],
            timeout: float | None) -> None:
    """Run every attempt in ``queue`` on Ray, at most ``workers`` at a time.

    Raises:
        RayLostError: The Ray instance stopped; every result line recorded before is kept.
        Interrupted: (from ``bt.batch``) when ``should_stop`` says so.
    """
    from bt.batch import Interrupted

    started_here = _connect(address, workers)
    import ray
    from ray.exceptions import RayError, WorkerCrashedError

    remote = ray.remote(num_cpus=1, max_retries=0)(run_attempt)
    running: dict[Any, tuple[Attempt, float]] = {}
    try:
        while queue or running:
            while queue and len(running) < max(1, workers):
                attempt = queue.popleft()
                running[remote.remote(attempt.episode, attempt.number, timeout)] = (attempt, time.monotonic())
            done, _ = ray.wait(list(running), num_returns=1, timeout=POLL_S)
            for ref in done:
                attempt, submitted = running.pop(ref)
                try:
                    row = ray.get(ref)
                except WorkerCrashedError:
                    row = killed_row(attempt.episode, attempt.number, "crashed", exitcode=None,
                                     wall_time=time.monotonic() - submitted)
                again = finish(attempt, row)
                if again is not None:
                    queue.appendleft(again)
            if should_stop():
                raise Interrupted()
            if not _alive(ray):
                raise RayLostError("the Ray instance stopped")
    except RayError as exc:
        raise RayLostError(f"Ray failed: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}") from None
    finally:
        for ref in running:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - the instance may be gone already
                pass
        if started_here:
            ray.shutdown()


def _alive(ray: Any) -> bool:
    """Whether this driver still reaches a live node of its Ray instance."""
    try:
        return any(node.get("Alive") for node in ray.nodes())
    except Exception:  # noqa: BLE001 - any failure to ask means it is gone
        return False
