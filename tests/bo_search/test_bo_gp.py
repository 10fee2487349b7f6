"""GaussianProcess against scikit-learn, finite differences and its own invariances."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.bo_search import GaussianProcess, GPConfig
from rtg.errors import InputError, SearchError

sk_gp = pytest.importorskip("sklearn.gaussian_process")
sk_k = pytest.importorskip("sklearn.gaussian_process.kernels")


def _data(rng: np.random.Generator, n: int = 25, d: int = 3):
    bounds = np.array([[-2.0, 3.0], [0.0, 0.5], [10.0, 40.0]])[:d]
    X = rng.uniform(bounds[:, 0], bounds[:, 1], size=(n, d))
    U = (X - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
    y = np.sin(3 * U[:, 0]) + U[:, 1] ** 2 - 0.5 * U[:, -1] + 0.05 * rng.standard_normal(n)
    return bounds, X, U, y * 7.0 + 3.0


@pytest.mark.parametrize("kernel", ["matern52", "rbf"])
def test_posterior_matches_sklearn(kernel: str) -> None:
    rng = np.random.default_rng(0)
    bounds, X, U, y = _data(rng)
    ls, s2, sn2 = np.array([0.3, 0.7, 0.45]), 1.7, 0.02
    gp = GaussianProcess(bounds, config=GPConfig(kernel=kernel))
    gp.set_params(ls, s2, sn2)
    gp.fit(X, y, optimize=False)
    base = sk_k.Matern(length_scale=ls, nu=2.5) if kernel == "matern52" else sk_k.RBF(length_scale=ls)
    ref = sk_gp.GaussianProcessRegressor(
        kernel=sk_k.ConstantKernel(s2) * base + sk_k.WhiteKernel(sn2), alpha=0.0, optimizer=None, normalize_y=True
    ).fit(U, y)
    Xs = rng.uniform(bounds[:, 0], bounds[:, 1], size=(40, 3))
    Us = (Xs - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
    m_ref, s_ref = ref.predict(Us, return_std=True)  # includes the white noise in the variance
    m, s = gp.predict(Xs, include_noise=True)
    assert gp.jitter_ == 0.0
    np.testing.assert_allclose(m, m_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(gp.lml_, ref.log_marginal_likelihood_value_, rtol=0, atol=1e-8)
    # covariance without noise: sklearn's predict(return_cov) also contains the white kernel on the diagonal
    _, cov_ref = ref.predict(Us[:5], return_cov=True)
    _, cov = gp.predict_cov(Xs[:5])
    np.testing.assert_allclose(cov + sn2 * y.std() ** 2 * np.eye(5), cov_ref, rtol=0, atol=1e-8)


@pytest.mark.parametrize("kernel", ["matern52", "rbf"])
@pytest.mark.parametrize("periodic", [None, {1: 0.2}])
def test_lml_gradient_matches_finite_differences(kernel: str, periodic) -> None:
    rng = np.random.default_rng(1)
    bounds, X, _, y = _data(rng, n=18)
    gp = GaussianProcess(bounds, periodic=periodic, config=GPConfig(kernel=kernel)).fit(X, y, optimize=False)
    theta = np.array([np.log(0.4), np.log(0.25), np.log(0.8), np.log(1.3), np.log(0.03)])
    for prior in (False, True):
        _, g = gp.log_marginal_likelihood(theta, grad=True, include_prior=prior)
        h = 1e-6
        fd = np.array([
            (gp.log_marginal_likelihood(theta + h * e, include_prior=prior)
             - gp.log_marginal_likelihood(theta - h * e, include_prior=prior)) / (2 * h)
            for e in np.eye(theta.size)
        ])
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6)


def test_fit_increases_lml_and_interpolates() -> None:
    rng = np.random.default_rng(2)
    bounds, X, _, y = _data(rng, n=30)
    gp = GaussianProcess(bounds)
    gp.fit(X, y, optimize=False)
    lml0 = gp.log_marginal_likelihood(include_prior=True)
    gp.fit(X, y, rng=np.random.default_rng(0))
    assert gp.log_marginal_likelihood(include_prior=True) > lml0
    m, s = gp.predict(X)
    # noise is small on this nearly noise-free data: the mean passes near the data (std of the noise 0.35)
    assert np.sqrt(np.mean((m - y) ** 2)) < 0.5
    # sklearn with the fitted kernel gives the same posterior (the fit does not bypass the exact formulas)
    ref = sk_gp.GaussianProcessRegressor(
        kernel=sk_k.ConstantKernel(gp.signal_var_) * sk_k.Matern(gp.lengthscales_, nu=2.5)
        + sk_k.WhiteKernel(gp.noise_var_), alpha=0.0, optimizer=None, normalize_y=True).fit(gp.to_unit(X), y)
    np.testing.assert_allclose(m, ref.predict(gp.to_unit(X)), atol=1e-8)


def test_periodic_invariance_theta_plus_pi() -> None:
    rng = np.random.default_rng(3)
    bounds = np.array([[0.0, 1.0], [-np.pi / 2, np.pi / 2]])
    X = np.column_stack([rng.uniform(0, 1, 20), rng.uniform(-np.pi / 2, np.pi / 2, 20)])
    y = np.cos(2 * X[:, 1]) + X[:, 0]
    gp = GaussianProcess(bounds, periodic=[np.nan, np.pi]).fit(X, y, rng=np.random.default_rng(0))
    Xs = np.column_stack([rng.uniform(0, 1, 30), rng.uniform(-np.pi / 2, np.pi / 2, 30)])
    m0, s0 = gp.predict(Xs)
    for k in (1, -1, 3):
        m1, s1 = gp.predict(Xs + [0.0, k * np.pi])
        np.testing.assert_allclose(m1, m0, atol=1e-9)
        np.testing.assert_allclose(s1**2, s0**2, atol=1e-10)
    # θ = −π/2 and θ = +π/2 are the same grasp: full correlation
    k = gp.kernel(np.array([[0.3, -np.pi / 2]]), np.array([[0.3, np.pi / 2]]))[0, 0]
    assert k == pytest.approx(gp.signal_var_, rel=1e-12)
    # a non-periodic GP does not have that property
    gp_np = GaussianProcess(bounds).fit(X, y, optimize=False)
    assert gp_np.kernel(np.array([[0.3, -np.pi / 2]]), np.array([[0.3, np.pi / 2]]))[0, 0] < 0.5 * gp_np.signal_var_
    # small differences: the chord distance equals the plain unit-cube distance to first order
    a, b = np.array([[0.3, 0.1]]), np.array([[0.3, 0.1 + 1e-4]])
    np.testing.assert_allclose(gp.kernel(a, b), GaussianProcess(bounds).__class__(bounds)._kernel_unit(
        gp.to_unit(a), gp.to_unit(b), gp.lengthscales_, gp.signal_var_), rtol=1e-9)


def test_jitter_escalation_on_duplicated_points() -> None:
    bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    X = np.array([[0.2, 0.3], [0.2, 0.3], [0.7, 0.1], [0.7, 0.1], [0.5, 0.9]])
    y = np.array([1.0, 1.0, 0.0, 0.0, 2.0])
    gp = GaussianProcess(bounds)
    gp.set_params([0.3, 0.3], 1.0, 0.0)
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(gp.kernel(X))  # the plain factorisation fails (or would be singular)
    gp.fit(X, y, optimize=False)
    assert gp.jitter_ > 0.0
    m, s = gp.predict(X)
    np.testing.assert_allclose(m, y, atol=1e-4)
    assert np.all(np.isfinite(s))


def test_bad_inputs() -> None:
    with pytest.raises(SearchError, match="low < high"):
        GaussianProcess([[0.0, 1.0], [2.0, 2.0]])
    gp = GaussianProcess([[0.0, 1.0]])
    with pytest.raises(InputError):
        gp.fit(np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(InputError):
        gp.fit(np.zeros((3, 1)), np.array([0.0, np.nan, 1.0]))
    with pytest.raises(SearchError):
        gp.predict(np.zeros((1, 1)))


@pytest.mark.parametrize("kernel", ["matern52", "rbf"])
@pytest.mark.parametrize("periodic", [None, {1: 0.2}, {0: 5.0, 2: 30.0}])
def test_fast_prediction_path_matches_the_kernel(kernel: str, periodic) -> None:
    """predict_standardised's in-place path (cached embedding factors) against the covariance written out with
    the generic kernel, for one point (DIRECT's calls) and a batch; the embedding bit for bit."""
    rng = np.random.default_rng(4)
    bounds, X, _, y = _data(rng, n=30)
    gp = GaussianProcess(bounds, periodic=periodic, config=GPConfig(kernel=kernel)).fit(X, y, rng=rng, n_restarts=1)
    Xs = rng.uniform(bounds[:, 0], bounds[:, 1], size=(17, 3))
    Us = gp.to_unit(Xs)
    np.testing.assert_array_equal(gp._features_fitted(Us), gp._features(Us, gp.lengthscales_))
    K = gp.kernel(X) + (gp.noise_var_ + gp.jitter_) * np.eye(len(X))
    Ks = gp.kernel(Xs, X)
    yt = (y - gp.y_mean_) / gp.y_std_
    mu_ref = Ks @ np.linalg.solve(K, yt)
    var_ref = gp.signal_var_ - np.einsum("mn,nm->m", Ks, np.linalg.solve(K, Ks.T))
    for idx in (slice(0, 1), slice(None)):
        mu, sd = gp.predict_standardised(Xs[idx])
        np.testing.assert_allclose(mu, mu_ref[idx], rtol=0, atol=1e-8)
        np.testing.assert_allclose(sd, np.sqrt(np.maximum(var_ref[idx], 0.0)), rtol=0, atol=1e-7)


def test_lml_leaves_its_inputs_alone() -> None:
    """The in-place likelihood works on its own temporaries: the stored distances and outputs are unchanged and
    a second call returns the same value and gradient."""
    rng = np.random.default_rng(5)
    bounds, X, _, y = _data(rng, n=20)
    for kernel in ("matern52", "rbf"):
        gp = GaussianProcess(bounds, periodic={1: 0.2}, config=GPConfig(kernel=kernel)).fit(X, y, optimize=False)
        D2, yt = gp._D2.copy(), gp._yt.copy()
        theta = np.array([np.log(0.4), np.log(0.25), np.log(0.8), np.log(1.3), np.log(0.03)])
        v1, g1 = gp.log_marginal_likelihood(theta, grad=True)
        v2, g2 = gp.log_marginal_likelihood(theta, grad=True)
        np.testing.assert_array_equal(gp._D2, D2)
        np.testing.assert_array_equal(gp._yt, yt)
        assert v1 == v2
        np.testing.assert_array_equal(g1, g2)


def test_conditioned_copy_has_the_likelihood_of_its_own_data() -> None:
    """condition() gives a GP on other data with the same hyperparameters: its likelihood (and gradient) is that
    of a fresh GP fitted without optimisation on those data with those hyperparameters and output scaling."""
    rng = np.random.default_rng(6)
    bounds, X, _, y = _data(rng, n=24)
    gp = GaussianProcess(bounds, periodic={1: 0.2}).fit(X[:16], y[:16], rng=rng, n_restarts=1)
    cond = gp.condition(X, y)
    ref = GaussianProcess(bounds, periodic={1: 0.2})
    ref.set_params(gp.lengthscales_, gp.signal_var_, gp.noise_var_)
    ref.fit(X, y, optimize=False)
    ref._yt = (y - gp.y_mean_) / gp.y_std_  # the parent's output scaling, as condition keeps it
    v, g = cond.log_marginal_likelihood(grad=True)
    v_ref, g_ref = ref.log_marginal_likelihood(gp.log_params, grad=True)
    assert v == pytest.approx(v_ref, rel=1e-12)
    np.testing.assert_allclose(g, g_ref, rtol=1e-10, atol=1e-12)
