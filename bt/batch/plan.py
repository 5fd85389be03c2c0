"""What a batch runs: seeds, a parameter grid, one :class:`Episode` per (parameter set, seed)."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from bt.errors import Location, SpecError, SpecErrors
from bt.overrides import parse_assignment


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
