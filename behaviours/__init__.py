"""Built-in leaves. Registered with the framework through the ``bt.leaves`` entry point."""

from behaviours.arm import ARM_LEAVES
from behaviours.basket import BASKET_LEAVES
from behaviours.generic import GENERIC_LEAVES
from behaviours.motion import MOTION_LEAVES
from behaviours.pick_place import PICK_PLACE_LEAVES

LEAVES: list[type] = [*GENERIC_LEAVES, *MOTION_LEAVES, *PICK_PLACE_LEAVES, *BASKET_LEAVES, *ARM_LEAVES]
