"""The Franka Panda: inverse kinematics, joint and Cartesian control, the parallel-jaw gripper.

Facts (read from the URDF): ``pybullet_data/franka_panda/panda.urdf`` has arm joints 0–6, finger joints 9 and 10
(0–0.04 m each, ``<mimic>`` ignored so both are driven), link 11 the TCP 0.105 m beyond the hand. IK returns
one value per movable joint (9); null-space lists have length 9.

The gripper frame is the TCP link frame: +z is the approach direction (palm → fingertips), +y the jaw axis
along which the fingers close. A top-down grasp with the jaws along world y has quaternion (1, 0, 0, 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rtg.errors import ConfigError, SimulationError

__all__ = ["PandaRobot", "ARM_JOINTS", "FINGER_JOINTS", "TCP_LINK", "HOME_JOINTS", "quat_angle"]

ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
TCP_LINK = 11
MOVABLE = ARM_JOINTS + FINGER_JOINTS
#: Home configuration: TCP about 0.3 m above the table's near edge, pointing down, out of the camera's view.
HOME_JOINTS = (0.0, -0.9, 0.0, -2.6, 0.0, 1.75, math.pi / 4)
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973, 0.0, 0.0])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973, 0.04, 0.04])
ARM_FORCES = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]) * 2.0
MAX_FINGER_OPENING = 0.04


def quat_angle(q1: Sequence[float], q2: Sequence[float]) -> float:
    """Rotation angle between two unit quaternions (x, y, z, w), radians in [0, π]."""
    d = abs(float(np.dot(np.asarray(q1, float), np.asarray(q2, float))))
    return 2.0 * math.acos(min(1.0, d))


class PandaRobot:
    """A Panda loaded into a PyBullet client at a fixed base pose.

    Args:
        client: the owning world's ``BulletClient``.
        urdf: path of ``panda.urdf``.
        base_position: (3,) world metres.
        base_orientation: (4,) quaternion (x, y, z, w).
        step_fn: advances the physics one step (default ``client.stepSimulation``); the world passes its own
            so that recorders and other step hooks see the robot's motion.
    """

    def __init__(
        self,
        client,
        urdf: str,
        base_position: Sequence[float] = (0.0, 0.0, 0.4),
        base_orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        step_fn=None,
    ) -> None:
        import pybullet as pb

        self.client = client
        self._step_fn = step_fn if step_fn is not None else client.stepSimulation
        flags = pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        try:
            self.body_id = client.loadURDF(urdf, base_position, base_orientation, useFixedBase=True, flags=flags)
        except pb.error as exc:
            raise SimulationError(f"cannot load the Panda from {urdf}: {exc}") from exc
        for j in FINGER_JOINTS:
            client.changeDynamics(self.body_id, j, lateralFriction=1.5, spinningFriction=0.003, frictionAnchor=True)
        self._rest = np.r_[HOME_JOINTS, MAX_FINGER_OPENING, MAX_FINGER_OPENING]
        self.home()

    # ------------------------------------------------------------------ state
    def home(self) -> None:
        """Instantly reset to :data:`HOME_JOINTS` with the gripper open; motors hold that configuration."""
        self.set_joints(self._rest)

    def joint_positions(self) -> np.ndarray:
        """(9,) positions of the 7 arm joints (rad) and the two fingers (m)."""
        states = self.client.getJointStates(self.body_id, list(MOVABLE))
        return np.array([s[0] for s in states])

    def joint_velocities(self) -> np.ndarray:
        """(9,) velocities of the movable joints (rad/s, m/s)."""
        states = self.client.getJointStates(self.body_id, list(MOVABLE))
        return np.array([s[1] for s in states])

    def set_joints(self, q: Sequence[float]) -> None:
        """Instantly reset the joints (7 arm values, or 9 with the fingers) and hold them there."""
        q = np.asarray(q, dtype=np.float64).ravel()
        if q.shape not in ((7,), (9,)):
            raise ConfigError(f"PandaRobot.set_joints: expected 7 or 9 joint values, found shape {q.shape}")
        if q.shape == (7,):
            q = np.r_[q, self.joint_positions()[7:]]
        for j, qi in zip(MOVABLE, q):
            self.client.resetJointState(self.body_id, j, float(qi), 0.0)
        self._command_arm(q[:7])
        self._command_fingers(q[7], force=40.0)

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and orientation quaternion (4,) (x, y, z, w) in the world frame."""
        st = self.client.getLinkState(self.body_id, TCP_LINK, computeForwardKinematics=True)
        return np.array(st[4]), np.array(st[5])

    def tcp_velocity(self) -> np.ndarray:
        """(3,) TCP linear velocity in the world frame, m/s."""
        st = self.client.getLinkState(self.body_id, TCP_LINK, computeLinkVelocity=True, computeForwardKinematics=True)
        return np.array(st[6])

    def gripper_width(self) -> float:
        """Distance between the finger pads, metres (sum of both finger joints)."""
        q = self.joint_positions()
        return float(q[7] + q[8])

    # ------------------------------------------------------------------ kinematics
    def ik(
        self,
        position: Sequence[float],
        quaternion: Sequence[float],
        *,
        iterations: int = 30,
        rest: Sequence[float] | None = None,
        tol_pos: float = 1e-4,
        tol_rot: float = 1e-3,
    ) -> np.ndarray:
        """Inverse kinematics of the TCP: PyBullet's null-space IK, refined by damped least squares.

        PyBullet's null-space IK alone leaves errors of several millimetres near the workspace boundary, so
        its solution seeds a damped-least-squares refinement on the full 6-D pose error (Jacobian from
        ``calculateJacobian``), with joint limits enforced by clipping.

        Args:
            position: (3,) world metres.
            quaternion: (4,) (x, y, z, w).
            iterations: at most this many refinement steps.
            rest: (9,) null-space rest posture for the seed; default the home posture.
            tol_pos, tol_rot: stop once the error is below these (m, rad).

        Returns:
            (9,) joint values (7 arm + 2 fingers, fingers kept as they are). The robot's state is restored.
        """
        pos = np.asarray(position, dtype=np.float64).ravel()
        orn = np.asarray(quaternion, dtype=np.float64).ravel()
        if pos.shape != (3,) or orn.shape != (4,) or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(orn))):
            raise ConfigError(f"PandaRobot.ik: expected finite position (3,) and quaternion (4,), found {pos}, {orn}")
        orn = orn / np.linalg.norm(orn)
        c = self.client
        saved = self.joint_positions()
        rest_l = list(self._rest if rest is None else np.asarray(rest, float))
        R_goal = np.asarray(c.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3)
        try:
            sol = c.calculateInverseKinematics(
                self.body_id, TCP_LINK, pos.tolist(), orn.tolist(),
                lowerLimits=list(LOWER), upperLimits=list(UPPER), jointRanges=list(UPPER - LOWER),
                restPoses=rest_l, maxNumIterations=100, residualThreshold=1e-5,
            )
            q = np.clip(np.asarray(sol, dtype=np.float64), LOWER, UPPER)
            q[7:] = saved[7:]
            for _ in range(iterations):
                for j, qi in zip(ARM_JOINTS, q[:7]):
                    c.resetJointState(self.body_id, j, float(qi), 0.0)
                p, qq = self.tcp_pose()
                R = np.asarray(c.getMatrixFromQuaternion(qq.tolist())).reshape(3, 3)
                e_p = pos - p
                Re = R_goal @ R.T
                angle = math.acos(max(-1.0, min(1.0, (np.trace(Re) - 1.0) / 2.0)))
                if angle < 1e-9:
                    e_r = np.zeros(3)
                else:
                    axis = np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
                    n = np.linalg.norm(axis)
                    e_r = axis / n * angle if n > 1e-12 else np.zeros(3)
                if np.linalg.norm(e_p) < tol_pos and angle < tol_rot:
                    break
                lin, ang = c.calculateJacobian(
                    self.body_id, TCP_LINK, [0.0, 0.0, 0.0], q.tolist(), [0.0] * 9, [0.0] * 9
                )
                J = np.vstack([np.asarray(lin), np.asarray(ang)])[:, :7]
                err = np.r_[e_p, e_r]
                lam = 1e-3
                dq = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), err)
                q[:7] = np.clip(q[:7] + dq, LOWER[:7], UPPER[:7])
        finally:
            for j, qi in zip(MOVABLE, saved):
                c.resetJointState(self.body_id, j, float(qi), 0.0)
        return q

    def forward(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose (position (3,), quaternion (4,)) at joint values ``q`` (7 or 9); the state is restored."""
        saved = self.joint_positions()
        q = np.asarray(q, dtype=np.float64).ravel()
        try:
            for j, qi in zip(ARM_JOINTS, q[:7]):
                self.client.resetJointState(self.body_id, j, float(qi), 0.0)
            return self.tcp_pose()
        finally:
            for j, qi in zip(MOVABLE, saved):
                self.client.resetJointState(self.body_id, j, float(qi), 0.0)

    # ------------------------------------------------------------------ control
    def _command_arm(self, q7: np.ndarray, max_velocity: float | None = None) -> None:
        kwargs = {}
        self.client.setJointMotorControlArray(
            self.body_id,
            list(ARM_JOINTS),
            self.client.POSITION_CONTROL,
            targetPositions=[float(x) for x in q7],
            forces=list(ARM_FORCES),
            positionGains=[0.3] * 7,
            velocityGains=[1.0] * 7,
            **kwargs,
        )

    def _command_fingers(self, opening: float, force: float) -> None:
        opening = float(np.clip(opening, 0.0, MAX_FINGER_OPENING))
        self.client.setJointMotorControlArray(
            self.body_id,
            list(FINGER_JOINTS),
            self.client.POSITION_CONTROL,
            targetPositions=[opening, opening],
            forces=[force, force],
            positionGains=[0.05, 0.05],
        )

    def _step(self) -> None:
        """One physics step through the owner's step function (so the world's step hooks see it)."""
        self._step_fn()

    def move_to_joints(self, q: Sequence[float], max_steps: int = 480, tol: float = 1e-3) -> bool:
        """Drive the arm to ``q`` (7 or 9 values; fingers untouched) under position control.

        Returns:
            Whether every arm joint came within ``tol`` rad of its target within ``max_steps`` steps.
        """
        q = np.asarray(q, dtype=np.float64).ravel()[:7]
        self._command_arm(q)
        for _ in range(max_steps):
            self._step()
            cur = self.joint_positions()[:7]
            if np.max(np.abs(cur - q)) < tol and np.max(np.abs(self.joint_velocities()[:7])) < 0.02:
                return True
        return False

    def move_tcp(
        self,
        position: Sequence[float],
        quaternion: Sequence[float],
        max_steps: int = 480,
        tol_pos: float = 0.005,
        tol_rot: float = math.radians(3.0),
    ) -> bool:
        """Move the TCP to a pose (IK, then joint position control with closed-loop IK corrections).

        Returns:
            Whether the TCP ended within ``tol_pos`` metres and ``tol_rot`` radians of the target.
        """
        q = self.ik(position, quaternion)
        self.move_to_joints(q, max_steps=max_steps)
        for _ in range(3):  # correct the IK's residual from the reached state
            if self._pose_error(position, quaternion) <= (tol_pos / 4, tol_rot / 4):
                break
            q = self.ik(position, quaternion)
            self.move_to_joints(q, max_steps=max_steps // 2)
        ep, er = self._pose_error(position, quaternion)
        return ep <= tol_pos and er <= tol_rot

    def _pose_error(self, position: Sequence[float], quaternion: Sequence[float]) -> tuple[float, float]:
        p, q = self.tcp_pose()
        return float(np.linalg.norm(p - np.asarray(position, float))), quat_angle(q, quaternion)

    def follow_cartesian(
        self,
        positions: np.ndarray,
        quaternions: np.ndarray,
        steps_per_waypoint: int = 1,
        callback=None,
    ) -> np.ndarray:
        """Track a Cartesian TCP path in closed loop at the simulation rate.

        At every simulation step the IK is solved for the current waypoint from the measured joint state
        (one PyBullet IK call) and sent to the joint position controllers.

        Args:
            positions: (T, 3) world metres.
            quaternions: (T, 4) or (4,) (x, y, z, w).
            steps_per_waypoint: simulation steps spent on each waypoint.
            callback: optional ``callback(t_index) -> (position (3,), quaternion (4,)) | None`` called before
                each waypoint; a returned pose replaces the waypoint (closed-loop policies).

        Returns:
            (T, 3) TCP positions reached after each waypoint.
        """
        positions = np.asarray(positions, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise ConfigError(f"follow_cartesian: positions expected (T, 3), found {positions.shape}")
        quats = np.asarray(quaternions, dtype=np.float64)
        if quats.shape == (4,):
            quats = np.broadcast_to(quats, (len(positions), 4))
        if quats.shape != (len(positions), 4):
            raise ConfigError(f"follow_cartesian: quaternions expected (T, 4) or (4,), found {quats.shape}")
        reached = np.empty_like(positions)
        ranges = list(UPPER - LOWER)
        for i in range(len(positions)):
            p, q = positions[i], quats[i]
            if callback is not None:
                out = callback(i)
                if out is not None:
                    p, q = out
            for _ in range(steps_per_waypoint):
                sol = self.client.calculateInverseKinematics(
                    self.body_id,
                    TCP_LINK,
                    [float(x) for x in p],
                    [float(x) for x in q],
                    lowerLimits=list(LOWER),
                    upperLimits=list(UPPER),
                    jointRanges=ranges,
                    restPoses=list(self._rest),
                    maxNumIterations=50,
                    residualThreshold=1e-5,
                )
                self._command_arm(np.asarray(sol[:7]))
                self._step()
            reached[i] = self.tcp_pose()[0]
        return reached

    def open_gripper(self, width: float = 0.08, max_steps: int = 120) -> float:
        """Open the fingers to ``width`` metres between the pads; returns the width reached."""
        self._command_fingers(width / 2.0, force=40.0)
        for _ in range(max_steps):
            self._step()
            if abs(self.gripper_width() - min(width, 2 * MAX_FINGER_OPENING)) < 1e-3:
                break
        return self.gripper_width()

    def close_gripper(self, force: float = 40.0, max_steps: int = 240) -> float:
        """Close both fingers with a force limit (N per finger) until they stop; returns the final width (m)."""
        self._command_fingers(0.0, force=force)
        last = self.gripper_width()
        still = 0
        for _ in range(max_steps):
            self._step()
            w = self.gripper_width()
            still = still + 1 if abs(w - last) < 2e-5 else 0
            last = w
            if still >= 10:
                break
        return last

    def contacts_with(self, body_id: int, links: Sequence[int] | None = None) -> int:
        """Number of contact points between the robot (optionally only ``links``) and ``body_id``."""
        pts = self.client.getContactPoints(bodyA=self.body_id, bodyB=int(body_id))
        if links is None:
            return len(pts)
        return sum(1 for p in pts if p[3] in links)

    def finger_contacts(self, body_id: int) -> tuple[int, int]:
        """Contact points of the left and right finger with ``body_id``."""
        return self.contacts_with(body_id, (9,)), self.contacts_with(body_id, (10,))
