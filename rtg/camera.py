"""The pinhole camera: input checks of intrinsics and depth images, and back-projection.

Camera model: pinhole with intrinsics ``K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` (pixels), OpenCV camera
frame (x right, y down, z forward, metres), pixel centres at integer coordinates (u = column, v = row). A
depth image is ``(H, W)`` float, metres along the optical axis; a pixel is *valid* when its depth is finite
and positive.

This is a core module: it imports only :mod:`rtg.errors` and NumPy, so every stage may use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtg.errors import GraspError, InputError

__all__ = [
    "Intrinsics",
    "check_intrinsics",
    "check_intrinsics_for_image",
    "check_depth",
    "valid_mask",
    "project_points",
    "backproject_pixels",
    "backproject_image",
]


@dataclass(frozen=True, eq=False)
class Intrinsics:
    """Pinhole intrinsics with the image size they were calibrated for, when the source says it.

    Attributes:
        K: (3, 3) float64 ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``, pixels.
        width: image width the intrinsics were calibrated for, pixels (None when the source does not say).
        height: image height, pixels (None when the source does not say).
        source: the file name or the string it came from (for error messages).
    """

    K: np.ndarray
    width: int | None
    height: int | None
    source: str


def check_intrinsics(K: object, name: str = "K") -> np.ndarray:
    """Validate a pinhole intrinsic matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``.

    Args:
        K: (3, 3) array-like, pixels.
        name: how to call it in messages (e.g. ``"intrinsics K.json"``).

    Returns:
        (3, 3) float64 copy.

    Raises:
        InputError: not numeric, wrong shape, non-finite entries, non-positive focal lengths, a non-zero
            ``K[1, 0]`` or a last row other than (0, 0, 1).
    """
    try:
        Km = np.array(K, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a (3, 3) float intrinsic matrix, found {type(K).__name__}") from exc
    if Km.shape != (3, 3):
        raise InputError(f"{name}: expected shape (3, 3), found {Km.shape}")
    if (not np.all(np.isfinite(Km)) or Km[0, 0] <= 0 or Km[1, 1] <= 0 or Km[1, 0] != 0
            or not np.allclose(Km[2], [0.0, 0.0, 1.0])):
        raise InputError(f"{name}: expected finite [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0, "
                         f"found {Km.tolist()}")
    return Km


def check_intrinsics_for_image(intr: Intrinsics | np.ndarray, shape: tuple[int, int],
                               image_name: str = "depth image") -> np.ndarray:
    """Check that intrinsics fit an image of the given size.

    The principal point must lie inside the image, and a source that states the calibrated size (``.intr``
    ``_width``/``_height``, a JSON with ``width``/``height``) must state this image's size.

    Args:
        intr: :class:`Intrinsics` or a (3, 3) array.
        shape: (H, W) of the image.
        image_name: how to call the image in messages (e.g. its file name).

    Returns:
        (3, 3) float64 K.

    Raises:
        InputError: a malformed K, the principal point outside the image, or a stated size other than the
            image's.
    """
    if not isinstance(intr, Intrinsics):
        intr = Intrinsics(check_intrinsics(intr, "intrinsics array"), None, None, "array")
    H, W = int(shape[0]), int(shape[1])
    if intr.width is not None and intr.height is not None and (intr.width, intr.height) != (W, H):
        raise InputError(f"intrinsics {intr.source}: calibrated for {intr.width}x{intr.height} (WxH), but {image_name} "
                         f"is {W}x{H}; expected the same size (rescale fx, fy, cx, cy with the image)")
    cx, cy = float(intr.K[0, 2]), float(intr.K[1, 2])
    if not (0.0 <= cx <= W - 1 and 0.0 <= cy <= H - 1):
        raise InputError(f"intrinsics {intr.source}: principal point (cx={cx:g}, cy={cy:g}) outside {image_name} of "
                         f"{W}x{H} (WxH); expected cx in [0, {W - 1}], cy in [0, {H - 1}] (intrinsics of another "
                         "image size?)")
    return intr.K.copy()


def check_depth(depth: object) -> np.ndarray:
    """Validate a depth image and mark its missing pixels.

    Args:
        depth: (H, W) or (H, W, 1) float array, metres along the optical axis, H, W >= 8; 0, negative, NaN and
            ±inf mark missing pixels.

    Returns:
        (H, W) float32 copy, metres; NaN where the pixel is missing.

    Raises:
        InputError: not a numpy array, wrong shape, too small, or not a floating dtype (a millimetre image).
    """
    if not isinstance(depth, np.ndarray):
        raise InputError(f"depth: expected an (H, W) float numpy array in metres, found {type(depth).__name__}")
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[..., 0]
    if depth.ndim != 2 or depth.shape[0] < 8 or depth.shape[1] < 8:
        raise InputError(f"depth: expected shape (H, W) with H, W >= 8, found {depth.shape}")
    if not np.issubdtype(depth.dtype, np.floating):
        raise InputError(f"depth: expected a floating dtype in metres (float32), found {depth.dtype} (a millimetre "
                         "image? divide by 1000 or use rtg.planning.load_depth)")
    out = depth.astype(np.float32, copy=True)
    with np.errstate(invalid="ignore"):
        out[~(np.isfinite(out) & (out > 0))] = np.nan
    return out


def valid_mask(depth: np.ndarray, max_depth_m: float = np.inf) -> np.ndarray:
    """(H, W) bool: depth finite, > 0 and below ``max_depth_m`` (metres)."""
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth > 0.0) & (depth < max_depth_m)


def _rows(x: object, width: int, name: str) -> tuple[np.ndarray, bool]:
    """``x`` as (N, width) float64 rows, and whether it was one (width,) row."""
    arr = np.asarray(x, dtype=np.float64)
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if arr.ndim != 2 or arr.shape[-1] != width:
        raise InputError(f"{name}: expected shape (N, {width}), found {np.shape(x)}")
    return arr, single


def project_points(points: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Project camera-frame points to pixels.

    Args:
        points: (N, 3) or (3,) float, metres in the camera frame, z > 0.
        K: (3, 3) intrinsics, pixels.

    Returns:
        (N, 2) or (2,) float64 pixel coordinates (u, v).

    Raises:
        InputError: a malformed K or ``points`` not of shape (N, 3).
        GraspError: a point is not in front of the camera (z ≤ 0).
    """
    K = check_intrinsics(K)
    pts, single = _rows(points, 3, "points")
    z = pts[:, 2]
    if np.any(~(z > 0)):
        raise GraspError(f"project: points must lie in front of the camera (z > 0), found min z {np.min(z)}")
    uvw = pts @ K.T
    uv = uvw[:, :2] / uvw[:, 2:3]
    return uv[0] if single else uv


def backproject_pixels(uv: np.ndarray, z: np.ndarray | float, K: np.ndarray) -> np.ndarray:
    """Back-project pixels at given depths to camera-frame points (any skew).

    Args:
        uv: (N, 2) or (2,) pixel coordinates (u column, v row).
        z: (N,) or scalar depth, metres along the optical axis.
        K: (3, 3) intrinsics, pixels.

    Returns:
        (N, 3) or (3,) float64 points in the camera frame, metres.

    Raises:
        InputError: a malformed K or ``uv`` not of shape (N, 2).
    """
    K = check_intrinsics(K)
    uv_arr, single = _rows(uv, 2, "uv")
    z_arr = np.broadcast_to(np.asarray(z, dtype=np.float64), (uv_arr.shape[0],))
    rays = np.column_stack([uv_arr, np.ones(len(uv_arr))]) @ np.linalg.inv(K).T  # (N, 3), ray z = 1
    pts = rays * z_arr[:, None]
    return pts[0] if single else pts


def backproject_image(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Back-project every pixel of a depth image (skew ignored, float32 arithmetic).

    Args:
        depth: (H, W) float, metres along the optical axis (NaN / 0 where invalid).
        K: (3, 3) intrinsics, pixels.

    Returns:
        (H, W, 3) float32 points in the camera frame, metres; NaN where the depth is invalid.
    """
    h, w = depth.shape
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    z = np.where(valid_mask(depth), depth, np.nan).astype(np.float32)
    u = ((np.arange(w, dtype=np.float32) - np.float32(cx)) / np.float32(fx))[None, :]
    v = ((np.arange(h, dtype=np.float32) - np.float32(cy)) / np.float32(fy))[:, None]
    return np.stack([u * z, v * z, z], axis=-1)
