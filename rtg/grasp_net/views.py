"""The dataset's cameras and renders: a random Dex-Net 2.0-like camera per image, and a render of only the window
around the object (:func:`render_window`), whose pixels equal the full render's."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rtg.errors import SimulationError

if TYPE_CHECKING:
    from rtg.grasp_net.generate import GenerateConfig

__all__ = ["dataset_camera", "object_window", "render_window", "add_depth_noise", "WINDOW_MARGIN_PX"]


def dataset_camera(config: GenerateConfig, rng: np.random.Generator, aabb_min: np.ndarray, aabb_max: np.ndarray,
                   table_height: float):
    """A random Dex-Net-like camera looking at an object.

    Args:
        config: distance, tilt and offset ranges.
        rng: random source.
        aabb_min, aabb_max: (3,) the object's world AABB, metres.
        table_height: world z of the table top, metres.

    Returns:
        :class:`rtg.sim.camera.Camera`.
    """
    from rtg.sim.camera import Camera
    from rtg.sim.config import CameraConfig

    dist = float(rng.uniform(*config.camera_distance))
    tilt = float(rng.uniform(*config.camera_tilt_deg))
    az = float(rng.uniform(-180.0, 180.0))
    off = rng.uniform(-config.target_offset, config.target_offset, size=2)
    c = 0.5 * (np.asarray(aabb_min, dtype=float) + np.asarray(aabb_max, dtype=float))
    target = (float(c[0] + off[0]), float(c[1] + off[1]), float(table_height))
    return Camera(
        CameraConfig(
            width=config.image_width, height=config.image_height, fy=config.fy, distance=dist, tilt_deg=tilt,
            azimuth_deg=az, target=target,
        )
    )


#: Pixels around the object's projected AABB that a window render keeps: every sample of a 96×96 crop rotated
#: by any angle around a pixel of the object (⌈47.5·√2⌉ + 2 = 70) plus a margin.
WINDOW_MARGIN_PX = 72


def object_window(camera, aabb_min: np.ndarray, aabb_max: np.ndarray, margin: int = WINDOW_MARGIN_PX
                  ) -> tuple[int, int, int, int]:
    """The image window ``(u0, v0, w, h)`` (pixels) holding an object's projected AABB plus ``margin``.

    Args:
        camera: :class:`rtg.sim.camera.Camera`.
        aabb_min, aabb_max: (3,) world AABB of the object, metres.
        margin: pixels added on every side (clipped to the image).

    Returns:
        Column and row of the window's top-left pixel, its width and height; the whole image when an AABB
        corner is behind the camera.
    """
    cfg = camera.config
    W, H = cfg.width, cfg.height
    lo, hi = np.asarray(aabb_min, dtype=float), np.asarray(aabb_max, dtype=float)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    T_cam_world = np.linalg.inv(camera.T_world_cam)
    pc = corners @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
    if np.any(pc[:, 2] <= cfg.near):
        return 0, 0, W, H
    uv = (pc @ camera.K.T)[:, :2] / pc[:, 2:3]
    u0 = int(np.clip(np.floor(uv[:, 0].min()) - margin, 0, W - 1))
    v0 = int(np.clip(np.floor(uv[:, 1].min()) - margin, 0, H - 1))
    u1 = int(np.clip(np.ceil(uv[:, 0].max()) + margin, u0, W - 1))
    v1 = int(np.clip(np.ceil(uv[:, 1].max()) + margin, v0, H - 1))
    return u0, v0, u1 - u0 + 1, v1 - v0 + 1


def render_window(camera, client, window: tuple[int, int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Render only a window of the camera's image (an off-axis frustum), pasted into a full-size image.

    TinyRenderer's cost is proportional to the pixels rendered; the window of an object is ~15× smaller than
    the 640×480 image. The window's projection matrix moves the principal point by the window offset, so its
    pixels equal the same pixels of the full render (to float rounding, ~1e-6 m; ``tests`` compare them).

    Args:
        camera: :class:`rtg.sim.camera.Camera` (its K and ``T_world_cam`` describe the FULL image).
        client: PyBullet client.
        window: ``(u0, v0, w, h)`` from :func:`object_window`.

    Returns:
        ``(depth (H, W) float32 metres along the optical axis, body (H, W) int32 body ids)`` of the full image
        size; outside the window depth is ``far`` and body −1 (nothing rendered there).
    """
    import pybullet as pb

    cfg = camera.config
    W, H, f = cfg.width, cfg.height, cfg.fy
    u0, v0, w, h = (int(x) for x in window)
    T_gl = camera.T_world_cam.copy()
    T_gl[:3, 1] *= -1.0
    T_gl[:3, 2] *= -1.0
    view = np.linalg.inv(T_gl).T.reshape(-1).tolist()
    n, fa = cfg.near, cfg.far
    P = np.zeros((4, 4))
    P[0, 0], P[1, 1] = 2.0 * f / w, 2.0 * f / h
    # Shift the principal point from the window's centre to where the full image's lies in window pixels.
    P[0, 2] = (w - W + 2.0 * u0) / w
    P[1, 2] = ((H - h) - 2.0 * v0) / h
    P[2, 2], P[2, 3], P[3, 2] = (fa + n) / (n - fa), 2.0 * fa * n / (n - fa), -1.0
    try:
        _, _, _, zbuf, seg = client.getCameraImage(
            w, h, viewMatrix=view, projectionMatrix=P.T.reshape(-1).tolist(), renderer=pb.ER_TINY_RENDERER,
            shadow=0, flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
        )
    except pb.error as exc:  # pragma: no cover - PyBullet-level failure
        raise SimulationError(f"PyBullet getCameraImage failed: {exc}") from exc
    zbuf = np.asarray(zbuf, dtype=np.float64).reshape(h, w)
    seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
    depth = np.full((H, W), fa, dtype=np.float32)
    body = np.full((H, W), -1, dtype=np.int32)
    depth[v0 : v0 + h, u0 : u0 + w] = (fa * n / (fa - (fa - n) * zbuf)).astype(np.float32)
    body[v0 : v0 + h, u0 : u0 + w] = np.where(seg < 0, -1, seg & ((1 << 24) - 1))
    return depth, body


def add_depth_noise(depth: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    """(H, W) float32 depth plus N(0, std²) noise (the input itself when ``std`` is 0)."""
    if std == 0.0:
        return depth
    return (depth + std * rng.standard_normal(depth.shape)).astype(np.float32)
