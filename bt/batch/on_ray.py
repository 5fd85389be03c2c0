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
import socket
import sys
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from bt.batch.episode import killed_row
from bt.batch.worker import Attempt, WorkerSlot
from bt.errors import Location, SpecError, SpecErrors

POLL_S = 0.2
ALIVE_CHECK_S = 2.0  # how often the driver asks whether its Ray instance still has a live node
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
    instance = _Instance(ray.get_runtime_context().gcs_address)
    checked = time.monotonic()
    lost = False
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
                    if instance.gone():  # the whole instance going down is not this episode's crash
                        raise RayLostError("the Ray instance stopped mid-batch (its workers died)") from None
                    row = killed_row(attempt.episode, attempt.number, "crashed", exitcode=None,
                                     wall_time=time.monotonic() - submitted)
                again = finish(attempt, row)
                if again is not None:
                    queue.appendleft(again)
            if should_stop():
                raise Interrupted()
            if time.monotonic() - checked > ALIVE_CHECK_S:
                checked = time.monotonic()
                if instance.gone():
                    raise RayLostError("the Ray instance stopped mid-batch (its GCS server is unreachable)")
    except RayLostError:
        lost = True
        raise
    except RayError as exc:
        lost = True
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise RayLostError(f"the Ray instance stopped mid-batch ({type(exc).__name__}: {first[:160]})") from None
    finally:
        for ref in running if not lost else ():
            ray.cancel(ref, force=True)
        if started_here or lost:
            ray.shutdown()


class _Instance:
    """Watches the Ray instance's GCS server: a driver whose GCS is gone gets no error from ``ray.wait``, and
    Ray ends the whole process after a minute, so the batch notices first and stops with its own error."""

    def __init__(self, gcs_address: str) -> None:
        host, _, port = gcs_address.rpartition(":")
        self.address = (host, int(port))

    def gone(self, tries: int = 2, pause: float = 1.0) -> bool:
        """True when ``tries`` connections to the GCS in a row fail (one may be a busy machine's hiccup)."""
        for attempt in range(tries):
            try:
                socket.create_connection(self.address, timeout=2.0).close()
                return False
            except OSError:
                if attempt + 1 < tries:
                    time.sleep(pause)
        return True
