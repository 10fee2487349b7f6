"""Grasp execution helpers: the approach tilts towards vertical only when the arm cannot reach otherwise."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rtg.pipeline.execute import reachable_approach
from rtg.sim import SimConfig, World


def _camera_axis_quat(world) -> np.ndarray:
    """A TCP orientation whose approach is the camera's optical axis (18° from vertical)."""
    z = world.camera.T_world_cam[:3, 2]
    y = np.cross(z, [1.0, 0.0, 0.0])
    y /= np.linalg.norm(y)
    return Rotation.from_matrix(np.column_stack([np.cross(y, z), y, z])).as_quat()


def test_near_grasp_keeps_the_optical_axis_and_far_grasp_tilts_until_reachable():
    with World(SimConfig(num_objects=0)) as w:
        w.reset(seed=0)
        q = _camera_axis_quat(w)
        near = np.array([0.50, 0.0, 0.43])
        q1, pre1, t1 = reachable_approach(w.robot, near, q, 0.10)
        assert t1 == 0.0 and np.allclose(q1, q)
        far = np.array([0.71, -0.15, 0.427])  # the wrist is out of reach along the 18° optical axis
        sol = w.robot.ik(far - 0.10 * Rotation.from_quat(q).as_matrix()[:, 2], q)
        assert np.linalg.norm(w.robot.forward(sol)[0] - (far - 0.10 * Rotation.from_quat(q).as_matrix()[:, 2])) > 0.005
        q2, pre2, t2 = reachable_approach(w.robot, far, q, 0.10)
        assert 0.0 < t2 <= 1.0
        R2 = Rotation.from_quat(q2).as_matrix()
        assert np.allclose(pre2, far - 0.10 * R2[:, 2])
        for p in (pre2, far):
            assert np.linalg.norm(w.robot.forward(w.robot.ik(p, q2))[0] - p) <= 0.002
        # the jaw axis keeps its horizontal direction
        y0, y2 = Rotation.from_quat(q).as_matrix()[:2, 1], R2[:2, 1]
        assert abs(np.dot(y0, y2)) / (np.linalg.norm(y0) * np.linalg.norm(y2)) > 0.999
