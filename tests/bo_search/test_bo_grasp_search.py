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


def _thin_diagonal() -> tuple[np.ndarray, np.ndarray]:
    """A 3-px-wide rod at 35° across the image: a few per cent of its axis-aligned box."""
    depth = np.full((H, W), 0.70, dtype=np.float32)
    yy, xx = np.mgrid[:H, :W]
    a = np.deg2rad(35.0)
    along = (xx - 40) * np.cos(a) + (yy - 30) * np.sin(a)
    across = -(xx - 40) * np.sin(a) + (yy - 30) * np.cos(a)
    mask = (np.abs(along) <= 30) & (np.abs(across) <= 1.5)
    depth[mask] = 0.68
    return depth, mask


def test_oriented_frame_of_a_thin_diagonal_mask() -> None:
    from rtg.bo_search.grasp_search import search_frame

    depth, mask = _thin_diagonal()
    fr = search_frame(mask)
    assert fr.oriented
    assert abs(abs(fr.axes[0] @ [np.cos(np.deg2rad(35)), np.sin(np.deg2rad(35))]) - 1) < 1e-3  # major axis
    box = np.prod(fr.bounds[:, 1] - fr.bounds[:, 0])
    image = search_frame(mask, GraspSearchConfig(oriented_box=False))
    assert not image.oriented and box < 0.2 * np.prod(image.bounds[:, 1] - image.bounds[:, 0])
    # every mask pixel lies in the oriented box, and the box maps back onto pixels
    rows, cols = np.nonzero(mask)
    AB = (np.column_stack([cols, rows]) - fr.origin) @ fr.axes.T
    assert np.all(AB >= fr.bounds[:, 0]) and np.all(AB <= fr.bounds[:, 1])
    np.testing.assert_allclose(fr.to_pixels(AB), np.column_stack([cols, rows]), atol=1e-9)
    # uniform points of the oriented box fall on the mask far more often than those of the axis-aligned box
    rng = np.random.default_rng(0)

    def frac(cfg: GraspSearchConfig) -> float:
        from rtg.bo_search.grasp_search import grasp_objective
        obj = grasp_objective(depth, mask, lambda G: np.ones(len(G)), cfg)
        lo, hi = obj.bounds[:, 0], obj.bounds[:, 1]
        return float(obj.to_image(lo + (hi - lo) * rng.random((4000, 4)))[1].mean())

    assert frac(GraspSearchConfig()) > 0.6 > 0.2 > frac(GraspSearchConfig(oriented_box=False))


def test_an_axis_aligned_mask_keeps_the_image_frame() -> None:
    from rtg.bo_search.grasp_search import search_frame

    depth, mask = _scene()
    fr = search_frame(mask)
    assert not fr.oriented
    np.testing.assert_array_equal(fr.to_pixels(np.array([[37.5, 16.5]])), [[37.5, 16.5]])


@pytest.mark.parametrize("method", ["ucb", "random"])
def test_thin_diagonal_mask_gets_a_grasp_on_it(method: str) -> None:
    """At a small budget the oriented box finds grasps on the rod; centres off the image are rejected."""
    depth, mask = _thin_diagonal()
    plan = plan_grasp(depth, mask, lambda G: np.exp(-((G[:, 0] - 40) ** 2 + (G[:, 1] - 30) ** 2) / 200.0),
                      method=method, budget=12, rng=3)
    assert plan.frame.oriented and plan.inside.sum() >= 6
    u, v = plan.grasp[:2]
    assert mask[int(round(v)), int(round(u))]
    assert np.all((plan.grasps[plan.inside, :2] >= 0) & (plan.grasps[plan.inside, :2] <= [W - 1, H - 1]))


def test_oriented_box_past_the_image_edge_rejects_off_image_centres() -> None:
    from rtg.bo_search.grasp_search import grasp_objective

    depth, mask = _thin_diagonal()
    mask = np.roll(mask, -28, axis=1)  # the rod now runs off the left edge
    mask[:, -30:] = False
    obj = grasp_objective(depth, mask, lambda G: np.ones(len(G)))
    assert obj.frame.oriented
    lo, hi = obj.bounds[:, 0], obj.bounds[:, 1]
    G, inside = obj.to_image(lo + (hi - lo) * np.random.default_rng(1).random((3000, 4)))
    off = (G[:, 0] < 0) | (G[:, 0] > W - 1) | (G[:, 1] < 0) | (G[:, 1] > H - 1)
    assert off.any() and not (inside & off).any()


def _ragged() -> tuple[np.ndarray, np.ndarray]:
    """A curved 2-px cable plus speckle: a few per cent of any box around it."""
    depth = np.full((H, W), 0.70, dtype=np.float32)
    yy, xx = np.mgrid[:H, :W]
    mask = np.abs(np.hypot(xx - 40, yy - 60) - 35) <= 1.0
    mask &= yy < 55
    mask |= np.random.default_rng(4).random((H, W)) < 0.01
    return depth, mask


@pytest.mark.parametrize("make", [_thin_diagonal, _ragged, _scene])
def test_design_map_puts_points_uniformly_on_the_mask(make) -> None:
    from rtg.bo_search.grasp_search import grasp_objective

    depth, mask = make()
    obj = grasp_objective(depth, mask, lambda G: np.ones(len(G)), GraspSearchConfig(design="mask"))
    U = np.random.default_rng(0).random((20000, 4))
    V = obj.design_map(U)
    assert V.shape == U.shape and np.all((V >= 0) & (V <= 1))
    np.testing.assert_array_equal(V[:, 2:], U[:, 2:])  # δ and θ unchanged
    lo, hi = obj.bounds[:, 0], obj.bounds[:, 1]
    G, inside = obj.to_image(lo + (hi - lo) * V)
    assert inside.all()
    # uniform over the pixels: the share of points left of the mask's median column matches the pixel share
    rows, cols = np.nonzero(mask)
    med = np.median(cols)
    share_px = float(np.mean(cols < med - 0.5))
    share_pts = float(np.mean(np.rint(G[:, 0]) < med - 0.5))
    assert abs(share_pts - share_px) < 0.02
    # the design is a monotone map of the unit coordinates: Sobol's stratification carries over
    assert obj.design_map(np.array([[0.0, 0.0, 0.1, 0.2]]))[0, 2:].tolist() == [0.1, 0.2]


@pytest.mark.parametrize("method", ["ucb", "ei", "cem", "random"])
def test_every_method_gets_grasps_on_a_ragged_mask(method: str) -> None:
    depth, mask = _ragged()
    plan = plan_grasp(depth, mask, lambda G: np.exp(-((G[:, 0] - 20) ** 2) / 400.0), method=method, budget=20,
                      rng=0, config=GraspSearchConfig(design="mask"))
    n_init = plan.result.n_init
    assert plan.inside[:n_init].all()  # the initial design lies on the mask
    if method == "random":
        assert plan.inside.all()
    off = plan_grasp(depth, mask, lambda G: np.ones(len(G)), method=method, budget=20, rng=0,
                     config=GraspSearchConfig(design="box", oriented_box=False))
    assert plan.inside.sum() > off.inside.sum()


def test_when_missed_design_moves_only_a_batch_with_no_centre_on_the_mask() -> None:
    from rtg.bo_search.grasp_search import grasp_objective

    depth, mask = _ragged()
    obj = grasp_objective(depth, mask, lambda G: np.ones(len(G)))  # the default: "when_missed"
    assert obj.design == "when_missed"
    lo, hi = obj.bounds[:, 0], obj.bounds[:, 1]
    rng = np.random.default_rng(2)
    U = rng.random((4000, 4))
    inside = obj.to_image(lo + (hi - lo) * U)[1]
    hit, miss = U[np.nonzero(inside)[0][:1]], U[~inside][:5]
    both = np.vstack([hit, miss])
    np.testing.assert_array_equal(obj.design_map(both), both)  # one centre on the mask: the batch stays
    moved = obj.design_map(miss)
    assert obj.to_image(lo + (hi - lo) * moved)[1].all()  # none on it: all of them go onto the mask
    box = grasp_objective(depth, mask, lambda G: np.ones(len(G)), GraspSearchConfig(design="box"))
    np.testing.assert_array_equal(box.design_map(miss), miss)
    with pytest.raises(Exception, match="design"):
        GraspSearchConfig(design="everywhere")


def test_a_ragged_mask_always_gets_a_grasp() -> None:
    """The search over the box alone can try 20 grasps and hit the mask with none; the default cannot."""
    depth, mask = _ragged()
    misses = 0
    for seed in range(10):
        try:
            plan_grasp(depth, mask, lambda G: np.ones(len(G)), method="ucb", budget=10, rng=seed,
                       config=GraspSearchConfig(design="box", oriented_box=False))
        except SearchError:
            misses += 1
        plan = plan_grasp(depth, mask, lambda G: np.ones(len(G)), method="ucb", budget=10, rng=seed)
        assert plan.inside.any()
    assert misses > 0


def test_design_map_must_keep_the_shape() -> None:
    from rtg.bo_search.baselines import RandomSearch

    s = RandomSearch([[0.0, 1.0]] * 2, 4, design_map=lambda U: U[:, :1])
    with pytest.raises(SearchError, match="design_map"):
        s.maximize(lambda X: X[:, 0], 0)
    with pytest.raises(Exception, match="design_map"):
        RandomSearch([[0.0, 1.0]] * 2, 4, design_map=3)
