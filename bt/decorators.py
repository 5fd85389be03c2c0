"""Decorators that wait, on the simulation clock.

py_trees' own ``Timeout`` reads the wall clock; these read :class:`bt.clock.SimClock`, which the runner hands
to every node through ``setup(context)`` (:class:`bt.context.LeafContext`). A tree therefore behaves the same at 0.1x and at 100x real time.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from bt.clock import SimClock
from bt.context import LeafContext


class _ClockedDecorator(py_trees.decorators.Decorator):
    """A decorator that reads the sim clock given to ``setup``."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour) -> None:
        super().__init__(name=name, child=child)
        self.clock: SimClock | None = None

    def setup(self, context: LeafContext, **kwargs: Any) -> None:
        self.clock = context.need("clock")

    @property
    def now(self) -> float:
        assert self.clock is not None, "setup() was not called"
        return self.clock.now


class _TimedDecorator(_ClockedDecorator):
    """A clocked decorator measuring ``duration`` sim seconds from the child's start."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float) -> None:
        super().__init__(name=name, child=child)
        if duration < 0:
            raise ValueError("duration must be >= 0")
        self.duration = float(duration)
        self.started_at = 0.0

    @property
    def elapsed(self) -> float:
        """Sim seconds since the child started."""
        return self.now - self.started_at


class Timeout(_TimedDecorator):
    """Fail the child if it has not finished after ``duration`` sim seconds.

    Args:
        name: Node name.
        child: The decorated node.
        duration: Sim seconds allowed from the child's start.
    """

    def initialise(self) -> None:
        self.started_at = self.now
        self.feedback_message = ""

    def update(self) -> Status:
        if self.decorated.status in (Status.SUCCESS, Status.FAILURE):
            return self.decorated.status
        elapsed = self.now - self.started_at
        if elapsed >= self.duration - 1e-9:
            self.feedback_message = f"timed out after {elapsed:.3f} s sim time"
            return Status.FAILURE
        self.feedback_message = f"{elapsed:.2f}/{self.duration:.2f} s"
        return self.decorated.status

    def tick(self):  # type: ignore[override]
        # Check the deadline before ticking the child, so an expired child is stopped, not ticked once more.
        if self.status == Status.RUNNING and self.now - self.started_at >= self.duration - 1e-9:
            self.logger.debug(f"{self.__class__.__name__}.tick() [timeout]")
            self.feedback_message = f"timed out after {self.now - self.started_at:.3f} s sim time"
            self.stop(Status.FAILURE)
            yield self
            return
        yield from super().tick()


class Delay(_TimedDecorator):
    """Return RUNNING for ``duration`` sim seconds, then tick the child and pass its status through.

    Args:
        name: Node name.
        child: The decorated node.
        duration: Sim seconds to wait before the child starts.
    """

    def initialise(self) -> None:
        self.started_at = self.now

    def tick(self):  # type: ignore[override]
        if self.status != Status.RUNNING:
            self.initialise()
        if self.now - self.started_at < self.duration - 1e-9:
            self.status = Status.RUNNING
            self.feedback_message = f"delaying {self.duration - (self.now - self.started_at):.2f} s"
            yield self
            return
        self.feedback_message = ""
        yield from self.decorated.tick()
        new_status = self.decorated.status
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:
        return self.decorated.status


class Retry(_ClockedDecorator):
    """Re-run a failed child up to ``attempts`` times in all, waiting ``delay`` sim seconds between attempts.

    Args:
        name: Node name.
        child: The decorated node.
        attempts: Total attempts (>= 1).
        delay: Sim seconds to wait after a failure before the next attempt.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, attempts: int, delay: float = 0.0) -> None:
        super().__init__(name=name, child=child)
        if attempts < 1:
            raise ValueError("attempts must be >= 1")
        if delay < 0:
            raise ValueError("delay must be >= 0")
        self.attempts = int(attempts)
        self.delay = float(delay)
        self.failures = 0
        self.resume_at: float | None = None

    def initialise(self) -> None:
        self.failures = 0
        self.resume_at = None

    def tick(self):  # type: ignore[override]
        if self.status != Status.RUNNING:
            self.initialise()
        if self.resume_at is not None:
            if self.now < self.resume_at - 1e-9:
                self.status = Status.RUNNING
                yield self
                return
            self.resume_at = None
        yield from self.decorated.tick()
        child = self.decorated.status
        new_status = child
        if child == Status.FAILURE:
            self.failures += 1
            if self.failures < self.attempts:
                self.feedback_message = f"attempt {self.failures + 1} of {self.attempts}"
                self.resume_at = self.now + self.delay
                new_status = Status.RUNNING
            else:
                self.feedback_message = f"failed {self.failures} of {self.attempts} attempts"
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:
        return self.status
