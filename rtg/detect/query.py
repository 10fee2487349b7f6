"""Choosing the preferred object among the detections."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rtg.detect.types import Detection
from rtg.errors import ConfigError, DetectionFailed

__all__ = ["Query", "select", "QUERY_WORDS"]

#: The pickers :meth:`Query.parse` accepts as words.
QUERY_WORDS = ("largest", "smallest", "nearest")


@dataclass(frozen=True)
class Query:
    """Which object is wanted.

    ``color`` filters; at most one of ``largest``, ``smallest``, ``nearest`` (or ``nearest_to``), ``index`` and
    ``point`` then picks among the remaining detections. ``Query(color="red")`` alone picks the largest red
    detection; ``Query()`` picks the largest detection.

    Attributes:
        color: colour name (one of :data:`rtg.colors.COLOR_NAMES`), or None for any colour.
        largest: the detection with the largest visible metric area (``Detection.area_m2``).
        smallest: the one with the smallest visible metric area.
        nearest: the one whose 3-D centroid is nearest to the camera centre, or to ``nearest_to`` if given.
        nearest_to: (3,) point, camera frame, metres (e.g. the robot's gripper); implies ``nearest``.
        index: position in the list (``discover`` sorts left to right in the image), negative from the end.
        point: (3,) point, camera frame, metres: the detection whose mask contains its projection (else the
            one whose 3-D centroid is nearest, within ``point_tolerance_m``).
        point_tolerance_m: see ``point``.
    """

    color: str | None = None
    largest: bool = False
    smallest: bool = False
    nearest: bool = False
    nearest_to: tuple[float, float, float] | None = None
    index: int | None = None
    point: tuple[float, float, float] | None = None
    point_tolerance_m: float = 0.03

    def __post_init__(self) -> None:
        if self.color is not None:
            from rtg.colors import COLOR_NAMES

            if not isinstance(self.color, str) or self.color.lower() not in COLOR_NAMES:
                raise ConfigError(f"Query.color: expected None or one of {COLOR_NAMES}, found {self.color!r}")
            object.__setattr__(self, "color", self.color.lower())
        for name in ("largest", "smallest", "nearest"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"Query.{name}: expected a bool, found {getattr(self, name)!r}")
        for name in ("nearest_to", "point"):
            v = getattr(self, name)
            if v is not None:
                arr = np.asarray(v, dtype=float)
                if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                    raise ConfigError(f"Query.{name}: expected a finite (3,) point in the camera frame, found {v!r}")
                object.__setattr__(self, name, tuple(float(x) for x in arr))
        if self.index is not None and (not isinstance(self.index, (int, np.integer)) or isinstance(self.index, bool)):
            raise ConfigError(f"Query.index: expected None or an int, found {self.index!r}")
        if not self.point_tolerance_m > 0:
            raise ConfigError(f"Query.point_tolerance_m: expected > 0 metres, found {self.point_tolerance_m!r}")
        pickers = [
            self.largest,
            self.smallest,
            self.nearest or self.nearest_to is not None,
            self.index is not None,
            self.point is not None,
        ]
        if sum(pickers) > 1:
            raise ConfigError(
                "Query: expected at most one of largest, smallest, nearest/nearest_to, index, point; "
                f"found {self!r}"
            )

    @classmethod
    def parse(cls, text: str, *, name: str = "query") -> Query:
        """The one query grammar of rtg (``rtg plan --query``, ``rtg episodes --query``, the environment).

        Comma-separated parts, case-insensitive: ``largest`` | ``smallest`` | ``nearest`` | ``color=NAME`` | a
        bare colour ``NAME`` (one of :data:`rtg.colors.COLOR_NAMES`); e.g. ``"color=red,smallest"``,
        ``"red"``, ``"largest"``. An empty string is ``Query()`` (the largest object). ``name`` is what error
        messages call the text (the CLI passes its option, ``--query``).

        Raises:
            ConfigError: an unknown word or colour, or two pickers at once.
        """
        from rtg.colors import COLOR_NAMES

        if not isinstance(text, str):
            raise ConfigError(f"{name}: expected a string such as 'color=red,smallest', found {type(text).__name__}")
        kw: dict[str, object] = {}
        for part in (p.strip().lower() for p in text.split(",") if p.strip()):
            colour = part.split("=", 1)[1].strip() if part.startswith("color=") else part
            if part in QUERY_WORDS:
                kw[part] = True
            elif colour in COLOR_NAMES and "color" not in kw:
                kw["color"] = colour
            else:
                raise ConfigError(f"{name}: expected comma-separated parts from {', '.join(QUERY_WORDS)}, "
                                  f"color=NAME (NAME one of {', '.join(COLOR_NAMES)}); found {part!r} in {text!r}")
        try:
            return cls(**kw)  # type: ignore[arg-type]
        except ConfigError as exc:
            raise ConfigError(f"{name} {text!r}: {exc}") from None

    def describe(self) -> str:
        """A short human-readable description, e.g. ``"the largest red object"``."""
        what = f"{self.color} object" if self.color else "object"
        if self.largest:
            return f"the largest {what}"
        if self.smallest:
            return f"the smallest {what}"
        if self.nearest_to is not None:
            return f"the {what} nearest to {self.nearest_to}"
        if self.nearest:
            return f"the {what} nearest to the camera"
        if self.index is not None:
            return f"{what} number {self.index} (left to right)"
        if self.point is not None:
            return f"the {what} at {self.point}"
        return f"the {what}" if self.color else "the largest object"


def _project(point: np.ndarray, K: np.ndarray | None, shape: tuple[int, int]) -> tuple[int, int] | None:
    if K is None or point[2] <= 0:
        return None
    u = K[0, 0] * point[0] / point[2] + K[0, 2]
    v = K[1, 1] * point[1] / point[2] + K[1, 2]
    ui, vi = int(round(u)), int(round(v))
    if 0 <= vi < shape[0] and 0 <= ui < shape[1]:
        return ui, vi
    return None


def select(detections: Sequence[Detection], query: Query | None = None, *, K: np.ndarray | None = None) -> Detection:
    """Pick the detection ``query`` asks for.

    Args:
        detections: what :meth:`GrabCutDiscovery.discover` returned.
        query: the wanted object; None means ``Query()`` (the largest).
        K: (3, 3) intrinsics, needed only for ``Query(point=...)`` to test mask membership (without it the
            nearest 3-D centroid within ``point_tolerance_m`` is taken).

    Returns:
        The chosen detection.

    Raises:
        DetectionFailed: nothing was detected; no detection has the colour asked for (the message lists the
            colours seen); colour asked of depth-only detections; index out of range; no detection at the point.
    """
    q = query if query is not None else Query()
    if not isinstance(q, Query):
        raise ConfigError(f"select: query must be a Query, found {type(q).__name__}")
    dets = list(detections)
    if not dets:
        raise DetectionFailed(f"cannot find {q.describe()}: no object was detected on the table")
    cands = dets
    if q.color is not None:
        seen = [d.color for d in dets]
        if all(c is None for c in seen):
            raise DetectionFailed(
                f"cannot find {q.describe()}: the detections have no colour (depth-only image); "
                f"{len(dets)} object(s) seen"
            )
        cands = [d for d in dets if d.color == q.color]
        if not cands:
            names = ", ".join(sorted({c for c in seen if c is not None}))
            raise DetectionFailed(f"cannot find {q.describe()}: no {q.color} object; colours seen: {names}")
    if q.index is not None:
        n = len(cands)
        if not -n <= q.index < n:
            raise DetectionFailed(f"cannot find {q.describe()}: index {q.index} out of range, {n} candidate(s)")
        return cands[q.index]
    metric = all(np.isfinite(d.area_m2) for d in cands)

    def area(d: Detection) -> float:
        return d.area_m2 if metric else float(d.area_px)

    if q.smallest:
        return min(cands, key=lambda d: (area(d), d.label))
    if q.nearest or q.nearest_to is not None:
        ref = np.zeros(3) if q.nearest_to is None else np.asarray(q.nearest_to)
        usable = [d for d in cands if np.all(np.isfinite(d.centroid_cam))]
        if not usable:
            raise DetectionFailed(f"cannot find {q.describe()}: no candidate has a valid 3-D centroid")
        return min(usable, key=lambda d: (float(np.linalg.norm(d.centroid_cam - ref)), d.label))
    if q.point is not None:
        p = np.asarray(q.point)
        uv = _project(p, K, cands[0].mask.shape)
        if uv is not None:
            inside = [d for d in cands if d.mask[uv[1], uv[0]]]
            if inside:
                return inside[0]
        finite = [d for d in cands if np.all(np.isfinite(d.centroid_cam))]
        dist = [(float(np.linalg.norm(d.centroid_cam - p)), d.label, d) for d in finite]
        if dist:
            best = min(dist, key=lambda t: (t[0], t[1]))
            if best[0] <= q.point_tolerance_m:
                return best[2]
            raise DetectionFailed(
                f"cannot find {q.describe()}: the nearest candidate centroid is {best[0]:.3f} m away "
                f"(tolerance {q.point_tolerance_m} m)"
            )
        raise DetectionFailed(f"cannot find {q.describe()}: no candidate has a valid 3-D centroid")
    return max(cands, key=lambda d: (area(d), -d.label))
