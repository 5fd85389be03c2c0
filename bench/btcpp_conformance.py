"""How many of BehaviorTree.CPP's own test trees import here and reproduce BT.CPP's asserted results.

Reads a BehaviorTree.CPP checkout (not vendored: give its path), and for every gtest ``TEST(...)`` body in
``tests/`` and ``examples/`` (C++ sources) that

- builds exactly one XML document (a raw string literal ``R"(<root ...)"`` in the body or a file-level
  constant it names) with ``createTreeFromText``/``createTree``,
- uses only BT.CPP's built-in nodes (the ``registerNodeType<...>("Name")`` list of its ``src/bt_factory.cpp``),
- ticks it with ``tickWhileRunning()`` and asserts the returned status (``ASSERT_EQ(status, NodeStatus::X)``),

it writes the document to a file, loads it with ``bt.spec.Loader`` (the ``bt run FILE.xml`` path) and ticks it
with :class:`bt.testing.TreeHarness` at 100 Hz (BT.CPP's ``tickWhileRunning`` default sleep is 10 ms) until
the root ends. A tree *reproduces* when the final status equals BT.CPP's and every blackboard value the test
asserts right after that tick (``->get<T>("key")`` compared with a literal) equals ours. Values the test sets
on the blackboard before ticking (``->set("key", literal)``) are set here too.

    python bench/btcpp_conformance.py /path/to/BehaviorTree.CPP [--verbose]

Prints the counts and, with --verbose, every case with the reason it did not import or reproduce.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_RAW = re.compile(r'R"(?P<delim>[^()\\\s]{0,16})\((?P<body>.*?)\)(?P=delim)"', re.S)
_CONST = re.compile(r'(?:static\s+)?(?:const\s+)?(?:char\s*\*|std::string|auto|constexpr\s+[\w:<>]+\s*\*?)\s*'
                    r'(?:const\s+)?(?P<name>\w+)\s*(?:\[\])?\s*=\s*R"(?P<delim>[^()\\\s]{0,16})\((?P<body>.*?)\)'
                    r'(?P=delim)"', re.S)
_TEST = re.compile(r"^\s*TEST(?:_F)?\s*\(\s*(\w+)\s*,\s*(\w+)\s*\)\s*\{", re.M)
_STATUS = re.compile(
    r"(?:ASSERT|EXPECT)_EQ\s*\(\s*(?:(?P<var>\w+)\s*,\s*(?:BT::)?NodeStatus::(?P<s1>\w+)"
    r"|(?:BT::)?NodeStatus::(?P<s2>\w+)\s*,\s*(?P<var2>\w+)"
    r"|(?P<direct>[\w.>-]+tickWhileRunning\(\s*\))\s*,\s*(?:BT::)?NodeStatus::(?P<s3>\w+))\s*\)")
_TICK = re.compile(r"(?:auto|BT::NodeStatus|NodeStatus|const\s+auto)?\s*(?P<var>\w+)\s*=\s*[\w.>-]+\."
                   r"tickWhileRunning\(\s*\)")
_GET = re.compile(r'(?:ASSERT|EXPECT)_(?:EQ|DOUBLE_EQ|FLOAT_EQ|NEAR)\s*\(\s*[\w.>()-]*?->get<\s*(?P<type>[\w:]+)\s*>'
                  r'\(\s*"(?P<key>[^"]+)"\s*\)\s*,\s*(?P<value>[^,)]+?)\s*(?:,\s*[\d.e-]+\s*)?\)')
_SET = re.compile(r'->set(?:<[\w:]+>)?\(\s*"(?P<key>[^"]+)"\s*,\s*(?P<value>[^;]+?)\s*\)\s*;')
_CREATE = re.compile(r'createTree\s*\(\s*"(?P<id>[^"]+)"')
# C++ calls that change what a tree does beyond its XML: such tests are not reproducible from the tree alone.
_CPP_BEHAVIOUR = re.compile(r"\b(registerScriptingEnums?|setPreTickFunction|setPostTickFunction|addSubstitutionRule|"
                            r"registerSimple\w*|registerNodeType|registerBuilder|applyVisitor|subscribeToStatusChange|"
                            r"setTickMonitorCallback|registerFromPlugin)\b")
_JSON_RULES = re.compile(r"loadSubstitutionRuleFromJSON\s*\(\s*(\w+)\s*\)")
_STRUCTURAL = {"root", "BehaviorTree", "TreeNodesModel", "include", "SubTree", "Action", "Condition", "Control",
               "Decorator", "input_port", "output_port", "inout_port", "MetadataFields", "Metadata"}


@dataclass
class Case:
    file: str
    test: str
    xml: str
    status: str
    main: str | None = None
    sets: dict[str, Any] = field(default_factory=dict)
    gets: dict[str, Any] = field(default_factory=dict)
    rules: str | None = None  # substitution rules (BT.CPP JSON) the test loads
    outcome: str = ""
    detail: str = ""


def builtin_nodes(checkout: Path) -> set[str]:
    text = (checkout / "src" / "bt_factory.cpp").read_text(encoding="utf-8")
    return set(re.findall(r'registerNodeType<[^;]*?>\(\s*"(\w+)"', text))


def _bodies(source: str) -> list[tuple[str, str]]:
    found = []
    for match in _TEST.finditer(source):
        depth, i = 1, match.end()
        while depth and i < len(source):
            depth += {"{": 1, "}": -1}.get(source[i], 0)
            i += 1
        found.append((f"{match.group(1)}.{match.group(2)}", source[match.end():i]))
    return found


def _const_text(source: str, name: str) -> str | None:
    match = next((m for m in _CONST.finditer(source) if m.group("name") == name), None)
    return match.group("body") if match else None


def _literal(text: str) -> Any:
    text = text.strip()
    if text in ("true", "false"):
        return text == "true"
    if re.fullmatch(r'"(?:[^"\\]|\\.)*"', text):
        return text[1:-1]
    if re.fullmatch(r"std::string\(\s*\"(?:[^\"\\]|\\.)*\"\s*\)", text):
        return text[text.index('"') + 1:text.rindex('"')]
    if re.fullmatch(r"[-+]?\d+", text):
        return int(text)
    if re.fullmatch(r"[-+]?(\d+\.\d*|\.\d+|\d+)([eE][-+]?\d+)?[fF]?", text):
        return float(text.rstrip("fF"))
    raise ValueError(text)


def builtin_documents(checkout: Path, builtins: set[str]) -> list[tuple[str, str]]:
    """Every XML document in tests/ and examples/ (``.xml`` files and raw string literals in the C++ sources)
    whose nodes are all built-in, as (where, text)."""
    found = []
    for path in sorted([*checkout.glob("tests/**/*"), *checkout.glob("examples/**/*")]):
        if path.suffix == ".xml":
            texts = [path.read_text(encoding="utf-8", errors="replace")]
        elif path.suffix in (".cpp", ".h", ".hpp"):
            source = path.read_text(encoding="utf-8", errors="replace")
            texts = [m.group("body") for m in _RAW.finditer(source) if "<root" in m.group("body")]
        else:
            continue
        for index, text in enumerate(texts):
            if _uses_only(text, builtins):
                found.append((f"{path.relative_to(checkout).as_posix()}#{index}", text))
    return found


def _uses_only(xml: str, builtins: set[str]) -> bool:
    tags = set(re.findall(r"<\s*([A-Za-z_][\w.-]*)", xml))
    ids = set(re.findall(r"<\s*(?:Action|Condition|Control|Decorator)\s[^>]*\bID\s*=\s*\"(\w+)\"", xml))
    return not (tags | ids) - _STRUCTURAL - builtins


def extract(checkout: Path, builtins: set[str]) -> tuple[list[Case], int]:
    """Cases of built-in-only trees with an asserted status; and how many XML documents were seen in all."""
    cases: list[Case] = []
    documents = 0
    for path in sorted([*checkout.glob("tests/**/*.cpp"), *checkout.glob("examples/**/*.cpp")]):
        source = path.read_text(encoding="utf-8", errors="replace")
        documents += sum(1 for m in _RAW.finditer(source) if "<root" in m.group("body"))
        bodies = _bodies(source)
        outside = source
        for _, body in bodies:
            outside = outside.replace(body, "")
        constants = {m.group("name"): m.group("body") for m in _CONST.finditer(outside) if "<root" in m.group("body")}
        for test, body in bodies:
            if _CPP_BEHAVIOUR.search(body):
                continue
            docs = [m.group("body") for m in _RAW.finditer(body) if "<root" in m.group("body")]
            docs += [constants[name] for name in constants if re.search(rf"\b{name}\b", body)]
            if len(docs) != 1:
                continue
            xml = docs[0]
            if not _uses_only(xml, builtins):
                continue
            tick = _TICK.search(body)
            status = None
            for match in _STATUS.finditer(body):
                var = match.group("var") or match.group("var2")
                if match.group("direct") or (tick and var == tick.group("var")):
                    status = match.group("s1") or match.group("s2") or match.group("s3")
                    end = match.end()
                    break
            if status is None:
                continue
            first_tick = tick.start() if tick else body.find("tickWhileRunning")
            second = body.find("tickWhileRunning", end)
            after = body[end:second if second > 0 else len(body)]
            case = Case(path.relative_to(checkout).as_posix(), test, xml, status)
            json_rules = _JSON_RULES.search(body)
            if json_rules:
                local = {m.group("name"): m.group("body") for m in _CONST.finditer(body)}
                case.rules = local.get(json_rules.group(1)) or _const_text(outside, json_rules.group(1))
                if case.rules is None:
                    continue
            created = _CREATE.search(body[:first_tick])
            case.main = created.group("id") if created else None
            try:
                case.sets = {m.group("key"): _literal(m.group("value")) for m in _SET.finditer(body[:first_tick])}
                case.gets = {m.group("key"): _literal(m.group("value")) for m in _GET.finditer(after)}
            except ValueError as exc:
                case.outcome, case.detail = "skipped", f"non-literal value {exc}"
            cases.append(case)
    return cases, documents


_PLUGINS: tuple[str, ...] = ()


def run_case(case: Case, workdir: Path) -> None:
    from bt.errors import SpecErrors
    from bt.registry import default_registry
    from bt.testing import TreeHarness

    xml = case.xml
    if case.main:
        xml = re.sub(r'\smain_tree_to_execute\s*=\s*"[^"]*"', "", xml, count=1)
        xml = re.sub(r"<root\b", f'<root main_tree_to_execute="{case.main}"', xml, count=1)
    path = workdir / f"{case.file.replace('/', '_')}_{case.test}.xml"
    path.write_text(xml.strip() + "\n", encoding="utf-8")
    registry = default_registry(_PLUGINS)
    try:
        rules = None
        if case.rules is not None:
            from bt.substitution import rules_from_text

            rules = rules_from_text(case.rules, "rules.json", registry, is_json=True)
        harness = TreeHarness(str(path), tick_hz=100.0, blackboard=case.sets or None, registry=registry,
                              substitute=rules)
    except SpecErrors as exc:
        case.outcome, case.detail = "not imported", exc.errors[0].format().replace(str(workdir) + os.sep, "")
        return
    try:
        status = harness.run(max_ticks=100_000).name
        if status == "INVALID":  # bt.nodes' SKIPPED: a root that ends its tick INVALID was skipped
            status = "SKIPPED"
        mismatches = []
        if status != case.status:
            mismatches.append(f"status {status}, BT.CPP {case.status}")
        for key, expected in case.gets.items():
            got = harness[key] if key in harness else "<unset>"
            same = got == expected if not isinstance(expected, float) else \
                isinstance(got, (int, float)) and abs(got - expected) <= 1e-9 * max(1.0, abs(expected))
            if not same:
                mismatches.append(f"{key} = {got!r}, BT.CPP {expected!r}")
        case.outcome = "reproduced" if not mismatches else "differs"
        case.detail = "; ".join(mismatches)
    except Exception as exc:  # noqa: BLE001 - a crash is a result to report
        case.outcome, case.detail = "crashed", f"{type(exc).__name__}: {exc}"
    finally:
        harness.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkout", type=Path, help="a BehaviorTree.CPP source tree (e.g. tag 4.10.0)")
    parser.add_argument("--verbose", action="store_true")
    parser.add_argument("--plugin", action="append", default=[], help="also load leaves from this module")
    args = parser.parse_args(argv)
    global _PLUGINS
    _PLUGINS = tuple(args.plugin)
    builtins = builtin_nodes(args.checkout)
    cases, documents = extract(args.checkout, builtins)
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            if not case.outcome:
                run_case(case, Path(tmp))
    documents_builtin = builtin_documents(args.checkout, builtins)
    imported = 0
    with tempfile.TemporaryDirectory() as tmp:
        from bt.errors import SpecErrors
        from bt.registry import default_registry
        from bt.spec import Loader

        registry = default_registry(_PLUGINS)
        for index, (where, text) in enumerate(documents_builtin):
            path = args.checkout / where.split("#")[0]  # an .xml file is read in place (its includes)
            if path.suffix != ".xml":
                path = Path(tmp) / f"d{index}.xml"
                path.write_text(text.strip() + "\n", encoding="utf-8")
            try:
                Loader(registry, check_world=False).load(str(path), agent="main")
                imported += 1
            except SpecErrors as exc:
                if args.verbose:
                    print(f"  not imported  {where}: {exc.errors[0].format().replace(str(path), 'doc')}")
    counts: dict[str, int] = {}
    for case in cases:
        counts[case.outcome] = counts.get(case.outcome, 0) + 1
        if args.verbose:
            print(f"{case.outcome:>13}  {case.file} {case.test}: {case.detail}")
    print(f"XML documents in tests/ and examples/ sources: {documents}")
    print(f"documents using only built-in nodes: {len(documents_builtin)}, of which import: {imported}")
    print(f"tests with one built-in-only tree and an asserted tickWhileRunning status: {len(cases)}")
    for outcome in ("reproduced", "differs", "not imported", "crashed", "skipped"):
        print(f"  {outcome}: {counts.get(outcome, 0)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
