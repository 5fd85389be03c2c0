"""The schema in a real editor back end: Red Hat's ``yaml-language-server`` (npm) driven over stdio (LSP).

A tree file opened with the README's one-line modeline gets a diagnostic at a misspelled port, the ports of a
leaf as completions after its tag, and a port's description as hover text. Skipped, with the reason, where
node or the package is absent; ``.ci/run`` installs it (``npm install --prefix .ci/node yaml-language-server``).
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from bt.cli import main

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT = 90.0  # seconds for one answer (node starts slowly on a loaded machine)


def _absent(reason: str) -> None:
    if os.environ.get("BT_REQUIRE_LANGUAGE_SERVER"):  # set by .ci/run, which installs the server
        pytest.fail(reason)
    pytest.skip(reason)


def _server() -> list[str]:
    if shutil.which("node") is None:
        _absent("node is not installed (the language-server test needs node >= 18)")
    candidates = [os.environ.get("BT_YAML_LANGUAGE_SERVER", ""),
                  str(ROOT / ".ci" / "node" / "node_modules" / ".bin" / "yaml-language-server"),
                  shutil.which("yaml-language-server") or ""]
    for candidate in candidates:
        if candidate and os.access(candidate, os.X_OK):
            return [candidate, "--stdio"]
    _absent("yaml-language-server is not installed: npm install --prefix .ci/node yaml-language-server")
    return []


class LanguageClient:
    """A minimal LSP client: JSON-RPC messages with Content-Length headers over the server's stdio."""

    def __init__(self, command: list[str]) -> None:
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.DEVNULL)
        self.messages: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self.next_id = 0
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        stream = self.process.stdout
        assert stream is not None
        while True:
            headers = {}
            while True:
                line = stream.readline()
                if not line:
                    self.messages.put(None)
                    return
                if not line.strip():
                    break
                key, _, value = line.decode().partition(":")
                headers[key.strip().lower()] = value.strip()
            self.messages.put(json.loads(stream.read(int(headers["content-length"]))))

    def send(self, message: dict[str, Any]) -> None:
        data = json.dumps({"jsonrpc": "2.0", **message}).encode()
        assert self.process.stdin is not None
        self.process.stdin.write(b"Content-Length: %d\r\n\r\n" % len(data) + data)
        self.process.stdin.flush()

    def notify(self, method: str, params: dict[str, Any]) -> None:
        self.send({"method": method, "params": params})

    def request(self, method: str, params: dict[str, Any]) -> Any:
        self.next_id += 1
        ident = self.next_id
        self.send({"id": ident, "method": method, "params": params})
        return self.wait(lambda m: m.get("id") == ident and "method" not in m)["result"]

    def wait(self, wanted) -> dict[str, Any]:
        deadline = time.monotonic() + TIMEOUT
        while (left := deadline - time.monotonic()) > 0:
            try:
                message = self.messages.get(timeout=left)
            except queue.Empty:
                break
            if message is None:
                raise AssertionError("the language server exited")
            if "method" in message and "id" in message:  # a request from the server (configuration, ...)
                self.send({"id": message["id"], "result": [None] * len(message["params"].get("items", []))
                           if message["method"] == "workspace/configuration" else None})
                continue
            if wanted(message):
                return message
        raise AssertionError(f"no answer from the language server within {TIMEOUT:.0f} s")

    def close(self) -> None:
        try:
            self.request("shutdown", {})
            self.notify("exit", {})
            self.process.wait(timeout=10)
        except (AssertionError, OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()


TREE = """# yaml-language-server: $schema=bt.schema.json
Sequence:
  name: seq
  memory: true
  children:
    - Wait: {duraton: 1.0}
    - CheckBlackboard:
""" + " " * 8 + "\n"  # the cursor goes here, in the body of CheckBlackboard


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    command = _server()
    folder = tmp_path_factory.mktemp("editor")
    assert main(["schema", "-o", str(folder / "bt.schema.json")]) == 0
    client = LanguageClient(command)
    try:
        client.request("initialize", {"processId": os.getpid(), "rootUri": folder.as_uri(), "capabilities": {
            "textDocument": {"completion": {"completionItem": {"documentationFormat": ["plaintext"]}},
                             "hover": {"contentFormat": ["plaintext"]}, "publishDiagnostics": {}}}})
        client.notify("initialized", {})
        client.notify("workspace/didChangeConfiguration", {"settings": {"yaml": {
            "validate": True, "completion": True, "hover": True, "schemas": {}}}})
        uri = (folder / "tree.yaml").as_uri()
        client.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "yaml", "version": 1,
                                                                "text": TREE}})
        diagnostics = client.wait(lambda m: m.get("method") == "textDocument/publishDiagnostics"
                                  and m["params"]["uri"] == uri and m["params"]["diagnostics"])
        yield client, uri, diagnostics["params"]["diagnostics"]
    finally:
        client.close()


def test_a_misspelled_port_gets_a_diagnostic_at_the_port(session):
    _, _, diagnostics = session
    misspelled = [d for d in diagnostics if "duraton" in d["message"]]
    assert len(misspelled) == 1, diagnostics
    assert misspelled[0]["message"] == "Property duraton is not allowed."
    assert misspelled[0]["range"]["start"] == {"line": 5, "character": 13}
    assert {"name", "duration"} <= set(misspelled[0]["data"]["properties"])  # what the key may be instead
    assert any(d["message"] == 'Missing property "duration".' for d in diagnostics)


def test_completion_after_a_tag_lists_the_leaf_ports(session):
    client, uri, _ = session
    result = client.request("textDocument/completion", {"textDocument": {"uri": uri},
                                                       "position": {"line": 7, "character": 8}})
    items = result["items"] if isinstance(result, dict) else result
    ports = {item["label"]: item.get("documentation", "") for item in items}
    assert {"value", "expected", "operator", "wait", "name"} <= set(ports), sorted(ports)
    assert "default false" in str(ports["wait"])


def test_hover_on_a_tag_shows_its_summary(session):
    client, uri, _ = session
    hover = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                 "position": {"line": 6, "character": 8}})
    assert "SUCCESS when `value` compares true with `expected`" in json.dumps(hover)


SCENARIO = """# yaml-language-server: $schema=bt.schema.json
world:
  scene: basket_carry
  options:
""" + " " * 4 + """
agents:
  left:
    tree: t.yaml
    robot:
      model: nao
""" + " " * 6 + "\n"


def test_completion_offers_the_scene_s_options_and_the_robot_model_s_fields(session):
    client, uri, _ = session
    uri = uri.replace("tree.yaml", "scenario.yaml")
    client.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "yaml", "version": 1,
                                                            "text": SCENARIO}})

    def labels(line: int, character: int) -> set[str]:
        result = client.request("textDocument/completion", {"textDocument": {"uri": uri},
                                                           "position": {"line": line, "character": character}})
        return {item["label"] for item in (result["items"] if isinstance(result, dict) else result)}

    from bt.sim import ROBOT_MODELS, SCENES

    assert set(SCENES["basket_carry"].OPTIONS) <= labels(4, 4)
    assert set(ROBOT_MODELS["nao"].OPTIONS) | {"base"} <= labels(10, 6)
