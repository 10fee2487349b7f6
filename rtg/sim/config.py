"""Configuration of the simulated world."""

from __future__ import annotations

from dataclasses import dataclass, field

from rtg.errors import ConfigError
from rtg.sim.sensor import DepthSensorModel

__all__ = ["SimConfig", "CameraConfig", "RealisticSceneConfig", "SPLITS", "SCENES", "TABLE_EXTENT", "TABLE_CENTER_XY"]

SPLITS = ("train", "test", "primitives")
#: Scene kinds: ``"tabletop"`` (the default: one fixed camera over a table that fills the view, the shipped
#: model's training data) and ``"realistic"`` (drawn cameras, tables, floor, furniture, the robot in view and
#: a depth-sensor model; see :class:`RealisticSceneConfig`).
SCENES = ("tabletop", "realistic")
#: Table top half extents (x, y) in metres and its centre in the world xy plane, of the tabletop scene.
TABLE_EXTENT = (0.40, 0.50)
TABLE_CENTER_XY = (0.60, 0.0)


def _check_range(owner: str, name: str, rng: tuple[float, float], lo: float, hi: float) -> None:
    if len(rng) != 2 or not lo <= rng[0] <= rng[1] <= hi:
        raise ConfigError(f"{owner}.{name}: expected (min, max) with {lo} <= min <= max <= {hi}, found {rng!r}")


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole RGB-D camera looking down at the table.

    Attributes:
        width, height: image size, pixels.
        fy: vertical focal length, pixels (fx = fy: square pixels). 525 px at 640×480 as a Primesense/Kinect.
        distance: metres from the camera centre to ``target``; Dex-Net's data uses 0.65–0.75 m.
        tilt_deg: angle between the optical axis and the world's −z axis, degrees (0 = straight down).
        azimuth_deg: direction the camera is displaced towards from the target, degrees about world z
            (0 = +x, i.e. on the far side of the table, opposite the robot).
        target: (3,) world point the optical axis passes through, metres.
        near, far: clipping planes, metres.
        depth_noise_std: standard deviation of additive Gaussian depth noise, metres (0 = noiseless).
        depth_noise_scale: extra noise ∝ z² (metres⁻¹), as structured-light sensors.
    """

    width: int = 640
    height: int = 480
    fy: float = 525.0
    distance: float = 0.70
    tilt_deg: float = 18.0
    azimuth_deg: float = 0.0
    target: tuple[float, float, float] = (0.55, 0.0, 0.40)
    near: float = 0.05
    far: float = 3.0
    depth_noise_std: float = 0.0
    depth_noise_scale: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.width, int) and isinstance(self.height, int)) or self.width < 8 or self.height < 8:
            raise ConfigError(f"CameraConfig.width/height: expected ints >= 8, found {self.width!r}×{self.height!r}")
        if not self.fy > 0:
            raise ConfigError(f"CameraConfig.fy: expected > 0 pixels, found {self.fy!r}")
        if not self.near > 0 or not self.far > self.near:
            raise ConfigError(f"CameraConfig.near/far: expected 0 < near < far, found near={self.near}, far={self.far}")
        if not self.near < self.distance < self.far:
            raise ConfigError(f"CameraConfig.distance: expected within (near, far), found {self.distance}")
        if not 0.0 <= self.tilt_deg < 80.0:
            raise ConfigError(f"CameraConfig.tilt_deg: expected in [0, 80), found {self.tilt_deg}")
        if self.depth_noise_std < 0 or self.depth_noise_scale < 0:
            raise ConfigError("CameraConfig.depth_noise_std/scale: expected >= 0")
        if len(self.target) != 3:
            raise ConfigError(f"CameraConfig.target: expected 3 coordinates, found {self.target!r}")


@dataclass(frozen=True)
class RealisticSceneConfig:
    """What a ``scene="realistic"`` reset draws, each value uniformly from its (min, max) range.

    The Panda's base stays where it is (world origin, on a pedestal as high as the table), so the table is
    drawn within its reach: the table's near edge ``table_near_x`` metres in front of the base, the objects
    in the part of :attr:`SimConfig.workspace` that lies on the table top.

    Attributes:
        distance: camera centre to its target (a point on the table among the objects), metres.
        tilt_deg: angle between the optical axis and the table's normal, degrees.
        azimuth_deg: direction the camera is displaced towards, degrees about world z (0 = +x, far side).
        fy: focal length, pixels at the configured image size (fx = fy; RealSense / Primesense at 640×480:
            500–650 px); scaled with the width when the image is not 640 px wide.
        table_half_x, table_half_y: half extents of the table top, metres.
        table_height: world z of the table top, metres (the robot's base is at the same height).
        table_near_x: world x of the table's edge nearest the robot, metres.
        distractors: (min, max) furniture-like bodies off the table (cabinets, chairs, another table); ints.
        robot_in_view: probability that the arm is posed with its gripper over the table in the camera's view
            (otherwise it stays at home, in view or not as the camera falls).
        noise: probability that a scene's depth goes through the depth-sensor model (else exact depth).
        walls: probability of room walls beyond the furniture.
    """

    distance: tuple[float, float] = (0.5, 1.2)
    tilt_deg: tuple[float, float] = (0.0, 60.0)
    azimuth_deg: tuple[float, float] = (-180.0, 180.0)
    fy: tuple[float, float] = (500.0, 650.0)
    table_half_x: tuple[float, float] = (0.24, 0.40)
    table_half_y: tuple[float, float] = (0.30, 0.60)
    table_height: tuple[float, float] = (0.40, 0.50)
    table_near_x: tuple[float, float] = (0.18, 0.26)
    distractors: tuple[int, int] = (2, 6)
    robot_in_view: float = 0.5
    noise: float = 0.75
    walls: float = 0.5

    def __post_init__(self) -> None:
        own = "RealisticSceneConfig"
        _check_range(own, "distance", self.distance, 0.2, 2.5)
        _check_range(own, "tilt_deg", self.tilt_deg, 0.0, 75.0)
        _check_range(own, "azimuth_deg", self.azimuth_deg, -360.0, 360.0)
        _check_range(own, "fy", self.fy, 1.0, 1e4)
        _check_range(own, "table_half_x", self.table_half_x, 0.15, 1.0)
        _check_range(own, "table_half_y", self.table_half_y, 0.15, 1.5)
        _check_range(own, "table_height", self.table_height, 0.38, 0.70)
        _check_range(own, "table_near_x", self.table_near_x, 0.12, 0.40)
        _check_range(own, "distractors", self.distractors, 0, 12)
        for name in ("robot_in_view", "noise", "walls"):
            if not 0 <= getattr(self, name) <= 1:
                raise ConfigError(f"{own}.{name}: expected a probability in [0, 1], found {getattr(self, name)!r}")


@dataclass(frozen=True)
class SimConfig:
    """Everything :class:`rtg.sim.World` needs to build a scene.

    Attributes:
        num_objects: objects dropped on the table (0 allowed).
        object_split: ``"train"`` / ``"test"`` (pybullet_data random_urdfs, KukaDiverseObjectEnv split) or
            ``"primitives"`` (the six shapes of the seed paper).
        objects: optional explicit asset names to place (overrides sampling from the split), e.g.
            ``("primitives/mug",)``; length must equal ``num_objects``.
        camera: the RGB-D camera.
        time_step: physics step, seconds (240 Hz as PyBullet's default).
        settle_steps: steps after each object drop so it comes to rest.
        max_settle_steps: upper bound on settling steps per object before the scene is resampled.
        workspace: (x_min, x_max, y_min, y_max) of object centres on the table, world metres.
        min_separation: minimum distance between object footprints when dropped, metres.
        table_height: world z of the table top, metres.
        with_robot: load the Panda (turn off for dataset generation with a free-floating hand).
        solver_iterations: PyBullet constraint solver iterations.
        scene: one of :data:`SCENES`; ``"tabletop"`` is the fixed scene above, ``"realistic"`` draws the
            camera pose and focal length, the table's size and height, furniture, the robot's posture and the
            sensor noise per reset from :attr:`realistic` (``camera`` then gives the image size, clipping
            planes and the Gaussian noise of scenes without the sensor model; ``table_height`` is drawn).
        realistic: the ranges of the realistic scene.
        sensor: the depth-sensor model of realistic scenes whose noise is on (ignored by the tabletop scene,
            whose noise is ``camera.depth_noise_std``/``depth_noise_scale`` as before).
    """

    num_objects: int = 3
    object_split: str = "test"
    objects: tuple[str, ...] | None = None
    camera: CameraConfig = CameraConfig()
    time_step: float = 1.0 / 240.0
    settle_steps: int = 240
    max_settle_steps: int = 960
    workspace: tuple[float, float, float, float] = (0.42, 0.68, -0.18, 0.18)
    min_separation: float = 0.015
    table_height: float = 0.40
    with_robot: bool = True
    solver_iterations: int = 150
    scene: str = "tabletop"
    realistic: RealisticSceneConfig = field(default_factory=RealisticSceneConfig)
    sensor: DepthSensorModel = field(default_factory=DepthSensorModel)

    def __post_init__(self) -> None:
        if self.scene not in SCENES:
            raise ConfigError(f"SimConfig.scene: expected one of {SCENES}, found {self.scene!r}")
        if not isinstance(self.realistic, RealisticSceneConfig):
            raise ConfigError(f"SimConfig.realistic: expected a RealisticSceneConfig, found {self.realistic!r}")
        if not isinstance(self.sensor, DepthSensorModel):
            raise ConfigError(f"SimConfig.sensor: expected a DepthSensorModel, found {self.sensor!r}")
        if not isinstance(self.num_objects, int) or isinstance(self.num_objects, bool) or self.num_objects < 0:
            raise ConfigError(f"SimConfig.num_objects: expected an int >= 0, found {self.num_objects!r}")
        if self.num_objects > 12:
            raise ConfigError(f"SimConfig.num_objects: at most 12 objects fit the workspace, found {self.num_objects}")
        if self.object_split not in SPLITS:
            raise ConfigError(f"SimConfig.object_split: expected one of {SPLITS}, found {self.object_split!r}")
        if self.objects is not None and len(self.objects) != self.num_objects:
            raise ConfigError(
                f"SimConfig.objects: expected {self.num_objects} names (num_objects), found {len(self.objects)}"
            )
        if not 0 < self.time_step <= 0.05:
            raise ConfigError(f"SimConfig.time_step: expected in (0, 0.05] s, found {self.time_step}")
        if self.settle_steps < 0 or self.max_settle_steps < self.settle_steps:
            raise ConfigError("SimConfig.settle_steps/max_settle_steps: expected 0 <= settle_steps <= max_settle_steps")
        x0, x1, y0, y1 = self.workspace
        if not (x0 < x1 and y0 < y1):
            raise ConfigError(f"SimConfig.workspace: expected x_min < x_max and y_min < y_max, found {self.workspace}")
        if self.min_separation < 0:
            raise ConfigError(f"SimConfig.min_separation: expected >= 0, found {self.min_separation}")
