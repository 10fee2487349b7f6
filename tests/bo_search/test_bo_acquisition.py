"""Acquisitions against closed forms / Monte Carlo / quadrature; the inner optimiser on known maxima."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from rtg.bo_search import InnerConfig, beta_from_slides, expected_improvement, maximize_acquisition, srinivas_beta, ucb
from rtg.errors import ConfigError


def test_ei_closed_form_quadrature_and_monte_carlo() -> None:
    rng = np.random.default_rng(0)
    mu = rng.normal(size=20)
    sd = rng.uniform(0.05, 2.0, size=20)
    best, xi = 0.3, 0.1
    ei = expected_improvement(mu, sd, best, xi)
    z = (mu - best - xi) / sd
    direct = (mu - best - xi) * stats.norm.cdf(z) + sd * stats.norm.pdf(z)
    np.testing.assert_allclose(ei, direct, rtol=1e-12, atol=1e-14)
    for m, s, e in zip(mu[:5], sd[:5], ei[:5]):
        q, _ = integrate.quad(lambda f, m=m, s=s: (f - best - xi) * stats.norm.pdf(f, m, s), best + xi, np.inf)
        assert e == pytest.approx(q, rel=1e-7, abs=1e-10)
    # Monte Carlo: 4e5 samples, 5 standard errors
    f = mu[:, None] + sd[:, None] * rng.standard_normal((20, 400_000))
    imp = np.maximum(f - best - xi, 0.0)
    se = imp.std(axis=1) / np.sqrt(imp.shape[1])
    assert np.all(np.abs(imp.mean(axis=1) - ei) < 5 * se + 1e-12)


def test_ei_limits() -> None:
    # σ = 0: plain improvement; far tail: positive and tiny, never negative
    np.testing.assert_allclose(expected_improvement(np.array([1.0, -1.0]), np.zeros(2), 0.0), [1.0, 0.0])
    tail = expected_improvement(np.array([-30.0]), np.array([1.0]), 0.0)
    assert 0.0 <= tail[0] < 1e-190
    # EI decreases with xi and increases with sigma
    mu, sd = np.zeros(5), np.linspace(0.1, 2.0, 5)
    assert np.all(np.diff(expected_improvement(mu, sd, 0.5)) > 0)
    assert np.all(expected_improvement(mu, sd, 0.5, xi=0.2) < expected_improvement(mu, sd, 0.5, xi=0.0))
    with pytest.raises(ConfigError):
        expected_improvement(mu, sd, 0.0, xi=-1.0)


def test_ucb_convention_and_monotone_in_beta() -> None:
    mu, sd = np.array([0.0, 1.0, -2.0]), np.array([1.0, 0.5, 3.0])
    np.testing.assert_allclose(ucb(mu, sd, 4.0), mu + 2.0 * sd)
    betas = np.linspace(0.0, 10.0, 11)
    vals = np.array([ucb(mu, sd, b) for b in betas])
    assert np.all(np.diff(vals, axis=0) > 0)  # strictly increasing for σ > 0
    np.testing.assert_array_equal(ucb(mu, np.zeros(3), 9.0), mu)  # no bonus at σ = 0
    with pytest.raises(ConfigError):
        ucb(mu, sd, -1.0)


def test_srinivas_schedule() -> None:
    b = [srinivas_beta(t, 4) for t in range(1, 60)]
    assert np.all(np.diff(b) > 0)
    # finite-domain form with scale 1: 2 log(|D| t² π² / 6δ)
    assert srinivas_beta(7, 2, scale=1.0, domain_size=500.0, delta=0.05) == pytest.approx(
        2 * np.log(500 * 49 * np.pi**2 / (6 * 0.05)))
    assert srinivas_beta(7, 2) == pytest.approx(0.2 * srinivas_beta(7, 2, scale=1.0))
    # the slides' β σ² equals √β' σ at σ0
    s0, bs = 0.4, 3.0
    assert np.sqrt(beta_from_slides(bs, s0)) * s0 == pytest.approx(bs * s0**2)


@pytest.mark.parametrize("d", [1, 2, 4])
def test_inner_optimiser_finds_a_narrow_interior_maximum(d: int) -> None:
    rng = np.random.default_rng(d)
    c = rng.uniform(0.1, 0.9, size=d)

    def acq(U: np.ndarray) -> np.ndarray:
        return np.exp(-np.sum((U - c) ** 2, axis=1) / (2 * 0.05**2)) + 0.3 * np.exp(-np.sum(U**2, axis=1))

    u, v = maximize_acquisition(acq, d, rng)
    np.testing.assert_allclose(u, c, atol=2e-3)
    assert v == pytest.approx(float(acq(u[None])[0]))
    # DIRECT alone (no random starts, no polish) still lands near it
    u2, _ = maximize_acquisition(acq, d, rng, config=InnerConfig(direct_maxfun=300, n_random=0, n_polish=0))
    assert np.max(np.abs(u2 - c)) < 0.05


def test_inner_optimiser_uses_candidates_at_the_boundary() -> None:
    def acq(U: np.ndarray) -> np.ndarray:
        return -np.sum((U - 1.0) ** 2, axis=1)

    u, v = maximize_acquisition(acq, 3, np.random.default_rng(0), config=InnerConfig(direct_maxfun=0, n_random=8),
                                candidates=np.array([[0.9, 0.9, 0.9]]))
    np.testing.assert_allclose(u, 1.0, atol=1e-6)
    with pytest.raises(ConfigError):
        InnerConfig(direct_maxfun=0, n_random=0)


@pytest.mark.parametrize("polish", ["joint", "newton"])
@pytest.mark.parametrize("d", [2, 4])
def test_polishes_reach_each_starts_own_maximum(d: int, polish: str) -> None:
    """Three bumps, one start on each: the joint L-BFGS-B run and the batched Newton polish (one batched call
    for all starts) end at the tallest bump's peak, as L-BFGS-B from each start alone does, at a value no worse
    than their best start."""
    rng = np.random.default_rng(d)
    centres = rng.uniform(0.15, 0.85, size=(3, d))
    heights = np.array([1.0, 0.8, 0.6])

    def acq(U: np.ndarray) -> np.ndarray:
        r2 = np.sum((U[:, None, :] - centres[None]) ** 2, axis=2)
        return np.max(heights * np.exp(-r2 / (2 * 0.08**2)), axis=1)

    starts = centres + 0.03
    batched = InnerConfig(direct_maxfun=0, n_random=1, n_polish=3, polish_maxiter=20, polish=polish)
    alone = InnerConfig(direct_maxfun=0, n_random=1, n_polish=3, polish_maxiter=20)
    u, v = maximize_acquisition(acq, d, np.random.default_rng(0), config=batched, candidates=starts)
    u1, v1 = maximize_acquisition(acq, d, np.random.default_rng(0), config=alone, candidates=starts)
    np.testing.assert_allclose(u, centres[0], atol=2e-3)
    assert v == pytest.approx(v1, abs=1e-4) and v >= float(np.max(acq(starts)))
    assert v == pytest.approx(float(acq(u[None])[0]))
    with pytest.raises(ConfigError, match="polish"):
        InnerConfig(polish="bfgs")


def test_newton_polish_matches_lbfgsb_on_quadratics_with_active_bounds() -> None:
    """Random concave quadratics in 4-D whose maxima lie inside the cube or beyond a face: the batched Newton
    polish reaches SciPy's L-BFGS-B optimum (the reference), and no start ends below where it began."""
    import scipy.optimize

    from rtg.bo_search.optimize import newton_polish

    rng = np.random.default_rng(7)
    for _ in range(20):
        A = rng.normal(size=(4, 4))
        Q = A @ A.T + 0.5 * np.eye(4)  # positive definite: -Q is the Hessian
        c = rng.uniform(-0.3, 1.3, size=4)  # some optima outside the cube: bounds active

        def acq(U: np.ndarray, c: np.ndarray = c, Q: np.ndarray = Q) -> np.ndarray:
            D = U - c
            return -0.5 * np.einsum("ni,ij,nj->n", D, Q, D)

        starts = rng.uniform(size=(3, 4))
        X, v = newton_polish(acq, starts, maxiter=30)
        assert np.all(v >= acq(starts) - 1e-12)
        ref = scipy.optimize.minimize(lambda x, f=acq: -f(x[None])[0], starts[0],
                                      jac=lambda x, c=c, Q=Q: Q @ (x - c), method="L-BFGS-B",
                                      bounds=[(0, 1)] * 4, options={"gtol": 1e-12, "ftol": 1e-15})
        np.testing.assert_allclose(v, -ref.fun, atol=1e-6)  # every start: the optimum is unique
        assert np.all((X >= 0) & (X <= 1))
