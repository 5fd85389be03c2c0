"""``bt report DIR``: plots and a Markdown summary of a batch directory.

Writes into ``DIR/report/``: ``success_rate.png`` (success rate with its 95 % interval against each grid
parameter, or per parameter set), ``time_to_success.png`` (histogram of the sim time of successful
episodes), ``failure_reasons.png`` (counts per reason) and ``report.md`` tying them together.
Needs matplotlib (``pip install '.[report]'``, included in ``.[dev]``).
"""

from __future__ import annotations

import os
from collections import Counter
from typing import Any

from bt.batch import (
    ResultsFormatError,
    format_summary,
    latest_attempts,
    read_results,
    running_batch,
    summarise,
    wilson_interval,
)


class ReportError(Exception):
    """The directory holds no results, or plotting is unavailable."""


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ReportError("bt report needs matplotlib: pip install '.[report]'") from None
    return plt


def _label(params: dict[str, Any]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={v}" for k, v in params.items()) or "defaults"


def write_report(out: str) -> list[str]:
    """Render the plots and the Markdown summary; returns the files written.

    Raises:
        ReportError: When ``out`` has no episode lines or matplotlib is missing.
    """
    try:
        attempts = read_results(out)  # whole lines only, so a batch still running can be reported on
    except ResultsFormatError as exc:
        raise ReportError(str(exc)) from None
    rows = list(latest_attempts(attempts).values())  # an episode counts by its last attempt
    if not rows:
        raise ReportError(f"{out}: no episodes.jsonl with results (run bt batch first)")
    plt = _pyplot()
    folder = os.path.join(out, "report")
    os.makedirs(folder, exist_ok=True)
    summaries = summarise(attempts)
    written: list[str] = []

    keys = sorted({k for r in rows for k in r["params"]})
    figure, axes = plt.subplots(1, max(1, len(keys)), figsize=(5 * max(1, len(keys)), 3.6), squeeze=False)
    if keys:
        for axis, key in zip(axes[0], keys, strict=True):
            values = sorted({json_key(r["params"].get(key)) for r in rows})
            rates, lows, highs = [], [], []
            for value in values:
                group = [r for r in rows if json_key(r["params"].get(key)) == value]
                wins = sum(r["success"] for r in group)
                low, high = wilson_interval(wins, len(group))
                rates.append(wins / len(group))
                lows.append(max(0.0, wins / len(group) - low))
                highs.append(max(0.0, high - wins / len(group)))
            positions = range(len(values))
            axis.errorbar(list(positions), rates, yerr=[lows, highs], fmt="o-", capsize=4)
            axis.set_xticks(list(positions), [str(v) for v in values])
            axis.set_xlabel(key)
            axis.set_ylim(-0.05, 1.05)
            axis.set_ylabel("success rate (95 % CI)")
    else:
        s = summaries[0]
        axes[0][0].bar([0], [s.rate], yerr=[[max(0.0, s.rate - s.low)], [max(0.0, s.high - s.rate)]], capsize=6)
        axes[0][0].set_xticks([0], ["defaults"])
        axes[0][0].set_ylim(0, 1.05)
        axes[0][0].set_ylabel("success rate (95 % CI)")
    figure.suptitle(f"success over {len(rows)} episodes")
    figure.tight_layout()
    path = os.path.join(folder, "success_rate.png")
    figure.savefig(path, dpi=110)
    plt.close(figure)
    written.append(path)

    figure, axis = plt.subplots(figsize=(6, 3.6))
    for s in summaries:
        times = [r["sim_time"] for r in rows if r["success"] and _label(r["params"]) == _label(s.params)]
        if times:
            axis.hist(times, bins=min(20, max(3, len(times) // 2)), alpha=0.6, label=_label(s.params))
    axis.set_xlabel("sim time to success (s)")
    axis.set_ylabel("episodes")
    if len(summaries) > 1:
        axis.legend(fontsize=7)
    figure.tight_layout()
    path = os.path.join(folder, "time_to_success.png")
    figure.savefig(path, dpi=110)
    plt.close(figure)
    written.append(path)

    reasons = Counter(r.get("failure") or "unknown" for r in rows if not r["success"])
    figure, axis = plt.subplots(figsize=(7, 0.5 + 0.45 * max(1, len(reasons))))
    if reasons:
        names = [name for name, _ in reasons.most_common()]
        axis.barh(range(len(names)), [reasons[n] for n in names])
        axis.set_yticks(range(len(names)), [n[:60] for n in names], fontsize=8)
        axis.invert_yaxis()
        axis.set_xlabel("episodes")
    else:
        axis.text(0.5, 0.5, "no failures", ha="center", va="center")
        axis.set_axis_off()
    figure.tight_layout()
    path = os.path.join(folder, "failure_reasons.png")
    figure.savefig(path, dpi=110)
    plt.close(figure)
    written.append(path)

    total_ok = sum(r["success"] for r in rows)
    low, high = wilson_interval(total_ok, len(rows))
    running = running_batch(out)
    markdown = [
        "# Batch report",
        "",
        f"{len(rows)} episodes, {total_ok} successful ({total_ok / len(rows):.0%}, 95 % CI [{low:.0%}, {high:.0%}]).",
        "",
        *([f"The batch is still running (process {running['pid']}): {len(rows)} of {running['planned']} "
           "episodes so far.", ""] if running else []),
        "```",
        format_summary(summaries),
        "```",
        "",
        "![success rate](success_rate.png)",
        "",
        "![time to success](time_to_success.png)",
        "",
        "![failure reasons](failure_reasons.png)",
        "",
    ]
    path = os.path.join(folder, "report.md")
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("\n".join(markdown))
    written.append(path)
    return written


def json_key(value: Any) -> Any:
    """A sortable, hashable stand-in for a parameter value."""
    if isinstance(value, (list, dict)):
        return repr(value)
    return value
