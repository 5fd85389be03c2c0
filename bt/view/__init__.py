"""``bt view``: a trace as one self-contained HTML page (no network), optionally with the run's video."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from bt.view.model import build_model, load_node_specs, spec_details, state_at
from bt.view.video import video_source

__all__ = ["build_model", "load_node_specs", "render_page", "spec_details", "state_at", "video_source"]


def _static(name: str) -> str:
    return resources.files("bt.view").joinpath("static", name).read_text(encoding="utf-8")


def render_page(model: dict[str, Any], video: dict[str, Any] | None = None) -> str:
    """The page: the viewer's HTML with its CSS, script and data inlined.

    Args:
        model: From :func:`build_model`.
        video: ``{"src": data URI, "fps": frames per second}`` from :func:`video_source`, or None.
    """
    data = dict(model)
    if video is not None:
        data["video"] = video
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=False)
    text = text.replace("<", "\\u003c")  # no "</script>" or "<!--" from the data can reach the HTML parser
    title = f"bt view: {model.get('scenario') or 'trace'} (seed {model.get('seed')})"
    page = _static("viewer.html")
    for key, value in (("__TITLE__", title.replace("<", "&lt;")), ("__CSS__", _static("viewer.css")),
                       ("__JS__", _static("viewer.js")), ("__DATA__", text)):
        page = page.replace(key, value, 1)
    return page
