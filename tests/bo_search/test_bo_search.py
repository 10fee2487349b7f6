"""The search loop: convergence on standard functions, determinism, NaN handling, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.bo_search import BRANIN, CEM, GPUCB, HARTMANN3, ExpectedImprovement, RandomSearch, fit_gmm, initial_design
from rtg.errors import ConfigError, SearchError

SEEDS = range(3)


def _gap(cls, fn, budget, seed, **kw) -> float:
    r = cls(fn.bounds, budget=budget, **kw).maximize(fn.f, np.random.default_rng(seed))
    assert r.X.shape == (budget, fn.bounds.shape[0]) and r.y.shape == (budget,)
    np.testing.assert_allclose(fn.f(r.X), r.y)  # the history is what was evaluated
    assert np.all(r.X >= fn.bounds[:, 0]) and np.all(r.X <= fn.bounds[:, 1])
    return fn.f_max - r.y_best


def test_known_optima_are_right() -> None:
    for fn in (BRANIN, HARTMANN3):
        assert fn.f(fn.x_max[None])[0] == pytest.approx(fn.f_max, abs=1e-4)
        X = initial_design(4096, fn.bounds.shape[0], np.random.default_rng(0)) * np.ptp(fn.bounds, axis=1) \
            + fn.bounds[:, 0]
        assert np.max(fn.f(X)) <= fn.f_max + 1e-9


@pytest.mark.parametrize("fn,budget,tol", [(BRANIN, 40, 0.15), (HARTMANN3, 35, 0.05)])
@pytest.mark.parametrize("cls", [GPUCB, ExpectedImprovement])
def test_bo_converges_and_beats_random(fn, budget, tol, cls) -> None:
    gaps = [_gap(cls, fn, budget, s) for s in SEEDS]
    rnd = [_gap(RandomSearch, fn, budget, s) for s in SEEDS]
    assert max(gaps) < tol, gaps
    assert np.mean(gaps) < 0.25 * np.mean(rnd), (gaps, rnd)


def test_cem_improves_on_its_initial_population() -> None:
    fn = HARTMANN3
    for s in SEEDS:
        r = CEM(fn.bounds, budget=60, n_init=20).maximize(fn.f, np.random.default_rng(s))
        init_best = np.max(r.y[:20])
        later = r.y[20:]
        assert np.mean(later) > np.mean(r.y[:20])  # the GMM concentrates on the good region
        assert r.y_best >= init_best
        assert r.round_index[-1] == 4


def test_gmm_em_recovers_two_clusters() -> None:
    rng = np.random.default_rng(0)
    X = np.vstack([rng.normal([0.2, 0.2], 0.02, size=(200, 2)), rng.normal([0.8, 0.6], 0.05, size=(100, 2))])
    w, mu, var = fit_gmm(X, 2, np.random.default_rng(1))
    order = np.argsort(mu[:, 0])
    np.testing.assert_allclose(w[order], [2 / 3, 1 / 3], atol=0.02)
    np.testing.assert_allclose(mu[order], [[0.2, 0.2], [0.8, 0.6]], atol=0.02)
    np.testing.assert_allclose(np.sqrt(var[order]), [[0.02, 0.02], [0.05, 0.05]], rtol=0.2)
    # fewer points than components: no collapse below the floor
    w, mu, var = fit_gmm(X[:2], 3, rng, var_floor=1e-3)
    assert len(w) == 2 and np.all(var >= 1e-3)


@pytest.mark.parametrize("cls", [GPUCB, ExpectedImprovement, RandomSearch, CEM])
def test_same_rng_same_result(cls) -> None:
    a = cls(BRANIN.bounds, budget=14, batch_size=2).maximize(BRANIN.f, np.random.default_rng(5))
    b = cls(BRANIN.bounds, budget=14, batch_size=2).maximize(BRANIN.f, np.random.default_rng(5))
    c = cls(BRANIN.bounds, budget=14, batch_size=2).maximize(BRANIN.f, np.random.default_rng(6))
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.y, b.y)
    assert not np.array_equal(a.X, c.X)


def test_batch_rounds_and_best_so_far() -> None:
    calls = []

    def f(X):
        calls.append(X.shape[0])
        return BRANIN.f(X)

    r = GPUCB(BRANIN.bounds, budget=17, n_init=5, batch_size=4).maximize(f, 0)
    assert calls == [5, 4, 4, 4]
    np.testing.assert_array_equal(r.round_index, np.repeat([0, 1, 2, 3], [5, 4, 4, 4]))
    np.testing.assert_array_equal(r.best_so_far, np.maximum.accumulate(r.y))
    assert r.trials_to(r.y_best) == int(np.argmax(r.y)) + 1
    assert r.trials_to(r.y_best + 1.0) is None
    assert len(r.overhead_s) == 4
    # the batch points are distinct (the believer moves the next point away)
    for k in (1, 2, 3):
        P = r.X[r.round_index == k]
        assert np.min(np.linalg.norm(P[:, None] - P[None], axis=2) + np.eye(4) * 1e9) > 1e-3


def test_periodic_dimension_search() -> None:
    # maximum on the seam θ = ±π/2: a periodic GP finds it from both sides
    bounds = np.array([[0.0, 1.0], [-np.pi / 2, np.pi / 2]])

    def f(X):
        return np.cos(2 * (X[:, 1] - np.pi / 2)) - 4 * (X[:, 0] - 0.6) ** 2

    r = GPUCB(bounds, budget=25, periodic={1: np.pi}).maximize(f, 1)
    assert r.y_best > 1.0 - 0.02
    r = CEM(bounds, budget=40, periodic={1: np.pi}).maximize(f, 1)
    assert np.all(r.X[:, 1] >= -np.pi / 2) and np.all(r.X[:, 1] <= np.pi / 2)


def test_nan_recorded_and_skipped() -> None:
    seen = []

    def f(X):
        y = BRANIN.f(X)
        y[X[:, 0] < 0] = np.nan  # half the domain fails
        seen.append(y)
        return y

    r = ExpectedImprovement(BRANIN.bounds, budget=20).maximize(f, 3)
    assert r.n_nan == int(np.isnan(r.y).sum()) > 0
    np.testing.assert_array_equal(np.isnan(r.y), np.isnan(np.concatenate(seen)))
    assert np.isfinite(r.y_best) and r.x_best[0] >= 0
    assert np.all(np.isfinite(r.best_so_far[np.argmax(np.isfinite(r.y)):]))


def test_errors() -> None:
    with pytest.raises(SearchError, match="low < high"):
        GPUCB([[0.0, 1.0], [1.0, 0.5]])
    with pytest.raises(SearchError, match=r"shape \(d, 2\)"):
        RandomSearch([0.0, 1.0])
    with pytest.raises(SearchError, match="initial design"):
        GPUCB(BRANIN.bounds, budget=3, n_init=5)
    with pytest.raises(SearchError, match="budget"):
        CEM(BRANIN.bounds, budget=0)
    with pytest.raises(SearchError, match="shape"):
        RandomSearch(BRANIN.bounds, budget=4).maximize(lambda X: np.zeros((X.shape[0], 1)), 0)
    with pytest.raises(SearchError, match="NaN for all"):
        GPUCB(BRANIN.bounds, budget=8).maximize(lambda X: np.full(X.shape[0], np.nan), 0)
    with pytest.raises(SearchError, match="finite"):
        GPUCB(BRANIN.bounds, budget=8).maximize(lambda X: np.full(X.shape[0], np.inf), 0)


def test_rank_warp() -> None:
    from scipy.stats import norm

    from rtg.bo_search import warp_outputs
    from rtg.errors import ConfigError

    y = np.array([3.0, -7.0, 0.5, 100.0])
    w = warp_outputs(y, "rank")
    np.testing.assert_allclose(w, norm.ppf((np.array([3, 1, 2, 4]) - 0.5) / 4), rtol=1e-12)
    assert np.argmax(w) == np.argmax(y)
    # ties share their mean rank: a deep floor is one value, however deep
    t = warp_outputs(np.array([-5.0, -5.0, -5.0, 0.1, 0.2]), "rank")
    assert t[0] == t[1] == t[2] < t[3] < t[4]
    np.testing.assert_allclose(t, warp_outputs(np.array([-1e6, -1e6, -1e6, 0.1, 0.2]), "rank"))
    np.testing.assert_array_equal(warp_outputs(y, "none"), y)
    with pytest.raises(ConfigError, match="warp"):
        warp_outputs(y, "log")
    with pytest.raises(ConfigError, match="warp"):
        GPUCB(BRANIN.bounds, warp="log")


def test_power_warp_keeps_order_and_removes_skew() -> None:
    from scipy.stats import skew

    from rtg.bo_search import warp_outputs

    rng = np.random.default_rng(0)
    X = BRANIN.bounds[:, 0] + rng.uniform(size=(60, 2)) * np.ptp(BRANIN.bounds, axis=1)
    y = BRANIN.f(X)  # negated Branin: a long tail of poor values (skew < −1)
    w = warp_outputs(y, "power")
    np.testing.assert_array_equal(np.argsort(y, kind="stable"), np.argsort(w, kind="stable"))
    assert skew(y) < -1.0 and abs(skew(w)) < 0.5 * abs(skew(y))
    # unlike ranks, the spacing survives: the top values stay apart in proportion, not by one quantile step
    top = np.argsort(-y)[:3]
    assert np.all(np.diff(w[top]) < 0)
    # invariant to the scale and offset of y; too few or equal values pass through as given
    np.testing.assert_allclose(warp_outputs(1e3 * y + 7.0, "power"), w, atol=1e-6)
    np.testing.assert_array_equal(warp_outputs(np.full(4, 2.0), "power"), np.full(4, 2.0))
    np.testing.assert_array_equal(warp_outputs(np.array([1.0, 3.0]), "power"), [1.0, 3.0])


def test_yeojohnson_mle_is_scipys_exponent() -> None:
    """The exponent of the power warp equals scipy.stats.yeojohnson_normmax's, to the last bit, on skewed,
    negative, mixed and tiny samples (the same bounded search on the same log-likelihood, without the
    per-call dispatch)."""
    from scipy.stats import yeojohnson_normmax

    from rtg.bo_search.gp_search import yeojohnson_mle

    rng = np.random.default_rng(0)
    samples = [np.exp(rng.standard_normal(50)), -np.abs(rng.standard_normal(40)) ** 3, rng.standard_normal(7),
               np.array([0.0, 0.0, 1.0]), np.array([-1.0, -2.0, -3.0]), rng.gamma(0.5, size=200) * 1e3]
    for y in samples:
        z = (y - y.mean()) / y.std()
        with np.errstate(all="ignore"):
            assert yeojohnson_mle(z) == yeojohnson_normmax(z)
    assert yeojohnson_mle(np.zeros(5)) == 1.0
    with pytest.raises(ConfigError):
        yeojohnson_mle(np.array([1.0, np.nan]))


def test_defaults_are_the_generalising_ones() -> None:
    # measured by rtg bench bo-functions (BENCHMARKS.md): Yeo–Johnson warping, ξ = 0, Srinivas β × 0.05, an
    # initial design of 2 (d + 1) points (capped by the budget)
    u, e = GPUCB(BRANIN.bounds), ExpectedImprovement(BRANIN.bounds)
    assert u.warp == e.warp == "power" and e.xi == 0.0 and u.beta_scale == 0.05 and u.n_init == e.n_init == 6
    assert GPUCB(np.array([[0.0, 1.0]] * 6), 120).n_init == 14 and GPUCB(np.array([[0.0, 1.0]] * 6), 10).n_init == 10
    assert GPUCB(BRANIN.bounds, n_init=3).n_init == 3


def test_grasp_search_keeps_its_one_batch_design() -> None:
    # the planner's GP searches start from one batch of 5, not the library's 2 (d + 1) = 10 for 4 dimensions
    from rtg.bo_search import GraspSearchConfig, plan_grasp

    depth = np.full((64, 64), 0.7)
    mask = np.zeros((64, 64), bool)
    mask[20:44, 24:40] = True
    res = plan_grasp(depth, mask, lambda G: np.exp(-((G[:, 0] - 32.0) ** 2) / 50.0), method="ucb", budget=12,
                     rng=0, config=GraspSearchConfig())
    assert res.result.n_init == 5


@pytest.mark.parametrize("cls", [GPUCB, ExpectedImprovement])
def test_rank_warped_search_converges(cls) -> None:
    # ranks keep only the order: the region of the optimum is found as fast, the last digits more slowly
    # (a 5-point design, as the rank warp's users — the seed benchmark, 1 point — start small)
    gaps = [_gap(cls, HARTMANN3, 35, s, warp="rank", n_init=5) for s in SEEDS]
    rnd = [_gap(RandomSearch, HARTMANN3, 35, s) for s in SEEDS]
    assert max(gaps) < 0.08, gaps
    assert np.mean(gaps) < 0.25 * np.mean(rnd), (gaps, rnd)


def _walled(X: np.ndarray) -> np.ndarray:
    """Branin (negated) with a failure region: x₁ > 7.5 scores the floor −500 (a 'miss')."""
    X = np.atleast_2d(X)
    return np.where(X[:, 0] > 7.5, -500.0, BRANIN.f(X))


def test_failure_aware_ei_is_ei_times_success_probability() -> None:
    from scipy.stats import norm

    from rtg.bo_search.acquisition import expected_improvement

    rng = np.random.default_rng(3)
    s = ExpectedImprovement(BRANIN.bounds, 30, failure_below=-400.0, warp="rank")
    s._reset(rng)
    U = initial_design(16, 2, rng)
    y = _walled(s.from_unit(U))
    assert 0 < np.sum(y <= -400.0) < 16  # both labels present
    s._propose(1, U, y, np.random.default_rng(4))
    V = np.random.default_rng(5).uniform(size=(50, 2))
    p = s.success_probability(V)
    # the probit predictive of the label GP (fitted on ±1 labels of the same points)
    lab = np.where(y <= -400.0, -1.0, 1.0)
    np.testing.assert_array_equal(s._gpc.y_, lab)
    mu, sd = s._gpc.predict(V)
    np.testing.assert_allclose(p, norm.cdf(mu / np.sqrt(1 + sd**2)), rtol=0, atol=1e-12)
    # the success probability separates the two sides of the wall
    ok, bad = s.success_probability(U[lab > 0]), s.success_probability(U[lab < 0])
    assert ok.min() > 0.5 > bad.max(), (ok.min(), bad.max())
    # the acquisition is plain EI times P(success)
    from rtg.bo_search.gp_search import warp_outputs

    gp = s._gp.fit(U, warp_outputs(y, "rank"), optimize=False)
    yt = (warp_outputs(y, "rank") - gp.y_mean_) / gp.y_std_
    a = s._acquisition(gp, float(yt.max()), 17)(V)
    m, sg = gp.predict_standardised(V)
    np.testing.assert_allclose(a, expected_improvement(m, sg, float(yt.max()), s.xi) * p, rtol=1e-12, atol=1e-15)


def test_failure_aware_ei_wastes_fewer_evaluations() -> None:
    plain, aware = [], []
    for seed in range(4):
        for fb, out in ((None, plain), (-400.0, aware)):
            res = ExpectedImprovement(BRANIN.bounds, 30, n_init=3, failure_below=fb, warp="rank").maximize(
                _walled, np.random.default_rng(seed))
            out.append(int(np.sum(res.y <= -400.0)))
    assert sum(aware) < sum(plain), (aware, plain)


def test_failure_below_validated_and_off_by_default() -> None:
    from rtg.errors import ConfigError

    with pytest.raises(ConfigError, match="failure_below"):
        ExpectedImprovement(BRANIN.bounds, 10, failure_below=float("nan"))
    with pytest.raises(ConfigError, match="label_fit"):
        ExpectedImprovement(BRANIN.bounds, 10, failure_below=0.0, label_fit="never")
    s = ExpectedImprovement(BRANIN.bounds, 10)
    s.maximize(BRANIN.f, np.random.default_rng(0))
    assert s.failure_below is None and s.success_probability(np.zeros((1, 2))) is None


def test_imse_points_fill_the_box_not_its_corners() -> None:
    from rtg.bo_search import imse_points

    rng = np.random.default_rng(0)
    first = imse_points(1, np.zeros((0, 2)), rng)[0]
    # with nothing observed, the point that most reduces the integrated variance is the centre (by symmetry)
    assert np.all(np.abs(first - 0.5) < 0.05)
    done = np.array([[0.5, 0.5]])
    pts = imse_points(4, done, np.random.default_rng(1))
    assert pts.shape == (4, 2) and np.all((pts >= 0) & (pts <= 1))
    # away from the observed point and from every corner: the neighbourhood of each point lies in the box
    assert np.all(np.linalg.norm(pts - 0.5, axis=1) > 0.15)
    corners = np.array([[0, 0], [0, 1], [1, 0], [1, 1]], dtype=float)
    assert np.min(np.linalg.norm(pts[:, None] - corners[None], axis=2)) > 0.15
    # same rng, same points; the values of the observations do not enter
    np.testing.assert_array_equal(pts, imse_points(4, done, np.random.default_rng(1)))
    with pytest.raises(ConfigError, match="imse_points"):
        imse_points(0, done, rng)


@pytest.mark.parametrize("cls", [GPUCB, ExpectedImprovement])
def test_flat_observations_fill_the_box_instead_of_the_corners(cls) -> None:
    """Every early grasp misses (one floor value): max-σ acquisitions go to the corners, IMSE does not."""
    flat = lambda X: np.full(X.shape[0], -1.0)  # noqa: E731
    bounds = [[0.0, 1.0], [0.0, 1.0]]
    corners = np.array([[0, 0], [0, 1], [1, 0], [1, 1]], dtype=float)

    def corner_dist(r):
        return np.min(np.linalg.norm(r.X[1:, None] - corners[None], axis=2), axis=1)

    assert cls(bounds, budget=5).uninformed == "acquisition"  # the default (measured better on the benchmark)
    new = cls(bounds, budget=5, n_init=1, uninformed="imse").maximize(flat, 0)
    old = cls(bounds, budget=5, n_init=1).maximize(flat, 0)
    assert np.all(corner_dist(new) > 0.1)
    assert np.sum(corner_dist(old) < 0.05) >= 2  # the plain acquisition's boundary over-exploration
    with pytest.raises(ConfigError, match="uninformed"):
        cls(bounds, budget=5, uninformed="corners")
