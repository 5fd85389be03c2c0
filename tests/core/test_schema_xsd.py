"""`bt schema --format xsd`: the XML Schema validates the XML `bt show --format xml` writes, and refuses faults.

Validated with the ``xmlschema`` package (XSD 1.0).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import xmlschema

from bt.cli import main
from bt.registry import default_registry
from bt.schema import xsd

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "tests" / "data" / "malformed" / "plugin_leaves.py"


@pytest.fixture(scope="module")
def schema() -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(xsd(default_registry([str(PLUGIN)])))


def _tree_files(tmp_path: Path) -> list[Path]:
    """The tree files under trees/ and the complete examples of docs/trees.md (written out with companions)."""
    files = [p for p in sorted((ROOT / "trees").rglob("*.yaml")) if "agents:" not in p.read_text()]
    text = (ROOT / "docs" / "trees.md").read_text(encoding="utf-8")
    for match in re.finditer(r"```yaml\n(# file: (?P<name>[\w./-]+)[^\n]*\n.*?)```", text, re.S):
        target = tmp_path / "docs" / match["name"]
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(match.group(1), encoding="utf-8")
        if "agents:" not in match.group(1):
            files.append(target)
    return files


def test_the_xml_of_every_tree_file_validates(schema, tmp_path, capsys):
    converted, refused = [], []
    for path in _tree_files(tmp_path):
        out = tmp_path / "xml" / (path.stem + ".xml")
        out.parent.mkdir(exist_ok=True)
        if main(["show", "--format", "xml", str(path), "-o", str(out)]) != 0:
            refused.append(path.name)  # e.g. a mapping literal has no XML attribute form (bt.xmlconv)
            continue
        errors = [str(e).splitlines()[0] for e in schema.iter_errors(str(out))]
        assert errors == [], f"{path}: {errors}"
        assert main(["validate", str(out)]) == 0, capsys.readouterr().err  # and bt reads it back
        converted.append(path.name)
    capsys.readouterr()
    assert {"hooker.yaml", "party.yaml", "reach.yaml", "carry.yaml", "common.yaml"} <= set(converted), refused
    assert len(converted) >= 8


def test_the_palette_of_bt_leaves_validates(schema, capsys):
    assert main(["leaves", "--format", "xml", "--plugin", str(PLUGIN)]) == 0
    palette = capsys.readouterr().out
    assert "<TreeNodesModel>" in palette
    assert list(schema.iter_errors(palette)) == []


_TREE = """<root BTCPP_format="4" main_tree_to_execute="main">
  <BehaviorTree ID="main">
    <Sequence name="seq" memory="true">
      {node}
      <SubTree ID="other" name="other" target="{{goal}}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="other"><Wait duration="{{target}}"/></BehaviorTree>
</root>"""


@pytest.mark.parametrize("node,fault", [
    ('<Heft height="0.15" speed="{v}"/>', None),
    ('<Grab mode="pinch" holding="{held}"/>', None),
    ('<Retry attempts="2"><Heft height="1e-3"/></Retry>', None),
    ('<Heft heigth="0.15"/>', "heigth"),  # a misspelled port
    ("<Heft/>", "height"),  # a required port missing
    ('<Heft height="high"/>', "high"),  # not a number
    ('<Grab mode="pinsh"/>', "pinsh"),  # not one of the enum
    ('<Grab mode="open" holding="held"/>', "held"),  # an output port needs a {key}
    ('<Sequence memory="yes"><Heft height="1"/></Sequence>', "yes"),
    ('<Inverter><Heft height="1"/><Heft height="2"/></Inverter>', "Heft"),  # a decorator takes one child
    ('<Wiat duration="1"/>', "Wiat"),  # an unknown tag
])
def test_faults_in_the_xml_are_refused(schema, node, fault, tmp_path, capsys):
    document = _TREE.format(node=node)
    errors = [str(e) for e in schema.iter_errors(document)]
    if fault is None:
        assert errors == []
    else:
        assert errors and fault in errors[0], errors
    # The XSD and bt's XML reader (bt.xmlsrc) agree: what one refuses, the other does.
    path = tmp_path / "tree.xml"
    path.write_text(document, encoding="utf-8")
    assert main(["validate", "--plugin", str(PLUGIN), str(path)]) == (0 if fault is None else 2)
    capsys.readouterr()


def test_ports_carry_their_types_defaults_and_descriptions():
    text = xsd(default_registry([str(PLUGIN)]))
    assert '<xs:attribute name="height" type="doubleOrBlackboardType" use="required">' in text
    assert '<xs:attribute name="speed" type="doubleOrBlackboardType" default="0.1">' in text
    assert '<xs:attribute name="holding" type="blackboardType">' in text  # an output port
    assert '<xs:enumeration value="pinch" />' in text
    assert "<xs:documentation>m/s</xs:documentation>" in text
