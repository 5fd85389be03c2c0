"""The viewer in a real browser (Debian's chromium driven by Playwright): node colours and feedback at a
tick against the trace, keyboard stepping and event jumps, the video kept at the selected tick, and a
2,000-node x 10,000-tick trace rebuilt correctly from checkpoints and changes.

Skipped, with the reason, where chromium or Playwright is missing (CI installs both)."""

from __future__ import annotations

import os
import shutil

import cv2
import numpy as np
import pytest

from bt.cli import main
from bt.trace import read_trace
from bt.view import build_model, render_page, state_at
from bt.view.synthetic import synthetic_trace

from .conftest import replay

CHROMIUM = os.environ.get("BT_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run"]
# the page's status colours (viewer.css), as the browser reports them
COLOURS = {"INVALID": "rgb(224, 224, 224)", "RUNNING": "rgb(255, 204, 128)",
           "SUCCESS": "rgb(165, 214, 167)", "FAILURE": "rgb(239, 154, 154)"}


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (pip install playwright)")
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no chromium at {CHROMIUM} (apt-get install chromium)")
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    tab = context.new_page()
    problems: list[str] = []
    tab.on("pageerror", lambda exc: problems.append(str(exc)))
    tab.on("request", lambda request: problems.append(f"network: {request.url}")
           if not request.url.startswith(("file:", "data:", "blob:")) else None)
    yield tab
    context.close()
    assert not problems, problems


def _open(page, path: str, tick: int) -> None:
    page.goto(f"file://{path}#tick={tick}")
    page.wait_for_selector("body[data-ready='1']")


def _shown(page) -> dict[str, tuple[str, str, str, str]]:
    """Per visible node row: (status, label background colour, feedback, error)."""
    return page.evaluate("""() => Object.fromEntries([...document.querySelectorAll('.node:not([hidden])')].map(r => [
        r.dataset.path, [r.dataset.status, getComputedStyle(r.querySelector('.label')).backgroundColor,
                         r.querySelector('.fb').textContent, r.querySelector('.err').textContent]]))""")


def _assert_matches_trace(page, records, tick: int) -> None:
    status, feedback = replay(records, tick)
    shown = _shown(page)
    assert set(shown) == set(status)
    for path, (state, colour, text, _) in shown.items():
        assert state == status[path], path
        assert colour == COLOURS[status[path]], path
        assert text == feedback[path], path
    assert page.evaluate("document.body.dataset.tick") == str(tick)


@pytest.fixture(scope="module")
def breaker_page(breaker_trace, tmp_path_factory) -> tuple[str, list[dict]]:
    out = str(tmp_path_factory.mktemp("view") / "breaker.html")
    assert main(["view", breaker_trace, "-o", out]) == 0
    return out, read_trace(breaker_trace)


def test_opens_at_the_tick_of_the_address_with_the_trace_colours_and_feedback(page, breaker_page):
    path, records = breaker_page
    for tick in (0, 10, 21):
        _open(page, path, tick)
        _assert_matches_trace(page, records, tick)
    shown = _shown(page)
    assert shown["bob/Sequence/Explode"][3] == "error: update: RuntimeError: boom at the tool"
    assert shown["alice/Sequence/Sync[go]/Log"][2] == "together"
    assert "again break: bob ended" in page.inner_text("#events")
    assert "success" not in page.inner_text("#title")  # both roots failed


def test_keyboard_steps_ticks_and_jumps_to_barrier_events(page, breaker_page):
    path, records = breaker_page
    _open(page, path, 5)
    page.keyboard.press("ArrowRight")
    _assert_matches_trace(page, records, 6)
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    _assert_matches_trace(page, records, 4)
    event_ticks = sorted({r["tick"] for r in records[1:] if r.get("barriers")})
    assert event_ticks == [10, 20, 21]
    for expected in event_ticks:
        page.keyboard.press("n")
        _assert_matches_trace(page, records, expected)
    page.keyboard.press("p")
    _assert_matches_trace(page, records, 20)
    page.keyboard.press("End")
    assert page.evaluate("location.hash") == f"#tick={len(records) - 3}"


def test_video_follows_the_scrubber(page, breaker_trace, tmp_path):
    fps = 20.0
    video = str(tmp_path / "run.mp4")
    writer = cv2.VideoWriter(video, cv2.VideoWriter_fourcc(*"mp4v"), fps, (64, 48))
    for k in range(24):  # one frame per tick of the 1.1 s run
        writer.write(np.full((48, 64, 3), 10 * k, np.uint8))
    writer.release()
    out = str(tmp_path / "v.html")
    assert main(["view", breaker_trace, "--video", video, "-o", out]) == 0
    times = [r["t"] for r in read_trace(breaker_trace)[1:] if r.get("type") == "tick"]
    _open(page, out, 12)
    page.wait_for_function("document.getElementById('video').readyState >= 1")
    for key, tick in ((None, 12), ("ArrowRight", 13), ("n", 20)):
        if key:
            page.keyboard.press(key)
        page.wait_for_function(
            f"Math.abs(document.getElementById('video').currentTime - {times[tick]}) < {0.5 / fps}")
        assert page.evaluate("document.body.dataset.tick") == str(tick)


def test_large_trace_state_from_checkpoints_matches_a_replay(page, tmp_path):
    records = synthetic_trace(nodes=2000, ticks=10000)
    model = build_model(records)
    out = tmp_path / "big.html"
    out.write_text(render_page(model), encoding="utf-8")
    _open(page, str(out), 7777)
    assert page.evaluate("document.querySelectorAll('.node').length") < 200  # only the rows in view exist
    for tick in (7777, 7778, 3, 9999, 128, 127, 5000):  # forwards, backwards, across checkpoints
        page.evaluate(f"window.btViewer.setTick({tick})")
        want = state_at(model, tick)[0]  # equals a replay of the trace lines (test_model)
        assert page.evaluate(f"window.btViewer.stateAt({tick}).status") == want
        status = dict(zip((n["path"] for n in model["nodes"]), want, strict=True))
        for path, (state, colour, _, _) in _shown(page).items():
            assert state == status[path] and colour == COLOURS[state], path


def test_screenshot(page, breaker_page, tmp_path):
    """A picture of the page (README's is taken with BT_VIEWER_SCREENSHOT=docs/images/viewer.png and the
    basket demo's page in BT_VIEWER_PAGE)."""
    path, _ = breaker_page
    target = os.environ.get("BT_VIEWER_SCREENSHOT") or str(tmp_path / "viewer.png")
    _open(page, os.path.abspath(os.environ.get("BT_VIEWER_PAGE", path)), int(os.environ.get("BT_VIEWER_TICK", 21)))
    page.screenshot(path=target)
    image = cv2.imread(target)
    assert image is not None and image.shape[:2] == (900, 1400)
    assert image.std() > 20  # not a blank page
