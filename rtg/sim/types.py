"""Plain data types that the simulator hands to every later stage.

These are the only ``rtg.sim`` names that other stages may import (``docs/architecture.md``): an :class:`Observation`
is what a real RGB-D camera would give, plus ground truth (segmentation, object list) for evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rtg.sim.config import TABLE_CENTER_XY, TABLE_EXTENT

__all__ = ["ObjectInfo", "Observation"]


@dataclass(frozen=True)
class ObjectInfo:
    """One object placed in the scene.

    Attributes:
        id: index of the object in the scene (0 … num_objects−1); the value ``Observation.seg`` uses.
        name: asset name, e.g. ``"random_urdfs/120"`` or ``"primitives/mug"``.
        color: colour name (one of :data:`rtg.colors.COLOR_NAMES`), what ``Query(color=…)`` matches.
        body_id: PyBullet body unique id in the owning world's client.
        rgb: (3,) float, the object's colour in [0, 1].
        scale: mesh scale factor applied to the asset.
        mass: kg.
        friction: lateral friction coefficient.
        aabb_min, aabb_max: (3,) float, world-frame axis-aligned bounding box after settling, metres.
    """

    id: int
    name: str
    color: str
    body_id: int
    rgb: tuple[float, float, float] = (0.5, 0.5, 0.5)
    scale: float = 1.0
    mass: float = 0.1
    friction: float = 1.0
    aabb_min: tuple[float, float, float] = (0.0, 0.0, 0.0)
    aabb_max: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Observation:
    """One RGB-D frame with its camera model and the scene's ground truth.

    Attributes:
        rgb: (H, W, 3) uint8 colour image.
        depth: (H, W) float32, metres along the camera's optical axis (OpenCV z), no noise unless configured;
            with the depth-sensor model (realistic scenes, ``conditions["noise"]``) 0 marks pixels without depth.
        seg: (H, W) int32, the :attr:`ObjectInfo.id` of the object seen at each pixel, −1 for table, robot, floor,
            furniture and walls (none of them objects).
        K: (3, 3) float64 intrinsics, pixels: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
        T_world_cam: (4, 4) float64 camera-to-world transform; camera frame is OpenCV (x right, y down, z forward).
        objects: the objects in the scene, ``objects[i].id == i``.
        table_height: world z of the table top, metres.
        table_center_xy: (x, y) world centre of the table top, metres.
        table_extent: (x, y) half extents of the table top (axis-aligned in the world), metres.
        conditions: what the scene drew, for benchmarks to break results down: ``scene`` (kind),
            ``camera_tilt_deg``, ``camera_distance`` (m), ``camera_azimuth_deg``, ``fy`` (px), ``noise``
            (bool: the depth went through the sensor model), ``robot_in_view`` (bool: at least 0.5 % of the
            pixels show the robot), ``robot_pixels``, ``robot_posed`` (the arm was posed over the table),
            ``table_height`` (m), ``distractors`` (count).
    """

    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray
    objects: list[ObjectInfo] = field(default_factory=list)
    table_height: float = 0.0
    table_center_xy: tuple[float, float] = TABLE_CENTER_XY
    table_extent: tuple[float, float] = TABLE_EXTENT
    conditions: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the images."""
        return int(self.depth.shape[0]), int(self.depth.shape[1])
