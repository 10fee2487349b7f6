"""plan_grasp on a synthetic depth image with a synthetic, known quality function."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.bo_search.grasp_search import GraspSearchConfig, grasp_bounds, plan_grasp
from rtg.errors import InputError, SearchError

H, W = 60, 80


def _scene():
    depth = np.full((H, W), 0.70, dtype=np.float32)
    yy, xx = np.mgrid[:H, :W]
    mask = (np.abs(xx - 50) <= 12) & (np.abs(yy - 25) <= 8)  # a box seen from above
    depth[mask] = 0.65
    return depth, mask


U0, V0, T0 = 47.0, 27.0, np.pi / 2 - 0.1  # best grasp, θ near the ±π/2 seam


def _quality(G: np.ndarray) -> np.ndarray:
    dth = np.sin(G[:, 3] - T0)  # period π
    dz = G[:, 2] - 0.65 - 0.02
    return np.exp(-((G[:, 0] - U0) ** 2 + (G[:, 1] - V0) ** 2) / (2 * 5.0**2) - dth**2 / 0.1 - dz**2 / 2e-4)


def test_bounds_from_mask() -> None:
    depth, mask = _scene()
    b = grasp_bounds(depth, mask)
    np.testing.assert_allclose(b, [[37.5, 62.5], [16.5, 33.5], [0.005, 0.05], [-np.pi / 2, np.pi / 2]])


@pytest.mark.parametrize("method", ["ucb", "ei"])
def test_plan_finds_the_best_grasp_and_only_calls_quality_inside(method: str) -> None:
    depth, mask = _scene()
    seen = []

    def q(G):
        seen.append(G.copy())
        ui, vi = np.rint(G[:, 0]).astype(int), np.rint(G[:, 1]).astype(int)
        assert mask[vi, ui].all()  # rejected points never reach the quality function
        return _quality(G)

    plan = plan_grasp(depth, mask, q, method=method, budget=40, rng=np.random.default_rng(0))
    u, v, z, t = plan.grasp
    assert mask[int(round(v)), int(round(u))]
    assert -np.pi / 2 <= t < np.pi / 2
    assert 0.65 + 0.005 <= z <= 0.65 + 0.05 + 1e-12
    assert plan.quality == pytest.approx(_quality(plan.grasp[None])[0])
    assert plan.quality > 0.7
    assert np.vstack(seen).shape[0] == int(plan.inside.sum())
    # better than random search with the same budget on this problem
    rnd = [plan_grasp(depth, mask, _quality, method="random", budget=40, rng=s).quality for s in range(3)]
    assert plan.quality > max(rnd)


def test_cem_and_outside_floor() -> None:
    depth, mask = _scene()
    mask2 = mask.copy()
    mask2[20:30, 45:55] = False  # a hole: bbox points inside the hole are rejected
    plan = plan_grasp(depth, mask2, _quality, method="cem", budget=40, rng=1,
                      config=GraspSearchConfig(outside_value=-1.0))
    assert mask2[int(round(plan.grasp[1])), int(round(plan.grasp[0]))]
    np.testing.assert_array_equal(plan.result.y[~plan.inside], -1.0)


def test_bad_inputs() -> None:
    depth, mask = _scene()
    with pytest.raises(SearchError, match="mask"):
        plan_grasp(depth, np.zeros_like(mask), _quality, rng=0)
    with pytest.raises(InputError, match="mask"):
        plan_grasp(depth, mask[:10], _quality, rng=0)
    with pytest.raises(SearchError, match="quality_fn"):
        plan_grasp(depth, mask, lambda G: np.zeros((len(G), 2)), rng=0, budget=6)
