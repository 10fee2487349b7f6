"""Plan on one image, or on files, in one call: :func:`plan` and :func:`plan_files` (what ``rtg plan`` runs).

Both build a :class:`rtg.planning.Planner` (the model is loaded once per checkpoint file and cached) and call
:meth:`~rtg.planning.Planner.plan`; they add nothing to the planning itself.

```python
import rtg
result = rtg.plan(depth, K, color=rgb, query=Query(color="red"), search="ucb", budget=50, rng=0)
```
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rtg.detect.query import Query
from rtg.errors import ConfigError
from rtg.planning.planner import Planner, PlannerConfig, PlanResult

__all__ = ["plan", "plan_files", "load_inputs", "LoadedImages"]


def plan(
    depth: np.ndarray,
    K: np.ndarray,
    color: np.ndarray | None = None,
    *,
    query: Query | None = None,
    search: str | None = None,
    budget: int | None = None,
    model: Any = None,
    rng: np.random.Generator | int | None = 0,
    config: PlannerConfig | None = None,
    **search_kwargs: Any,
) -> PlanResult:
    """:meth:`Planner.plan` with a planner built for this call.

    Args:
        depth, K, color, query, rng, **search_kwargs: as :meth:`rtg.planning.Planner.plan`.
        search: overrides ``config.search`` when given.
        budget: overrides ``config.budget`` when given.
        model: a loaded ``QualityModel`` or a checkpoint path; None: ``config.model`` (or the shipped one).
        config: :class:`PlannerConfig` (None: its defaults).

    Returns:
        :class:`PlanResult`.
    """
    cfg = config if config is not None else PlannerConfig()
    if not isinstance(cfg, PlannerConfig):
        raise ConfigError(f"config: expected a PlannerConfig, found {type(cfg).__name__}")
    changes: dict[str, Any] = {}
    if search is not None:
        changes["search"] = search
    if budget is not None:
        changes["budget"] = budget
    if isinstance(model, (str, os.PathLike)):
        changes["model"], model = os.fspath(model), None
    if changes:
        cfg = dataclasses.replace(cfg, **changes)
    return Planner(cfg, model=model).plan(depth, K, color, query=query, rng=rng, **search_kwargs)


@dataclass(frozen=True, eq=False)
class LoadedImages:
    """Images and intrinsics read by :func:`load_inputs`.

    Attributes:
        depth: (H, W) float32 metres, NaN where missing.
        color: (H, W, 3) uint8 RGB or None.
        K: (3, 3) float64 intrinsics checked against the depth image's size.
        seconds: time spent reading.
    """

    depth: np.ndarray
    color: np.ndarray | None
    K: np.ndarray
    seconds: float = field(default=0.0)


def load_inputs(depth_path: str | os.PathLike[str], intrinsics: str | os.PathLike[str],
                color_path: str | os.PathLike[str] | None = None, *, depth_scale: float = 0.001) -> LoadedImages:
    """Read the depth image, optional colour image and intrinsics, and check them against each other.

    Args:
        depth_path: ``.npy`` metres or 16-bit PNG (units of ``depth_scale``).
        intrinsics: JSON / ``.intr`` file or ``"fx,fy,cx,cy"``.
        color_path: colour image or None.
        depth_scale: metres per unit of an integer depth image (0.001: millimetres).

    Raises:
        InputError: unreadable files, sizes that do not match, intrinsics of another image size.
    """
    from rtg.planning.io import check_intrinsics_for_image, load_color, load_depth, load_intrinsics

    t = time.perf_counter()
    depth = load_depth(depth_path, depth_scale=depth_scale)
    intr = load_intrinsics(intrinsics)
    K = check_intrinsics_for_image(intr, depth.shape, f"depth image {depth_path}")
    color = None if color_path is None else load_color(color_path, depth.shape)
    return LoadedImages(depth, color, K, time.perf_counter() - t)


def plan_files(depth_path: str | os.PathLike[str], intrinsics: str | os.PathLike[str],
               color_path: str | os.PathLike[str] | None = None, *, depth_scale: float = 0.001,
               **kwargs: Any) -> tuple[PlanResult, LoadedImages]:
    """:func:`plan` on files (what ``rtg plan`` runs); ``timings["load"]`` holds the reading time.

    Args:
        depth_path: ``.npy`` metres or 16-bit PNG (units of ``depth_scale``).
        intrinsics: JSON / ``.intr`` file or ``"fx,fy,cx,cy"``.
        color_path: colour image or None.
        depth_scale: metres per unit of an integer depth image.
        **kwargs: passed to :func:`plan` (query, search, budget, model, rng, config).

    Returns:
        The plan (timings include ``load``, and ``total`` counts it) and the loaded inputs.
    """
    images = load_inputs(depth_path, intrinsics, color_path, depth_scale=depth_scale)
    res = plan(images.depth, images.K, images.color, **kwargs)
    timings = {"load": images.seconds, **res.timings}
    timings["total"] = res.timings["total"] + images.seconds
    return dataclasses.replace(res, timings=timings), images
