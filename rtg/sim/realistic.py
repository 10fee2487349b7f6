"""The realistic scene's parts: a drawn table, floor, furniture, camera and the look of a real colour camera.

:class:`rtg.sim.World` builds a ``scene="realistic"`` reset from these functions; each takes the scene's
``numpy`` Generator and, where it creates bodies, the world's own ``BulletClient``, so that a scene is a pure
function of its seed. Surfaces that PyBullet's TinyRenderer would draw flat (floor, tables, furniture) are
rendered white and textured afterwards (:func:`texture_and_expose`): the texture is a function of each pixel's
world point, so it sticks to the surface in perspective as a real carpet or wood grain does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rtg.sim.config import CameraConfig, RealisticSceneConfig

__all__ = [
    "TableLayout",
    "Surface",
    "draw_table",
    "build_table",
    "build_floor",
    "static_boxes",
    "draw_camera",
    "build_furniture",
    "build_walls",
    "texture_and_expose",
    "objects_in_image",
]

#: Table tops: (colour in [0, 1], pattern): wood, light wood, white laminate, grey, dark wood, black.
TABLE_LOOKS = (((0.55, 0.38, 0.24), "wood"), ((0.78, 0.62, 0.43), "wood"), ((0.86, 0.85, 0.80), "plain"),
               ((0.52, 0.52, 0.54), "plain"), ((0.30, 0.22, 0.17), "wood"), ((0.16, 0.16, 0.17), "plain"))
#: Floors: blue-grey carpet, beige carpet, concrete, tiles, wooden floor, dark carpet.
FLOOR_LOOKS = (((0.22, 0.27, 0.33), "carpet"), ((0.55, 0.50, 0.42), "carpet"), ((0.52, 0.52, 0.50), "plain"),
               ((0.70, 0.69, 0.66), "tiles"), ((0.58, 0.42, 0.28), "wood"), ((0.20, 0.20, 0.22), "carpet"))
#: Furniture colours (white, grey, beige, black, wood, dark blue fabric).
FURNITURE_COLORS = ((0.85, 0.85, 0.83), (0.45, 0.46, 0.48), (0.70, 0.64, 0.52), (0.12, 0.12, 0.13),
                    (0.55, 0.40, 0.26), (0.18, 0.22, 0.35))
WALL_COLORS = ((0.88, 0.87, 0.84), (0.80, 0.80, 0.78), (0.75, 0.72, 0.66))


@dataclass(frozen=True)
class TableLayout:
    """The supporting table of a realistic scene.

    Attributes:
        center_xy: (x, y) world centre of the top, metres.
        extent: (x, y) half extents of the top, metres.
        height: world z of the top surface, metres.
        thickness: of the top slab, metres (legs below it), or the full height for a solid block.
        legs: whether the table stands on four legs (else it is a solid block down to the floor).
    """

    center_xy: tuple[float, float]
    extent: tuple[float, float]
    height: float
    thickness: float
    legs: bool


@dataclass(frozen=True)
class Surface:
    """How :func:`texture_and_expose` paints one white-rendered body.

    Attributes:
        rgb: (3,) base colour in [0, 1].
        kind: ``"wood"``, ``"carpet"``, ``"plain"`` or ``"tiles"``.
        scale: pattern size, metres (grain period, tile size, speckle cell).
        angle: pattern direction about world z, radians.
    """

    rgb: tuple[float, float, float]
    kind: str
    scale: float
    angle: float


def draw_table(rng: np.random.Generator, rc: RealisticSceneConfig) -> TableLayout:
    """Draw the table's size, height, position (near edge ``table_near_x`` in front of the robot) and legs."""
    hx = float(rng.uniform(*rc.table_half_x))
    hy = float(rng.uniform(*rc.table_half_y))
    h = float(rng.uniform(*rc.table_height))
    near = float(rng.uniform(*rc.table_near_x))
    cy = float(rng.uniform(-0.05, 0.05))
    legs = bool(rng.random() < 0.7)
    thickness = float(rng.uniform(0.025, 0.05)) if legs else h
    return TableLayout(center_xy=(near + hx, cy), extent=(hx, hy), height=h, thickness=thickness, legs=legs)


def static_boxes(client, boxes: Sequence[tuple[Sequence[float], Sequence[float]]], position: Sequence[float],
                 yaw: float = 0.0) -> int:
    """One static body of boxes ``(half extents (3,), centre offset (3,))`` at ``position`` turned by ``yaw``."""
    halves = [list(map(float, h)) for h, _ in boxes]
    offsets = [list(map(float, o)) for _, o in boxes]
    n = len(boxes)
    col = client.createCollisionShapeArray([client.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=offsets)
    vis = client.createVisualShapeArray([client.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=offsets)
    orn = client.getQuaternionFromEuler([0.0, 0.0, float(yaw)])
    body = client.createMultiBody(0.0, col, vis, list(map(float, position)), orn)
    client.changeVisualShape(body, -1, rgbaColor=[1.0, 1.0, 1.0, 1.0])
    return body


def _table_boxes(hx: float, hy: float, h: float, thickness: float, legs: bool) -> list:
    """Boxes of a table whose top surface is at z = h, relative to (0, 0, 0) on the floor."""
    if not legs:
        return [((hx, hy, h / 2), (0.0, 0.0, h / 2))]
    boxes = [((hx, hy, thickness / 2), (0.0, 0.0, h - thickness / 2))]
    leg = 0.025
    lh = (h - thickness) / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            boxes.append(((leg, leg, lh), (sx * (hx - 0.05), sy * (hy - 0.05), lh)))
    return boxes


def build_table(client, t: TableLayout, rng: np.random.Generator) -> tuple[int, Surface]:
    """Create the table (top slab and legs, or a solid block) as one static body; returns its id and look."""
    body = static_boxes(client, _table_boxes(t.extent[0], t.extent[1], t.height, t.thickness, t.legs),
                        (t.center_xy[0], t.center_xy[1], 0.0))
    rgb, kind = TABLE_LOOKS[int(rng.integers(len(TABLE_LOOKS)))]
    return body, Surface(rgb, kind, float(rng.uniform(0.008, 0.03)), float(rng.uniform(0.0, math.pi)))


def build_floor(client, rng: np.random.Generator) -> tuple[int, Surface]:
    """A 40 m × 40 m floor slab whose top is at z = 0 (in place of ``plane.urdf``'s checker); id and look."""
    body = static_boxes(client, [((20.0, 20.0, 0.05), (0.0, 0.0, -0.05))], (0.0, 0.0, 0.0))
    rgb, kind = FLOOR_LOOKS[int(rng.integers(len(FLOOR_LOOKS)))]
    return body, Surface(rgb, kind, float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.0, math.pi)))


def _furniture_boxes(kind: str, rng: np.random.Generator) -> tuple[list, tuple[float, float]]:
    """Boxes of one piece of furniture (relative to its floor centre) and its footprint half extents."""
    if kind == "cabinet":
        hx, hy, hz = rng.uniform(0.2, 0.45), rng.uniform(0.2, 0.6), rng.uniform(0.35, 0.9)
        return [((hx, hy, hz), (0.0, 0.0, hz))], (hx, hy)
    if kind == "chair":
        s, seat = rng.uniform(0.2, 0.25), rng.uniform(0.42, 0.5)
        back = rng.uniform(0.35, 0.5)
        boxes = [((s, s, 0.025), (0.0, 0.0, seat)), ((0.02, s, back / 2), (-s + 0.02, 0.0, seat + back / 2))]
        for sx in (-1, 1):
            for sy in (-1, 1):
                boxes.append(((0.018, 0.018, seat / 2), (sx * (s - 0.03), sy * (s - 0.03), seat / 2)))
        return boxes, (s, s)
    hx, hy, h = rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.8), rng.uniform(0.55, 0.8)  # another table
    return _table_boxes(hx, hy, h, 0.03, True), (hx, hy)


def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def build_furniture(client, rng: np.random.Generator, n: int, table: TableLayout, eye: np.ndarray,
                    target: np.ndarray) -> tuple[list[int], list[Surface]]:
    """Place ``n`` cabinets, chairs and tables on the floor off the supporting table, out of the line of sight.

    Pieces keep 5–150 cm from the table's edge, clear of the robot (x < 0.3 m, |y| < 0.5 m) and of the
    ground track of the camera's line of sight to its target; most stand in the direction the camera looks.

    Returns:
        ``(body ids, their surfaces)``.
    """
    ids, surfaces = [], []
    cx, cy = table.center_xy
    look = math.atan2(target[1] - eye[1], target[0] - eye[0])
    placed: list[tuple[float, float, float]] = []
    for _ in range(n):
        kind = ("cabinet", "chair", "table")[int(rng.integers(3))]
        boxes, (fx, fy) = _furniture_boxes(kind, rng)
        r = math.hypot(fx, fy)
        for _try in range(60):
            ang = look + rng.uniform(-1.0, 1.0) if rng.random() < 0.7 else rng.uniform(-math.pi, math.pi)
            gap = rng.uniform(0.05, 1.5)
            # distance from the table centre to its edge along ang, then the gap and the piece's own radius
            edge = min(table.extent[0] / max(abs(math.cos(ang)), 1e-6), table.extent[1] / max(abs(math.sin(ang)), 1e-6))
            d = edge + gap + r
            x, y = cx + d * math.cos(ang), cy + d * math.sin(ang)
            p = np.array([x, y])
            if x - r < 0.3 and abs(y) - r < 0.5:
                continue  # the robot
            if _seg_dist(p, eye[:2], target[:2]) < r + 0.15 or np.linalg.norm(p - eye[:2]) < r + 0.3:
                continue  # between the camera and the table
            if any(math.hypot(x - px, y - py) < r + pr + 0.05 for px, py, pr in placed):
                continue
            break
        else:
            continue
        placed.append((x, y, r))
        yaw = float(rng.uniform(-math.pi, math.pi)) if kind == "chair" else float(rng.normal(0.0, 0.3))
        ids.append(static_boxes(client, boxes, (x, y, 0.0), yaw))
        c = FURNITURE_COLORS[int(rng.integers(len(FURNITURE_COLORS)))]
        kind = "wood" if c == FURNITURE_COLORS[4] else "plain"
        surfaces.append(Surface(c, kind, 0.02, float(rng.uniform(0, math.pi))))
    return ids, surfaces


def build_walls(client, rng: np.random.Generator, table: TableLayout, eye: np.ndarray) -> tuple[list[int], Surface]:
    """Four room walls around the table, at least 0.8 m beyond the table's edges and the camera."""
    cx, cy = table.center_xy
    half = max(table.extent) + rng.uniform(1.2, 2.5)
    half = max(half, abs(eye[0] - cx) + 0.5, abs(eye[1] - cy) + 0.5)
    ids = []
    for axis in (0, 1):
        for s in (-1, 1):
            h = [half + 0.05, half + 0.05, 1.3]
            h[axis] = 0.05
            pos = [cx, cy, 1.3]
            pos[axis] += s * (half + 0.05)
            ids.append(static_boxes(client, [(h, (0.0, 0.0, 0.0))], pos))
    c = WALL_COLORS[int(rng.integers(len(WALL_COLORS)))]
    return ids, Surface(c, "plain", 0.5, 0.0)


def objects_in_image(cam: CameraConfig, T_world_cam: np.ndarray, K: np.ndarray,
                     boxes: Sequence[tuple[np.ndarray, np.ndarray]], margin: float) -> bool:
    """Whether every corner of every AABB ``(lo (3,), hi (3,))`` projects in front of the camera and at least
    ``margin`` pixels inside the image."""
    T_cam_world = np.linalg.inv(T_world_cam)
    for lo, hi in boxes:
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        pc = (T_cam_world @ corners.T)[:3]
        if np.any(pc[2] <= 0.1):
            return False
        uv = (K @ pc)[:2] / pc[2]
        if np.any(uv[0] < margin) or np.any(uv[0] > cam.width - 1 - margin):
            return False
        if np.any(uv[1] < margin) or np.any(uv[1] > cam.height - 1 - margin):
            return False
    return True


def draw_camera(rng: np.random.Generator, rc: RealisticSceneConfig, base: CameraConfig,
                target_xy: np.ndarray, table_height: float, tilt: float | None = None) -> CameraConfig:
    """One camera draw: distance, tilt (unless given, degrees), azimuth and focal length from their ranges, aimed
    at ``target_xy`` (jittered by 3 cm) on the table top; image size, clipping planes and noise from ``base``."""
    tilt = float(rng.uniform(*rc.tilt_deg)) if tilt is None else float(tilt)
    az = float(rng.uniform(*rc.azimuth_deg))
    d = float(rng.uniform(*rc.distance))
    fy = float(rng.uniform(*rc.fy)) * base.width / 640.0
    t = np.asarray(target_xy, float) + rng.normal(0.0, 0.03, 2)
    return replace(base, distance=d, tilt_deg=min(tilt, 79.0), azimuth_deg=az, fy=fy,
                   target=(float(t[0]), float(t[1]), float(table_height)))


def _value_noise(grid: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear lattice noise in [0, 1] at lattice coordinates (x, y) of a periodic (n, n) grid."""
    n = grid.shape[0]
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    i0, j0 = x0.astype(np.int64) % n, y0.astype(np.int64) % n
    i1, j1 = (i0 + 1) % n, (j0 + 1) % n
    top = grid[i0, j0] * (1 - fx) + grid[i1, j0] * fx
    bot = grid[i0, j1] * (1 - fx) + grid[i1, j1] * fx
    return top * (1 - fy) + bot * fy


def _pattern(s: Surface, xy: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """(N,) brightness factor of a surface's pattern at world points ``xy`` (N, 2)."""
    ca, sa = math.cos(s.angle), math.sin(s.angle)
    u = xy[:, 0] * ca + xy[:, 1] * sa
    v = -xy[:, 0] * sa + xy[:, 1] * ca
    low = _value_noise(grid, u / 0.35, v / 0.35)
    if s.kind == "wood":  # grain along u: rings warped by low-frequency noise, fine streaks, planks' tone
        warp = _value_noise(grid, u / 0.45 + 17.0, v / 0.12 + 5.0) + 0.4 * _value_noise(grid, u / 0.12, v / 0.03)
        grain = (0.5 + 0.5 * np.sin(2 * math.pi * (v / s.scale + 4.0 * warp))) ** 3
        streak = _value_noise(grid, u / 0.08 + 91.0, v / 0.0012)
        plank = _value_noise(grid, np.floor(v / 0.15) * 7.3 + 0.5, 3.5)
        return 0.80 + 0.14 * grain + 0.14 * (streak - 0.5) + 0.16 * (plank - 0.5) + 0.08 * (low - 0.5)
    if s.kind == "carpet":
        speck = _value_noise(grid, u / 0.003 + 33.0, v / 0.003)
        return 0.70 + 0.55 * speck + 0.15 * (low - 0.5)
    if s.kind == "tiles":
        fu, fv = np.mod(u / s.scale, 1.0), np.mod(v / s.scale, 1.0)
        grout = (np.minimum(fu, 1 - fu) < 0.012) | (np.minimum(fv, 1 - fv) < 0.012)
        return np.where(grout, 0.6, 0.95 + 0.1 * (low - 0.5))
    return 0.96 + 0.08 * (low - 0.5) + 0.03 * (_value_noise(grid, u / 0.01, v / 0.01) - 0.5)


def texture_and_expose(rgb: np.ndarray, body: np.ndarray, depth: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray,
                       surfaces: dict[int, Surface], grid: np.ndarray, look: dict,
                       rng: np.random.Generator) -> np.ndarray:
    """Paint the white-rendered bodies with their surface patterns, then apply a colour camera's look.

    Args:
        rgb: (H, W, 3) uint8 rendered image (the bodies of ``surfaces`` rendered white: their shading only).
        body: (H, W) int32 PyBullet body id per pixel (−1: nothing).
        depth: (H, W) exact depth, metres (for each pixel's world point).
        K, T_world_cam: the camera.
        surfaces: body id → :class:`Surface`.
        grid: (n, n) float lattice values in [0, 1] of this scene (the texture's randomness).
        look: ``gain`` (3,) white balance × exposure, ``vignette`` (corner darkening), ``blur`` (px, Gaussian
            σ), ``noise`` (grey levels, Gaussian σ) of the colour camera.
        rng: per-frame randomness (the pixel noise).

    Returns:
        (H, W, 3) uint8.
    """
    import cv2

    H, W = body.shape
    img = rgb.astype(np.float32) / 255.0
    v, u = np.mgrid[0:H, 0:W]
    for bid, s in surfaces.items():
        m = body == bid
        if not m.any():
            continue
        z = depth[m].astype(np.float64)
        pc = np.stack([(u[m] - K[0, 2]) / K[0, 0] * z, (v[m] - K[1, 2]) / K[1, 1] * z, z])
        pw = (T_world_cam[:3, :3] @ pc).T + T_world_cam[:3, 3]
        f = _pattern(s, pw[:, :2] + 0.37 * pw[:, 2:3], grid)
        img[m] = img[m] * (np.asarray(s.rgb, np.float32)[None, :] * f[:, None].astype(np.float32))
    r2 = ((u - W / 2) / (W / 2)) ** 2 + ((v - H / 2) / (H / 2)) ** 2
    img *= (1.0 - look["vignette"] * r2 / 2.0)[..., None].astype(np.float32)
    img *= np.asarray(look["gain"], np.float32)[None, None, :]
    if look["blur"] > 0:
        img = cv2.GaussianBlur(img, (0, 0), float(look["blur"]))
    img = img * 255.0 + rng.normal(0.0, look["noise"], img.shape).astype(np.float32)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)
