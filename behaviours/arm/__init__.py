"""Generic arm leaves: any robot whose configuration has an arm (and, for grasping, a gripper)."""

from behaviours.arm.move_to import MoveTo

ARM_LEAVES: list[type] = [MoveTo]
