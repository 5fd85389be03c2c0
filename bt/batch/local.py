"""The local pool: a supervisor of one :class:`~bt.batch.worker.WorkerSlot` per worker.

Unlike :class:`concurrent.futures.ProcessPoolExecutor`, which breaks whole when one worker dies, each slot is
watched on its own: a dead worker becomes its episode's ``crashed`` line and is replaced, while the other
workers' episodes run on and are recorded.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from multiprocessing.connection import wait
from typing import Any

from bt.batch.worker import Attempt, WorkerSlot

POLL_S = 0.2  # how often should_stop is asked while every worker is busy


def run_local(queue: deque[Attempt], workers: int, finish: Callable[[Attempt, dict[str, Any]], Attempt | None],
              should_stop: Callable[[], bool], timeout: float | None) -> None:
    """Run every attempt in ``queue``; ``finish`` records a result line and may return a re-run.

    Raises:
        Interrupted: (from ``bt.batch``) when ``should_stop`` says so; running attempts are killed, unrecorded.
    """
    from bt.batch import Interrupted

    if not queue:
        return
    slots = [WorkerSlot(timeout) for _ in range(max(1, min(workers, len(queue))))]
    try:
        while queue or any(slot.busy for slot in slots):
            for slot in slots:
                if not slot.busy and queue:
                    slot.submit(queue.popleft())
            deadlines = [d for d in (slot.deadline() for slot in slots) if d is not None]
            pause = POLL_S if not deadlines else max(0.0, min(POLL_S, min(deadlines) - time.monotonic()))
            wait([w for slot in slots for w in slot.waitables()], timeout=pause)
            for slot in slots:
                attempt = slot.attempt
                row = slot.collect()
                if row is not None and attempt is not None:
                    again = finish(attempt, row)
                    if again is not None:
                        queue.appendleft(again)
            if should_stop():
                raise Interrupted()
    finally:
        for slot in slots:
            slot.close()
