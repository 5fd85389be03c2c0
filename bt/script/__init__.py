"""BehaviorTree.CPP's scripting language: parsed with lark, compiled once, run on the py_trees blackboard.

See docs/trees.md (scripts) for the language; :func:`compile_script` for the API.
"""

from bt.script.compiler import Constant, Program, Resolver, ScriptError, compile_script, parse, script_names
from bt.script.values import ScriptRuntimeError, truth

ScriptText = Program
"""The declared type of a port or parameter holding a script: the loader compiles its text at load time."""


__all__ = [
    "Constant",
    "Program",
    "Resolver",
    "ScriptError",
    "ScriptRuntimeError",
    "ScriptText",
    "compile_script",
    "parse",
    "script_names",
    "truth",
]
