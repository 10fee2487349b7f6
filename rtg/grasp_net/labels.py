"""The dataset's grasps and their labels: random grasps inside a mask (as the search proposes them), their
world poses (vectorised), and the wrench-space labels of many grasps in one batch of ray casts."""

from __future__ import annotations

from typing import Any

import numpy as np

from rtg.grasp.wrench import WrenchModel

__all__ = ["sample_random_grasps", "grasp_poses", "label_grasps"]


def sample_random_grasps(depth: np.ndarray, mask: np.ndarray, rng: np.random.Generator, n: int,
                         depth_offset: tuple[float, float]) -> np.ndarray:
    """Uniformly random image grasps inside a mask, as the grasp search proposes them.

    Args:
        depth: (H, W) float depth, metres along the optical axis.
        mask: (H, W) bool object mask (at least one pixel).
        rng: random source.
        n: number of grasps.
        depth_offset: (min, max) gripper depth below the surface at the grasp pixel, metres.

    Returns:
        (n, 4) float64 ``[u px, v px, z m, θ rad]``: (u, v) a mask pixel plus U[−0.5, 0.5) jitter (clipped to
        the image), z = depth at the nearest pixel + δ, θ ~ U[−π/2, π/2).
    """
    H, W = depth.shape
    pix = np.flatnonzero(mask.reshape(-1))
    pick = pix[rng.integers(0, len(pix), size=n)]
    v0, u0 = np.divmod(pick, W)
    jitter = rng.uniform(-0.5, 0.5, size=(n, 2))
    u = np.clip(u0 + jitter[:, 0], 0.0, W - 1.0)
    v = np.clip(v0 + jitter[:, 1], 0.0, H - 1.0)
    ui, vi = np.clip(np.rint(u).astype(np.int64), 0, W - 1), np.clip(np.rint(v).astype(np.int64), 0, H - 1)
    z = depth[vi, ui].astype(np.float64) + rng.uniform(depth_offset[0], depth_offset[1], size=n)
    theta = rng.uniform(-np.pi / 2, np.pi / 2, size=n)
    return np.column_stack([u, v, z, theta])


def grasp_poses(grasps: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World TCP rotations and positions of image grasps (vectorised :func:`rtg.grasp.geometry.image_grasp_to_pose`).

    Args:
        grasps: (N, 4) ``[u px, v px, z m, θ rad]``.
        K: (3, 3) intrinsics.
        T_world_cam: (4, 4) camera-to-world transform.

    Returns:
        ``(R (N, 3, 3), p (N, 3))``: TCP-to-world rotations (columns x, y jaw, z approach = optical axis) and
        TCP positions, metres, world frame.
    """
    g = np.asarray(grasps, dtype=np.float64).reshape(-1, 4)
    n = len(g)
    Kinv = np.linalg.inv(K)
    p_cam = (np.column_stack([g[:, 0], g[:, 1], np.ones(n)]) @ Kinv.T) * g[:, 2:3]
    d = np.linalg.solve(K[:2, :2], np.vstack([np.cos(g[:, 3]), np.sin(g[:, 3])])).T  # (N, 2)
    y = np.column_stack([d, np.zeros(n)])
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    z = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (n, 3))
    x = np.cross(y, z)
    R_cam = np.stack([x, y, z], axis=2)  # columns
    Rw, tw = T_world_cam[:3, :3], T_world_cam[:3, 3]
    return np.einsum("ij,njk->nik", Rw, R_cam), p_cam @ Rw.T + tw


def label_grasps(client: Any, body_id: int, rotations: np.ndarray, positions: np.ndarray,
                 rng: np.random.Generator, *, model: WrenchModel | None = None,
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nominal ε, force closure and robust ε of many grasps with one batch of ray casts.

    The dataset's view of :func:`rtg.grasp.quality.evaluate_grasps` (equal, grasp by grasp, to
    :func:`~rtg.grasp.quality.evaluate_grasp` on each pose in turn with the same generator), as arrays.

    Args:
        client: PyBullet client.
        body_id: target body.
        rotations: (N, 3, 3) TCP-to-world rotations.
        positions: (N, 3) TCP positions, metres, world frame.
        rng: perturbation source.
        model: the wrench model; None: ``WrenchModel.preset("dataset")`` (:meth:`GenerateConfig.wrench_model`
            gives the one a config labels with).

    Returns:
        ``(ferrari_canny (N,) float64, force_closure (N,) bool, robust_ferrari_canny (N,) float64)``.
    """
    from rtg.grasp.quality import evaluate_grasps

    qs = evaluate_grasps(
        client, body_id, np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3),
        np.asarray(positions, dtype=np.float64).reshape(-1, 3), rng,
        model=WrenchModel.preset("dataset") if model is None else model,
    )
    fc0 = np.array([q.ferrari_canny for q in qs], dtype=np.float64)
    closure = np.array([q.force_closure for q in qs], dtype=bool)
    robust = np.array([q.robust_ferrari_canny for q in qs], dtype=np.float64)
    return fc0, closure, robust
