"""Robot adapters by model name."""

from __future__ import annotations

from bt.sim.robots.base import JointInfo, JointStates, Robot
from bt.sim.robots.nao import Nao
from bt.sim.robots.panda import Panda

ROBOT_MODELS: dict[str, type[Robot]] = {Panda.MODEL: Panda, Nao.MODEL: Nao}

__all__ = ["ROBOT_MODELS", "JointInfo", "JointStates", "Nao", "Panda", "Robot"]
