"""SecureCheck: Algorithm 3 on the measured chains of the hooked team."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.basket.team_leaf import ARM_PORT, TeamLeaf
from skills.topology.entanglement import Manipulator, secure_entanglement


class SecureCheck(TeamLeaf, register=False):
    """Algorithm 3 on the measured chains of this agent and its partners; SUCCESS only when secure.

    RUNNING while a partner has not hooked yet or its chain is older than ``max_age`` (unless it passed its
    own check and holds still), or while not secure; FAILURE after ``timeout`` sim seconds with the last
    reason.
    """

    INPUT_PORTS = {
        "loop": PortInformation(np.ndarray, required=True, description="(k, 3) loop (world, m)"),
        "arm": ARM_PORT,
        "agents": PortInformation(int, required=False, default_value=2, description="agents hooking the loop"),
        "timeout": PortInformation(float, required=False, default_value=5.0, description="sim seconds"),
        "max_age": PortInformation(float, required=False, default_value=0.2, description="chain age (s)"),
    }
    OUTPUT_PORTS = {
        "secure": PortInformation(bool, required=False, description="the verdict"),
        "reason": PortInformation(str, required=False, description="why"),
    }

    def initialise(self) -> None:
        self.deadline = self.clock.now + self.get_input("timeout")
        self.last_reason = "no verdict yet"

    def update(self) -> Status:
        team = self.refresh()
        now = float(self.clock.now)
        partners = team.hooked_partners(self.agent_name, now, self.get_input("max_age"))
        needed = self.get_input("agents") - 1
        if len(partners) >= needed:
            manipulators = [Manipulator(team.members[self.agent_name].chain, name=self.agent_name)]
            manipulators += [Manipulator(m.chain, name=name) for name, m in sorted(partners.items())]
            verdict = secure_entanglement(manipulators, self.get_input("loop"))
            self.last_reason = verdict.reason
            self._set_output("secure", bool(verdict.secure))
            self._set_output("reason", verdict.reason)
            if verdict.secure:
                team.members[self.agent_name].secure_at = now
                self.share(team)
                self.feedback_message = f"secure: {verdict.reason}"
                return Status.SUCCESS
        else:
            self.last_reason = f"waiting for {needed - len(partners)} partner chain(s)"
        if self.clock.now > self.deadline:
            raise RuntimeError(f"not secure: {self.last_reason}")
        self.feedback_message = self.last_reason
        return Status.RUNNING
