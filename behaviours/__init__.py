"""Built-in leaves. Registered with the framework through the ``bt.leaves`` entry point."""

LEAVES: list[type] = []
