"""The wrench model of a grasp label: contacts, friction cones and the perturbations of the robust metric.

One frozen :class:`WrenchModel` holds every setting of :func:`rtg.grasp.evaluate_grasp` and its batched and
dataset forms; callers pass one object instead of a dozen keywords. Named presets give the settings each
part of rtg uses:

* ``"default"``: :class:`WrenchModel()` (8 cone edges, 3 × 3 rays per pad, 10 samples, patch normals);
* ``"dataset"``: what dataset generation labels with (:class:`rtg.grasp_net.GenerateConfig` overrides the
  samples, friction, rays and normal model with its own fields): 4 edges, 2 × 2 rays, 8 samples;
* ``"benchmark"``: the grasp-search benchmark's objective (crease normals, 3 × 3 rays; nominal ε only).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from rtg.errors import ConfigError
from rtg.grasp.contacts import CREASE_ANGLE
from rtg.grasp.types import NORMAL_MODELS, PANDA_MAX_WIDTH

__all__ = ["WrenchModel", "DEFAULT_TORSION_RADIUS"]

DEFAULT_TORSION_RADIUS: float = 0.005
"""Effective contact-patch radius for soft-finger torsional friction, metres (Panda pad ≈ 2 × 1.8 cm)."""


def _int_at_least(x: object, low: int) -> bool:
    return isinstance(x, int | np.integer) and not isinstance(x, bool) and x >= low


def _finite(x: object) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class WrenchModel:
    """Contact, friction-cone and perturbation settings of a grasp-quality label.

    Attributes:
        mu_mean: friction coefficient of the nominal metrics, and mean of the robust metric's friction
            distribution N(mu_mean, mu_std²) truncated to [0, 1]; ≥ 0.
        mu_std: standard deviation of that distribution, ≥ 0 (0: every sample uses ``mu_mean``).
        n_samples: perturbation samples of the robust metric, ≥ 1.
        trans_std: standard deviation of the gripper translation perturbation per axis, metres, ≥ 0.
        rot_std: standard deviation of the rotation-vector perturbation per axis (about the object's centre of
            mass), radians, ≥ 0.
        torque_scale: factor on torques, 1/metres; None: 1 / the body's characteristic length.
        open_width: jaw opening before closing, metres, in (0, PANDA_MAX_WIDTH].
        n_edges: friction-cone edges per contact, ≥ 3 (4 makes each hull about 5× cheaper than 8, but its
            inscribed cone, half angle atan(μ cos 45°), rejects contacts that 8 edges accept).
        soft_fingers: add the ± torsional-friction wrenches about each contact normal.
        torsion_radius: effective contact-patch radius of the torsional friction, metres, ≥ 0.
        pad_rays: rays per finger-pad side (pad_rays² rays per finger), ≥ 1; ray casts against convex meshes
            cost ≈ 20 µs each.
        normal_model: contact normals, ``"patch"``, ``"pad"`` or ``"crease"`` (:mod:`rtg.grasp.contacts`).
        crease_angle: the ``"crease"`` model's threshold on the touched face's lean, degrees in (0, 90).
    """

    mu_mean: float = 0.5
    mu_std: float = 0.1
    n_samples: int = 10
    trans_std: float = 0.0025
    rot_std: float = math.radians(3.0)
    torque_scale: float | None = None
    open_width: float = PANDA_MAX_WIDTH
    n_edges: int = 8
    soft_fingers: bool = True
    torsion_radius: float = DEFAULT_TORSION_RADIUS
    pad_rays: int = 3
    normal_model: str = "patch"
    crease_angle: float = CREASE_ANGLE

    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {
        "default": {},
        "dataset": {"n_samples": 8, "n_edges": 4, "pad_rays": 2},
        "benchmark": {"normal_model": "crease", "pad_rays": 3},
    }
    """Named presets: the fields that differ from the defaults."""

    def __post_init__(self) -> None:
        for name in ("mu_mean", "mu_std", "trans_std", "rot_std", "torsion_radius"):
            v = getattr(self, name)
            if not (_finite(v) and v >= 0):
                raise ConfigError(f"WrenchModel.{name}: expected a finite value >= 0, found {v!r}")
        for name, low in (("n_samples", 1), ("n_edges", 3), ("pad_rays", 1)):
            v = getattr(self, name)
            if not _int_at_least(v, low):
                raise ConfigError(f"WrenchModel.{name}: expected an integer >= {low}, found {v!r}")
        ts = self.torque_scale
        if ts is not None and not (_finite(ts) and ts > 0):
            raise ConfigError(f"WrenchModel.torque_scale: expected None or > 0 (1/metres), found {ts!r}")
        w = self.open_width
        if not (_finite(w) and 0.0 < w <= PANDA_MAX_WIDTH):
            raise ConfigError(f"WrenchModel.open_width: expected a value in (0, {PANDA_MAX_WIDTH}] m, found {w!r}")
        if not isinstance(self.soft_fingers, bool):
            raise ConfigError(f"WrenchModel.soft_fingers: expected a bool, found {self.soft_fingers!r}")
        if self.normal_model not in NORMAL_MODELS:
            raise ConfigError(f"WrenchModel.normal_model: expected one of {NORMAL_MODELS}, found {self.normal_model!r}")
        if not (_finite(self.crease_angle) and 0.0 < self.crease_angle < 90.0):
            raise ConfigError(f"WrenchModel.crease_angle: expected degrees in (0, 90), found {self.crease_angle!r}")

    @classmethod
    def preset(cls, name: str, **changes: Any) -> WrenchModel:
        """The named preset (:attr:`PRESETS`), with ``changes`` applied on top.

        Raises:
            ConfigError: an unknown preset name or a bad field value.
        """
        if name not in cls.PRESETS:
            raise ConfigError(f"WrenchModel.preset: expected one of {sorted(cls.PRESETS)}, found {name!r}")
        return cls(**{**cls.PRESETS[name], **changes})

    def replace(self, **changes: Any) -> WrenchModel:
        """A copy with ``changes`` (validated)."""
        return dataclasses.replace(self, **changes)

    def cone_kwargs(self) -> dict[str, Any]:
        """The keywords of :func:`rtg.grasp.quality.ferrari_canny` besides the friction coefficient."""
        return {"n_edges": self.n_edges, "soft_fingers": self.soft_fingers, "torsion_radius": self.torsion_radius}

    def contact_kwargs(self) -> dict[str, Any]:
        """The keywords of :func:`rtg.grasp.contacts.find_contacts_batch` this model sets."""
        return {"open_width": self.open_width, "pad_rays": self.pad_rays, "normal_model": self.normal_model,
                "crease_angle": self.crease_angle}
