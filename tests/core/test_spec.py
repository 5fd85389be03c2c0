"""Valid tree and scenario files: literal conversion, references and namespaces, SubTree scoping, includes,
node paths, the barrier-order check, and every complete YAML example in docs/trees.md."""

from __future__ import annotations

import enum
import re
from pathlib import Path

import numpy as np
import py_trees
import pytest

from bt import barriers
from bt.catalog import ParallelPolicy
from bt.errors import SpecErrors
from bt.registry import default_registry
from bt.runner import Runner
from bt.spec import Const, Loader, NodeSpec, Ref, Scenario
from bt.sync import SyncMode
from bt.types import ConversionError, convert, type_name

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "tests" / "data" / "malformed" / "plugin_leaves.py"
DOCS = ROOT / "docs" / "trees.md"


@pytest.fixture(scope="module")
def registry():
    return default_registry([str(PLUGIN)])


def load(registry, path: Path):
    return Loader(registry, check_world=False).load(str(path))


def node_at(root: NodeSpec, path: str) -> NodeSpec:
    for node in root.walk():
        if node.path == path:
            return node
    raise AssertionError(f"no node {path}; have {[n.path for n in root.walk()]}")


# -- literal conversion -----------------------------------------------------------------------------------
class Colour(enum.Enum):
    RED = 1
    GREEN = "green"


@pytest.mark.parametrize(
    ("value", "tp", "expected"),
    [
        (True, bool, True),
        (3, int, 3),
        (4.0, int, 4),
        (2, float, 2.0),
        ("abc", str, "abc"),
        (7, str, "7"),
        ([1, 2], list[float], [1.0, 2.0]),
        ([1, 2, 3], tuple[float, ...], [1.0, 2.0, 3.0]),
        ([1, "a"], tuple[float, str], [1.0, "a"]),
        ({"a": 1}, dict, {"a": 1}),
        ({"a": 1}, dict[str, float], {"a": 1.0}),
        (None, float | None, None),
        (0.5, float | None, 0.5),
        ("RED", Colour, Colour.RED),
        ("green", Colour, Colour.GREEN),
        (1, Colour, Colour.RED),
        ({"any": [1]}, object, {"any": [1]}),
    ],
)
def test_literal_converts_to_the_declared_type(value, tp, expected):
    got = convert(value, tp)
    assert got == expected
    assert type(got) is type(expected)


def test_literal_array_and_the_refusals():
    array = convert([[1, 2], [3, 4]], np.ndarray)
    assert array.dtype == float and array.shape == (2, 2)
    for value, tp in [
        (True, int),
        (True, float),
        (1, bool),
        (2.5, int),
        ("1.0", float),
        ([1], tuple[float, float]),
        (float("nan"), float),
        ([1.0, float("nan")], list[float]),
    ]:
        with pytest.raises(ConversionError):
            convert(value, tp)
    with pytest.raises(ConversionError) as info:
        convert("gren", Colour)
    assert info.value.hint.startswith("did you mean 'green'")
    assert type_name(tuple[float, float]) == "tuple[float, float]"
    assert type_name(float | None) == "float | null"


def test_yes_no_on_off_stay_strings(write, registry):
    """YAML 1.2 booleans: the 'Norway problem' of YAML 1.1 (NO -> False) does not happen."""
    path = write(
        {"s.yaml": "world: none\nagents: {a: {tree: Succeed, blackboard: {country: NO, on: yes}}}\n"}
    )
    assert load(registry, path).agents["a"].blackboard == {"country": "NO", "on": "yes"}


def test_leaf_literals_are_converted_at_load_time(write, registry):
    path = write(
        {
            "t.yaml": """
        Sequence:
          memory: true
          children:
            - Heft: {height: 1}
            - Pace: {goal: [1, 2], waypoints: [0, 0.5]}
            - Grab: {mode: pinch, force: 12.0, verify: false}
            - Repeat: {num_success: 2.0, child: Succeed}
        """
        }
    )
    (agent,) = load(registry, path)
    lift = node_at(agent.root, "t/Sequence/Heft")
    assert lift.ports == {"height": Const(1.0)} and type(lift.ports["height"].value) is float
    walk = node_at(agent.root, "t/Sequence/Pace")
    assert walk.ports["goal"] == Const([1.0, 2.0]) and walk.ports["waypoints"] == Const([0.0, 0.5])
    grip = node_at(agent.root, "t/Sequence/Grab")
    assert grip.ports["mode"].value.value == "pinch"
    assert grip.ports["force"] == Const(12) and type(grip.ports["force"].value) is int
    assert grip.ports["verify"] == Const(False)
    assert node_at(agent.root, "t/Sequence/Repeat").params["num_success"] == 2


def test_a_converted_literal_reaches_the_leaf_at_run_time(write, registry):
    """An int 1 written for a float port waits 1.0 s of sim time: SUCCESS in the tick at t = 1.0 s (the 21st)."""
    path = write(
        {"s.yaml": "world: {scene: none, tick_hz: 20}\nagents: {solo: {tree: {Wait: {duration: 1}}}}\n"}
    )
    scenario = Loader(registry, check_world=False).load_scenario(str(path))
    result = Runner(scenario).run()
    assert result.exit_code == 0 and result.ticks == 21


# -- references, namespaces, SubTree ----------------------------------------------------------------------
LIBRARY = {
    "s.yaml": """
    world: none
    shared: {goal: [2.0, 0.0]}
    agents:
      left: {tree: hooker.yaml, blackboard: {side: left, wait_s: 0.25}}
      right: {tree: hooker.yaml, blackboard: {side: right, wait_s: 0.5}}
    """,
    "hooker.yaml": """
    include: [common.yaml]
    main: carry
    trees:
      carry:
        Sequence:
          memory: true
          children:
            - Pace: {goal: "{/shared/goal}", reached: "{where}"}
            - SubTree: {id: pause, remap: {duration: "{wait_s}"}}
            - SubTree: {id: pause, name: short, remap: {duration: 0.1}}
            - SubTree: {id: mark}
            - Fallback:
                memory: false
                children: [Fail, Succeed]
    """,
    "common.yaml": """
    trees:
      pause:
        Sequence:
          memory: true
          children:
            - Wait: {duration: "{duration}"}
            - SetBlackboard: {value: "{duration}", key: "{waited}"}
      mark: {SetBlackboard: {value: 1, key: "{marked}"}}
    """,
}


def test_references_remaps_and_scopes(write, registry):
    scenario = load(registry, write(LIBRARY))
    assert isinstance(scenario, Scenario) and list(scenario.agents) == ["left", "right"]
    root = scenario.agents["left"].root
    walk = node_at(root, "left/Sequence/Pace")
    assert walk.ports == {"goal": Ref("/shared/goal"), "reached": Ref("/left/where")}
    # SubTree remapped to an outer key: the inner {duration} is the agent's {wait_s}.
    wait = node_at(root, "left/Sequence/pause/Sequence/Wait")
    assert wait.ports == {"duration": Ref("/left/wait_s")}
    # Unremapped keys of a SubTree live in the SubTree's own scope, named after its label.
    stored = node_at(root, "left/Sequence/pause/Sequence/SetBlackboard")
    assert stored.ports == {"value": Ref("/left/wait_s"), "key": Ref("/left/pause/waited")}
    # Remapped to a literal: converted to the leaf port's type (an int literal 0.1 stays a float here).
    short_wait = node_at(root, "left/Sequence/short/Sequence/Wait")
    assert short_wait.ports == {"duration": Const(0.1)}
    assert node_at(root, "left/Sequence/short/Sequence/SetBlackboard").ports["key"] == Ref(
        "/left/short/waited"
    )
    # No remap at all: relative keys are still scoped under the SubTree.
    assert node_at(root, "left/Sequence/mark/SetBlackboard").ports == {
        "value": Const(1),
        "key": Ref("/left/mark/marked"),
    }
    # Fallback is an alias of Selector.
    assert node_at(root, "left/Sequence/Fallback").tag == "Selector"
    assert scenario.shared == {"goal": [2.0, 0.0]}
    assert scenario.agents["right"].blackboard == {"side": "right", "wait_s": 0.5}


def test_the_library_runs_with_those_keys(write, registry):
    scenario = load(registry, write(LIBRARY))
    result = Runner(scenario).run()
    assert result.exit_code == 0, result
    get = py_trees.blackboard.Blackboard.get
    assert get("/left/pause/waited") == 0.25 and get("/right/pause/waited") == 0.5
    assert get("/left/short/waited") == 0.1
    assert get("/left/mark/marked") == 1 and get("/right/mark/marked") == 1


def test_inline_trees_and_single_root_files(write, registry):
    path = write(
        {
            "s.yaml": """
        world: none
        agents:
          a:
            tree:
              Sequence: {name: inline, memory: true, children: [Succeed, {Wait: {duration: 0.5}}]}
          b: {tree: Succeed}
        """
        }
    )
    scenario = load(registry, path)
    assert [n.path for n in scenario.agents["a"].root.walk()] == [
        "a/inline",
        "a/inline/Succeed",
        "a/inline/Wait",
    ]
    assert scenario.agents["b"].root.path == "b/Succeed"


def test_node_paths_name_syncs_by_barrier_and_number_duplicate_labels(write, registry):
    path = write(
        {
            "s.yaml": """
        world: none
        agents:
          left: {tree: t.yaml}
          right: {tree: t.yaml}
        """,
            "t.yaml": """
        Sequence:
          name: carry
          memory: true
          children:
            - Succeed
            - Succeed
            - Sync: {barrier: at_basket, child: {Heft: {name: Entangle, height: 0.1}}}
            - Sync: {barrier: lift, mode: finish, child: Succeed}
            - Succeed
        """,
        }
    )
    scenario = load(registry, path)
    paths = [n.path for n in scenario.agents["left"].root.walk()]
    assert paths == [
        "left/carry",
        "left/carry/Succeed",
        "left/carry/Succeed#2",
        "left/carry/Sync[at_basket]",
        "left/carry/Sync[at_basket]/Entangle",
        "left/carry/Sync[lift]",
        "left/carry/Sync[lift]/Succeed",
        "left/carry/Succeed#3",
    ]
    assert scenario.barriers == {
        "at_basket": (frozenset({"left", "right"}), SyncMode.START),
        "lift": (frozenset({"left", "right"}), SyncMode.FINISH),
    }


def _two_agents(left: str, right: str) -> dict[str, str]:
    return {
        "s.yaml": "world: none\nagents:\n  left: {tree: l.yaml}\n  right: {tree: r.yaml}\n",
        "l.yaml": left,
        "r.yaml": right,
    }


SEQ_AB = """
Sequence:
  memory: true
  children:
    - Sync: {barrier: a, child: Succeed}
    - Sync: {barrier: b, child: Succeed}
"""
SEQ_BA = SEQ_AB.replace("barrier: a", "barrier: X").replace("barrier: b", "barrier: a").replace("X", "b")
PAR_AB = """
Parallel:
  policy: success_on_all
  synchronise: true
  children:
    - Sync: {barrier: a, child: Succeed}
    - Sync: {barrier: b, child: Succeed}
"""
PAR_BA = PAR_AB.replace("barrier: a", "barrier: X").replace("barrier: b", "barrier: a").replace("X", "b")


@pytest.mark.parametrize(
    ("parent", "message"),
    [
        ("Parallel: {policy: success_on_all, children: [SYNC, {Wait: {duration: 1.0}}]}",
         "a Parallel without 'synchronise: true' re-ticks it"),
        ("Sequence: {memory: false, children: [SYNC, {Wait: {duration: 1.0}}]}",
         "a Sequence with 'memory: false' re-ticks it while a later child runs"),
        ("Sequence: {memory: false, children: [{Sequence: {memory: true, children: [SYNC]}}, Running]}",
         "a Sequence with 'memory: false' re-ticks it while a later child runs"),
    ],
)
def test_a_sync_that_an_ancestor_would_retick_is_refused(write, registry, parent, message):
    tree = parent.replace("SYNC", "{Sync: {barrier: a, child: Succeed}}")
    with pytest.raises(SpecErrors) as info:
        load(registry, write(_two_agents(tree, SEQ_AB)))
    texts = [e.message for e in info.value.errors]
    assert any(message in t and "re-arm" in t for t in texts), texts


@pytest.mark.parametrize("parties", ["0", "':'", "left"])
def test_sync_parties_other_than_auto_or_a_list_are_refused_in_a_lone_tree(write, registry, parties):
    """The scenario-wide barrier analysis never sees a lone tree file: the node itself refuses them."""
    with pytest.raises(SpecErrors) as info:
        load(registry, write({"t.yaml": f"Sync: {{barrier: b, parties: {parties}, child: Succeed}}"}))
    (error,) = info.value.errors
    assert error.message == "'parties' is 'auto' or a list of agent names"
    assert (error.location.line, error.location.col) == (1, 20)


def test_a_sync_last_in_a_reactive_sequence_is_fine(write, registry):
    reactive = "Sequence: {memory: false, children: [Succeed, {Sync: {barrier: a, child: Succeed}}]}"
    other = "Sync: {barrier: a, child: Succeed}"
    scenario = load(registry, write(_two_agents(reactive, other)))
    assert Runner(scenario).run().exit_code == 0


def test_a_consistent_barrier_order_is_no_deadlock(write, registry):
    scenario = load(registry, write(_two_agents(SEQ_AB, SEQ_AB)))
    assert set(scenario.barriers) == {"a", "b"}
    assert Runner(scenario).run().exit_code == 0


def test_barriers_across_a_parallel_are_no_deadlock(write, registry):
    """Inside a Parallel both barriers are waited at together, so neither order can block the other."""
    scenario = load(registry, write(_two_agents(PAR_AB, PAR_BA)))
    assert set(scenario.barriers) == {"a", "b"}
    assert Runner(scenario).run().exit_code == 0


def test_the_opposite_order_is_reported_with_all_four_locations(write, registry):
    with pytest.raises(SpecErrors) as info:
        load(registry, write(_two_agents(SEQ_AB, SEQ_BA)))
    (error,) = info.value.errors
    assert "possible deadlock" in error.message
    assert error.location.file.endswith("l.yaml") and error.location.line == 4
    assert [(loc.file[-6:], loc.line) for loc, _ in error.related] == [
        ("l.yaml", 5),
        ("r.yaml", 4),
        ("r.yaml", 5),
    ]


def _three_agents(p: str, q: str, r: str) -> dict[str, str]:
    def seq(first: str, second: str) -> str:
        return (
            f"Sequence:\n  memory: true\n  children:\n    - Sync: {{barrier: {first}, child: Succeed}}\n"
            f"    - Sync: {{barrier: {second}, child: Succeed}}\n"
        )

    return {
        "s.yaml": "world: {scene: none, max_sim_time: 3}\nagents:\n  p: {tree: p.yaml}\n  q: {tree: q.yaml}\n"
        "  r: {tree: r.yaml}\n",
        "p.yaml": seq(*p),
        "q.yaml": seq(*q),
        "r.yaml": seq(*r),
    }


def test_a_three_way_cycle_is_reported_and_really_hangs(write, registry, monkeypatch):
    """p: a then b, q: b then c, r: c then a. Refused; with the check switched off the run never ends."""
    files = _three_agents("ab", "bc", "ca")
    with pytest.raises(SpecErrors, match=r"barriers a -> b -> c -> a form a cycle"):
        load(registry, write(files))
    monkeypatch.setattr(barriers, "check_barrier_cycles", lambda orders, found, report: None)
    result = Runner(load(registry, write(files))).run()
    assert result.exit_reason == "max_sim_time" and set(result.roots.values()) == {"RUNNING"}


def test_three_agents_in_a_consistent_order_run(write, registry):
    scenario = load(registry, write(_three_agents("ab", "bc", "ac")))
    assert Runner(scenario).run().exit_code == 0


def test_finish_mode_nests_in_the_order_check(write, registry):
    """A finish-mode Sync is met after its child: Sync[a, finish](Sync[b]) meets b before a."""
    outer_finish = """
    Sync:
      barrier: a
      mode: finish
      child: {Sync: {barrier: b, child: Succeed}}
    """
    b_then_a = SEQ_BA.replace("{barrier: a,", "{barrier: a, mode: finish,")
    scenario = load(registry, write(_two_agents(outer_finish, b_then_a)))
    assert scenario.barriers["a"][1] is SyncMode.FINISH
    a_then_b = SEQ_AB.replace("{barrier: a,", "{barrier: a, mode: finish,")
    with pytest.raises(SpecErrors, match="possible deadlock"):
        load(registry, write(_two_agents(outer_finish, a_then_b)))


def test_control_parameters_defaults(write, registry):
    path = write(
        {
            "t.yaml": """
        Parallel:
          policy: success_on_selected
          selected: [first]
          children:
            - Retry: {name: first, attempts: 3, child: Succeed}
            - Sync: {barrier: x, child: Succeed}
        """
        }
    )
    (agent,) = load(registry, path)
    assert agent.root.params == {
        "policy": ParallelPolicy.SUCCESS_ON_SELECTED,
        "selected": ["first"],
        "synchronise": False,
    }
    assert node_at(agent.root, "t/Parallel/first").params == {"attempts": 3, "delay": 0.0}
    assert node_at(agent.root, "t/Parallel/Sync[x]").params == {
        "barrier": "x",
        "mode": SyncMode.START,
        "parties": "auto",
        "timeout": None,
    }


# -- docs/trees.md ----------------------------------------------------------------------------------------
_BLOCK_RE = re.compile(r"```yaml\n(# file: (?P<name>[\w./-]+)[^\n]*\n.*?)```", re.S)


def doc_files() -> dict[str, str]:
    """The complete examples of docs/trees.md: ```yaml blocks whose first line is ``# file: NAME``."""
    files: dict[str, str] = {}
    for match in _BLOCK_RE.finditer(DOCS.read_text(encoding="utf-8")):
        assert match["name"] not in files, f"docs/trees.md: '{match['name']}' is given twice"
        files[match["name"]] = match.group(1)
    return files


def test_docs_examples_validate(tmp_path, registry, monkeypatch):
    """Each complete example is written to disk with its companions and validated as a file of its own."""
    files = doc_files()
    assert len(files) >= 10
    assert DOCS.read_text(encoding="utf-8").count("```yaml\n") == len(files), (
        "a ```yaml block without '# file:'"
    )
    for name, text in files.items():
        target = tmp_path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    scenarios = []
    for name in files:
        try:
            loaded = Loader(registry).load(str(tmp_path / name))
        except SpecErrors as exc:
            raise AssertionError(f"docs/trees.md example {name} is invalid:\n{exc}") from None
        if isinstance(loaded, Scenario):
            scenarios.append(loaded)
    assert len(scenarios) >= 4
    # The scenarios also do what the page says: every root succeeds.
    for scenario in scenarios:
        result = Runner(scenario).run()
        assert result.exit_code == 0, (scenario.file, result)
