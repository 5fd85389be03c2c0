"""Shared test helpers."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from hypothesis import settings

from bt.registry import default_registry
from bt.spec import Loader, Scenario

# Property tests draw the same examples on every run: a CI verdict must not depend on the draw.
settings.register_profile("deterministic", derandomize=True)
settings.load_profile("deterministic")


@pytest.fixture
def write(tmp_path: Path):
    """Write dedented text files under tmp_path; returns the path of the first one."""

    def _write(files: dict[str, str]) -> Path:
        first = None
        for name, text in files.items():
            path = tmp_path / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(textwrap.dedent(text).lstrip())
            first = first or path
        assert first is not None
        return first

    return _write


@pytest.fixture
def load_scenario(write):
    """Write files and load the first as a scenario."""

    def _load(files: dict[str, str]) -> Scenario:
        path = write(files)
        scenario = Loader(default_registry(), check_world=False).load_scenario(str(path))
        return scenario

    return _load
