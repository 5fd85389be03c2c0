"""bt: behaviour-tree orchestration for single and cooperative robots."""

__version__ = "0.1.0"
