"""Topology and other algorithms; pure numpy/scipy, no py_trees or pybullet."""
