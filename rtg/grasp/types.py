"""Grasp types shared by every stage: the image grasp and the 6-D gripper pose of the Panda hand.

Conventions (``docs/architecture.md``): metres, radians; camera frame OpenCV (x right, y down, z forward); quaternions
(x, y, z, w) as PyBullet. The gripper frame is the Panda TCP frame (``panda_grasptarget``, link 11):
+z is the approach direction (out of the palm towards the fingertips), +y the jaw axis along which the
fingers close, +x = y × z the finger-pad width direction.

Panda hand geometry used by the contact and collision models (approximate, from ``franka_panda/panda.urdf``
and the Franka hand data sheet), all in the TCP frame:

* the fingertips end :data:`FINGER_TIP_Z` beyond the TCP along +z;
* each finger is a box :data:`FINGER_WIDTH` wide along x, :data:`FINGER_THICKNESS` thick along y and
  :data:`FINGER_LENGTH` long along z; its inner face lies at y = ±width/2;
* the rubber pad covers the last :data:`FINGER_PAD_DEPTH` of the finger along z;
* the palm is a box :data:`PALM_SIZE` (x, y, z) whose lower face is where the fingers start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rtg.errors import InputError

__all__ = [
    "NORMAL_MODELS",
    "DEPTH_OFFSET_RANGE",
    "PANDA_MAX_WIDTH",
    "FINGER_WIDTH",
    "FINGER_PAD_DEPTH",
    "FINGER_THICKNESS",
    "FINGER_LENGTH",
    "FINGER_TIP_Z",
    "PALM_SIZE",
    "ImageGrasp",
    "GripperPose",
    "wrap_angle",
]

NORMAL_MODELS: tuple[str, ...] = ("patch", "pad", "crease")
"""Contact-normal models of the jaw contacts (:mod:`rtg.grasp.contacts`): ``"patch"`` (the surface normal where
the pad's rays land), ``"pad"`` (a flat pad touching an edge, tip or tangent point inside it pushes along its
own normal) and ``"crease"`` (``"pad"`` at edges and tips only, ``"patch"`` on smooth and flat surfaces)."""

DEPTH_OFFSET_RANGE: tuple[float, float] = (0.005, 0.05)
"""(min, max) gripper depth below the object's top surface at the grasp centre, metres: Dex-Net 2.0's range, the
default of the antipodal sampler, the grasp search and dataset generation."""

PANDA_MAX_WIDTH: float = 0.08
"""Maximum opening of the Panda parallel-jaw gripper, metres (two fingers of 0–0.04 m each)."""

FINGER_WIDTH: float = 0.02
"""Width of a Panda finger pad along the TCP x axis, metres (≈ 2 cm)."""

FINGER_PAD_DEPTH: float = 0.018
"""Extent of the Panda finger pad along the approach (TCP z) axis, metres (≈ 1.8 cm)."""

FINGER_THICKNESS: float = 0.012
"""Thickness of a Panda finger along the jaw (TCP y) axis, metres (approximate)."""

FINGER_LENGTH: float = 0.054
"""Length of a Panda finger along the approach (TCP z) axis, metres."""

FINGER_TIP_Z: float = 0.0074
"""How far the fingertips reach beyond the TCP along +z, metres (finger base 0.0584 m + 0.054 m vs TCP 0.105 m)."""

PALM_SIZE: tuple[float, float, float] = (0.063, 0.204, 0.058)
"""Panda hand (palm) box size along TCP (x, y, z), metres; it spans z ∈ [base − 0.058, base] with the fingers'
base at z = FINGER_TIP_Z − FINGER_LENGTH."""


def wrap_angle(theta: float | np.ndarray) -> float | np.ndarray:
    """Wrap a jaw-axis angle to [−π/2, π/2) (a parallel-jaw grasp is symmetric under θ + π).

    Args:
        theta: angle(s) in radians, any shape.

    Returns:
        The equivalent angle(s) in [−π/2, π/2), same shape (a float for a scalar input).
    """
    wrapped = np.mod(np.asarray(theta, dtype=np.float64) + np.pi / 2, np.pi) - np.pi / 2
    # np.mod can return π for inputs a hair below a multiple of π; fold that back into the range.
    wrapped = np.where(wrapped >= np.pi / 2, wrapped - np.pi, wrapped)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


def _finite_vector(name: str, value: object, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise InputError(f"{name}: expected shape ({size},), found {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite values, found {arr.tolist()}")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class ImageGrasp:
    """A parallel-jaw grasp in image coordinates (Dex-Net 2.0 convention).

    Attributes:
        u: grasp centre pixel column (x), pixels; pixel centres are at integer coordinates.
        v: grasp centre pixel row (y), pixels.
        z: gripper depth, metres along the optical axis (camera z) of the TCP point, > 0.
        theta: angle of the jaw axis in the image, radians, measured from the +u axis towards +v
            (clockwise as displayed, since v points down). Wrapped to [−π/2, π/2) on construction.
    """

    u: float
    v: float
    z: float
    theta: float

    def __post_init__(self) -> None:
        for name in ("u", "v", "z", "theta"):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError) as exc:
                raise InputError(f"ImageGrasp.{name}: expected a real number, found {value!r}") from exc
            if not math.isfinite(value):
                raise InputError(f"ImageGrasp.{name}: expected a finite number, found {value}")
            object.__setattr__(self, name, value)
        if self.z <= 0.0:
            raise InputError(f"ImageGrasp.z: expected a depth > 0 m in front of the camera, found {self.z}")
        object.__setattr__(self, "theta", float(wrap_angle(self.theta)))

    def to_array(self) -> np.ndarray:
        """(4,) float64 ``[u, v, z, theta]``."""
        return np.array([self.u, self.v, self.z, self.theta], dtype=np.float64)

    @classmethod
    def from_array(cls, g: np.ndarray | list[float] | tuple[float, ...]) -> ImageGrasp:
        """Build from a (4,) array ``[u px, v px, z m, theta rad]`` (theta is wrapped)."""
        arr = np.asarray(g, dtype=np.float64)
        if arr.shape != (4,):
            raise InputError(f"image grasp: expected shape (4,) [u, v, z, theta], found {arr.shape}")
        return cls(float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3]))


@dataclass(frozen=True, eq=False)
class GripperPose:
    """A 6-D pose of the Panda TCP with the gripper opening.

    Attributes:
        position: (3,) float64 TCP position, metres, in ``frame``.
        quaternion: (4,) float64 orientation (x, y, z, w) of the TCP frame in ``frame``; normalised on
            construction. TCP frame: +z approach, +y jaw (closing) axis, +x = y × z.
        frame: ``"world"`` or ``"camera"`` (OpenCV camera frame).
        width: gripper opening, metres, in (0, PANDA_MAX_WIDTH].

    The arrays are read-only copies. Two poses compare with :meth:`allclose`, not ``==``.
    """

    position: np.ndarray
    quaternion: np.ndarray
    frame: str = "world"
    width: float = PANDA_MAX_WIDTH

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _finite_vector("GripperPose.position", self.position, 3))
        quat = np.asarray(self.quaternion, dtype=np.float64)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)):
            raise InputError(f"GripperPose.quaternion: expected 4 finite values (x, y, z, w), found {quat!r}")
        norm = float(np.linalg.norm(quat))
        if norm < 1e-9:
            raise InputError(f"GripperPose.quaternion: expected a non-zero quaternion, found {quat.tolist()}")
        quat = quat / norm
        quat.setflags(write=False)
        object.__setattr__(self, "quaternion", quat)
        if self.frame not in ("world", "camera"):
            raise InputError(f"GripperPose.frame: expected 'world' or 'camera', found {self.frame!r}")
        width = float(self.width)
        if not (0.0 < width <= PANDA_MAX_WIDTH + 1e-12):
            raise InputError(f"GripperPose.width: expected a value in (0, {PANDA_MAX_WIDTH}] m, found {width}")
        object.__setattr__(self, "width", width)

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) float64 rotation matrix; columns are the TCP x, y (jaw) and z (approach) axes in ``frame``."""
        return Rotation.from_quat(self.quaternion).as_matrix()

    @property
    def transform(self) -> np.ndarray:
        """(4, 4) float64 homogeneous TCP-to-``frame`` transform."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position
        return T

    @property
    def approach(self) -> np.ndarray:
        """(3,) unit approach direction (TCP +z) in ``frame``."""
        return self.rotation[:, 2]

    @property
    def jaw_axis(self) -> np.ndarray:
        """(3,) unit jaw (closing) axis (TCP +y) in ``frame``."""
        return self.rotation[:, 1]

    @classmethod
    def from_transform(cls, T: np.ndarray, frame: str = "world", width: float = PANDA_MAX_WIDTH) -> GripperPose:
        """Build from a (4, 4) TCP-to-frame transform whose upper-left block is a rotation."""
        T = np.asarray(T, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InputError(f"transform: expected a finite (4, 4) array, found shape {T.shape}")
        R = T[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise InputError("transform: expected a proper rotation in T[:3, :3], found a non-orthonormal block")
        quat = Rotation.from_matrix(R).as_quat()
        return cls(T[:3, 3].copy(), quat, frame=frame, width=width)

    def transformed(self, T: np.ndarray, frame: str) -> GripperPose:
        """This pose expressed in another frame: ``T`` (4, 4) maps the current frame to ``frame``."""
        T = np.asarray(T, dtype=np.float64)
        return GripperPose.from_transform(T @ self.transform, frame=frame, width=self.width)

    def allclose(self, other: GripperPose, atol: float = 1e-9) -> bool:
        """Whether two poses agree in frame, width, position and rotation (q and −q are the same)."""
        return (
            self.frame == other.frame
            and abs(self.width - other.width) <= atol
            and bool(np.allclose(self.position, other.position, atol=atol))
            and bool(np.allclose(self.rotation, other.rotation, atol=atol))
        )
