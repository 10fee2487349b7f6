"""Small quaternion helpers (x, y, z, w order, as PyBullet) for the orientation part of a reach."""

from __future__ import annotations

import numpy as np

from rtg.errors import TrajectoryError

__all__ = ["normalize_quat", "slerp", "quat_angle"]


def normalize_quat(q: np.ndarray, name: str = "quaternion") -> np.ndarray:
    """(4,) or (N, 4) quaternion(s) scaled to unit norm; raises TrajectoryError when zero or not finite."""
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1] != 4 or not np.all(np.isfinite(q)):
        raise TrajectoryError(f"{name}: expected finite (4,) quaternion (x, y, z, w), found {q.shape}")
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n < 1e-9):
        raise TrajectoryError(f"{name}: expected a non-zero quaternion, found norm {n.min():.3g}")
    return q / n


def slerp(q0: np.ndarray, q1: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation along the shorter arc.

    Args:
        q0, q1: (4,) unit quaternions (x, y, z, w).
        p: (N,) interpolation parameters in [0, 1].

    Returns:
        (N, 4) unit quaternions; p = 0 gives q0, p = 1 gives ±q1 (the sign nearer q0).
    """
    q0 = normalize_quat(q0, "q0")
    q1 = normalize_quat(q1, "q1")
    d = float(q0 @ q1)
    if d < 0.0:
        q1, d = -q1, -d
    p = np.asarray(p, dtype=np.float64)[:, None]
    if d > 1.0 - 1e-12:
        out = (1 - p) * q0 + p * q1
        return out / np.linalg.norm(out, axis=1, keepdims=True)
    th = np.arccos(min(d, 1.0))
    return (np.sin((1 - p) * th) * q0 + np.sin(p * th) * q1) / np.sin(th)


def quat_angle(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Rotation angle between orientations, rad, in [0, π]: (..., 4), (..., 4) → (...)."""
    q0 = normalize_quat(q0, "q0")
    q1 = normalize_quat(q1, "q1")
    d = np.clip(np.abs(np.sum(q0 * q1, axis=-1)), 0.0, 1.0)
    return 2.0 * np.arccos(d)
