"""rtg: robotic reach-to-grasp learning on a laptop CPU.

Stages (see ``docs/architecture.md``): :mod:`rtg.sim` (PyBullet world), :mod:`rtg.detect` (GrabCut object discovery),
:mod:`rtg.grasp` (grasp geometry and wrench-space metrics), :mod:`rtg.grasp_net` (GQ-CNN and its dataset),
:mod:`rtg.bo_search` (Bayesian grasp search), :mod:`rtg.trajectory` (impedance DMP + iLQR),
:mod:`rtg.pipeline` (episodes). Importing :mod:`rtg` is cheap: submodules load on first use.
"""

from __future__ import annotations

from rtg.errors import RtgError

__version__ = "0.1.0"

__all__ = ["RtgError", "__version__", "plan"]


def __getattr__(name: str):
    if name == "plan":  # rtg.plan(depth, K, ...): the grasp planner on a user's own image (lazy import)
        from rtg.planning import plan

        return plan
    raise AttributeError(f"module 'rtg' has no attribute {name!r}")


def _register() -> None:
    try:
        from rtg.envs import register_envs

        register_envs()
    except ImportError:  # gymnasium missing: the environment is simply not registered
        pass


_register()
