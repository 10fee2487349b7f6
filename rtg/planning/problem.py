"""What the planner's first half hands on: the located target (:class:`Located`) and the grasp search's inputs
(:class:`SearchProblem`), both built by :class:`rtg.planning.Planner`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rtg.detect.geometry import Plane
from rtg.detect.table import TableEstimate
from rtg.detect.types import Detection
from rtg.planning.scoring import make_quality_fn

__all__ = ["Located", "SearchProblem"]


@dataclass(frozen=True, eq=False)
class Located:
    """What :meth:`Planner.locate` found: the objects and the queried one.

    Attributes:
        detections: every object discovered, left to right.
        target: the selected detection; None when discovery failed or nothing matched the query.
        reason: why there is no target (None when there is one).
        query: the query's description.
        timings: seconds per stage run: ``validate``, ``discover``, ``select``.
        table: the supporting table (:class:`rtg.detect.TableEstimate`: plane, inlier mask, extent, hull);
            None when it was not found.
    """

    detections: list[Detection]
    target: Detection | None
    reason: str | None
    query: str
    timings: dict[str, float] = field(default_factory=dict)
    table: TableEstimate | None = None

    @property
    def plane(self) -> Plane | None:
        """The supporting table's plane in the camera frame (None when no table was found)."""
        return None if self.table is None else self.table.plane


@dataclass(frozen=True, eq=False)
class SearchProblem:
    """What :meth:`Planner.plan` hands its grasp search (:meth:`Planner.search_problem`): the view's depth and
    the target's mask in it, and the GQ-CNN on that depth with the view's crop.

    Attributes:
        reason: why there is no search (None when there is one; then ``mask`` has a pixel).
        located: what discovery and selection found (the detections, the target, the table).
        depth: (H', W') float depth of the view the search runs in, metres (the input image in the camera view).
        mask: (H', W') bool, the target's pixels (or the search region) in that view; None without a target.
        view: ``"camera"`` or ``"top_down"``.
        view_K: (3, 3) intrinsics of the view, pixels.
        T_camera_view: (4, 4) transform from the view's camera frame to the input camera's frame.
        crop_size: the network's full-resolution crop side in the view, pixels.
        K: (3, 3) float64 intrinsics of the input image, pixels.
        camera_crop_size: the crop side for the input camera, pixels.
        camera_tilt_deg: angle between the optical axis and the table's normal, degrees (None without a table).
        query: the query's description.
        rng: the generator the search draws from (after discovery drew from it).
        where: the searched region's name in messages.
        model: the GQ-CNN.
        torch_threads: torch CPU threads of each network call (:func:`rtg.planning.scoring.make_quality_fn`).
    """

    reason: str | None
    located: Located
    depth: np.ndarray
    mask: np.ndarray | None
    view: str
    view_K: np.ndarray
    T_camera_view: np.ndarray
    crop_size: int
    K: np.ndarray
    camera_crop_size: int
    camera_tilt_deg: float | None
    query: str
    rng: np.random.Generator
    where: str
    model: Any
    torch_threads: int | None = 1

    @property
    def ok(self) -> bool:
        """Whether there is a search to run."""
        return self.reason is None

    def quality_fn(self) -> Any:
        """The batched quality function the search maximises: ``(N, 4) [u, v, z, θ] -> (N,)`` success
        probabilities on the view's depth (:func:`rtg.planning.scoring.make_quality_fn`)."""
        return make_quality_fn(self.model, self.depth, self.crop_size, torch_threads=self.torch_threads)
