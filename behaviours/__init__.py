"""Built-in leaves, one per file, grouped by task: generic/, arm/, pick_place/, basket/. Registered with the
framework through the ``bt.leaves`` entry point (``behaviours:LEAVES``); docs/leaves.md tells how to write one.
"""

from behaviours.arm import ARM_LEAVES
from behaviours.basket import BASKET_LEAVES
from behaviours.generic import GENERIC_LEAVES, MOTION_LEAVES
from behaviours.pick_place import PICK_PLACE_LEAVES

LEAVES: list[type] = [*GENERIC_LEAVES, *MOTION_LEAVES, *PICK_PLACE_LEAVES, *BASKET_LEAVES, *ARM_LEAVES]
