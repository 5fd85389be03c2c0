"""``OUT/episodes.jsonl``: one JSON line per finished attempt, each written whole and at once.

A line is appended with a single ``write`` on a file opened ``O_APPEND``, so a reader (``bt report`` on a
batch that is still running) sees whole lines, and a process killed mid-write leaves at most one partial last
line, which :func:`repair` drops before a ``--resume`` runs that episode again. When the disk is full, the
partial line is cut off again and :class:`ResultsWriteError` names the file.
"""

from __future__ import annotations

import errno
import json
import os
from typing import Any

from bt.batch.plan import episode_key

EPISODES_FILE = "episodes.jsonl"
RUNNING_FILE = "running.json"  # present while a bt batch writes into the folder


class ResultsWriteError(Exception):
    """A result line (or an episode's trace) could not be written; the lines before it are intact."""

    def __init__(self, path: str, reason: str, recorded: int) -> None:
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.recorded = path, reason, recorded

    @property
    def no_space(self) -> bool:
        return "no space" in self.reason.lower()


class ResultsFormatError(Exception):
    """A line other than the last of a results file is not a JSON object (the file was edited or damaged)."""


class ResultsFile:
    """Appends result lines to ``path``: one ``os.write`` per line, no buffering in this process."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.recorded = 0
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def append(self, row: dict[str, Any]) -> None:
        """Write ``row`` as one line.

        Raises:
            ResultsWriteError: The write failed (e.g. ENOSPC); what it wrote of the line is cut off again.
        """
        data = memoryview((json.dumps(row, sort_keys=True) + "\n").encode())
        start = os.fstat(self._fd).st_size
        try:
            while data:  # a regular file takes the line in one write unless the disk fills during it
                data = data[os.write(self._fd, data):]
        except OSError as exc:
            try:
                os.ftruncate(self._fd, start)
            except OSError:
                pass
            reason = "no space left on device" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
            raise ResultsWriteError(self.path, reason, self.recorded) from None
        self.recorded += 1

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def repair(out: str) -> int:
    """Drop a partial last line (a batch killed mid-write); returns how many bytes were dropped."""
    path = os.path.join(out, EPISODES_FILE)
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return 0
    with open(path, "rb+") as handle:
        size = handle.seek(0, os.SEEK_END)
        handle.seek(max(0, size - 1))
        if handle.read(1) == b"\n":
            return 0
        keep = 0
        position = size
        while position > 0 and not keep:  # find the last newline, a block at a time from the end
            start = max(0, position - 65536)
            handle.seek(start)
            block = handle.read(position - start)
            newline = block.rfind(b"\n")
            if newline >= 0:
                keep = start + newline + 1
            position = start
        handle.truncate(keep)
        return size - keep


def read_results(out: str) -> list[dict[str, Any]]:
    """Every attempt line of a batch directory, in file order; a partial last line (a write under way) is left out.

    Raises:
        ResultsFormatError: When another line is not a JSON object.
    """
    path = os.path.join(out, EPISODES_FILE)
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8", errors="replace") as handle:
        lines = handle.read().split("\n")
    complete = lines[:-1]  # text after the last newline is a line still being written (or cut off)
    rows = []
    for number, line in enumerate(complete, start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ResultsFormatError(f"{path}:{number}: not a JSON line: {exc.msg}") from None
        if not isinstance(row, dict) or "seed" not in row or "params" not in row:
            raise ResultsFormatError(f"{path}:{number}: not an episode result")
        rows.append(row)
    return rows


def latest_attempts(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Each episode's last attempt, by episode key."""
    latest: dict[str, dict[str, Any]] = {}
    for row in rows:
        key = episode_key(row["params"], row["seed"])
        if key not in latest or row.get("attempt", 1) >= latest[key].get("attempt", 1):
            latest[key] = row
    return latest


def mark_running(out: str, planned: int) -> None:
    """Note in OUT that this process is running a batch of ``planned`` episodes (for ``bt report``)."""
    with open(os.path.join(out, RUNNING_FILE), "w", encoding="utf-8") as handle:
        json.dump({"pid": os.getpid(), "planned": planned}, handle)


def clear_running(out: str) -> None:
    try:
        os.remove(os.path.join(out, RUNNING_FILE))
    except FileNotFoundError:
        pass


def running_batch(out: str) -> dict[str, Any] | None:
    """``{"pid", "planned"}`` of the batch still writing into OUT, or None (none, or its process is gone)."""
    try:
        with open(os.path.join(out, RUNNING_FILE), encoding="utf-8") as handle:
            state = json.load(handle)
        os.kill(int(state["pid"]), 0)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return state
