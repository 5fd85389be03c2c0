"""Generic leaves: waiting, blackboard checks, logging, fixed results, and joint-space moves and the gripper
of any robot through the robot API of ``bt.sim``. SetBlackboard is a BehaviorTree.CPP built-in (bt.nodes)."""

from behaviours.generic.check_blackboard import CheckBlackboard, Comparison
from behaviours.generic.fail import Fail
from behaviours.generic.log import Log, LogLevel
from behaviours.generic.move_joints import MoveJoints
from behaviours.generic.running import Running
from behaviours.generic.set_gripper import SetGripper
from behaviours.generic.succeed import Succeed
from behaviours.generic.wait import Wait

GENERIC_LEAVES: list[type] = [Wait, CheckBlackboard, Log, Succeed, Fail, Running]
MOTION_LEAVES: list[type] = [MoveJoints, SetGripper]

__all__ = ["GENERIC_LEAVES", "MOTION_LEAVES", "Comparison", "LogLevel", *[c.__name__ for c in GENERIC_LEAVES + MOTION_LEAVES]]
