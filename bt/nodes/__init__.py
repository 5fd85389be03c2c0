"""BehaviorTree.CPP v4's built-in nodes on py_trees, by their own names, ports and semantics.

Leaves (registered like any leaf, see :data:`LEAVES`): AlwaysSuccess, AlwaysFailure, Script, ScriptCondition,
SetBlackboard, UnsetBlackboard, Sleep. Controls and decorators are built by :mod:`bt.build` from
:mod:`bt.catalog`. SKIPPED is emulated as described in :mod:`bt.nodes._base`; pre- and post-conditions
(``_skipIf``, ``_onSuccess``, ...) in :mod:`bt.nodes.conditions`.
"""

from bt.nodes._base import SKIPPED, BlackboardInput
from bt.nodes.always_failure import AlwaysFailure
from bt.nodes.always_success import AlwaysSuccess
from bt.nodes.delay import Delay
from bt.nodes.fallback import Fallback
from bt.nodes.force_failure import ForceFailure
from bt.nodes.force_success import ForceSuccess
from bt.nodes.if_then_else import IfThenElse
from bt.nodes.keep_running_until_failure import KeepRunningUntilFailure
from bt.nodes.loop import Loop
from bt.nodes.parallel import Parallel
from bt.nodes.parallel_all import ParallelAll
from bt.nodes.precondition import Precondition
from bt.nodes.reactive import ReactiveFallback, ReactiveSequence
from bt.nodes.repeat import Repeat
from bt.nodes.retry_until_successful import RetryUntilSuccessful
from bt.nodes.run_once import RunOnce
from bt.nodes.script import Script
from bt.nodes.script_condition import ScriptCondition
from bt.nodes.sequence import Sequence, SequenceWithMemory
from bt.nodes.set_blackboard import SetBlackboard
from bt.nodes.sleep import Sleep
from bt.nodes.switch import Switch
from bt.nodes.timeout import Timeout
from bt.nodes.try_catch import TryCatch
from bt.nodes.unset_blackboard import UnsetBlackboard
from bt.nodes.while_do_else import WhileDoElse

LEAVES: list[type] = [AlwaysSuccess, AlwaysFailure, Script, ScriptCondition, SetBlackboard, UnsetBlackboard, Sleep]
"""The BT.CPP built-in leaves; registered through the ``bt.leaves`` entry point ``btcpp``."""

__all__ = [
    "LEAVES", "SKIPPED", "AlwaysFailure", "AlwaysSuccess", "BlackboardInput", "Delay", "Fallback", "ForceFailure",
    "ForceSuccess", "IfThenElse", "KeepRunningUntilFailure", "Loop", "Parallel", "ParallelAll", "Precondition",
    "ReactiveFallback", "ReactiveSequence", "Repeat", "RetryUntilSuccessful", "RunOnce", "Script",
    "ScriptCondition", "Sequence", "SequenceWithMemory", "SetBlackboard", "Sleep", "Switch", "Timeout",
    "TryCatch", "UnsetBlackboard", "WhileDoElse",
]
