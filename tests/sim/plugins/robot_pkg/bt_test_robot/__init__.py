"""A robot plugin: pybullet's KUKA iiwa as a URDF robot configuration with a home pose of its own."""

from bt.sim.robots.config import robot_config
from bt.sim.robots.urdf_robot import UrdfRobot


class TinyKuka(UrdfRobot):
    """KUKA iiwa 7 from pybullet_data, elbow bent at start."""

    MODEL = "tiny_kuka"
    CONFIG = robot_config({"urdf": "kuka_iiwa/model.urdf", "home": {"lbr_iiwa_joint_4": -1.2}})
