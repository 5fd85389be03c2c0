"""pybullet adapter: world, scenes, robots, cameras, recording.

Importing this package is cheap and creates no pybullet client (``bt validate`` imports it).
"""

from bt.sim.options import OptionSpec
from bt.sim.robots import ROBOT_MODELS, Robot
from bt.sim.scenes import SCENES, Scene
from bt.sim.world import World

__all__ = ["ROBOT_MODELS", "SCENES", "OptionSpec", "Robot", "Scene", "World"]
