"""Image grasp ↔ 6-D gripper pose (pixel ↔ camera-point projections: :mod:`rtg.camera`).

Camera model: pinhole with intrinsics ``K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` (pixels), OpenCV camera
frame (x right, y down, z forward), pixel centres at integer coordinates (u = column, v = row).

Approach convention (Dex-Net 2.0): the gripper approaches **along the optical axis** (camera +z), whatever
the pixel; the TCP sits at the back-projection of (u, v) at depth z. The jaw axis lies in the camera's
x–y plane and projects to the image direction (cos θ, sin θ) (θ from +u towards +v). A pose whose
approach is not the optical axis still maps to an image grasp (:func:`pose_to_image_grasp` projects the
jaw axis through the camera Jacobian at the TCP), but the round trip then changes its approach.
"""

from __future__ import annotations

import numpy as np

from rtg.camera import backproject_pixels, check_intrinsics
from rtg.errors import GraspError, InputError
from rtg.grasp.types import PANDA_MAX_WIDTH, GripperPose, ImageGrasp, wrap_angle

__all__ = [
    "image_grasp_to_pose",
    "pose_to_image_grasp",
    "jaw_width_px",
]


def _check_T(T: np.ndarray, name: str = "T_world_cam") -> np.ndarray:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError(f"{name}: expected a finite (4, 4) transform, found shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise InputError(f"{name}: expected a rigid transform (orthonormal rotation, last row 0 0 0 1)")
    return T


def _as_grasp_array(g: ImageGrasp | np.ndarray) -> np.ndarray:
    if isinstance(g, ImageGrasp):
        return g.to_array()
    return ImageGrasp.from_array(g).to_array()


def image_grasp_to_pose(
    g: ImageGrasp | np.ndarray,
    K: np.ndarray,
    T_world_cam: np.ndarray | None = None,
    width: float = PANDA_MAX_WIDTH,
) -> GripperPose:
    """The 6-D Panda TCP pose of an image grasp; approach along the optical axis (Dex-Net).

    Args:
        g: :class:`ImageGrasp` or (4,) ``[u px, v px, z m, theta rad]``.
        K: (3, 3) intrinsics, pixels.
        T_world_cam: (4, 4) camera-to-world transform; ``None`` returns the pose in the camera frame.
        width: gripper opening to store in the pose, metres.

    Returns:
        :class:`GripperPose` in ``"world"`` (``T_world_cam`` given) or ``"camera"`` frame. TCP +z is the
        camera +z axis; TCP +y the 3-D direction in the camera x–y plane that projects to image angle θ.
    """
    u, v, z, theta = _as_grasp_array(g)
    K = check_intrinsics(K)
    p_cam = backproject_pixels(np.array([u, v]), z, K)
    # 3-D jaw direction d (d_z = 0) with K[:2, :2] d_xy ∝ (cos θ, sin θ).
    d_xy = np.linalg.solve(K[:2, :2], np.array([np.cos(theta), np.sin(theta)]))
    y_axis = np.array([d_xy[0], d_xy[1], 0.0])
    y_axis /= np.linalg.norm(y_axis)
    z_axis = np.array([0.0, 0.0, 1.0])
    x_axis = np.cross(y_axis, z_axis)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x_axis, y_axis, z_axis, p_cam
    pose = GripperPose.from_transform(T, frame="camera", width=width)
    if T_world_cam is None:
        return pose
    return pose.transformed(_check_T(T_world_cam), frame="world")


def pose_to_image_grasp(pose: GripperPose, K: np.ndarray, T_world_cam: np.ndarray | None = None) -> np.ndarray:
    """The image grasp of a 6-D gripper pose (inverse of :func:`image_grasp_to_pose`).

    Args:
        pose: TCP pose in ``"world"`` (needs ``T_world_cam``) or ``"camera"`` frame.
        K: (3, 3) intrinsics.
        T_world_cam: (4, 4) camera-to-world transform; ignored for a camera-frame pose.

    Returns:
        (4,) float64 ``[u px, v px, z m, theta rad]``: the projected TCP, its camera depth and the image
        angle of the projected jaw axis, wrapped to [−π/2, π/2).

    Raises:
        GraspError: the TCP is behind the camera, or the jaw axis points along the viewing ray.
        InputError: a world-frame pose without ``T_world_cam``.
    """
    K = check_intrinsics(K)
    if pose.frame == "world":
        if T_world_cam is None:
            raise InputError("T_world_cam: expected a (4, 4) transform for a world-frame pose, found None")
        T_cam_world = np.linalg.inv(_check_T(T_world_cam))
        T = T_cam_world @ pose.transform
    else:
        T = pose.transform
    p, d = T[:3, 3], T[:3, 1]
    if p[2] <= 0:
        raise GraspError(f"pose_to_image_grasp: TCP is not in front of the camera (camera z = {p[2]:.4f} m)")
    uvw = K @ p
    uv = uvw[:2] / uvw[2]
    # Image direction of the jaw axis: Jacobian of the projection at p applied to d.
    duv = (K @ d)[:2] / p[2] - uv * d[2] / p[2]
    if np.linalg.norm(duv) < 1e-9:
        raise GraspError("pose_to_image_grasp: the jaw axis points along the viewing ray, its image angle is undefined")
    theta = wrap_angle(float(np.arctan2(duv[1], duv[0])))
    return np.array([uv[0], uv[1], p[2], theta], dtype=np.float64)


def jaw_width_px(width_m: float | np.ndarray, z: float | np.ndarray, K: np.ndarray) -> float | np.ndarray:
    """Jaw opening in pixels of a gripper at depth ``z`` (the Dex-Net ``hand_poses[:, 6]`` field).

    Uses ``fx`` (square pixels assumed, as Dex-Net): ``width_px = width_m · fx / z``.

    Args:
        width_m: opening, metres (scalar or array).
        z: depth along the optical axis, metres, > 0 (broadcast against ``width_m``).
        K: (3, 3) intrinsics.

    Returns:
        float (scalar inputs) or float64 array, pixels.
    """
    K = check_intrinsics(K)
    z_arr = np.asarray(z, dtype=np.float64)
    if np.any(~(z_arr > 0)):
        raise GraspError(f"jaw_width_px: expected depth z > 0 m, found {z}")
    out = np.asarray(width_m, dtype=np.float64) * K[0, 0] / z_arr
    return float(out) if out.ndim == 0 else out
