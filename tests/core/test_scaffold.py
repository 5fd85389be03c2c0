"""`bt new leaf-package`: the scaffold installs with pip into a fresh venv, its test passes and its scenario runs.

The venv sees this environment's packages through a ``.pth`` file (bt, py_trees, pytest, setuptools), and
pip installs the scaffold with ``--no-deps --no-build-isolation``: nothing is downloaded.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import jsonschema
import pytest

from bt.cli import main
from bt.yamlsrc import load_file


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["OPENBLAS_NUM_THREADS"] = "1"
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_scaffold_is_complete_and_valid(tmp_path, capsys):
    assert main(["new", "leaf-package", "lab-timers", "--dir", str(tmp_path), "--leaf", "EggTimer"]) == 0
    assert "created" in capsys.readouterr().out
    root = tmp_path / "lab-timers"
    assert {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()} == {
        ".gitignore", "README.md", "bt.schema.json", "pyproject.toml", "src/lab_timers/__init__.py",
        "src/lab_timers/egg_timer.py", "tests/test_egg_timer.py", "trees/egg_timer.yaml",
        "trees/egg_timer_scenario.yaml",
    }
    assert 'lab_timers = "lab_timers:LEAVES"' in (root / "pyproject.toml").read_text()
    leaf = (root / "src" / "lab_timers" / "egg_timer.py").read_text()
    assert "class EggTimer(Leaf" in leaf and "def initialise" in leaf and "def setup(self, context" in leaf
    schema = json.loads((root / "bt.schema.json").read_text())
    assert "EggTimer" in schema["$defs"]["nodeMapping"]["properties"]
    validator = jsonschema.Draft202012Validator(schema)
    for tree in (root / "trees").glob("*.yaml"):
        assert tree.read_text().startswith("# yaml-language-server: $schema=../bt.schema.json\n")
        assert list(validator.iter_errors(load_file(str(tree)).plain())) == []
    plugin = str(root / "src" / "lab_timers" / "egg_timer.py")
    assert main(["validate", "--plugin", plugin, *map(str, sorted((root / "trees").glob("*.yaml")))]) == 0


@pytest.mark.parametrize("args,message", [
    (["new", "leaf-package", "9lives"], "not a package name"),
    (["new", "leaf-package", "ok-name", "--leaf", "Wait"], "'Wait' is registered by entry point builtin"),
    (["new", "leaf-package", "ok-name", "--leaf", "Sequence"], "a built-in control node"),
    (["new", "leaf-package", "ok-name", "--leaf", "egg_timer"], "CamelCase"),
])
def test_bad_names_are_refused(tmp_path, capsys, args, message):
    assert main([*args, "--dir", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_package_is_not_overwritten(tmp_path, capsys):
    (tmp_path / "my-leaves").mkdir()
    (tmp_path / "my-leaves" / "notes.txt").write_text("mine")
    assert main(["new", "leaf-package", "my-leaves", "--dir", str(tmp_path)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "my-leaves").iterdir()] == ["notes.txt"]


def test_the_scaffold_installs_its_test_passes_and_bt_runs_its_scenario(tmp_path, capsys):
    assert main(["new", "leaf-package", "my-leaves", "--dir", str(tmp_path)]) == 0
    capsys.readouterr()
    package = tmp_path / "my-leaves"
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    site = _run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path).stdout.strip()
    parent_site = sysconfig.get_paths()["purelib"]  # this environment's packages, .pth files included
    Path(site, "_bt_parent.pth").write_text(f"import site; site.addsitedir({parent_site!r})\n")

    install = _run([python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "-e",
                    str(package)], tmp_path)
    assert install.returncode == 0, install.stdout + install.stderr

    leaves = _run([python, "-m", "bt", "leaves"], tmp_path)
    assert "Countdown  -  Count `duration` sim seconds down" in leaves.stdout, leaves.stderr
    assert "Countdown" not in _run([sys.executable, "-m", "bt", "leaves"], tmp_path).stdout  # only in the venv

    tests = _run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider"], package)
    assert tests.returncode == 0, tests.stdout + tests.stderr
    assert "4 passed" in tests.stdout

    run = _run([python, "-m", "bt", "run", "trees/countdown_scenario.yaml"], package)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "timer            SUCCESS" in run.stdout
    assert "1.50 s sim time" in run.stdout
