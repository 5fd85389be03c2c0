"""Leaves of the Franka pick-and-place with evasion (seed 001 as a behaviour tree).

Grasp, Retract, Plan, Navigate, Evade, Reach, Release, Track and the DangerNear condition; see
trees/pick_and_place.yaml for how they fit together.
"""

from behaviours.pick_place.grasp import Grasp
from behaviours.pick_place.motion import Evade, Navigate, Reach, Release, Retract
from behaviours.pick_place.planning import Plan, Planner
from behaviours.pick_place.safety import DangerNear
from behaviours.pick_place.track import Track

PICK_PLACE_LEAVES: list[type] = [Grasp, Retract, Plan, Navigate, Evade, Reach, Release, Track, DangerNear]

__all__ = ["PICK_PLACE_LEAVES", "Planner", *[leaf.__name__ for leaf in PICK_PLACE_LEAVES]]
