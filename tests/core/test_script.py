"""BT.CPP's scripting language: precedence, operators, errors located in the file, enums, @ keys."""

from __future__ import annotations

import enum
import math
import re

import py_trees
import pytest

from bt.errors import SpecErrors
from bt.script import ScriptError, ScriptRuntimeError, compile_script
from tests.core.btcpp_helpers import Run


@pytest.fixture
def bb():
    py_trees.blackboard.Blackboard.clear()
    yield py_trees.blackboard.Blackboard.storage
    py_trees.blackboard.Blackboard.clear()


def resolve(name: str, write: bool) -> str:
    return "/root/" + name.lstrip("@") if name.startswith("@") else "/t/" + name


def run(source: str, enums=None):
    return compile_script(source, resolve, enums).run()


@pytest.mark.parametrize(("source", "expected"), [
    ("1 + 2 * 3", 7),
    ("(1 + 2) * 3", 9),
    ("10 - 4 - 3", 3),              # left-associative
    ("8 / 2 / 2", 2.0),
    ("-2 * 3", -6),
    ("!false && true", True),
    ("true || false && false", True),  # && binds tighter than ||
    ("1 < 2 == true", False),       # chained: 1 < 2 and 2 == true (true is 1)
    ("1 < 2 < 3", True),
    ("3 > 2 > 1", True),
    ("2 | 1 == 3", True),           # bitwise binds tighter than comparison (unlike C)
    ("6 & 3", 2),
    ("6 ^ 3", 5),
    ("~0", -1),
    ("0x1F + 1", 32),
    ("1.5e1", 15.0),
    ("'a' .. 'b' .. 65", "ab65"),
    ("'x' + 'y'", "xy"),
    ("true ? 1 : 2", 1),
    ("false ? 1 : true ? 2 : 3", 2),
    ("1 == 1.0000000001", True),    # numbers are equal within float epsilon, as in BT.CPP
    ("'3' == 3", True),             # a string meets a number through its numeric reading
    ("'abc' < 'abd'", True),
    ("1 / 0", math.inf),
])
def test_expressions(bb, source, expected):
    assert run(source) == expected


def test_statements_assignments_and_compound_operators(bb):
    assert run("A := 1; B := A + 1; B += 3; B *= 2; B -= 1; B /= 3; C := 'n' .. B") == "n3"
    assert bb["/t/A"] == 1 and bb["/t/B"] == 3.0 and bb["/t/C"] == "n3"
    run("s := 'a'; s += 'b'")
    assert bb["/t/s"] == "ab"
    run("x := 1 y := 2")  # BT.CPP lets statements follow each other without ';'
    assert bb["/t/y"] == 2


def test_assignment_rules(bb):
    with pytest.raises(ScriptRuntimeError, match="use ':=' to create it"):
        run("missing = 3")
    with pytest.raises(ScriptRuntimeError, match="is not on the blackboard"):
        run("y := nothing + 1")
    bb["/t/n"] = 5
    run("n = '12'")  # a string assigned over a number is read as a number
    assert bb["/t/n"] == 12
    with pytest.raises(ScriptRuntimeError, match="not permitted"):
        run("'a' - 1")


def test_root_blackboard_names(bb):
    run("@total := 4; local := @total * 2")
    assert bb["/root/total"] == 4 and bb["/t/local"] == 8


class Color(enum.IntEnum):
    RED = 1
    BLUE = 2


def test_enums_are_literals(bb):
    enums = {"RED": 1, "BLUE": 2}
    assert run("c := BLUE; c == BLUE && c != RED", enums) is True
    with pytest.raises(ScriptError, match="is an enum value"):
        compile_script("RED := 3", resolve, enums)


@pytest.mark.parametrize(("source", "column", "message"), [
    ("a >", 4, "ends in the middle"),
    ("a ==== 3", 5, "unexpected '=='"),
    ("a := 1 $ 2", 8, "unexpected character '$'"),
    ("3 := a", 3, "unexpected"),
    ("", 1, "empty script"),
    ("b := 65.", 8, "unexpected character '.'"),
])
def test_syntax_errors_give_the_column_inside_the_script(source, column, message):
    with pytest.raises(ScriptError, match=re.escape(message)) as info:
        compile_script(source, resolve)
    assert (info.value.line, info.value.column) == (1, column)


def test_a_syntax_error_is_a_load_error_at_file_line_col(tmp_path):
    with pytest.raises(SpecErrors) as info:
        Run(tmp_path, """
            Sequence:
              children:
                - AlwaysSuccess
                - Script: {code: "x := 1 +* 2"}
            """)
    (error,) = info.value.errors
    text = error.format()
    # the value's quote is at column 22 of line 5, '*' is the 9th character of the script
    assert ":5:31: error: " in text and "a/Sequence/Script" in text and "unexpected '*'" in text


def test_an_unquoted_condition_locates_its_error_too(tmp_path):
    with pytest.raises(SpecErrors) as info:
        Run(tmp_path, "AlwaysSuccess: {_skipIf: a > > b}\n")
    assert ":1:30: error: " in info.value.errors[0].format()


def test_scripts_are_compiled_once_at_load_not_per_tick(tmp_path, monkeypatch):
    import bt.script.compiler as compiler

    run_tree = Run(tmp_path, 'Repeat: {num_cycles: 5, child: {Script: {code: "n += 1"}}}', {"n": 0})
    monkeypatch.setattr(compiler, "parse", lambda *a: pytest.fail("parsed at run time"))
    assert run_tree.tick() == "SUCCESS" and run_tree["n"] == 5


def test_a_runtime_script_error_fails_the_node_and_is_reported(tmp_path):
    run_tree = Run(tmp_path, 'Script: {code: "y := undefined_key * 2"}')
    assert run_tree.tick() == "FAILURE"
    assert "undefined_key" in run_tree.errors()[0]["error"]


def test_scripts_inside_a_subtree_use_its_remapping(tmp_path):
    run_tree = Run(tmp_path, """
        main: main
        trees:
          main:
            Sequence:
              children:
                - Script: {code: "goal := 3"}
                - SubTree: {ID: inner, target: "{goal}", limit: 5}
          inner: {Script: {code: "target := target + limit"}}
        """)
    assert run_tree.until_done() == "SUCCESS" and run_tree["goal"] == 8


def test_writing_a_literal_remapped_by_a_subtree_is_a_load_error(tmp_path):
    with pytest.raises(SpecErrors, match="remapped to a literal"):
        Run(tmp_path, """
            main: main
            trees:
              main: {SubTree: {ID: inner, limit: 5}}
              inner: {Script: {code: "limit := 2"}}
            """)


def test_enums_registered_by_a_leaf_reach_scripts_and_switches(tmp_path):
    from py_trees.common import Status
    from py_trees.ports import PortInformation

    from bt.ports import Leaf
    from tests.core import btcpp_helpers

    class Paint(Leaf, register=False):
        """Write a colour (an IntEnum the leaf registers for scripts)."""

        INPUT_PORTS: dict[str, PortInformation] = {}
        OUTPUT_PORTS = {"color": PortInformation(object, required=True)}
        SCRIPT_ENUMS = Color

        def update(self) -> Status:
            self._set_output("color", Color.BLUE)
            return Status.SUCCESS

    plain = btcpp_helpers.registry
    try:
        btcpp_helpers.registry = lambda: (lambda reg: (reg.register(Paint, "test"), reg)[1])(plain())
        run_tree = Run(tmp_path, """
            Sequence:
              children:
                - Paint: {color: "{c}"}
                - ScriptCondition: {code: "c == BLUE && c != RED"}
                - Script: {code: "n := RED + BLUE"}
                - Switch2:
                    variable: "{c}"
                    case_1: RED
                    case_2: BLUE
                    children:
                      - Script: {code: "hit := 'red'"}
                      - Script: {code: "hit := 'blue'"}
                      - AlwaysFailure
            """)
    finally:
        btcpp_helpers.registry = plain
    assert run_tree.tick() == "SUCCESS"
    assert run_tree["n"] == 3 and run_tree["hit"] == "blue"
