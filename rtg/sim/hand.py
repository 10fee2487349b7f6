"""A free-floating Panda hand for the physics grasp label (``grasp_success`` of the dataset).

The hand is one PyBullet multibody built with ``createMultiBody``: the palm as the base and two fingers on
prismatic joints along the jaw axis, with the dimensions of :mod:`rtg.grasp.types` (the same boxes the
open-gripper collision check :func:`rtg.grasp.contacts.gripper_collides` uses). The base frame IS the TCP
frame (+z approach, +y jaw axis), so a pose ``(R, p)`` of the dataset places it directly; the base's
inertial frame is put at the TCP as well, because PyBullet's base pose and constraints refer to the
inertial frame (the hand is held by the constraint, so where its mass sits hardly matters). It is moved by a
fixed constraint whose target follows the motion (force-limited, so a blocked hand stops instead of
tunnelling), and the fingers are position-controlled with a force limit.

:meth:`FloatingHand.try_grasp` is Dex-Net's physical check: start ``pregrasp_distance`` behind the grasp along
the approach, open; approach; close with ``grip_force``; lift ``lift_height`` straight up and hold; success when
the object rose with the hand and touches both fingers. Everything is counted in simulation steps.

Friction: Bullet combines two bodies' coefficients by multiplying them, so the fingers' lateral and spinning
friction are set per grasp to ``friction / object's`` and ``torsion / object's`` so that the contact has
the effective μ (default 0.5, the mean of the robust metric's friction distribution) and the soft-finger
torsional friction μ·r (r = 5 mm, :data:`rtg.grasp.quality.DEFAULT_TORSION_RADIUS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rtg.errors import ConfigError, SimulationError

__all__ = ["HandConfig", "FloatingHand", "PARK_POSITION"]

#: Where the hand waits between grasps, world metres (far from the table).
PARK_POSITION = (0.0, 0.0, 3.0)


@dataclass(frozen=True)
class HandConfig:
    """The free-floating hand and its close-and-lift routine.

    Attributes:
        friction: effective finger–object friction coefficient μ.
        torsion: effective torsional friction μ·r, metres.
        grip_force: force limit of each finger's motor, N (the Panda hand: 70 N continuous).
        hand_force: force limit of the constraint that moves the hand, N.
        pregrasp_distance: start this far behind the grasp along the approach, metres.
        approach_steps: steps to move from the pre-grasp to the grasp pose.
        close_steps: steps the fingers get to close.
        lift_height: lift straight up by this much, metres.
        lift_steps: steps of the lift; hold_steps: steps held at the top before the check.
        reach_tol: the grasp pose counts as reached when the TCP is within this distance, metres.
        min_rise: success needs the object to rise by at least this fraction of ``lift_height``.
        hand_mass: kg of the palm; finger_mass: kg of each finger.
    """

    friction: float = 0.5
    torsion: float = 0.5 * 0.005
    grip_force: float = 40.0
    hand_force: float = 300.0
    pregrasp_distance: float = 0.08
    approach_steps: int = 72
    close_steps: int = 120
    lift_height: float = 0.10
    lift_steps: int = 120
    hold_steps: int = 60
    reach_tol: float = 0.01
    min_rise: float = 0.8
    hand_mass: float = 0.7
    finger_mass: float = 0.02

    def __post_init__(self) -> None:
        for name in ("friction", "grip_force", "hand_force", "pregrasp_distance", "lift_height", "reach_tol",
                     "hand_mass", "finger_mass"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"HandConfig.{name}: expected a finite number > 0, found {v!r}")
        if not (math.isfinite(self.torsion) and self.torsion >= 0):
            raise ConfigError(f"HandConfig.torsion: expected >= 0 m, found {self.torsion!r}")
        for name in ("approach_steps", "close_steps", "lift_steps", "hold_steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"HandConfig.{name}: expected an int >= 1, found {v!r}")
        if not 0 < self.min_rise <= 1:
            raise ConfigError(f"HandConfig.min_rise: expected in (0, 1], found {self.min_rise!r}")


def _quat_from_matrix(R: np.ndarray) -> list[float]:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_quat().tolist()


class FloatingHand:
    """A Panda hand without an arm, in a given PyBullet client (parked at :data:`PARK_POSITION`).

    Args:
        client: the world's ``BulletClient`` (never the implicit default client).
        config: hand and routine parameters.

    Attributes:
        body_id: the hand's body id; finger joints 0 (+y finger) and 1 (−y finger), each opening 0–0.04 m.
    """

    FINGER_JOINTS = (0, 1)

    def __init__(self, client: Any, config: HandConfig | None = None) -> None:
        from rtg.grasp.types import FINGER_LENGTH, FINGER_THICKNESS, FINGER_TIP_Z, FINGER_WIDTH, PALM_SIZE

        self.client = client
        self.config = config if config is not None else HandConfig()
        c, cfg = client, self.config
        base_z = FINGER_TIP_Z - FINGER_LENGTH  # where the fingers start, TCP frame
        palm_half = [PALM_SIZE[0] / 2, PALM_SIZE[1] / 2, PALM_SIZE[2] / 2]
        palm_centre = [0.0, 0.0, base_z - PALM_SIZE[2] / 2]
        finger_half = [FINGER_WIDTH / 2, FINGER_THICKNESS / 2, FINGER_LENGTH / 2]
        finger_z = FINGER_TIP_Z - FINGER_LENGTH / 2
        palm_col = c.createCollisionShape(c.GEOM_BOX, halfExtents=palm_half, collisionFramePosition=palm_centre)
        palm_vis = c.createVisualShape(c.GEOM_BOX, halfExtents=palm_half, visualFramePosition=palm_centre,
                                       rgbaColor=[0.9, 0.9, 0.9, 1])
        cols, viss, inertial = [], [], []
        for sign in (1.0, -1.0):
            centre = [0.0, sign * FINGER_THICKNESS / 2, finger_z]  # inner face at y = ±q
            cols.append(c.createCollisionShape(c.GEOM_BOX, halfExtents=finger_half, collisionFramePosition=centre))
            viss.append(c.createVisualShape(c.GEOM_BOX, halfExtents=finger_half, visualFramePosition=centre,
                                            rgbaColor=[0.2, 0.2, 0.2, 1]))
            inertial.append(centre)
        self.body_id = c.createMultiBody(
            baseMass=cfg.hand_mass, baseCollisionShapeIndex=palm_col, baseVisualShapeIndex=palm_vis,
            basePosition=list(PARK_POSITION), baseInertialFramePosition=[0.0, 0.0, 0.0],
            linkMasses=[cfg.finger_mass] * 2, linkCollisionShapeIndices=cols, linkVisualShapeIndices=viss,
            linkPositions=[[0, 0, 0]] * 2, linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=inertial, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0], linkJointTypes=[c.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[0, 1, 0], [0, -1, 0]],
        )
        if self.body_id < 0:
            raise SimulationError("FloatingHand: PyBullet could not create the hand")
        for j in self.FINGER_JOINTS:
            c.changeDynamics(self.body_id, j, jointLowerLimit=0.0, jointUpperLimit=0.04)
        self._cid = c.createConstraint(self.body_id, -1, -1, -1, c.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                       list(PARK_POSITION))
        c.changeConstraint(self._cid, list(PARK_POSITION), [0, 0, 0, 1], maxForce=cfg.hand_force)
        self.set_opening(0.08)

    # ------------------------------------------------------------------ low level
    def set_opening(self, width: float) -> None:
        """Reset both fingers instantly to a jaw opening ``width`` (m, 0–0.08) and hold it."""
        q = float(np.clip(width / 2.0, 0.0, 0.04))
        for j in self.FINGER_JOINTS:
            self.client.resetJointState(self.body_id, j, q, 0.0)
            self.client.setJointMotorControl2(self.body_id, j, self.client.POSITION_CONTROL, targetPosition=q,
                                              force=self.config.grip_force)

    def opening(self) -> float:
        """Current jaw opening, metres."""
        return float(sum(self.client.getJointState(self.body_id, j)[0] for j in self.FINGER_JOINTS))

    def place(self, R: np.ndarray, p: np.ndarray) -> None:
        """Teleport the hand (TCP frame) to rotation ``R`` (3, 3) and position ``p`` (3,), world frame, and hold it."""
        q = _quat_from_matrix(R)
        pos = [float(x) for x in p]
        self.client.resetBasePositionAndOrientation(self.body_id, pos, q)
        self.client.resetBaseVelocity(self.body_id, [0, 0, 0], [0, 0, 0])
        self.client.changeConstraint(self._cid, pos, q, maxForce=self.config.hand_force)

    def tcp_position(self) -> np.ndarray:
        """(3,) TCP position, world metres."""
        return np.asarray(self.client.getBasePositionAndOrientation(self.body_id)[0], dtype=np.float64)

    def finger_contacts(self, body_id: int) -> tuple[int, int]:
        """Contact points between each finger (+y, −y) and a body."""
        c = self.client
        return tuple(len(c.getContactPoints(self.body_id, int(body_id), linkIndexA=j)) for j in self.FINGER_JOINTS)

    def _move(self, start: np.ndarray, goal: np.ndarray, q: list[float], steps: int) -> None:
        c = self.client
        for s in range(1, steps + 1):
            target = start + (goal - start) * (s / steps)
            c.changeConstraint(self._cid, target.tolist(), q, maxForce=self.config.hand_force)
            c.stepSimulation()

    def _set_friction(self, body_id: int) -> None:
        c, cfg = self.client, self.config
        info = c.getDynamicsInfo(int(body_id), -1)
        obj_lat, obj_spin = float(info[1]), float(info[7])
        lat = cfg.friction / obj_lat if obj_lat > 0 else cfg.friction
        spin = cfg.torsion / obj_spin if obj_spin > 0 else 0.0
        for j in self.FINGER_JOINTS:
            c.changeDynamics(self.body_id, j, lateralFriction=min(lat, 10.0), spinningFriction=min(spin, 10.0))

    # ------------------------------------------------------------------ the routine
    def try_grasp(self, R: np.ndarray, p: np.ndarray, body_id: int) -> bool:
        """Approach, close, lift: does the hand hold the object?

        Args:
            R: (3, 3) TCP-to-world rotation of the grasp (columns x, y jaw, z approach).
            p: (3,) TCP position of the grasp, world metres.
            body_id: the object (dynamic, under the world's gravity).

        Returns:
            True when the grasp pose was reached (TCP within ``reach_tol``), and after lifting ``lift_height``
            and holding, the object rose by ≥ ``min_rise`` · ``lift_height`` and touches both fingers.
        """
        c, cfg = self.client, self.config
        R = np.asarray(R, dtype=np.float64)
        p = np.asarray(p, dtype=np.float64)
        self._set_friction(body_id)
        q = _quat_from_matrix(R)
        pre = p - cfg.pregrasp_distance * R[:, 2]
        z0 = float(c.getBasePositionAndOrientation(int(body_id))[0][2])
        self.set_opening(0.08)
        self.place(R, pre)
        self._move(pre, p, q, cfg.approach_steps)
        for _ in range(12):
            c.stepSimulation()
        reached = float(np.linalg.norm(self.tcp_position() - p)) <= cfg.reach_tol
        if not reached:
            self._park()
            return False
        for j in self.FINGER_JOINTS:
            c.setJointMotorControl2(self.body_id, j, c.POSITION_CONTROL, targetPosition=0.0, force=cfg.grip_force,
                                    maxVelocity=0.2)
        for _ in range(cfg.close_steps):
            c.stepSimulation()
        top = p + np.array([0.0, 0.0, cfg.lift_height])
        self._move(p, top, q, cfg.lift_steps)
        for _ in range(cfg.hold_steps):
            c.stepSimulation()
        rise = float(c.getBasePositionAndOrientation(int(body_id))[0][2]) - z0
        left, right = self.finger_contacts(body_id)
        self._park()
        return bool(rise >= cfg.min_rise * cfg.lift_height and left > 0 and right > 0)

    def _park(self) -> None:
        self.place(np.eye(3), np.asarray(PARK_POSITION))
        self.set_opening(0.08)
