"""Acquisition functions for maximisation, vectorised over candidate batches.

All functions take the GP posterior mean ``mu`` and standard deviation ``sigma`` as (m,) arrays (any
consistent output units; the search loop passes *standardised* units, which makes ξ and β scale-free) and
return an (m,) array; larger is better.

β convention (UCB). rtg uses ``a(x) = μ(x) + √β · σ(x)`` — the convention of Srinivas et al. (ICML 2010)
and BoTorch's ``UpperConfidenceBound(beta)``. Libraries that multiply σ directly by κ (bayes_opt κ = 2.576,
scikit-optimize κ = 1.96) correspond to ``β = κ²``. The slides write ``μ + β σ²`` (a *variance* bonus): that
is a different function of σ, not a re-parameterisation; it ranks two points like ``μ + √β' σ`` only where
σ ≈ σ₀, with ``√β' = β_slides · σ₀``. Use :func:`beta_from_slides` for that local conversion.

Srinivas schedule (:func:`srinivas_beta`). For a finite domain D (Theorem 1),
``β_t = 2 log(|D| t² π² / (6δ))``; for a continuous domain rtg takes |D| as the number of grid cells of
the inner optimiser's resolution, ``|D| = n_grid^d`` (default ``n_grid = 100``), which keeps the same
log-growth in t and d. Srinivas et al. found in their experiments that β_t scaled down by a factor of 5
worked better; ``scale=0.2`` (the default) applies that.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erfc

from rtg.errors import ConfigError

__all__ = ["ucb", "expected_improvement", "srinivas_beta", "beta_from_slides"]

_INV_SQRT2 = 1.0 / np.sqrt(2.0)
_INV_SQRT2PI = 1.0 / np.sqrt(2.0 * np.pi)


def ucb(mu: np.ndarray, sigma: np.ndarray, beta: float) -> np.ndarray:
    """Upper confidence bound ``μ + √β σ``.

    Args:
        mu: (m,) posterior means.
        sigma: (m,) posterior standard deviations (≥ 0).
        beta: exploration weight β ≥ 0 (multiplies σ as √β).

    Returns:
        (m,) float64.
    """
    if not beta >= 0:
        raise ConfigError(f"ucb: beta >= 0 expected, found {beta!r}")
    return np.asarray(mu, dtype=np.float64) + np.sqrt(beta) * np.asarray(sigma, dtype=np.float64)


def expected_improvement(mu: np.ndarray, sigma: np.ndarray, best: float, xi: float = 0.0) -> np.ndarray:
    """Expected improvement over ``best + ξ`` for maximisation (Lizotte 2008's exploration control).

    ``EI = E[max(f − best − ξ, 0)] = (μ − best − ξ) Φ(z) + σ φ(z)``, ``z = (μ − best − ξ) / σ``; at σ = 0 it is
    ``max(μ − best − ξ, 0)``. Evaluated with ``erfc`` so that it stays accurate (and positive) far in the tail.

    Args:
        mu: (m,) posterior means.
        sigma: (m,) posterior standard deviations (≥ 0).
        best: incumbent value (the best observed output, same units).
        xi: exploration margin ξ ≥ 0 (same units).

    Returns:
        (m,) float64, ≥ 0.
    """
    if not xi >= 0:
        raise ConfigError(f"expected_improvement: xi >= 0 expected, found {xi!r}")
    mu = np.asarray(mu, dtype=np.float64)
    sigma = np.asarray(sigma, dtype=np.float64)
    imp = mu - best - xi
    pos = sigma > 0
    if pos.all():  # the usual case: no σ = 0 point, no masking
        return _ei_positive(imp, sigma)
    out = np.maximum(imp, 0.0)
    if np.any(pos):
        out[pos] = _ei_positive(imp[pos], sigma[pos])
    return out


def _ei_positive(imp: np.ndarray, s: np.ndarray) -> np.ndarray:
    """EI from the improvements ``imp`` (m,) and standard deviations ``s`` (m,) > 0: (m,) float64 ≥ 0."""
    z = imp / s
    cdf = 0.5 * erfc(-z * _INV_SQRT2)
    pdf = _INV_SQRT2PI * np.exp(-0.5 * z * z)
    return np.maximum(s * (z * cdf + pdf), 0.0)


def srinivas_beta(t: int, d: int, *, delta: float = 0.1, scale: float = 0.2, n_grid: int = 100,
                  domain_size: float | None = None) -> float:
    """GP-UCB exploration weight β_t of Srinivas et al. (2010), Theorem 1 form.

    ``β_t = scale · 2 log(|D| t² π² / (6δ))`` with ``|D| = domain_size`` or ``n_grid^d``.

    Args:
        t: round number, ≥ 1 (the number of the evaluation being chosen).
        d: input dimension.
        delta: failure probability δ in (0, 1).
        scale: multiplier (Srinivas et al.'s experiments: 1/5).
        n_grid: points per dimension of the surrogate grid when ``domain_size`` is None.
        domain_size: |D| of a finite domain.

    Returns:
        β_t (use as √β_t σ).
    """
    if t < 1 or d < 1 or not 0 < delta < 1 or not scale > 0:
        raise ConfigError(f"srinivas_beta: t >= 1, d >= 1, 0 < delta < 1, scale > 0 expected, found "
                          f"t={t}, d={d}, delta={delta}, scale={scale}")
    log_d = np.log(domain_size) if domain_size is not None else d * np.log(n_grid)
    return float(scale * 2.0 * (log_d + np.log(t * t * np.pi**2 / (6.0 * delta))))


def beta_from_slides(beta_slides: float, sigma0: float) -> float:
    """The rtg β whose bonus √β σ equals the slides' ``β_slides σ²`` at σ = σ₀ (a local conversion only)."""
    return float((beta_slides * sigma0) ** 2)
