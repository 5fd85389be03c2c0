"""Every malformed file in tests/data/malformed/ is refused by the real CLI with a located, hinted error.

Each corpus file states what it expects in leading comments::

    # expect: 9:14 unknown port 'heigth'          an error at line 9, column 14 whose text has this substring
    # expect: parts/b.yaml:2:11 include cycle     ... located in another file (relative to the corpus)
    # path: misspelled_port/seq/Lift              the node path of the preceding expect
    # hint: did you mean 'height'                 a further substring of the preceding expect's line
    # note: 16:13 left then meets 'b'             a related location printed as a note
    # requires: bt.sim                            skip when that module cannot be imported

The test runs ``bt validate`` in-process (``bt.cli.main``) and asserts exit code 2, each expected
``file:line:col: error:`` line with its node path and substrings, each note, and no traceback.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from bt.cli import main

CORPUS = Path(__file__).resolve().parent.parent / "data" / "malformed"
PLUGIN = CORPUS / "plugin_leaves.py"
_LOC_RE = re.compile(
    r"^(?:(?P<file>[^\s:]*[A-Za-z_.][^\s:]*):)?(?P<line>\d+)(?::(?P<col>\d+))?\s+(?P<text>.+)$"
)


@dataclass
class Expectation:
    """One line of output the CLI must print for a corpus file."""

    file: Path
    line: int
    col: int | None
    text: str
    kind: str = "error"  # error | note
    path: str = ""
    hints: list[str] = field(default_factory=list)

    def pattern(self) -> re.Pattern[str]:
        col = str(self.col) if self.col is not None else r"\d+"
        shown = re.escape(os.path.relpath(self.file, CORPUS))
        return re.compile(rf"^{shown}:{self.line}:{col}: {self.kind}: (.*)$", re.M)


@dataclass
class Case:
    """A corpus file with its expectations."""

    file: Path
    expects: list[Expectation]
    requires: list[str]


def parse_case(path: Path) -> Case:
    """Read the leading comment block of a corpus file."""
    expects: list[Expectation] = []
    requires: list[str] = []
    for raw in path.read_text(encoding="utf-8").splitlines():
        if not raw.startswith("#"):
            break
        body = raw[1:].strip()
        key, _, value = body.partition(":")
        value = value.strip()
        if key in ("expect", "note"):
            match = _LOC_RE.match(value)
            assert match, f"{path.name}: cannot read '{raw}'"
            file = (CORPUS / match["file"]) if match["file"] else path
            col = int(match["col"]) if match["col"] else None
            expects.append(
                Expectation(
                    file, int(match["line"]), col, match["text"], kind="error" if key == "expect" else "note"
                )
            )
        elif key == "path":
            expects[-1].path = value
        elif key == "hint":
            expects[-1].hints.append(value)
        elif key == "requires":
            requires.append(value)
    assert any(e.kind == "error" for e in expects), f"{path.name}: no '# expect:' line"
    return Case(path, expects, requires)


CASES = sorted(CORPUS.glob("*.yaml"))


def test_corpus_is_large_enough() -> None:
    assert len(CASES) >= 30


def check_output(case: Case, code: int, stderr: str) -> None:
    assert code == 2, f"exit code {code}, stderr:\n{stderr}"
    assert "Traceback" not in stderr
    assert "internal error" not in stderr
    for expect in case.expects:
        found = expect.pattern().findall(stderr)
        assert found, f"no {expect.kind} at {expect.file.name}:{expect.line}:{expect.col} in:\n{stderr}"
        # One of the lines at that location must carry the whole expectation.
        wanted = [expect.text, *expect.hints]
        if expect.path:
            wanted.append(f"{expect.path}: ")
        texts = list(found)
        ok = [
            t for t in texts if all(w in t for w in wanted) and (not expect.path or t.startswith(expect.path))
        ]
        assert ok, f"expected {wanted!r} at {expect.file.name}:{expect.line}, got {texts!r}"


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_malformed_file_is_refused(path: Path, capsys: pytest.CaptureFixture[str], monkeypatch) -> None:
    case = parse_case(path)
    for module in case.requires:
        pytest.importorskip(module)
    monkeypatch.chdir(CORPUS)
    code = main(["validate", "--plugin", str(PLUGIN), path.name])
    captured = capsys.readouterr()
    check_output(case, code, captured.err)
    assert "ok (" not in captured.out


def test_subprocess_reports_the_location_and_exit_code() -> None:
    """The installed entry point behaves like the in-process call (exit code 2, no traceback)."""
    case = parse_case(CORPUS / "misspelled_port.yaml")
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "bt", "validate", "--plugin", str(PLUGIN), case.file.name],
        cwd=CORPUS,
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
        check=False,
    )
    check_output(case, done.returncode, done.stderr)


def test_every_file_is_reported_when_several_are_given(
    capsys: pytest.CaptureFixture[str], monkeypatch
) -> None:
    """``bt validate a b`` reports both files and still exits 2."""
    monkeypatch.chdir(CORPUS)
    code = main(["validate", "--plugin", str(PLUGIN), "misspelled_port.yaml", "bad_enum.yaml"])
    err = capsys.readouterr().err
    assert code == 2
    assert "misspelled_port.yaml:" in err and "bad_enum.yaml:" in err
