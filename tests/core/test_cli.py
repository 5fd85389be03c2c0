"""The bt command: exit codes, listings, rendering, traces, signals."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from bt.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HANDSHAKE = os.path.join(ROOT, "trees", "examples", "handshake.yaml")


def test_run_example_succeeds_and_trace_command_prints_timeline(tmp_path, capsys):
    trace = str(tmp_path / "t.jsonl")
    assert main(["run", HANDSHAKE, "--trace", trace]) == 0
    out = capsys.readouterr().out
    assert "alice" in out and "SUCCESS" in out and "all_roots_ended" in out
    assert main(["trace", trace]) == 0
    timeline = capsys.readouterr().out
    assert "alice/party/Sync[go]/Log" in timeline and "release" in timeline
    assert "end: all_roots_ended" in timeline


def test_failed_root_exits_1(write, capsys):
    path = write({"s.yaml": "world: none\nagents: {a: {tree: Fail}, b: {tree: Succeed}}\n"})
    assert main(["run", str(path)]) == 1
    assert "FAILURE" in capsys.readouterr().out


def test_validate_reports_every_file(write, capsys):
    good = write({"good.yaml": "Sequence: {memory: true, children: [Succeed]}\n"})
    bad = write({"bad.yaml": "Sequence: {memory: true, children: [Sucede]}\n"})
    assert main(["validate", str(good), str(bad)]) == 2
    captured = capsys.readouterr()
    assert "good.yaml: ok" in captured.out
    assert "bad.yaml:1:37: error: bad/Sequence/Sucede: unknown node type 'Sucede'" in captured.err
    assert "did you mean 'Succeed'" in captured.err


def test_leaves_json_lists_ports(capsys):
    assert main(["leaves", "--json", "--all"]) == 0
    data = json.loads(capsys.readouterr().out)
    wait = next(leaf for leaf in data["leaves"] if leaf["tag"] == "Wait")
    assert wait["ports"] == [{"name": "duration", "direction": "input", "type": "float", "default": None,
                              "required": True, "description": "sim seconds to wait"}]
    assert wait["summary"].startswith("Return RUNNING for `duration` sim seconds")
    sync = next(c for c in data["controls"] if c["tag"] == "Sync")
    assert {p["name"] for p in sync["params"]} == {"barrier", "mode", "parties", "timeout"}


def test_leaves_text_and_palette(capsys):
    assert main(["leaves"]) == 0
    text = capsys.readouterr().out
    assert "CheckBlackboard  -  SUCCESS when" in text and "<- operator: Comparison{eq,ne,lt,le,gt,ge}" in text
    assert main(["leaves", "--format", "xml"]) == 0
    xml = capsys.readouterr().out
    import xml.etree.ElementTree as ET

    model = ET.fromstring(xml).find("TreeNodesModel")
    assert model is not None
    ids = {node.get("ID") for node in model}
    assert {"Wait", "SetBlackboard", "Log"} <= ids


def test_show_ascii_and_dot(capsys):
    assert main(["show", HANDSHAKE]) == 0
    ascii_out = capsys.readouterr().out
    assert "Sync[go] <Sync>  [barrier=go, mode=start" in ascii_out
    assert main(["show", HANDSHAKE, "--format", "dot"]) == 0
    dot = capsys.readouterr().out
    assert dot.startswith("digraph bt {") and 'subgraph "cluster_bob"' in dot
    assert dot.count("->") - dot.count("style=dashed") == 2 * 6  # 7 nodes per agent, 6 edges each
    assert dot.count("style=dashed") == 2  # the Syncs on 'go' and on 'done' linked across the agents


def test_show_xml_is_bt_cpp_format(capsys):
    import xml.etree.ElementTree as ET

    assert main(["show", os.path.join(ROOT, "trees", "examples", "panda_reach.yaml"), "--format", "xml"]) == 0
    root = ET.fromstring(capsys.readouterr().out)
    assert root.get("main_tree_to_execute") == "reach_and_return"
    subtrees = root.findall(".//SubTree")
    assert [(e.get("ID"), e.get("name"), e.get("target")) for e in subtrees] == [
        ("move", "to_reach", "{reach}"), ("move", "to_ready", "{ready}")]


def test_plugin_file_not_found_is_exit_2(capsys):
    assert main(["leaves", "--plugin", "does/not/exist.py"]) == 2
    assert "plugin does/not/exist.py: file not found" in capsys.readouterr().err


def test_run_takes_a_tree_file_as_agent_main(write, capsys):
    path = write({"t.yaml": "Fail\n"})
    assert main(["run", str(path)]) == 1
    assert "main             FAILURE" in capsys.readouterr().out


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_flushes_the_trace_and_exits_130_or_143(write, tmp_path, sig, code):
    path = write({"s.yaml": "world: {scene: none, max_sim_time: 1.0e9}\nagents: {solo: {tree: Running}}\n"})
    trace = tmp_path / "t.jsonl"
    process = subprocess.Popen([sys.executable, "-m", "bt", "run", str(path), "--trace", str(trace), "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 30
    while time.time() < deadline and (not trace.exists() or trace.stat().st_size < 2000):
        time.sleep(0.05)
    process.send_signal(sig)
    _, err = process.communicate(timeout=30)
    assert process.returncode == code
    assert b"Traceback" not in err
    summary = json.loads(trace.read_text().splitlines()[-1])
    assert summary["type"] == "summary"
    assert summary["exit_reason"] == ("sigint" if sig == signal.SIGINT else "sigterm")
    assert summary["ticks"] > 10


def test_input_problems_are_exit_2_without_traceback(write, tmp_path, capsys):
    none_world = write({"n.yaml": "world: none\nagents: {a: {tree: Succeed}}\n"})
    assert main(["run", str(none_world), "--record", str(tmp_path / "x.mp4")]) == 2
    assert "--record needs a physics world" in capsys.readouterr().err
    assert main(["trace", str(tmp_path)]) == 2  # a directory
    not_objects = tmp_path / "t.jsonl"
    not_objects.write_text('{"type": "header"}\n[1, 2]\n{"type": "summary"}\n')
    assert main(["trace", str(not_objects)]) == 2
    assert "t.jsonl:2: not a trace record" in capsys.readouterr().err
    assert main(["run", str(none_world), "--trace", str(tmp_path / "missing" / "t.jsonl")]) == 2
    err = capsys.readouterr().err
    assert "No such file or directory" in err and "internal error" not in err


def test_a_leaf_returning_a_non_status_fails_with_an_error(write, tmp_path):
    plugin = write({"weird.py": """
        from py_trees.ports import BehaviourWithPorts


        class ReturnsNone(BehaviourWithPorts, register=False):
            INPUT_PORTS = {}
            OUTPUT_PORTS = {}

            def update(self):
                return None


        LEAVES = [ReturnsNone]
        """})
    scenario = write({"s.yaml": "world: none\nagents: {a: {tree: ReturnsNone}}\n"})
    trace = tmp_path / "t.jsonl"
    assert main(["run", str(scenario), "--plugin", str(plugin), "--trace", str(trace), "--quiet"]) == 1
    errors = [e for line in trace.read_text().splitlines() for e in json.loads(line).get("errors", [])]
    assert errors[0]["path"] == "a/ReturnsNone" and "returned None, not a py_trees Status" in errors[0]["error"]
