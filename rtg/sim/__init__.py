"""The PyBullet world every stage runs in: table, Franka Panda, objects, RGB-D camera.

Public names: :class:`World`, :class:`SimConfig`, :class:`CameraConfig`, :class:`Observation`,
:class:`ObjectInfo`, :class:`PandaRobot`.
"""

from rtg.sim.config import SPLITS, CameraConfig, SimConfig
from rtg.sim.robot import PandaRobot
from rtg.sim.types import ObjectInfo, Observation
from rtg.sim.world import World

__all__ = ["World", "SimConfig", "CameraConfig", "Observation", "ObjectInfo", "PandaRobot", "SPLITS"]
