"""Helpers of the pick-and-place tests: run a small tree on the pick_and_place scene."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from behaviours.pick_place.collision import boxes_from_world
from bt.registry import default_registry
from bt.runner import Runner, RunResult
from bt.spec import Loader
from skills.planning.collision import Box

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "trees" / "pick_and_place.yaml"


def cell_boxes() -> list[Box]:
    """The cell's static boxes as Plan sees them (``World.static_boxes`` plus the ground slab)."""
    from bt.sim import World

    world = World(scene="pick_and_place", seed=0)
    try:
        return boxes_from_world(world)
    finally:
        world.close()


@pytest.fixture
def run_tree(tmp_path: Path) -> Callable[..., RunResult]:
    """Run ``tree`` (a mapping, the arm's tree) in the pick_and_place scene and return the result.

    Keyword arguments: ``seed``, ``options`` (scene options), ``blackboard`` (arm keys), ``max_sim_time``,
    ``on_tick(runner)``, ``on_setup(runner)`` (after set-up, before the first tick).
    """

    def _run(
        tree: dict[str, Any],
        *,
        seed: int = 0,
        options: dict[str, Any] | None = None,
        blackboard: dict[str, Any] | None = None,
        max_sim_time: float = 20.0,
        on_tick: Callable[[Runner], None] | None = None,
        on_setup: Callable[[Runner], None] | None = None,
    ) -> RunResult:
        scenario = {
            "name": "pick_place_test",
            "world": {
                "scene": "pick_and_place",
                "seed": seed,
                "physics_hz": 240,
                "tick_hz": 20,
                "max_sim_time": max_sim_time,
                "options": {"camera_size": [160, 120], **(options or {})},
            },
            "agents": {
                "arm": {
                    "robot": {"model": "panda", "base": [0.0, 0.0, 0.0, 0.0]},
                    "tree": "tree.yaml",
                    "blackboard": blackboard or {},
                }
            },
        }
        (tmp_path / "scenario.yaml").write_text(yaml.safe_dump(scenario, sort_keys=False))
        (tmp_path / "tree.yaml").write_text(yaml.safe_dump(tree, sort_keys=False))
        loaded = Loader(default_registry()).load_scenario(os.fspath(tmp_path / "scenario.yaml"))
        runner = Runner(loaded, on_tick=on_tick)
        runner.setup()
        if on_setup is not None:
            on_setup(runner)
        return runner.run()

    return _run
