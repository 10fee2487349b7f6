"""Depth geometry for discovery: the colour-image check, the table plane, heights and normals.

Depth and intrinsics checks and back-projection live in :mod:`rtg.camera`.

Everything here works in the camera frame (OpenCV: x right, y down, z forward, metres). A depth image is
``(H, W)`` float, metres along the optical axis; a pixel is *valid* when its depth is finite and positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtg.errors import DetectionError, InputError

__all__ = [
    "PLANE_THRESHOLD_M",
    "RANSAC_ITERATIONS",
    "RANSAC_SAMPLES",
    "Plane",
    "check_rgb",
    "fit_table_plane",
    "surface_normals",
]


@dataclass(frozen=True)
class Plane:
    """A plane ``n · p + d = 0`` in the camera frame, oriented so that the camera is on its positive side.

    Attributes:
        normal: (3,) float64 unit normal, camera frame, pointing from the table towards the camera.
        offset: d in metres; equals the camera's height above the plane (> 0).
        inlier_fraction: fraction of the sampled valid points within the inlier threshold, in [0, 1].
        rms_m: root-mean-square distance of the inliers to the refined plane, metres.
    """

    normal: np.ndarray
    offset: float
    inlier_fraction: float
    rms_m: float

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed height above the plane.

        Args:
            points: (..., 3) float, camera frame, metres.

        Returns:
            (...) float64, metres; positive on the camera's side.
        """
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset


def check_rgb(rgb: object, shape: tuple[int, int]) -> np.ndarray | None:
    """Validate a colour image against the depth image's shape.

    Args:
        rgb: None, or (H, W, 3) uint8 (float images in [0, 1] are converted).
        shape: (H, W) of the depth image.

    Returns:
        None or a C-contiguous (H, W, 3) uint8 array.

    Raises:
        InputError: wrong type, shape or dtype.
    """
    if rgb is None:
        return None
    if not isinstance(rgb, np.ndarray):
        raise InputError(f"rgb: expected an (H, W, 3) uint8 numpy array or None, found {type(rgb).__name__}")
    if rgb.ndim == 3 and rgb.shape[2] == 4:
        rgb = rgb[..., :3]
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[:2] != tuple(shape):
        raise InputError(f"rgb: expected shape ({shape[0]}, {shape[1]}, 3) to match depth, found {rgb.shape}")
    if rgb.dtype == np.uint8:
        return np.ascontiguousarray(rgb)
    if np.issubdtype(rgb.dtype, np.floating):
        if not np.all(np.isfinite(rgb)) or rgb.min() < 0.0 or rgb.max() > 1.0:
            raise InputError("rgb: a floating colour image must be finite and in [0, 1]")
        return np.ascontiguousarray(np.round(rgb * 255.0).astype(np.uint8))
    raise InputError(f"rgb: expected dtype uint8 (or float in [0, 1]), found {rgb.dtype}")


def _plane_from_svd(points: np.ndarray) -> tuple[np.ndarray, float]:
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    n = vt[-1]
    return n, float(-n @ centroid)


PLANE_THRESHOLD_M: float = 0.005
"""Default inlier distance of the table-plane fit, metres (:func:`fit_table_plane`, discovery)."""

RANSAC_ITERATIONS: int = 128
"""Default number of RANSAC hypotheses of the table-plane fit."""

RANSAC_SAMPLES: int = 4000
"""Default largest number of points that take part in the table-plane fit."""


def fit_table_plane(
    points: np.ndarray,
    rng: np.random.Generator,
    *,
    threshold_m: float = PLANE_THRESHOLD_M,
    iterations: int = RANSAC_ITERATIONS,
    max_samples: int = RANSAC_SAMPLES,
    refine_steps: int = 3,
) -> Plane:
    """Fit the dominant plane robustly: RANSAC on a random subset, then least-squares refinement.

    Args:
        points: (N, 3) float, camera frame, metres; non-finite rows are ignored.
        rng: draws the subset and the minimal samples (same generator state, same plane).
        threshold_m: inlier distance, metres.
        iterations: RANSAC hypotheses (evaluated together, vectorised).
        max_samples: at most this many points take part in the fit.
        refine_steps: rounds of SVD refit on the inliers of the current plane.

    Returns:
        The plane, oriented towards the camera (``offset > 0``).

    Raises:
        DetectionError: fewer than 50 finite points, or no hypothesis with 3 non-collinear points.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 50:
        raise DetectionError(f"table plane: need at least 50 valid depth points, found {len(pts)}")
    if len(pts) > max_samples:
        pts = pts[rng.choice(len(pts), size=max_samples, replace=False)]
    idx = rng.integers(0, len(pts), size=(iterations, 3))
    a, b, c = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-9
    if not np.any(ok):
        raise DetectionError("table plane: every RANSAC sample was degenerate (collinear points)")
    n = n[ok] / norm[ok, None]
    d = -np.einsum("ij,ij->i", n, a[ok])
    dist = np.abs(pts @ n.T + d[None, :])  # (N, iterations)
    counts = (dist < threshold_m).sum(axis=0)
    best = int(np.argmax(counts))
    normal, offset = n[best], float(d[best])
    inliers = dist[:, best] < threshold_m
    for _ in range(max(refine_steps, 0)):
        if inliers.sum() < 3:
            break
        normal, offset = _plane_from_svd(pts[inliers])
        inliers = np.abs(pts @ normal + offset) < threshold_m
    if offset < 0:
        normal, offset = -normal, -offset
    resid = pts[inliers] @ normal + offset
    rms = float(np.sqrt(np.mean(resid**2))) if len(resid) else float("nan")
    return Plane(normal=normal, offset=offset, inlier_fraction=float(inliers.mean()), rms_m=rms)


def surface_normals(points: np.ndarray) -> np.ndarray:
    """Per-pixel unit normals from central differences of the back-projected points.

    Args:
        points: (H, W, 3) float, camera frame, NaN where invalid.

    Returns:
        (H, W, 3) float32 unit normals pointing towards the camera (n_z < 0); 0 where undefined.
    """
    p = np.asarray(points, dtype=np.float32)
    du = np.zeros_like(p)
    dv = np.zeros_like(p)
    du[:, 1:-1] = p[:, 2:] - p[:, :-2]
    dv[1:-1, :] = p[2:, :] - p[:-2, :]
    n = np.cross(du, dv)
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = np.linalg.norm(n, axis=-1, keepdims=True)
        n = np.where(norm > 1e-12, n / norm, 0.0)
    n = np.nan_to_num(n, nan=0.0)
    flip = n[..., 2] > 0
    n[flip] *= -1.0
    return n.astype(np.float32)
