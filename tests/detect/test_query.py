"""select(detections, Query) on hand-made detections."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.detect import Detection, Query, select
from rtg.errors import ConfigError, DetectionFailed

K = np.array([[100.0, 0.0, 20.0], [0.0, 100.0, 15.0], [0.0, 0.0, 1.0]])


def _det(label, color, box, centroid, area_m2):
    mask = np.zeros((30, 40), dtype=bool)
    x0, y0, x1, y1 = box
    mask[y0:y1, x0:x1] = True
    return Detection(
        mask=mask,
        bbox=box,
        score=1.0,
        centroid_px=((x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2),
        centroid_cam=np.asarray(centroid, dtype=float),
        mean_rgb=None,
        color=color,
        area_px=int(mask.sum()),
        area_m2=area_m2,
        size_m=np.array([0.05, 0.04, 0.05]),
        height_m=0.05,
        label=label,
    )


@pytest.fixture()
def dets():
    return [
        _det(0, "red", (2, 2, 8, 8), (-0.10, -0.05, 0.70), 0.0030),
        _det(1, "blue", (15, 5, 25, 15), (0.00, 0.00, 0.60), 0.0050),
        _det(2, "red", (30, 10, 38, 28), (0.10, 0.05, 0.75), 0.0020),
    ]


def test_colour_then_largest_by_default(dets):
    assert select(dets, Query(color="red")).label == 0  # the larger of the two red ones
    assert select(dets, Query(color="BLUE")).label == 1
    assert select(dets, Query(color="red", smallest=True)).label == 2
    assert select(dets).label == 1


def test_largest_smallest_nearest(dets):
    assert select(dets, Query(largest=True)).label == 1
    assert select(dets, Query(smallest=True)).label == 2
    assert select(dets, Query(nearest=True)).label == 1  # |(0, 0, 0.6)| is the smallest distance
    assert select(dets, Query(nearest_to=(0.1, 0.05, 0.74))).label == 2
    assert select(dets, Query(color="red", nearest=True)).label == 0


def test_index_and_point(dets):
    assert select(dets, Query(index=-1)).label == 2
    assert select(dets, Query(color="red", index=1)).label == 2
    # a point whose projection falls inside detection 1's mask (u = 20, v = 10)
    p = np.array([0.0, -5 * 0.6 / 100.0, 0.6])
    assert select(dets, Query(point=tuple(p)), K=K).label == 1
    # without K: nearest centroid within tolerance
    assert select(dets, Query(point=(0.11, 0.05, 0.75))).label == 2
    with pytest.raises(DetectionFailed, match="tolerance"):
        select(dets, Query(point=(1.0, 1.0, 1.0)))
    with pytest.raises(DetectionFailed, match="out of range"):
        select(dets, Query(index=3))


def test_failures_say_why(dets):
    with pytest.raises(DetectionFailed, match="no object was detected"):
        select([], Query(color="red"))
    with pytest.raises(DetectionFailed, match="colours seen: blue, red"):
        select(dets, Query(color="green"))
    grey = [_det(0, None, (2, 2, 8, 8), (0, 0, 0.7), 0.001)]
    with pytest.raises(DetectionFailed, match="no colour"):
        select(grey, Query(color="red"))


def test_query_validation():
    with pytest.raises(ConfigError, match="at most one"):
        Query(largest=True, nearest=True)
    with pytest.raises(ConfigError, match="Query.color"):
        Query(color="mauve")
    with pytest.raises(ConfigError, match="Query.point"):
        Query(point=(1.0, 2.0))
    with pytest.raises(ConfigError, match="Query.index"):
        Query(index=1.5)
    assert Query(color="Red").color == "red"


def test_query_parse_is_the_one_grammar() -> None:
    from rtg.errors import ConfigError

    assert Query.parse("largest") == Query(largest=True)
    assert Query.parse("nearest") == Query(nearest=True)
    assert Query.parse("") == Query()
    assert Query.parse("color=Red") == Query(color="red") == Query.parse("red") == Query.parse(" RED ")
    assert Query.parse("color=blue,smallest") == Query(color="blue", smallest=True)
    with pytest.raises(ConfigError, match="largest, smallest"):
        Query.parse("largest,smallest")
    with pytest.raises(ConfigError, match="color"):
        Query.parse("color=mauve")
    with pytest.raises(ConfigError, match="biggest"):
        Query.parse("biggest")
    with pytest.raises(ConfigError, match="string"):
        Query.parse(3)  # type: ignore[arg-type]
