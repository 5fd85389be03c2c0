"""BT.CPP scripts run in a blackboard namespace chosen when they run (for substitution's test nodes).

Tree files compile their scripts through the loader, which resolves names once with the SubTree scopes
(:mod:`bt.script`). A substitution rule's ``success_script`` is written before it is known which nodes it
replaces, so :func:`compile_script` checks the syntax now and binds the names per namespace on first use
(cached): ``x`` is ``<namespace>/x``, ``@x`` the agent's root ``/<agent>/x``.
"""

from __future__ import annotations

from typing import Any

from bt.script import Program, ScriptError, parse
from bt.script import compile_script as _compile

__all__ = ["NamespaceScript", "ScriptError", "compile_script"]


class NamespaceScript:
    """A script whose names are bound when it first runs in a namespace."""

    def __init__(self, source: str, enums: dict[str, int] | None = None) -> None:
        parse(source)  # syntax errors now, with their position
        self.source = source
        self.enums = dict(enums or {})
        self._programs: dict[str, Program] = {}

    def program(self, namespace: str) -> Program:
        program = self._programs.get(namespace)
        if program is None:
            base = "/" + namespace.strip("/")
            root = "/" + (namespace.strip("/").split("/")[0] if namespace.strip("/") else "")

            def resolve(name: str, write: bool) -> str:
                if name.startswith("@"):
                    return f"{root.rstrip('/')}/{name[1:]}"
                return f"{base.rstrip('/')}/{name}"

            program = self._programs[namespace] = _compile(self.source, resolve, self.enums)
        return program

    def run(self, namespace: str = "/") -> Any:
        """Run the statements in ``namespace``; the value of the last one."""
        return self.program(namespace).run()


def compile_script(source: str, enums: dict[str, int] | None = None) -> NamespaceScript:
    """Check a script's syntax now and bind its names per namespace when it runs.

    Raises:
        ScriptError: On a syntax error (``line``/``column`` inside the script).
    """
    return NamespaceScript(source, enums)
