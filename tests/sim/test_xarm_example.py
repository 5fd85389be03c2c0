"""trees/examples/xarm_pick.yaml end to end: the xArm 6 sees the cube with its camera, picks it and places it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "trees" / "examples" / "xarm_pick.yaml"


def test_xarm_moves_the_cube_to_its_goal(tmp_path):
    trace = tmp_path / "xarm.jsonl"
    result = subprocess.run([sys.executable, "-m", "bt", "run", str(EXAMPLE), "--trace", str(trace), "--quiet"],
                            capture_output=True, text=True, timeout=600,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    summary = json.loads(trace.read_text().splitlines()[-1])
    assert summary["success"] is True and summary["criteria"]["cube_to_goal_m"] <= 0.04
    # The cube started 0.3 m from its goal (at y = -0.15, noise 2 cm): it was carried, not nudged.
    assert summary["roots"] == {"arm": "SUCCESS"}
    assert set(summary["robots"]["arm"]["joints"]) >= {f"joint{i}" for i in range(1, 7)}
