"""The viewer's data: the compact change stream rebuilds every node's state at every tick; the page is
self-contained; `bt view` writes it and rejects bad input."""

from __future__ import annotations

import json
import re

import cv2
import numpy as np
import pytest

from bt.cli import main
from bt.trace import read_trace
from bt.view import build_model, render_page, state_at
from bt.view.synthetic import synthetic_trace

from .conftest import replay


def test_state_at_every_tick_equals_the_trace(breaker_trace):
    records = read_trace(breaker_trace)
    model = build_model(records)
    paths = [n["path"] for n in model["nodes"]]
    for tick in range(len(model["times"])):
        status, feedback, _ = state_at(model, tick)
        want_status, want_feedback = replay(records, tick)
        assert dict(zip(paths, status, strict=True)) == want_status
        assert dict(zip(paths, feedback, strict=True)) == want_feedback


def test_errors_barrier_events_and_tree_shape(breaker_trace):
    model = build_model(read_trace(breaker_trace))
    nodes = {n["path"]: n for n in model["nodes"]}
    explode = nodes["bob/Sequence/Explode"]
    assert model["nodes"][explode["parent"]]["path"] == "bob/Sequence"
    assert nodes["alice/Sequence"]["symbol"] == "→"
    assert nodes["alice/Sequence/Sync[again]"]["barrier"] == "again"
    [error] = model["errors"]
    assert error["path"] == "bob/Sequence/Explode" and "boom at the tool" in error["text"]
    _, _, errors = state_at(model, error["tick"])
    assert "boom at the tool" in errors[model["nodes"].index(explode)]
    kinds = [(e["barrier"], e["event"]) for e in model["barrier_events"]]
    assert ("go", "release") in kinds and ("again", "break") in kinds
    [broken] = [e for e in model["barrier_events"] if e["event"] == "break"]
    assert "bob" in broken["reason"]


def test_synthetic_trace_is_stored_as_changes():
    records = synthetic_trace(nodes=400, ticks=600)
    model = build_model(records)
    assert len(model["nodes"]) == 400 and len(model["times"]) == 600
    paths = [n["path"] for n in model["nodes"]]
    for tick in (0, 1, 299, 599):
        status, feedback, _ = state_at(model, tick)
        want_status, want_feedback = replay(records, tick)
        assert dict(zip(paths, status, strict=True)) == want_status
        assert dict(zip(paths, feedback, strict=True)) == want_feedback
    # a change is three integers: the stream is far smaller than a snapshot per tick
    assert len(model["ops"]) < 0.1 * len(model["nodes"]) * len(model["times"])


def test_page_is_self_contained_and_data_cannot_close_the_script(breaker_trace):
    model = build_model(read_trace(breaker_trace))
    hostile = "</script><!--<script>alert(1)</script>"
    model["strings"].append(hostile)
    page = render_page(model)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "url(http" not in page and "@import" not in page
    assert page.count("</script>") == 2  # the data block and the viewer's script, nothing from the data
    block = page.split('<script id="bt-data" type="application/json">', 1)[1].split("</script>", 1)[0]
    assert "<" not in block and json.loads(block)["strings"][-1] == hostile


def test_cli_writes_the_page_with_an_embedded_video(breaker_trace, tmp_path, capsys):
    video = str(tmp_path / "run.mp4")
    writer = cv2.VideoWriter(video, cv2.VideoWriter_fourcc(*"mp4v"), 15.0, (64, 48))
    for k in range(20):
        writer.write(np.full((48, 64, 3), 10 * k, np.uint8))
    writer.release()
    out = str(tmp_path / "view.html")
    assert main(["view", breaker_trace, "--video", video, "-o", out]) == 0
    page = open(out, encoding="utf-8").read()
    assert "data:video/webm;base64," in page and '"fps":15.0' in page
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("case", ["missing trace", "not a trace", "bad video"])
def test_cli_rejects_bad_input_with_exit_2(case, breaker_trace, tmp_path, capsys):
    args = ["view", str(tmp_path / "nope.jsonl")]
    if case == "not a trace":
        bad = tmp_path / "bad.jsonl"
        bad.write_text('{"type": "tick"}\n')
        args = ["view", str(bad)]
    elif case == "bad video":
        fake = tmp_path / "fake.mp4"
        fake.write_text("not a video")
        args = ["view", breaker_trace, "--video", str(fake)]
    assert main(args + ["-o", str(tmp_path / "v.html")]) == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err
