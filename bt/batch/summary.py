"""Success statistics of a batch: Wilson intervals, failure reasons, the table ``bt batch`` prints, progress."""

from __future__ import annotations

import json
import math
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from bt.batch.results import latest_attempts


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
    retried: int = 0  # attempts of crashed episodes that were run again (each is its own line)


def summarise(rows: list[dict[str, Any]]) -> list[SetSummary]:
    """Group episodes by parameter set (in first-seen order of sorted keys); an episode counts by its last attempt.

    A crashed or timed-out episode is a failure with its own reason (``crashed: SIGSEGV``, ``timeout: ...``).
    """
    groups: dict[str, list[dict[str, Any]]] = {}
    attempts: dict[str, int] = {}
    for row in rows:
        set_key = json.dumps(row["params"], sort_keys=True)
        attempts[set_key] = attempts.get(set_key, 0) + 1
    finals = latest_attempts(rows).values()
    for row in sorted(finals, key=lambda r: (json.dumps(r["params"], sort_keys=True), r["seed"])):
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
                              statistics.median(r["wall_time"] for r in group), failures,
                              attempts[key] - len(group)))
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
        if s.retried:
            lines.append(f"    ({s.retried} crashed attempt{'s' if s.retried != 1 else ''} run again, each recorded)")
    return "\n".join(lines)


class Progress:
    """A progress bar with an ETA on a terminal; a line per tenth of the work otherwise."""

    def __init__(self, total: int, stream=sys.stderr, enabled: bool = True) -> None:
        self.total, self.stream, self.enabled = total, stream, enabled
        self.done = self.ok = 0
        self.started = time.perf_counter()
        self.tty = stream.isatty()
        self.last_decile = -1

    def update(self, success: bool, retried: bool = False) -> None:
        """Count one attempt; a crashed one that runs again adds that run to the total."""
        self.total += int(retried)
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


def summary_json(summaries: list[SetSummary]) -> list[dict[str, Any]]:
    return [asdict(s) for s in summaries]
