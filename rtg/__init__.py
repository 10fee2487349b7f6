"""rtg: robotic reach-to-grasp learning on a laptop CPU.

Stages (see ``DESIGN.md``): :mod:`rtg.sim` (PyBullet world), :mod:`rtg.detect` (GrabCut object discovery),
:mod:`rtg.grasp` (grasp geometry and wrench-space metrics), :mod:`rtg.grasp_net` (GQ-CNN and its dataset),
:mod:`rtg.bo_search` (Bayesian grasp search), :mod:`rtg.trajectory` (impedance DMP + iLQR),
:mod:`rtg.pipeline` (episodes). Importing :mod:`rtg` is cheap: submodules load on first use.
"""

from __future__ import annotations

from rtg.errors import RtgError

__version__ = "0.1.0"

__all__ = ["RtgError", "__version__"]
