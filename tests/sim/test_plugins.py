"""A robot plugin and a scene plugin, each a tiny package pip-installed into a temporary venv, found by
their ``bt.robots`` / ``bt.scenes`` entry points and used by ``bt run``.

The venv sees this project and its dependencies through a ``.pth`` file and installs the two packages with
``--no-deps --no-build-isolation``: nothing is downloaded, and the test takes seconds.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import venv
from pathlib import Path

import pytest

PLUGINS = Path(__file__).parent / "plugins"
ROOT = Path(__file__).resolve().parents[2]

SCENARIO = """
world: {scene: pedestal, seed: 0, max_sim_time: 15, options: {height: 0.25}}
agents:
  arm:
    robot: {model: tiny_kuka, base: [0, 0, 0, 0]}
    tree: {MoveTo: {position: [0.5, 0.0, 0.5], tolerance: 0.004}}
"""


@pytest.fixture(scope="module")
def plugin_venv(tmp_path_factory) -> Path:
    where = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(with_pip=False).create(where)  # pip and setuptools come from this venv via the .pth
    python = where / "bin" / "python"
    site_dir = Path(subprocess.check_output(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True).strip())
    # addsitedir also runs the parent's .pth files (the editable install of this project, pinocchio's prefix).
    parents = "; ".join(f"site.addsitedir({d!r})" for d in site.getsitepackages())
    (site_dir / "bt_parent.pth").write_text(f"{ROOT}\nimport site; {parents}\n")
    for package in ("robot_pkg", "scene_pkg"):
        source = shutil.copytree(PLUGINS / package, where / "src" / package)  # the build writes beside it
        subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--no-index", str(source)], check=True, timeout=240,
                       env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"})
    return python


def test_installed_robot_and_scene_plugins_run(plugin_venv, tmp_path):
    scenario = tmp_path / "pedestal.yaml"
    scenario.write_text(SCENARIO)
    trace = tmp_path / "trace.jsonl"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    listed = subprocess.run([str(plugin_venv), "-m", "bt", "validate", str(scenario)], capture_output=True,
                            text=True, timeout=120, env=env)
    assert listed.returncode == 0, listed.stdout + listed.stderr
    run = subprocess.run([str(plugin_venv), "-m", "bt", "run", str(scenario), "--trace", str(trace), "--quiet"],
                         capture_output=True, text=True, timeout=300, env=env)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads(trace.read_text().splitlines()[-1])
    assert summary["success"] is True and summary["criteria"]["flange_to_goal_m"] <= 0.02
    assert set(summary["robots"]["arm"]["joints"]) == {f"lbr_iiwa_joint_{i}" for i in range(1, 8)}


def test_without_the_packages_the_names_are_unknown(tmp_path):
    scenario = tmp_path / "pedestal.yaml"
    scenario.write_text(SCENARIO)
    result = subprocess.run([sys.executable, "-m", "bt", "validate", str(scenario)], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 2 and "unknown scene 'pedestal'" in result.stdout + result.stderr
