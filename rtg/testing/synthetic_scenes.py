"""Analytic RGB-D scenes with exact masks: a test double for discovery (no simulator needed).

A pinhole camera looks at a table plane (world z = 0) holding boxes (rotated about z) and upright
cylinders. Every pixel's ray is intersected with each shape in closed form; the nearest hit gives depth,
the ground-truth label and a Lambert-shaded colour. The same scene description always renders the same
images (the optional sensor noise is drawn from the generator passed in). :data:`SEPARATE` is the three-object
scene the discovery tests share; :func:`gt_masks` and :func:`best_iou` score detections against a frame.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rtg.colors import PALETTE
from rtg.errors import ConfigError

if TYPE_CHECKING:
    from rtg.detect.types import Detection

__all__ = [
    "Box",
    "Cylinder",
    "SyntheticScene",
    "SyntheticFrame",
    "render_scene",
    "look_at",
    "SEPARATE",
    "gt_masks",
    "best_iou",
]


@dataclass(frozen=True)
class Box:
    """A box standing on the table.

    Attributes:
        center_xy: (x, y) world metres of its footprint centre.
        size: (sx, sy, sz) full extents, metres; it spans z ∈ [0, sz].
        yaw: rotation about world z, radians.
        rgb: colour in [0, 1].
    """

    center_xy: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    rgb: tuple[float, float, float] = (0.9, 0.1, 0.1)


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder on the table: axis along world z, spanning z ∈ [0, height]."""

    center_xy: tuple[float, float]
    radius: float
    height: float
    rgb: tuple[float, float, float] = (0.1, 0.25, 0.92)


@dataclass(frozen=True)
class SyntheticScene:
    """Camera and shapes.

    Attributes:
        shapes: boxes and cylinders; label ``i`` in the ground truth is ``shapes[i]``.
        width, height: image size, pixels.
        f: focal length (fx = fy), pixels.
        eye: (3,) camera centre, world metres (table plane z = 0).
        target: (3,) point the optical axis passes through.
        table_rgb: table colour in [0, 1].
        light: (3,) direction towards the light, world frame.
    """

    shapes: tuple[Box | Cylinder, ...] = ()
    width: int = 320
    height: int = 240
    f: float = 262.5
    eye: tuple[float, float, float] = (0.22, 0.0, 0.67)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    table_rgb: tuple[float, float, float] = (0.75, 0.75, 0.75)
    light: tuple[float, float, float] = (0.3, -0.4, 1.0)

    def __post_init__(self) -> None:
        if self.width < 8 or self.height < 8 or self.f <= 0:
            raise ConfigError(
                f"SyntheticScene: expected width, height >= 8 and f > 0, found {self.width}, {self.height}, {self.f}"
            )


@dataclass(frozen=True, eq=False)
class SyntheticFrame:
    """A rendered scene.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 metres along the optical axis (inf where the ray misses everything).
        seg: (H, W) int32, index of the shape seen, −1 for the table / nothing.
        K: (3, 3) float64 intrinsics.
        T_world_cam: (4, 4) camera-to-world (OpenCV camera axes).
    """

    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray


def look_at(eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """(3, 3) rotation camera-to-world for an OpenCV camera at ``eye`` looking at ``target`` (y down)."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    y = -np.asarray(up, float) + (np.asarray(up, float) @ z) * z
    if np.linalg.norm(y) < 1e-9:  # looking straight down: image "down" is world −x
        y = np.array([-1.0, 0.0, 0.0]) - (np.array([-1.0, 0.0, 0.0]) @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=1)


def _hit_box(o: np.ndarray, d: np.ndarray, b: Box) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(b.yaw), np.sin(b.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # box-to-world
    centre = np.array([b.center_xy[0], b.center_xy[1], b.size[2] / 2])
    ol = (o - centre) @ R
    dl = d @ R
    half = np.asarray(b.size) / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dl
        t1 = (-half - ol) * inv
        t2 = (half - ol) * inv
    tmin = np.minimum(t1, t2)
    tmax = np.maximum(t1, t2)
    tn = np.nanmax(tmin, axis=-1)
    tf = np.nanmin(tmax, axis=-1)
    hit = (tn <= tf) & (tn > 0)
    axis = np.argmax(tmin, axis=-1)
    nl = np.zeros(d.shape)
    sign = -np.sign(np.take_along_axis(dl, axis[:, None], axis=1))[:, 0]
    nl[np.arange(len(d)), axis] = sign
    return np.where(hit, tn, np.inf), nl @ R.T


def _hit_cylinder(o: np.ndarray, d: np.ndarray, cy: Cylinder) -> tuple[np.ndarray, np.ndarray]:
    p = o[:2] - np.asarray(cy.center_xy)
    dx, dy = d[:, 0], d[:, 1]
    a = dx * dx + dy * dy
    b = 2 * (p[0] * dx + p[1] * dy)
    c = p @ p - cy.radius**2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        ts = (-b - np.sqrt(disc)) / (2 * a)
    zs = o[2] + ts * d[:, 2]
    side = (disc >= 0) & (ts > 0) & (zs >= 0) & (zs <= cy.height)
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (cy.height - o[2]) / d[:, 2]
    q = o[None, :2] + tt[:, None] * d[:, :2] - np.asarray(cy.center_xy)
    top = (tt > 0) & (np.sum(q * q, axis=1) <= cy.radius**2)
    t = np.where(side, ts, np.inf)
    t = np.where(top & (tt < t), tt, t)
    is_top = top & (tt <= t)
    n = np.zeros(d.shape)
    hp = o[None, :] + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    radial = hp[:, :2] - np.asarray(cy.center_xy)
    n[:, :2] = radial / np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-12)
    n[is_top] = (0.0, 0.0, 1.0)
    return t, n


def render_scene(
    scene: SyntheticScene, *, noise_std: float = 0.0, rng: np.random.Generator | None = None
) -> SyntheticFrame:
    """Ray-cast ``scene``.

    Args:
        scene: camera and shapes.
        noise_std: standard deviation of Gaussian depth noise, metres (needs ``rng`` when > 0).
        rng: generator for the noise.

    Returns:
        The rendered frame; ``seg`` is exact (no noise).
    """
    H, W, f = scene.height, scene.width, scene.f
    K = np.array([[f, 0.0, (W - 1) / 2], [0.0, f, (H - 1) / 2], [0.0, 0.0, 1.0]])
    R = look_at(np.asarray(scene.eye), np.asarray(scene.target))
    o = np.asarray(scene.eye, dtype=np.float64)
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    rays_cam = np.stack([(u - K[0, 2]) / f, (v - K[1, 2]) / f, np.ones_like(u, dtype=float)], axis=-1).reshape(-1, 3)
    d = rays_cam @ R.T  # world directions with unit camera-z component: t is the depth
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = -o[2] / d[:, 2]
    t_best = np.where(t_table > 0, t_table, np.inf)
    label = np.full(len(d), -1, dtype=np.int32)
    normal = np.tile([0.0, 0.0, 1.0], (len(d), 1))
    albedo = np.tile(np.asarray(scene.table_rgb, dtype=float), (len(d), 1))
    for i, sh in enumerate(scene.shapes):
        if isinstance(sh, Box):
            t, n = _hit_box(o, d, sh)
        elif isinstance(sh, Cylinder):
            t, n = _hit_cylinder(o, d, sh)
        else:
            raise ConfigError(f"SyntheticScene.shapes[{i}]: expected Box or Cylinder, found {type(sh).__name__}")
        closer = t < t_best
        t_best = np.where(closer, t, t_best)
        label[closer] = i
        normal[closer] = n[closer]
        albedo[closer] = sh.rgb
    light = np.asarray(scene.light, float)
    light /= np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.clip(normal @ light, 0.0, 1.0)
    rgb = np.clip(albedo * shade[:, None], 0, 1)
    rgb = np.round(rgb * 255).astype(np.uint8).reshape(H, W, 3)
    depth = t_best.reshape(H, W).astype(np.float32)
    if noise_std > 0:
        if rng is None:
            raise ConfigError("render_scene: noise_std > 0 needs an rng")
        depth = (depth + noise_std * rng.standard_normal(depth.shape)).astype(np.float32)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = o
    return SyntheticFrame(rgb=rgb, depth=depth, seg=label.reshape(H, W), K=K, T_world_cam=T)


SEPARATE: tuple[Box | Cylinder, ...] = (
    Box((0.0, -0.07), (0.05, 0.04, 0.06), 0.3, PALETTE["red"]),
    Cylinder((0.03, 0.06), 0.03, 0.08, PALETTE["blue"]),
    Box((-0.09, 0.02), (0.035, 0.06, 0.025), -0.5, PALETTE["green"]),
)
"""Three separated objects (box, cylinder, flat box) of three colours: ``SyntheticScene(shapes=SEPARATE)``."""


def gt_masks(frame: SyntheticFrame, n: int) -> list[np.ndarray]:
    """The (H, W) bool ground-truth masks of the first ``n`` shapes of ``frame``."""
    return [frame.seg == i for i in range(n)]


def best_iou(mask: np.ndarray, dets: Iterable[Detection]) -> float:
    """Highest intersection over union of the (H, W) bool ``mask`` with any detection's mask (0 for none)."""
    best = 0.0
    for d in dets:
        u = np.logical_or(mask, d.mask).sum()
        best = max(best, float(np.logical_and(mask, d.mask).sum() / u) if u else 0.0)
    return best
