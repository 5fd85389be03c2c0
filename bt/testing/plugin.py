"""pytest fixtures of :mod:`bt.testing` (registered as the ``pytest11`` entry point ``bt``).

- ``bt_leaf(leaf, inputs=None, **options)``: a :class:`bt.testing.TreeHarness` of one leaf.
- ``bt_tree(tree, **options)``: a :class:`bt.testing.TreeHarness` of a tree (path, YAML text or mapping).

Every harness a test makes is closed after it (its world released) and the py_trees blackboard, which is
process-global, is cleared before and after the test.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import py_trees
import pytest

from bt.testing import TreeHarness, leaf_harness, tree_harness


def _factory(make: Callable[..., TreeHarness]) -> Iterator[Callable[..., TreeHarness]]:
    made: list[TreeHarness] = []
    py_trees.blackboard.Blackboard.clear()

    def build(*args: Any, **kwargs: Any) -> TreeHarness:
        harness = make(*args, **kwargs)
        made.append(harness)
        return harness

    try:
        yield build
    finally:
        for harness in made:
            harness.close()
        py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def bt_leaf() -> Iterator[Callable[..., TreeHarness]]:
    """Make a harness of one leaf: ``bt_leaf(MyLeaf, inputs={...}, world=..., robot=...)``."""
    yield from _factory(leaf_harness)


@pytest.fixture
def bt_tree() -> Iterator[Callable[..., TreeHarness]]:
    """Make a harness of a tree: ``bt_tree("tree.yaml")``, ``bt_tree({"Wait": {"duration": 1}})``."""
    yield from _factory(tree_harness)
