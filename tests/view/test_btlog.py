"""`bt trace --btlog`: a Groot2 replay log in BT.CPP 4's FileLogger2 layout, checked by a reader written from
that layout (magic and protocol, int32 XML size, the XML, int64 first timestamp, 9-byte transitions)."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET

from bt.cli import main
from bt.trace import read_trace

from .conftest import replay


def read_btlog(data: bytes) -> tuple[ET.Element, int, list[tuple[int, int, int]]]:
    """(XML root, first timestamp in us, [(us since first, uid, status)])."""
    assert data[:18] == b"BTCPP4-FileLogger2" and data[18] == 1
    (size,) = struct.unpack_from("<i", data, 19)
    xml = ET.fromstring(data[23:23 + size].decode("utf-8"))
    (first,) = struct.unpack_from("<q", data, 23 + size)
    body = data[31 + size:]
    assert len(body) % 9 == 0
    transitions = []
    for k in range(0, len(body), 9):
        stamp = int.from_bytes(body[k:k + 6], "little")
        uid, status = struct.unpack_from("<HB", body, k + 6)
        transitions.append((stamp, uid, status))
    return xml, first, transitions


def _paths_by_uid(xml: ET.Element) -> dict[int, str]:
    """uid -> our node path (agent/name/name...), for the nodes inside each agent's BehaviorTree."""
    found: dict[int, str] = {}

    def visit(element: ET.Element, prefix: str) -> None:
        path = f"{prefix}/{element.get('name')}"
        found[int(element.get("_uid"))] = path
        for child in element:
            visit(child, path)

    for tree in xml.findall("BehaviorTree"):
        if tree.get("ID") == "agents":
            continue
        for top in tree:
            visit(top, tree.get("ID"))
    return found


def test_btlog_replays_to_the_trace(breaker_trace, tmp_path, capsys):
    out = str(tmp_path / "run.btlog")
    assert main(["trace", breaker_trace, "--btlog", out]) == 0
    assert "wrote" in capsys.readouterr().out
    xml, first, transitions = read_btlog(open(out, "rb").read())
    assert xml.tag == "root" and xml.get("BTCPP_format") == "4" and first == 0
    uids = [int(e.get("_uid")) for e in xml.iter() if e.get("_uid")]
    assert len(uids) == len(set(uids)) and max(uids) < 2 ** 16
    by_uid = _paths_by_uid(xml)
    records = read_trace(breaker_trace)
    ticks = [r for r in records[1:] if r.get("type") == "tick"]
    # every status change of the trace, at its tick's sim time, and nothing else for the agents' nodes
    expected = [(round(r["t"] * 1e6), path, status) for r in ticks
                for changes in r.get("agents", {}).values() for path, status in changes.items()]
    names = ["INVALID", "RUNNING", "SUCCESS", "FAILURE"]
    got = [(stamp, by_uid[uid], names[status]) for stamp, uid, status in transitions if uid in by_uid]
    assert got == expected
    final, _ = replay(records, ticks[-1]["tick"])
    replayed = dict.fromkeys(by_uid.values(), "INVALID")
    for _, path, status in got:
        replayed[path] = status
    assert replayed == final
    # the main tree: a Parallel of one SubTree per agent, each showing its agent's root status
    main_tree = xml.find("BehaviorTree[@ID='agents']")
    subtrees = {e.get("ID"): int(e.get("_uid")) for e in main_tree.iter("SubTree")}
    assert set(subtrees) == {"alice", "bob"}
    last = {uid: status for _, uid, status in transitions}
    assert last[subtrees["bob"]] == 3 and last[subtrees["alice"]] == 3
    sync = xml.find(".//Sync[@name='Sync[again]']")
    assert sync is not None and sync.get("barrier") == "again"
    assert xml.find("TreeNodesModel/Decorator[@ID='Sync']/input_port[@name='barrier']") is not None


def test_btlog_needs_the_groot_suffix(breaker_trace, tmp_path, capsys):
    assert main(["trace", breaker_trace, "--btlog", str(tmp_path / "run.log")]) == 2
    assert "*.btlog" in capsys.readouterr().err
