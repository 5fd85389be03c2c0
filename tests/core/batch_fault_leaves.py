"""Leaves that break their worker, for the batch fault-injection tests (loaded with --plugin).

Each takes ``seeds`` (a comma list; empty = every seed) so one batch mixes broken and healthy episodes, and
``log`` (a file): every episode that ticks one of them appends ``seed pid`` to it once, so a test can count
how often each episode really ran and compare with the attempts recorded.
"""

from __future__ import annotations

import os
import signal
import time

from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation

from bt.context import LeafContext

COMMON = {
    "seeds": PortInformation(str, required=False, default_value=""),
    "log": PortInformation(str, required=False, default_value=""),
}


class _Fault(BehaviourWithPorts, register=False):
    INPUT_PORTS = dict(COMMON)
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def setup(self, context: LeafContext) -> None:
        self.seed = context.need("world").seed
        self.logged = False

    def armed(self) -> bool:
        """Log this run once; True when this episode's seed is one that breaks."""
        if not self.logged and self.get_input("log"):
            with open(self.get_input("log"), "a", encoding="utf-8") as handle:
                handle.write(f"{self.seed} {os.getpid()}\n")
            self.logged = True
        seeds = [int(s) for s in self.get_input("seeds").split(",") if s.strip()]
        return not seeds or self.seed in seeds


class Segfault(_Fault, register=False):
    """Kill this process with SIGSEGV (as a crashing C extension would) on the chosen seeds."""

    def update(self) -> Status:
        if self.armed():
            os.kill(os.getpid(), signal.SIGSEGV)
        return Status.SUCCESS


class Hang(_Fault, register=False):
    """Never return from update() on the chosen seeds (a leaf stuck in a loop)."""

    def update(self) -> Status:
        while self.armed():
            time.sleep(0.05)
        return Status.SUCCESS


class Dawdle(_Fault, register=False):
    """RUNNING for ``ticks`` ticks, each taking ``tick_s`` of wall time, then SUCCESS; on the chosen seeds,
    first writes this process's pid to ``pid_file`` (for a test to kill it mid-episode)."""

    INPUT_PORTS = {
        **COMMON,
        "ticks": PortInformation(int, required=False, default_value=20),
        "tick_s": PortInformation(float, required=False, default_value=0.02),
        "pid_file": PortInformation(str, required=False, default_value=""),
    }

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> Status:
        if self.armed() and self.get_input("pid_file") and self.count == 0:
            with open(self.get_input("pid_file") + ".tmp", "w", encoding="utf-8") as handle:
                handle.write(str(os.getpid()))
            os.replace(self.get_input("pid_file") + ".tmp", self.get_input("pid_file"))
        self.count += 1
        time.sleep(self.get_input("tick_s"))
        return Status.SUCCESS if self.count >= self.get_input("ticks") else Status.RUNNING


LEAVES = [Segfault, Hang, Dawdle]
