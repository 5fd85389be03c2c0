"""Compile a parsed script into Python closures over the blackboard.

A script is parsed once (lark, :mod:`bt.script.grammar`) and every blackboard name in it is resolved once,
at load time, to an absolute key (or to a literal that a SubTree remapped it to) by the ``resolve``
callback the loader passes in. Enum names registered by leaves become literals. What is left to do on each
run is a handful of nested closure calls reading ``py_trees.blackboard.Blackboard.storage``; nothing is
ever handed to Python's ``eval``.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import lark
import py_trees

from bt.script import values as v
from bt.script.grammar import parser
from bt.script.values import ScriptRuntimeError

Thunk = Callable[[], Any]


class Constant(NamedTuple):
    """What ``resolve`` returns for a name bound to a literal (a SubTree's remapped literal)."""

    value: Any


Resolver = Callable[[str, bool], "str | Constant"]
"""``resolve(name, write)``: the absolute blackboard key of a script name, or a :class:`Constant`.

Raises :class:`ScriptError` (position ignored) when the name cannot be used that way.
"""


class ScriptError(ValueError):
    """A script that does not parse or names something it cannot use; ``line``/``column`` are 1-based,
    inside the script text."""

    def __init__(self, message: str, line: int = 1, column: int = 1) -> None:
        super().__init__(message)
        self.message = message
        self.line = line
        self.column = column


@dataclass(frozen=True)
class Program:
    """A compiled script. ``run()`` executes its statements and returns the value of the last one."""

    source: str
    run: Thunk = field(compare=False)  # two compilations of one script in one scope are equal
    keys: frozenset[str] = frozenset()

    def check(self) -> bool:
        """Run the script as a condition (BT.CPP's ``cast<bool>`` of its value)."""
        return v.truth(self.run())

    def __repr__(self) -> str:
        return f"Program({self.source!r})"


def parse(source: str) -> lark.Tree:
    """The syntax tree of a script.

    Raises:
        ScriptError: On a syntax error or an empty script, with the position inside the script.
    """
    if not source.strip().strip(";").strip():
        raise ScriptError("empty script", 1, 1)
    try:
        return parser().parse(source)
    except lark.UnexpectedCharacters as exc:
        raise ScriptError(f"unexpected character {source[exc.pos_in_stream]!r}", exc.line, exc.column) from None
    except lark.UnexpectedToken as exc:
        token = exc.token
        if token.type == "$END":
            line, column = _end_position(source)
            raise ScriptError("the script ends in the middle of an expression", line, column) from None
        expected = sorted(_readable(t) for t in exc.expected if _readable(t))
        hint = f" (expected {', '.join(expected[:6])})" if expected else ""
        raise ScriptError(f"unexpected {token.value!r}{hint}", token.line, token.column) from None
    except lark.UnexpectedInput as exc:  # UnexpectedEOF and others
        line, column = _end_position(source)
        raise ScriptError(f"syntax error: {exc}", line, column) from None


_TERMINAL_NAMES = {
    "NAME": "a name", "INTEGER": "a number", "REAL": "a number", "STRING": "a string", "LPAR": "'('",
    "RPAR": "')'", "COLON": "':'", "UNARY_OP": "'-', '!' or '~'", "TRUE": "true", "FALSE": "false",
    "COMPARE_OP": "a comparison", "SUM_OP": "'+', '-' or '..'", "PRODUCT_OP": "'*' or '/'",
    "ASSIGN_OP": "an assignment", "QMARK": "'?'",
}


def _readable(terminal: str) -> str:
    return _TERMINAL_NAMES.get(terminal, "")


def _end_position(source: str) -> tuple[int, int]:
    lines = source.split("\n")
    return len(lines), len(lines[-1]) + 1


def script_names(source: str) -> set[str]:
    """The blackboard names a script uses (without ``@`` ones); empty when it does not parse."""
    try:
        tree = parse(source)
    except ScriptError:
        return set()
    return {str(t) for t in tree.scan_values(lambda t: isinstance(t, lark.Token) and t.type == "NAME")
            if not str(t).startswith("@")}


def compile_script(source: str, resolve: Resolver, enums: Mapping[str, int] | None = None) -> Program:
    """Parse and compile a script.

    Args:
        source: The script text.
        resolve: Resolves each blackboard name (see :data:`Resolver`).
        enums: Enum names registered by leaves -> their integer values.

    Raises:
        ScriptError: On a syntax error, or a name ``resolve`` refuses; positions are inside ``source``.
    """
    tree = parse(source)
    compiler = _Compiler(resolve, dict(enums or {}))
    statements = [compiler.expr(node) for node in tree.children]
    if len(statements) == 1:
        run = statements[0]
    else:
        head, last = tuple(statements[:-1]), statements[-1]

        def run() -> Any:
            for statement in head:
                statement()
            return last()

    return Program(source, run, frozenset(compiler.keys))


_ARITHMETIC = {"+": operator.add, "-": operator.sub, "*": operator.mul}
_ORDER = {"<": operator.lt, ">": operator.gt, "<=": operator.le, ">=": operator.ge}
_BITWISE = {"&": operator.and_, "|": operator.or_, "^": operator.xor}


class _Compiler:
    def __init__(self, resolve: Resolver, enums: dict[str, int]) -> None:
        self.resolve = resolve
        self.enums = enums
        self.keys: set[str] = set()
        self.storage = py_trees.blackboard.Blackboard.storage
        # What some thunks are, so that common shapes compile to fewer calls: id -> ("literal", value),
        # ("name", key, name) or ("bool",) for thunks that always return a bool.
        self.info: dict[int, tuple[Any, ...]] = {}

    def _tag(self, thunk: Thunk, *info: Any) -> Thunk:
        self.info[id(thunk)] = info
        return thunk

    def expr(self, node: lark.Tree | lark.Token) -> Thunk:
        return getattr(self, f"_{node.data}")(node)

    # -- atoms --------------------------------------------------------------------------------------------
    def _literal(self, value: Any) -> Thunk:
        return self._tag(lambda: value, "literal", value)

    def _integer(self, node: lark.Tree) -> Thunk:
        return self._literal(int(node.children[0]))

    def _hexadecimal(self, node: lark.Tree) -> Thunk:
        return self._literal(int(str(node.children[0]), 16))

    def _real(self, node: lark.Tree) -> Thunk:
        return self._literal(float(node.children[0]))

    def _string(self, node: lark.Tree) -> Thunk:
        return self._literal(str(node.children[0])[1:-1])

    def _true(self, node: lark.Tree) -> Thunk:
        return self._literal(True)

    def _false(self, node: lark.Tree) -> Thunk:
        return self._literal(False)

    def _bind(self, token: lark.Token, write: bool) -> str | Constant:
        name = str(token)
        try:
            bound = self.resolve(name, write)
        except ScriptError as exc:
            raise ScriptError(exc.message, token.line or 1, token.column or 1) from None
        if isinstance(bound, str):
            self.keys.add(bound)
        return bound

    def _name(self, node: lark.Tree) -> Thunk:
        token = node.children[0]
        name = str(token)
        if name in self.enums:
            return self._literal(self.enums[name])
        bound = self._bind(token, write=False)
        if isinstance(bound, Constant):
            return self._literal(bound.value)
        storage, key = self.storage, bound

        def read() -> Any:
            try:
                return storage[key]
            except KeyError:
                raise ScriptRuntimeError(f"'{name}' is not on the blackboard ({key})") from None

        return self._tag(read, "name", key, name)

    # -- operators ----------------------------------------------------------------------------------------
    def _unary(self, node: lark.Tree) -> Thunk:
        op, operand = str(node.children[0]), self.expr(node.children[1])
        if op == "!":
            return self._tag(lambda: not v.truth(operand()), "bool")
        if op == "-":
            def negate() -> Any:
                value = operand()
                if not v.is_number(value):
                    raise ScriptRuntimeError(f"'-' needs a number, got {v.describe(value)}")
                return -value
            return negate

        def complement() -> Any:
            return ~v.integral(operand(), "~")

        return complement

    def _binary(self, node: lark.Tree) -> Thunk:
        left, op, right = self.expr(node.children[0]), str(node.children[1]), self.expr(node.children[2])
        numbers = v.NUMBER_TYPES
        if op in _ARITHMETIC:
            function = _ARITHMETIC[op]

            def arithmetic() -> Any:
                a, b = left(), right()
                if (type(a) in numbers or v.is_number(a)) and (type(b) in numbers or v.is_number(b)):
                    return function(a, b)
                if op == "+" and isinstance(a, str) and isinstance(b, str):
                    return a + b
                raise ScriptRuntimeError(f"'{op}' between {v.describe(a)} and {v.describe(b)} is not permitted")

            return arithmetic
        if op == "/":
            def division() -> Any:
                a, b = left(), right()
                if v.is_number(a) and v.is_number(b):
                    return v.divide(a, b)
                raise ScriptRuntimeError(f"'/' between {v.describe(a)} and {v.describe(b)} is not permitted")

            return division
        if op == "..":
            def concat() -> str:
                a, b = left(), right()
                if isinstance(a, str) or isinstance(b, str):
                    if (isinstance(a, str) or v.is_number(a)) and (isinstance(b, str) or v.is_number(b)):
                        return v.to_text(a) + v.to_text(b)
                raise ScriptRuntimeError(f"'..' joins strings (and numbers), not {v.describe(a)} and "
                                         f"{v.describe(b)}")

            return concat
        function = _BITWISE[op]
        return lambda: function(v.integral(left(), op), v.integral(right(), op))

    def _boolean(self, thunk: Thunk) -> Thunk:
        """The thunk as a bool-returning one (itself when it already is)."""
        if self.info.get(id(thunk), ("",))[0] == "bool":
            return thunk
        truth = v.truth
        return lambda: truth(thunk())

    def _logic_and(self, node: lark.Tree) -> Thunk:
        left, right = (self._boolean(self.expr(c)) for c in node.children)
        return self._tag(lambda: left() and right(), "bool")

    def _logic_or(self, node: lark.Tree) -> Thunk:
        left, right = (self._boolean(self.expr(c)) for c in node.children)
        return self._tag(lambda: left() or right(), "bool")

    def _ternary(self, node: lark.Tree) -> Thunk:
        condition, then, otherwise = (self.expr(c) for c in node.children)
        truth = v.truth
        return lambda: then() if truth(condition()) else otherwise()

    def _compare(self, node: lark.Tree) -> Thunk:
        operands = [self.expr(c) for c in node.children[0::2]]
        ops = [str(t) for t in node.children[1::2]]
        tests = [self._comparison(op) for op in ops]
        if len(tests) == 1:
            (left, right), test = operands, tests[0]
            return self._tag(self._compare_two(left, right, test, ops[0]), "bool")

        def chain() -> bool:
            a = operands[0]()
            for test, operand in zip(tests, operands[1:], strict=True):
                b = operand()
                if not test(a, b):
                    return False
                a = b
            return True

        return self._tag(chain, "bool")

    def _compare_two(self, left: Thunk, right: Thunk, test: Callable[[Any, Any], bool], op: str) -> Thunk:
        """``left OP right``, with a blackboard name against a literal read in one call."""
        left_info, right_info = self.info.get(id(left), ("",)), self.info.get(id(right), ("",))
        if left_info[0] == "name" and right_info[0] == "literal":
            fast = _name_vs_literal(self.storage, left_info[1], left_info[2], op, right_info[1], test)
            if fast is not None:
                return fast
            storage, key, name, literal = self.storage, left_info[1], left_info[2], right_info[1]

            def name_vs_literal() -> bool:
                try:
                    value = storage[key]
                except KeyError:
                    raise ScriptRuntimeError(f"'{name}' is not on the blackboard ({key})") from None
                return test(value, literal)

            return name_vs_literal
        if right_info[0] == "literal":
            literal = right_info[1]
            return lambda: test(left(), literal)
        return lambda: test(left(), right())

    def _comparison(self, op: str) -> Callable[[Any, Any], bool]:
        numbers, enums, equal = v.NUMBER_TYPES, self.enums, v.equal

        def coerce(a: Any, b: Any) -> tuple[Any, Any]:
            if isinstance(a, str) and v.is_number(b):
                return v.string_to_number(a, enums), b
            if v.is_number(a) and isinstance(b, str):
                return a, v.string_to_number(b, enums)
            return a, b

        if op in ("==", "!="):
            want = op == "=="

            def same(a: Any, b: Any) -> bool:
                if type(a) is type(b) and type(a) is not float:
                    return (a == b) is want
                if type(a) not in numbers or type(b) not in numbers:
                    a, b = coerce(a, b)
                return equal(a, b) is want

            return same
        function = _ORDER[op]

        def order(a: Any, b: Any) -> bool:
            if type(a) in numbers and type(b) in numbers:
                return function(a, b)
            a, b = coerce(a, b)
            if (v.is_number(a) and v.is_number(b)) or (isinstance(a, str) and isinstance(b, str)):
                return function(a, b)
            raise ScriptRuntimeError(f"'{op}' cannot compare {v.describe(a)} with {v.describe(b)}")

        return order

    # -- assignment ---------------------------------------------------------------------------------------
    def _assignment(self, node: lark.Tree) -> Thunk:
        token, op, rhs = node.children[0], str(node.children[1]), self.expr(node.children[2])
        name = str(token)
        if name in self.enums:
            raise ScriptError(f"'{name}' is an enum value and cannot be assigned", token.line, token.column)
        bound = self._bind(token, write=True)
        if isinstance(bound, Constant):  # the resolver refuses writes to literals; be safe anyway
            raise ScriptError(f"'{name}' is bound to a literal and cannot be assigned", token.line, token.column)
        storage, key, enums = self.storage, bound, self.enums
        metadata, meta = py_trees.blackboard.Blackboard.metadata, py_trees.blackboard.KeyMetaData

        def store(value: Any) -> Any:
            storage[key] = value
            if key not in metadata:
                metadata[key] = meta()
            return value

        if op in (":=", "="):
            create = op == ":="

            def assign() -> Any:
                value = rhs()
                if key not in storage:
                    if not create:
                        raise ScriptRuntimeError(f"'{name}' does not exist yet ({key}): use ':=' to create it")
                    return store(value)
                old = storage[key]
                if isinstance(value, str) and v.is_number(old) and not isinstance(old, bool):
                    value = v.string_to_number(value, enums)
                    if isinstance(old, int) and value.is_integer():
                        value = int(value)
                return store(value)

            return assign
        symbol = op[0]

        def update() -> Any:
            value = rhs()
            if key not in storage:
                raise ScriptRuntimeError(f"'{name}' does not exist yet ({key}): '{op}' needs a value")
            old = storage[key]
            if v.is_number(value) and v.is_number(old):
                return store(v.divide(old, value) if symbol == "/" else _ARITHMETIC[symbol](old, value))
            if symbol == "+" and isinstance(value, str) and isinstance(old, str):
                return store(old + value)
            raise ScriptRuntimeError(f"'{op}' cannot combine {v.describe(old)} with {v.describe(value)}")

        return update


def _name_vs_literal(storage: dict[str, Any], key: str, name: str, op: str, literal: Any,
                     slow: Callable[[Any, Any], bool]) -> Thunk | None:
    """``name OP literal`` in one call for the common cases (an int/float or str entry against a literal of its
    kind); every other case goes through ``slow``, the general comparison. None: no fast form."""

    def missing() -> ScriptRuntimeError:
        return ScriptRuntimeError(f"'{name}' is not on the blackboard ({key})")

    if isinstance(literal, str) and op in ("==", "!="):
        equal = op == "=="

        def string_test() -> bool:
            try:
                value = storage[key]
            except KeyError:
                raise missing() from None
            if type(value) is str:
                return (value == literal) is equal
            return slow(value, literal)

        return string_test
    if type(literal) not in (int, float) or op in ("==", "!="):
        return None  # numbers are equal within an epsilon: the general path
    numbers = (int, float)
    if op == ">":
        def greater() -> bool:
            try:
                value = storage[key]
            except KeyError:
                raise missing() from None
            return value > literal if type(value) in numbers else slow(value, literal)
        return greater
    if op == "<":
        def less() -> bool:
            try:
                value = storage[key]
            except KeyError:
                raise missing() from None
            return value < literal if type(value) in numbers else slow(value, literal)
        return less
    if op == ">=":
        def greater_equal() -> bool:
            try:
                value = storage[key]
            except KeyError:
                raise missing() from None
            return value >= literal if type(value) in numbers else slow(value, literal)
        return greater_equal

    def less_equal() -> bool:
        try:
            value = storage[key]
        except KeyError:
            raise missing() from None
        return value <= literal if type(value) in numbers else slow(value, literal)

    return less_equal
