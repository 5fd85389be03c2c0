"""Built-in leaves. Registered with the framework through the ``bt.leaves`` entry point."""

from behaviours.generic import GENERIC_LEAVES

LEAVES: list[type] = [*GENERIC_LEAVES]
