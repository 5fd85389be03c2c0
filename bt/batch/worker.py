"""A supervised worker process: runs the episodes sent down its pipe, and is replaced when it dies.

The parent keeps one :class:`WorkerSlot` per worker. A slot sends an episode, hears ``started`` when the
worker begins it (the wall deadline of ``--episode-timeout`` counts from there) and then its result line.
When the process dies instead (a segfault in pybullet, the OOM killer, ``kill -9``), the slot turns the
exit status into a ``crashed`` result line and starts a fresh process; past the deadline it kills the
worker and records ``timeout``. The local pool runs several slots; on Ray each Ray worker holds one.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import threading
import time
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection
from typing import Any

from bt.batch.episode import killed_row, run_episode
from bt.batch.plan import Episode

_PR_SET_PDEATHSIG = 1  # prctl(2), Linux


@dataclass(frozen=True)
class Attempt:
    """One run of an episode: number 1 first, then 2, 3, ... for each re-run after a crash."""

    episode: Episode
    number: int = 1


def _die_with_parent() -> None:
    """Linux: have the kernel kill this worker when its parent dies, so no episode runs on unobserved."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def _warm_up() -> None:
    """Import the runner and the built-in leaves before the first episode, so --episode-timeout measures
    episodes, not a fresh worker's imports (seconds on a loaded machine)."""
    from bt.registry import default_registry
    from bt.runner import Runner  # noqa: F401
    from bt.spec import Loader  # noqa: F401

    default_registry(())


def _serve(conn: Connection, die_with_parent: bool) -> None:
    """The worker's loop: an (episode, attempt) in, ``started`` and then the result line out; None ends it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it stops the batch, keeping results
    if die_with_parent:
        _die_with_parent()
    _warm_up()
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        episode, attempt = job
        try:
            conn.send(("started", os.getpid()))
            conn.send(("result", run_episode(episode, attempt)))
        except (BrokenPipeError, OSError):
            return


class WorkerSlot:
    """One worker process, its pipe and the attempt it runs."""

    def __init__(self, timeout: float | None = None) -> None:
        self.timeout = timeout
        self._context = get_context("spawn")  # pybullet and fork do not mix; spawn is the same on every OS
        self.attempt: Attempt | None = None
        self.started: float | None = None  # monotonic time the worker said it began the attempt
        self._dispatched = 0.0
        self.process: Any = None
        self.conn: Connection | None = None
        self.pid: int | None = None

    def _start(self) -> None:
        parent, child = self._context.Pipe(duplex=True)
        die_with_parent = threading.current_thread() is threading.main_thread()  # PDEATHSIG follows the thread
        self.process = self._context.Process(target=_serve, args=(child, die_with_parent), daemon=True,
                                             name="bt-batch-worker")
        self.process.start()
        child.close()
        self.conn, self.pid = parent, self.process.pid

    @property
    def busy(self) -> bool:
        return self.attempt is not None

    def waitables(self) -> list[Any]:
        """What :func:`multiprocessing.connection.wait` should watch: the pipe and the process's death."""
        if self.process is None:
            return []
        return [self.conn, self.process.sentinel]

    def submit(self, attempt: Attempt) -> None:
        """Hand an attempt to the worker (starting or replacing it when needed)."""
        if self.process is None or not self.process.is_alive():
            self._replace()
        try:
            self.conn.send((attempt.episode, attempt.number))
        except (BrokenPipeError, OSError):  # it died after its last result: start another
            self._replace()
            self.conn.send((attempt.episode, attempt.number))
        self.attempt, self.started, self._dispatched = attempt, None, time.monotonic()

    def deadline(self) -> float | None:
        if self.attempt is None or self.timeout is None or self.started is None:
            return None
        return self.started + self.timeout

    def collect(self) -> dict[str, Any] | None:
        """The result line of the running attempt once it ended (finished, crashed or timed out), else None."""
        if self.attempt is None:
            if self.process is not None and not self.process.is_alive():
                self._replace()  # died between episodes: nothing was running, nothing is lost
            return None
        try:
            while self.conn.poll():
                kind, payload = self.conn.recv()
                if kind == "started":
                    self.started = time.monotonic()
                else:
                    self.attempt = None
                    return payload
        except (EOFError, OSError, pickle.UnpicklingError):
            pass  # the pipe closed (or a message was cut off): the process is gone, handled below
        attempt = self.attempt
        wall = time.monotonic() - (self.started or self._dispatched)
        if not self.process.is_alive():
            self.process.join(5)
            row = killed_row(attempt.episode, attempt.number, "crashed", exitcode=self.process.exitcode,
                             wall_time=wall)
            self.attempt = None
            self._replace()
            return row
        deadline = self.deadline()
        if deadline is not None and time.monotonic() >= deadline:
            self.process.kill()
            self.process.join(5)
            row = killed_row(attempt.episode, attempt.number, "timeout", exitcode=self.process.exitcode,
                             wall_time=wall, timeout=self.timeout)
            self.attempt = None
            self._replace()
            return row
        return None

    def _replace(self) -> None:
        self._stop(kill=True)
        self._start()

    def _stop(self, kill: bool) -> None:
        if self.process is None:
            return
        if not kill and self.process.is_alive():
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self.process.join(2)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)
        self.conn.close()
        self.process = self.conn = self.pid = None

    def close(self) -> None:
        """End the worker: politely when idle, at once when it still runs an attempt (the batch is stopping)."""
        self._stop(kill=self.attempt is not None)
        self.attempt = None

    def run(self, attempt: Attempt, poll: float = 0.2) -> dict[str, Any]:
        """Run one attempt to its end and return its result line (what a Ray task does with its slot)."""
        from multiprocessing.connection import wait

        self.submit(attempt)
        while True:
            row = self.collect()
            if row is not None:
                return row
            deadline = self.deadline()
            wait(self.waitables(), timeout=poll if deadline is None else max(0.0, min(poll, deadline - time.monotonic())))
