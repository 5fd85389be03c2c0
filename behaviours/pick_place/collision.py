"""The workcell as the world lists it, for the planning checks of :mod:`skills.planning.workcell`."""

from __future__ import annotations

from typing import Any

from skills.planning.collision import Box
from skills.planning.workcell import GROUND_SLAB


def boxes_from_world(world: Any) -> list[Box]:
    """The ground slab and the static boxes ``world.static_boxes()`` lists (the cell's known layout).

    Raises:
        RuntimeError: If ``world`` lists no static boxes (no physics world).
    """
    if world is None or not hasattr(world, "static_boxes"):
        raise RuntimeError("the world lists no static boxes (a physics world is needed)")
    boxes = [Box(b.centre_world, b.half_extents, b.rotation_box_to_world) for b in world.static_boxes()]
    return [GROUND_SLAB, *boxes]
