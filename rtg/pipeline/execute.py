"""Executing a planned grasp on the simulated Panda: approach, close, lift, hold, check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GraspExecution", "execute_grasp", "choose_jaw_orientation", "pregrasp_position", "reachable_approach"]

SIM_HZ = 240.0


@dataclass(frozen=True)
class GraspExecution:
    """Outcome of :func:`execute_grasp`.

    Attributes:
        grasped: the object ended >= 10 cm above the table, touching both fingers, after a 2 s hold.
        closed_width: finger opening when the gripper stopped closing, m (≈ 0 means it closed on nothing).
        approach_error: TCP distance to the grasp position at the end of the approach, m.
        object_bottom: world z of the object's lowest point after the hold, m.
    """

    grasped: bool
    closed_width: float
    approach_error: float
    object_bottom: float


def pregrasp_position(position: np.ndarray, rotation: np.ndarray, offset: float) -> np.ndarray:
    """Pre-grasp TCP position: ``offset`` metres back from the grasp along the approach axis (TCP +z)."""
    return np.asarray(position, float) - offset * np.asarray(rotation, float)[:, 2]


def choose_jaw_orientation(quaternion: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Of the two equivalent parallel-jaw orientations (θ and θ + π about the approach axis), the one
    closer to ``reference`` (both (4,) x, y, z, w): it saves the wrist a half turn."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(quaternion, float)
    flipped = (Rotation.from_quat(q) * Rotation.from_rotvec([0.0, 0.0, np.pi])).as_quat()

    def angle(a: np.ndarray) -> float:
        return float(2 * np.arccos(min(1.0, abs(float(np.dot(a, reference))))))

    return q if angle(q) <= angle(flipped) else flipped


def reachable_approach(
    robot, position: np.ndarray, quaternion: np.ndarray, offset: float, *, tol: float = 0.002, steps: int = 6
) -> tuple[np.ndarray, np.ndarray, float]:
    """Tilt the approach from the camera's optical axis towards straight down until the arm reaches it.

    The Dex-Net convention approaches along the optical axis; with the camera tilted, grasps at the far edge
    of the workspace then put the Panda's wrist out of reach. This keeps the grasp point and the jaw axis'
    horizontal direction and rotates the approach axis towards world −z in ``steps`` equal steps, returning
    the first orientation whose grasp and pre-grasp poses both have an IK solution within ``tol`` metres.

    Args:
        robot: the ``PandaRobot`` (its IK; the robot's state is not changed).
        position: (3,) grasp TCP position, world metres.
        quaternion: (4,) grasp orientation (x, y, z, w) along the optical axis.
        offset: pre-grasp stand-off along the approach axis, metres.

    Returns:
        ``(quaternion (4,), pregrasp (3,), tilt)`` with ``tilt`` in [0, 1] the fraction of the way to vertical
        (0: unchanged). When nothing is reachable, the unchanged orientation (the reach then reports it).
    """
    from scipy.spatial.transform import Rotation

    R0 = Rotation.from_quat(np.asarray(quaternion, float))
    z0 = R0.as_matrix()[:, 2]
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(z0, down)
    angle = float(np.arctan2(np.linalg.norm(axis), float(np.dot(z0, down))))
    axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 1e-9 else np.zeros(3)
    for k in range(steps + 1):
        t = k / steps
        R = Rotation.from_rotvec(axis * angle * t) * R0
        q = R.as_quat()
        pre = pregrasp_position(position, R.as_matrix(), offset)
        ok = True
        for p in (pre, position):
            sol = robot.ik(p, q)
            reached, _ = robot.forward(sol)
            if np.linalg.norm(reached - p) > tol:
                ok = False
                break
        if ok:
            return q, pre, t
    return np.asarray(quaternion, float), pregrasp_position(position, R0.as_matrix(), offset), 0.0


def _line(a: np.ndarray, b: np.ndarray, speed: float) -> np.ndarray:
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / speed * SIM_HZ)))
    return np.linspace(a, b, n)


def execute_grasp(
    world,
    position: np.ndarray,
    quaternion: np.ndarray,
    target_body: int,
    *,
    lift_height: float = 0.20,
    speed: float = 0.10,
    force: float = 60.0,
    width: float = 0.08,
) -> GraspExecution:
    """From the pre-grasp pose: open, approach along a straight line, close, lift, hold 2 s, check.

    Args:
        world: an ``rtg.sim.World`` with its robot at (or near) the pre-grasp pose.
        position: (3,) grasp TCP position, world metres.
        quaternion: (4,) grasp orientation (x, y, z, w), Panda TCP frame.
        target_body: PyBullet body id of the object to lift.
        lift_height: metres the TCP rises (world +z) after closing.
        speed: approach and lift speed, m/s.
        force: grip force per finger, N.
        width: opening before the approach, m.
    """
    robot = world.robot
    position = np.asarray(position, float)
    robot.open_gripper(width)
    start, _ = robot.tcp_pose()
    reached = robot.follow_cartesian(_line(start, position, speed), quaternion)
    approach_error = float(np.linalg.norm(reached[-1] - position))
    closed = robot.close_gripper(force=force)
    here, _ = robot.tcp_pose()
    top = here + np.array([0.0, 0.0, lift_height])
    robot.follow_cartesian(_line(here, top, speed), quaternion)
    grasped = world.is_grasped(target_body)
    return GraspExecution(
        grasped=grasped, closed_width=float(closed), approach_error=approach_error,
        object_bottom=world.object_bottom(target_body),
    )
