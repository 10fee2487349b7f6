"""A pinhole RGB-D camera rendered by PyBullet, with OpenCV intrinsics and metric depth.

Frames: the camera frame is OpenCV's (x right, y down, z forward along the optical axis); ``T_world_cam``
maps camera coordinates to world coordinates. Pixel (u, v) = (column, row) is the sample at integer
coordinates. PyBullet's TinyRenderer samples the image at integer window coordinates of the OpenGL viewport
(not at pixel centres) and flips rows, so the principal point of a W×H image is (W/2, H/2 − 1); this was
measured against ray casts through the pixels (``tests/sim/test_world.py``), a half-pixel error in either
axis doubles the depth error on sloped surfaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rtg.errors import SimulationError
from rtg.sim.config import CameraConfig

__all__ = ["Camera", "Frame", "camera_pose", "intrinsics"]


def intrinsics(cfg: CameraConfig) -> np.ndarray:
    """(3, 3) float64 intrinsics K of the configured camera (fx = fy; principal point (W/2, H/2 − 1), see above)."""
    return np.array(
        [[cfg.fy, 0.0, cfg.width / 2.0], [0.0, cfg.fy, cfg.height / 2.0 - 1.0], [0.0, 0.0, 1.0]],
        dtype=np.float64,
    )


def camera_pose(cfg: CameraConfig) -> np.ndarray:
    """(4, 4) float64 ``T_world_cam`` (camera-to-world) of the configured camera.

    The camera sits ``distance`` from ``target``, its optical axis tilted ``tilt_deg`` from straight down,
    displaced towards azimuth ``azimuth_deg``; the image's up direction points away from that side
    (so with the default azimuth the robot appears at the top of the image).
    """
    t = np.asarray(cfg.target, dtype=np.float64)
    tilt, az = math.radians(cfg.tilt_deg), math.radians(cfg.azimuth_deg)
    side = np.array([math.cos(az), math.sin(az), 0.0])
    eye = t + cfg.distance * (math.sin(tilt) * side + math.cos(tilt) * np.array([0.0, 0.0, 1.0]))
    z = t - eye
    z /= np.linalg.norm(z)
    up = -side - np.dot(-side, z) * z
    up /= np.linalg.norm(up)
    y = -up
    x = np.cross(y, z)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered frame.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 metres along the optical axis (``far`` where nothing was hit).
        body: (H, W) int32 PyBullet body id seen at each pixel, −1 for background.
    """

    rgb: np.ndarray
    depth: np.ndarray
    body: np.ndarray


class Camera:
    """Renders RGB, metric depth and body segmentation through a given PyBullet client.

    Args:
        config: the camera's geometry and noise model.
    """

    def __init__(self, config: CameraConfig) -> None:
        self.config = config
        self.K = intrinsics(config)
        self.T_world_cam = camera_pose(config)
        # OpenGL camera axes are (x, −y, −z) of the OpenCV camera; the view matrix maps world → GL camera.
        T_gl = self.T_world_cam.copy()
        T_gl[:3, 1] *= -1.0
        T_gl[:3, 2] *= -1.0
        view = np.linalg.inv(T_gl)
        self._view = view.T.reshape(-1).tolist()  # PyBullet wants column-major
        fov_deg = math.degrees(2.0 * math.atan(config.height / (2.0 * config.fy)))
        self._fov_deg = fov_deg
        aspect = config.width / config.height
        n, f = config.near, config.far
        t = math.tan(math.radians(fov_deg) / 2.0)
        proj = np.array(
            [
                [1.0 / (aspect * t), 0, 0, 0],
                [0, 1.0 / t, 0, 0],
                [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)],
                [0, 0, -1, 0],
            ]
        )
        self._proj = proj.T.reshape(-1).tolist()

    @property
    def position(self) -> np.ndarray:
        """(3,) camera centre in the world frame, metres."""
        return self.T_world_cam[:3, 3].copy()

    def render(self, client, *, light_direction: tuple[float, float, float] = (0.3, -0.4, 1.0),
               shadow: bool = False, light: dict | None = None) -> Frame:
        """Render the scene of ``client`` (a PyBullet BulletClient) from this camera.

        Args:
            client: the world's BulletClient.
            light_direction: (3,) direction towards the light, world frame.
            shadow: cast shadows (TinyRenderer's shadow map).
            light: optional extra lighting keywords of ``getCameraImage`` (``lightAmbientCoeff``,
                ``lightDiffuseCoeff``, ``lightSpecularCoeff``, ``lightColor``, ``lightDistance``).

        Returns:
            A :class:`Frame` with noiseless depth; see :meth:`add_noise`.
        """
        import pybullet as pb

        cfg = self.config
        try:
            w, h, rgba, zbuf, seg = client.getCameraImage(
                cfg.width,
                cfg.height,
                viewMatrix=self._view,
                projectionMatrix=self._proj,
                renderer=pb.ER_TINY_RENDERER,
                lightDirection=list(light_direction),
                shadow=int(bool(shadow)),
                flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                **(light or {}),
            )
        except pb.error as exc:  # pragma: no cover - PyBullet-level failure
            raise SimulationError(f"PyBullet getCameraImage failed: {exc}") from exc
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(h, w)
        seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
        n, f = cfg.near, cfg.far
        depth = (f * n / (f - (f - n) * zbuf)).astype(np.float32)
        body = np.where(seg < 0, -1, seg & ((1 << 24) - 1)).astype(np.int32)
        return Frame(rgb=np.ascontiguousarray(rgba[..., :3]), depth=depth, body=body)

    def add_noise(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Depth with the configured Gaussian noise (σ = std + scale·z²), float32; unchanged when both are 0."""
        cfg = self.config
        if cfg.depth_noise_std == 0.0 and cfg.depth_noise_scale == 0.0:
            return depth
        sigma = cfg.depth_noise_std + cfg.depth_noise_scale * depth.astype(np.float64) ** 2
        return (depth + sigma * rng.standard_normal(depth.shape)).astype(np.float32)

    def pixel_rays(self, uv: np.ndarray, length: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World-frame ray segments through pixels, for ray casts.

        Args:
            uv: (N, 2) float pixel coordinates (column, row).
            length: metres along the optical axis to the segment's end (default ``far``).

        Returns:
            ``(start (N, 3), end (N, 3))`` world points: the camera centre and the point at depth ``length``.
        """
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        z = self.config.far if length is None else float(length)
        Kinv = np.linalg.inv(self.K)
        rays = (Kinv @ np.c_[uv, np.ones(len(uv))].T).T * z  # camera frame, z component == z
        R, t = self.T_world_cam[:3, :3], self.T_world_cam[:3, 3]
        end = rays @ R.T + t
        start = np.broadcast_to(t, end.shape).copy()
        return start, end
