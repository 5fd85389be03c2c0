"""BT.CPP XML as a first-class tree file: bt run, bt validate, scenarios, <include>, bt convert; the summary's
final blackboard."""

from __future__ import annotations

import json
import math

import numpy as np
import py_trees
import pytest

from bt.blackboard import json_value
from bt.cli import main
from bt.registry import default_registry
from bt.runner import Runner
from bt.spec import Loader

MAIN = """\
<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <include path="lib.xml"/>
  <include path="more.yaml"/>
  <BehaviorTree ID="Main">
    <Sequence memory="true">
      <SetBlackboard value="7" key="{count}"/>
      <SetBlackboard value="alice" key="{who}"/>
      <SetBlackboard value="0.25" key="{duration}"/>
      <SubTree ID="Pause" name="pause" seconds="0.5" label="{who}"/>
      <SubTree ID="Greet" name="greet"/>
      <CheckBlackboard value="{count}" expected="7" operator="eq"/>
      <Wait duration="{=}"/>
    </Sequence>
  </BehaviorTree>
</root>
"""
LIB = """\
<root BTCPP_format="4">
  <BehaviorTree ID="Pause">
    <Sequence memory="true">
      <Wait duration="{seconds}"/>
      <SetBlackboard value="{label}" key="{waited}"/>
    </Sequence>
  </BehaviorTree>
</root>
"""
MORE = """\
trees:
  Greet:
    SetBlackboard: {value: hello, key: "{greeting}"}
"""


@pytest.fixture
def xml_tree(write):
    return write({"main.xml": MAIN, "lib.xml": LIB, "more.yaml": MORE})


def summary_of(trace) -> dict:
    lines = [json.loads(line) for line in trace.read_text().splitlines()]
    assert lines[-1]["type"] == "summary"
    return lines[-1]


def test_bt_run_takes_an_xml_document_as_agent_main(xml_tree, tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    assert main(["run", str(xml_tree), "--trace", str(trace)]) == 0
    assert "main             SUCCESS" in capsys.readouterr().out
    summary = summary_of(trace)
    assert summary["roots"] == {"main": "SUCCESS"}
    # Keys as the tree names them: a SubTree's own keys under its name; duration="{=}" is {duration}.
    assert summary["blackboard"]["main"] == {"count": 7, "duration": 0.25, "greet/greeting": "hello",
                                             "pause/waited": "alice", "who": "alice"}
    # 0.5 s of Pause, then 0.25 s: the run ends in the tick at t = 0.75 s.
    assert summary["sim_time"] == pytest.approx(0.75)
    header = json.loads(trace.read_text().splitlines()[0])
    assert header["world"]["scene"] == "none" and header["agents"] == ["main"]


def test_a_scenario_tree_may_be_an_xml_file(xml_tree, write, tmp_path):
    scenario_path = write({"s.yaml": """
        world: none
        agents:
          solo:
            tree: main.xml
            blackboard: {count: 1}
        """})
    trace = tmp_path / "s.jsonl"
    assert main(["run", str(scenario_path), "--trace", str(trace), "--quiet"]) == 0
    summary = summary_of(trace)
    assert summary["roots"] == {"solo": "SUCCESS"}
    assert summary["blackboard"]["solo"]["count"] == 7 and summary["blackboard"]["solo"]["pause/waited"] == "alice"


def test_validate_an_xml_file(xml_tree, capsys):
    assert main(["validate", str(xml_tree)]) == 0
    assert "main.xml: ok (tree, 1 agent, 12 nodes)" in capsys.readouterr().out


def test_convert_xml_to_yaml_and_back_gives_the_same_tree(xml_tree, tmp_path, capsys):
    registry = default_registry()
    as_yaml = tmp_path / "main.yaml"
    assert main(["convert", str(xml_tree), "-o", str(as_yaml)]) == 0
    text = as_yaml.read_text()
    assert "include: [lib.xml, more.yaml]" in text and "main: Main" in text
    assert "value: 7" in text and "duration: '{duration}'" in text
    back = tmp_path / "back.xml"
    assert main(["convert", str(as_yaml), "-o", str(back)]) == 0

    def shape(path):
        (agent,) = Loader(registry, check_world=False).load(str(path), agent="main")
        return [(n.tag, n.kind, n.params, n.ports, n.namespace) for n in agent.root.walk()]

    assert shape(xml_tree) == shape(as_yaml) == shape(back)
    assert main(["convert", str(xml_tree), "-o", str(tmp_path / "wrong.xml")]) == 2
    assert "gives a .yaml file" in capsys.readouterr().err


def test_a_yaml_tree_file_runs_as_agent_main(write, capsys):
    path = write({"t.yaml": "Sequence: {memory: true, children: [Succeed, {Wait: {duration: 0.1}}]}\n"})
    assert main(["run", str(path)]) == 0
    assert "main" in capsys.readouterr().out


def test_summary_blackboard_holds_every_json_value(write, tmp_path):
    path = write({"s.yaml": """
        world: none
        shared: {team: [a, b]}
        agents:
          a:
            tree:
              Sequence:
                memory: true
                children:
                  - SetBlackboard: {value: {x: 1, y: [true, null]}, key: "{nested}"}
                  - CheckBlackboard: {value: "{/shared/team}", expected: [a, b]}
            blackboard: {text: "é", integer: -3, real: 0.5, flag: false, nothing: null, items: [1, "two", 3.0]}
          b:
            tree: Succeed
        """})
    scenario = Loader(default_registry(), check_world=False).load_scenario(str(path))
    trace = tmp_path / "t.jsonl"
    Runner(scenario, trace_path=str(trace)).run()
    summary = summary_of(trace)
    assert summary["blackboard"] == {
        "a": {"/shared/team": ["a", "b"], "flag": False, "integer": -3, "items": [1, "two", 3.0],
              "nested": {"x": 1, "y": [True, None]}, "nothing": None, "real": 0.5, "text": "é"},
        "b": {},
    }


def test_json_value_converts_numpy_and_enums_and_drops_what_json_cannot_hold():
    from bt.catalog import StatusName

    missing = json_value(object())
    assert json_value(np.array([[1.0, 2.0]])) == [[1.0, 2.0]]
    assert json_value(np.float32(0.5)) == 0.5 and json_value(np.int64(3)) == 3
    assert json_value((1, 2)) == [1, 2] and json_value(StatusName.SUCCESS) == "success"
    assert json_value(math.nan) is missing and json_value([1, object()]) is missing
    assert json_value({1: "a"}) is missing


def test_summary_leaves_out_unnamed_keys_and_reports_values_too_large(write, tmp_path):
    path = write({"s.yaml": """
        world: none
        agents:
          a:
            tree: {Sequence: {memory: true, children: [{CheckBlackboard: {value: "{cloud}", expected: 1, operator: ne}}]}}
            blackboard: {small: [1, 2]}
        """})
    scenario = Loader(default_registry(), check_world=False).load_scenario(str(path))
    trace = tmp_path / "t.jsonl"
    runner = Runner(scenario, trace_path=str(trace))
    runner.setup()
    py_trees.blackboard.Blackboard.set("/a/cloud", [[0.1, 0.2, 0.3]] * 2000)
    py_trees.blackboard.Blackboard.set("/a/Walk_7a476923-1bba-4b58-827a-a2c46983d7c8/error", 0.5)
    runner.run()
    summary = summary_of(trace)
    assert summary["blackboard"] == {"a": {"small": [1, 2]}}
    assert summary["blackboard_omitted"] == {"a": {"cloud": "34000 characters of JSON"}}


def test_bt_cpp_leniencies_kept_a_single_tree_without_id_spaces_around_a_reference_groot_metadata(write, tmp_path):
    path = write({"t.xml": """
        <root BTCPP_format="4">
          <BehaviorTree _description="Groot's notes are dropped">
            <Sequence memory="true" _description="a note" _uid="3">
              <SetBlackboard value="5" key=" {x} "/>
              <CheckBlackboard value="{x}  " expected="5"/>
            </Sequence>
          </BehaviorTree>
        </root>
        """})
    trace = tmp_path / "t.jsonl"
    assert main(["run", str(path), "--trace", str(trace), "--quiet"]) == 0
    assert summary_of(trace)["blackboard"] == {"main": {"x": 5}}
    two = write({"two.xml": '<root BTCPP_format="4"><BehaviorTree><Succeed/></BehaviorTree>'
                            '<BehaviorTree ID="b"><Fail/></BehaviorTree></root>'})
    assert main(["validate", str(two)]) == 2


def test_the_readme_xml_example_runs(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "trees" / "examples" / "hello_btcpp.xml"
    trace = tmp_path / "hello.jsonl"
    assert main(["run", str(example), "--trace", str(trace)]) == 0
    out = capsys.readouterr().out
    assert "exit: all_roots_ended after 31 ticks, 1.50 s sim time" in out
    summary = summary_of(trace)
    assert summary["roots"] == {"main": "SUCCESS"} and summary["blackboard"] == {"main": {"pause": 0.5}}
