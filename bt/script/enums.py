"""Enum names leaves register for scripts (BT.CPP's registerScriptingEnum).

A leaf class may declare ``SCRIPT_ENUMS``: an ``enum.IntEnum`` class, a mapping ``name -> int``, or a list
of either. Every registered leaf's names are visible in every script (``color == RED``). When two leaves
give one name different values, the later registration wins, as in BT.CPP.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from typing import Any


def _names(declared: Any) -> dict[str, int]:
    if isinstance(declared, type) and issubclass(declared, enum.Enum):
        return {member.name: int(member.value) for member in declared}
    if isinstance(declared, Mapping):
        return {str(k): int(v) for k, v in declared.items()}
    found: dict[str, int] = {}
    for item in declared or ():
        found.update(_names(item))
    return found


def script_enums(registry: Any) -> dict[str, int]:
    """Every enum name the registry's leaves declare, with its value."""
    names: dict[str, int] = {}
    for info in registry.leaves():
        names.update(_names(getattr(info.cls, "SCRIPT_ENUMS", ())))
    return names
