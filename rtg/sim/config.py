"""Configuration of the simulated world."""

from __future__ import annotations

from dataclasses import dataclass

from rtg.errors import ConfigError

__all__ = ["SimConfig", "CameraConfig", "SPLITS"]

SPLITS = ("train", "test", "primitives")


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

    def __post_init__(self) -> None:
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
