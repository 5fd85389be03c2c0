"""Generic arm leaves: any robot whose configuration has an arm (and, for grasping, a gripper)."""

from behaviours.arm.close_gripper import CloseGripper
from behaviours.arm.move_linear import MoveLinear
from behaviours.arm.move_to import MoveTo
from behaviours.arm.open_gripper import OpenGripper
from behaviours.arm.perceive import Perceive
from behaviours.arm.pick_object import PickObject
from behaviours.arm.place_at import PlaceAt

ARM_LEAVES: list[type] = [MoveTo, MoveLinear, OpenGripper, CloseGripper, Perceive, PickObject, PlaceAt]
