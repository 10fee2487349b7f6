"""Plan a grasp on a user's own depth image (any pinhole camera): files → objects → GQ-CNN grasp → 6-D pose.

```python
from rtg.planning import plan, load_depth, load_intrinsics
result = plan(depth, K, color=None, query=Query(color="red"), search="ucb", budget=50, rng=0)
```

The network's crop is scaled with the camera's focal length (see :mod:`rtg.planning.plan`).
"""

from __future__ import annotations

from rtg.planning.io import Intrinsics, check_intrinsics_for_image, load_color, load_depth, load_intrinsics
from rtg.planning.plan import LoadedImages, load_inputs, plan, plan_files
from rtg.planning.planner import Located, Planner, PlannerConfig, PlanResult, SearchProblem
from rtg.planning.scoring import crop_size_for, make_quality_fn, resolve_model

__all__ = [
    "plan",
    "plan_files",
    "load_inputs",
    "LoadedImages",
    "Planner",
    "PlannerConfig",
    "PlanResult",
    "Located",
    "SearchProblem",
    "crop_size_for",
    "make_quality_fn",
    "resolve_model",
    "Intrinsics",
    "load_depth",
    "load_color",
    "load_intrinsics",
    "check_intrinsics_for_image",
    "draw_plan",
    "save_plan_image",
    "false_color_depth",
]


def __getattr__(name: str) -> object:
    if name in ("draw_plan", "save_plan_image", "false_color_depth"):
        from rtg.planning import draw

        return getattr(draw, name)
    raise AttributeError(f"module 'rtg.planning' has no attribute {name!r}")
