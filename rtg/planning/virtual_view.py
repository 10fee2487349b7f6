"""A virtual top-down view of the table, for cameras that look at it obliquely.

The GQ-CNN was trained on views within about 20° of the table's normal, at 0.65–0.75 m: its crops show the
object from above, with the gripper approaching along the optical axis. An oblique camera (a RealSense on a
tripod looking across a table at 45°) shows the objects from the side, and its crops look like nothing the
network has seen. Dex-Net's answer is to grasp from a camera above the table; when only the oblique camera
exists, the planner re-projects its point cloud into a *virtual* camera that looks straight down the table's
normal from the training distance, plans there, and maps the grasp back into the real camera's frame.

Virtual camera (all in the real camera's frame, OpenCV axes, metres):

* optical axis ``z_v = −n`` (n: the table's unit normal, towards the real camera);
* centre ``C_v = c₀ + distance · n``, with c₀ the point of the table below ``center`` (the target's centroid);
* ``x_v`` the real camera's x axis projected onto the table plane (the image keeps its left–right sense),
  ``y_v = z_v × x_v``;
* intrinsics ``fx = fy = focal``, principal point at the image centre.

Every valid pixel of the real depth image is back-projected, moved into the virtual frame and projected
with a z-buffer (the nearest point wins a pixel). Where the real camera saw the table at a grazing angle, one
of its pixels covers several virtual pixels: each point is splatted over its footprint (its metric size across
the ray, stretched by the ray's obliquity to the table, in virtual pixels; at most 7 × 7), and remaining
single-pixel gaps are closed by the mean of their valid neighbours. What the real camera could not see (behind
the objects) stays a hole, which the network's crop inpaints from the nearest valid pixel, as Dex-Net's planner
does.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from rtg.errors import InputError

__all__ = ["VirtualView", "top_down_view", "view_tilt_deg"]


@dataclass(frozen=True, eq=False)
class VirtualView:
    """A re-projected depth image and how it relates to the real camera.

    Attributes:
        depth: (h, w) float32 depth along the virtual optical axis, metres; NaN where nothing was seen.
        K: (3, 3) float64 virtual intrinsics, pixels.
        T_camera_view: (4, 4) float64 transform from the virtual camera's frame to the real camera's frame.
        pixels: (H, W, 2) int64 virtual pixel (column, row) of each real pixel, −1 where it has none (no valid
            depth, or outside the virtual image).
    """

    depth: np.ndarray
    K: np.ndarray
    T_camera_view: np.ndarray
    pixels: np.ndarray

    def mask(self, real_mask: np.ndarray, *, close_px: int = 2) -> np.ndarray:
        """A real-image mask carried into the virtual image.

        Args:
            real_mask: (H, W) bool, real image pixels.
            close_px: morphological closing radius, pixels, that fills the gaps between re-projected pixels.

        Returns:
            (h, w) bool, restricted to virtual pixels with a valid depth.
        """
        real_mask = np.asarray(real_mask, dtype=bool)
        if real_mask.shape != self.pixels.shape[:2]:
            raise InputError(f"mask: expected the real image's shape {self.pixels.shape[:2]}, found {real_mask.shape}")
        px = self.pixels[real_mask]
        px = px[px[:, 0] >= 0]
        out = np.zeros(self.depth.shape, bool)
        out[px[:, 1], px[:, 0]] = True
        if close_px > 0 and out.any():
            c = int(close_px)
            st = np.ones((2 * c + 1, 2 * c + 1), np.uint8)
            padded = np.pad(out, c + 1).astype(np.uint8)
            out = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, st)[c + 1 : -c - 1, c + 1 : -c - 1].astype(bool)
        return out & np.isfinite(self.depth)


def view_tilt_deg(normal: np.ndarray) -> float:
    """Angle between a camera's optical axis (+z) and the direction down the table's normal, degrees.

    Args:
        normal: (3,) table normal in the camera frame, pointing towards the camera.
    """
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    return float(np.degrees(np.arccos(np.clip(-n[2], -1.0, 1.0))))


def top_down_view(depth: np.ndarray, K: np.ndarray, normal: np.ndarray, offset: float, center: np.ndarray, *,
                  distance: float = 0.70, focal: float = 525.0, shape: tuple[int, int] = (480, 640),
                  fill_iterations: int = 2, max_splat_radius: int = 3) -> VirtualView:
    """Re-project a depth image into a virtual camera looking straight down at the table.

    Args:
        depth: (H, W) float depth along the real optical axis, metres; NaN / ≤ 0 are holes.
        K: (3, 3) real intrinsics, pixels.
        normal: (3,) unit table normal in the real camera frame, towards the camera.
        offset: d of the table plane ``n · p + d = 0``, metres (> 0: the camera's height above it).
        center: (3,) point in the real camera frame, metres, that the virtual camera centres on (its foot on
            the table is the principal point's ray).
        distance: height of the virtual camera above the table, metres.
        focal: virtual focal length fx = fy, pixels.
        shape: virtual image (height, width), pixels.
        fill_iterations: passes of single-pixel gap filling (mean of the valid 3 × 3 neighbours).
        max_splat_radius: largest half-side of the square a real pixel is splatted over, virtual pixels.

    Returns:
        :class:`VirtualView`.

    Raises:
        InputError: shapes, a non-unit or degenerate normal, a non-positive distance or focal length.
    """
    depth = np.asarray(depth)
    if not np.issubdtype(depth.dtype, np.floating):
        depth = depth.astype(np.float64)
    K = np.asarray(K, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64).reshape(-1)
    c = np.asarray(center, dtype=np.float64).reshape(-1)
    if depth.ndim != 2 or K.shape != (3, 3) or n.shape != (3,) or c.shape != (3,):
        raise InputError(f"top_down_view: expected depth (H, W), K (3, 3), normal (3,), center (3,); found "
                         f"{depth.shape}, {K.shape}, {n.shape}, {c.shape}")
    if not (np.all(np.isfinite(n)) and abs(np.linalg.norm(n) - 1.0) < 1e-6 and np.all(np.isfinite(c))):
        raise InputError(f"top_down_view: expected a finite unit normal and centre, found {n}, {c}")
    if not (distance > 0 and focal > 0 and len(shape) == 2 and min(shape) >= 8):
        raise InputError(f"top_down_view: expected distance > 0 m, focal > 0 px, shape >= 8 px; found "
                         f"{distance}, {focal}, {shape}")
    h, w = int(shape[0]), int(shape[1])
    # the virtual camera's axes and centre, in the real camera frame
    z_v = -n
    x_v = np.array([1.0, 0.0, 0.0]) - z_v[0] * z_v
    if np.linalg.norm(x_v) < 1e-6:  # the real x axis is along the normal: take the real y axis instead
        x_v = np.array([0.0, 1.0, 0.0]) - z_v[1] * z_v
    x_v /= np.linalg.norm(x_v)
    y_v = np.cross(z_v, x_v)
    c0 = c - (n @ c + float(offset)) * n
    C_v = c0 + distance * n
    R = np.column_stack([x_v, y_v, z_v])  # virtual → real rotation
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, C_v
    Kv = np.array([[focal, 0.0, (w - 1) / 2.0], [0.0, focal, (h - 1) / 2.0], [0.0, 0.0, 1.0]])

    H, W = depth.shape
    valid = np.isfinite(depth) & (depth > 0)
    flat = np.flatnonzero(valid)
    v, u = np.divmod(flat, W)
    zr = depth.reshape(-1)[flat].astype(np.float64)  # real depth of each valid pixel, metres
    # every real pixel's ray r = K⁻¹ (u, v, 1) is affine in u and v: its components, and the virtual-frame
    # coordinates pv = Rᵀ (z r − C_v) of its point, come from per-column and per-row tables
    Ki = np.linalg.inv(K)
    A = R.T @ Ki  # (3, 3): pv = z · A (u, v, 1) − Rᵀ C_v
    b = R.T @ C_v
    uc, vr = np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64)

    def affine(M: np.ndarray, k: int, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Row k of M (3, 3) applied to (u, v, 1) of the pixels at ``cols``, ``rows``: (N,)."""
        return (M[k, 0] * uc)[cols] + (M[k, 1] * vr + M[k, 2])[rows]

    pz = zr * affine(A, 2, u, v) - b[2]
    pixels = np.full((H, W, 2), -1, np.int64)
    out = np.full(h * w, np.inf)
    front = pz > 1e-6
    if front.any():
        if not front.all():
            flat, u, v, zr, pz = flat[front], u[front], v[front], zr[front], pz[front]
        uf = Kv[0, 0] * (zr * affine(A, 0, u, v) - b[0]) / pz + Kv[0, 2]
        vf = Kv[1, 1] * (zr * affine(A, 1, u, v) - b[1]) / pz + Kv[1, 2]
        uu, vv = np.rint(uf).astype(np.int64), np.rint(vf).astype(np.int64)
        inside = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
        pix = pixels.reshape(-1, 2)
        pix[flat[inside], 0], pix[flat[inside], 1] = uu[inside], vv[inside]
        # each real pixel covers z / fx metres across its ray, stretched by 1 / |cos| where the ray grazes the
        # table: splat it over that footprint in virtual pixels (nearest point wins), at most a 7 × 7 square.
        # The points of radius r are z-buffered at their own pixel, then spread over the (2r + 1)² square by a
        # minimum filter (an erosion): the same nearest-point-wins result as splatting every point over its
        # square (on an image padded by the largest radius, so that points just outside the view reach its
        # border)
        p = int(max(0, max_splat_radius))
        hp, wp = h + 2 * p, w + 2 * p
        near = (uu >= -p) & (uu < w + p) & (vv >= -p) & (vv < h + p)
        un, vn, zn, pzn = u[near], v[near], zr[near], pz[near]
        r0, r1, r2 = (affine(Ki, k, un, vn) for k in range(3))  # the rays K⁻¹ (u, v, 1)
        cos = np.maximum(np.abs(r0 * n[0] + r1 * n[1] + r2 * n[2]) / np.sqrt(r0 * r0 + r1 * r1 + r2 * r2), 0.2)
        size = (zn * r2 / K[0, 0]) / cos * Kv[0, 0] / pzn
        rn = np.clip(np.ceil((size - 1.0) / 2.0), 0, max_splat_radius).astype(np.int64)
        idx = (vv[near] + p) * wp + (uu[near] + p)
        padded = np.full((hp, wp), np.inf)
        for r in range(p + 1):
            sel = rn == r
            if not sel.any():
                continue
            zb = np.full(hp * wp, np.inf)
            np.minimum.at(zb, idx[sel], pzn[sel])
            zb = zb.reshape(hp, wp)
            if r > 0:  # the padding keeps the image's border out of every kept pixel's window
                zb = cv2.erode(zb, np.ones((2 * r + 1, 2 * r + 1), np.uint8))
            np.minimum(padded, zb, out=padded)
        out = padded[p : p + h, p : p + w].reshape(-1).copy()
    vd = out.reshape(h, w)
    vd[~np.isfinite(vd)] = np.nan
    for _ in range(max(0, int(fill_iterations))):
        ok = np.isfinite(vd)
        if ok.all() or not ok.any():
            break
        s = ndimage.uniform_filter(np.where(ok, vd, 0.0), size=3, mode="constant")
        k = ndimage.uniform_filter(ok.astype(np.float64), size=3, mode="constant")
        fill = ~ok & (k >= 4.0 / 9.0)  # a gap with at least 4 valid neighbours: between samples, not a hole
        vd[fill] = s[fill] / k[fill]
    return VirtualView(depth=vd.astype(np.float32), K=Kv, T_camera_view=T, pixels=pixels)
