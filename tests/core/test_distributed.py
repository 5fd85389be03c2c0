"""``bt run --processes`` / ``--agent``: the handshake example gives the same barrier releases, in ticks, in one
process and in one process per agent on the shared sim clock; /shared travels between processes; bad
options are refused with exit 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")

from bt.cli import main  # noqa: E402
from bt.distributed.shared import decode, encode  # noqa: E402
from bt.trace import read_trace  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
HANDSHAKE = str(ROOT / "trees" / "examples" / "handshake.yaml")


def _bt(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "bt", *args], capture_output=True, text=True, timeout=timeout,
                          env=env, cwd=str(ROOT))


def _barrier_events(path: str) -> list[tuple[int, str, str, str, int]]:
    return sorted(
        (r["tick"], e["barrier"], e["event"], e.get("agent", ""), e["generation"])
        for r in read_trace(path) if r.get("type") == "tick" for e in r.get("barriers", [])
    )


def _leaf_changes(path: str) -> list[tuple[int, str, str]]:
    return sorted((r["tick"], p, s) for r in read_trace(path) if r.get("type") == "tick"
                  for changes in r.get("agents", {}).values() for p, s in changes.items())


def test_handshake_gives_the_same_releases_in_one_process_and_in_processes(tmp_path):
    one, many = str(tmp_path / "one.jsonl"), str(tmp_path / "many.jsonl")
    assert main(["run", HANDSHAKE, "--trace", one, "--quiet"]) == 0
    result = _bt("run", HANDSHAKE, "--processes", "--clock", "sim", "--trace", many)
    assert result.returncode == 0, result.stderr + result.stdout
    releases = [e for e in _barrier_events(one) if e[2] == "release"]
    assert [(tick, barrier) for tick, barrier, *_ in releases] == [(50, "go"), (81, "done")]
    assert _barrier_events(many) == _barrier_events(one)
    assert _leaf_changes(many) == _leaf_changes(one)  # every node's status changes in the same ticks
    merged = read_trace(many)
    assert merged[0]["agents"] == ["alice", "bob"] and set(merged[0]["nodes"]) == {"alice", "bob"}
    assert merged[-1]["roots"] == {"alice": "SUCCESS", "bob": "SUCCESS"}
    assert merged[-1]["ticks"] == read_trace(one)[-1]["ticks"]
    assert merged[-1].get("blackboard") == read_trace(one)[-1].get("blackboard")


SHARED_SCENARIO = """
world: {scene: none, tick_hz: 20, max_sim_time: 5}
shared: {greeting: none}
agents:
  writer: {tree: writer.yaml}
  reader: {tree: reader.yaml}
"""
WRITER = """
Sequence:
  memory: true
  children:
    - Wait: {duration: 0.2}
    - SetBlackboard: {key: "{/shared/greeting}", value: hello}
    - Sync: {barrier: seen, child: {Log: {message: written}}}
"""
READER = """
Sequence:
  memory: true
  children:
    - CheckBlackboard: {value: "{/shared/greeting}", expected: hello, wait: true}
    - Sync: {barrier: seen, child: {Log: {message: read}}}
"""


def test_shared_entries_reach_the_other_process(tmp_path):
    """The writer's /shared write is seen by the reader's process (which waits for it, then meets the
    writer); without it the reader would wait until max_sim_time and the run would fail."""
    for name, text in {"scenario.yaml": SHARED_SCENARIO, "writer.yaml": WRITER, "reader.yaml": READER}.items():
        (tmp_path / name).write_text(text.lstrip())
    trace = str(tmp_path / "trace.jsonl")
    result = _bt("run", str(tmp_path / "scenario.yaml"), "--processes", "--trace", trace)
    assert result.returncode == 0, result.stderr + result.stdout
    assert read_trace(trace)[-1]["roots"] == {"writer": "SUCCESS", "reader": "SUCCESS"}


def test_shared_values_keep_numpy_arrays():
    value = {"loop": np.arange(6, dtype=np.float32).reshape(2, 3), "n": np.int64(3), "names": ["a", "b"]}
    back = decode(json.loads(json.dumps(encode(value))))
    assert back["loop"].dtype == np.float32 and back["loop"].shape == (2, 3)
    assert np.array_equal(back["loop"], value["loop"]) and back["n"] == 3 and back["names"] == ["a", "b"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--agent", "alcie"], "agents/alcie: no such agent (did you mean 'alice'?)"),
        (["--agent", "alice", "--processes"], "give one or the other"),
        (["--connect", "tcp/127.0.0.1:7447"], "need --agent NAME"),
        (["--agent", "alice", "--connect", "127.0.0.1:7447"], "is not <protocol>/<address>:<port>"),
    ],
)
def test_bad_distributed_options_exit_2(capsys, args, message):
    assert main(["run", HANDSHAKE, *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{HANDSHAKE}: error: ") and message in err


def test_physics_scenes_stay_in_one_process(capsys):
    scenario = str(ROOT / "trees" / "examples" / "panda_reach.yaml")
    assert main(["run", scenario, "--processes"]) == 2
    assert "runs its pybullet scene in one process" in capsys.readouterr().err
