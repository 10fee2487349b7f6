"""Property-based tests: no depth image of any size or content makes discovery raise anything but an RtgError.

Random depth images: tilted planes, several planes (a table over a floor, a wall), boxes standing on them,
holes (0 / NaN / inf) in patches and along edges, flying pixels, quantisation, noise growing with distance,
all zero, constant, tiny and odd sizes; with and without a colour image. ``run`` must return a result (a
reason when there is no table or no object); ``discover`` may raise only :class:`rtg.errors.RtgError`
subclasses with a message.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rtg.detect import DiscoveryConfig, GrabCutDiscovery
from rtg.errors import RtgError

_SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _K(w: int, h: int, f: float) -> np.ndarray:
    return np.array([[f, 0.0, (w - 1) / 2], [0.0, f, (h - 1) / 2], [0.0, 0.0, 1.0]])


def _plane_depth(w: int, h: int, K: np.ndarray, normal: np.ndarray, dist: float) -> np.ndarray:
    """Depth of the plane n · p = -dist seen through K (inf where the ray misses it)."""
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, dtype=float)], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -dist / (rays @ normal)
    return np.where(t > 0, t, np.inf)


@st.composite
def scenes(draw: st.DrawFn) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
    w = draw(st.integers(8, 96))
    h = draw(st.integers(8, 72))
    f = draw(st.floats(0.5, 1.5)) * w
    K = _K(w, h, f)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["planes", "zero", "constant", "noise", "nan"]))
    if kind == "zero":
        depth = np.zeros((h, w))
    elif kind == "constant":
        depth = np.full((h, w), draw(st.floats(0.05, 6.0)))
    elif kind == "noise":
        depth = rng.uniform(0.1, 4.0, size=(h, w))
    elif kind == "nan":
        depth = np.full((h, w), np.nan)
    else:
        depth = np.full((h, w), np.inf)
        for _ in range(draw(st.integers(1, 3))):
            tilt = np.radians(draw(st.floats(0.0, 85.0)))
            az = np.radians(draw(st.floats(0.0, 360.0)))
            n = np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
            depth = np.minimum(depth, _plane_depth(w, h, K, n, draw(st.floats(0.2, 3.0))))
        for _ in range(draw(st.integers(0, 4))):  # boxes: nearer rectangles
            x0, y0 = int(rng.integers(0, w)), int(rng.integers(0, h))
            x1, y1 = x0 + int(rng.integers(1, max(2, w // 2))), y0 + int(rng.integers(1, max(2, h // 2)))
            depth[y0:y1, x0:x1] -= draw(st.floats(0.005, 0.3))
        depth[~np.isfinite(depth)] = 0.0
        noise = draw(st.floats(0.0, 0.01))
        depth = depth + noise * depth**2 * rng.standard_normal(depth.shape)
        if draw(st.booleans()):  # disparity-like quantisation
            depth = np.round(depth * 1000.0 / 2) * 2 / 1000.0
        if draw(st.booleans()):  # flying pixels: random mixes of a pixel and its right neighbour
            fly = rng.random((h, w - 1)) < 0.05
            depth[:, 1:][fly] = 0.5 * (depth[:, 1:][fly] + depth[:, :-1][fly])
    hole = draw(st.sampled_from(["none", "patches", "edges", "random", "inf"]))
    if hole == "patches":
        for _ in range(3):
            x0, y0 = int(rng.integers(0, w)), int(rng.integers(0, h))
            depth[y0 : y0 + int(rng.integers(1, h)), x0 : x0 + int(rng.integers(1, w))] = 0.0
    elif hole == "edges":
        depth[:, : int(rng.integers(0, w))] = np.nan
        depth[: int(rng.integers(0, h)), :] = 0.0
    elif hole == "random":
        depth[rng.random(depth.shape) < draw(st.floats(0.0, 0.9))] = np.nan
    elif hole == "inf":
        depth[rng.random(depth.shape) < 0.2] = np.inf
    depth = depth.astype(np.float32)
    rgb = None
    if draw(st.booleans()):
        rgb = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8) if draw(st.booleans()) else np.full(
            (h, w, 3), 128, np.uint8)
    return rgb, depth, K


@_SETTINGS
@given(scenes(), st.booleans())
def test_run_never_raises_and_explains_empty_results(scene, refine):
    rgb, depth, K = scene
    result = GrabCutDiscovery(DiscoveryConfig(refine=refine)).run(rgb, depth, K, rng=0)
    assert result.seed_labels.shape == depth.shape and result.height.shape == depth.shape
    if result.table is None:
        assert result.detections == [] and result.reason and result.reason.startswith("no table found")
    else:
        assert result.table.mask.shape == depth.shape and result.table.extent.shape == depth.shape
        assert result.plane is result.table.plane and result.plane.offset > 0
    if not result.detections:
        assert result.reason
    for d in result.detections:
        assert d.mask.shape == depth.shape and d.mask.any() and d.area_px == int(d.mask.sum())


@_SETTINGS
@given(scenes())
def test_discover_raises_only_rtg_errors(scene):
    rgb, depth, K = scene
    try:
        dets = GrabCutDiscovery().discover(rgb, depth, K, rng=1)
    except RtgError as exc:
        assert str(exc)
    else:
        assert isinstance(dets, list)


@pytest.mark.parametrize("shape", [(1, 1), (1, 9), (7, 7), (8, 8), (9, 13), (480, 1)])
def test_tiny_and_thin_images(shape):
    depth = np.full(shape, 0.7, np.float32)
    K = _K(shape[1], shape[0], 50.0)
    try:
        result = GrabCutDiscovery().run(None, depth, K, rng=0)
    except RtgError as exc:  # below the smallest size discovery accepts: InputError with a message
        assert "depth" in str(exc)
    else:
        assert result.detections == [] and result.reason
